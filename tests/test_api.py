"""The public surface of ``dressing_sim``: what it names, what it loads, and the README example."""

from __future__ import annotations

import contextlib
import importlib
import io
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest
from record_checks import check_record

import dressing_sim as ds

README = Path(__file__).resolve().parents[1] / "README.md"
HEAVY = ("mujoco", "dm_control", "mink")


def test_every_public_name_resolves_to_its_module_object() -> None:
    for name in ds.__all__:
        assert hasattr(ds, name), name
    for name, module in ds._LAZY.items():
        assert name in ds.__all__, name
        assert getattr(ds, name) is getattr(importlib.import_module(module), name)
    assert set(ds.__all__) <= set(dir(ds))


def test_an_unknown_name_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="no_such_thing"):
        _ = ds.no_such_thing


def test_the_optimiser_imports_without_the_physics() -> None:
    code = (
        "import sys, dressing_sim as ds\n"
        f"heavy = {HEAVY!r}\n"
        "print(*[m in sys.modules for m in heavy])\n"
        "ds.TrialConfig\n"
        "print(*[m in sys.modules for m in heavy])\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.split("\n")
    assert out[0] == "False False False"
    assert out[1] == "True True True"


def _readme_example() -> str:
    text = README.read_text()
    section = text.split("## Python API", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 1, "the Python API section has one example"
    return str(blocks[0])


def test_the_readme_example_runs_and_prints_what_it_says() -> None:
    scope: dict[str, object] = {}
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(_readme_example(), "README.md:Python API", "exec"), scope)
    record = scope["record"]
    assert isinstance(record, dict)
    right = record["arms"][0]
    assert right["side"] == "right"
    assert right["termination"] in ("converged", "t_max")
    # W0 10 cm below user6's arm resists (as the calibration curve says), so the first
    # iteration has a detection above tau_f and the energy is the sum of the detections.
    assert right["energies"][0] > 5.0
    first = [d["magnitude"] for d in right["detections"] if d["iteration"] == 1]
    assert math.fsum(first) == pytest.approx(right["energies"][0])
    assert check_record(record, scope["config"]) > 0  # type: ignore[arg-type]
    lines = printed.getvalue().splitlines()
    assert lines[0].startswith(right["termination"])
    assert lines[1] == f"{right['error_initial']['mean']} -> {right['error_final']['mean']}"
