from ._kinedec import (
    IkResult as IkResult,
    Model as Model,
    Robot as Robot,
    __version__ as __version__,
    evaluate as evaluate,
    learn as learn,
    learn_from_observations as learn_from_observations,
    observations_from_bag as observations_from_bag,
    plan as plan,
)
