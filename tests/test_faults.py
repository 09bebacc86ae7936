"""Faults: each injected fault ends the arm's motion with a named reason, never a crash."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest
from record_checks import check_record

from dressing_sim.dressing.experiment import read_trials, run_trials
from dressing_sim.dressing.faults import FaultConfig
from dressing_sim.dressing.trial import TrialConfig, run_trial
from dressing_sim.errors import ConfigError, InvalidName
from dressing_sim.record.sink import NullSink
from dressing_sim.scene.compose import SceneOptions, build_scene
from dressing_sim.users import builtin_user

BASE = TrialConfig(jacket="coarse", perception="truth", t_max=1, settle=0.3)


def _arm(record: dict, side: str = "right") -> dict:
    return next(a for a in record["arms"] if a["side"] == side)


def test_nan_control_is_reported_as_unstable() -> None:
    rec = run_trial(
        builtin_user("user2"), dataclasses.replace(BASE, fault=FaultConfig(kind="nan_ctrl", at=0.2))
    )
    arm = _arm(rec)
    assert arm["termination"] == "unstable"
    assert "BADCTRL" in arm["message"] and "right_s0" in arm["message"]
    assert rec["arms"][1]["termination"] == "skipped"
    json.dumps(rec)  # the record stays JSON-clean (no NaN leaks into it)


def test_force_spike_aborts_and_backs_off() -> None:
    fault = FaultConfig(kind="force_spike", at=0.5, magnitude=120.0, duration=0.05)
    rec = run_trial(builtin_user("user2"), dataclasses.replace(BASE, fault=fault))
    arm = _arm(rec)
    assert arm["termination"] == "safety_abort"
    assert "windowed wrist force" in arm["message"]
    # At 0.5 s the arm is still approaching, before its tare: the monitor stops it on the
    # untared reading, and the record keeps the spike as the before-tare peak.
    assert arm["peak_wrist_before_tare"] > BASE.safety.abort
    assert arm["peak_wrist_windowed"] == 0.0


def test_stiff_cloth_diverges_and_names_the_cloth() -> None:
    fault = FaultConfig(kind="cloth_stiffness", at=0.2, magnitude=1e6)
    rec = run_trial(builtin_user("user2"), dataclasses.replace(BASE, fault=fault))
    arm = _arm(rec)
    assert arm["termination"] == "unstable"
    assert "jacket/cloth" in arm["message"]


def test_arm_jerk_is_caught_or_stays_safe() -> None:
    fault = FaultConfig(kind="arm_jerk", at=3.0, magnitude=5.0)
    profile = builtin_user("user2")
    scene = build_scene(profile.body, SceneOptions(jacket=BASE.jacket))
    gains = scene.model.actuator_gainprm.copy(), scene.model.actuator_biasprm.copy()
    rec = run_trial(profile, dataclasses.replace(BASE, fault=fault), scene=scene)
    # The fault stiffened the person's arm; the scene it was given is handed back as it came.
    assert np.array_equal(scene.model.actuator_gainprm, gains[0])
    assert np.array_equal(scene.model.actuator_biasprm, gains[1])
    arm = _arm(rec)
    # Either the monitor stops the motion, or nothing on the person exceeds the abort tier.
    if arm["termination"] != "safety_abort":
        assert max(arm["peak_person"].values()) <= BASE.safety.abort
    assert arm["termination"] != "unstable"


def test_experiment_goes_on_after_a_failed_trial(tmp_path: Path) -> None:
    bad = dataclasses.replace(BASE, fault=FaultConfig(kind="nan_ctrl", at=0.2))
    records = run_trials([builtin_user("user2")], [bad], 2, tmp_path)
    assert len(records) == 2 == len(read_trials(tmp_path / "trials.jsonl"))
    assert all(_arm(r)["termination"] == "unstable" for r in records)


def test_fault_config_errors() -> None:
    with pytest.raises(InvalidName):
        FaultConfig(kind="meteor")
    with pytest.raises(ConfigError):
        FaultConfig(kind="nan_ctrl", at=float("nan"))


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_random_users_stay_finite_in_range_and_safe(seed: int) -> None:
    from dressing_sim.sensing.safety import ISO_QUASI_STATIC, region_of
    from dressing_sim.users import random_user

    profile = random_user(seed)
    scene = build_scene(profile.body, SceneOptions(jacket="coarse"))
    rec = run_trial(profile, BASE, scene=scene)
    m, d = scene.model, scene.data
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    limited = np.flatnonzero(m.jnt_limited)
    q = d.qpos[m.jnt_qposadr[limited]]
    lo, hi = m.jnt_range[limited, 0], m.jnt_range[limited, 1]
    assert np.all(q >= lo - 0.05) and np.all(q <= hi + 0.05)  # soft limits: a few degrees
    for arm in rec["arms"]:
        for part, force in arm["peak_person"].items():
            assert force < ISO_QUASI_STATIC[region_of(part)]
            if arm["termination"] != "safety_abort":
                assert force <= BASE.safety.abort


def test_an_abort_after_a_detection_keeps_the_detection() -> None:
    # user6 from 10 cm below its arm (seed 0, Adam) first reads above tau_f about 10.1 s into
    # the trial and meets five resistances in iteration 1 (27 N); the push comes after the
    # first. (From 8 cm the first resistance, near 5 N, is met on one kind of machine and
    # not on another.)
    config = TrialConfig(
        jacket="coarse",
        perception="truth",
        t_max=1,
        w0_offset=0.10,
        fault=FaultConfig(kind="force_spike", at=10.6, magnitude=120.0),
    )

    class Detections(NullSink):
        def __init__(self) -> None:
            self.iteration: int | None = None
            self.logged: list[tuple[int | None, float]] = []

        def set_time(self, *, iteration: int | None = None, **_: object) -> None:
            if iteration is not None:
                self.iteration = iteration

        def log_detection(self, point: object, force: object, magnitude: float) -> None:
            self.logged.append((self.iteration, magnitude))

    sink = Detections()
    rec = run_trial(builtin_user("user6"), config, sink=sink)
    arm = _arm(rec)
    assert arm["termination"] == "safety_abort"
    assert arm["iterations"] == 0 and arm["energies"] == []
    kept = arm["detections"]
    assert kept and {d["iteration"] for d in kept} == {1}
    assert check_record(rec, config) == len(kept)
    assert len(arm["resistance_sources"]) == len(arm["resistance_changes"]) == len(kept)
    # The first is a growing force: the cloth pressing as the path runs below the arm.
    assert arm["resistance_changes"][0] == kept[0]["magnitude"] > 0
    # The recording shows them too, at the iteration they belong to.
    assert sink.logged == [(1, d["magnitude"]) for d in kept]
    # The message says what backing off pressed on the person, which the peaks include.
    backed = re.search(
        r"backing off, the force on the person peaked at ([0-9.]+) N \((\w+)\)", arm["message"]
    )
    assert backed is not None, arm["message"]
    force, part = float(backed.group(1)), backed.group(2)
    assert 0.0 < force <= round(arm["peak_person"][part], 1)
    # The record keeps it per part: the message names the most pressed.
    backoff = arm["peak_person_backoff"]
    assert max(backoff, key=lambda k: backoff[k]) == part
    assert f"{backoff[part]:.1f}" == backed.group(1)
    # And what the retreat did: one control step per tick along the commanded distance.
    retreat = arm["backoff"]
    steps = retreat["commanded"] / config.motion.step
    assert retreat["ticks"] - 1 < steps <= retreat["ticks"] + 1e-9
    assert retreat["person_end"][part] <= backoff[part]
    assert (retreat["above_abort"] > 0) == (backoff[part] > config.safety.abort)
