"""Property tests of the seated person model (dressing_sim.scene.human)."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from dressing_sim.errors import ConfigError, InvalidName, ModelError
from dressing_sim.scene.human import (
    ARM_JOINTS,
    CAPSULES_PER_SEGMENT,
    LANDMARKS,
    SEGMENTS,
    SIDES,
    HumanBody,
    HumanHandles,
    arm_pose_to_qpos,
    build_human,
    human_scene_spec,
    human_xml,
    main,
    set_arm_pose,
)

# About a 5th-percentile woman and a 95th-percentile man (see assets/human/README.md).
SMALL = HumanBody.from_stature(1.52, 50.0)
LARGE = HumanBody.from_stature(1.88, 105.0, x=0.9, y=-0.2, yaw=0.6)
BODIES = {"default": HumanBody.default(), "small": SMALL, "large": LARGE}


def compile_scene(
    body: HumanBody, integrator: mujoco.mjtIntegrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
) -> tuple[mujoco.MjModel, mujoco.MjData, HumanHandles]:
    spec, handles = human_scene_spec(body)
    spec.option.integrator = integrator
    model = spec.compile()
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data, handles


def warnings(data: mujoco.MjData) -> dict[str, int]:
    return {
        mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number
    }


def site(model: mujoco.MjModel, data: mujoco.MjData, h: HumanHandles, side: str, lm: str):
    return data.site_xpos[h.site_id(model, side, lm)].copy()


def person_frame(body: HumanBody) -> tuple[np.ndarray, np.ndarray]:
    """Origin and rotation (columns = person x, y, z axes in world) of the person frame."""
    c, s = math.cos(body.yaw), math.sin(body.yaw)
    return np.array([body.x, body.y, 0.0]), np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.mark.parametrize("which", sorted(BODIES))
def test_segment_lengths_match_profile(which: str) -> None:
    body = BODIES[which]
    model, data, h = compile_scene(body)
    # Bend every joint so the check is not just along one axis.
    pose = arm_pose_to_qpos(
        body,
        shoulder_flex=-0.4,
        shoulder_abd=0.3,
        shoulder_rot=0.2,
        elbow_flex=0.9,
        wrist_flex=0.3,
        wrist_dev=0.2,
    )
    for side in SIDES:
        set_arm_pose(model, data, h, side, pose)
    mujoco.mj_forward(model, data)
    expected = {
        ("shoulder", "elbow"): body.upper_arm_length,
        ("elbow", "wrist"): body.forearm_length,
        ("wrist", "fingertip"): body.hand_length,
        ("wrist", "hand"): body.hand_length / 2.0,
    }
    for side in SIDES:
        for (a, b), length in expected.items():
            dist = np.linalg.norm(site(model, data, h, side, a) - site(model, data, h, side, b))
            assert dist == pytest.approx(length, abs=1e-6), (side, a, b)
    # The fingertip site lies on the surface of the last hand capsule.
    for side in SIDES:
        tip_geom = model.geom(h.full(h.geoms[f"{side}_hand"][-1])).id
        tip = site(model, data, h, side, "fingertip")
        centre = data.geom_xpos[tip_geom]
        axis = data.geom_xmat[tip_geom].reshape(3, 3)[:, 2]
        half = model.geom_size[tip_geom, 1]
        end = min(
            (centre + half * axis, centre - half * axis), key=lambda p: np.linalg.norm(p - tip)
        )
        assert np.linalg.norm(tip - end) == pytest.approx(body.hand_radius, abs=1e-9)


@pytest.mark.parametrize("which", sorted(BODIES))
def test_shoulders_at_height_width_and_yaw(which: str) -> None:
    body = BODIES[which]
    model, data, h = compile_scene(body)
    origin, rot = person_frame(body)
    for side, sign in (("right", -1.0), ("left", 1.0)):
        expected = origin + rot @ np.array([0.0, sign * body.shoulder_width / 2, 0.0])
        expected[2] = body.shoulder_height
        np.testing.assert_allclose(site(model, data, h, side, "shoulder"), expected, atol=1e-9)
    np.testing.assert_allclose(data.site_xpos[model.site(h.full(h.origin_site)).id], origin)
    # Zero pose: every landmark hangs straight below its shoulder.
    for side in SIDES:
        shoulder = site(model, data, h, side, "shoulder")
        for lm in LANDMARKS:
            np.testing.assert_allclose(site(model, data, h, side, lm)[:2], shoulder[:2], atol=1e-9)


def test_sign_conventions() -> None:
    body = dataclasses.replace(HumanBody.default(), yaw=1.1, x=0.3, y=0.4)
    model, data, h = compile_scene(body)
    _, rot = person_frame(body)

    def moved(side: str, landmark: str, **angles: float) -> np.ndarray:
        """Displacement of a landmark in the person frame after setting the given angles."""
        set_arm_pose(model, data, h, side, np.zeros(len(ARM_JOINTS)))
        mujoco.mj_forward(model, data)
        before = site(model, data, h, side, landmark)
        set_arm_pose(model, data, h, side, arm_pose_to_qpos(body, **angles))
        mujoco.mj_forward(model, data)
        return rot.T @ (site(model, data, h, side, landmark) - before)

    for side, outward in (("right", -1.0), ("left", 1.0)):
        assert moved(side, "elbow", shoulder_flex=0.5)[0] > 0.1  # forward
        assert moved(side, "elbow", shoulder_flex=-0.5)[0] < -0.1  # backward (extension)
        assert outward * moved(side, "elbow", shoulder_abd=0.5)[1] > 0.1  # away from midline
        assert moved(side, "wrist", elbow_flex=0.8)[0] > 0.1  # forearm forward
        # Internal rotation swings a forearm bent forward towards the midline.
        bent = moved(side, "wrist", elbow_flex=math.pi / 2, shoulder_rot=0.5)
        assert -outward * bent[1] > 0.05
        assert -outward * moved(side, "fingertip", wrist_flex=0.8)[1] > 0.05  # palm flexion
        assert moved(side, "fingertip", wrist_dev=0.3)[0] > 0.02  # radial: towards the thumb


@pytest.mark.parametrize(
    "integrator",
    [mujoco.mjtIntegrator.mjINT_EULER, mujoco.mjtIntegrator.mjINT_IMPLICITFAST],
    ids=["euler", "implicitfast"],
)
def test_zero_pose_holds_for_5_s(integrator: mujoco.mjtIntegrator) -> None:
    model, data, h = compile_scene(LARGE, integrator)
    mujoco.mj_step(model, data, round(5.0 / model.opt.timestep))
    assert warnings(data) == {}
    for side in SIDES:
        assert np.max(np.abs(data.qpos[h.qpos_adr(model, side)])) < 0.01
        # Nothing touches the arms: the contact sensors read zero.
        for part in ("arm", *SEGMENTS):
            np.testing.assert_allclose(h.contact_force(model, data, side, part), 0.0, atol=1e-9)
    assert data.ncon == 0


def _deflect_and_release(
    body: HumanBody, force: np.ndarray
) -> tuple[float, float, float, np.ndarray]:
    """Push the right hand for 2 s, release for 3 s.

    Returns the hand's deflection, the largest joint angle after release, the largest range
    violation while pushed, and the pushed joint angles.
    """
    model, data, h = compile_scene(body)
    hand = h.body_id(model, "right", "hand")
    start = site(model, data, h, "right", "hand")
    data.xfrc_applied[hand, :3] = force
    mujoco.mj_step(model, data, 1000)
    deflection = float(np.linalg.norm(site(model, data, h, "right", "hand") - start))
    ids = h.joint_ids(model, "right")
    q = data.qpos[h.qpos_adr(model, "right")].copy()
    lo, hi = model.jnt_range[ids].T
    excess = float(np.max(np.maximum(lo - q, 0.0) + np.maximum(q - hi, 0.0)))
    data.xfrc_applied[hand] = 0.0
    mujoco.mj_step(model, data, 1500)
    residual = float(np.max(np.abs(data.qpos[h.qpos_adr(model, "right")])))
    assert warnings(data) == {}
    return deflection, residual, excess, q


def test_compliance_scales_with_stiffness_and_recovers() -> None:
    soft = HumanBody.default()
    stiff = dataclasses.replace(
        soft,
        shoulder_stiffness=3 * soft.shoulder_stiffness,
        elbow_stiffness=3 * soft.elbow_stiffness,
        wrist_stiffness=3 * soft.wrist_stiffness,
    )
    push = np.array([10.0, 0.0, 0.0])  # 10 N forward on the hand
    soft_defl, soft_back, _, _ = _deflect_and_release(soft, push)
    stiff_defl, stiff_back, _, _ = _deflect_and_release(stiff, push)
    assert soft_defl > 0.1  # the person yields: ~0.22 m measured
    assert stiff_defl < 0.5 * soft_defl  # ~0.08 m measured
    assert soft_back < 0.01 and stiff_back < 0.01


@pytest.mark.parametrize(
    "force",
    [(-60.0, 0.0, 60.0), (60.0, 0.0, 60.0), (0.0, -60.0, 0.0)],
    ids=["back_up", "forward_up", "out"],
)
def test_joint_ranges_are_respected(force: tuple[float, float, float]) -> None:
    body = HumanBody.default()
    _, residual, excess, q = _deflect_and_release(body, np.array(force))
    assert excess < 0.02  # soft limit constraints: 0.008 rad measured (back_up, 85 N)
    assert residual < 0.01
    if force[0] < 0:  # pushed back and up: stopped at full shoulder extension, straight elbow
        assert q[0] == pytest.approx(body.shoulder_flex_range[0], abs=0.03)
        assert q[3] == pytest.approx(body.elbow_flex_range[0], abs=0.03)


def test_capsule_split_and_parts() -> None:
    model, _, h = compile_scene(HumanBody.default())
    ids = h.geom_ids(model)
    capsule = mujoco.mjtGeom.mjGEOM_CAPSULE
    for side in SIDES:
        total = 0
        for segment in SEGMENTS:
            geoms = ids[f"{side}_{segment}"]
            assert len(geoms) == CAPSULES_PER_SEGMENT[segment]
            assert all(model.geom_type[g] == capsule for g in geoms)
            assert all(model.geom_contype[g] and model.geom_conaffinity[g] for g in geoms)
            assert all(model.geom_bodyid[g] == h.body_id(model, side, segment) for g in geoms)
            total += len(geoms)
        assert total >= 3 * len(SEGMENTS) - 1
        for segment in ("upper_arm", "forearm"):
            assert len(ids[f"{side}_{segment}"]) >= 3
        assert model.body_gravcomp[h.body_id(model, side, "upper_arm")] == 1.0
    labelled = np.concatenate(list(ids.values()))
    assert len(set(labelled.tolist())) == len(labelled)  # every geom in one part only
    person = [g for g in range(model.ngeom) if model.geom(g).name.startswith(h.prefix)]
    assert sorted(person) == sorted(labelled.tolist())
    for part in ("torso", "head", "legs", "stool"):
        assert len(ids[part]) >= 1


@pytest.mark.parametrize("which", sorted(BODIES))
def test_hanging_arms_clear_the_static_body(which: str) -> None:
    model, data, h = compile_scene(BODIES[which])
    ids = h.geom_ids(model)
    static = np.concatenate([ids[p] for p in ("torso", "head", "legs", "stool")])
    shoulders = model.geom(h.full("shoulders")).id
    for side in SIDES:
        for segment in SEGMENTS:
            for g in ids[f"{side}_{segment}"]:
                for s in static:
                    if s == shoulders and segment == "upper_arm":
                        continue  # the upper arm starts inside the shoulder cap by design
                    dist = mujoco.mj_geomDistance(model, data, int(g), int(s), 1.0, None)
                    assert dist > 0.0, (model.geom(g).name, model.geom(s).name)
        # The hanging hand clears the floor.
        assert site(model, data, h, side, "fingertip")[2] > 0.02


def test_contact_sensor_reads_weight_of_box_on_forearm() -> None:
    body = HumanBody.default()
    spec, h = human_scene_spec(body)
    pose = arm_pose_to_qpos(body, elbow_flex=math.pi / 2)  # right forearm horizontal, forward
    model = spec.compile()
    data = mujoco.MjData(model)
    set_arm_pose(model, data, h, "right", pose)
    mujoco.mj_forward(model, data)
    middle = (site(model, data, h, "right", "elbow") + site(model, data, h, "right", "wrist")) / 2
    mass, half_height = 0.2, 0.01
    box = spec.worldbody.add_body(
        name="box", pos=middle + np.array([0.0, 0.0, body.forearm_radius + half_height + 0.002])
    )
    box.add_freejoint()
    box.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.03, 0.02, half_height],
        mass=mass,
        friction=[1.0, 0.005, 0.0001],
    )
    model = spec.compile()
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    data = mujoco.MjData(model)
    set_arm_pose(model, data, h, "right", pose)
    mujoco.mj_step(model, data, 1000)  # 2 s to settle
    weight = mass * -model.opt.gravity[2]
    assert warnings(data) == {}
    for part in ("arm", "forearm"):
        force = h.contact_force(model, data, "right", part)
        assert force[2] == pytest.approx(-weight, rel=0.1)  # pressed down by the box
        assert np.linalg.norm(force[:2]) < 0.1 * weight
    for part in ("upper_arm", "hand"):
        np.testing.assert_allclose(h.contact_force(model, data, "right", part), 0.0, atol=1e-9)
    np.testing.assert_allclose(h.contact_force(model, data, "left", "arm"), 0.0, atol=1e-9)


def test_actuators_are_compliant_position_servos() -> None:
    body = HumanBody.default()
    model, _, h = compile_scene(body)
    for side in SIDES:
        acts = h.actuator_ids(model, side)
        joints = h.joint_ids(model, side)
        for joint, a, j in zip(ARM_JOINTS, acts, joints, strict=True):
            assert model.actuator_trnid[a, 0] == j
            assert model.actuator_gainprm[a, 0] == pytest.approx(body.stiffness(joint))
            assert model.actuator_biasprm[a, 1] == pytest.approx(-body.stiffness(joint))
            assert model.actuator_biasprm[a, 2] == pytest.approx(-body.damping(joint))
            np.testing.assert_allclose(model.actuator_ctrlrange[a], body.joint_range(joint))
            np.testing.assert_allclose(model.jnt_range[j], body.joint_range(joint))


def test_build_into_degree_spec_and_twice() -> None:
    spec = mujoco.MjSpec()  # compiler.degree is True by default
    assert spec.compiler.degree
    a = build_human(spec, HumanBody.default())
    b = build_human(spec, dataclasses.replace(HumanBody.default(), y=1.0), name="other")
    with pytest.raises(ModelError):
        build_human(spec, HumanBody.default())
    # "" and "human" name the same default class, so the second is refused as a reuse.
    with pytest.raises(ModelError):
        build_human(spec, HumanBody.default(), name="")
    model = spec.compile()
    j = model.joint(a.full("right_elbow_flex")).id
    np.testing.assert_allclose(model.jnt_range[j], HumanBody.default().elbow_flex_range)
    act = model.actuator(a.full("right_elbow_flex")).id
    np.testing.assert_allclose(model.actuator_ctrlrange[act], HumanBody.default().elbow_flex_range)
    assert model.joint(b.full("left_wrist_dev")).id != model.joint(a.full("left_wrist_dev")).id


def test_standalone_xml_and_cli(tmp_path) -> None:
    model = mujoco.MjModel.from_xml_string(human_xml())
    assert model.nu == 2 * len(ARM_JOINTS)
    out = tmp_path / "human.xml"
    assert main(["--out", str(out), "--stature", "1.6", "--mass", "60"]) == 0
    # Per arm: the whole arm and each segment; one per static geom: torso 3, head 2, legs 6.
    assert mujoco.MjModel.from_xml_path(str(out)).nsensor == 2 * (1 + len(SEGMENTS)) + 11
    assert main(["--out", str(out), "--stature", "3"]) == 2


def test_arm_pose_to_qpos_validates() -> None:
    body = HumanBody.default()
    np.testing.assert_array_equal(arm_pose_to_qpos(body), np.zeros(len(ARM_JOINTS)))
    with pytest.raises(ConfigError) as err:
        arm_pose_to_qpos(body, elbow_flex=-0.5)
    assert err.value.field == "elbow_flex"
    with pytest.raises(ConfigError) as err:
        arm_pose_to_qpos(body, shoulder_rot=float("nan"))
    assert err.value.field == "shoulder_rot"
    clipped = arm_pose_to_qpos(body, elbow_flex=-0.5, shoulder_flex=9.0, clip=True)
    assert clipped[3] == 0.0 and clipped[0] == pytest.approx(body.shoulder_flex_range[1])


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("upper_arm_length", float("nan")),
        ("forearm_length", -0.25),
        ("hand_length", 0.5),
        ("upper_arm_radius", 0.0),
        ("forearm_radius", float("inf")),
        ("hand_mass", True),
        ("shoulder_height", "1.0"),
        ("shoulder_height", 1.45),  # too far above the seat
        ("shoulder_width", 0.1),
        ("torso_width", 0.33),  # hanging arms would cut into the torso
        ("torso_depth", 0.3),  # deeper than wide
        ("x", float("nan")),
        ("yaw", 10.0),
        ("shoulder_stiffness", 0.0),
        ("elbow_damping", -1.0),
        ("shoulder_flex_range", (0.2, 1.0)),  # zero pose outside
        ("elbow_flex_range", (0.0, 4.0)),
        ("wrist_dev_range", (0.1, -0.1)),
        ("wrist_flex_range", (float("nan"), 1.0)),
        ("shoulder_rot_range", 1.0),
        ("skin_friction", 0.0),
    ],
)
def test_bad_fields_raise_config_error(field: str, value: object) -> None:
    with pytest.raises(ConfigError) as err:
        dataclasses.replace(HumanBody.default(), **{field: value})
    assert err.value.field == field
    assert field in str(err.value)


def test_from_stature_validates() -> None:
    with pytest.raises(ConfigError) as err:
        HumanBody.from_stature(3.0, 70.0)
    assert err.value.field == "stature"
    with pytest.raises(ConfigError) as err:
        HumanBody.from_stature(1.7, float("nan"))
    assert err.value.field == "mass"
    with pytest.raises(InvalidName):
        HumanBody.from_stature(1.7, 70.0, arm_length=0.3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        HumanBody.default().x = 1.0  # type: ignore[misc]


def test_seat_height_moves_the_shoulders() -> None:
    # assets/human/README.md: shoulder height = seat + 0.315 H.
    low = HumanBody.from_stature(1.57, 70.0, seat_height=0.42)
    assert low.shoulder_height == pytest.approx(0.42 + 0.315 * 1.57, abs=1e-12)
    high = HumanBody.from_stature(1.57, 70.0, seat_height=0.48)
    assert high.shoulder_height - low.shoulder_height == pytest.approx(0.06, abs=1e-12)
    assert HumanBody.from_stature(1.57, 70.0).shoulder_height == pytest.approx(0.45 + 0.315 * 1.57)
    # A given shoulder height wins over the rule.
    pinned = HumanBody.from_stature(1.57, 70.0, seat_height=0.42, shoulder_height=0.95)
    assert pinned.shoulder_height == 0.95
    with pytest.raises(ConfigError) as err:
        HumanBody.from_stature(1.57, 70.0, seat_height="low")
    assert err.value.field == "seat_height"


def _rest_box_on(
    body: HumanBody, point: np.ndarray
) -> tuple[mujoco.MjModel, mujoco.MjData, set[str]]:
    """A 0.2 kg box dropped 2 mm above ``point`` (person frame = world here), settled 2 s."""
    spec, _ = human_scene_spec(body)
    half = 0.01
    box = spec.worldbody.add_body(name="box", pos=point + np.array([0.0, 0.0, half + 0.002]))
    box.add_freejoint()
    box.add_geom(
        name="box",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.02, 0.02, half],
        mass=0.2,
        friction=[1.0, 0.005, 0.0001],
    )
    model = spec.compile()
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, 1000)
    assert warnings(data) == {}
    box_id = model.geom("box").id
    touched = {
        model.geom(int(c.geom[1] if c.geom[0] == box_id else c.geom[0])).name
        for c in data.contact[: data.ncon]
        if box_id in (c.geom[0], c.geom[1])
    }
    return model, data, touched


def _top_of(body: HumanBody, geom: str) -> np.ndarray:
    """The highest point of a horizontal capsule's middle, or a point on the stool's seat
    behind the back (the torso covers its front)."""
    model, data, h = compile_scene(body)
    g = model.geom(h.full(geom)).id
    centre, size = data.geom_xpos[g], model.geom_size[g]
    if geom == "stool":
        return centre + np.array([-0.85 * size[0] + 0.02, 0.0, size[1]])
    return centre + np.array([0.0, 0.0, size[0]])


def test_static_part_sensors_read_the_weight_on_the_thigh_and_ignore_the_stool() -> None:
    body = HumanBody.default()
    _, h = human_scene_spec(body)
    assert set(h.part_sensors) == {"torso", "head", "legs"}
    # Every geom of the person's static parts has a sensor; the stool has none.
    for part, sensors in h.part_sensors.items():
        assert sensors == tuple(f"{g}_contact" for g in h.geoms[part])
    weight = 0.2 * 9.81
    # On the top of the right thigh, half-way to the knee.
    model, data, touched = _rest_box_on(body, _top_of(body, "right_thigh"))
    assert touched == {"human/right_thigh"}
    np.testing.assert_allclose(
        h.part_force(model, data, "legs"), [0, 0, -weight], atol=0.05 * weight
    )
    for part in ("torso", "head"):
        np.testing.assert_allclose(h.part_force(model, data, part), 0.0, atol=1e-9)
    # On the stool behind the back: furniture, not the person.
    model, data, touched = _rest_box_on(body, _top_of(body, "stool"))
    assert touched == {"human/stool"}
    for part in h.part_sensors:
        np.testing.assert_allclose(h.part_force(model, data, part), 0.0, atol=1e-9)
    with pytest.raises(InvalidName, match="torso, head, legs"):
        h.part_force(model, data, "stool")
