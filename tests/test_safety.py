"""Safety monitor: tiers, ISO hard fails per region, validation and the event record."""

from __future__ import annotations

import math

import pytest

from dressing_sim.errors import ConfigError, InvalidName, SimulationUnstable
from dressing_sim.sensing.safety import (
    ISO_QUASI_STATIC,
    SEGMENT_REGION,
    SafetyConfig,
    SafetyMonitor,
    Tier,
    region_of,
)


def _monitor() -> SafetyMonitor:
    return SafetyMonitor(SafetyConfig())


@pytest.mark.parametrize(
    ("windowed", "tier"),
    [
        (0.0, Tier.OK),
        (5.0, Tier.OK),
        (5.01, Tier.TRIGGER),
        (-6.0, Tier.TRIGGER),
        (15.0, Tier.TRIGGER),
        (15.01, Tier.WARN),
        (35.0, Tier.WARN),
        (35.01, Tier.ABORT),
        (-40.0, Tier.ABORT),
    ],
)
def test_windowed_tier_boundaries(windowed: float, tier: Tier) -> None:
    assert _monitor().check(windowed, {}) is tier


def test_person_force_aborts_above_abort_level() -> None:
    m = _monitor()
    assert m.check(0.0, {"forearm": 35.0}) is Tier.OK
    assert m.check(0.0, {"forearm": 35.5}) is Tier.ABORT
    assert m.events[-1].part == "forearm" and m.events[-1].value == 35.5


def test_an_abort_reports_the_larger_of_the_wrist_and_the_person() -> None:
    m = _monitor()
    assert m.check(36.0, {"right_upper_arm": 60.0, "right_forearm": 40.0}) is Tier.ABORT
    assert (m.events[-1].part, m.events[-1].value) == ("right_upper_arm", 60.0)
    assert m.check(-50.0, {"right_upper_arm": 40.0}) is Tier.ABORT
    assert (m.events[-1].part, m.events[-1].value) == (None, 50.0)


@pytest.mark.parametrize("part", sorted(SEGMENT_REGION))
def test_hard_fail_at_each_region_limit(part: str) -> None:
    limit = ISO_QUASI_STATIC[SEGMENT_REGION[part]]
    m = _monitor()
    assert m.check(0.0, {part: limit - 1e-6}) is Tier.ABORT
    assert m.check(0.0, {f"right_{part}": limit}) is Tier.HARD_FAIL
    assert m.worst is Tier.HARD_FAIL
    assert m.events[-1].part == f"right_{part}"


def test_iso_table_values() -> None:
    assert ISO_QUASI_STATIC["face"] == 65.0
    assert ISO_QUASI_STATIC["lower arm and wrist"] == 160.0
    assert region_of("left_upper_arm") == "upper arm and elbow"
    assert region_of("head") == "face"


def test_worst_part_wins_and_events_recorded() -> None:
    m = _monitor()
    assert m.check(3.0, {"hand": 1.0}) is Tier.OK
    assert m.check(20.0, {"torso": 2.0}) is Tier.WARN
    assert m.check(40.0, {"head": 70.0, "torso": 50.0}) is Tier.HARD_FAIL
    assert m.check(6.0, {}) is Tier.TRIGGER
    assert [(e.sample, e.tier, e.part) for e in m.events] == [
        (1, Tier.WARN, None),
        (2, Tier.HARD_FAIL, "head"),
    ]
    assert m.events[0].value == 20.0 and m.events[1].value == 70.0
    index, tier, value, part = m.events[1]  # events unpack as plain tuples
    assert (index, tier, value, part) == (2, Tier.HARD_FAIL, 70.0, "head")
    assert m.peak_person_force == {"hand": 1.0, "torso": 50.0, "head": 70.0}
    assert m.peak_windowed_force == 40.0
    assert m.worst is Tier.HARD_FAIL and m.count == 4
    m.reset()
    assert m.events == [] and m.worst is Tier.OK and m.peak_person_force == {}


def test_tier_values_are_strings_and_ordered() -> None:
    assert [t.value for t in Tier] == ["ok", "trigger", "warn", "abort", "hard_fail"]
    assert [t.severity for t in Tier] == [0, 1, 2, 3, 4]


def test_bad_inputs() -> None:
    m = _monitor()
    with pytest.raises(InvalidName) as info:
        m.check(0.0, {"elbow": 1.0})
    assert info.value.field == "person_forces"
    with pytest.raises(ConfigError, match="person_forces"):
        m.check(0.0, {"hand": -1.0})
    with pytest.raises(SimulationUnstable):
        m.check(math.nan, {})
    with pytest.raises(SimulationUnstable):
        m.check(0.0, {"hand": math.inf})


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"warn": 0.0}, "warn"),
        ({"warn": math.nan}, "warn"),
        ({"abort": 10.0}, "abort"),
        ({"abort": 15.0}, "abort"),
        ({"abort": 70.0}, "abort"),
        ({"abort": math.inf}, "abort"),
    ],
)
def test_config_validation(kwargs: dict[str, float], field: str) -> None:
    with pytest.raises(ConfigError) as info:
        SafetyConfig(**kwargs)
    assert info.value.field == field


def test_trigger_validation() -> None:
    with pytest.raises(ConfigError) as info:
        SafetyMonitor(SafetyConfig(), trigger=15.0)
    assert info.value.field == "trigger"
    with pytest.raises(ConfigError):
        SafetyMonitor(SafetyConfig(), trigger=-1.0)
