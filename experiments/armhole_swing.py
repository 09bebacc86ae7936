"""Does the held armhole rest where the robot aims it, or swing? The right arm, after the approach.

    .venv/bin/python experiments/armhole_swing.py [--users user1 ...] [--seeds 0 1 2 3 4]
        [--jacket default] [--perception vision] [--approach 0.05] [--approach-rise 0]
        [--hold 4] [--jobs 2] [--against RUN]

For each trial, perception and the right arm's approach run exactly as in a trial
(``dressing_sim.dressing.trial.approach``, the tare included), so ``at_tare`` is the trial
record's ``armhole_start.to_aim``: the armhole centre minus the aim, along the approach (m;
negative when short of it, on the robot's side). Then, instead of Algorithm 1, the gripper
holds still for ``--hold`` seconds while ``to_aim`` is read every control tick. Printed per
trial: ``at_tare``; ``rest``, its mean over the hold (where the armhole rests); ``swing``, half
its range over the hold's first and last ``SWING_WINDOW`` seconds; the swing's period (from
crossings of the mean); the contacts the cloth has at the tare; and which way the armhole faces
at the tare (:func:`facing`): the angle of its loop's normal from the perceived upper arm's
horizontal direction, which the jacket is squared to, and from +x, the flat jacket's normal in
the grippers' fixed frame. With ``--against RUN`` (a Table II run with the same settings) each
line also says whether that armhole ended on, and the medians of ``at_tare``, ``rest``,
``at_tare - rest`` (the swing's share) and the two angles are printed for the armholes that
ended on and off. A trial that ends before the hold (perception failed, no start in reach, or
an abort) gets a line saying so. docs/physics.md quotes these figures ("Where the armhole is
lost"). This is a measurement of the simulator: nothing in a trial reads it.
"""

from __future__ import annotations

import argparse
import math
import multiprocessing
import os
import statistics
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from dressing_sim._pool import worker_pool
from dressing_sim.dressing.experiment import read_run
from dressing_sim.dressing.trial import (
    TrialConfig,
    approach,
    armhole_at_start,
    start_trial,
)
from dressing_sim.errors import ConfigError, DressingSimError, ProbeAborted
from dressing_sim.scene.jacket import vertex_positions
from dressing_sim.users import builtin_user

SWING_WINDOW = 1.5
"""Seconds over which the swing's half range is taken, at the hold's start and end: longer than
one period of the held jacket's swing (about 1.3 s)."""


class Swing(NamedTuple):
    """Where a series rests and how far it swings about that."""

    rest: float
    """Mean of the series (m)."""
    early: float
    """Half the range over the first window (m)."""
    late: float
    """Half the range over the last window (m)."""
    period: float
    """Mean time between every second crossing of the mean (s); NaN with fewer than 3."""


def swing(series: np.ndarray, rate: float, window: float = SWING_WINDOW) -> Swing:
    """Rest, swing and period of a series sampled at ``rate`` (Hz)."""
    x = np.asarray(series, dtype=float)
    n = max(1, min(len(x), round(window * rate)))
    z = x - x.mean()
    crossings = np.flatnonzero(np.sign(z[1:]) != np.sign(z[:-1]))
    period = 2.0 * float(np.diff(crossings).mean()) / rate if len(crossings) >= 3 else math.nan
    return Swing(
        rest=float(x.mean()),
        early=float(np.ptp(x[:n])) / 2.0,
        late=float(np.ptp(x[-n:])) / 2.0,
        period=period,
    )


class Facing(NamedTuple):
    """Which way the armhole loop faces: angles of its plane's normal (deg, 0-90)."""

    to_arm: float
    """From the perceived upper arm's horizontal direction (W0's elbow -> shoulder), the
    normal the jacket is squared to (``DressingRig.square_to``)."""
    to_grip: float
    """From +x, the normal of the flat jacket in the grippers' fixed frame."""


def _angle(u: np.ndarray, v: np.ndarray) -> float:
    """Angle between two lines (deg, 0-90): the sign of a plane's normal means nothing."""
    c = abs(float(u @ v)) / max(float(np.linalg.norm(u) * np.linalg.norm(v)), 1e-12)
    return math.degrees(math.acos(min(1.0, c)))


def facing(loop: np.ndarray, w0: np.ndarray) -> Facing:
    """The loop's best-fit plane normal against the squared normal and against +x."""
    pts = np.asarray(loop, dtype=float)
    normal = np.linalg.svd(pts - pts.mean(axis=0))[2][2]
    arm = np.asarray(w0[2], dtype=float) - np.asarray(w0[1], dtype=float)
    arm[2] = 0.0
    return Facing(to_arm=_angle(normal, arm), to_grip=_angle(normal, np.array([1.0, 0.0, 0.0])))


class Held(NamedTuple):
    """One trial's right armhole after the approach."""

    user: str
    seed: int
    at_tare: float
    swing: Swing
    contacts: int
    facing: Facing
    """Which way the armhole faces at the tare."""


class Ended(NamedTuple):
    """A trial that ended before the hold (perception failed, no start, an abort on the way)."""

    user: str
    seed: int
    reason: str


def hold_after_approach(user: str, config: TrialConfig, hold: float) -> Held:
    """Perceive, approach as a trial does, then hold still for ``hold`` s reading ``to_aim``."""
    profile = builtin_user(user)
    start = start_trial(profile, config)
    scene, person, rig = start.scene, start.person, start.rig
    plan = start.perception.plans["right"]
    rig.set_active("right")
    w0 = plan.initial_path
    approach(rig, person, "right", plan.start_pose, w0, config)
    d = scene.data
    contacts = int(np.any(np.asarray(d.contact.flex)[: d.ncon] >= 0, axis=1).sum())
    layout = scene.handles.jacket
    faces = facing(vertex_positions(scene.model, d, layout)[layout.right_armhole], w0)
    series = [armhole_at_start(scene, "right", w0)["to_aim"]]
    for _ in range(round(hold * config.motion.control_rate)):
        rig.tick()
        series.append(armhole_at_start(scene, "right", w0)["to_aim"])
    return Held(
        user=user,
        seed=config.seed,
        at_tare=series[0],
        swing=swing(np.array(series), config.motion.control_rate),
        contacts=contacts,
        facing=faces,
    )


def _job(args: tuple[str, int, dict[str, Any], float]) -> Held | Ended:
    user, seed, fields, hold = args
    try:
        return hold_after_approach(user, TrialConfig(seed=seed, **fields), hold)
    except ProbeAborted as err:  # as a trial would record it, and the others go on
        return Ended(user, seed, err.reason)


def ended_on(run: Path) -> dict[tuple[str, int], bool]:
    """Whether each trial's right armhole ended on, by (user, seed), from a run's records."""
    out = {}
    for record in read_run(run):
        for arm in record["arms"]:
            if arm["side"] == "right" and arm.get("optimised", True):
                out[(str(record["user"]), int(record["seed"]))] = bool(arm["jacket_on"]["on"])
    return out


def _cm(x: float) -> str:
    return "-" if math.isnan(x) else f"{100 * x:+.1f}"


def report(rows: list[Held | Ended], on: dict[tuple[str, int], bool] | None) -> str:
    lines = [
        "| user | seed | at tare (cm) | rest (cm) | swing, start / end (cm) | period (s) "
        "| cloth contacts | facing: from the arm / from +x (deg) | ended on |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for h in rows:
        if isinstance(h, Ended):
            lines.append(f"| {h.user} | {h.seed} | ended before the hold: {h.reason} |")
            continue
        s = h.swing
        key = (h.user, h.seed)
        got = "-" if on is None or key not in on else ("yes" if on[key] else "no")
        lines.append(
            f"| {h.user} | {h.seed} | {_cm(h.at_tare)} | {_cm(s.rest)} "
            f"| {100 * s.early:.1f} / {100 * s.late:.1f} | {s.period:.2f} | {h.contacts} "
            f"| {h.facing.to_arm:.1f} / {h.facing.to_grip:.1f} | {got} |"
        )
    held = [h for h in rows if isinstance(h, Held)]
    if on is not None:
        lines.append("")
        lines.append(
            "medians              at tare   rest   at tare - rest (cm)   facing: arm   +x (deg)"
        )
        for label, want in (("ended on", True), ("ended off", False)):
            group = [h for h in held if on.get((h.user, h.seed)) is want]
            if not group:
                continue
            cm = [
                statistics.median(v)
                for v in (
                    [h.at_tare for h in group],
                    [h.swing.rest for h in group],
                    [h.at_tare - h.swing.rest for h in group],
                )
            ]
            deg = [statistics.median(h.facing[i] for h in group) for i in (0, 1)]
            lines.append(
                f"  {label:10s} ({len(group):2d})   "
                + "  ".join(f"{100 * c:+6.1f}" for c in cm)
                + "                 "
                + "  ".join(f"{d:5.1f}" for d in deg)
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    trial = TrialConfig()  # the trial's defaults, so a moved default moves here too
    p.add_argument("--users", nargs="+", default=[f"user{i}" for i in range(1, 7)])
    p.add_argument("--seeds", nargs="+", type=int, default=list(range(5)))
    p.add_argument("--jacket", default=trial.jacket)
    p.add_argument("--perception", default=trial.perception)
    p.add_argument("--approach", type=float, default=trial.approach)
    p.add_argument("--approach-rise", type=float, default=trial.approach_rise)
    p.add_argument("--hold", type=float, default=4.0, help="seconds held still (default 4)")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--against", type=Path, help="a Table II run with the same settings")
    args = p.parse_args(argv)
    fields: dict[str, Any] = {
        "jacket": args.jacket,
        "perception": args.perception,
        "approach": args.approach,
        "approach_rise": args.approach_rise,
    }
    try:
        TrialConfig(**fields)
        for user in args.users:
            builtin_user(user)
        if not args.hold > 0.0 or not math.isfinite(args.hold):
            raise ConfigError("hold", f"must be a finite number above 0 s; got {args.hold}")
        on = ended_on(args.against) if args.against is not None else None
    except DressingSimError as err:
        p.exit(2, f"error: {err}\n")
    jobs = [(u, s, fields, float(args.hold)) for u in args.users for s in args.seeds]
    with worker_pool(max(1, args.jobs), context=multiprocessing.get_context()) as pool:
        rows = list(pool.map(_job, jobs))
    print(report(rows, on))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
