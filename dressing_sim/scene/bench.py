"""Speed of the full scene: real-time factor and where a step's time goes."""

from __future__ import annotations

import statistics
import time
from typing import Any

import mujoco

from dressing_sim.scene.compose import (
    CLOTH_MODELS,
    JACKET_RESOLUTIONS,
    DressingScene,
    SceneOptions,
    build_scene,
)


def _timed(scene: DressingScene, seconds: float) -> float:
    start = time.perf_counter()
    scene.run_for(seconds)
    return time.perf_counter() - start


def bench_scene(seconds: float = 3.0, repeats: int = 3) -> list[dict[str, Any]]:
    """Per cloth model and jacket resolution: median real-time factor and MuJoCo's cost split.

    The real-time factor is measured with no timer callback (a Python callback slows each
    step); the split is measured in a separate pass with one, so only its ratios are used.
    The scene starts from its holding pose each run, the jacket at rest.
    """
    rows = []
    for cloth, resolution in ((c, r) for c in CLOTH_MODELS for r in JACKET_RESOLUTIONS):
        scene = build_scene(options=SceneOptions(jacket=resolution, cloth=cloth))
        m, d = scene.model, scene.data
        factors = []
        for _ in range(repeats):
            scene.reset()
            factors.append(seconds / _timed(scene, seconds))
        scene.reset()
        mujoco.set_mjcb_time(lambda: time.perf_counter() * 1e6)
        try:
            scene.run_for(seconds)
        finally:
            mujoco.set_mjcb_time(None)
        total = d.timer[mujoco.mjtTimer.mjTIMER_STEP].duration
        collision = d.timer[mujoco.mjtTimer.mjTIMER_POS_COLLISION].duration
        solver = d.timer[mujoco.mjtTimer.mjTIMER_CONSTRAINT].duration
        rows.append(
            {
                "jacket": resolution,
                "cloth": cloth,
                "integrator": mujoco.mjtIntegrator(m.opt.integrator).name[len("mjINT_") :],
                "vertices": scene.handles.jacket.n_vertices,
                "timestep": m.opt.timestep,
                "real_time_factor": statistics.median(factors),
                "runs": factors,
                "collision": collision / total,
                "solver": solver / total,
                "rest": 1.0 - (collision + solver) / total,
            }
        )
    return rows
