"""Speed of the full scene: real-time factor and where a step's time goes."""

from __future__ import annotations

import contextlib
import statistics
import time
from collections.abc import Iterator
from typing import Any

import mujoco
import numpy as np

from dressing_sim._checks import integer, real
from dressing_sim.scene.compose import (
    CLOTH_MODELS,
    JACKET_RESOLUTIONS,
    DressingScene,
    SceneOptions,
    build_scene,
)

MAX_SECONDS = 60.0
"""Longest timed run (simulated s)."""


def _timed(scene: DressingScene, seconds: float) -> float:
    start = time.perf_counter()
    scene.run_for(seconds)
    return time.perf_counter() - start


# MuJoCo's timers reported as shares of mj_step: disjoint stages, each with its parts.
_T = mujoco.mjtTimer
_TIMERS: dict[str, tuple[mujoco.mjtTimer, dict[str, mujoco.mjtTimer]]] = {
    "constraint solver": (_T.mjTIMER_CONSTRAINT, {}),
    "positions": (
        _T.mjTIMER_POSITION,
        {
            "kinematics": _T.mjTIMER_POS_KINEMATICS,
            "making constraints": _T.mjTIMER_POS_MAKE,
            "collision": _T.mjTIMER_POS_COLLISION,
        },
    ),
    "velocities": (_T.mjTIMER_VELOCITY, {}),
}


class StepStats:
    """What :func:`step_stats` saw: solver iterations and constraint rows after each step."""

    def __init__(self) -> None:
        self.iterations: list[int] = []
        self.rows: list[int] = []
        self.equality_rows: list[int] = []
        self.data: mujoco.MjData | None = None

    def summary(self, iteration_cap: int) -> dict[str, Any]:
        """Timer shares of mj_step and the solver's iterations and rows over the steps."""
        it = np.array(self.iterations)
        out: dict[str, Any] = {
            "steps": int(it.size),
            "iterations_median": float(np.median(it)),
            "iterations_p10": float(np.percentile(it, 10)),
            "at_cap": float(np.mean(it >= iteration_cap)),
            "iteration_cap": iteration_cap,
            "rows_median": float(np.median(self.rows)),
            "equality_rows_median": float(np.median(self.equality_rows)),
            "shares": {},
        }
        d = self.data
        # The timers are per MjData and a reset clears them; only a run they saw whole counts.
        if d is not None and d.timer[_T.mjTIMER_STEP].number == it.size:
            total = d.timer[_T.mjTIMER_STEP].duration
            out["shares"] = {
                stage: (
                    d.timer[timer].duration / total,
                    {part: d.timer[t].duration / total for part, t in parts.items()},
                )
                for stage, (timer, parts) in _TIMERS.items()
            }
        return out


@contextlib.contextmanager
def step_stats() -> Iterator[StepStats]:
    """Within it, every ``mujoco.mj_step`` is timed by MuJoCo's timers and its solver watched.

    The timer callback is Python, which slows each step, so only the timers' shares mean
    anything, not their seconds. ``mj_step`` and the callback before it are restored on exit.
    """
    stats = StepStats()
    step, clock = mujoco.mj_step, mujoco.get_mjcb_time()

    def watched(m: mujoco.MjModel, d: mujoco.MjData, *args: Any) -> None:
        step(m, d, *args)
        stats.data = d
        stats.iterations.append(int(d.solver_niter[0]))
        stats.rows.append(int(d.nefc))
        stats.equality_rows.append(int(d.ne))

    mujoco.set_mjcb_time(lambda: time.perf_counter() * 1e6)
    mujoco.mj_step = watched
    try:
        yield stats
    finally:
        mujoco.mj_step = step
        mujoco.set_mjcb_time(clock)


def check_bench(seconds: float, repeats: int) -> None:
    """Refuse a run :func:`bench_scene` cannot time (ConfigError naming the field).

    ``seconds`` must be at least one timestep of the benchmarked scenes: below it
    ``run_for`` takes no step, and there is nothing to time or split.
    """
    integer("repeats", repeats, 1)
    real("seconds", seconds, SceneOptions().timestep, MAX_SECONDS, "s")


def bench_scene(seconds: float = 3.0, repeats: int = 3) -> list[dict[str, Any]]:
    """Per cloth model and jacket resolution: median real-time factor and MuJoCo's cost split.

    The real-time factor is measured with no timer callback (a Python callback slows each
    step); the split is measured in a separate pass with one, so only its ratios are used.
    The scene starts from its holding pose each run, the jacket at rest.
    """
    check_bench(seconds, repeats)
    rows = []
    for cloth, resolution in ((c, r) for c in CLOTH_MODELS for r in JACKET_RESOLUTIONS):
        scene = build_scene(options=SceneOptions(jacket=resolution, cloth=cloth))
        m = scene.model
        factors = []
        for _ in range(repeats):
            scene.reset()
            factors.append(seconds / _timed(scene, seconds))
        scene.reset()
        with step_stats() as stats:
            scene.run_for(seconds)
        shares = stats.summary(int(m.opt.iterations))["shares"]
        solver = shares["constraint solver"][0]
        collision = shares["positions"][1]["collision"]
        rows.append(
            {
                "jacket": resolution,
                "cloth": cloth,
                "integrator": mujoco.mjtIntegrator(m.opt.integrator).name[len("mjINT_") :],
                "vertices": scene.handles.jacket.n_vertices,
                "timestep": m.opt.timestep,
                "real_time_factor": statistics.median(factors),
                "runs": factors,
                "collision": collision,
                "solver": solver,
                "rest": 1.0 - (collision + solver),
            }
        )
    return rows
