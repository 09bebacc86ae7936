"""Baselines of your own: added to the folder, then checked and regenerated like the built-in
ones (the trials are faked here; tests/test_regress.py runs the real physics)."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import pytest

from dressing_sim import regress
from dressing_sim.cli import main
from dressing_sim.dressing.trial import TrialConfig
from dressing_sim.errors import BaselineOnBoundary, ConfigError, DatasetError, InvalidName

RULE = Path(__file__).resolve().parents[1] / "experiments" / "rules" / "nesterov.py"
OWN = regress.Baseline(user="user4", optimiser=f"{RULE}:Nesterov", w0_offset=0.1, seed=2)


def _fake_trial(shift: float = 0.0) -> Any:
    """A stand-in for run_trial: energies depend on the config as physics would, a little."""

    def run(profile: Any, config: TrialConfig) -> dict[str, Any]:
        wiggle = 1e3 * (config.sensor_noise - 0.3) + 0.01 * config.seed + shift
        arm = {
            "side": "right",
            "termination": "converged",
            "iterations": 2,
            "energies": [7.0 + wiggle, 0.0],
            "error_final": {"sum": 0.2},
            "peak_wrist_windowed": 9.0 + wiggle,
            "peak_wrist_before_tare": 12.0 + wiggle,
        }
        return {"arms": [arm], "success": True, "sim_time": 1.0, "wall_time": 0.0}

    return run


def test_an_added_baseline_is_named_checked_and_regenerated(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert OWN.name == "user4-nesterov-low10cm-seed2"
    folder = tmp_path / "baselines"
    shutil.copytree(regress.BASELINE_DIR, folder)
    monkeypatch.setattr(regress, "run_trial", _fake_trial())
    path = regress.add(OWN, folder, jobs=1)
    assert path == folder / f"{OWN.name}.json"
    assert regress.baselines_in(folder) == (*regress.BASELINES, OWN)
    doc = regress.load_baseline(path)
    assert doc["config"]["optimiser"] == OWN.optimiser and doc["config"]["seed"] == 2

    report = regress.check(folder, out=tmp_path / "out", jobs=1, names=[OWN.name])
    assert report.ok, report.text
    monkeypatch.setattr(regress, "run_trial", _fake_trial(shift=1.0))  # the physics moved
    report = regress.check(folder, out=tmp_path / "out", jobs=1, names=[OWN.name])
    assert not report.ok and any(r.quantity.startswith("energy it 1") for r in report.failures)
    # update regenerates it from the definition stored in its own file.
    assert regress.update(folder, jobs=1, names=[OWN.name]) == [path]
    assert regress.check(folder, out=tmp_path / "out", jobs=1, names=[OWN.name]).ok


def test_adding_refuses_what_is_there_or_invalid(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(regress, "run_trial", _fake_trial())
    regress.add(OWN, tmp_path, jobs=1)
    for existing in (OWN, regress.BASELINES[0]):
        with pytest.raises(ConfigError, match="regress update --names") as err:
            regress.add(existing, tmp_path, jobs=1)
        assert err.value.field == "name"
    with pytest.raises(InvalidName, match="user6"):
        regress.add(regress.Baseline(user="user9", optimiser="adam"), tmp_path)
    with pytest.raises(ConfigError) as err:
        regress.add(regress.Baseline(user="user1", optimiser="adam", perception="x"), tmp_path)
    assert err.value.field == "perception"


def test_a_renamed_baseline_file_is_an_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(regress, "run_trial", _fake_trial())
    path = regress.add(OWN, tmp_path, jobs=1)
    path.rename(tmp_path / "mine.json")
    with pytest.raises(DatasetError, match=r"mine\.json: its definition is baseline"):
        regress.baselines_in(tmp_path)


def test_the_committed_folder_holds_only_the_built_in_baselines() -> None:
    assert regress.baselines_in() == regress.BASELINES


def test_cli_add_rejects_bad_input_with_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "never"
    argv = ["regress", "add", "--user", "user1", "--optimiser", "lbfgs", "--baselines", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "optimiser" in err[0]
    assert not out.exists()


def test_a_rule_file_not_found_from_here_names_the_baseline_and_the_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    rules = tmp_path / "rules"
    rules.mkdir()
    shutil.copy(RULE, rules / "nesterov.py")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(regress, "run_trial", _fake_trial())
    own = regress.Baseline(user="user1", optimiser="rules/nesterov.py:Nesterov")
    path = regress.add(own, tmp_path / "baselines", jobs=1)
    assert regress.baselines_in(tmp_path / "baselines")[-1] == own
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    with pytest.raises(DatasetError) as err:
        regress.baselines_in(tmp_path / "baselines")
    message = str(err.value)
    assert str(path) in message and "rules/nesterov.py" in message and str(elsewhere) in message


def _boundary_trial(profile: Any, config: TrialConfig) -> dict[str, Any]:
    """A stand-in for run_trial whose nudged sensor noise adds an iteration."""
    record = _fake_trial()(profile, config)
    if config.sensor_noise != 0.3:
        record["arms"][0] |= {"iterations": 3, "energies": [7.0, 6.0, 0.0]}
    return record


def test_a_baseline_on_a_decision_boundary_is_not_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(regress, "run_trial", _boundary_trial)
    path = tmp_path / f"{OWN.name}.json"
    with pytest.raises(BaselineOnBoundary, match="iteration count by up to 1") as err:
        regress.add(OWN, tmp_path, jobs=1)
    assert err.value.names == (OWN.name,) and "--allow-boundary" in str(err.value)
    assert not path.exists()
    assert regress.add(OWN, tmp_path, jobs=1, allow_boundary=True) == path

    cli = tmp_path / "cli"
    assert regress.main_add(OWN, cli, jobs=1) == 1
    assert "not written, on a decision boundary" in capsys.readouterr().out
    assert not (cli / path.name).exists()
    assert regress.main_add(OWN, cli, jobs=1, allow_boundary=True) == 0
    assert "ON A DECISION BOUNDARY" in capsys.readouterr().out


def test_update_writes_the_others_and_keeps_a_boundary_file_as_it_was(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "baselines"
    monkeypatch.setattr(regress, "run_trial", _fake_trial())
    own = regress.add(OWN, folder, jobs=1)
    other = regress.Baseline(user="user2", optimiser="sgd", w0_offset=0.1)
    mine = regress.add(other, folder, jobs=1)
    before = own.read_bytes()

    def only_own_on_boundary(profile: Any, config: TrialConfig) -> dict[str, Any]:
        run = _boundary_trial if config.optimiser == OWN.optimiser else _fake_trial(0.5)
        return run(profile, config)

    monkeypatch.setattr(regress, "run_trial", only_own_on_boundary)
    with pytest.raises(BaselineOnBoundary) as err:
        regress.update(folder, jobs=1, names=[OWN.name, other.name])
    assert err.value.names == (OWN.name,)
    assert own.read_bytes() == before
    assert regress.load_baseline(mine)["arms"]["right"]["golden"]["energies"] == [7.5, 0.0]


def test_a_signed_baseline_is_named_and_read_back_by_its_direction(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    signed = regress.Baseline(user="user2", optimiser="adam", w0_offset=0.1, direction="signed")
    assert signed.name == "user2-adam-low10cm-signed"
    assert regress.baseline_config(signed).force.direction == "signed"
    monkeypatch.setattr(regress, "run_trial", _fake_trial())
    path = regress.add(signed, tmp_path, jobs=1)
    doc = regress.load_baseline(path)
    assert regress.Baseline.from_doc(doc, path) == signed
    # A file from before the field ran the paper's vector.
    del doc["config"]["force"]["direction"]
    assert regress.Baseline.from_doc(doc, path).direction == "change"
    with pytest.raises(InvalidName) as err:
        regress.add(regress.Baseline(user="user2", optimiser="adam", direction="up"), tmp_path)
    assert err.value.field == "direction" and "signed" in str(err.value)
