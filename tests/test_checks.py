"""The shared checks of numeric fields, and every configuration class that uses them."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from dressing_sim._checks import integer, real
from dressing_sim.dressing.faults import FaultConfig
from dressing_sim.dressing.motion import MotionConfig
from dressing_sim.dressing.rig import RigConfig
from dressing_sim.dressing.trial import TrialConfig
from dressing_sim.errors import ConfigError
from dressing_sim.optim.algorithm import OptimiserConfig
from dressing_sim.optim.rules import SGD, Adagrad, Adam, Momentum, RMSProp
from dressing_sim.scene.compose import SceneOptions
from dressing_sim.scene.jacket import JacketOptions
from dressing_sim.sensing.force import ForceConfig
from dressing_sim.sensing.safety import SafetyConfig
from dressing_sim.synthetic.dataset import GeneratorConfig
from dressing_sim.vision.depth import CameraConfig
from dressing_sim.vision.forest import ForestConfig


@pytest.mark.parametrize(
    ("args", "kwargs", "message"),
    [
        (("a", 0.5, 0.0, 0.2, "m"), {}, "a: must be a finite number in [0, 0.2] m; got 0.5"),
        (("b", 0.0, 0.0), {"lo_open": True}, "b: must be a finite number > 0; got 0.0"),
        (("c", 1.0, 0.0, 1.0), {"hi_open": True}, "c: must be a finite number in [0, 1); got 1.0"),
        (("d", "x", 0.0, 1.0, "N"), {}, "d: must be a finite number in [0, 1] N; got 'x'"),
        (("e", True), {}, "e: must be a finite number; got True"),
        (("f", math.inf, 0.0), {}, "f: must be a finite number >= 0; got inf"),
        (("g", math.nan), {"unit": "kg"}, "g: must be a finite number (kg); got nan"),
        # TOML integers have no bound; beyond float range is not a number we can use.
        (("h", 10**400, 0.0, 1.0), {}, f"h: must be a finite number in [0, 1]; got {10**400!r}"),
    ],
)
def test_real_rejects_with_the_range_in_the_message(
    args: tuple[Any, ...], kwargs: dict[str, Any], message: str
) -> None:
    with pytest.raises(ConfigError) as err:
        real(*args, **kwargs)
    assert str(err.value) == message and err.value.field == args[0]


def test_real_returns_a_float_at_the_closed_ends() -> None:
    assert real("x", 0, 0.0, 1.0) == 0.0 and type(real("x", 1, 0.0, 1.0)) is float
    assert real("x", np.float32(0.5), 0.0, 1.0) == 0.5
    assert real("x", -1e300) == -1e300


def test_integer() -> None:
    assert integer("n", 3, 1, 3) == 3 and integer("n", np.int64(7), 0) == 7
    for bad, message in (
        (0, "n: must be an integer >= 1; got 0"),
        (True, "n: must be an integer >= 1; got True"),
        (2.0, "n: must be an integer >= 1; got 2.0"),
        ("2", "n: must be an integer >= 1; got '2'"),
    ):
        with pytest.raises(ConfigError) as err:
            integer("n", bad, 1)
        assert str(err.value) == message
    with pytest.raises(ConfigError, match=r"in \[8, 2048\] pixels \(tiny\); got 4"):
        integer("n", 4, 8, 2048, "pixels", note="(tiny)")


CONFIGS = [
    TrialConfig,
    MotionConfig,
    RigConfig,
    FaultConfig,
    ForceConfig,
    SafetyConfig,
    OptimiserConfig,
    SceneOptions,
    JacketOptions,
    CameraConfig,
    ForestConfig,
    GeneratorConfig,
    SGD,
    Momentum,
    Adagrad,
    RMSProp,
    Adam,
]


def _numeric_fields(cls: type) -> list[tuple[str, object]]:
    out = []
    instance = cls()
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        value = getattr(instance, f.name)
        if isinstance(value, int | float) and not isinstance(value, bool):
            out.append((f.name, value))
    return out


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
def test_every_numeric_config_field_rejects_text_bools_and_nan_by_name(cls: type) -> None:
    """A wrong type gets the field's ConfigError, not a TypeError from a comparison."""
    fields = _numeric_fields(cls)
    assert fields, f"{cls.__name__} has no numeric fields"
    for name, default in fields:
        bads: list[object] = ["1", True, math.nan]
        if isinstance(default, int):
            bads.append(float(default) + 0.5)
        for bad in bads:
            with pytest.raises(ConfigError) as err:
                cls(**{name: bad})
            assert err.value.field.split(".")[-1] == name, (cls.__name__, name, bad)


def test_a_config_given_numpy_scalars_is_saved_as_plain_numbers(tmp_path: Path) -> None:
    import json

    from dressing_sim.io import append_jsonl, write_json_atomic

    config = TrialConfig(learning_rate=np.float32(0.05), t_max=np.int64(3))
    write_json_atomic(tmp_path / "config.json", config.to_dict())
    append_jsonl(tmp_path / "trials.jsonl", {"t_max": config.t_max})
    saved = json.loads((tmp_path / "config.json").read_text())
    assert saved["learning_rate"] == float(np.float32(0.05)) and saved["t_max"] == 3
    assert json.loads((tmp_path / "trials.jsonl").read_text()) == {"t_max": 3}
    with pytest.raises(TypeError, match="not JSON serializable"):
        write_json_atomic(tmp_path / "bad.json", {"x": object()})
    assert not (tmp_path / "bad.json").exists()


def test_a_saved_config_records_the_command_that_made_it(tmp_path: Path) -> None:
    import json
    import sys

    from dressing_sim.dressing.experiment import save_config

    save_config(tmp_path, {"trials": 2})
    saved = json.loads((tmp_path / "config.json").read_text())
    assert saved["trials"] == 2 and "numpy" in saved["versions"]
    assert saved["command"] == " ".join(["dressing-sim", *sys.argv[1:]])
    # A script that runs trials itself names itself instead.
    save_config(tmp_path, {"trials": 2}, command="python experiments/x.py --out y")
    saved = json.loads((tmp_path / "config.json").read_text())
    assert saved["command"] == "python experiments/x.py --out y"
