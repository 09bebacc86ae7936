"""Which of IK's limits hold a gripper back from its target, per user (a diagnostic).

    .venv/bin/python experiments/ik_limits.py [--users user1 user4] [--w0-offset 0.1]
        [--jacket coarse] [--seed 0] [--held 0.01] [--resistance-point target|gripper]
        [--detect both|rising] [--direction change|signed] [--damping MU [--below S]]

``tracking`` in a trial's record splits how far the gripper trails its target into IK's part
and the servos' (``experiments/gripper_lag.py``). In Table II IK's part is nil; from a W0 10 cm
below the true path it is centimetres. This runs one trial per user with IK watched at every
control tick (``RobotIK.step``; perception's reach checks and other pose solves are not
counted): before the step it takes IK's endpoint's distance from its target, per gripper, and
after the solve it evaluates every limit the solve had (joint range, joint speed, collision
avoidance) at the same configuration and keeps the rows the step left without slack. The
solve is mink's own, unchanged, so the trial is the one ``dressing-sim dress`` runs (this
prints whether its record equals a plain run's, wall times aside).

A step is *held back* when IK's endpoint was further than ``--held`` from its target before
it (the target advances 1 mm per tick, so an IK that keeps up is about that far). For the
right arm's held-back steps this prints how many had each kind of limit tight on that arm's
joints, the rows tight most often, and how many had none (then the position task gave way
to the others: the fixed gripper orientation, the posture). Over all its steps, it counts
how often each joint was at a speed bound and how often at the bound opposite the one it
was at in the step before (a chattering joint flips at nearly every step); for the joint
that flips most, how far the simulated joint moves in the control periods where IK's step
of it reverses, and whether it reverses too. Then where it flips, against the arm's other
steps: the joint's angle and the least singular value of the arm's frame task Jacobian (near
0, a singularity), and along each flipping step how much the task's error falls against
what IK's linear model of it predicts.

Then, for each resistance the physics probe returned, whether IK was held back at that tick,
how far the gripper was from its target, and whether the update stepped towards the true
path (as ``experiments/towards_truth.py`` judges it) seen from the returned point and from
the target; the two differ with ``--resistance-point gripper``. A resistance at the fixed
final waypoint moves no waypoint, so it is counted apart. docs/physics.md quotes the figures
("Which limit holds IK back").

``--damping MU`` is a what-if (docs/physics.md, "A damped solve"). It sets the damping of
every control tick's solve (mink's ``solve_ik(damping=...)``, 1e-12 in the package) to MU. With
``--below S`` it damps only the ticks where either arm's least singular value is below S, by
``MU (1 - (sigma / S)^2)``: damped least squares switched on near a singularity only, the idea
of Nakamura and Hanafusa (1986), who measured nearness by the manipulability instead. Both of
a user's runs use it. Each user's last line is the trial's outcome, to set beside a run
without it.
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import sys
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import mink
import mujoco
import numpy as np

from dressing_sim.dressing.motion import StepCollisionLimit, arm_collision_geoms
from dressing_sim.dressing.probe import RESISTANCE_POINTS, PhysicsProbe
from dressing_sim.dressing.trial import TrialConfig, run_trial
from dressing_sim.errors import ConfigError, DressingSimError, InvalidName
from dressing_sim.optim.algorithm import moves_waypoint
from dressing_sim.optim.probe import Resistance
from dressing_sim.scene.compose import DressingScene, SceneOptions, build_scene
from dressing_sim.scene.robot import ARM_JOINTS, SIDES
from dressing_sim.sensing.force import DETECT_MODES, DIRECTIONS, ForceConfig
from dressing_sim.synthetic.geometry import Polyline
from dressing_sim.users import USER_NAMES, builtin_user

#: The record's fields that depend on the machine (``run_trial``'s docstring).
MACHINE = ("wall_time", "timing")
#: A row counts as tight when the step leaves less slack than this (rad, or m for collisions):
#: daqp leaves an active row within about 1e-6 of its bound, either side. Over 300 steps
#: against the head and outwards, 2,600 of 26,000 rows were that close, 20 were 1e-6 to 1e-4
#: off and the rest further.
SLACK = 1e-5
#: The least step each way (rad) for IK's step of a joint to count as reversing (``passed_on``):
#: the joint's speed bound allows 20 mrad per control period.
REVERSAL = 1e-3


class Row(NamedTuple):
    """One inequality row of a limit."""

    kind: str
    """joint range, joint speed, or collision with the person / the robot's body / between
    the arms."""
    name: str
    """The joint and bound, or the two geoms."""
    what: str
    """What holds the arm: the joint, or the geom it is kept off (the other arm's)."""


class Tick(NamedTuple):
    """One arm's control tick, for why a joint flips between its speed bounds."""

    angles: np.ndarray
    """The arm's seven joint angles before the step (rad)."""
    sigma: float
    """The least singular value of the arm's frame task Jacobian over its seven joints,
    weighted by the task's costs: near 0 the arm is at a singularity, where IK's linear model
    says some joint motion hardly moves the gripper."""
    flipped: frozenset[str]
    """The joints at the speed bound opposite the one they were at the tick before."""
    gap: float
    """IK's endpoint's distance from its target before the step (m)."""
    along: tuple[float, float, float, float] | None
    """At a step with an arm joint at a speed bound, the frame task's weighted squared error
    (``|cost * e|^2``, the position in m, the orientation in rad) before the step, half-way
    along it and after it, and after it as IK's linear model (``e + J dq``) predicts; else
    None."""


class Felt(NamedTuple):
    """Where the arm was at a resistance the probe returned."""

    side: str
    target: np.ndarray
    gripper: np.ndarray
    ik_error: float
    """IK's endpoint's distance from the target before the tick's step (m)."""


@dataclass
class Watched:
    """Per side: the steps taken, the held-back ones and the tight limits on those."""

    held: float
    steps: Counter[str] = field(default_factory=Counter)
    held_steps: Counter[str] = field(default_factory=Counter)
    kinds: dict[str, Counter[str]] = field(default_factory=dict)
    """Per side, the held-back steps with a limit of each kind tight ("none": no limit)."""
    rows: dict[str, Counter[str]] = field(default_factory=dict)
    """Per side, the held-back steps with each row tight."""
    holds: dict[str, Counter[str]] = field(default_factory=dict)
    """Per side, the held-back steps with a row of each kind and ``what`` tight."""
    last: dict[str, float] = field(default_factory=dict)
    """Per side, IK's endpoint's distance from its target before the last step (m)."""
    resistances: list[Felt] = field(default_factory=list)
    """Every resistance the physics probe returned, in order."""
    at_speed_bound: dict[str, Counter[str]] = field(default_factory=dict)
    """Per side, the steps (held back or not) with each joint at a speed bound."""
    flips: dict[str, Counter[str]] = field(default_factory=dict)
    """Per side, the steps with a joint at one speed bound after one at the other bound the
    step before: IK chattering between the two."""
    _speed: dict[str, set[tuple[str, str]]] = field(default_factory=dict)
    followed: dict[str, list[tuple[float, np.ndarray, np.ndarray]]] = field(default_factory=dict)
    """Per side, for each step one control period after the one before: when the period
    began (s, simulated), IK's step of the seven arm joints in it and the simulated joints'
    own motion over it (rad)."""
    period: float = 0.0
    """The control period (s)."""
    ticks: dict[str, list[Tick]] = field(default_factory=dict)
    """Per side, every step's conditioning (``why_it_flips``)."""

    def note(self, side: str, error: float, tight: list[Row]) -> frozenset[str]:
        """Count one step; returns the joints that flipped between speed bounds in it."""
        self.steps[side] += 1
        self.last[side] = error
        speed = {(r.what, r.name[-2]) for r in tight if r.kind == "joint speed"}
        before = self._speed.get(side, set())
        flipped = {j for j, sign in speed if (j, "-" if sign == "+" else "+") in before}
        self.at_speed_bound.setdefault(side, Counter()).update({j for j, _ in speed})
        self.flips.setdefault(side, Counter()).update(flipped)
        self._speed[side] = speed
        if error > self.held:
            self._held_back(side, tight)
        return frozenset(flipped)

    def _held_back(self, side: str, tight: list[Row]) -> None:
        self.held_steps[side] += 1
        kinds = {r.kind for r in tight} or {"none"}
        self.kinds.setdefault(side, Counter()).update(kinds)
        self.rows.setdefault(side, Counter()).update({f"{r.kind}: {r.name}" for r in tight})
        self.holds.setdefault(side, Counter()).update({f"{r.kind}: {r.what}" for r in tight})


def _rows(limit: mink.Limit, model: mujoco.MjModel, person: dict[str, str]) -> list[Row]:
    """The rows of ``limit``, in mink's order.

    ``person`` names IK's copies of the person's geoms (``person_torso_0``...) as the scene
    does."""

    def dof(i: int) -> str:
        return str(model.joint(int(model.dof_jntid[i])).name)

    if isinstance(limit, StepCollisionLimit):

        def geom(g: int) -> str:
            name = model.geom(g).name
            return person.get(name, name) or str(model.body(int(model.geom_bodyid[g])).name)

        arms = set(arm_collision_geoms(model, "right")) | set(arm_collision_geoms(model, "left"))
        out = []
        for a, b in limit.geom_id_pairs:
            off = [geom(g) for g in (a, b) if g not in arms]
            if any(model.geom(g).name.startswith("person_") for g in (a, b)):
                kind = "collision with the person"
            elif off:
                kind = "collision with the robot's body"
            else:
                kind = "collision between the arms"
            out.append(Row(kind, f"{geom(a)} / {geom(b)}", off[0] if off else "the other arm"))
        return out
    if isinstance(limit, mink.VelocityLimit):
        kind = "joint speed"
    elif isinstance(limit, mink.ConfigurationLimit):
        kind = "joint range"
    else:
        return []
    upper = [Row(kind, f"{dof(i)} (+)", dof(i)) for i in limit.indices]
    lower = [Row(kind, f"{dof(i)} (-)", dof(i)) for i in limit.indices]
    return upper + lower


def _arm_dofs(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Per side, the dofs of the seven arm joints (not the fingers, which IK never moves)."""
    return {
        s: np.array([model.jnt_dofadr[model.joint(f"{s}_{j}").id] for j in ARM_JOINTS])
        for s in SIDES
    }


@contextlib.contextmanager
def watching(held: float, scene: DressingScene) -> Iterator[Watched]:
    """Watch every control tick's IK solve while the block runs (a trial on ``scene``)."""
    seen = Watched(held=held)
    solve = mink.solve_ik
    names: dict[int, list[Row]] = {}
    dofs: dict[str, np.ndarray] = {}  # IK's model, filled at its first tick
    scratch: list[mink.Configuration] = []  # IK's model, to evaluate the task along a step
    m = scene.model
    geoms = scene.handles.human.geom_ids(m)
    # The simulated arm joints, and the last control tick's IK step, their angles and time.
    sim_q = {
        s: np.array([m.jnt_qposadr[m.joint(j).id] for j in scene.handles.arm_joints[s]])
        for s in SIDES
    }
    last: dict[str, tuple[np.ndarray, np.ndarray, float]] = {}
    # The names RobotIK gives its copies of the person's torso and head.
    person = {
        f"person_{part}_{k}": m.geom(g).name
        for part in ("torso", "head")
        for k, g in enumerate(geoms[part])
    }

    def watched(
        configuration: mink.Configuration, tasks: Any, dt: float, *args: Any, **kw: Any
    ) -> np.ndarray:
        limits = kw.get("limits") or []
        if not any(isinstance(limit, StepCollisionLimit) for limit in limits):
            # Not a control tick of RobotIK (a reach check or a pose solve: no motion).
            return solve(configuration, tasks, dt, *args, **kw)
        errors = {
            str(t.frame_name).split("_")[0]: float(
                np.linalg.norm(
                    t.transform_target_to_world.translation()
                    - configuration.get_transform_frame_to_world(t.frame_name, "site").translation()
                )
            )
            for t in tasks
            if isinstance(t, mink.FrameTask) and t.transform_target_to_world is not None
        }
        velocity = solve(configuration, tasks, dt, *args, **kw)
        step = velocity * dt
        model = configuration.model
        if not dofs:
            dofs.update(_arm_dofs(model))
        tight: dict[str, list[Row]] = {s: [] for s in errors}
        for limit in limits:
            c = limit.compute_qp_inequalities(configuration, dt)
            if c.inactive:
                continue
            rows = names.setdefault(id(limit), _rows(limit, model, person))
            slack = c.h - c.G @ step
            for r in np.flatnonzero(np.isfinite(c.h) & (slack < SLACK)):
                for side in tight:
                    if np.any(c.G[r, dofs[side]] != 0.0):
                        tight[side].append(rows[r])
        seen.period = dt
        frames = {
            str(t.frame_name).split("_")[0]: t for t in tasks if isinstance(t, mink.FrameTask)
        }
        if not scratch:
            scratch.append(mink.Configuration(model))
        for side, error in errors.items():
            flipped = seen.note(side, error, tight[side])
            at_bound = any(r.kind == "joint speed" for r in tight[side])
            seen.ticks.setdefault(side, []).append(
                _tick(
                    frames[side],
                    configuration,
                    scratch[0],
                    velocity,
                    dt,
                    dofs[side],
                    flipped,
                    error,
                    at_bound,
                )
            )
            now = (step[dofs[side]].copy(), scene.data.qpos[sim_q[side]].copy(), scene.data.time)
            if side in last and abs(now[2] - last[side][2] - dt) < 1e-9:
                moved = now[1] - last[side][1]
                seen.followed.setdefault(side, []).append((last[side][2], last[side][0], moved))
            last[side] = now
        return velocity

    towards = PhysicsProbe.move_towards

    def felt(probe: PhysicsProbe, goal: np.ndarray, threshold: float) -> Resistance | None:
        out = towards(probe, goal, threshold)
        if out is not None:
            side = probe.rig.active
            seen.resistances.append(
                Felt(side, probe.rig.targets[side].copy(), probe.rig.gripper(side), seen.last[side])
            )
        return out

    mink.solve_ik = watched
    PhysicsProbe.move_towards = felt  # type: ignore[method-assign,assignment]
    try:
        yield seen
    finally:
        mink.solve_ik = solve
        PhysicsProbe.move_towards = towards  # type: ignore[method-assign]


def _sigma(task: mink.FrameTask, jac: np.ndarray, dofs: np.ndarray) -> float:
    """The least singular value of ``task``'s Jacobian ``jac`` over ``dofs``, weighted by the
    task's costs."""
    return float(np.linalg.svd(task.cost[:, None] * jac[:, dofs], compute_uv=False)[-1])


def _tick(
    task: mink.FrameTask,
    configuration: mink.Configuration,
    scratch: mink.Configuration,
    velocity: np.ndarray,
    dt: float,
    dofs: np.ndarray,
    flipped: frozenset[str],
    gap: float,
    at_bound: bool,
) -> Tick:
    """One arm's conditioning at IK's step ``velocity * dt`` from ``configuration``
    (``Tick``); ``dofs`` are the arm's."""
    model = configuration.model
    jac = task.compute_jacobian(configuration)
    sigma = _sigma(task, jac, dofs)
    along = None
    if at_bound:
        error = task.compute_error(configuration)

        def cost(e: np.ndarray) -> float:
            return float(np.sum((task.cost * e) ** 2))

        after = []
        for frac in (0.5, 1.0):
            scratch.update(configuration.integrate(velocity, frac * dt))
            after.append(cost(task.compute_error(scratch)))
        along = (cost(error), after[0], after[1], cost(error + jac @ (velocity * dt)))
    angles = configuration.q[model.jnt_qposadr[model.dof_jntid[dofs]]].copy()
    return Tick(angles, sigma, flipped, gap, along)


def _towards(step: np.ndarray, truth: Polyline, point: np.ndarray) -> bool:
    """Whether ``step`` has a component towards ``truth`` from ``point`` (towards_truth.py)."""
    back = truth.closest(point[None])[0][0] - point
    return bool(step @ back > 0.0)


def resistance_report(record: dict[str, Any], seen: Watched, side: str = "right") -> str:
    """At each resistance of ``side``: the lag, IK held back or not, and whether the update
    stepped towards the true path judged from the returned point and from the target."""
    arm = next(a for a in record["arms"] if a["side"] == side)
    felt = [f for f in seen.resistances if f.side == side]
    if len(felt) != len(arm["detections"]):
        raise DressingSimError(
            f"{len(felt)} resistances seen but {len(arm['detections'])} detections recorded"
        )
    if not felt:
        return "  no resistance"
    truth = Polyline(np.asarray(arm["truth"], dtype=float))
    rows = []
    at_end = []  # IK held back or not, at each resistance at the fixed final waypoint
    for f, det in zip(felt, arm["detections"], strict=True):
        point = np.asarray(det["point"], dtype=float)
        moved = np.asarray(det["updated_point"], dtype=float)
        if not moves_waypoint(det["segment"], moved, arm["paths"][det["iteration"] - 1]):
            at_end.append(f.ik_error > seen.held)
            continue
        step = moved - point
        rows.append(
            (
                f.ik_error > seen.held,
                float(np.linalg.norm(f.target - f.gripper)),
                _towards(step, truth, point),
                _towards(step, truth, f.target),
            )
        )

    def line(what: str, part: list[tuple[bool, float, bool, bool]]) -> str:
        if not part:
            return f"    {what}: none"
        lag = statistics.median(r[1] for r in part) * 100
        point, target = sum(r[2] for r in part), sum(r[3] for r in part)
        return (
            f"    {what}: {len(part)}, the gripper {lag:.2f} cm from its target (median); "
            f"the update towards the true path from the returned point {point}, "
            f"from the target {target}"
        )

    return "\n".join(
        [
            f"  at {len(rows)} resistances that moved a waypoint:",
            line("IK held back", [r for r in rows if r[0]]),
            line("IK kept up", [r for r in rows if not r[0]]),
            f"  and {len(at_end)} at the fixed final waypoint (no update), "
            f"IK held back at {sum(at_end)}",
        ]
    )


def report(user: str, seen: Watched, same: bool, side: str = "right") -> str:
    steps, held = seen.steps[side], seen.held_steps[side]
    lines = [
        f"{user}: {side} arm, {held} of {steps} IK steps held back "
        f"(IK's endpoint more than {seen.held * 100:.1f} cm from its target before the step); "
        f"the record {'equals' if same else 'DIFFERS from'} a plain run's"
    ]
    if held:
        kinds = seen.kinds[side]
        lines.append(
            "  tight on the arm: "
            + ", ".join(f"{k} {n} ({n / held:.0%})" for k, n in kinds.most_common())
        )
        lines.append(
            "  held by: "
            + ", ".join(f"{k} {n} ({n / held:.0%})" for k, n in seen.holds[side].most_common())
        )
        lines.append("  rows tight most often:")
        for row, n in seen.rows[side].most_common(4):
            lines.append(f"    {row}: {n} ({n / held:.0%})")
    bound = seen.at_speed_bound.get(side, Counter())
    if bound:
        flips = seen.flips.get(side, Counter())
        lines.append(
            "  at a joint speed bound, in all steps (the other bound the step before): "
            + ", ".join(f"{j} {n} ({flips[j]})" for j, n in bound.most_common(3))
        )
        if flips:
            joint = flips.most_common(1)[0][0]
            lines.append(passed_on(seen, side, joint))
            lines.append(why_it_flips(seen, side, joint))
    return "\n".join(lines)


def passed_on(seen: Watched, side: str, joint: str) -> str:
    """How much of IK's back-and-forth on ``joint`` the simulated joint follows: over the
    control periods in which IK's step of it reversed from the period before, by more than
    ``REVERSAL`` each way (a joint IK has stopped reverses by rounding)."""
    k = [f"{side}_{j}" for j in ARM_JOINTS].index(joint)
    pairs = seen.followed.get(side, [])
    when = np.array([t for t, _, _ in pairs])
    ik = np.array([c[k] for _, c, _ in pairs])
    sim = np.array([q[k] for _, _, q in pairs])
    # Two periods back to back, in which IK's step of the joint reversed.
    after = np.abs(np.diff(when) - seen.period) < 1e-9
    big = np.abs(ik) > REVERSAL
    flip = np.flatnonzero(after & big[1:] & big[:-1] & (ik[1:] * ik[:-1] < 0.0)) + 1
    if not flip.size:
        return f"  {joint}: IK's step never reverses from one period to the next"
    follows = np.mean(sim[flip] * sim[flip - 1] < 0.0)
    return (
        f"  {joint}, in the {flip.size} of {len(pairs)} periods where IK's step reversed: "
        f"IK's step {np.median(np.abs(ik[flip])) * 1e3:.1f} mrad (median), the simulated "
        f"joint's motion {np.median(np.abs(sim[flip])) * 1e3:.1f} mrad, reversing with it "
        f"in {follows:.0%}"
    )


def why_it_flips(seen: Watched, side: str, joint: str) -> str:
    """Where ``joint`` is when it flips between its speed bounds, against the arm's other
    steps: its angle, the arm's least singular value (``Tick.sigma``), and along the flipping
    steps, how the frame task's error changes against IK's linear model of it."""
    k = [f"{side}_{j}" for j in ARM_JOINTS].index(joint)
    ticks = seen.ticks.get(side, [])
    flips = [t for t in ticks if joint in t.flipped]
    rest = [t for t in ticks if joint not in t.flipped]
    if not flips or not rest:
        return f"  {joint}: {len(flips)} flips in {len(ticks)} steps, nothing to compare"

    def where(part: list[Tick]) -> str:
        angle = np.array([t.angles[k] for t in part])
        sigma = statistics.median(t.sigma for t in part)
        gap = statistics.median(t.gap for t in part) * 100
        return (
            f"at {np.median(angle):.2f} rad ({angle.min():.2f} to {angle.max():.2f}), "
            f"the least singular value {sigma:.2g}, IK {gap:.1f} cm from its target"
        )

    along = np.array([t.along for t in flips if t.along is not None])
    before, half, after, model = along.T
    over = np.mean((half < before) & (half < after))
    return (
        f"  {joint} at its {len(flips)} flips: {where(flips)}; in the arm's other "
        f"{len(rest)} steps: {where(rest)} (medians, ranges). Along a flipping step the task's "
        f"error is least half-way in {over:.0%}; it falls from "
        f"{np.median(before) * 1e6:.0f}e-6 by {np.median(before - after) * 1e6:.2f}e-6 "
        f"(medians) where IK's linear model predicts {np.median(before - model) * 1e6:.2f}e-6"
    )


def check_damping(mu: float | None, below: float | None, prefix: str = "--") -> None:
    """Raise ``ConfigError`` naming the option unless ``damped(mu, below)`` can run."""
    if mu is not None and not 0.0 < mu <= 1.0:
        raise ConfigError(f"{prefix}damping", f"must be in (0, 1]; got {mu}")
    if below is not None and (mu is None or not 0.0 < below < 1.0):
        needs = f"needs {prefix}damping and must be in (0, 1); got {below}"
        raise ConfigError(f"{prefix}below", needs)


@contextlib.contextmanager
def damped(mu: float | None, below: float | None) -> Iterator[list[int]]:
    """While the block runs, every control tick's IK solve has damping ``mu`` (all of them,
    or with ``below``, those where an arm's least singular value is below it, scaled down to
    0 there); yields the count of damped solves. With ``mu`` None nothing changes."""
    count = [0]
    if mu is None:
        yield count
        return
    solve = mink.solve_ik
    # Filled at the first tick and kept across trials (variant_table2 runs many in one block):
    # IK's model is Baxter's joints plus fixed person geoms, so its dofs never move.
    dofs: dict[str, np.ndarray] = {}

    def solve_damped(
        configuration: mink.Configuration, tasks: Any, dt: float, solver: str, *args: Any, **kw: Any
    ) -> np.ndarray:
        if not any(isinstance(limit, StepCollisionLimit) for limit in kw.get("limits") or []):
            return solve(configuration, tasks, dt, solver, *args, **kw)
        damping = mu
        if below is not None:
            if not dofs:
                dofs.update(_arm_dofs(configuration.model))
            sigma = min(
                _sigma(t, t.compute_jacobian(configuration), dofs[str(t.frame_name).split("_")[0]])
                for t in tasks
                if isinstance(t, mink.FrameTask)
            )
            damping = mu * (1.0 - (sigma / below) ** 2) if sigma < below else 0.0
        if damping > 0.0:
            count[0] += 1
            kw["damping"] = damping
        return solve(configuration, tasks, dt, solver, *args, **kw)

    mink.solve_ik = solve_damped
    try:
        yield count
    finally:
        mink.solve_ik = solve


def outcome(record: dict[str, Any], side: str = "right") -> str:
    """The trial's outcome for ``side``, in one line."""
    arm = next(a for a in record["arms"] if a["side"] == side)
    error = arm["error_final"]["mean"] * 100 if arm.get("error_final") else float("nan")
    start = arm["error_initial"]["mean"] * 100 if arm.get("error_initial") else float("nan")
    on = bool(arm.get("jacket_on") and arm["jacket_on"]["on"])
    person = max((arm.get("peak_person") or {"": 0.0}).values())
    return (
        f"  outcome: {arm['termination']} after {arm['iterations']} iterations, energy "
        f"{sum(arm['energies']):.1f}, mean path error {start:.1f} -> {error:.1f} cm, jacket "
        f"{'on' if on else 'not on'}, peak force on the person {person:.1f} N"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--users", nargs="+", default=["user1"])
    ap.add_argument("--w0-offset", type=float, default=0.1)
    ap.add_argument("--jacket", default="coarse")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--held", type=float, default=0.01)
    ap.add_argument("--resistance-point", default="target", help=", ".join(RESISTANCE_POINTS))
    ap.add_argument("--detect", default="both", help=", ".join(DETECT_MODES))
    ap.add_argument("--direction", default="change", help=", ".join(DIRECTIONS))
    ap.add_argument("--damping", type=float, default=None)
    ap.add_argument("--below", type=float, default=None)
    args = ap.parse_args(argv)
    try:
        for user in args.users:
            if user not in USER_NAMES:
                raise InvalidName("--users", user, USER_NAMES)
        if not 0.0 < args.held < 1.0:
            raise ConfigError("--held", f"must be in (0, 1) m; got {args.held}")
        check_damping(args.damping, args.below)
        config = TrialConfig(
            jacket=args.jacket,
            w0_offset=args.w0_offset,
            seed=args.seed,
            resistance_point=args.resistance_point,
            force=ForceConfig(detect=args.detect, direction=args.direction),
        )
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    for user in args.users:
        profile = builtin_user(user)
        scene = build_scene(profile.body, SceneOptions(jacket=config.jacket))
        with damped(args.damping, args.below) as count:
            with watching(args.held, scene) as seen:
                record = run_trial(profile, config, scene=scene)
            solves = count[0]
            plain = run_trial(profile, config)
        same = {k: v for k, v in record.items() if k not in MACHINE} == {
            k: v for k, v in plain.items() if k not in MACHINE
        }
        print(report(user, seen, same), flush=True)
        print(resistance_report(record, seen), flush=True)
        if args.damping is not None:
            print(f"  damped: {solves} of {seen.steps['right']} control ticks", flush=True)
        print(outcome(record), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
