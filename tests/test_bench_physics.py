"""dressing_sim.dressing.bench: MuJoCo's timers and the solver watched over a run."""

from __future__ import annotations

import mujoco
import pytest

from dressing_sim.dressing.bench import format_physics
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
