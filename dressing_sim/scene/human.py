"""Seated person: body profile, MjSpec builder, arm pose helpers.

The person sits on a stool, static from the pelvis up to the head, with two compliant arms
(shoulder flexion/abduction/rotation, elbow flexion, wrist flexion/deviation). Each arm joint is
driven by a ``position`` actuator whose ``kp`` is the profile's stiffness, so later code moves the
arm along a preferred trajectory by writing ``ctrl`` and the arm yields to the cloth and the robot
in proportion to the force. The arm bodies carry ``gravcomp="1"``: the stiffness acts only against
external loads, not against the arm's own weight.

Person frame: origin on the floor under the midpoint of the two shoulder joints, ``x`` forward
(the way the person faces), ``y`` to the person's left, ``z`` up; ``HumanBody.yaw`` rotates it
about world ``z``. The right arm is at person-frame ``y < 0``.

Zero pose: both arms hang straight down beside the torso, palms facing the body, thumbs forward.
Joint signs (the same for both arms, mirrored where needed):

* ``shoulder_flex`` + = arm forward and up (flexion), - = arm backward (extension).
* ``shoulder_abd``  + = arm sideways away from the body (abduction), - = towards the midline.
* ``shoulder_rot``  + = internal rotation (a forearm bent 90° forward swings towards the belly).
* ``elbow_flex``    + = forearm forward and up (flexion); 0 = straight arm.
* ``wrist_flex``    + = palm flexion (fingers towards the body at the zero pose).
* ``wrist_dev``     + = radial deviation (fingers towards the thumb, forward at the zero pose).

The three shoulder hinges are applied in the order flex -> abd -> rot in the moving frame
(intrinsic Cardan angles); abduction at ±90° is the gimbal singularity of that sequence.

Everything is added to the caller's ``MjSpec`` under the prefix ``<name>/``; ``HumanHandles``
holds the names without that prefix. Run ``python -m dressing_sim.scene.human --out human.xml``
to write a standalone scene (floor, light, the person) for inspection.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from dressing_sim._checks import is_real, real
from dressing_sim.errors import ConfigError, InvalidName, ModelError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Sides in the order used everywhere; "right" is at person-frame y < 0.
SIDES: tuple[str, ...] = ("right", "left")
#: Arm joints of one side in kinematic order (joint and actuator names are "<side>_<joint>").
ARM_JOINTS: tuple[str, ...] = (
    "shoulder_flex",
    "shoulder_abd",
    "shoulder_rot",
    "elbow_flex",
    "wrist_flex",
    "wrist_dev",
)
#: Arm segments (bodies "<side>_<segment>").
SEGMENTS: tuple[str, ...] = ("upper_arm", "forearm", "hand")
#: Collision capsules per segment: several per limb so that a cloth touching it stays below
#: MuJoCo's cap of 50 contacts per geom pair.
CAPSULES_PER_SEGMENT: Mapping[str, int] = MappingProxyType(
    {"upper_arm": 3, "forearm": 3, "hand": 2}
)
#: Ground-truth sites per side ("<side>_<landmark>"): joint centres, hand centre and fingertip.
LANDMARKS: tuple[str, ...] = ("shoulder", "elbow", "wrist", "hand", "fingertip")
#: Static body parts (geoms of the person's base body).
STATIC_PARTS: tuple[str, ...] = ("torso", "head", "legs", "stool")
#: The static parts that are the person (the stool is not) and carry contact sensors.
SENSED_PARTS: tuple[str, ...] = ("torso", "head", "legs")

#: Visual geom group of the person (its geoms both collide and are rendered).
GEOM_GROUP = 2
#: Site group of the ground-truth sites (hidden in the default viewer and renderer).
SITE_GROUP = 4
#: ``contact`` sensor ``reduce`` code for "netforce" (what the XML parser stores for it).
_REDUCE_NETFORCE = 3
#: ``contact`` sensor ``data`` bits: the force only (3 values).
_FORCE_ONLY = 1 << int(mujoco.mjtConDataField.mjCONDATA_FORCE)
#: Gap kept between a hanging arm and the torso, thighs and stool at the zero pose (m).
_CLEARANCE = 0.01
#: Centre of mass of each segment from its proximal joint, as a fraction of its length
#: (Winter 2009, table 4.1; the hand value is placed at the palm, see assets/human/README.md).
_COM_FRACTION: Mapping[str, float] = MappingProxyType(
    {"upper_arm": 0.436, "forearm": 0.430, "hand": 0.40}
)
#: Radius of gyration about the centre of mass as a fraction of segment length (Winter 2009).
_GYRATION_FRACTION: Mapping[str, float] = MappingProxyType(
    {"upper_arm": 0.322, "forearm": 0.303, "hand": 0.297}
)
#: Where the palm capsule ends and the finger capsule starts, fraction of hand length.
_PALM_FRACTION = 0.55
_SKIN_RGBA = (0.87, 0.68, 0.56, 1.0)
_STOOL_RGBA = (0.45, 0.33, 0.22, 1.0)
_SITE_RGBA = (0.9, 0.1, 0.1, 1.0)


def _length(lo: float, hi: float, unit: str = "m") -> Any:
    """A required field validated to lie in [lo, hi] (its unit is used in error messages)."""
    return field(metadata={"bounds": (lo, hi), "unit": unit})


def _joint_range() -> Any:
    """A required (lo, hi) joint range in rad, containing 0 (the zero pose), within ±pi."""
    return field(metadata={"joint_range": True})


@dataclass(frozen=True, kw_only=True)
class HumanBody:
    """Anthropometry, placement and arm compliance of the seated person.

    Use :meth:`default` (about a 50th-percentile adult man) or :meth:`from_stature`, and
    ``dataclasses.replace`` to change single fields; every field is validated on creation.
    """

    stature: float = _length(1.40, 2.10)
    """Standing height (m); sets the derived static parts (head height, neck, legs)."""
    seat_height: float = _length(0.30, 0.75)
    """Height of the stool's seat above the floor (m)."""
    shoulder_height: float = _length(0.70, 1.50)
    """Height of the shoulder joint centres above the floor when seated (m)."""
    shoulder_width: float = _length(0.25, 0.55)
    """Distance between the two shoulder joint centres (m)."""
    torso_width: float = _length(0.15, 0.50)
    """Left-right width of the torso (m); at most shoulder_width - 2 * upper_arm_radius."""
    torso_depth: float = _length(0.12, 0.40)
    """Front-back depth of the torso (m); at most torso_width."""
    head_radius: float = _length(0.07, 0.14)
    """Radius of the head sphere (m)."""
    upper_arm_length: float = _length(0.20, 0.45)
    """Shoulder joint centre to elbow joint centre (m)."""
    forearm_length: float = _length(0.15, 0.40)
    """Elbow joint centre to wrist joint centre (m)."""
    hand_length: float = _length(0.12, 0.26)
    """Wrist joint centre to the tip of the middle finger (m)."""
    upper_arm_radius: float = _length(0.025, 0.08)
    """Radius of the upper-arm capsules (m)."""
    forearm_radius: float = _length(0.02, 0.07)
    """Radius of the forearm capsules (m)."""
    hand_radius: float = _length(0.015, 0.05)
    """Radius of the hand capsules (m)."""
    upper_arm_mass: float = _length(0.5, 6.0, "kg")
    """Mass of one upper arm (kg)."""
    forearm_mass: float = _length(0.3, 4.0, "kg")
    """Mass of one forearm (kg)."""
    hand_mass: float = _length(0.1, 1.5, "kg")
    """Mass of one hand (kg)."""
    x: float = _length(-50.0, 50.0)
    """World x of the person-frame origin, the floor point under the shoulders' midpoint (m)."""
    y: float = _length(-50.0, 50.0)
    """World y of the person-frame origin (m)."""
    yaw: float = _length(-2.0 * math.pi, 2.0 * math.pi, "rad")
    """Heading about world z (rad); 0 = the person faces +x (back to a robot at the origin)."""
    shoulder_stiffness: float = _length(0.1, 2000.0, "N·m/rad")
    """Stiffness of each of the 3 shoulder joints, the actuators' kp (N·m/rad)."""
    elbow_stiffness: float = _length(0.1, 2000.0, "N·m/rad")
    """Stiffness of the elbow joint (N·m/rad)."""
    wrist_stiffness: float = _length(0.05, 500.0, "N·m/rad")
    """Stiffness of each of the 2 wrist joints (N·m/rad)."""
    shoulder_damping: float = _length(0.0, 100.0, "N·m·s/rad")
    """Damping of each shoulder joint, the actuators' kv (N·m·s/rad)."""
    elbow_damping: float = _length(0.0, 100.0, "N·m·s/rad")
    """Damping of the elbow joint (N·m·s/rad)."""
    wrist_damping: float = _length(0.0, 20.0, "N·m·s/rad")
    """Damping of each wrist joint (N·m·s/rad)."""
    shoulder_flex_range: tuple[float, float] = _joint_range()
    """Shoulder (extension, flexion) limits (rad); negative = extension."""
    shoulder_abd_range: tuple[float, float] = _joint_range()
    """Shoulder (adduction, abduction) limits (rad); negative = adduction."""
    shoulder_rot_range: tuple[float, float] = _joint_range()
    """Shoulder (external, internal) rotation limits (rad); negative = external."""
    elbow_flex_range: tuple[float, float] = _joint_range()
    """Elbow (extension, flexion) limits (rad); 0 = straight arm."""
    wrist_flex_range: tuple[float, float] = _joint_range()
    """Wrist (extension, flexion) limits (rad); negative = extension (dorsiflexion)."""
    wrist_dev_range: tuple[float, float] = _joint_range()
    """Wrist (ulnar, radial) deviation limits (rad); negative = ulnar deviation."""
    skin_friction: float = _length(0.05, 2.0, "(dimensionless)")
    """Sliding friction coefficient of the skin geoms (MuJoCo uses the larger of two geoms')."""
    joint_armature: float = _length(0.0, 0.1, "kg·m²")
    """Armature (added rotor-like inertia) of every arm joint (kg·m²); steadies light joints."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.metadata.get("joint_range"):
                _check_joint_range(f.name, value)
            else:
                lo, hi = f.metadata["bounds"]
                real(f.name, value, lo, hi, f.metadata["unit"])
        max_torso = self.shoulder_width - 2.0 * self.upper_arm_radius
        if self.torso_width > max_torso + 1e-12:
            raise ConfigError(
                "torso_width",
                f"must be at most shoulder_width - 2 * upper_arm_radius = {max_torso:.3f} m "
                f"(hanging arms must clear the torso); got {self.torso_width!r}",
            )
        if self.torso_depth > self.torso_width:
            raise ConfigError(
                "torso_depth",
                f"must be at most torso_width = {self.torso_width:.3f} m; got {self.torso_depth!r}",
            )
        above_seat = self.shoulder_height - self.seat_height
        if not 0.40 <= above_seat <= 0.80:
            raise ConfigError(
                "shoulder_height",
                f"must be 0.40-0.80 m above seat_height ({self.seat_height:.3f} m); "
                f"got {above_seat:.3f} m above it",
            )
        reach = self.upper_arm_length + self.forearm_length + self.hand_length
        if self.shoulder_height - reach < 0.02:
            raise ConfigError(
                "shoulder_height",
                f"must exceed the arm length ({reach:.3f} m) by 0.02 m so the hanging hand "
                f"clears the floor; got {self.shoulder_height!r}",
            )

    @classmethod
    def default(cls) -> HumanBody:
        """About a 50th-percentile adult man (1.75 m, 75 kg) at x = 0.8 m facing +x."""
        return cls.from_stature(1.75, 75.0)

    @classmethod
    def from_stature(cls, stature: float, mass: float, **overrides: Any) -> HumanBody:
        """Scale a body from standing height (m) and body mass (kg).

        Segment lengths and masses use Winter's fractions of stature and body mass; radii and
        torso depth scale with sqrt(mass / stature) from the 1.75 m / 75 kg reference (a
        cylinder's volume ~ r^2 L). ``overrides`` replace any computed field.
        """
        real("stature", stature, 1.40, 2.10, "m")
        real("mass", mass, 40.0, 150.0, "kg")
        girth = math.sqrt((mass / 75.0) / (stature / 1.75))
        shoulder_width = 0.215 * stature
        upper_arm_radius = 0.045 * girth
        torso_width = shoulder_width - 2.0 * upper_arm_radius - 2.0 * _CLEARANCE
        values: dict[str, Any] = {
            "stature": stature,
            "seat_height": 0.45,
            "shoulder_height": 0.45 + 0.315 * stature,
            "shoulder_width": shoulder_width,
            "torso_width": torso_width,
            "torso_depth": min(0.22 * girth, torso_width),
            "head_radius": 0.092 * math.sqrt(stature / 1.75),
            "upper_arm_length": 0.186 * stature,
            "forearm_length": 0.146 * stature,
            "hand_length": 0.108 * stature,
            "upper_arm_radius": upper_arm_radius,
            "forearm_radius": 0.037 * girth,
            "hand_radius": 0.028 * girth,
            "upper_arm_mass": 0.028 * mass,
            "forearm_mass": 0.016 * mass,
            "hand_mass": 0.006 * mass,
            "x": 0.8,
            "y": 0.0,
            "yaw": 0.0,
            "shoulder_stiffness": 30.0,
            "elbow_stiffness": 15.0,
            "wrist_stiffness": 3.0,
            "shoulder_damping": 3.0,
            "elbow_damping": 1.0,
            "wrist_damping": 0.1,
            "shoulder_flex_range": (math.radians(-60.0), math.radians(180.0)),
            "shoulder_abd_range": (math.radians(-30.0), math.radians(180.0)),
            "shoulder_rot_range": (math.radians(-90.0), math.radians(70.0)),
            "elbow_flex_range": (0.0, math.radians(150.0)),
            "wrist_flex_range": (math.radians(-70.0), math.radians(80.0)),
            "wrist_dev_range": (math.radians(-30.0), math.radians(20.0)),
            "skin_friction": 0.4,
            "joint_armature": 0.002,
        }
        unknown = sorted(set(overrides) - set(values))
        if unknown:
            raise InvalidName("overrides", unknown[0], sorted(values))
        if "seat_height" in overrides and "shoulder_height" not in overrides:
            # A lower seat lowers the shoulders; the trunk above the seat keeps its length.
            (meta,) = (f.metadata for f in dataclasses.fields(cls) if f.name == "seat_height")
            lo, hi = meta["bounds"]
            seat = real("seat_height", overrides["seat_height"], lo, hi, "m")
            values["shoulder_height"] = seat + 0.315 * stature
        values.update(overrides)
        return cls(**values)

    @property
    def back_x(self) -> float:
        """World x of the plane of the person's back (m): they face +x."""
        return self.x - 0.5 * self.torso_depth

    def joint_range(self, joint: str) -> tuple[float, float]:
        """The (lo, hi) range in rad of one of ``ARM_JOINTS``."""
        if joint not in ARM_JOINTS:
            raise InvalidName("joint", joint, ARM_JOINTS)
        lo, hi = getattr(self, f"{joint}_range")
        return float(lo), float(hi)

    def stiffness(self, joint: str) -> float:
        """Stiffness (N·m/rad) of one of ``ARM_JOINTS``."""
        return float(getattr(self, f"{_joint_group(joint)}_stiffness"))

    def damping(self, joint: str) -> float:
        """Damping (N·m·s/rad) of one of ``ARM_JOINTS``."""
        return float(getattr(self, f"{_joint_group(joint)}_damping"))

    def segment_length(self, segment: str) -> float:
        """Length (m) of one of ``SEGMENTS`` (the hand: wrist to fingertip)."""
        if segment not in SEGMENTS:
            raise InvalidName("segment", segment, SEGMENTS)
        return float(getattr(self, f"{segment}_length"))

    def segment_radius(self, segment: str) -> float:
        """Capsule radius (m) of one of ``SEGMENTS``."""
        if segment not in SEGMENTS:
            raise InvalidName("segment", segment, SEGMENTS)
        return float(getattr(self, f"{segment}_radius"))

    def segment_mass(self, segment: str) -> float:
        """Mass (kg) of one of ``SEGMENTS``."""
        if segment not in SEGMENTS:
            raise InvalidName("segment", segment, SEGMENTS)
        return float(getattr(self, f"{segment}_mass"))


def _joint_group(joint: str) -> str:
    if joint not in ARM_JOINTS:
        raise InvalidName("joint", joint, ARM_JOINTS)
    return joint.split("_", 1)[0]


def _check_joint_range(name: str, value: object) -> None:
    ok = (
        isinstance(value, tuple | list)
        and len(value) == 2
        and all(is_real(v) and math.isfinite(float(v)) for v in value)
    )
    if ok:
        lo, hi = float(value[0]), float(value[1])  # type: ignore[index]
        ok = -math.pi - 1e-9 <= lo <= 0.0 <= hi <= math.pi + 1e-9 and lo < hi
    if not ok:
        raise ConfigError(
            name,
            f"must be a (lo, hi) pair in rad with -pi <= lo <= 0 <= hi <= pi and lo < hi "
            f"(the zero pose must be inside); got {value!r}",
        )


@dataclass(frozen=True)
class HumanHandles:
    """Names of what :func:`build_human` added, without the ``prefix``.

    Use :meth:`full` for the name in the compiled model, or the id helpers below.
    """

    prefix: str
    """Prefix of every name in the model, ``"<name>/"`` (or ``""``)."""
    root_body: str
    """The static body holding torso, head, legs and stool (placed at x, y with yaw)."""
    joints: Mapping[str, tuple[str, ...]]
    """side -> the 6 arm joint names in ``ARM_JOINTS`` order."""
    actuators: Mapping[str, tuple[str, ...]]
    """side -> the 6 position actuators, same order and names as the joints."""
    bodies: Mapping[str, Mapping[str, str]]
    """side -> segment ("upper_arm", "forearm", "hand") -> body name."""
    sites: Mapping[str, Mapping[str, str]]
    """side -> landmark ("shoulder", "elbow", "wrist", "hand", "fingertip") -> site name."""
    contact_sensors: Mapping[str, Mapping[str, str]]
    """side -> "arm" (whole arm) or a segment -> ``contact`` sensor name (3 values, world frame:
    the net force that part exerts on everything else; see :meth:`contact_force`)."""
    part_sensors: Mapping[str, tuple[str, ...]]
    """static part of the person (``SENSED_PARTS``) -> one ``contact`` sensor per geom of it
    (summed by :meth:`part_force`)."""
    geoms: Mapping[str, tuple[str, ...]]
    """body part -> collision geom names. Parts: "<side>_upper_arm", "<side>_forearm",
    "<side>_hand" for both sides, "torso", "head" (with the neck), "legs", "stool"."""
    origin_site: str
    """Site at the person-frame origin (floor under the shoulders' midpoint), axes of the frame."""

    def full(self, name: str) -> str:
        """Name in the compiled model."""
        return self.prefix + name

    def _id(self, model: mujoco.MjModel, obj: mujoco.mjtObj, name: str) -> int:
        idx = int(mujoco.mj_name2id(model, obj, self.full(name)))
        if idx < 0:
            raise ModelError(f"model has no {obj.name} named {self.full(name)!r}")
        return idx

    def joint_ids(self, model: mujoco.MjModel, side: str) -> IntArray:
        """Joint ids of one arm in ``ARM_JOINTS`` order."""
        names = self.joints[_check_side(side)]
        return np.array([self._id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names])

    def qpos_adr(self, model: mujoco.MjModel, side: str) -> IntArray:
        """Addresses in ``qpos`` of one arm's joints (ARM_JOINTS order)."""
        return np.asarray(model.jnt_qposadr[self.joint_ids(model, side)], dtype=np.int64)

    def dof_adr(self, model: mujoco.MjModel, side: str) -> IntArray:
        """Addresses in ``qvel`` of one arm's joints (ARM_JOINTS order)."""
        return np.asarray(model.jnt_dofadr[self.joint_ids(model, side)], dtype=np.int64)

    def actuator_ids(self, model: mujoco.MjModel, side: str) -> IntArray:
        """Actuator ids (indices into ``ctrl``) of one arm (ARM_JOINTS order)."""
        names = self.actuators[_check_side(side)]
        return np.array([self._id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in names])

    def site_id(self, model: mujoco.MjModel, side: str, landmark: str) -> int:
        """Id of a ground-truth site (one of ``LANDMARKS``)."""
        sites = self.sites[_check_side(side)]
        if landmark not in sites:
            raise InvalidName("landmark", landmark, sites)
        return self._id(model, mujoco.mjtObj.mjOBJ_SITE, sites[landmark])

    def body_id(self, model: mujoco.MjModel, side: str, segment: str) -> int:
        """Id of an arm segment body (one of ``SEGMENTS``)."""
        bodies = self.bodies[_check_side(side)]
        if segment not in bodies:
            raise InvalidName("segment", segment, bodies)
        return self._id(model, mujoco.mjtObj.mjOBJ_BODY, bodies[segment])

    def geom_ids(self, model: mujoco.MjModel) -> dict[str, IntArray]:
        """Body part -> geom ids, for labelling pixels or contacts by geom id."""
        return {
            part: np.array([self._id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in names])
            for part, names in self.geoms.items()
        }

    def contact_force(
        self, model: mujoco.MjModel, data: mujoco.MjData, side: str, part: str = "arm"
    ) -> FloatArray:
        """Net contact force (N, world frame) ON one arm ("arm") or segment, from anything else.

        MuJoCo's ``contact`` sensor reports the force its first object exerts on the others,
        so this is minus the sensor reading. Valid after ``mj_step``/``mj_forward``.
        """
        sensors = self.contact_sensors[_check_side(side)]
        if part not in sensors:
            raise InvalidName("part", part, sensors)
        sid = self._id(model, mujoco.mjtObj.mjOBJ_SENSOR, sensors[part])
        adr = int(model.sensor_adr[sid])
        return 0.0 - np.array(data.sensordata[adr : adr + 3], dtype=np.float64)  # no -0.0

    def part_force(self, model: mujoco.MjModel, data: mujoco.MjData, part: str) -> FloatArray:
        """Net contact force (N, world frame) ON a static part ("torso", "head", "legs").

        The sum of the part's per-geom sensors: its geoms share one body and never touch each
        other, so every contact is counted once. Valid after ``mj_step``/``mj_forward``.
        """
        if part not in self.part_sensors:
            raise InvalidName("part", part, self.part_sensors)
        total = np.zeros(3)
        for name in self.part_sensors[part]:
            adr = int(model.sensor_adr[self._id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)])
            total -= data.sensordata[adr : adr + 3]
        return total + 0.0  # no -0.0


def _check_side(side: str) -> str:
    if side not in SIDES:
        raise InvalidName("side", side, SIDES)
    return side


def _check_prefix_free(spec: mujoco.MjSpec, prefix: str) -> None:
    taken = (
        spec.body(prefix + "base") is not None
        or spec.find_default(prefix + "skin") is not None
        or spec.find_default(prefix.rstrip("/") or "human") is not None  # "" and "human" share it
    )
    if taken:
        raise ModelError(f"the spec already holds a person named {prefix!r}; pick another name")


def _yaw_quat(yaw: float) -> list[float]:
    return [math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0)]


def _axes(side_sign: float) -> dict[str, list[float]]:
    """Joint axes in the (unrotated) segment frames; side_sign = -1 right, +1 left.

    Derived so that each positive angle moves the hanging limb as documented in the module
    docstring: flexion turns -z towards +x, abduction turns it away from the midline, etc.
    """
    s = side_sign
    return {
        "shoulder_flex": [0.0, -1.0, 0.0],
        "shoulder_abd": [s, 0.0, 0.0],
        "shoulder_rot": [0.0, 0.0, -s],
        "elbow_flex": [0.0, -1.0, 0.0],
        "wrist_flex": [-s, 0.0, 0.0],
        "wrist_dev": [0.0, -1.0, 0.0],
    }


def _add_defaults(
    spec: mujoco.MjSpec, prefix: str, body: HumanBody
) -> dict[str, mujoco.MjsDefault]:
    """Menagerie-style classes: "<name>" (joints), "<name>/skin", "<name>/stool", "<name>/site".

    The skin geoms are both the collision and the visual geoms (one geom id per surface patch,
    so a rendered segmentation or a ray cast labels pixels with the same ids as contacts).
    """
    main = spec.add_default(prefix.rstrip("/") or "human", spec.default)
    main.joint.type = mujoco.mjtJoint.mjJNT_HINGE
    main.joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    main.joint.armature = body.joint_armature
    # Stiffer joint limits than MuJoCo's default (0.02 s): an elbow pushed straight by 85 N
    # hyperextends 0.03 rad with the default, 0.008 rad with this. Needs timestep <= 5 ms.
    main.joint.solref_limit = [0.01, 1.0]
    skin = spec.add_default(prefix + "skin", main)
    skin.geom.type = mujoco.mjtGeom.mjGEOM_CAPSULE
    skin.geom.group = GEOM_GROUP
    skin.geom.contype = 1
    skin.geom.conaffinity = 1
    skin.geom.condim = 3
    skin.geom.friction = [body.skin_friction, 0.005, 0.0001]
    skin.geom.density = 1050.0  # only used if a parent compiler forces inertia from geoms
    skin.geom.rgba = list(_SKIN_RGBA)
    stool = spec.add_default(prefix + "stool", skin)
    stool.geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
    stool.geom.rgba = list(_STOOL_RGBA)
    stool.geom.friction = [0.6, 0.005, 0.0001]
    site = spec.add_default(prefix + "site", main)
    site.site.type = mujoco.mjtGeom.mjGEOM_SPHERE
    site.site.size = [0.012, 0.0, 0.0]
    site.site.group = SITE_GROUP
    site.site.rgba = list(_SITE_RGBA)
    return {"main": main, "skin": skin, "stool": stool, "site": site}


def _add_static_parts(
    root: mujoco.MjsBody, prefix: str, body: HumanBody, classes: Mapping[str, mujoco.MjsDefault]
) -> dict[str, tuple[str, ...]]:
    """Torso, head, legs and stool on the static base body (person frame)."""
    skin, stool = classes["skin"], classes["stool"]
    h, sh, seat, w = body.stature, body.shoulder_height, body.seat_height, body.shoulder_width
    parts: dict[str, list[str]] = {p: [] for p in STATIC_PARTS}

    def capsule(part: str, name: str, a: Sequence[float], b: Sequence[float], r: float) -> None:
        root.add_geom(default=skin, name=prefix + name, fromto=[*a, *b], size=[r, 0.0, 0.0])
        parts[part].append(name)

    # Torso: two vertical capsules side by side give a stadium cross-section
    # torso_width x torso_depth, from the seat to 3 cm above the shoulder joints.
    rt = body.torso_depth / 2.0
    yt = body.torso_width / 2.0 - rt
    top = max(sh + 0.03 - rt, seat + rt + 0.01)
    for side, s in (("right", -1.0), ("left", 1.0)):
        capsule("torso", f"torso_{side}", (0.0, s * yt, seat + rt), (0.0, s * yt, top), rt)
    # Shoulder girdle through both joint centres: the deltoid caps the jacket rests on.
    capsule("torso", "shoulders", (0.0, -w / 2, sh), (0.0, w / 2, sh), 1.1 * body.upper_arm_radius)
    # Head centre: the crown is ~0.20 * stature above the shoulder joints (Winter's fractions).
    head_z = sh + 0.20 * h - body.head_radius
    capsule(
        "head",
        "neck",
        (0.0, 0.0, sh),
        (0.0, 0.0, head_z - 0.5 * body.head_radius),
        0.6 * body.head_radius,
    )
    root.add_geom(
        default=skin,
        name=prefix + "head",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        pos=[0.01, 0.0, head_z],
        size=[body.head_radius, 0.0, 0.0],
    )
    parts["head"].append("head")
    # Legs (thigh forward, shank down, foot forward), inside the torso's width so the hanging
    # arms clear them; lengths are Winter's fractions of stature.
    # Two thighs side by side fit in torso_width (0.067 m for the default body, which the
    # width limits; the depth would allow 0.075 m).
    r_thigh = min(0.34 * body.torso_depth, body.torso_width / 4.0)
    r_shank, r_foot = 0.7 * r_thigh, 0.45 * r_thigh
    hip_y = body.torso_width / 2.0 - r_thigh
    z_thigh = seat + r_thigh
    knee_x = 0.245 * h
    z_ankle = max(0.039 * h, z_thigh - 0.246 * h)
    z_foot = z_ankle - 0.039 * h + r_foot
    heel_x = knee_x - 0.06
    for side, s in (("right", -1.0), ("left", 1.0)):
        y = s * hip_y
        capsule("legs", f"{side}_thigh", (0.0, y, z_thigh), (knee_x, y, z_thigh), r_thigh)
        capsule("legs", f"{side}_shank", (knee_x, y, z_thigh), (knee_x, y, z_ankle), r_shank)
        capsule(
            "legs",
            f"{side}_foot",
            (heel_x + r_foot, y, z_foot),
            (heel_x + 0.152 * h - r_foot, y, z_foot),
            r_foot,
        )
    # Stool: narrow enough that the hanging forearms and hands clear it.
    r_stool = w / 2.0 - max(body.forearm_radius, body.hand_radius) - _CLEARANCE
    root.add_geom(
        default=stool,
        name=prefix + "stool",
        pos=[-0.02, 0.0, seat / 2.0],
        size=[float(np.clip(r_stool, 0.08, 0.2)), seat / 2.0, 0.0],
    )
    parts["stool"].append("stool")
    return {p: tuple(n) for p, n in parts.items()}


def _segment_inertia(body: HumanBody, segment: str) -> tuple[list[float], list[float]]:
    """Centre of mass (segment frame) and diagonal inertia about it (Winter's gyration radii)."""
    length, mass = body.segment_length(segment), body.segment_mass(segment)
    radius = body.segment_radius(segment)
    transverse = mass * (_GYRATION_FRACTION[segment] * length) ** 2
    axial = 0.5 * mass * radius**2
    return [0.0, 0.0, -_COM_FRACTION[segment] * length], [transverse, transverse, axial]


def _capsule_spans(body: HumanBody, segment: str) -> list[tuple[float, float]]:
    """Distances (start, end) along the segment axis of its capsules' end points."""
    length, n = body.segment_length(segment), CAPSULES_PER_SEGMENT[segment]
    if segment == "hand":
        # Palm then fingers; the last capsule stops one radius short so the fingertip surface
        # is exactly hand_length from the wrist.
        tip = length - body.hand_radius
        knots = [0.0, _PALM_FRACTION * length, tip] if n == 2 else list(np.linspace(0, tip, n + 1))
    else:
        knots = list(np.linspace(0.0, length, n + 1))
    return [(float(a), float(b)) for a, b in itertools.pairwise(knots)]


def _add_arm(
    spec: mujoco.MjSpec,
    root: mujoco.MjsBody,
    prefix: str,
    side: str,
    body: HumanBody,
    classes: Mapping[str, mujoco.MjsDefault],
) -> dict[str, tuple[str, ...]]:
    """One arm: bodies upper_arm -> forearm -> hand with gravcomp, joints, actuators, sites."""
    s = -1.0 if side == "right" else 1.0
    axes = _axes(s)
    to_units = math.degrees if spec.compiler.degree else float
    segment_joints = {
        "upper_arm": ARM_JOINTS[:3],
        "forearm": ARM_JOINTS[3:4],
        "hand": ARM_JOINTS[4:],
    }
    origins = {
        "upper_arm": [0.0, s * body.shoulder_width / 2.0, body.shoulder_height],
        "forearm": [0.0, 0.0, -body.upper_arm_length],
        "hand": [0.0, 0.0, -body.forearm_length],
    }
    landmark_at = {"upper_arm": "shoulder", "forearm": "elbow", "hand": "wrist"}
    geoms: dict[str, tuple[str, ...]] = {}
    parent = root
    for segment in SEGMENTS:
        seg = parent.add_body(name=f"{prefix}{side}_{segment}", pos=origins[segment])
        seg.gravcomp = 1.0  # stiffness should act against the cloth, not the arm's weight
        seg.explicitinertial = True
        seg.mass = body.segment_mass(segment)
        seg.ipos, seg.inertia = _segment_inertia(body, segment)
        for joint in segment_joints[segment]:
            lo, hi = body.joint_range(joint)
            seg.add_joint(
                default=classes["main"],
                name=f"{prefix}{side}_{joint}",
                axis=axes[joint],
                range=[to_units(lo), to_units(hi)],
            )
        names = []
        radius = body.segment_radius(segment)
        for i, (a, b) in enumerate(_capsule_spans(body, segment)):
            name = f"{side}_{segment}_{i}"
            seg.add_geom(
                default=classes["skin"],
                name=prefix + name,
                fromto=[0.0, 0.0, -a, 0.0, 0.0, -b],
                size=[radius, 0.0, 0.0],
            )
            names.append(name)
        geoms[f"{side}_{segment}"] = tuple(names)
        seg.add_site(default=classes["site"], name=f"{prefix}{side}_{landmark_at[segment]}")
        if segment == "hand":
            seg.add_site(
                default=classes["site"],
                name=f"{prefix}{side}_hand",
                pos=[0.0, 0.0, -body.hand_length / 2.0],
            )
            seg.add_site(
                default=classes["site"],
                name=f"{prefix}{side}_fingertip",
                pos=[0.0, 0.0, -body.hand_length],
            )
        # The arm must not collide with the person's own static parts: the upper arm sits
        # inside the shoulder girdle, and self-contact would pollute the contact sensors.
        spec.add_exclude(bodyname1=root.name, bodyname2=seg.name)
        parent = seg
    for joint in ARM_JOINTS:
        act = spec.add_actuator(
            name=f"{prefix}{side}_{joint}",
            target=f"{prefix}{side}_{joint}",
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
        )
        # kp = stiffness, kv = damping; ctrlrange copied from the joint range (in radians).
        act.set_to_position(kp=body.stiffness(joint), kv=body.damping(joint), inheritrange=True)
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE  # also under autolimits="false"
    sensor_targets = [("arm", mujoco.mjtObj.mjOBJ_XBODY, "upper_arm")] + [
        (segment, mujoco.mjtObj.mjOBJ_BODY, segment) for segment in SEGMENTS
    ]
    for part, objtype, segment in sensor_targets:
        spec.add_sensor(
            name=f"{prefix}{side}_{part}_contact",
            type=mujoco.mjtSensor.mjSENS_CONTACT,
            objtype=objtype,
            objname=f"{prefix}{side}_{segment}",
            intprm=[_FORCE_ONLY, _REDUCE_NETFORCE, 1],
        )
    return geoms


def build_human(spec: mujoco.MjSpec, body: HumanBody, *, name: str = "human") -> HumanHandles:
    """Add the seated person to ``spec.worldbody`` directly (no ``attach``), names "<name>/...".

    Adds default classes, one static base body (torso, head, legs, stool), two jointed arms with
    position actuators and contact sensors, a contact sensor per geom of the torso, head and
    legs, and contact excludes between each arm body and the
    base. Joint ranges are written in the spec's angle unit (``spec.compiler.degree``). Options
    (timestep, integrator) are left to the caller.
    """
    if not isinstance(body, HumanBody):
        raise ConfigError("body", f"must be a HumanBody; got {type(body).__name__}")
    if not isinstance(name, str) or "/" in name or name != name.strip():
        raise ConfigError(
            "name", f"must be a string without '/' or surrounding spaces; got {name!r}"
        )
    prefix = f"{name}/" if name else ""
    _check_prefix_free(spec, prefix)
    classes = _add_defaults(spec, prefix, body)
    root = spec.worldbody.add_body(
        name=prefix + "base", pos=[body.x, body.y, 0.0], quat=_yaw_quat(body.yaw)
    )
    root.add_site(default=classes["site"], name=prefix + "origin")
    geoms = _add_static_parts(root, prefix, body, classes)
    for side in SIDES:
        geoms.update(_add_arm(spec, root, prefix, side, body, classes))
    # The robot and the cloth also touch the torso, the head and the legs; the safety monitor
    # must see those too. A sensor matches one geom, one body or one subtree, and the base
    # body also holds the stool, so each of the person's static geoms has its own.
    for part in SENSED_PARTS:
        for geom in geoms[part]:
            spec.add_sensor(
                name=f"{prefix}{geom}_contact",
                type=mujoco.mjtSensor.mjSENS_CONTACT,
                objtype=mujoco.mjtObj.mjOBJ_GEOM,
                objname=prefix + geom,
                intprm=[_FORCE_ONLY, _REDUCE_NETFORCE, 1],
            )
    order = [f"{side}_{seg}" for side in SIDES for seg in SEGMENTS] + list(STATIC_PARTS)
    joints = {side: tuple(f"{side}_{j}" for j in ARM_JOINTS) for side in SIDES}
    return HumanHandles(
        prefix=prefix,
        root_body="base",
        joints=MappingProxyType(joints),
        actuators=MappingProxyType(dict(joints)),
        bodies=MappingProxyType(
            {s: MappingProxyType({g: f"{s}_{g}" for g in SEGMENTS}) for s in SIDES}
        ),
        sites=MappingProxyType(
            {s: MappingProxyType({m: f"{s}_{m}" for m in LANDMARKS}) for s in SIDES}
        ),
        contact_sensors=MappingProxyType(
            {
                s: MappingProxyType({p: f"{s}_{p}_contact" for p in ("arm", *SEGMENTS)})
                for s in SIDES
            }
        ),
        part_sensors=MappingProxyType(
            {part: tuple(f"{g}_contact" for g in geoms[part]) for part in SENSED_PARTS}
        ),
        geoms=MappingProxyType({part: geoms[part] for part in order}),
        origin_site="origin",
    )


def arm_pose_to_qpos(
    body: HumanBody,
    *,
    shoulder_flex: float = 0.0,
    shoulder_abd: float = 0.0,
    shoulder_rot: float = 0.0,
    elbow_flex: float = 0.0,
    wrist_flex: float = 0.0,
    wrist_dev: float = 0.0,
    clip: bool = False,
) -> FloatArray:
    """Joint angles (rad, signs as in the module docstring) -> one arm's 6 qpos/ctrl values.

    The result is in ``ARM_JOINTS`` order, the same for both sides (the axes are mirrored in the
    model). Out-of-range angles raise ``ConfigError`` naming the joint, or are clipped if
    ``clip``. Write it with :func:`set_arm_pose`, or into ``data.ctrl[handles.actuator_ids(...)]``
    to make it the arm's target.
    """
    values = {
        "shoulder_flex": shoulder_flex,
        "shoulder_abd": shoulder_abd,
        "shoulder_rot": shoulder_rot,
        "elbow_flex": elbow_flex,
        "wrist_flex": wrist_flex,
        "wrist_dev": wrist_dev,
    }
    out = np.empty(len(ARM_JOINTS))
    for i, joint in enumerate(ARM_JOINTS):
        lo, hi = body.joint_range(joint)
        value = values[joint]
        if not (is_real(value) and math.isfinite(float(value))):
            raise ConfigError(joint, f"must be a finite angle in rad; got {value!r}")
        if clip:
            value = min(max(float(value), lo), hi)
        elif not lo <= value <= hi:
            raise ConfigError(joint, f"must be in [{lo:.4f}, {hi:.4f}] rad; got {value!r}")
        out[i] = value
    return out


def set_arm_pose(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    handles: HumanHandles,
    side: str,
    pose: Sequence[float] | FloatArray,
    *,
    qpos: bool = True,
    ctrl: bool = True,
) -> None:
    """Write one arm's 6 angles (``ARM_JOINTS`` order) to qpos (zeroing qvel) and/or ctrl.

    Call ``mujoco.mj_forward`` afterwards if the kinematics must be current.
    """
    angles = np.asarray(pose, dtype=np.float64)
    if angles.shape != (len(ARM_JOINTS),) or not np.all(np.isfinite(angles)):
        raise ConfigError("pose", f"must be {len(ARM_JOINTS)} finite angles; got {pose!r}")
    if qpos:
        data.qpos[handles.qpos_adr(model, side)] = angles
        data.qvel[handles.dof_adr(model, side)] = 0.0
    if ctrl:
        data.ctrl[handles.actuator_ids(model, side)] = angles


def human_scene_spec(body: HumanBody, *, name: str = "human") -> tuple[mujoco.MjSpec, HumanHandles]:
    """A standalone scene for inspection and tests: floor, light, camera and the person.

    2 ms timestep and ``implicitfast``, the settings the dressing scene uses with edge cloth.
    """
    spec = mujoco.MjSpec()
    spec.modelname = "human"
    spec.compiler.degree = False
    spec.option.timestep = 0.002
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.add_texture(
        name="grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.25, 0.3, 0.35],
        rgb2=[0.35, 0.4, 0.45],
        width=256,
        height=256,
    )
    material = spec.add_material(name="grid", texrepeat=[8.0, 8.0], reflectance=0.1)
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    spec.worldbody.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[4.0, 4.0, 0.05], material="grid"
    )
    spec.worldbody.add_light(
        name="sun",
        pos=[0.0, 0.0, 4.0],
        dir=[0.0, 0.0, -1.0],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
    )
    # Camera behind the person, about where the robot's head would look from.
    spec.worldbody.add_camera(
        name="behind",
        pos=[body.x - 1.6 * math.cos(body.yaw), body.y - 1.6 * math.sin(body.yaw), 1.6],
        xyaxes=[
            math.sin(body.yaw),
            -math.cos(body.yaw),
            0.0,
            0.35 * math.cos(body.yaw),
            0.35 * math.sin(body.yaw),
            1.0,
        ],
    )
    handles = build_human(spec, body, name=name)
    return spec, handles


def human_xml(body: HumanBody | None = None) -> str:
    """MJCF text of :func:`human_scene_spec` (the default body if ``body`` is None)."""
    spec, _ = human_scene_spec(body if body is not None else HumanBody.default())
    spec.compile()
    return str(spec.to_xml())


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: write the standalone scene, ``python -m dressing_sim.scene.human --out human.xml``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--out", type=Path, required=True, help="MJCF file to write")
    parser.add_argument("--stature", type=float, default=1.75, help="standing height (m)")
    parser.add_argument("--mass", type=float, default=75.0, help="body mass (kg)")
    parser.add_argument("--x", type=float, default=0.8, help="world x of the person (m)")
    parser.add_argument("--y", type=float, default=0.0, help="world y of the person (m)")
    parser.add_argument("--yaw", type=float, default=0.0, help="heading (rad), 0 = facing +x")
    args = parser.parse_args(argv)
    try:
        body = HumanBody.from_stature(args.stature, args.mass, x=args.x, y=args.y, yaw=args.yaw)
    except ConfigError as err:  # one line and exit code 2, like the project's CLI
        print(f"error: {err}", file=sys.stderr)
        return 2
    args.out.write_text(human_xml(body))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
