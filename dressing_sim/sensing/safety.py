"""Safety tiers for the force felt during dressing.

Two signals are checked at every force sample:

* the windowed force difference F of the gripper (:mod:`dressing_sim.sensing.force`),
  against the comfort tiers: trigger (> 5 N, the paper's resistance rule), warn (> 15 N,
  a possible snag) and abort (> 35 N, stop and back off);
* the contact force on each body part of the person (N, magnitude of the net cloth or
  robot force on that part), against the same abort level and against the part's
  ISO/TS 15066:2016 Annex A quasi-static limit (hard fail: must never happen).

The abort and warn levels follow Rafiq et al. 2025 (human-human dressing: up to 15 N
normal, 15-35 N possible snag, above 35 N hazardous); the ISO limits are injury limits,
far above comfort.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import NamedTuple

from dressing_sim._checks import real
from dressing_sim.errors import ConfigError, InvalidName, SimulationUnstable

#: ISO/TS 15066:2016 Annex A quasi-static contact force limits per body region (N).
ISO_QUASI_STATIC: Mapping[str, float] = MappingProxyType(
    {
        "hand and fingers": 140.0,
        "lower arm and wrist": 160.0,
        "upper arm and elbow": 150.0,
        "back and shoulders": 210.0,
        "chest": 140.0,
        "neck": 150.0,
        "face": 65.0,
        # Not in safety.md's table; ISO/TS 15066 Table A.2 gives lower legs 130 N and thighs
        # and knees 220 N. The legs are held to the stricter.
        "lower legs": 130.0,
    }
)

#: Person body part -> ISO body region. Side-qualified names ("right_forearm") map like
#: the bare part. The head (with the neck) is held to the face limit and the legs to the
#: lower legs' limit: the strictest that can apply to them.
SEGMENT_REGION: Mapping[str, str] = MappingProxyType(
    {
        "upper_arm": "upper arm and elbow",
        "forearm": "lower arm and wrist",
        "hand": "hand and fingers",
        "torso": "back and shoulders",
        "head": "face",
        "legs": "lower legs",
    }
)

_SIDES = ("right_", "left_")


def region_of(part: str) -> str:
    """ISO region of a person body part ("forearm", "right_forearm", ...).

    Raises:
        InvalidName: the part is not a known body part.
    """
    bare = part
    for side in _SIDES:
        if part.startswith(side):
            bare = part[len(side) :]
            break
    if bare not in SEGMENT_REGION:
        valid = [*SEGMENT_REGION, *(f"{s}{p}" for s in _SIDES for p in SEGMENT_REGION)]
        raise InvalidName("person_forces", part, valid)
    return SEGMENT_REGION[bare]


class Tier(enum.Enum):
    """Safety tier of one check, in increasing severity."""

    OK = "ok"
    TRIGGER = "trigger"
    WARN = "warn"
    ABORT = "abort"
    HARD_FAIL = "hard_fail"

    @property
    def severity(self) -> int:
        """0 for OK up to 4 for HARD_FAIL."""
        return _SEVERITY[self]


_SEVERITY: dict[Tier, int] = {tier: i for i, tier in enumerate(Tier)}


class SafetyEvent(NamedTuple):
    """One check that reached WARN or above."""

    sample: int
    """Number of the check (0 for the first since construction or reset). Named ``sample``
    because a tuple's ``index`` is a method."""
    tier: Tier
    """The tier the check returned."""
    value: float
    """The force that set the tier (N): |windowed force| or the part's contact force."""
    part: str | None
    """The person body part, or None when the windowed gripper force set the tier."""


_LOWEST_ISO = min(ISO_QUASI_STATIC.values())


@dataclass(frozen=True, kw_only=True)
class SafetyConfig:
    """Force levels of the warn and abort tiers."""

    warn: float = 15.0
    """Windowed gripper force above which a snag warning is recorded (N); in (0, abort)."""
    abort: float = 35.0
    """Windowed gripper force, or contact force on any body part, above which the motion
    stops (N); in (warn, 65): below the lowest ISO limit (face, 65 N) so that a rising
    contact force aborts the motion before it can reach an injury limit."""

    def __post_init__(self) -> None:
        real("warn", self.warn, 0.0, unit="N", lo_open=True)
        real("abort", self.abort, self.warn, _LOWEST_ISO, "N", lo_open=True, hi_open=True)


class SafetyMonitor:
    """Classifies each force sample into a tier and keeps the record of a trial."""

    def __init__(self, config: SafetyConfig, trigger: float = 5.0) -> None:
        if not isinstance(config, SafetyConfig):
            raise ConfigError("config", f"must be a SafetyConfig; got {type(config).__name__}")
        self.config = config
        self.trigger = real("trigger", trigger, 0.0, config.warn, "N", lo_open=True, hi_open=True)
        self.reset()

    def reset(self) -> None:
        """Forget the events, peaks and worst tier (a new trial)."""
        self.events: list[SafetyEvent] = []
        self.peak_person_force: dict[str, float] = {}
        self.peak_windowed_force = 0.0
        self.worst = Tier.OK
        self._count = 0

    @property
    def count(self) -> int:
        """Number of checks since construction or the last reset."""
        return self._count

    def check(self, windowed_force: float, person_forces: Mapping[str, float]) -> Tier:
        """Tier of one sample; records WARN and above in :attr:`events`.

        ``windowed_force`` is the gripper's windowed force difference F (N, either sign);
        ``person_forces`` maps body parts ("forearm" or "right_forearm", ...) to the
        magnitude of the contact force on that part (N). HARD_FAIL when a part's force
        reaches its ISO limit; ABORT when |F| or a part's force exceeds ``abort``; WARN
        when |F| > ``warn``; TRIGGER when |F| > ``trigger``.

        Raises:
            SimulationUnstable: a force is not finite.
            ConfigError: a contact force is negative, or a part is unknown.
        """
        w = float(windowed_force)
        if not math.isfinite(w):
            raise SimulationUnstable(f"windowed force is not finite: {windowed_force!r}")
        tier, value, part = Tier.OK, abs(w), None
        if abs(w) > self.config.abort:
            tier = Tier.ABORT
        elif abs(w) > self.config.warn:
            tier = Tier.WARN
        elif abs(w) > self.trigger:
            tier = Tier.TRIGGER
        self.peak_windowed_force = max(self.peak_windowed_force, abs(w))

        for name, raw in person_forces.items():
            force = float(raw)
            if not math.isfinite(force):
                raise SimulationUnstable(f"contact force on {name!r} is not finite: {raw!r}")
            if force < 0.0:
                raise ConfigError("person_forces", f"{name!r} must be >= 0 N; got {raw!r}")
            region = region_of(name)
            self.peak_person_force[name] = max(self.peak_person_force.get(name, 0.0), force)
            if force >= ISO_QUASI_STATIC[region]:
                part_tier = Tier.HARD_FAIL
            elif force > self.config.abort:
                part_tier = Tier.ABORT
            else:
                continue
            # The worst part wins; between equal tiers the larger force is reported.
            if part_tier.severity > tier.severity or (part_tier is tier and force > value):
                tier, value, part = part_tier, force, name

        if tier.severity >= Tier.WARN.severity:
            self.events.append(SafetyEvent(self._count, tier, value, part))
        if tier.severity > self.worst.severity:
            self.worst = tier
        self._count += 1
        return tier
