"""dressing_sim.dressing.bench: MuJoCo's timers and the solver watched over a run."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import mujoco
import pytest

from dressing_sim.dressing.bench import format_bench, format_physics
from dressing_sim.scene.bench import step_stats
from dressing_sim.scene.compose import SceneOptions, build_scene


def test_step_stats_counts_every_step_and_restores_mujoco() -> None:
    scene = build_scene(options=SceneOptions(jacket="coarse"))
    step = mujoco.mj_step
    cap = int(scene.model.opt.iterations)
    with step_stats() as stats:
        scene.run_for(0.05)
    assert mujoco.mj_step is step
    result = stats.summary(cap)
    assert result["steps"] == round(0.05 / scene.model.opt.timestep) == 25
    assert all(0 <= n <= cap for n in stats.iterations)
    assert result["at_cap"] == sum(n >= cap for n in stats.iterations) / 25
    assert result["rows_median"] >= result["equality_rows_median"] > 0
    shares = {stage: share for stage, (share, _) in result["shares"].items()}
    # The solver, positions and velocities are disjoint stages of mj_step; kinematics, making
    # constraints and collision are parts of positions.
    assert 0.5 < sum(shares.values()) <= 1.0
    share, parts = result["shares"]["positions"]
    assert set(parts) == {"kinematics", "making constraints", "collision"}
    assert 0.0 < sum(parts.values()) <= share
    assert "constraint solver" in format_physics(result)
    # Outside the block nothing is watched and no timer callback is set.
    assert mujoco.get_mjcb_time() is None
    scene.run_for(0.01)
    assert len(stats.iterations) == 25


def test_step_stats_drops_timers_a_reset_cleared() -> None:
    scene = build_scene(options=SceneOptions(jacket="coarse"))
    with step_stats() as stats:
        scene.run_for(0.02)
        scene.reset()  # clears MjData's timers: they no longer cover every step seen
        scene.run_for(0.02)
    result = stats.summary(30)
    assert result["steps"] == 20 and result["shares"] == {}
    assert "timers not available" in format_physics(result)


def test_step_stats_restores_mujoco_when_the_run_fails() -> None:
    step = mujoco.mj_step
    with pytest.raises(RuntimeError), step_stats():
        raise RuntimeError("the run failed")
    assert mujoco.mj_step is step and mujoco.get_mjcb_time() is None


def test_step_stats_restores_a_callback_set_before_it() -> None:
    def clock() -> int:
        return 0

    mujoco.set_mjcb_time(clock)
    try:
        with step_stats():
            assert mujoco.get_mjcb_time() is not clock
        assert mujoco.get_mjcb_time() is clock
    finally:
        mujoco.set_mjcb_time(None)


# In a fresh process that imports little and starts no threads, so the block is sure to set
# the peak: what is resident now (Linux's VmRSS, kB) plus the block.
PEAK_CHECK = """
import numpy as np
from dressing_sim.provenance import peak_rss_mb
def resident():
    for line in open("/proc/self/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024 / 1e6
now = resident()
block = np.ones(300_000_000 // 8)  # 300 MB, written, so its pages are resident
print(now, peak_rss_mb())
"""


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads VmRSS in /proc")
def test_peak_memory_is_in_megabytes_and_sees_a_new_allocation() -> None:
    out = subprocess.run(
        [sys.executable, "-c", PEAK_CHECK], capture_output=True, text=True, check=True
    ).stdout
    now, peak = map(float, out.split())
    assert now > 10  # numpy is loaded
    assert 290 < peak - now < 1000  # a unit off (KiB for bytes or back) is 1000 times off


def _bench_result(**extra: Any) -> dict[str, Any]:
    return {
        "user": "user1",
        "jacket": "coarse",
        "perception": "truth",
        "repeats": 1,
        "wall": 8.0,
        "walls": [8.0],
        "scene_build": 0.2,
        "split": {"physics": 4.0, "ik": 1.0, "other": 3.0, "sim_time": 12.0},
        "real_time_factor": 1.5,
        "arms": [("right", "converged", 1)],
        "beyond_jacket_reach": False,
        "peak_person_force": 3.0,
        "peak_person_force_sustained": 1.0,
        **extra,
    }


def test_bench_prints_the_peak_memory_where_it_is_known() -> None:
    text = format_bench(_bench_result(peak_rss_mb=236.6))
    assert "peak memory of the process: 237 MB (resident)" in text
    assert "peak memory" not in format_bench(_bench_result(peak_rss_mb=None))
    recorded = format_bench(
        _bench_result(
            peak_rss_mb=236.6,
            wall_recorded=8.4,
            overhead=0.05,
            recording_mb=2.7,
            peak_rss_recorded_mb=333.2,
        )
    )
    assert "file 2.7 MB, peak memory 333 MB" in recorded
