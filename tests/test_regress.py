"""Golden-curve regression check: comparison logic on synthetic records, then real physics."""

from __future__ import annotations

import copy
import json
import math
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from dressing_sim import regress
from dressing_sim.dressing.trial import TrialConfig
from dressing_sim.errors import ConfigError, DatasetError
from dressing_sim.provenance import machine
from dressing_sim.scene import compose
from dressing_sim.scene.jacket import JacketOptions


def _arm(side: str, energies: list[float], termination: str = "t_max") -> dict[str, Any]:
    return {
        "side": side,
        "termination": termination,
        "iterations": len(energies),
        "energies": energies,
        "error_final": 0.05,
        "peak_wrist": 4.0,
        "approach_wrist": 9.0,
    }


def _summary(right: list[float], left: list[float]) -> dict[str, Any]:
    return {
        "arms": [_arm("right", right), _arm("left", left, "converged")],
        "success": True,
        "sim_time": 20.0,
        "wall_time": 1.0,
    }


GOLDEN = _summary([12.0, 6.0, 2.5, 0.8], [3.0, 0.0])


def _doc(golden: dict[str, Any] | None = None) -> dict[str, Any]:
    """A baseline document built by the real code from synthetic runs (no physics)."""
    golden = golden or GOLDEN
    b = regress.Baseline(user="user1", optimiser="adam")
    runs = {
        "nudge:a": _summary([12.1, 6.2, 2.45, 0.8], [3.0, 0.0]),
        "nudge:b": _summary([11.95, 6.0, 2.55, 0.82], [3.0, 0.0]),
        "seed=1": _summary([12.3, 6.2, 2.4, 0.9], [3.1, 0.0]),
        "seed=2": _summary([11.8, 5.7, 2.6, 0.7], [2.9, 0.0]),
    }
    return regress.build_baseline(b, regress.baseline_config(b), golden, runs)


def _failures(fresh: dict[str, Any]) -> list[regress.Row]:
    report = regress.evaluate({"user1-adam": _doc()}, {"user1-adam": fresh})
    assert report.ok == (not report.failures)
    return list(report.failures)


def test_tolerance_is_k_times_nudge_spread_with_floors() -> None:
    doc = _doc()
    right, left = doc["arms"]["right"], doc["arms"]["left"]
    # Largest nudge deviation at iteration 2 is 0.2 N, so the band is k x 0.2 N ...
    assert right["spread"]["nudge"]["energy"][1] == pytest.approx(0.2)
    assert right["tolerance"]["energy"][1] == pytest.approx(regress.K_SPREAD * 0.2)
    # ... and at iteration 4 k x 0.02 N is below the floor.
    assert right["tolerance"]["energy"][3] == regress.ENERGY_FLOOR
    # The seed runs are kept as the trial-to-trial scale, not used for the band.
    assert right["spread"]["seeds"]["energy"][1] == pytest.approx(0.3)
    # Nudges that reproduce exactly leave the floors.
    assert left["tolerance"]["energy"] == [regress.ENERGY_FLOOR] * 2
    assert right["tolerance"]["error_final"] == regress.SCALARS["error_final"][1]
    assert right["tolerance"]["iterations"] == 0
    assert doc["command"] == regress.COMMAND and "mujoco" in doc["versions"]
    assert doc["machine"] == machine()


def test_notes_name_other_versions_and_another_machine() -> None:
    doc = _doc()
    assert regress.version_notes({"a": doc}) == []
    other = {**doc, "versions": {**doc["versions"], "mujoco": "3.0.0"}}
    (note,) = regress.version_notes({"a": other})
    assert note.startswith("note: a was made with other versions: mujoco 3.0.0 -> ")
    elsewhere = {**doc, "machine": {"cpu": "Other CPU", "simd": ["avx512f"], "blas": []}}
    (note,) = regress.version_notes({"a": elsewhere})
    assert "a was made on another machine (Other CPU, avx512f, ;" in note
    assert "not a change of machine" in note
    # An OpenMP runtime listed by an older file (loaded or not, it is the same machine).
    with_openmp = {
        **doc,
        "machine": {**doc["machine"], "blas": [*doc["machine"]["blas"], "openmp ?"]},
    }
    assert regress.version_notes({"a": with_openmp}) == []
    unknown = {k: v for k, v in doc.items() if k != "machine"}
    assert regress.version_notes({"a": unknown}) == ["note: a does not say which machine made it"]


def test_a_nan_in_a_nudged_run_is_a_boundary_not_a_floor() -> None:
    gold = _arm("right", [12.0, 6.0])
    nan_run = _arm("right", [math.nan, 6.0])
    for runs in ([nan_run, _arm("right", [12.5, 6.0])], [_arm("right", [12.5, 6.0]), nan_run]):
        spread = regress.measure_spread(gold, runs)
        assert math.isnan(spread["energy"][0])
    b = regress.Baseline(user="user1", optimiser="adam")
    nudged = _summary([math.nan, 6.0, 2.5, 0.8], [3.0, 0.0])
    doc = regress.build_baseline(b, regress.baseline_config(b), GOLDEN, {"nudge:a": nudged})
    assert regress.boundary_reasons(doc) == [
        "right: a nudged run or the golden run has a value that is not finite"
    ]


def test_identical_passes() -> None:
    report = regress.evaluate({"user1-adam": _doc()}, {"user1-adam": copy.deepcopy(GOLDEN)})
    assert report.ok
    assert "OK" in report.text


def test_within_band_passes() -> None:
    assert not _failures(_summary([12.15, 6.3, 2.5, 0.8], [3.04, 0.0]))


def test_energy_outside_band_fails_and_names_it() -> None:
    fresh = _summary([12.0, 6.0, 4.0, 0.8], [3.0, 0.0])
    [bad] = _failures(fresh)
    assert (bad.baseline, bad.arm, bad.quantity) == ("user1-adam", "right", "energy it 3 (N)")
    report = regress.evaluate({"user1-adam": _doc()}, {"user1-adam": fresh})
    assert "user1-adam right energy it 3 (N)" in report.text
    assert "FAIL" in report.text
    assert regress.COMMAND in report.text


def test_different_iteration_count_and_curve_length_fail() -> None:
    bad = _failures(_summary([12.0, 6.0, 2.5], [3.0, 0.0]))
    quantities = {(r.arm, r.quantity) for r in bad}
    assert ("right", "iterations") in quantities
    assert ("right", "energy curve length") in quantities
    assert ("right", "energy it 4 (N)") in quantities


def test_an_arm_on_one_side_only_fails() -> None:
    doc = _doc()
    del doc["arms"]["left"]
    report = regress.evaluate({"user1-adam": doc}, {"user1-adam": copy.deepcopy(GOLDEN)})
    assert [(r.arm, r.quantity, r.golden) for r in report.failures] == [("left", "arm", "missing")]
    fresh = copy.deepcopy(GOLDEN)
    fresh["arms"].pop()
    assert [(r.arm, r.quantity, r.fresh) for r in _failures(fresh)] == [("left", "arm", "missing")]


def test_longer_curve_fails_even_when_count_agrees() -> None:
    fresh = _summary([12.0, 6.0, 2.5, 0.8], [3.0, 0.0])
    fresh["arms"][1]["energies"] = [3.0, 0.0, 0.0]
    assert {r.quantity for r in _failures(fresh)} >= {"energy curve length", "energy it 3 (N)"}


def test_termination_and_scalars_are_compared() -> None:
    fresh = _summary([12.0, 6.0, 2.5, 0.8], [3.0, 0.0])
    fresh["arms"][0]["termination"] = "safety_abort"
    fresh["arms"][1]["peak_wrist"] = 9.0
    fresh["arms"][1]["error_final"] = 0.2
    bad = {(r.arm, r.quantity) for r in _failures(fresh)}
    assert bad == {
        ("right", "termination"),
        ("left", "peak wrist F (N)"),
        ("left", "final error (m)"),
    }


def test_changed_config_default_is_named() -> None:
    b = regress.BASELINES[0]
    doc = _doc()
    rows = regress.compare(doc, GOLDEN, config=replace(regress.baseline_config(b), t_max=7))
    assert [r.quantity for r in rows if not r.ok] == ["config.t_max"]


def _write(dir_: Path, doc: Any, name: str = "user1-adam") -> Path:
    path = dir_ / f"{name}.json"
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return path


def test_round_trip_through_a_file(tmp_path: Path) -> None:
    _write(tmp_path, _doc())
    docs = regress.load_baselines(tmp_path, ["user1-adam"])
    assert regress.evaluate(docs, {"user1-adam": GOLDEN}).ok


OTHER_MACHINE = {"cpu": "Other CPU", "simd": ["avx2"], "blas": ["openblas Haswell"]}


def test_this_kind_of_machine_uses_its_own_golden_where_it_has_one(tmp_path: Path) -> None:
    elsewhere = {**_doc(), "machine": OTHER_MACHINE}
    _write(tmp_path, elsewhere)
    (note,) = regress.version_notes(regress.load_baselines(tmp_path, ["user1-adam"]))
    assert "made on another machine" in note and "--this-machine" in note
    # This machine's own golden, with another curve: it is the one compared.
    own_dir = tmp_path / regress.MACHINES / regress.machine_folder(machine())
    own_dir.mkdir(parents=True)
    own = _doc(_summary([12.0, 6.0, 4.0], [3.0, 0.0]))
    _write(own_dir, own)
    docs = regress.load_baselines(tmp_path, ["user1-adam"])
    assert docs["user1-adam"]["arms"]["right"]["golden"]["energies"] == [12.0, 6.0, 4.0]
    (note,) = regress.version_notes(docs)
    assert "own golden (machines/" in note
    assert regress.evaluate(docs, {"user1-adam": _summary([12.0, 6.0, 4.0], [3.0, 0.0])}).ok
    assert not regress.evaluate(docs, {"user1-adam": GOLDEN}).ok
    # A file in this machine's folder that another machine made is refused, not trusted.
    _write(own_dir, {**own, "machine": OTHER_MACHINE})
    with pytest.raises(DatasetError, match="another kind of machine than its folder") as info:
        regress.load_baselines(tmp_path, ["user1-adam"])
    assert "--this-machine" in str(info.value)
    # Folder names are stable and tell kinds apart.
    assert regress.machine_folder(OTHER_MACHINE) == regress.machine_folder(dict(OTHER_MACHINE))
    assert regress.machine_folder(OTHER_MACHINE).startswith("avx2-openblas-haswell-")
    assert regress.machine_folder({**OTHER_MACHINE, "simd": []}) != regress.machine_folder(
        OTHER_MACHINE
    )


def test_a_host_naming_its_cpu_otherwise_shares_its_kinds_goldens(tmp_path: Path) -> None:
    # One Intel Xeon named itself with its clock and one without; their baselines were the
    # same bit for bit. The kind is what decides rounding (SIMD, BLAS), not the name.
    here = machine()
    renamed = {**here, "cpu": f"{here['cpu']} @ 9.99GHz"}
    assert regress.machine_folder(renamed) == regress.machine_folder(here)
    own_dir = tmp_path / regress.MACHINES / regress.machine_folder(here)
    own_dir.mkdir(parents=True)
    _write(tmp_path, {**_doc(), "machine": OTHER_MACHINE})
    _write(own_dir, {**_doc(_summary([12.0, 6.0, 4.0], [3.0, 0.0])), "machine": renamed})
    docs = regress.load_baselines(tmp_path, ["user1-adam"])
    assert docs["user1-adam"]["arms"]["right"]["golden"]["energies"] == [12.0, 6.0, 4.0]
    (note,) = regress.version_notes(docs)
    assert f"own golden (machines/{own_dir.name}/user1-adam.json, made on {renamed['cpu']})" in note
    # Another BLAS kernel is another kind, whatever the CPU is called.
    other_blas = {**here, "blas": ["openblas Zen"]}
    assert regress.machine_folder(other_blas) != regress.machine_folder(here)


def test_update_deletes_other_machines_goldens_and_this_machine_touches_only_its_own(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def generate(chosen: Any, out_dir: Path, *args: Any) -> list[Path]:  # no physics
        out_dir.mkdir(parents=True, exist_ok=True)
        return [_write(out_dir, _doc(), b.name) for b in chosen]

    monkeypatch.setattr(regress, "_generate", generate)
    stale = tmp_path / regress.MACHINES / "other-cpu-0" / "user1-adam.json"
    kept = stale.with_name("user4-adam.json")
    stale.parent.mkdir(parents=True)
    stale.write_text("{}")
    kept.write_text("{}")
    regress.update(tmp_path, names=["user1-adam"], this_machine=True)
    own = tmp_path / regress.MACHINES / regress.machine_folder(machine()) / "user1-adam.json"
    assert own.is_file() and stale.is_file() and not (tmp_path / "user1-adam.json").exists()
    regress.update(tmp_path, names=["user1-adam"])
    assert (tmp_path / "user1-adam.json").is_file()
    assert not stale.exists() and not own.exists()  # made with the physics just replaced
    assert kept.is_file()  # not regenerated, so not stale


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("{not json", "not readable as JSON"),
        ("[1, 2]", "top level"),
        ({"format": "something/0"}, "format"),
        ("drop-arms", "missing key 'arms'"),
        ("drop-energy-band", "arms.right"),
        ("short-band", "arms.right"),
    ],
)
def test_malformed_file_raises_dataset_error(tmp_path: Path, content: Any, message: str) -> None:
    doc = _doc()
    if content == "drop-arms":
        del doc["arms"]
        content = doc
    elif content == "drop-energy-band":
        del doc["arms"]["right"]["tolerance"]["energy"]
        content = doc
    elif content == "short-band":
        doc["arms"]["right"]["tolerance"]["energy"].pop()
        content = doc
    path = _write(tmp_path, content)
    with pytest.raises(DatasetError, match=message) as info:
        regress.load_baselines(tmp_path, ["user1-adam"])
    assert str(path) in str(info.value)
    assert "regenerate the baselines with `dressing-sim regress update`" in str(info.value)


def test_a_broken_added_baseline_is_not_sent_to_update(tmp_path: Path) -> None:
    # update cannot rebuild an added baseline: its definition is the broken file itself.
    (tmp_path / "user2-mine.json").write_text("{not json")
    with pytest.raises(DatasetError) as info:
        regress.baselines_in(tmp_path)
    assert "user2-mine.json: not readable as JSON" in str(info.value)
    assert "delete the file, or add it again with `dressing-sim regress add`" in str(info.value)
    assert "regress update" not in str(info.value)


def test_missing_folder_or_file_raises_dataset_error(tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match="baseline folder not found"):
        regress.check(tmp_path / "nowhere", out=tmp_path / "out")
    with pytest.raises(DatasetError, match=re.escape("user1-adam.json: baseline file not found")):
        regress.check(tmp_path, out=tmp_path / "out", names=["user1-adam"])


def test_bad_jobs_is_refused_before_anything_is_written(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as err:
        regress.check(out=tmp_path / "out", names=["user1-adam"], jobs=-1)
    assert err.value.field == "jobs"
    with pytest.raises(ConfigError) as err:
        regress.add(regress.Baseline(user="user2", optimiser="adam"), tmp_path / "b", jobs=-1)
    assert err.value.field == "jobs"
    assert list(tmp_path.iterdir()) == []


def test_plot_is_written(tmp_path: Path) -> None:
    fresh = _summary([12.0, 6.0, 4.0], [3.0, 0.0])
    path = regress.plot_curves({"user1-adam": _doc()}, {"user1-adam": fresh}, tmp_path / "p.png")
    assert path.stat().st_size > 1000
    assert [p.name for p in tmp_path.iterdir()] == ["p.png"]  # written by rename, none left over


def test_committed_baselines_are_well_formed() -> None:
    """The files in experiments/baselines/ load and match the configs the code builds."""
    docs = regress.load_baselines()
    assert set(docs) == set(regress.BASELINE_NAMES)
    for b in regress.BASELINES:
        doc = docs[b.name]
        rows = regress.compare(doc, {"arms": []}, config=regress.baseline_config(b))
        stale = [r.quantity for r in rows if r.quantity.startswith("config.")]
        assert not stale, f"{b.name}: config changed ({stale}); run `{regress.COMMAND}`"
        assert {"python", "mujoco", "numpy"} <= set(doc["versions"])
        assert {"cpu", "simd"} <= set(doc["machine"])
        assert doc["command"] == regress.COMMAND
    # Other kinds of machine's own goldens: each loads, is of a baseline that exists, has the
    # config the code builds, and was made on the kind of machine its folder names.
    for path in sorted((regress.BASELINE_DIR / regress.MACHINES).glob("*/*.json")):
        doc = regress.load_baseline(path)
        assert path.stem in regress.BASELINE_NAMES, path
        assert regress.machine_folder(doc["machine"]) == path.parent.name, path
        b = regress.BASELINES[regress.BASELINE_NAMES.index(path.stem)]
        rows = regress.compare(doc, {"arms": []}, config=regress.baseline_config(b))
        assert not [r for r in rows if r.quantity.startswith("config.")], path


# ------------------------------------------------------------------------------ real physics

PHYSICS_BASELINE = "user1-adam"
RESISTING_BASELINE = "user6-adam-low8cm-seed1"
"""W0 8 cm below the arm: its golden curve has a resistance, so tau_f decides it."""
STALE = f"are the golden curves stale? run `{regress.COMMAND}`"


def _heavier_jacket(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make the jacket heavier (0.4 -> 0.6 kg, the top of the valid range) in every scene
    built in this process.

    Measured on user1 (2026-12-17): the right arm's wrist reading before the tare moves
    10.57 -> 13.13 N (band 0.25 N) and its peak after the tare 2.66 -> 3.06 N (band 0.39 N).
    A 3x fold stiffness once moved the peak only 0.03 N, so stiffness was no reliable
    witness."""
    original = compose.SceneOptions.jacket_options

    def heavier(self: compose.SceneOptions) -> JacketOptions:
        opts = original(self)
        # The far end of the valid range [0.3, 0.6] kg from the default.
        return replace(opts, mass=0.6 if opts.mass <= 0.45 else 0.3)

    monkeypatch.setattr(compose.SceneOptions, "jacket_options", heavier)


@pytest.mark.slow
def test_check_passes_unchanged_and_fails_with_a_heavier_jacket(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    names = [PHYSICS_BASELINE]
    report = regress.check(out=tmp_path / "same", names=names, jobs=1)
    assert report.ok, f"{STALE}\n{report.text}"
    assert report.plot is not None and report.plot.stat().st_size > 1000
    assert report.json_path is not None and json.loads(report.json_path.read_text())["ok"]
    _heavier_jacket(monkeypatch)  # jobs=1: the trial runs in this process, patched
    heavy = regress.check(out=tmp_path / "heavy", names=names, jobs=1)
    assert not heavy.ok, heavy.text
    assert "REGRESSION" in heavy.text and PHYSICS_BASELINE in heavy.text


@pytest.mark.slow
def test_check_fails_with_a_force_threshold_above_the_resistance(tmp_path: Path) -> None:
    doc = regress.load_baselines(names=[RESISTING_BASELINE])[RESISTING_BASELINE]
    right = doc["arms"]["right"]["golden"]
    # tau_f only decides which forces count as resistance: the golden run must have one.
    assert any(e > 0 for e in right["energies"])
    # Above the golden run's largest windowed force nothing can be detected. (A lower tau_f,
    # 3.5 N, was tried first: the resistance arrives as a step past both, the trial is the
    # same bit for bit, so it is no witness.)
    above = right["peak_wrist"] + 0.5

    def raised(config: TrialConfig) -> TrialConfig:
        # tau_f must stay under the warn tier, which only records snags; lift it alongside.
        warn = max(config.safety.warn, above + 1.0)
        return replace(
            config,
            force=replace(config.force, threshold=above),
            safety=replace(config.safety, warn=warn),
        )

    report = regress.check(out=tmp_path, names=[RESISTING_BASELINE], jobs=1, config_override=raised)
    assert not report.ok, report.text
    assert not any(r.quantity.startswith("config.") for r in report.failures)


@pytest.mark.slow
def test_the_signed_baseline_fails_with_the_papers_vector(tmp_path: Path) -> None:
    """user6-adam-low10cm-signed guards --direction signed: with the paper's vector the same
    trial runs to t_max instead of converging (experiments/baselines/README.md)."""

    def paper(config: TrialConfig) -> TrialConfig:
        return replace(config, force=replace(config.force, direction="change"))

    name = "user6-adam-low10cm-signed"
    report = regress.check(out=tmp_path, names=[name], jobs=1, config_override=paper)
    assert not report.ok, report.text
    failed = {r.quantity for r in report.failures}
    assert {"termination", "iterations"} <= failed, report.text


def test_machine_does_not_depend_on_what_is_loaded() -> None:
    """The same process, before and after scikit-learn (which loads an OpenMP runtime)."""
    code = (
        "from dressing_sim.provenance import machine\n"
        "before = machine()\n"
        "import sklearn.ensemble  # noqa: F401\n"
        "after = machine()\n"
        "print(before == after, any('openmp' in b for b in after.get('blas', [])))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True", "False"]
