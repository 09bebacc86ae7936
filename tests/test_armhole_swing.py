"""experiments/armhole_swing.py: where the held armhole rests after the approach, and its swing."""

from __future__ import annotations

import math
from types import ModuleType

import numpy as np
import pytest
from experiment_scripts import load_experiment

from dressing_sim.dressing.trial import TrialConfig, run_trial
from dressing_sim.users import builtin_user


@pytest.fixture(scope="module")
def sw() -> ModuleType:
    return load_experiment("armhole_swing")


def test_swing_of_a_sine_is_its_mean_half_range_and_period(sw: ModuleType) -> None:
    t = np.arange(400) / 100.0  # 4 s at 100 Hz: four whole periods of 1 s
    s = sw.swing(-0.03 + 0.012 * np.sin(2 * np.pi * t + 0.3), 100.0)
    assert s.rest == pytest.approx(-0.03, abs=1e-12)
    assert s.early == pytest.approx(0.012, rel=1e-3)
    assert s.late == pytest.approx(0.012, rel=1e-3)
    assert s.period == pytest.approx(1.0, abs=0.01)
    # A decaying swing is smaller at the end; a still armhole has no period.
    decaying = sw.swing(0.012 * np.exp(-t / 2.0) * np.sin(2 * np.pi * t / 1.3), 100.0)
    assert decaying.late < 0.5 * decaying.early
    # Crossings fall on whole samples, and a decaying swing's mean is off its centre line.
    assert decaying.period == pytest.approx(1.3, abs=0.03)
    assert math.isnan(sw.swing(np.full(50, 0.01), 100.0).period)


def test_the_hold_starts_where_the_trial_measured_the_armhole(sw: ModuleType) -> None:
    # Same perception and approach as a trial, so the first reading is the record's to_aim.
    config = TrialConfig(jacket="coarse", perception="truth", t_max=1)
    record = run_trial(builtin_user("user1"), config)
    held = sw.hold_after_approach("user1", config, 0.3)
    assert held.at_tare == record["arms"][0]["armhole_start"]["to_aim"]
    assert held.contacts >= 0 and math.isfinite(held.swing.rest)


def test_a_trial_without_a_start_is_reported_not_raised(sw: ModuleType) -> None:
    # No start of user5's is inside the reach with a 0.3 m approach (as in test_dressing).
    fields = {"jacket": "coarse", "perception": "truth", "approach": 0.3}
    assert sw._job(("user5", 0, fields, 0.1)) == sw.Ended("user5", 0, "unreachable")


def test_facing_of_a_loop_in_a_known_plane(sw: ModuleType) -> None:
    # A circle in the vertical plane whose normal is 30 degrees from +x; the upper arm
    # (elbow -> shoulder) runs along +x and rises, so only its horizontal part counts.
    n = np.array([np.cos(np.radians(30)), np.sin(np.radians(30)), 0.0])
    e1, e2 = np.array([-n[1], n[0], 0.0]), np.array([0.0, 0.0, 1.0])
    t = np.linspace(0, 2 * np.pi, 18, endpoint=False)
    loop = 0.1 * (np.outer(np.cos(t), e1) + np.outer(np.sin(t), e2)) + [0.5, -0.2, 0.9]
    w0 = np.array([[0.4, -0.2, 0.6], [0.5, -0.2, 0.8], [0.8, -0.2, 1.1]])
    f = sw.facing(loop, w0)
    assert f.to_arm == pytest.approx(30.0, abs=1e-6)
    assert f.to_grip == pytest.approx(30.0, abs=1e-6)
    # Squared to an arm along the normal itself, the loop faces it; a normal's sign is moot.
    w0[2, :2] = w0[1, :2] - 0.3 * n[:2]
    assert sw.facing(loop, w0).to_arm == pytest.approx(0.0, abs=1e-5)  # acos near 1
    assert sw.facing(loop[::-1], w0).to_grip == pytest.approx(30.0, abs=1e-6)


def test_report_medians_split_by_whether_the_armhole_ended_on(sw: ModuleType) -> None:
    def held(user: str, at_tare: float, rest: float, arm: float) -> object:
        swing = sw.Swing(rest, 0.01, 0.008, 1.3)
        return sw.Held(user, 0, at_tare, swing, 0, sw.Facing(arm, 30.0))

    rows = [
        held("user1", 0.01, 0.0, 10.0),
        held("user2", -0.03, -0.01, 35.0),
        held("user3", -0.05, -0.02, 39.0),
    ]
    rows.append(sw.Ended("user4", 0, "perception_failed"))
    on = {("user1", 0): True, ("user2", 0): False, ("user3", 0): False}
    text = sw.report(rows, on)
    assert "| user4 | 0 | ended before the hold: perception_failed |" in text
    assert "| user2 | 0 | -3.0 | -1.0 | 1.0 / 0.8 | 1.30 | 0 | 35.0 / 30.0 | no |" in text
    assert "ended on   ( 1)     +1.0    +0.0    +1.0                  10.0   30.0" in text
    assert "ended off  ( 2)     -4.0    -1.5    -2.5                  37.0   30.0" in text
    assert "medians" not in sw.report(rows, None)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--hold", "0"], "hold: must be a finite number above 0 s"),
        (["--users", "ghost"], "user: unknown value 'ghost'"),
        (["--approach-rise", "0.5"], "approach_rise"),
    ],
)
def test_bad_input_exits_2_naming_the_field(
    sw: ModuleType, argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_:
        sw.main(argv)
    assert exit_.value.code == 2
    assert needle in capsys.readouterr().err
