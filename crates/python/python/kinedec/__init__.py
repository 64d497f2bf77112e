"""kinedec: learn a serial robot's forward kinematics from end-effector observations only,
decomposed into sub-chains of adjacent joints (Ulbrich, Ruiz de Angulo, Asfour, Torras).

The Rust core does the work; numpy arrays go in and out (metres, radians, 4x4 homogeneous
poses from the base frame to the end effector):

- :class:`Robot`: a robot kinedec simulates (``Robot.from_dh``, ``Robot.from_urdf``,
  ``Robot.preset``) with batch ``fk`` and ``jacobian``;
- :func:`learn`: a decomposed :class:`Model` from a ``Robot`` or from any object with
  ``dof``, ``limits`` and ``move_and_observe(q) -> (4, 4)`` (a real arm, a simulator);
- :func:`plan` and :func:`learn_from_observations`: the movements to make elsewhere, and
  learning from the poses recorded there;
- :class:`Model`: ``predict``, ``jacobian``, ``ik``, ``adapt``, ``save`` / ``Model.load``
  (the files of the ``kinedec`` command line);
- :func:`evaluate`: position (mm) and orientation (degrees) error statistics;
- ``LEARN_REQUEST_FIELDS``: the learning options :func:`learn` takes, the fields of the
  request file saved beside a model (``m.request.json``) and, with dashes, the options of
  ``kinedec learn``.
- :func:`observations_from_bag`: the settled samples of a ROS 2 bag (joints and poses).

Bad input raises ``ValueError`` (or ``TypeError``) with the Rust error's message.
"""

from ._kinedec import (
    LEARN_REQUEST_FIELDS,
    IkResult,
    Model,
    Robot,
    __version__,
    evaluate,
    learn,
    learn_from_observations,
    observations_from_bag,
    plan,
)

__all__ = [
    "LEARN_REQUEST_FIELDS",
    "IkResult",
    "Model",
    "Robot",
    "__version__",
    "evaluate",
    "learn",
    "learn_from_observations",
    "observations_from_bag",
    "plan",
]
