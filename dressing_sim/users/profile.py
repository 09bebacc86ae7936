"""User profiles: body, seat, stiffness, reach and preferred dressing trajectory, in TOML.

The file format is documented in ``assets/users/README.md``; the six built-in users live
there as ``user1.toml`` ... ``user6.toml``. Files hold angles in degrees, Python holds radians.
``UserProfile.to_dict`` gives the file-shaped dict (degrees) and ``from_dict`` reads one, so
``load_profile(save_profile(p))`` returns a profile equal to ``p`` whenever its angles came
from degrees, as in every file, built-in and random user. An angle set in radians in Python
may have no decimal degree value that converts back to it exactly; it comes back 1 ulp off
(the worst of 20 000 random angles).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import statistics
import sys
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from dressing_sim._checks import integer, is_real
from dressing_sim.errors import ConfigError, InvalidName
from dressing_sim.scene.human import ARM_JOINTS, SIDES, HumanBody
from dressing_sim.users._fields import (
    deg,
    fmt_deg,
    number,
    numbers_list,
    pair,
    prefixed,
    with_source,
)
from dressing_sim.users.trajectory import ArmTrajectory, ReachRange

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - the project runs on 3.11; pyproject pins tomli for 3.10
    import tomli as tomllib

#: Folder of the built-in profiles.
USERS_DIR = Path(__file__).resolve().parents[2] / "assets" / "users"
#: Names of the built-in users (files ``assets/users/<name>.toml``).
USER_NAMES: tuple[str, ...] = tuple(f"user{i}" for i in range(1, 7))

#: Fraction of body mass in one upper arm, as in ``HumanBody.from_stature`` (Winter 2009);
#: used only to infer the body mass of a profile built without one.
_UPPER_ARM_MASS_FRACTION = 0.028
_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")
_TOP_KEYS = ("user", "body", "reach", "trajectory")
_USER_KEYS = ("name", "description")
_BODY_FIELDS = tuple(f.name for f in dataclasses.fields(HumanBody))
#: Body keys in the file: stature and mass feed HumanBody.from_stature, the rest override it.
_BODY_KEYS = ("stature", "mass", *(f for f in _BODY_FIELDS if f != "stature"))
#: Body keys always written (placement and compliance), the rest only where they differ
#: from what stature and mass give.
_BODY_ALWAYS = (
    "x",
    "y",
    "seat_height",
    "shoulder_stiffness",
    "elbow_stiffness",
    "wrist_stiffness",
)
_RANGE_FIELDS = tuple(f"{j}_range" for j in ARM_JOINTS)
_ANGLE_FIELDS = ("yaw",)


@dataclass(frozen=True, kw_only=True)
class UserProfile:
    """One person: body, how they resist, where their hand reaches, how their arms move.

    ``reach`` and ``trajectory`` map each side ("right", "left") to a :class:`ReachRange`
    and an :class:`ArmTrajectory`; every reach range lies within the body's joint range.
    """

    name: str
    """Identifier (letters, digits, ``_.-``; at most 64 characters), e.g. "user3"."""
    description: str
    """One line for people: who this user is and how they move."""
    body: HumanBody
    """Anthropometry, seat placement, stiffness and joint ranges."""
    reach: Mapping[str, ReachRange]
    """side -> the joint box the hand moves around in (rad)."""
    trajectory: Mapping[str, ArmTrajectory]
    """side -> preferred dressing trajectory (offsets in rad from the start pose)."""
    mass: float | None = None
    """Body mass (kg) that ``body`` was scaled from (HumanBody keeps only segment masses).
    None: inferred from the upper-arm mass with Winter's fraction (0.028), to 0.1 kg."""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME_RE.fullmatch(self.name):
            raise ConfigError(
                "user.name",
                f"must be 1-64 letters, digits, '_', '.' or '-', starting with a letter or "
                f"digit; got {self.name!r}",
            )
        if not isinstance(self.description, str):
            raise ConfigError("user.description", f"must be a string; got {self.description!r}")
        try:
            self.description.encode("utf-8")  # a lone surrogate has no place in a TOML file
        except UnicodeEncodeError:
            raise ConfigError(
                "user.description", f"must be valid Unicode text; got {self.description!r}"
            ) from None
        if not isinstance(self.body, HumanBody):
            raise ConfigError("body", f"must be a HumanBody; got {type(self.body).__name__}")
        mass = self.mass
        if mass is None:
            mass = round(self.body.upper_arm_mass / _UPPER_ARM_MASS_FRACTION, 1)
        mass = number("body.mass", mass, "kg")
        if not 40.0 <= mass <= 150.0:
            raise ConfigError("body.mass", f"must be in [40, 150] kg; got {mass!r}")
        object.__setattr__(self, "mass", mass)
        for field, cls in (("reach", ReachRange), ("trajectory", ArmTrajectory)):
            value = getattr(self, field)
            if not isinstance(value, Mapping):
                raise ConfigError(field, f"must map each side to a {cls.__name__}; got {value!r}")
            for side in value:
                if side not in SIDES:
                    raise InvalidName(field, str(side), SIDES)
            for side in SIDES:
                if side not in value:
                    raise ConfigError(f"{field}.{side}", f"missing: each side needs a {field}")
                if not isinstance(value[side], cls):
                    raise ConfigError(
                        f"{field}.{side}",
                        f"must be a {cls.__name__}; got {type(value[side]).__name__}",
                    )
            object.__setattr__(self, field, MappingProxyType({s: value[s] for s in SIDES}))
        for side in SIDES:
            for joint, (lo, hi) in self.reach[side].ranges.items():
                jlo, jhi = self.body.joint_range(joint)
                if lo < jlo or hi > jhi:
                    raise ConfigError(
                        f"reach.{side}.{joint}",
                        f"must lie within the body's {joint}_range "
                        f"[{fmt_deg(jlo)}, {fmt_deg(jhi)}]; got [{fmt_deg(lo)}, {fmt_deg(hi)}]",
                    )

    def arm_pose(self, side: str, start: Mapping[str, float], s: float) -> dict[str, float]:
        """Joint angles (rad) of one arm at dressing progress ``s`` in [0, 1] (clipped).

        ``start`` (rad; joints not given are 0) plus the trajectory's offsets at ``s``, each
        clipped into the body's joint range.
        """
        if side not in SIDES:
            raise InvalidName("side", side, SIDES)
        for joint in start:
            if joint not in ARM_JOINTS:
                raise InvalidName("start", str(joint), ARM_JOINTS)
        offsets = self.trajectory[side].at(s)
        pose = {}
        for joint in ARM_JOINTS:
            lo, hi = self.body.joint_range(joint)
            angle = number(f"start.{joint}", start.get(joint, 0.0), "rad") + offsets[joint]
            pose[joint] = min(max(angle, lo), hi)
        return pose

    def to_dict(self) -> dict[str, Any]:
        """The file-shaped dict (tables as in the TOML file, angles in degrees)."""
        return {
            "user": {"name": self.name, "description": self.description},
            "body": _body_to_dict(self.body, float(self.mass or 0.0)),
            "reach": {
                side: {j: [deg(lo), deg(hi)] for j, (lo, hi) in _ordered(self.reach[side].ranges)}
                for side in SIDES
            },
            "trajectory": {side: _trajectory_to_dict(self.trajectory[side]) for side in SIDES},
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], *, source: str = "<dict>") -> UserProfile:
        """Read a file-shaped dict; errors name the dotted field and say ``(in <source>)``."""
        try:
            return _from_dict(d)
        except ConfigError as err:
            raise with_source(err, source) from None


def _ordered(mapping: Mapping[str, Any]) -> list[tuple[str, Any]]:
    """Items in ``ARM_JOINTS`` order, so files are written the same way every time."""
    return [(j, mapping[j]) for j in ARM_JOINTS if j in mapping]


def _body_to_dict(body: HumanBody, mass: float) -> dict[str, Any]:
    scaled = HumanBody.from_stature(body.stature, mass, seat_height=body.seat_height)
    out: dict[str, Any] = {"stature": body.stature, "mass": mass}
    for name in _BODY_FIELDS:
        value = getattr(body, name)
        if name == "stature" or (name not in _BODY_ALWAYS and value == getattr(scaled, name)):
            continue
        if name in _RANGE_FIELDS:
            out[name] = [deg(value[0]), deg(value[1])]
        elif name in _ANGLE_FIELDS:
            out[name] = deg(value)
        else:
            out[name] = float(value)
    return out


def _trajectory_to_dict(traj: ArmTrajectory) -> dict[str, list[float]]:
    out = {"progress": list(traj.progress)}
    out.update({j: [deg(v) for v in values] for j, values in _ordered(traj.offsets)})
    return out


def _table(d: Mapping[str, Any], key: str, path: str, valid: tuple[str, ...]) -> dict[str, Any]:
    """A required sub-table with only ``valid`` keys."""
    if key not in d:
        raise ConfigError(path, "missing: this table is required")
    table = d[key]
    if not isinstance(table, Mapping):
        raise ConfigError(path, f"must be a table; got {table!r}")
    _check_keys(table, path, valid)
    return dict(table)


def _check_keys(table: Mapping[str, Any], path: str, valid: tuple[str, ...]) -> None:
    for key in table:
        if key not in valid:
            raise InvalidName(f"{path}.{key}" if path else str(key), str(key), valid)


def _from_dict(d: Mapping[str, Any]) -> UserProfile:
    if not isinstance(d, Mapping):
        raise ConfigError("profile", f"must be a table; got {type(d).__name__}")
    _check_keys(d, "", _TOP_KEYS)
    user = _table(d, "user", "user", _USER_KEYS)
    if "name" not in user:
        raise ConfigError("user.name", "missing: every profile needs a name")
    if not isinstance(user["name"], str):
        raise ConfigError("user.name", f"must be a string; got {user['name']!r}")
    description = user.get("description", "")
    if not isinstance(description, str):
        raise ConfigError("user.description", f"must be a string; got {description!r}")
    body, mass = _body_from_dict(_table(d, "body", "body", _BODY_KEYS))
    reach_table = _table(d, "reach", "reach", SIDES)
    traj_table = _table(d, "trajectory", "trajectory", SIDES)
    reach: dict[str, ReachRange] = {}
    trajectory: dict[str, ArmTrajectory] = {}
    for side in SIDES:
        reach[side] = _reach_from_dict(_table(reach_table, side, f"reach.{side}", ARM_JOINTS), side)
        keys = ("progress", *ARM_JOINTS)
        trajectory[side] = _trajectory_from_dict(
            _table(traj_table, side, f"trajectory.{side}", keys), side
        )
    return UserProfile(
        name=user["name"],
        description=description,
        body=body,
        reach=reach,
        trajectory=trajectory,
        mass=mass,
    )


def _body_from_dict(table: dict[str, Any]) -> tuple[HumanBody, float]:
    for key in ("stature", "mass"):
        if key not in table:
            raise ConfigError(f"body.{key}", "missing: stature (m) and mass (kg) are required")
    stature = number("body.stature", table.pop("stature"), "m")
    mass = number("body.mass", table.pop("mass"), "kg")
    overrides: dict[str, Any] = {}
    for key, value in table.items():
        path = f"body.{key}"
        if key in _RANGE_FIELDS:
            lo, hi = pair(path, value, "deg")
            if not -180.0 <= lo <= 0.0 <= hi <= 180.0 or lo == hi:
                raise ConfigError(
                    path,
                    f"must be [lo, hi] deg with -180 <= lo <= 0 <= hi <= 180 and lo < hi "
                    f"(the zero pose must be inside); got {value!r}",
                )
            overrides[key] = (math.radians(lo), math.radians(hi))
        elif key in _ANGLE_FIELDS:
            angle = number(path, value, "deg")
            if abs(angle) > 360.0:
                raise ConfigError(path, f"must be in [-360, 360] deg; got {value!r}")
            overrides[key] = math.radians(angle)
        else:
            overrides[key] = number(path, value)
    with prefixed("body"):
        body = HumanBody.from_stature(stature, mass, **overrides)
    return body, mass


def _reach_from_dict(table: dict[str, Any], side: str) -> ReachRange:
    ranges = {}
    for joint, value in table.items():
        lo, hi = pair(f"reach.{side}.{joint}", value, "deg")
        ranges[joint] = (math.radians(lo), math.radians(hi))
    with prefixed(f"reach.{side}"):
        return ReachRange(ranges=ranges)


def _trajectory_from_dict(table: dict[str, Any], side: str) -> ArmTrajectory:
    path = f"trajectory.{side}"
    if "progress" not in table:
        raise ConfigError(f"{path}.progress", "missing: the knots (0 ... 1) are required")
    progress = numbers_list(f"{path}.progress", table.pop("progress"))
    offsets = {
        joint: tuple(math.radians(v) for v in numbers_list(f"{path}.{joint}", value, "deg"))
        for joint, value in table.items()
    }
    with prefixed(path):
        return ArmTrajectory(progress=progress, offsets=offsets)


# --- TOML text -------------------------------------------------------------------------------

_BODY_UNITS = {
    f.name: (
        "deg"
        if f.name in (*_RANGE_FIELDS, *_ANGLE_FIELDS)
        else str(f.metadata.get("unit", "")).replace("·", "*")
    )
    for f in dataclasses.fields(HumanBody)
}
_BODY_UNITS["mass"] = "kg"
_TABLE_COMMENTS = {
    "body": "SI units (m, kg, N*m/rad, N*m*s/rad), angles in degrees",
    "reach": "[lo, hi] joint angles (deg) the hand moves around in",
    "trajectory": "offsets (deg) from the start pose at each progress knot",
}


def _toml_value(value: Any) -> str:
    if isinstance(value, str):
        # A JSON string is a valid TOML basic string (same escapes, \uXXXX included), once
        # DEL is escaped too: JSON allows it raw, TOML does not.
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if is_real(value) and math.isfinite(float(value)):
        return repr(float(value))  # shortest repr round-trips exactly; "1e-05" is valid TOML
    raise ConfigError("profile", f"cannot write {value!r} to TOML")


def format_profile(profile: UserProfile) -> str:
    """The profile as TOML text (what :func:`save_profile` writes)."""
    d = profile.to_dict()
    lines = [
        f"# dressing_sim user profile {profile.name!r}; format: assets/users/README.md",
        "",
        "[user]",
    ]
    lines += [f"{k} = {_toml_value(v)}" for k, v in d["user"].items()]
    lines += ["", f"[body]  # {_TABLE_COMMENTS['body']}"]
    for key, value in d["body"].items():
        unit = _BODY_UNITS.get(key, "")
        comment = f"  # {unit}" if unit and unit != "(dimensionless)" else ""
        lines.append(f"{key} = {_toml_value(value)}{comment}")
    for table in ("reach", "trajectory"):
        for side in SIDES:
            lines += ["", f"[{table}.{side}]  # {_TABLE_COMMENTS[table]}"]
            lines += [f"{k} = {_toml_value(v)}" for k, v in d[table][side].items()]
    return "\n".join(lines) + "\n"


def load_profile(path: str | os.PathLike[str]) -> UserProfile:
    """Read a TOML profile; a missing or malformed file raises ConfigError("user_file", ...)."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except (OSError, UnicodeDecodeError) as err:
        reason = err.strerror if isinstance(err, OSError) else str(err)
        raise ConfigError("user_file", f"cannot read {str(path)!r}: {reason or err}") from None
    try:
        d = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError("user_file", f"{str(path)!r} is not valid TOML: {err}") from None
    return UserProfile.from_dict(d, source=path.name)


def save_profile(profile: UserProfile, path: str | os.PathLike[str]) -> None:
    """Write the profile as TOML, atomically (a temporary file beside ``path``, then rename).

    Raises:
        ConfigError: ``profile`` is not a UserProfile.
        OSError: ``path`` cannot be written (the caller knows which option named it).
    """
    if not isinstance(profile, UserProfile):
        raise ConfigError("profile", f"must be a UserProfile; got {type(profile).__name__}")
    path = Path(path)
    text = format_profile(profile)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; profiles are for sharing
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


# --- built-in and random users ---------------------------------------------------------------


@cache
def builtin_user(name: str) -> UserProfile:
    """One of ``USER_NAMES``, read from ``assets/users/<name>.toml`` (profiles are immutable)."""
    if name not in USER_NAMES:
        raise InvalidName("user", name, USER_NAMES)
    return load_profile(USERS_DIR / f"{name}.toml")


def default_start_pose(profile: UserProfile, side: str) -> dict[str, float]:
    """Centre of the side's reach range (rad, all ``ARM_JOINTS``): the start without vision."""
    if side not in SIDES:
        raise InvalidName("side", side, SIDES)
    return profile.reach[side].centre()


#: British adults 19-65 (Pheasant & Haslegrave, Bodyspace, 3rd ed. 2006, table 10.1):
#: stature mean/SD (m) and body mass mean/SD (kg, approximate). Segment lengths, radii and
#: shoulder width then follow from ``HumanBody.from_stature`` (see assets/users/README.md).
POPULATION: Mapping[str, Mapping[str, tuple[float, float]]] = MappingProxyType(
    {
        "man": MappingProxyType({"stature": (1.740, 0.070), "mass": (75.0, 12.0)}),
        "woman": MappingProxyType({"stature": (1.610, 0.062), "mass": (62.5, 11.0)}),
    }
)
#: Percentiles sampled for random users (5th to 95th).
PERCENTILE_RANGE = (5.0, 95.0)
#: Correlation of the mass percentile with the stature percentile (approximate).
_SIZE_CORRELATION = 0.5


MAX_SEED = 2**63 - 1
"""Largest seed of a random user."""


def random_user(seed: int) -> UserProfile:
    """A random user from a seed, named ``random<seed>``; the same seed gives the same user.

    Sex is drawn 50/50; the stature percentile uniformly in 5-95 (British adults, see
    ``POPULATION``); the mass percentile is correlated with it (r = 0.5)
    and kept within 5-95. Placement, stiffness, reach and trajectory are drawn uniformly in
    the bounds listed in ``assets/users/README.md``. Angles are drawn in whole tenths of a
    degree and lengths in millimetres so the TOML file is exact and readable.
    """
    # Bounded so that the name random<seed> stays within a name's 64 characters.
    integer("seed", seed, 0, MAX_SEED)
    rng = np.random.default_rng(int(seed))
    normal = statistics.NormalDist()
    z_lo, z_hi = (normal.inv_cdf(p / 100.0) for p in PERCENTILE_RANGE)
    sex = "woman" if rng.random() < 0.5 else "man"
    pop = POPULATION[sex]
    z = normal.inv_cdf(rng.uniform(*PERCENTILE_RANGE) / 100.0)

    def correlated() -> float:
        r = _SIZE_CORRELATION
        return float(np.clip(r * z + math.sqrt(1.0 - r * r) * rng.normal(), z_lo, z_hi))

    def at(key: str, zz: float) -> float:
        mean, sd = pop[key]
        return mean + zz * sd

    def uniform(lo: float, hi: float, step: float) -> float:
        return round(float(rng.uniform(lo, hi)) / step) * step

    def angle(lo_deg: float, hi_deg: float) -> float:
        return math.radians(round(uniform(lo_deg, hi_deg, 0.1), 1))

    stature = round(at("stature", z), 3)
    mass = round(at("mass", correlated()), 1)
    shoulder_stiffness = round(uniform(15.0, 60.0, 0.5), 1)
    body = HumanBody.from_stature(
        stature,
        mass,
        x=round(uniform(0.75, 0.85, 0.005), 3),
        y=round(uniform(-0.03, 0.03, 0.005), 3),
        seat_height=round(uniform(0.42, 0.48, 0.005), 3),
        shoulder_stiffness=shoulder_stiffness,
        elbow_stiffness=round(shoulder_stiffness * uniform(0.4, 0.6, 0.05), 1),
        wrist_stiffness=round(uniform(2.0, 5.0, 0.5), 1),
    )
    reach: dict[str, ReachRange] = {}
    trajectory: dict[str, ArmTrajectory] = {}
    for side in SIDES:
        reach[side] = ReachRange(
            ranges={
                "shoulder_flex": (angle(-60.0, -40.0), angle(-30.0, -20.0)),
                "shoulder_abd": (angle(5.0, 15.0), angle(25.0, 40.0)),
                "elbow_flex": (angle(0.0, 10.0), angle(25.0, 45.0)),
            }
        )
        # Knots at 0, a, b, 1; each joint moves to its final offset with a random share done
        # by each knot, so trajectories range from "early" to "late" movers.
        a = round(uniform(0.2, 0.45, 0.05), 2)
        b = round(uniform(0.55, 0.8, 0.05), 2)
        offsets = {}
        for joint, (lo, hi) in (
            ("shoulder_flex", (0.0, 35.0)),
            ("shoulder_abd", (-15.0, 10.0)),
            ("elbow_flex", (0.0, 50.0)),
        ):
            final = round(uniform(lo, hi, 0.1), 1)
            f1 = uniform(0.1, 0.6, 0.05)
            f2 = uniform(f1, 1.0, 0.05)
            values = (0.0, round(final * f1, 1), round(final * f2, 1), final)
            offsets[joint] = tuple(math.radians(v) for v in values)
        trajectory[side] = ArmTrajectory(progress=(0.0, a, b, 1.0), offsets=offsets)
    percentile = 100.0 * normal.cdf(z)
    return UserProfile(
        name=f"random{int(seed)}",
        description=f"random {sex}, stature {percentile:.0f}th percentile (seed {int(seed)})",
        body=body,
        reach=reach,
        trajectory=trajectory,
        mass=mass,
    )
