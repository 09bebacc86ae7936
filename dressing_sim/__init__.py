"""dressing_sim: simulated robot-assisted dressing with iterative path optimisation.

A reproduction of Gao, Chang & Demiris, "Iterative Path Optimisation for Personalised
Dressing Assistance using Vision and Force Information" (IROS 2016) in MuJoCo.
"""

# A headless OpenGL backend must be chosen before MuJoCo rendering or dm_control load.
from dressing_sim import _gl  # noqa: F401  # isort: skip
from dressing_sim.errors import (
    ConfigError,
    DatasetError,
    DressingSimError,
    InvalidName,
    ModelError,
    ProbeAborted,
    SimulationUnstable,
)
from dressing_sim.optim.algorithm import (
    Detection,
    OptimisationResult,
    OptimiserConfig,
    optimise_path,
)
from dressing_sim.optim.probe import ForceProbe, Resistance
from dressing_sim.optim.rules import (
    RULES,
    SGD,
    Adagrad,
    Adam,
    Momentum,
    RMSProp,
    UpdateRule,
    make_rule,
    resolve_rule,
)
from dressing_sim.synthetic.dataset import PathPair, generate_pairs, load_pairs, save_pairs
from dressing_sim.synthetic.oracle import DistanceOracle

__version__ = "0.1.0"

__all__ = [
    "RULES",
    "SGD",
    "Adagrad",
    "Adam",
    "ConfigError",
    "DatasetError",
    "Detection",
    "DistanceOracle",
    "DressingSimError",
    "ForceProbe",
    "InvalidName",
    "ModelError",
    "Momentum",
    "OptimisationResult",
    "OptimiserConfig",
    "PathPair",
    "ProbeAborted",
    "RMSProp",
    "Resistance",
    "SimulationUnstable",
    "UpdateRule",
    "generate_pairs",
    "load_pairs",
    "make_rule",
    "optimise_path",
    "resolve_rule",
    "save_pairs",
]
