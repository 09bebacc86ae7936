"""Invariants every dressing trial record must keep, for tests that run a trial."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from dressing_sim.dressing.trial import TrialConfig, path_error

TERMINATIONS = (
    "converged",
    "t_max",
    "safety_abort",
    "unstable",
    "unreachable",
    "perception_failed",
    "waypoint_limit",
)


def check_record(rec: dict[str, Any], config: TrialConfig) -> int:
    """Assert the record's invariants; the number of detections they were checked on.

    Callers whose trial must resist assert that number is above 0, so that the checks on
    detections are not vacuous.
    """
    assert [a["side"] for a in rec["arms"]] == ["right", "left"]
    # Table II's iterations are the trial's, both arms together, as the paper counts them.
    assert rec["iterations"] == sum(a["iterations"] for a in rec["arms"])
    detections = 0
    for arm in rec["arms"]:
        paths = [np.array(p) for p in arm["paths"]]
        for p in paths:  # the hand and shoulder waypoints never move
            assert np.array_equal(p[0], paths[0][0])
            assert np.array_equal(p[-1], paths[0][-1])
        for t, energy in enumerate(arm["energies"], start=1):
            total = sum(d["magnitude"] for d in arm["detections"] if d["iteration"] == t)
            assert energy == pytest.approx(total, rel=1e-12, abs=1e-12)
        assert arm["iterations"] <= config.t_max
        assert len(arm["energies"]) == arm["iterations"]
        for d in arm["detections"]:
            assert d["magnitude"] > config.force.threshold
            assert 1 <= d["iteration"] <= arm["iterations"] + 1
        detections += len(arm["detections"])
        # Every termination: an abort keeps the detections of the iteration it cut short.
        sources = arm["resistance_sources"]
        assert all(set(s) == {"cloth", "robot"} and min(s.values()) >= 0.0 for s in sources)
        assert len(sources) == len(arm["detections"])
        # The signed change each was detected on: |F| is the magnitude the energy adds.
        changes = arm["resistance_changes"]
        assert len(changes) == len(sources)
        for change, det in zip(changes, arm["detections"], strict=True):
            assert abs(change) == det["magnitude"]
        truth = np.array(arm["truth"])
        assert path_error(truth, truth)["max"] < 1e-6  # sqrt of rounding-level distances
        assert all(math.isfinite(v) for v in arm["peak_person"].values())
        # A mean over ticks never exceeds the largest tick, part by part.
        assert arm["peak_person_sustained"].keys() == arm["peak_person"].keys()
        for part, sustained in arm["peak_person_sustained"].items():
            assert 0.0 <= sustained <= arm["peak_person"][part]
        # Only an abort backs off, and the peaks count what backing off pressed.
        backoff = arm["peak_person_backoff"]
        assert not backoff or arm["termination"] == "safety_abort"
        for part, force in backoff.items():
            assert 0.0 <= force <= arm["peak_person"][part]
        # The retreat's summary exists exactly when the peaks have back-off ticks, and its
        # last tick is one of them.
        retreat = arm["backoff"]
        assert bool(retreat) == bool(backoff)
        if retreat:
            assert retreat["person_end"].keys() == backoff.keys()
            for part, force in retreat["person_end"].items():
                assert 0.0 <= force <= backoff[part]
            assert 0.0 < retreat["commanded"] <= config.rig.backoff + 1e-12
            assert retreat["ticks"] >= 1
            # Some tick above the abort tier exactly when the largest back-off tick is.
            above_tier = max(backoff.values()) > config.safety.abort
            assert (retreat["above_abort"] > 0) == above_tier
            assert retreat["above_abort"] <= retreat["ticks"]
            assert min(retreat["travel"], retreat["lag_start"], retreat["lag_end"]) >= 0.0
            for key in ("sources_start", "sources_end"):
                assert retreat[key].keys() == {"cloth", "robot"}
                assert min(retreat[key].values()) >= 0.0
        check_tracking(arm, config.resistance_point)
        # Measured when the approach ends, so present for every arm the optimiser ran, and
        # its two parts add up to the whole.
        start = arm["armhole_start"]
        assert bool(start) or not arm["optimised"]
        if start:
            assert start.keys() == {"to_hand", "aim_to_hand", "to_aim", "across_hand"}
            assert all(math.isfinite(v) for v in start.values())
            assert start["across_hand"] >= 0.0
            assert start["to_hand"] == pytest.approx(start["aim_to_hand"] + start["to_aim"])
    assert rec["peak_person_force_sustained"] <= rec["peak_person_force"]
    assert rec["energy"] == pytest.approx(sum(sum(a["energies"]) for a in rec["arms"]))
    assert rec["termination"] in TERMINATIONS
    return detections


def check_tracking(arm: dict[str, Any], resistance_point: str = "target") -> None:
    """The gripper-lag summary against itself and the detections it covers."""
    tracking = arm["tracking"]
    assert tracking.keys() == {"watched", "unwatched"}
    for phase in tracking.values():
        if phase["ticks"] == 0:
            assert all(v == 0.0 for k, v in phase.items() if k != "ticks")
            continue
        for key in ("lag", "ik", "servo", "behind"):
            assert phase[f"{key}_median"] <= phase[f"{key}_p90"] <= phase[f"{key}_max"]
        assert phase["lag_median"] >= 0.0 and phase["ik_median"] >= 0.0
        assert phase["servo_median"] >= 0.0
        # Tick by tick: the component along the motion is at most the distance, and the
        # distance at most its two parts (so the largest at most the largest parts').
        for q in ("median", "p90", "max"):
            assert phase[f"behind_{q}"] <= phase[f"lag_{q}"]
        assert phase["lag_max"] <= phase["ik_max"] + phase["servo_max"] + 1e-12
    # Each resistance is one of the watched ticks: its gripper trailed its point by no more
    # than the largest watched lag.
    grippers = arm["resistance_grippers"]
    assert len(grippers) == len(arm["detections"])
    watched = tracking["watched"]
    assert not grippers or watched["ticks"] > 0
    for gripper, det in zip(grippers, arm["detections"], strict=True):
        lag = float(np.linalg.norm(np.array(det["point"]) - np.array(gripper)))
        assert lag <= watched["lag_max"] + 1e-12
        if resistance_point == "gripper":
            assert det["point"] == gripper
