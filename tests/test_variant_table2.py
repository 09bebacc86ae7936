"""experiments/variant_table2.py: parsing name=value settings for the jacket and the rig."""

from __future__ import annotations

from types import ModuleType

import pytest
from experiment_scripts import load_experiment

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
