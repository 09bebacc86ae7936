"""One dressing trial: perceive, then dress the right arm and then the left, iterating each path.

Per arm: the person moves the hand to the chosen start and holds it there; the robot brings
the armhole over the hand from beyond it (unwatched), the rig tares the wrist sensor, and
Algorithm 1 (``optimise_path``, unchanged from the synthetic benchmark) refines the gripper
path W0 = {P_hand, P_elbow, P_shoulder} + grip offset through the physics probe. If the last
iteration still felt resistance, the final path is executed once more (safety monitored, not
updated), so the jacket ends where the optimiser's answer puts it. The other gripper holds
the other side of the jacket, tethered (see :mod:`dressing_sim.dressing.rig`).

The record keeps, per arm: every iteration's path and energy, every detection, the final path's
error against the user's ground-truth path (the paper's error: the sum over waypoints of the
distance to the ground-truth polyline, plus the mean per waypoint), the peak wrist and person
forces, and whether the armhole ended around the upper arm. The ground truth is computed from
the profile for this evaluation only; nothing in the loop sees it.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from dressing_sim._checks import boolean, integer, real
from dressing_sim.dressing.faults import FaultConfig, FaultInjector
from dressing_sim.dressing.motion import MotionConfig
from dressing_sim.dressing.person import PersonFollower
from dressing_sim.dressing.probe import RESISTANCE_POINTS, PhysicsProbe, Snapshot
from dressing_sim.dressing.rig import DressingRig, RigConfig, Tracking
from dressing_sim.errors import ConfigError, InvalidName, ProbeAborted
from dressing_sim.io import json_plain
from dressing_sim.optim.algorithm import OptimisationResult, OptimiserConfig, optimise_path
from dressing_sim.optim.rules import make_rule, resolve_rule, rule_source
from dressing_sim.record.sink import NullSink, Sink
from dressing_sim.scene.compose import JACKET_RESOLUTIONS, DressingScene, SceneOptions, build_scene
from dressing_sim.scene.jacket import vertex_positions
from dressing_sim.scene.robot import SIDES
from dressing_sim.sensing.force import NOISE_LEVEL, ForceConfig
from dressing_sim.sensing.safety import SafetyConfig
from dressing_sim.synthetic.geometry import Polyline
from dressing_sim.users import UserProfile
from dressing_sim.users.truth import ArmKinematics, ground_truth_path

if TYPE_CHECKING:
    from dressing_sim.dressing.perceive import Perception

PERCEPTION_MODES = ("vision", "truth")
LEARNING_RATES = (1e-4, 0.2)
"""Range of ``TrialConfig.learning_rate``: m, or m per N for sgd and momentum."""


@dataclass(frozen=True, kw_only=True)
class TrialConfig:
    """Everything that decides a trial besides the user."""

    optimiser: str = "adam"
    """Update rule: adam, sgd, momentum, adagrad, rmsprop, or your own as MODULE:CLASS or
    FILE.py:CLASS (see :func:`dressing_sim.optim.rules.resolve_rule`)."""
    learning_rate: float = 0.02
    """Learning rate of the update rule; 1e-4-0.2. In m for adam, adagrad and rmsprop, whose
    steps are normalised (Adam's first step is about this per axis); in m per N for sgd and
    momentum, whose step is this times the force (0.02 moves a 5 N detection 0.1 m)."""
    t_max: int = 8
    """Most iterations per arm (the paper's robot: 8); 1-50."""
    tau_energy: float = 0.0
    """Energy at or below which an arm's path counts as converged (N; the paper: 0)."""
    seed: int = 0
    """Seed of the trial: sensor noise and the hand-movement samples for the GMM."""
    jacket: str = "default"
    """Jacket resolution: default or coarse."""
    perception: str = "vision"
    """Where the start and W0 come from: "vision" (depth camera, forest, GMM) or "truth"
    (the simulator's landmarks; an ablation)."""
    sensor_noise: float = NOISE_LEVEL
    """Per-axis wrist sensor noise (N); 0 turns it off."""
    approach: float = 0.05
    """How far beyond the hand the armhole starts its approach (m); 0.02-0.3. 0.10 until
    2026-12-18; the shorter one puts more armholes on (docs/physics.md, "A shorter
    approach")."""
    approach_rise: float = 0.0
    """How far below the start the approach comes in before it rises straight up to the
    start (m); 0-0.2, 0 (a straight approach) by default. An option under study: see
    docs/physics.md, "An approach that rises to the start"."""
    settle: float = 1.0
    """Time the person takes to move the hand to the start before the robot comes (s)."""
    motion: MotionConfig = field(default_factory=MotionConfig)
    force: ForceConfig = field(default_factory=ForceConfig)
    """Window, threshold, test and direction of the resistance detector. Its rate, noise and
    noise seed come from ``motion.control_rate``, ``sensor_noise`` and ``seed``, and are
    refused here."""
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    rig: RigConfig = field(default_factory=RigConfig)
    fault: FaultConfig = field(default_factory=FaultConfig)
    """An injected fault, for robustness tests (none by default)."""
    w0_offset: float = 0.0
    """Moves W0's elbow and shoulder waypoints this far below the perceived upper arm (m),
    perpendicular to it; the hand stays. A controlled perception error (the arm seen too low)
    for perturbation studies and regression baselines; 0-0.2, 0 (off) by default."""
    resistance_point: str = "target"
    """The point a resistance returns to Algorithm 1, which moves it: "target" (the
    gripper's commanded point, the default) or "gripper" (where the simulated gripper
    endpoint is; it trails the target by about 1 cm, see ``tracking`` in the records)."""
    beyond_jacket_reach: bool = False
    """Dress the second arm even when its start is farther from the dressed side than the
    jacket reaches (``rig.tether``). The robot then drags the dressed side across the back,
    as it did before that check; for timing a trial with both arms in physics and for
    studying that failure. Off by default: the arm is recorded ``unreachable``."""

    def __post_init__(self) -> None:
        resolve_rule(self.optimiser, "optimiser")
        if self.jacket not in JACKET_RESOLUTIONS:
            raise InvalidName("jacket", self.jacket, JACKET_RESOLUTIONS)
        if self.perception not in PERCEPTION_MODES:
            raise InvalidName("perception", self.perception, PERCEPTION_MODES)
        if self.resistance_point not in RESISTANCE_POINTS:
            raise InvalidName("resistance_point", self.resistance_point, RESISTANCE_POINTS)
        real("learning_rate", self.learning_rate, *LEARNING_RATES, "m")
        real("tau_energy", self.tau_energy, 0.0, 1e6, "N")
        real("sensor_noise", self.sensor_noise, 0.0, 5.0, "N")
        real("approach", self.approach, 0.02, 0.3, "m")
        real("approach_rise", self.approach_rise, 0.0, 0.2, "m")
        real("settle", self.settle, 0.0, 10.0, "s")
        real("w0_offset", self.w0_offset, 0.0, 0.2, "m")
        boolean("beyond_jacket_reach", self.beyond_jacket_reach)
        integer("t_max", self.t_max, 1, 50)
        integer("seed", self.seed, 0)
        # A trial sets these three from its own fields (force_config); a value given here
        # would be ignored, so it is refused instead.
        defaults = ForceConfig()
        for name, where in (
            ("rate_hz", "motion.control_rate (the force is read once per control tick)"),
            ("noise_std", "sensor_noise"),
            ("noise_seed", "seed (the trial's seed seeds the noise)"),
        ):
            if getattr(self.force, name) != getattr(defaults, name):
                raise ConfigError(f"force.{name}", f"is set by the trial: use {where} instead")
        if self.force.threshold >= self.safety.warn:
            raise ConfigError(
                "threshold",
                f"must be below the warn tier ({self.safety.warn:g} N); "
                f"got {self.force.threshold:g} N",
            )

    def rise(self) -> np.ndarray:
        """The approach's last leg as a vector (m): straight up, ``approach_rise`` long. The
        start rule (``perceive``) checks the point it begins at, the start minus this."""
        return np.array([0.0, 0.0, self.approach_rise])

    def force_config(self) -> ForceConfig:
        f = self.force
        return ForceConfig(
            rate_hz=self.motion.control_rate,
            window=f.window,
            threshold=f.threshold,
            noise_std=self.sensor_noise,
            noise_seed=self.seed,
            detect=f.detect,
            direction=f.direction,
        )

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class ArmPlan:
    """What perception hands to the dressing of one arm."""

    start_pose: dict[str, float]
    """The arm's joint angles with the hand at the chosen start (rad)."""
    initial_path: np.ndarray
    """W0 for the gripper: hand, elbow, shoulder (as perceived) plus the grip offset (m)."""
    perceived: dict[str, list[float] | None]
    """The perceived hand, elbow and shoulder (m) or None where perception failed."""
    blocked: str | None = None
    """Why the arm cannot be dressed from this start (the jacket does not reach), or None."""


def grip_offset(scene: DressingScene) -> np.ndarray:
    """Gripper endpoint minus the armhole centre in the flat held jacket (m).

    The path is the gripper's; the armhole is what must travel along the arm.
    """
    layout = scene.handles.jacket
    centre = layout.rest_positions[layout.right_armhole].mean(axis=0)
    return np.asarray(layout.shoulder_positions[0] - centre, dtype=float)


def jacket_on(scene: DressingScene, side: str) -> dict[str, Any]:
    """Does the armhole loop encircle the upper arm near the shoulder?

    The loop is projected along the upper-arm axis (elbow -> shoulder): it encircles the arm
    when its winding number around the axis in that projection is above one half (the linking
    number of the loop with the axis line), and it is near the shoulder when the mean position
    of its vertices along the axis lies between 40% of the way from the elbow and 50% of an
    upper-arm length past the shoulder (``fraction``). A best-fit plane through the loop (the
    first version of this test) is meaningless once the loop folds over the shoulder (its
    vertices then spread 10-15 cm along the plane's normal); the projection needs no plane.
    """
    m, d = scene.model, scene.data
    layout = scene.handles.jacket
    loop = vertex_positions(m, d, layout)[getattr(layout, f"{side}_armhole")]
    h = scene.handles.human
    elbow = d.site_xpos[h.site_id(m, side, "elbow")].copy()
    shoulder = d.site_xpos[h.site_id(m, side, "shoulder")].copy()
    axis = shoulder - elbow
    length = float(np.linalg.norm(axis))
    if length < 1e-9:
        return {"on": False, "fraction": None, "winding": 0.0}
    a = axis / length
    rel = loop - elbow
    frac = float(np.mean(rel @ a)) / length
    helper = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(a, helper)
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    angles = np.arctan2(rel @ v, rel @ u)
    turns = np.diff(np.concatenate([angles, angles[:1]]))
    turns = (turns + np.pi) % (2 * np.pi) - np.pi
    winding = float(abs(turns.sum()) / (2 * np.pi))
    on = bool(winding > 0.5 and 0.4 <= frac <= 1.5)
    return {"on": on, "fraction": frac, "winding": round(winding, 6)}


def armhole_at_start(scene: DressingScene, side: str, w0: np.ndarray) -> dict[str, float]:
    """Where the armhole is when the path starts, against the hand, along the approach (m).

    Measured once the approach has ended, along :func:`approach_direction` (positive: beyond
    the hand, away from the robot). The armhole goes on only when the hand is in it as the
    gripper sets off, and in Table II most armholes that end off were short of the hand here.
    ``to_hand`` (armhole centre minus hand) is the sum of two parts: ``aim_to_hand``, the
    perceived hand (where the robot aims the armhole) minus the hand, which is perception's
    error, and ``to_aim``, the armhole centre minus the perceived hand, which is how far the
    cloth lags or leads where the gripper put it. ``across_hand`` is how far the armhole centre
    is from the hand across the approach (m, at least 0): a hand off the armhole's centre by
    most of its half-width (0.10-0.12 m in the flat jacket) meets the cloth beside the hole.
    """
    m, d = scene.model, scene.data
    layout = scene.handles.jacket
    centre = vertex_positions(m, d, layout)[getattr(layout, f"{side}_armhole")].mean(axis=0)
    hand = d.site_xpos[scene.handles.human.site_id(m, side, "hand")]
    aim = np.asarray(w0[0], dtype=float) - grip_offset(scene)
    a = approach_direction(w0)
    rel = centre - hand
    return {
        "to_hand": float(rel @ a),
        "aim_to_hand": float((aim - hand) @ a),
        "to_aim": float((centre - aim) @ a),
        "across_hand": float(np.linalg.norm(rel - (rel @ a) * a)),
    }


def path_error(path: np.ndarray, truth: np.ndarray) -> dict[str, float]:
    """The paper's error of a path against the ground truth (sum and mean over waypoints, m)."""
    dist = Polyline(truth).distances(np.asarray(path, dtype=float))
    return {"sum": float(dist.sum()), "mean": float(dist.mean()), "max": float(dist.max())}


@dataclass(kw_only=True)
class ArmRecord:
    """What one arm of a trial did; :meth:`to_dict` is its entry in the record's ``arms``."""

    side: str
    """``right`` or ``left``."""
    result: OptimisationResult | None
    """Algorithm 1's result; None for an arm not attempted or stopped before it began."""
    termination: str
    """Algorithm 1's termination, or why the arm stopped (``safety_abort``, ``unstable``,
    ``unreachable``, or ``skipped`` after the other arm stopped)."""
    message: str
    """Why an arm ended otherwise than ``converged`` or ``t_max`` (empty if it did not)."""
    truth: np.ndarray
    """The user's ground-truth path for this start (m, world; evaluation only)."""
    initial_path: np.ndarray
    """W0, the perceived hand, elbow and shoulder plus the grip offset (m, world)."""
    executed: list[list[list[float]]] = field(default_factory=list)
    """Per iteration, the gripper target where each of its motions ended (m, world)."""
    jacket_on: dict[str, Any] = field(default_factory=lambda: {"on": False})
    """:func:`jacket_on` at the arm's end."""
    peak_wrist_windowed: float = 0.0
    """Largest windowed wrist force |F| after the arm's tare (N)."""
    peak_wrist_combined: float = 0.0
    """Largest tared wrist force |g| after the arm's tare (N)."""
    peak_person: dict[str, float] = field(default_factory=dict)
    """Largest contact force per body part in one tick (N)."""
    peak_person_sustained: dict[str, float] = field(default_factory=dict)
    """Largest mean force per body part over the force window's ticks (N)."""
    perceived: dict[str, list[float] | None] = field(default_factory=dict)
    """The landmarks perception found in the start pose (m, world; None where it did not)."""
    sources: list[dict[str, float]] = field(default_factory=list)
    """Per resistance the probe returned: normal contact force on the person from the cloth
    and from the robot (N)."""
    changes: list[float] = field(default_factory=list)
    """Per resistance the probe returned: the windowed change F it was detected on (N);
    negative when the force fell."""
    peak_wrist_before_tare: float = 0.0
    """Largest raw wrist reading before the tare, the approach and static load in it (N)."""
    peak_person_backoff: dict[str, float] = field(default_factory=dict)
    """Largest force per body part while the gripper backed off after a safety abort (N;
    empty without one). ``peak_person`` counts it too."""
    backoff: dict[str, Any] = field(default_factory=dict)
    """What that retreat did (:class:`~dressing_sim.dressing.rig.BackOff`; empty without one)."""
    grippers: list[list[float]] = field(default_factory=list)
    """Per resistance the probe returned: where the simulated gripper endpoint was (m, world).
    The detection's ``point``, which Algorithm 1 moves, is the endpoint's target, or this with
    ``resistance_point="gripper"``."""
    tracking: dict[str, dict[str, float]] = field(default_factory=lambda: Tracking().to_dict())
    """How far the gripper trailed its moving target (:class:`~dressing_sim.dressing.rig.Tracking`;
    no ticks for an arm that did not move)."""
    armhole_start: dict[str, float] = field(default_factory=dict)
    """Where the armhole was against the hand when the path started
    (:func:`armhole_at_start`; empty for an arm whose approach did not end)."""

    def to_dict(self) -> dict[str, Any]:
        res = self.result
        final = res.final_path if res is not None else self.initial_path
        out: dict[str, Any] = {
            "side": self.side,
            "termination": self.termination,
            "message": self.message,
            # False for an arm not attempted (blocked, skipped) or stopped before Algorithm 1
            # began: its "final" path is W0 and says nothing about the optimiser.
            "optimised": res is not None,
            "iterations": res.iterations if res is not None else 0,
            "energies": list(res.energies) if res is not None else [],
            "detections": [det_to_dict(d) for d in res.detections] if res is not None else [],
            "paths": [p.tolist() for p in res.paths]
            if res is not None
            else [self.initial_path.tolist()],
            "initial_path": self.initial_path.tolist(),
            "final_path": np.asarray(final).tolist(),
            "truth": self.truth.tolist(),
            "error_initial": path_error(self.initial_path, self.truth),
            "error_final": path_error(final, self.truth),
            "jacket_on": self.jacket_on,
            "peak_wrist_windowed": self.peak_wrist_windowed,
            "peak_wrist_combined": self.peak_wrist_combined,
            "peak_wrist_before_tare": self.peak_wrist_before_tare,
            "peak_person": self.peak_person,
            "peak_person_sustained": self.peak_person_sustained,
            "peak_person_backoff": self.peak_person_backoff,
            "backoff": self.backoff,
            "perceived": self.perceived,
            "resistance_sources": self.sources,
            "resistance_changes": self.changes,
            "resistance_grippers": self.grippers,
            "tracking": self.tracking,
            "armhole_start": self.armhole_start,
        }
        return out


def det_to_dict(det: Any) -> dict[str, Any]:
    return {
        "iteration": det.iteration,
        "segment": det.segment,
        "point": np.asarray(det.point).tolist(),
        "force": np.asarray(det.force).tolist(),
        "magnitude": det.magnitude,
        "updated_point": np.asarray(det.updated_point).tolist(),
    }


def make_rig(
    scene: DressingScene, person: PersonFollower, config: TrialConfig, sink: Sink | None = None
) -> DressingRig:
    """The rig a trial drives, with the motion, force, safety and rig settings of ``config``."""
    return DressingRig(
        scene,
        person,
        motion=config.motion,
        force=config.force_config(),
        safety=config.safety,
        rig=config.rig,
        sink=sink,
    )


@dataclass(frozen=True)
class TrialStart:
    """What a trial starts from, before either arm moves."""

    scene: DressingScene
    offset: np.ndarray
    """Gripper endpoint minus the armhole centre (m; :func:`grip_offset`)."""
    person: PersonFollower
    perception: Perception
    rig: DressingRig


def start_trial(
    profile: UserProfile,
    config: TrialConfig,
    *,
    sink: Sink | None = None,
    scene: DressingScene | None = None,
) -> TrialStart:
    """Build the scene (or take ``scene``), perceive, and make the rig, as every trial does.

    Raises :class:`~dressing_sim.errors.ProbeAborted` when perception fails or the robot cannot
    take its hold pose; :func:`run_trial` records that as a failed trial.
    """
    from dressing_sim.dressing.perceive import perceive

    scene = scene or build_scene(profile.body, SceneOptions(jacket=config.jacket))
    offset = grip_offset(scene)
    person = PersonFollower(profile, offset)
    perception = perceive(scene, profile, config, offset, sink=sink)
    rig = make_rig(scene, person, config, sink)
    return TrialStart(scene, offset, person, perception, rig)


def run_trial(
    profile: UserProfile,
    config: TrialConfig,
    *,
    trial: int = 0,
    sink: Sink | None = None,
    scene: DressingScene | None = None,
    recording_trial: int | None = None,
) -> dict[str, Any]:
    """Run one trial and return its record (a JSON-ready dict; ``wall_time`` and ``timing``
    are the only machine-dependent fields).

    ``recording_trial`` is the trial's value on the recording's ``trial`` timeline (default
    ``trial``): :func:`~dressing_sim.dressing.experiment.run_trials` numbers the trials of a
    whole run, so that the trials of several users and update rules stay apart in one
    recording. It changes nothing else.
    """
    t0 = time.perf_counter()
    sink = sink or NullSink()
    # Every timeline from the trial's start: nothing of this trial lands at the previous
    # trial's last iteration or sim_time.
    shown = trial if recording_trial is None else recording_trial
    sink.set_time(trial=shown, iteration=0, sim_time=0.0)
    sink.log_text(
        f"trial {shown}: {profile.name}, {config.optimiser}, trial {trial} (seed {config.seed})"
    )
    try:
        start = start_trial(profile, config, sink=sink, scene=scene)
    except ProbeAborted as err:
        # Nothing was dressed: the trial is recorded as failed and the experiment goes on.
        return _failed(profile, config, trial, err, time.perf_counter() - t0)
    scene, offset, person, rig = start.scene, start.offset, start.person, start.rig
    perception = start.perception
    kin = ArmKinematics(profile)
    plans: dict[str, ArmPlan] = perception.plans
    if config.w0_offset > 0.0:
        plans = {k: _perturbed(v, config.w0_offset) for k, v in plans.items()}
    fault = rig.fault = FaultInjector(config.fault)
    if not isinstance(sink, NullSink):
        sink.log_model(scene.model)
    arms: list[ArmRecord] = []
    stopped: str | None = None
    try:
        for side in SIDES:
            plan = plans[side]
            truth = ground_truth_path(
                profile, side, plan.start_pose, grip_offset=offset, kinematics=kin
            )
            if stopped is not None:
                arms.append(_skipped(side, plan, truth, f"not attempted: {stopped}"))
                continue
            blocked = plan.blocked or _out_of_jacket_reach(rig, side, plan, config)
            if blocked is not None:
                sink.set_context(side=side)
                sink.set_time(iteration=0)  # not the other arm's last iteration
                sink.log_path("truth", truth)
                sink.log_path("initial", plan.initial_path)
                sink.log_text(f"{side} arm unreachable: {blocked}", level="WARN")
                arms.append(_skipped(side, plan, truth, blocked, termination="unreachable"))
                stopped = "unreachable"
                continue
            arm = _dress_arm(rig, person, side, plan, truth, config, sink)
            arms.append(arm)
            if arm.termination not in ("converged", "t_max"):
                stopped = arm.termination
        ends = {a.side: jacket_on(scene, a.side) for a in arms}
    finally:
        fault.undo()  # a scene passed in is left as it came
    terminations = [a.termination for a in arms]
    ok = all(t in ("converged", "t_max") for t in terminations)
    success = ok and all(e["on"] for e in ends.values())
    rig.timing.total = time.perf_counter() - t0
    record: dict[str, Any] = {
        "user": profile.name,
        "trial": trial,
        "seed": config.seed,
        "optimiser": config.optimiser,
        "settings": settings_digest(profile, config),
        "arms": [a.to_dict() for a in arms],
        "jacket_on_end": ends,
        "success": success,
        "termination": next((t for t in terminations if t != "converged"), "converged"),
        "iterations": sum(a.result.iterations if a.result else 0 for a in arms),
        "energy": sum(sum(a.result.energies) if a.result else 0.0 for a in arms),
        "peak_person_force": max(
            (max(a.peak_person.values(), default=0.0) for a in arms), default=0.0
        ),
        "peak_person_force_sustained": max(
            (max(a.peak_person_sustained.values(), default=0.0) for a in arms), default=0.0
        ),
        "peak_wrist_windowed": max(a.peak_wrist_windowed for a in arms),
        "safety_events": len(rig.safety.events),
        "perception": perception.summary,
        "sim_time": rig.timing.sim_time,
        "wall_time": rig.timing.total,
        "timing": rig.timing.to_dict(),
    }
    return record


def settings_digest(profile: UserProfile, config: TrialConfig) -> str:
    """SHA-256 of everything a trial depends on: the profile, the config (its seed included)
    and the code of your own update rule. Records keep it, so a resume can tell whether a
    finished trial is one these settings would run."""
    payload = {
        "user": profile.to_dict(),
        "trial": config.to_dict(),
        "rule": rule_source(config.optimiser),
    }
    text = json.dumps(json_plain(payload), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def below_arm(elbow: np.ndarray, shoulder: np.ndarray) -> np.ndarray:
    """Unit vector perpendicular to the upper arm (elbow -> shoulder), pointing down."""
    axis = np.asarray(shoulder, dtype=float) - np.asarray(elbow, dtype=float)
    axis = axis / max(float(np.linalg.norm(axis)), 1e-9)
    down = np.array([0.0, 0.0, -1.0])
    v = down - (down @ axis) * axis
    return v / max(float(np.linalg.norm(v)), 1e-9)


def _perturbed(plan: ArmPlan, offset: float) -> ArmPlan:
    """The plan with W0's elbow and shoulder moved ``offset`` below the perceived upper arm."""
    from dataclasses import replace

    w0 = plan.initial_path.copy()
    w0[1:] += offset * below_arm(w0[-2], w0[-1])
    return replace(plan, initial_path=w0)


def _failed(
    profile: UserProfile, config: TrialConfig, trial: int, err: ProbeAborted, wall: float
) -> dict[str, Any]:
    return {
        "user": profile.name,
        "trial": trial,
        "seed": config.seed,
        "optimiser": config.optimiser,
        "settings": settings_digest(profile, config),
        "arms": [],
        "jacket_on_end": {},
        "success": False,
        "termination": err.reason,
        "message": str(err),
        "iterations": 0,
        "energy": 0.0,
        "peak_person_force": 0.0,
        "peak_person_force_sustained": 0.0,
        "peak_wrist_windowed": 0.0,
        "safety_events": 0,
        "perception": {},
        "sim_time": 0.0,
        "wall_time": wall,
        "timing": {"physics": 0.0, "ik": 0.0, "other": wall, "total": wall, "sim_time": 0.0},
    }


def _out_of_jacket_reach(
    rig: DressingRig, side: str, plan: ArmPlan, config: TrialConfig
) -> str | None:
    """Would bringing the armhole to this start drag the other, dressed side of the jacket?

    Checked against where the other gripper actually is, so it also catches a first arm that
    ended away from its planned shoulder. The first arm has nothing dressed to drag.
    """
    if side == SIDES[0] or config.beyond_jacket_reach:
        return None
    other = rig.targets[SIDES[0]]
    gap = float(np.linalg.norm(plan.initial_path[0] - other))
    if gap <= config.rig.tether:
        return None
    return (
        f"the {side} start is {gap:.2f} m from the {SIDES[0]} gripper, more than "
        f"rig.tether = {config.rig.tether:.2f} m: the jacket does not reach"
    )


def _skipped(
    side: str, plan: ArmPlan, truth: np.ndarray, why: str, *, termination: str = "skipped"
) -> ArmRecord:
    return ArmRecord(
        side=side,
        result=None,
        termination=termination,
        message=why,
        truth=truth,
        initial_path=plan.initial_path,
        perceived=plan.perceived,
    )


def _dress_arm(
    rig: DressingRig,
    person: PersonFollower,
    side: str,
    plan: ArmPlan,
    truth: np.ndarray,
    config: TrialConfig,
    sink: Sink,
) -> ArmRecord:
    scene = rig.scene
    rig.set_active(side)
    rig.peaks.reset()
    rig.tracking.reset()
    # The context first: iteration 0 then clears this arm's, not the other arm's, detections.
    sink.set_context(side=side)
    sink.set_time(iteration=0)
    sink.log_path("truth", truth)
    sink.log_path("initial", plan.initial_path)
    executed: list[list[list[float]]] = []
    sources: list[dict[str, float]] = []
    changes: list[float] = []
    grippers: list[list[float]] = []
    result: OptimisationResult | None = None
    termination, message = "converged", ""
    start: dict[str, float] = {}
    try:
        # The person moves the hand to the start while the robot waits.
        w0 = plan.initial_path
        approach(rig, person, side, plan.start_pose, w0, config)
        start = armhole_at_start(scene, side, w0)
        probe = PhysicsProbe(rig, w0[0], point=config.resistance_point)
        sources, changes, grippers = probe.sources, probe.changes, probe.grippers

        def on_iteration(t: int, path: np.ndarray, energy: float, dets: list[Any]) -> None:
            executed.append([p.tolist() for p in probe.executed])
            sink.set_time(iteration=t)
            sink.log_path("current", path)
            sink.log_path("executed", np.array(probe.executed))
            sink.log_energy(t, energy)
            for det in dets:
                sink.log_detection(det.point, det.force, det.magnitude)

        rule = make_rule(config.optimiser, learning_rate=config.learning_rate)
        opt = OptimiserConfig(
            tau_g=config.force.threshold, tau_energy=config.tau_energy, t_max=config.t_max
        )
        result = optimise_path(w0, probe, rule, opt, on_iteration=on_iteration)
        termination = result.termination
        # An iteration cut short by an abort never reaches on_iteration; show what it met.
        cut_short = [d for d in result.detections if d.iteration > result.iterations]
        for det in cut_short:
            sink.set_time(iteration=det.iteration)
            sink.log_detection(det.point, det.force, det.magnitude)
        if result.energies and result.energies[-1] > 0.0 and termination in ("t_max", "converged"):
            _execute(rig, probe, result.final_path)
        elif termination not in ("t_max", "converged"):
            message = result.message
    except ProbeAborted as err:
        termination, message = err.reason, str(err)
    on = jacket_on(scene, side)
    person.following = False
    return ArmRecord(
        side=side,
        result=result,
        termination=termination,
        message=message,
        truth=truth,
        initial_path=plan.initial_path,
        executed=executed,
        jacket_on=on,
        peak_wrist_windowed=rig.peaks.wrist_windowed,
        peak_wrist_combined=rig.peaks.wrist_combined,
        peak_person=dict(rig.peaks.person),
        peak_person_sustained=dict(rig.peaks.person_sustained),
        perceived=plan.perceived,
        sources=sources,
        changes=changes,
        peak_wrist_before_tare=rig.peaks.wrist_before_tare,
        peak_person_backoff=dict(rig.peaks.person_backoff),
        backoff=rig.peaks.backoff.to_dict() if rig.peaks.backoff is not None else {},
        grippers=grippers,
        tracking=rig.tracking.to_dict(),
        armhole_start=start,
    )


def approach_direction(w0: np.ndarray) -> np.ndarray:
    """Direction in which the armhole is brought over the hand (unit, world).

    The flat jacket faces +x (towards the person) in the grippers' fixed frame, so a hand
    passes through its armhole only by relative motion along x. Approaching along the arm axis
    alone (which for a hand held low behind the hip is mostly vertical) slid the armhole up
    beside the hand without threading it. The approach is +x plus the forearm's direction
    (hand -> elbow) weighted by its +x component, normalised. Squared to the first arm
    (:meth:`DressingRig.square_to`), the held armhole faces between +x and that arm, 5-51
    degrees from +x at the tare in Table II; approaching along the arm instead put fewer
    armholes on (docs/physics.md, "The 0.05 m approach as the default").
    """
    u = np.asarray(w0[1] - w0[0], dtype=float)
    u = u / max(float(np.linalg.norm(u)), 1e-9)
    n = np.array([1.0, 0.0, 0.0])
    a = n + max(0.0, float(u @ n)) * u
    return a / float(np.linalg.norm(a))


def approach(
    rig: DressingRig,
    person: PersonFollower,
    side: str,
    start_pose: dict[str, float],
    w0: np.ndarray,
    config: TrialConfig,
) -> None:
    """Person to the start; armhole over the hand from beyond it (unwatched); tare; follow.

    ``w0`` is the paper's W0, hand, elbow and shoulder plus the grip offset (3 x 3, m): the
    armhole is brought to ``w0[0]``, the jacket is squared to the upper arm ``w0[1] -> w0[2]``
    and the approach comes along :func:`approach_direction`. With ``config.approach_rise``
    the armhole comes in that far below the start and ends by rising straight up to it, so its
    lower rim meets the hanging hand from below."""
    w0 = np.asarray(w0, dtype=float)
    if w0.shape != (3, 3):
        raise ConfigError("w0", f"must be hand, elbow and shoulder (3 x 3, m); got {w0.shape}")
    person.following = False
    person.aim(rig.scene, side, start_pose)
    if side == "right":
        # The first arm: hold the jacket squared to it so the armhole faces along the upper
        # arm (perceived W0, elbow -> shoulder). The left arm is dressed with the right side
        # already on, where a rigid grip pulls the jacket across the back: tethered as before.
        rig.square_to(w0[1], w0[2])
    rig.hold(config.settle)
    a = approach_direction(w0)
    below = config.rise()
    rig.move_line(w0[0] - config.approach * a - below, watch=False)
    if config.approach_rise > 0.0:
        rig.move_line(w0[0] - below, watch=False)
    rig.move_line(w0[0], watch=False)
    rig.hold(0.2)
    rig.tare()
    person.begin(side, start_pose)


def _execute(rig: DressingRig, probe: PhysicsProbe, path: np.ndarray) -> None:
    """Run a path from the start once, without updating it (the safety monitor still runs)."""
    probe.move_to(path[0])
    for p in path[1:]:
        rig.move_line(p, watch=False)


__all__ = [
    "Snapshot",
    "TrialConfig",
    "armhole_at_start",
    "grip_offset",
    "jacket_on",
    "path_error",
    "run_trial",
]
