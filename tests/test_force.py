"""Force pipeline: windowed differences, tare, noise, signs and frames (synthetic signals)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dressing_sim.errors import ConfigError, SimulationUnstable
from dressing_sim.sensing.force import (
    NOISE_LEVEL,
    ForceConfig,
    ForcePipeline,
    to_world,
)

WEIGHT = np.array([0.0, 0.0, 9.0])  # static load: gripper + jacket hanging (N, up)


def _tared(config: ForceConfig | None = None) -> ForcePipeline:
    pipe = ForcePipeline(config or ForceConfig())
    pipe.tare(np.tile(WEIGHT, (50, 1)))
    return pipe


def test_step_triggers_at_first_sample_after_step() -> None:
    pipe = _tared()
    for _ in range(30):
        assert not pipe.update(WEIGHT).resistance
    s = pipe.update(WEIGHT + np.array([10.0, 0.0, 0.0]))
    # A 10 N step is detected at once (|F| = 10 > 5), well within one window.
    assert s.resistance and s.index == 30
    assert s.F == pytest.approx(10.0)
    # The held load stops being a *change* N samples later.
    later = [pipe.update(WEIGHT + np.array([10.0, 0.0, 0.0])) for _ in range(20)]
    assert [x.resistance for x in later[:14]] == [True] * 14
    assert not any(x.resistance for x in later[14:])


def test_step_right_after_tare_is_detected() -> None:
    pipe = _tared()
    s = pipe.update(WEIGHT + np.array([0.0, 6.0, 0.0]))
    assert s.index == 0 and s.resistance and s.F == pytest.approx(6.0)


def test_slow_ramp_never_triggers() -> None:
    pipe = _tared()
    t = np.arange(1000) / 100.0  # 10 s at 100 Hz
    out = pipe.update_many(WEIGHT + np.outer(2.0 * t, [1.0, 0.0, 0.0]))
    assert not out["resistance"].any()
    # 2 N/s over 15 samples changes f by 0.3 N.
    assert pipe.peak_F == pytest.approx(0.3, abs=1e-9)
    assert pipe.peak_f == pytest.approx(2.0 * t[-1])


def _noise_triggers(level: float) -> int:
    pipe = ForcePipeline(ForceConfig(noise_std=level, noise_seed=7))
    pipe.tare(np.tile(WEIGHT, (100, 1)))
    out = pipe.update_many(np.tile(WEIGHT, (200_000, 1)))
    return int(out["resistance"].sum())


def test_documented_noise_never_triggers_but_four_times_does() -> None:
    assert _noise_triggers(NOISE_LEVEL) == 0
    assert _noise_triggers(4.0 * NOISE_LEVEL) > 0


def test_upward_push_gives_downward_g() -> None:
    # The arm pushes the gripper up by 8 N: the parent carries less, the reading's z drops.
    pipe = _tared()
    s = pipe.update(WEIGHT - np.array([0.0, 0.0, 8.0]))
    np.testing.assert_allclose(s.g, [0.0, 0.0, -8.0])
    assert s.F_axes[2] < 0 and s.resistance
    external = -s.g
    assert external[2] > 0


def test_to_world_rotation() -> None:
    # Site rotated +90 degrees about world z: site x = world y, site y = -world x.
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    v_sensor = np.array([2.0, 0.0, 1.0])
    np.testing.assert_allclose(to_world(v_sensor, rot), [0.0, 2.0, 1.0])
    np.testing.assert_allclose(to_world(v_sensor, rot.reshape(9)), [0.0, 2.0, 1.0])
    # Through the pipeline: tare and push in the sensor frame, compare in the world frame.
    pipe = ForcePipeline(ForceConfig())
    weight_sensor = rot.T @ WEIGHT
    pipe.tare(to_world(weight_sensor, rot))
    s = pipe.update(to_world(weight_sensor + np.array([0.0, -7.0, 0.0]), rot))
    np.testing.assert_allclose(s.g, [7.0, 0.0, 0.0], atol=1e-12)
    with pytest.raises(ConfigError, match="site_xmat"):
        to_world(v_sensor, np.eye(2))


def test_window_one() -> None:
    pipe = ForcePipeline(ForceConfig(window=1))
    seq = [[0, 0, 1.0], [0, 0, 3.0], [0, 0, 3.0], [0, 0, 9.5]]
    F = [pipe.update(np.array(r)).F for r in seq]
    assert F == pytest.approx([1.0, 2.0, 0.0, 6.5])
    assert [x for x in pipe.history["resistance"]] == [False, False, False, True]


def test_hand_computed_window_three() -> None:
    pipe = ForcePipeline(ForceConfig(window=3, threshold=4.0))
    pipe.tare([1.0, 1.0, 1.0])
    readings = np.array(
        [[1, 1, 1], [4, 5, 1], [1, 1, 1], [1, 1, 7], [1, 1, 1], [1, 1, 1]], dtype=float
    )
    out = pipe.update_many(readings)
    # tared g and f = |g|: 0, (3,4,0)->5, 0, (0,0,6)->6, 0, 0.
    f = [0.0, 5.0, 0.0, 6.0, 0.0, 0.0]
    np.testing.assert_allclose(out["f"], f)
    # F(t) = sum of the last 3 differences = f(t) - f(t-3), zero before the first sample.
    expected_F = [0 - 0, 5 - 0, 0 - 0, 6 - 0, 0 - 5, 0 - 0]
    diffs = np.diff([0.0, *f])
    explicit = [sum(diffs[max(0, t - 2) : t + 1]) for t in range(6)]
    np.testing.assert_allclose(out["F"], expected_F)
    np.testing.assert_allclose(out["F"], explicit)
    np.testing.assert_allclose(out["F_axes"][3], [0.0, 0.0, 6.0])
    np.testing.assert_allclose(out["F_axes"][4], [-3.0, -4.0, 0.0])
    assert out["resistance"].tolist() == [False, True, False, True, True, False]
    assert pipe.peak_F == 6.0 and pipe.peak_f == 6.0


def test_tare_resets_window_and_index() -> None:
    pipe = _tared()
    for _ in range(5):
        pipe.update(WEIGHT + np.array([0.0, 0.0, 2.0]))
    pipe.tare(WEIGHT + np.array([0.0, 0.0, 2.0]))
    assert pipe.count == 0 and pipe.peak_F == 0.0
    s = pipe.update(WEIGHT + np.array([0.0, 0.0, 2.0]))
    assert s.index == 0 and s.F == 0.0 and s.f == 0.0
    assert len(pipe.history["f"]) == 1


def test_deterministic_and_batch_equals_single() -> None:
    cfg = ForceConfig(noise_std=NOISE_LEVEL, noise_seed=3)
    rng = np.random.default_rng(11)
    signal = WEIGHT + rng.normal(0.0, 2.0, size=(300, 3))
    a, b = ForcePipeline(cfg), ForcePipeline(cfg)
    a.tare(np.tile(WEIGHT, (20, 1)))
    b.tare(np.tile(WEIGHT, (20, 1)))
    singles = [a.update(r) for r in signal]
    batch = b.update_many(signal)
    assert np.array_equal(np.array([s.F for s in singles]), batch["F"])
    assert np.array_equal(np.array([s.g for s in singles]), batch["g"])
    assert np.array_equal(a.history["reading"], batch["reading"])
    c = ForcePipeline(cfg)
    c.tare(np.tile(WEIGHT, (20, 1)))
    assert np.array_equal(c.update_many(signal)["F_axes"], batch["F_axes"])
    # The noise reached the readings and the tare.
    assert not np.array_equal(batch["reading"], signal)
    assert not np.array_equal(a.tare_value, WEIGHT)


def test_non_finite_reading_raises_unstable() -> None:
    pipe = _tared()
    with pytest.raises(SimulationUnstable, match="not finite"):
        pipe.update(np.array([0.0, math.nan, 0.0]))
    with pytest.raises(ConfigError, match="reading"):
        pipe.update(np.zeros(4))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"window": 0}, "window"),
        ({"window": 2.5}, "window"),
        ({"threshold": math.nan}, "threshold"),
        ({"threshold": -1.0}, "threshold"),
        ({"threshold": 0.0}, "threshold"),
        ({"rate_hz": 0.5}, "rate_hz"),
        ({"noise_std": -0.1}, "noise_std"),
        ({"noise_std": math.inf}, "noise_std"),
        ({"noise_seed": -1}, "noise_seed"),
    ],
)
def test_config_errors_name_the_field(kwargs: dict[str, float], field: str) -> None:
    with pytest.raises(ConfigError) as info:
        ForceConfig(**kwargs)  # type: ignore[arg-type]
    assert info.value.field == field
    assert field in str(info.value)


def test_restart_on_a_sample_ignores_a_load_already_there() -> None:
    # The cloth rests on the arm: 8 N more than at the tare, held. A new watched motion
    # restarted on the latest sample sees no change; restarted on the tared zero it would
    # take the held load for a step at its first sample.
    load = WEIGHT + np.array([0.0, 0.0, 8.0])
    pipe = _tared()
    last = [pipe.update(load) for _ in range(30)][-1]
    pipe.restart(last)
    held = [pipe.update(load) for _ in range(20)]
    assert not any(s.resistance for s in held)
    assert max(abs(s.F) for s in held) < 1e-12
    grown = pipe.update(load + np.array([0.0, 0.0, 6.0]))
    assert grown.resistance and grown.F == pytest.approx(6.0)
    np.testing.assert_allclose(grown.F_axes, [0.0, 0.0, 6.0], atol=1e-12)
    pipe.restart(None)
    assert pipe.update(load).resistance  # against the tared zero, 8 N > 5 N
    np.testing.assert_allclose(pipe.tare_value, WEIGHT)  # restarting keeps the tare


@pytest.mark.parametrize(("detect", "drop_counts"), [("both", True), ("rising", False)])
def test_detect_mode_decides_whether_a_drop_counts(detect: str, drop_counts: bool) -> None:
    config = ForceConfig(detect=detect)
    pipe = _tared(config)
    loaded = WEIGHT + np.array([0.0, 0.0, 10.0])
    last = [pipe.update(loaded) for _ in range(30)][-1]
    pipe.restart(last)
    drop = pipe.update(WEIGHT)  # the load goes: F = -10 N
    assert drop.F == pytest.approx(-10.0)
    assert drop.resistance is drop_counts
    assert config.exceeds(drop.F) is drop_counts
    rise = pipe.update(loaded)  # and comes back: F = 0 over the window from the restart
    assert rise.F == pytest.approx(0.0, abs=1e-12) and not rise.resistance
    assert config.exceeds(6.0) and not config.exceeds(4.0)
    assert config.exceeds(-6.0) is drop_counts


def test_unknown_detect_mode_lists_the_valid_ones() -> None:
    with pytest.raises(ConfigError) as err:
        ForceConfig(detect="sideways")
    assert err.value.field == "detect" and "both" in str(err.value) and "rising" in str(err.value)


def test_a_signed_direction_turns_a_falling_force_back_to_the_load() -> None:
    # A load of 10 N pushing along +z comes on, then lets go: the rise's change points along
    # the load, the fall's against it; "signed" turns the fall's to point along it again.
    pipe = _tared(ForceConfig())
    loaded = WEIGHT + np.array([0.0, 0.0, 10.0])
    held = [pipe.update(loaded) for _ in range(30)]
    rise = held[0]
    pipe.restart(held[-1])
    fall = pipe.update(WEIGHT)
    assert rise.F > 0 and fall.F < 0
    change, signed = ForceConfig(), ForceConfig(direction="signed")
    np.testing.assert_array_equal(change.vector(rise.F, rise.F_axes), rise.F_axes)
    np.testing.assert_array_equal(signed.vector(rise.F, rise.F_axes), rise.F_axes)
    np.testing.assert_array_equal(change.vector(fall.F, fall.F_axes), fall.F_axes)
    np.testing.assert_array_equal(signed.vector(fall.F, fall.F_axes), -fall.F_axes)
    assert np.sign(signed.vector(fall.F, fall.F_axes)[2]) == np.sign(rise.F_axes[2])
    # A copy: the probe's vector is not the sample's array.
    assert signed.vector(rise.F, rise.F_axes) is not rise.F_axes


def test_unknown_direction_lists_the_valid_ones() -> None:
    with pytest.raises(ConfigError) as err:
        ForceConfig(direction="backwards")
    assert err.value.field == "direction"
    assert "change" in str(err.value) and "signed" in str(err.value)
