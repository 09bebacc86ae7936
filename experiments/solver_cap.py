"""What the constraint solver's iteration cap costs and changes, on one trial (a benchmark).

    .venv/bin/python experiments/solver_cap.py [--caps 15 30 100] [--user user1]
        [--jacket default] [--both-arms] [--repeats 3] [--seed 0]

The jacket's CG solver stops at ``JacketOptions.solver_iterations`` (30) in about half the
steps of a default-jacket trial (``dressing-sim bench trial --timers``), so its forces are not
those of a converged solve. This runs the same trial (user, config and seed) with each cap,
the caps in rotating order in every repeat so that their physics times are ratios measured in
one run, and prints per cap: the median physics time, its cost per simulated second against
the built-in cap's (another cap can end the trial sooner or later), how often the solver
stopped at the cap, and what the trial did (termination, energies, the peak
windowed wrist force and the peak force on the person). A difference of outcome on one trial
says that the cap matters, not by how much over many: ``experiments/variant_table2.py
--jacket solver_iterations=N`` runs Table II's trials with another cap for that.

The cap is set on the compiled model (``model.opt.iterations``), which is what
``configure_physics`` sets from ``JacketOptions`` when the scene is built.

    .venv/bin/python experiments/solver_cap.py --reading-error [--user user4] [--jacket coarse]

runs one trial with the built-in cap and, at every step, solves the same state again to
convergence (cap 1000, tolerance 1e-10) on a copy, and prints how far the wrist force sensors
and the person's contact sensors were from the converged values. The copy is thrown away, so
the trial is the one the cap gives, and its differences are the solver's error of each
reading, free of the chaos that makes two trajectories part.
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import sys
from collections.abc import Iterator
from typing import Any

import mujoco
import numpy as np

from dressing_sim.dressing.bench import profile_physics
from dressing_sim.dressing.trial import TrialConfig, run_trial
from dressing_sim.errors import ConfigError
from dressing_sim.scene import compose
from dressing_sim.scene.jacket import JacketOptions
from dressing_sim.users import USER_NAMES, UserProfile, builtin_user

BUILT_IN_CAP = JacketOptions().solver_iterations


def check_caps(caps: list[int]) -> list[int]:
    """The caps, each validated as ``JacketOptions.solver_iterations`` is, without repeats."""
    if len(set(caps)) != len(caps):
        raise ConfigError("--caps", f"each cap once, got {caps}")
    for cap in caps:
        try:
            JacketOptions(solver_iterations=cap)
        except ConfigError as err:
            raise ConfigError("--caps", str(err)) from None
    return caps


def build(profile: UserProfile, config: TrialConfig, cap: int) -> compose.DressingScene:
    scene = compose.build_scene(profile.body, compose.SceneOptions(jacket=config.jacket))
    scene.model.opt.iterations = cap
    return scene


#: The reference solve: far more iterations than any step needs, and a tight tolerance.
REFERENCE_ITERATIONS = 1000
REFERENCE_TOLERANCE = 1e-10


class ReadingError:
    """Per step: the largest difference of any sensor of each group from its converged value
    (N), the group's largest reading as solved and as converged (N), the reference's iterations."""

    def __init__(self, model: mujoco.MjModel) -> None:
        kinds = {"wrist": mujoco.mjtSensor.mjSENS_FORCE, "person": mujoco.mjtSensor.mjSENS_CONTACT}
        self.groups = {
            group: [
                (int(model.sensor_adr[i]), int(model.sensor_dim[i]))
                for i in range(model.nsensor)
                if model.sensor_type[i] == kind
            ]
            for group, kind in kinds.items()
        }
        self.error: dict[str, list[float]] = {g: [] for g in self.groups}
        self.solved: dict[str, list[float]] = {g: [] for g in self.groups}
        self.converged: dict[str, list[float]] = {g: [] for g in self.groups}
        self.reference_iterations: list[int] = []

    def note(self, solved: np.ndarray, converged: np.ndarray) -> None:
        for group, sensors in self.groups.items():
            a = [solved[adr : adr + dim] for adr, dim in sensors]
            b = [converged[adr : adr + dim] for adr, dim in sensors]
            self.error[group].append(
                max(float(np.linalg.norm(x - y)) for x, y in zip(a, b, strict=True))
            )
            self.solved[group].append(max(float(np.linalg.norm(x)) for x in a))
            self.converged[group].append(max(float(np.linalg.norm(y)) for y in b))

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "steps": len(self.reference_iterations),
            "reference_iterations_median": float(np.median(self.reference_iterations)),
            "reference_iterations_max": int(max(self.reference_iterations)),
            "reference_at_cap": int(
                sum(n >= REFERENCE_ITERATIONS for n in self.reference_iterations)
            ),
        }
        for group in self.groups:
            err = np.array(self.error[group])
            k = int(np.argmax(self.solved[group]))
            out[group] = {
                "error_median": float(np.median(err)),
                "error_p99": float(np.percentile(err, 99)),
                "error_max": float(err.max()),
                "peak_solved": self.solved[group][k],
                "peak_converged": self.converged[group][k],
            }
        return out


@contextlib.contextmanager
def reading_error(model: mujoco.MjModel) -> Iterator[ReadingError]:
    """Within it, every ``mujoco.mj_step`` of ``model`` is followed by a converged solve of the
    state it started from, on a copy, and the sensors of the two are compared."""
    seen = ReadingError(model)
    step = mujoco.mj_step
    copy = mujoco.MjData(model)

    def watched(m: mujoco.MjModel, d: mujoco.MjData, *args: Any) -> None:
        if m is not model:
            step(m, d, *args)
            return
        mujoco.mj_copyData(copy, m, d)
        step(m, d, *args)  # its sensors are those of the state before the step
        iterations, tolerance = m.opt.iterations, m.opt.tolerance
        m.opt.iterations, m.opt.tolerance = REFERENCE_ITERATIONS, REFERENCE_TOLERANCE
        try:
            mujoco.mj_forward(m, copy)
        finally:
            m.opt.iterations, m.opt.tolerance = iterations, tolerance
        seen.reference_iterations.append(int(copy.solver_niter[0]))
        seen.note(d.sensordata, copy.sensordata)

    mujoco.mj_step = watched
    try:
        yield seen
    finally:
        mujoco.mj_step = step


def outcome(record: dict[str, Any]) -> dict[str, Any]:
    """What the trial did, in the figures docs/physics.md quotes."""
    return {
        "arms": [
            {
                "side": a["side"],
                "termination": a["termination"],
                "energies": [round(e, 1) for e in a["energies"]],
                "peak_wrist_windowed": round(a["peak_wrist_windowed"], 1),
                "armhole_on": bool(a["jacket_on"].get("on", False)),
            }
            for a in record["arms"]
        ],
        "peak_person_force": round(record["peak_person_force"], 1),
    }


def bench_caps(profile: UserProfile, config: TrialConfig, caps: list[int], repeats: int) -> None:
    physics: dict[int, list[float]] = {c: [] for c in caps}
    sim: dict[int, float] = {}
    outcomes: dict[int, dict[str, Any]] = {}
    for k in range(repeats):
        for cap in caps[k % len(caps) :] + caps[: k % len(caps)]:
            record = run_trial(profile, config, scene=build(profile, config, cap))
            physics[cap].append(record["timing"]["physics"])
            sim[cap] = record["timing"]["sim_time"]
            got = outcome(record)
            if outcomes.setdefault(cap, got) != got:
                raise SystemExit(f"cap {cap}: the same trial gave two outcomes")
            print(f"repeat {k + 1}, cap {cap}: physics {physics[cap][-1]:.2f} s", flush=True)
    # Another cap can end the trial sooner or later, so the cost compares per simulated second.
    rate = {c: statistics.median(physics[c]) / sim[c] for c in caps}
    print(
        f"\n{profile.name}, {config.jacket} jacket, seed {config.seed}"
        + (", both arms" if config.beyond_jacket_reach else "")
        + f"; physics medians of {repeats}\n"
    )
    print(
        "| cap | physics (s) | simulated (s) | physics per simulated s | vs cap "
        f"{BUILT_IN_CAP} | steps at the cap | median iterations | outcome |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for cap in caps:
        # The timers' callback slows every step, so the solver is watched in a trial of its own.
        solver = profile_physics(profile, config, scene=build(profile, config, cap))
        ratio = f"{rate[cap] / rate[BUILT_IN_CAP]:.2f}x" if BUILT_IN_CAP in caps else "-"
        arms = "; ".join(
            f"{a['side']} {a['termination']} {a['energies']} N, wrist {a['peak_wrist_windowed']} N"
            + (", armhole on" if a["armhole_on"] else "")
            for a in outcomes[cap]["arms"]
        )
        print(
            f"| {cap} | {statistics.median(physics[cap]):.2f} | {sim[cap]:.1f} | "
            f"{rate[cap]:.2f} | {ratio} | {solver['at_cap']:.0%} "
            f"| {solver['iterations_median']:.0f} | {arms}; person "
            f"{outcomes[cap]['peak_person_force']} N |"
        )


def probe_reading_error(profile: UserProfile, config: TrialConfig) -> None:
    scene = build(profile, config, BUILT_IN_CAP)
    with reading_error(scene.model) as seen:
        record = run_trial(profile, config, scene=scene)
    got = seen.summary()
    arm = record["arms"][0]
    print(
        f"{profile.name}, {config.jacket} jacket, seed {config.seed}, cap {BUILT_IN_CAP}: "
        f"right arm {arm['termination']}, energies "
        f"{[round(e, 1) for e in arm['energies']]} N; {got['steps']} steps"
    )
    print(
        f"  converged solve (cap {REFERENCE_ITERATIONS}, tolerance {REFERENCE_TOLERANCE:g}): "
        f"median {got['reference_iterations_median']:.0f} iterations, at most "
        f"{got['reference_iterations_max']}; at its cap in {got['reference_at_cap']} steps"
    )
    for group, what in (("wrist", "wrist force sensors"), ("person", "person's contact sensors")):
        g = got[group]
        print(
            f"  {what}: largest difference from converged per step, median "
            f"{g['error_median']:.4f} N, 99th percentile {g['error_p99']:.3f} N, max "
            f"{g['error_max']:.3f} N; at the largest reading {g['peak_solved']:.2f} N, "
            f"converged {g['peak_converged']:.2f} N"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--caps", type=int, nargs="+", default=[15, BUILT_IN_CAP, 100])
    parser.add_argument("--user", default="user1", choices=USER_NAMES)
    parser.add_argument("--jacket", default="default", choices=["default", "coarse"])
    parser.add_argument("--both-arms", action="store_true")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--reading-error",
        action="store_true",
        help="one trial at the built-in cap, each step compared with a converged solve",
    )
    args = parser.parse_args()
    try:
        caps = check_caps(args.caps)
        if args.repeats < 1:
            raise ConfigError("--repeats", f"must be at least 1, got {args.repeats}")
        config = TrialConfig(jacket=args.jacket, seed=args.seed, beyond_jacket_reach=args.both_arms)
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    profile = builtin_user(args.user)
    if args.reading_error:
        probe_reading_error(profile, config)
    else:
        bench_caps(profile, config, caps, args.repeats)


if __name__ == "__main__":
    main()
