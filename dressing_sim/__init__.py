"""dressing_sim: simulated robot-assisted dressing with iterative path optimisation.

A reproduction of Gao, Chang & Demiris, "Iterative Path Optimisation for Personalised
Dressing Assistance using Vision and Force Information" (IROS 2016) in MuJoCo.

The optimiser, its update rules and the synthetic benchmark import with NumPy alone. The
physics side (users, the scene, trials) needs MuJoCo, dm_control and mink, about 1.3 s to
import, so its names here load on first use.
"""

import importlib
from typing import TYPE_CHECKING, Any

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

if TYPE_CHECKING:
    from dressing_sim.dressing.experiment import run_trials
    from dressing_sim.dressing.probe import PhysicsProbe
    from dressing_sim.dressing.trial import TrialConfig, run_trial
    from dressing_sim.scene.compose import DressingScene, SceneOptions, build_scene
    from dressing_sim.users.profile import (
        USER_NAMES,
        UserProfile,
        builtin_user,
        load_profile,
        random_user,
        save_profile,
    )

__version__ = "0.1.0"

_LAZY = {
    "PhysicsProbe": "dressing_sim.dressing.probe",
    "TrialConfig": "dressing_sim.dressing.trial",
    "run_trial": "dressing_sim.dressing.trial",
    "run_trials": "dressing_sim.dressing.experiment",
    "DressingScene": "dressing_sim.scene.compose",
    "SceneOptions": "dressing_sim.scene.compose",
    "build_scene": "dressing_sim.scene.compose",
    "USER_NAMES": "dressing_sim.users.profile",
    "UserProfile": "dressing_sim.users.profile",
    "builtin_user": "dressing_sim.users.profile",
    "load_profile": "dressing_sim.users.profile",
    "random_user": "dressing_sim.users.profile",
    "save_profile": "dressing_sim.users.profile",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'dressing_sim' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "RULES",
    "SGD",
    "USER_NAMES",
    "Adagrad",
    "Adam",
    "ConfigError",
    "DatasetError",
    "Detection",
    "DistanceOracle",
    "DressingScene",
    "DressingSimError",
    "ForceProbe",
    "InvalidName",
    "ModelError",
    "Momentum",
    "OptimisationResult",
    "OptimiserConfig",
    "PathPair",
    "PhysicsProbe",
    "ProbeAborted",
    "RMSProp",
    "Resistance",
    "SceneOptions",
    "SimulationUnstable",
    "TrialConfig",
    "UpdateRule",
    "UserProfile",
    "build_scene",
    "builtin_user",
    "generate_pairs",
    "load_pairs",
    "load_profile",
    "make_rule",
    "optimise_path",
    "random_user",
    "resolve_rule",
    "run_trial",
    "run_trials",
    "save_pairs",
    "save_profile",
]
