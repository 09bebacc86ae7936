"""experiments/variant_table2.py: parsing name=value settings for the jacket and the rig."""

from __future__ import annotations

import sys
from pathlib import Path
from types import ModuleType

import pytest
from experiment_scripts import EXPERIMENTS, load_experiment

from dressing_sim.dressing.rig import RigConfig
from dressing_sim.errors import ConfigError, InvalidName
from dressing_sim.scene.jacket import JacketOptions


@pytest.fixture(scope="module")
def vt() -> ModuleType:
    return load_experiment("variant_table2")


def test_settings_parse_to_the_fields(vt: ModuleType) -> None:
    got = vt.parse_settings(["friction=0.3", "armhole_half_width=0.085"], JacketOptions, "jacket")
    assert got == {"friction": 0.3, "armhole_half_width": 0.085}
    assert vt.parse_settings(["tether=0.32"], RigConfig, "rig") == {"tether": 0.32}


def test_an_unknown_name_lists_the_valid_ones(vt: ModuleType) -> None:
    with pytest.raises(InvalidName, match="frictoin") as err:
        vt.parse_settings(["frictoin=0.3"], JacketOptions, "jacket")
    assert "friction" in err.value.valid and "armhole_half_width" in err.value.valid
    # Only number fields: the resolution and the cloth model are chosen elsewhere.
    assert "resolution" not in err.value.valid and "cloth_model" not in err.value.valid
    assert "solver_iterations" in err.value.valid


def test_an_integer_field_parses_to_an_int(vt: ModuleType) -> None:
    got = vt.parse_settings(["solver_iterations=100"], JacketOptions, "jacket")
    assert got == {"solver_iterations": 100} and type(got["solver_iterations"]) is int
    with pytest.raises(ConfigError, match=r"--jacket solver_iterations.*not an integer"):
        vt.parse_settings(["solver_iterations=1.5"], JacketOptions, "jacket")


@pytest.mark.parametrize("item", ["friction", "friction=", "friction=abc"])
def test_a_missing_or_bad_value_names_the_setting(vt: ModuleType, item: str) -> None:
    with pytest.raises(ConfigError, match="--jacket friction"):
        vt.parse_settings([item], JacketOptions, "jacket")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--ik-damping", "0"], "--ik-damping: must be in (0, 1]; got 0.0"),
        (["--ik-below", "0.02"], "--ik-below: needs --ik-damping and must be in (0, 1); got 0.02"),
        (["--ik-damping", "0.01", "--ik-below", "1"], "--ik-below: needs --ik-damping"),
    ],
)
def test_bad_ik_damping_exits_2_before_any_file_is_written(
    vt: ModuleType,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    args: list[str],
    message: str,
) -> None:
    monkeypatch.syspath_prepend(str(EXPERIMENTS))  # as when the script runs
    out = tmp_path / "run"
    monkeypatch.setattr(sys, "argv", ["variant_table2.py", *args, "--out", str(out)])
    monkeypatch.setattr(vt, "run_trials", lambda *a, **k: pytest.fail("trials ran"))
    with pytest.raises(SystemExit) as stop:
        vt.main()
    assert stop.value.code == 2
    assert message in capsys.readouterr().err
    assert not out.exists()
