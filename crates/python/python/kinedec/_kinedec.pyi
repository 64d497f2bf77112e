"""Type stubs of the compiled module kinedec._kinedec (re-exported by kinedec)."""

import os
from typing import Any, Dict, List, Optional, Protocol, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
PathLike = Union[str, "os.PathLike[str]"]

class RobotObject(Protocol):
    """What learn, evaluate and Model.adapt accept besides a kinedec.Robot."""

    @property
    def dof(self) -> int: ...
    @property
    def limits(self) -> ArrayLike: ...
    def move_and_observe(self, q: FloatArray) -> ArrayLike: ...

class Robot:
    """A robot kinedec simulates: true forward kinematics, Jacobian and joint limits."""

    @staticmethod
    def from_dh(path_or_dict: Union[PathLike, Dict[str, Any]]) -> "Robot": ...
    @staticmethod
    def from_urdf(path: PathLike, base: Optional[str] = None, tip: Optional[str] = None) -> "Robot": ...
    @staticmethod
    def preset(name: str) -> "Robot": ...
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def limits(self) -> FloatArray: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def rotary(self) -> List[bool]: ...
    def fk(self, q: ArrayLike, out: Optional[FloatArray] = None) -> FloatArray: ...
    def jacobian(self, q: ArrayLike) -> FloatArray: ...

class IkResult:
    """The outcome of Model.ik."""

    @property
    def converged(self) -> bool: ...
    @property
    def position_residual(self) -> float: ...
    @property
    def orientation_residual(self) -> float: ...
    @property
    def iterations(self) -> int: ...
    @property
    def starts(self) -> int: ...

class Model:
    """A learned decomposed model of a robot's forward kinematics."""

    @staticmethod
    def load(path: PathLike) -> "Model": ...
    @staticmethod
    def from_json(text: str) -> "Model": ...
    def to_json(self) -> str: ...
    def save(self, path: PathLike) -> None: ...
    @property
    def dof(self) -> int: ...
    @property
    def samples(self) -> int: ...
    @property
    def blocks(self) -> List[int]: ...
    @property
    def ranges(self) -> FloatArray: ...
    @property
    def reference(self) -> List[float]: ...
    def predict(self, q: ArrayLike) -> FloatArray: ...
    def jacobian(self, q: ArrayLike) -> FloatArray: ...
    def ik(
        self,
        target: ArrayLike,
        q0: Optional[ArrayLike] = None,
        *,
        position_only: bool = False,
        orientation_weight: float = 0.1,
        starts: int = 8,
        max_iterations: int = 200,
        seed: int = 0,
    ) -> Tuple[FloatArray, IkResult]: ...
    def adapt(
        self,
        robot: Union[Robot, RobotObject],
        samples: int,
        *,
        rates: Optional[Sequence[float]] = None,
        only: Optional[Sequence[int]] = None,
        seed: int = 0,
        outlier_threshold: Optional[Tuple[float, float]] = None,
        max_memory: Optional[int] = None,
    ) -> Dict[str, Any]: ...

def learn(
    robot: Union[Robot, RobotObject],
    learner: str = "psom",
    nodes: Union[None, int, Sequence[int]] = None,
    blocks: Optional[Sequence[int]] = None,
    chains: Optional[int] = None,
    ranges: Optional[ArrayLike] = None,
    reference: Optional[ArrayLike] = None,
    seed: int = 0,
    *,
    prefix: Optional[ArrayLike] = None,
    projection: str = "gram-schmidt",
    per_sample_prefix: bool = False,
    alternative: bool = False,
    gmm_samples: Optional[int] = None,
    samples: Optional[int] = None,
    noise: Optional[Tuple[float, float]] = None,
    max_memory: Optional[int] = None,
) -> Model: ...
def plan(
    dof: int,
    ranges: ArrayLike,
    learner: str = "psom",
    nodes: Union[None, int, Sequence[int]] = None,
    blocks: Optional[Sequence[int]] = None,
    chains: Optional[int] = None,
    reference: Optional[ArrayLike] = None,
    seed: int = 0,
    *,
    rotary: Optional[Sequence[bool]] = None,
    prefix: Optional[ArrayLike] = None,
    per_sample_prefix: bool = False,
    alternative: bool = False,
    gmm_samples: Optional[int] = None,
    samples: Optional[int] = None,
    max_memory: Optional[int] = None,
) -> FloatArray: ...
def learn_from_observations(
    q: ArrayLike,
    poses: ArrayLike,
    ranges: ArrayLike,
    learner: str = "psom",
    nodes: Union[None, int, Sequence[int]] = None,
    blocks: Optional[Sequence[int]] = None,
    chains: Optional[int] = None,
    reference: Optional[ArrayLike] = None,
    seed: int = 0,
    *,
    rotary: Optional[Sequence[bool]] = None,
    prefix: Optional[ArrayLike] = None,
    projection: str = "gram-schmidt",
    per_sample_prefix: bool = False,
    alternative: bool = False,
    gmm_samples: Optional[int] = None,
    samples: Optional[int] = None,
    max_memory: Optional[int] = None,
) -> Model: ...
def evaluate(
    model: Model,
    robot: Union[Robot, RobotObject],
    n: int = 1000,
    seed: int = 1,
    *,
    max_memory: Optional[int] = None,
) -> Dict[str, float]: ...
def observations_from_bag(
    path: Union[str, "os.PathLike[str]"],
    joint_names: Sequence[str],
    *,
    joint_topic: str = "/joint_states",
    pose_topic: Optional[str] = None,
    tf_frames: Optional[Tuple[str, str]] = None,
    settle_speed: float = 0.005,
    settle_time: float = 0.5,
    clock_offset: float = 0.0,
    max_gap: float = 0.25,
    min_tracker_samples: int = 5,
    steady_position: float = 0.002,
    steady_rotation: float = 0.017453292519943295,
    plan: Optional[ArrayLike] = None,
    plan_tolerance: float = 0.001,
) -> Tuple[FloatArray, FloatArray, Dict[str, Any]]: ...
