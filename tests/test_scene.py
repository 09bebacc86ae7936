"""The composed dressing scene: stable, held, and its wrist sensors read what they carry."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import mujoco
import numpy as np
import pytest

from dressing_sim.errors import ConfigError, InvalidName, ModelError
from dressing_sim.scene.compose import DressingScene, SceneOptions, build_scene
from dressing_sim.scene.human import HumanBody
from dressing_sim.scene.robot import SIDES

G = 9.81


@pytest.fixture(scope="module")
def coarse() -> DressingScene:
    return build_scene(options=SceneOptions(jacket="coarse"))


def _warnings(data: mujoco.MjData) -> dict[int, int]:
    return {i: int(w.number) for i, w in enumerate(data.warning) if w.number}


def _grip_gap(scene: DressingScene) -> float:
    """Largest distance between a held jacket vertex and its gripper site (m)."""
    m, d = scene.model, scene.data
    gaps = []
    for side in SIDES:
        for eq_name in scene.handles.grip_equalities[side]:
            eq = m.equality(eq_name)
            gaps.append(np.linalg.norm(d.site_xpos[eq.obj1id] - d.site_xpos[eq.obj2id]))
    return float(max(gaps))


def test_names_are_prefixed_and_resolve(coarse: DressingScene) -> None:
    m, h = coarse.model, coarse.handles
    for side in SIDES:
        assert m.site(h.endpoint_site[side]).name.startswith("robot/")
        assert m.sensor(h.wrist_force[side]).name == f"robot/{side}_wrist_force"
        assert m.body(h.gripper_body[side]).name == f"robot/{side}_gripper"
    assert m.camera(h.top_camera).id >= 0
    assert m.body("human/" + h.human.root_body).id >= 0
    assert m.body(h.jacket.body_name(0)).name.startswith("jacket/")
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_AUTORESET
    assert 100 <= h.jacket.n_vertices <= 250


def test_the_grippers_start_at_the_jackets_shoulders(coarse: DressingScene) -> None:
    coarse.reset()
    shoulders = coarse.handles.jacket.shoulder_positions
    for side, target in zip(SIDES, shoulders, strict=True):
        pos = coarse.physics.named.data.site_xpos[coarse.handles.endpoint_site[side]]
        np.testing.assert_allclose(pos, target, atol=1e-3)
    assert _grip_gap(coarse) < 1e-6


@pytest.mark.parametrize("resolution", ["coarse", "default"])
def test_ten_seconds_at_rest_without_warnings_falling_or_exploding(resolution: str) -> None:
    scene = build_scene(options=SceneOptions(jacket=resolution))
    m, d = scene.model, scene.data
    layout = scene.handles.jacket
    vertex_bodies = np.array([m.body(n).id for n in layout.body_names()])
    max_speed_after_1s = 0.0
    for step in range(round(10.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
        if step % 50 == 0:
            assert not _warnings(d), f"MuJoCo warning at t={d.time:.3f}: {_warnings(d)}"
            assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
            if d.time > 1.0:
                speeds = np.linalg.norm(d.cvel[vertex_bodies, 3:], axis=1)
                max_speed_after_1s = max(max_speed_after_1s, float(speeds.max()))
    assert not _warnings(d)
    assert d.time == pytest.approx(10.0)  # no automatic reset to t = 0
    assert _grip_gap(scene) < 0.01
    # Bounded, not settled: the edge-constraint cloth keeps a 0.2-0.4 m/s flutter at a few
    # vertices after the arms' start-up transient (see assets/jacket/README.md).
    assert max_speed_after_1s < 2.0
    grippers = np.array([d.xpos[m.body(scene.handles.gripper_body[s]).id] for s in SIDES])
    span = np.linalg.norm(d.xpos[vertex_bodies][:, None] - grippers[None], axis=2).min(axis=1)
    assert span.max() < layout.options.width  # nothing flew off


def test_wrist_sensors_read_gripper_plus_jacket_weight(coarse: DressingScene) -> None:
    coarse.reset()
    coarse.run_for(3.0)
    d = coarse.data
    assert not any(c.flex.max() >= 0 for c in d.contact[: d.ncon]), "jacket should hang free"
    up = {s: coarse.wrist_force_world(s)[2] for s in SIDES}
    below = {s: coarse.below_sensor_mass(s) for s in SIDES}
    jacket = coarse.handles.jacket.total_mass
    total = (below["right"] + below["left"] + jacket) * G
    assert up["right"] + up["left"] == pytest.approx(total, rel=0.02)
    for side in SIDES:  # the jacket hangs symmetrically: each side carries about half
        assert up[side] == pytest.approx((below[side] + 0.5 * jacket) * G, rel=0.05)


def test_a_known_push_on_the_gripper_changes_the_reading_by_the_push(
    coarse: DressingScene,
) -> None:
    coarse.reset()
    coarse.run_for(2.0)
    side = "right"
    before = np.mean([_step_read(coarse, side) for _ in range(50)], axis=0)
    gripper = coarse.model.body(coarse.handles.gripper_body[side]).id
    coarse.data.xfrc_applied[gripper] = [0.0, 0.0, -10.0, 0.0, 0.0, 0.0]
    coarse.run_for(1.5)
    after = np.mean([_step_read(coarse, side) for _ in range(50)], axis=0)
    coarse.data.xfrc_applied[gripper] = 0.0
    np.testing.assert_allclose(after - before, [0.0, 0.0, 10.0], atol=0.5)


def _step_read(scene: DressingScene, side: str) -> np.ndarray:
    mujoco.mj_step(scene.model, scene.data)
    return scene.wrist_force_world(side)


def test_the_elastic_cloth_holds_without_warnings_under_the_discrete_integrator() -> None:
    scene = build_scene(options=SceneOptions(jacket="coarse", cloth="elastic"))
    assert scene.model.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE
    scene.run_for(2.0)
    assert not _warnings(scene.data)
    assert np.all(np.isfinite(scene.data.qpos))
    assert _grip_gap(scene) < 0.01
    up = sum(scene.wrist_force_world(s)[2] for s in SIDES)
    carried = sum(scene.below_sensor_mass(s) for s in SIDES) + scene.handles.jacket.total_mass
    assert up == pytest.approx(carried * G, rel=0.03)


def test_a_different_body_builds_and_holds() -> None:
    body = HumanBody.from_stature(1.60, 55.0)
    scene = build_scene(body, SceneOptions(jacket="coarse"))
    scene.run_for(1.0)
    assert not _warnings(scene.data)
    assert _grip_gap(scene) < 0.01


def test_bad_scene_options_name_the_field() -> None:
    with pytest.raises(InvalidName, match="default, coarse"):
        SceneOptions(jacket="fine")
    with pytest.raises(InvalidName, match="edge, elastic"):
        SceneOptions(cloth="silk")
    with pytest.raises(ConfigError) as err:
        SceneOptions(timestep=0.05)
    assert err.value.field == "timestep"
    # The edge cloth's constraints need a time constant (4 ms) of two timesteps: refused here,
    # naming the field the caller set, not later as the jacket's edge_timeconst.
    with pytest.raises(ConfigError, match=r"\[0\.00025, 0\.002\]") as err:
        SceneOptions(timestep=0.003)
    assert err.value.field == "timestep"
    SceneOptions(timestep=0.003, cloth="elastic").jacket_options()
    for timestep in (2.5e-4, 0.002):
        SceneOptions(timestep=timestep).jacket_options()


def test_a_holding_pose_off_in_position_or_orientation_is_refused(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from dressing_sim.scene import compose

    solve = compose.solve_arm_pose
    for errors in ({"position_error": 2e-3}, {"orientation_error": 0.05}):

        def off(*args: Any, errors: dict[str, float] = errors, **kwargs: Any) -> Any:
            return replace(solve(*args, **kwargs), **errors)

        monkeypatch.setattr(compose, "solve_arm_pose", off)
        with pytest.raises(ModelError, match="cannot reach the jacket's holding points"):
            build_scene(options=SceneOptions(jacket="coarse"))


def test_scene_helpers_refuse_bad_arguments(coarse: DressingScene) -> None:
    with pytest.raises(InvalidName, match="right, left"):
        coarse.wrist_force_world("middle")
    with pytest.raises(InvalidName, match="right, left"):
        coarse.below_sensor_mass("middle")
    with pytest.raises(ConfigError) as err:
        coarse.run_for(float("nan"))
    assert err.value.field == "seconds"
