"""The dressing rig: one control tick of robot, person, physics, force sensing and safety.

Every tick (``MotionConfig.control_rate``, 100 Hz by default, the paper's force rate):

1. IK moves the commanded gripper targets one step and writes the arm actuators;
2. the person's dressed arm follows their preferred trajectory at the armhole's progress;
3. physics advances ``1 / control_rate`` s, checking every step for MuJoCo warnings;
4. the active wrist's force pipeline takes one sample and the safety monitor classifies it.

The passive gripper (the one not dressing) is tethered: it stays where it is unless the
active gripper moves more than ``tether`` away, then it follows along the line between them,
never closer to the person's back than ``back_clearance``. Without this the jacket, whose
shoulder points are 0.40 m apart, is stretched taut between the grippers and the wrist force
is dominated by cloth tension rather than by the arm. When the jacket is squared to an arm
(:meth:`DressingRig.square_to`) the passive gripper instead stays ``tether`` from the active one
along a fixed horizontal direction, so the held armhole faces along that arm.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np

from dressing_sim._checks import integer, real
from dressing_sim.dressing.motion import MotionConfig, RobotIK
from dressing_sim.dressing.person import PersonFollower
from dressing_sim.errors import ProbeAborted, SimulationUnstable
from dressing_sim.record.sink import NullSink, Sink
from dressing_sim.scene.compose import DressingScene
from dressing_sim.scene.human import SEGMENTS
from dressing_sim.scene.robot import SIDES
from dressing_sim.sensing.force import ForceConfig, ForcePipeline, ForceSample, to_world
from dressing_sim.sensing.safety import (
    ISO_QUASI_STATIC,
    SafetyConfig,
    SafetyMonitor,
    Tier,
    region_of,
)

_WARNING_NAMES = {
    int(v): k.removeprefix("mjWARN_")
    for k, v in mujoco.mjtWarning.__members__.items()
    if k != "mjNWARNING"
}


class SafetyAbort(ProbeAborted):
    """The safety monitor stopped the motion (the abort tier was exceeded)."""

    def __init__(self, message: str) -> None:
        self.detail = message
        super().__init__("safety_abort", message)

    def backed_off(self, part: str, force: float) -> SafetyAbort:
        """This abort, saying the largest force on the person while the gripper backed off
        (N, on ``part``): backing off can press harder than the tick that aborted did."""
        if not part:
            return self
        note = f"; backing off, the force on the person peaked at {force:.1f} N ({part})"
        limit = ISO_QUASI_STATIC[region_of(part)]
        if force >= limit:
            note += f", at or above its ISO/TS 15066 limit ({limit:.0f} N)"
        return SafetyAbort(self.detail + note)


@dataclass(frozen=True, kw_only=True)
class RigConfig:
    """How the rig couples the grippers and how often it logs."""

    tether: float = 0.38
    """Largest distance kept between the two grippers (m); 0.2-0.6. The jacket's shoulder
    points are 0.40 m apart along the cloth."""
    follow: float = 0.5
    """Fraction of the active gripper's displacement the passive gripper copies; 0-1."""
    back_clearance: float = 0.08
    """Closest the passive gripper comes to the plane of the person's back (m); 0-0.3."""
    backoff: float = 0.05
    """Distance the gripper retreats along its motion after a safety abort (m); 0-0.2."""
    log_every: int = 5
    """Log the scene state to the sink every this many control ticks; >= 1."""
    cloth_log_every: int = 10
    """Log the jacket mesh every this many control ticks; >= 1."""

    def __post_init__(self) -> None:
        real("rig.tether", self.tether, 0.2, 0.6, "m")
        real("rig.follow", self.follow, 0.0, 1.0)
        real("rig.back_clearance", self.back_clearance, 0.0, 0.3, "m")
        real("rig.backoff", self.backoff, 0.0, 0.2, "m")
        integer("rig.log_every", self.log_every, 1, unit="ticks")
        integer("rig.cloth_log_every", self.cloth_log_every, 1, unit="ticks")


@dataclass
class Timing:
    """Where the wall time of a trial went (s)."""

    physics: float = 0.0
    ik: float = 0.0
    total: float = 0.0
    sim_time: float = 0.0

    def to_dict(self) -> dict[str, float]:
        return {
            "physics": self.physics,
            "ik": self.ik,
            "other": max(0.0, self.total - self.physics - self.ik),
            "total": self.total,
            "sim_time": self.sim_time,
        }


@dataclass(frozen=True, kw_only=True)
class BackOff:
    """What the retreat after a safety abort did.

    The largest force while backing off (``Peaks.person_backoff``) includes the retreat's
    first tick, one tick after the abort, so it shows whether the retreat pressed harder, not
    whether it relieved the person. The force at the last tick and the distance the gripper
    actually moved show that."""

    commanded: float
    """How far the active gripper's target went back along the motion (m): the rig's
    ``backoff``, or less when the motion had come less far."""
    travel: float
    """How far the gripper endpoint moved meanwhile (m, abort to last tick, straight line)."""
    lag_start: float
    """How far the gripper endpoint was from its target at the abort (m): IK's and the
    position actuators' tracking error together (:class:`Tracking` splits them in motion),
    which the retreat of the target first takes up."""
    lag_end: float
    """The same at the retreat's last tick (m)."""
    ticks: int
    """Control ticks the retreat took."""
    above_abort: int
    """Of those, the ticks on which some part of the person took more than the abort tier."""
    person_end: dict[str, float]
    """Force per body part at the retreat's last tick (N)."""
    sources_start: dict[str, float]
    """Normal contact force on the person by what touches them ("cloth", "robot") at the
    tick that aborted (N)."""
    sources_end: dict[str, float]
    """The same at the retreat's last tick (N)."""

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


class Tracking:
    """How far the active gripper endpoint trails its target in a motion (m).

    Collected on the ticks of :meth:`DressingRig.move_line` (the target's line and the
    settling at its end; not the retreat after an abort), apart for watched motions
    (Algorithm 1's, where resistance is detected) and unwatched ones (the approach, the final
    path's run), since the last :meth:`reset`. The target leads: IK moves its own model of
    the robot towards it within its limits, joint velocities and collision avoidance (``ik``:
    the target to IK's endpoint), and the position actuators make the simulated robot follow
    IK's joint angles (``servo``: IK's endpoint to the simulated one). ``lag`` is the two
    together, and ``behind`` its component along the motion: positive when the gripper trails
    its target. Reading these changes nothing in the simulation.
    """

    PHASES = ("watched", "unwatched")

    def __init__(self) -> None:
        self._values: dict[str, dict[str, list[float]]] = {}
        self.reset()

    def reset(self) -> None:
        self._values = {
            phase: {"lag": [], "ik": [], "servo": [], "behind": []} for phase in self.PHASES
        }

    def note(
        self,
        *,
        watched: bool,
        direction: np.ndarray,
        target: np.ndarray,
        ik_endpoint: np.ndarray,
        gripper: np.ndarray,
    ) -> None:
        """One tick: ``direction`` is the motion's unit vector (zero when the target stays
        put), the rest positions (m)."""
        values = self._values["watched" if watched else "unwatched"]
        trail = target - gripper
        values["lag"].append(float(np.linalg.norm(trail)))
        values["ik"].append(float(np.linalg.norm(target - ik_endpoint)))
        values["servo"].append(float(np.linalg.norm(ik_endpoint - gripper)))
        values["behind"].append(float(trail @ direction))

    def to_dict(self) -> dict[str, dict[str, float]]:
        """Per phase: the ticks counted, then the median, 90th percentile and largest value
        of each distance (m; all 0 for a phase without ticks)."""
        out: dict[str, dict[str, float]] = {}
        for phase, values in self._values.items():
            summary: dict[str, float] = {"ticks": len(values["lag"])}
            for key, v in values.items():
                a = np.asarray(v) if v else np.zeros(1)
                summary[f"{key}_median"] = float(np.median(a))
                summary[f"{key}_p90"] = float(np.percentile(a, 90))
                summary[f"{key}_max"] = float(a.max())
            out[phase] = summary
        return out


@dataclass
class Peaks:
    """Largest forces seen (N) since the last :meth:`reset`.

    The force on the person is sampled once per control tick. ``person`` keeps the largest
    single sample per body part (what the safety monitor checks, and a single 2 ms contact
    impulse can set it); ``person_sustained`` the largest mean over ``window`` consecutive
    samples (0.15 s at the defaults, the wrist detector's window): the safety tiers are stated
    for windowed forces. Both count the back-off after an abort. The wrist peaks count only
    samples after the active gripper's tare: before it the reading still carries the static
    load (7-10 N of jacket and gripper), or the other gripper's tare.
    """

    window: int = 15
    """Samples the sustained force is averaged over (control ticks)."""
    wrist_windowed: float = 0.0
    """Largest windowed wrist force |F| since the tare (N)."""
    wrist_combined: float = 0.0
    """Largest tared wrist force |g| since the tare (N)."""
    wrist_before_tare: float = 0.0
    """Largest raw wrist reading |reading| before the tare (N): the approach's load with
    the static load in it."""
    person: dict[str, float] = field(default_factory=dict)
    person_sustained: dict[str, float] = field(default_factory=dict)
    person_backoff: dict[str, float] = field(default_factory=dict)
    """Largest single-tick force per body part while the gripper backed off after an abort
    (N); empty when it did not. ``person`` counts these ticks too."""
    backoff: BackOff | None = None
    """What that retreat did; None when there was none."""
    _recent: dict[str, deque[float]] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        integer("window", self.window, 1, unit="ticks")

    def reset(self) -> None:
        self.wrist_windowed = self.wrist_combined = self.wrist_before_tare = 0.0
        self.person.clear()
        self.person_sustained.clear()
        self.person_backoff.clear()
        self.backoff = None
        self._recent.clear()

    def person_max(self) -> float:
        return max(self.person.values(), default=0.0)

    def person_sustained_max(self) -> float:
        return max(self.person_sustained.values(), default=0.0)

    def person_sustained_now(self) -> float:
        """The current window's mean force on the most loaded part (N), for the viewer."""
        return max((math.fsum(r) / len(r) for r in self._recent.values() if r), default=0.0)

    def note_person(self, forces: Mapping[str, float]) -> None:
        for part, v in forces.items():
            self.person[part] = max(self.person.get(part, 0.0), v)
            recent = self._recent.setdefault(part, deque(maxlen=self.window))
            recent.append(v)
            # Until the window is full, the mean so far: a short motion is still measured.
            mean = math.fsum(recent) / len(recent)
            self.person_sustained[part] = max(self.person_sustained.get(part, 0.0), mean)

    def note_backoff(self, forces: Mapping[str, float]) -> None:
        """A tick of the back-off after an abort: counted in every peak, and apart."""
        self.note_person(forces)
        for part, v in forces.items():
            self.person_backoff[part] = max(self.person_backoff.get(part, 0.0), v)


class DressingRig:
    """Robot, person and sensing of one scene, advanced one control tick at a time."""

    def __init__(
        self,
        scene: DressingScene,
        person: PersonFollower,
        *,
        motion: MotionConfig,
        force: ForceConfig,
        safety: SafetyConfig,
        rig: RigConfig,
        sink: Sink | None = None,
    ) -> None:
        self.scene = scene
        self.person = person
        self.motion = motion
        self.force_config = force
        self.config = rig
        self.sink: Sink = sink or NullSink()
        self.ik = RobotIK(scene, motion)
        self.safety = SafetyMonitor(safety, trigger=force.threshold)
        self.pipeline = ForcePipeline(force)
        self.active = "right"
        self._tared = False  # whether the pipeline's tare is the active gripper's
        m = scene.model
        self.substeps = max(1, round(1.0 / (motion.control_rate * m.opt.timestep)))
        self._sensor = {s: m.sensor(scene.handles.wrist_force[s]) for s in SIDES}
        self._ft_site = {s: m.site(scene.handles.ft_site[s]).id for s in SIDES}
        self._endpoint = {s: m.site(scene.handles.endpoint_site[s]).id for s in SIDES}
        h = scene.handles.human
        self._contact = {
            f"{s}_{seg}": (m.sensor_adr[m.sensor(h.full(h.contact_sensors[s][seg])).id])
            for s in SIDES
            for seg in SEGMENTS
        }
        self._part_contact = {
            part: [int(m.sensor_adr[m.sensor(h.full(n)).id]) for n in names]
            for part, names in h.part_sensors.items()
        }
        self._back_x = scene.body.back_x
        body_names = [m.body(b).name for b in range(m.nbody)]
        self._geom_owner = np.array(
            [_owner(body_names[int(m.geom_bodyid[g])]) for g in range(m.ngeom)], dtype=object
        )
        # The stool is on the person's base body but is not the person.
        for name in h.geoms["stool"]:
            self._geom_owner[m.geom(h.full(name)).id] = "other"
        self.targets = {s: self.ik.endpoint(s) for s in SIDES}
        self._anchor = {k: v.copy() for k, v in self.targets.items()}
        self.timing = Timing()
        self.peaks = Peaks(window=self.force_config.window)
        self.tracking = Tracking()
        self._line: tuple[np.ndarray, bool] | None = None  # move_line's direction, watch
        self._square: np.ndarray | None = None
        self.ticks = 0
        self.last_sample: ForceSample | None = None
        self.fault: Callable[[DressingRig], None] | None = None
        """Called every tick just before physics (fault injection, see ``faults.py``)."""
        self._untangle()

    def _untangle(self) -> None:
        """Bring the arms out of contact with the robot's body before anything else.

        The scene's holding pose presses the left arm into the torso (see
        :meth:`RobotIK.untangle`); the arms are driven through the null-space trajectory, one
        IK iteration per control tick, then the rig holds 0.3 s so the jacket settles.
        """
        path = self.ik.untangle()
        if len(path) <= 1:
            return
        for q in path[1:]:
            self.ik.drive_to(q)
            self._advance()
        for _ in range(round(0.3 * self.motion.control_rate)):
            self._advance()
        self.targets = {s: self.ik.endpoint(s) for s in SIDES}
        self._anchor = {k: v.copy() for k, v in self.targets.items()}
        self.timing = Timing()

    # -- sensing ---------------------------------------------------------------------------

    def reading(self, side: str) -> np.ndarray:
        """The wrist force sensor of ``side`` in the robot base (world) frame (N)."""
        d = self.scene.data
        sensor = self._sensor[side]
        adr = int(sensor.adr[0])
        return to_world(d.sensordata[adr : adr + 3], d.site_xmat[self._ft_site[side]])

    def gripper(self, side: str) -> np.ndarray:
        """Where the gripper endpoint actually is (m, world)."""
        return self.scene.data.site_xpos[self._endpoint[side]].copy()

    def person_forces(self) -> dict[str, float]:
        """Magnitude of the net contact force on each part of the person (N): the arm
        segments ("right_forearm", ...), then the torso, the head (with the neck) and the legs."""
        data = self.scene.data.sensordata
        out = {k: float(np.linalg.norm(data[a : a + 3])) for k, a in self._contact.items()}
        for part, adrs in self._part_contact.items():
            out[part] = float(np.linalg.norm(sum(data[a : a + 3] for a in adrs)))
        return out

    def contact_sources(self) -> dict[str, float]:
        """Normal contact force on the person split by what touches them (N): the jacket
        ("cloth") or the robot itself ("robot"). Resistance the paper means comes through the
        cloth; a gripper bumping the arm is also real contact, but a different event."""
        m, d = self.scene.model, self.scene.data
        out = {"cloth": 0.0, "robot": 0.0}
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            owners = ["cloth" if g < 0 else self._geom_owner[g] for g in c.geom]
            if "person" not in owners:
                continue
            other = owners[1] if owners[0] == "person" else owners[0]
            if other in out:
                mujoco.mj_contactForce(m, d, i, f6)
                out[other] += abs(float(f6[0]))
        return out

    def tare(self, seconds: float = 0.2) -> None:
        """Hold still, average the active wrist reading and tare the pipeline on it.

        The force on the person is checked at every tick as in :meth:`tick`; the wrist has
        no windowed force before its tare, so it counts as 0 here.
        """
        n = max(1, round(seconds * self.motion.control_rate))
        readings = []
        for _ in range(n):
            self._advance()
            readings.append(self.reading(self.active))
            forces = self.person_forces()
            self.peaks.note_person(forces)
            self._stop_if_unsafe(self.safety.check(0.0, forces), 0.0, forces)
        self.pipeline.tare(np.array(readings))
        self._tared = True
        self.last_sample = None

    def restart_window(self) -> None:
        """Empty the detection window before a new watched motion, keeping the tare.

        The latest sample is the reference, so a load already on the wrist (the jacket resting
        on the arm after the previous detection) is not taken for a new resistance. Restarting
        on the tared zero instead made every motion that began in contact detect at its first
        sample, and Algorithm 1 then pushed a waypoint again and again within one segment.
        """
        self.pipeline.restart(self.last_sample)

    # -- stepping --------------------------------------------------------------------------

    def _advance(self) -> None:
        """Physics for one control period, with a warning check after every step."""
        m, d = self.scene.model, self.scene.data
        t0 = time.perf_counter()
        for _ in range(self.substeps):
            # One array read per step: indexing the counters one by one cost 4x as much.
            before = d.warning.number.copy()
            mujoco.mj_step(m, d)
            raised = np.flatnonzero(d.warning.number > before)
            if raised.size:
                i = int(raised[0])
                raise SimulationUnstable(
                    f"MuJoCo warning {_WARNING_NAMES[i]} at t = {d.time:.3f} s "
                    f"({_where(m, i, int(d.warning[i].lastinfo))}; {_fastest(m, d)})"
                )
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            raise SimulationUnstable(f"non-finite state at t = {d.time:.3f} s")
        self.timing.physics += time.perf_counter() - t0
        self.timing.sim_time += self.substeps * m.opt.timestep

    def tick(self) -> ForceSample:
        """One control period towards the current ``targets``."""
        self._tether()
        t_ik = self.ik.solve_time
        self.ik.step(self.targets)
        self.timing.ik += self.ik.solve_time - t_ik
        self.person.update(self.scene, self.gripper(self.person.side))
        if self.fault is not None:  # after the controls are written, so it can spoil them
            self.fault(self)
        self._advance()
        if self._line is not None:
            direction, watched = self._line
            self.tracking.note(
                watched=watched,
                direction=direction,
                target=self.targets[self.active],
                ik_endpoint=self.ik.endpoint(self.active),
                gripper=self.gripper(self.active),
            )
        sample = self.pipeline.update(self.reading(self.active))
        forces = self.person_forces()
        tier = self.safety.check(sample.F, forces)
        peaks = self.peaks
        if self._tared:
            peaks.wrist_windowed = max(peaks.wrist_windowed, abs(sample.F))
            peaks.wrist_combined = max(peaks.wrist_combined, sample.f)
        else:
            raw = float(np.linalg.norm(sample.reading))
            peaks.wrist_before_tare = max(peaks.wrist_before_tare, raw)
        peaks.note_person(forces)
        self.ticks += 1
        self.last_sample = sample
        self._log(sample, forces)
        self._stop_if_unsafe(tier, sample.F, forces)
        return sample

    @staticmethod
    def _stop_if_unsafe(tier: Tier, windowed: float, forces: Mapping[str, float]) -> None:
        if tier in (Tier.ABORT, Tier.HARD_FAIL):
            worst = max(forces, key=lambda k: forces[k])
            raise SafetyAbort(
                f"{tier.value}: windowed wrist force {abs(windowed):.1f} N, "
                f"largest force on the person {forces[worst]:.1f} N ({worst})"
            )

    def _log(self, sample: ForceSample, forces: Mapping[str, float]) -> None:
        sink = self.sink
        if isinstance(sink, NullSink):
            return
        sink.set_time(sim_time=self.timing.sim_time)
        sink.log_force(sample.reading, sample.F, self.force_config.threshold)
        sink.log_person_force(max(forces.values()), self.peaks.person_sustained_now())
        if self.ticks % self.config.log_every == 0:
            sink.log_state(self.scene.model, self.scene.data)
        if self.ticks % self.config.cloth_log_every == 0:
            from dressing_sim.scene.jacket import vertex_positions

            layout = self.scene.handles.jacket
            sink.log_cloth(
                vertex_positions(self.scene.model, self.scene.data, layout), layout.triangles
            )

    def set_active(self, side: str) -> None:
        """Make ``side`` the dressing gripper; the other one now follows it."""
        self.active = side
        self._tared = False
        self._anchor = {k: v.copy() for k, v in self.targets.items()}
        self._square = None

    def square_to(self, elbow: np.ndarray, shoulder: np.ndarray) -> None:
        """Hold the jacket so the active armhole faces along the upper arm (elbow -> shoulder).

        The held armhole hangs in the vertical plane through the two grippers; its normal is
        the horizontal perpendicular of the line between them. The passive gripper is kept
        ``tether`` from the active one, perpendicular to the upper arm's horizontal projection,
        on the jacket's side, so that normal follows the arm. Undone by :meth:`set_active`.
        """
        a = np.asarray(shoulder, dtype=float) - np.asarray(elbow, dtype=float)
        a[2] = 0.0
        norm = float(np.linalg.norm(a))
        if not np.isfinite(norm) or norm < 1e-6:
            self._square = None
            return
        a /= norm
        side = 1.0 if self.active == "right" else -1.0  # the passive gripper's side, +y or -y
        self._square = side * np.array([-a[1], a[0], 0.0])

    def _tether(self) -> None:
        # The passive gripper copies the active one's displacement, so the jacket moves as a
        # whole instead of stretching, but never comes closer to the person's back than
        # back_clearance and never further from the active gripper than tether.
        active = self.targets[self.active]
        passive_side = "left" if self.active == "right" else "right"
        if self._square is not None:
            passive = active + self.config.tether * self._square
            passive[0] = min(passive[0], self._back_x - self.config.back_clearance)
            self.targets[passive_side] = passive
            return
        passive = self._anchor[passive_side] + self.config.follow * (
            active - self._anchor[self.active]
        )
        passive[0] = min(passive[0], self._back_x - self.config.back_clearance)
        gap = passive - active
        dist = float(np.linalg.norm(gap))
        if dist > self.config.tether:
            passive = active + gap * (self.config.tether / dist)
        self.targets[passive_side] = passive

    def hold(self, seconds: float) -> None:
        """Keep the targets and let everything settle."""
        for _ in range(max(0, round(seconds * self.motion.control_rate))):
            self.tick()

    def move_line(
        self, goal: np.ndarray, *, watch: bool, threshold: float | None = None
    ) -> ForceSample | None:
        """Move the active gripper's target in a straight line to ``goal`` at the set speed.

        With ``watch`` the motion stops at the first sample whose |F| exceeds ``threshold``
        and returns it (the gripper stays there); otherwise, or when nothing resisted, it
        returns None once the gripper has arrived (or ``settle_time`` has passed).
        """
        goal = self.ik.check_target(self.active, goal)
        start = self.targets[self.active].copy()
        length = float(np.linalg.norm(goal - start))
        n = max(1, math.ceil(length / self.motion.step))
        limit = threshold if threshold is not None else self.force_config.threshold
        self._line = ((goal - start) / max(length, 1e-12), watch)  # zero for no line
        try:
            for k in range(1, n + 1):
                self.targets[self.active] = start + (goal - start) * (k / n)
                sample = self.tick()
                if watch and self.force_config.exceeds(sample.F, limit):
                    return sample
            settle = round(self.motion.settle_time * self.motion.control_rate)
            for _ in range(settle):
                if np.linalg.norm(self.gripper(self.active) - goal) < self.motion.arrive_tolerance:
                    break
                sample = self.tick()
                if watch and self.force_config.exceeds(sample.F, limit):
                    return sample
        except SafetyAbort as err:
            raise err.backed_off(*self._back_off(start)) from None
        finally:
            self._line = None
        return None

    def _back_off(self, start: np.ndarray) -> tuple[str, float]:
        """Retreat along the motion, unwatched, without letting a second abort escape.

        Returns the largest force on the person meanwhile and its part (("", 0.0) if the
        gripper had not moved); ``peaks.person_backoff`` has it per part, ``peaks.backoff``
        the rest."""
        here = self.targets[self.active].copy()
        direction = start - here
        dist = float(np.linalg.norm(direction))
        if dist < 1e-9:
            return ("", 0.0)
        back = here + direction * min(1.0, self.config.backoff / dist)
        n = max(1, math.ceil(min(dist, self.config.backoff) / self.motion.step))
        sources, at_abort = self.contact_sources(), self.gripper(self.active)
        lag = float(np.linalg.norm(at_abort - here))
        forces: dict[str, float] = {}
        above = 0
        for k in range(1, n + 1):
            self.targets[self.active] = here + (back - here) * (k / n)
            self.ik.step(self.targets)
            self._advance()
            # Not checked (it is already an abort) but counted: the peaks must include it.
            forces = self.person_forces()
            self.peaks.note_backoff(forces)
            above += max(forces.values()) > self.safety.config.abort
        end = self.gripper(self.active)
        self.peaks.backoff = BackOff(
            commanded=float(np.linalg.norm(back - here)),
            travel=float(np.linalg.norm(end - at_abort)),
            lag_start=lag,
            lag_end=float(np.linalg.norm(end - back)),
            ticks=n,
            above_abort=above,
            person_end=forces,
            sources_start=sources,
            sources_end=self.contact_sources(),
        )
        felt = self.peaks.person_backoff
        part = max(felt, key=lambda k: felt[k])
        return (part, felt[part]) if felt[part] > 0.0 else ("", 0.0)


def _owner(body: str) -> str:
    if body.startswith("human/"):
        return "person"
    if body.startswith("robot/"):
        return "robot"
    return "other"


def _fastest(model: mujoco.MjModel, data: mujoco.MjData) -> str:
    """Name the body of the fastest (or first non-finite) dof: where a divergence is."""
    speed = np.abs(data.qvel)
    bad = ~np.isfinite(speed)
    dof = int(np.flatnonzero(bad)[0]) if bad.any() else int(np.argmax(speed))
    body = model.body(int(model.dof_bodyid[dof])).name
    value = "non-finite" if bad.any() else f"{speed[dof]:.3g}"
    return f"fastest dof {dof} of body {body!r}: {value}"


def _where(model: mujoco.MjModel, warning: int, info: int) -> str:
    """Name what a warning's ``lastinfo`` points at (a dof for the bad-value warnings)."""
    if (
        warning
        in (
            mujoco.mjtWarning.mjWARN_BADQACC,
            mujoco.mjtWarning.mjWARN_BADQVEL,
            mujoco.mjtWarning.mjWARN_BADQPOS,
        )
        and 0 <= info < model.nv
    ):
        jnt = int(model.dof_jntid[info])
        body = model.body(int(model.jnt_bodyid[jnt])).name
        return f"dof {info}, joint {model.joint(jnt).name!r} of body {body!r}"
    if warning == mujoco.mjtWarning.mjWARN_BADCTRL and 0 <= info < model.nu:
        return f"actuator {model.actuator(info).name!r}"
    return f"info {info}"
