"""Property tests of the jacket pattern, its MuJoCo flex and a short simulation in a rig."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np
import pytest

from dressing_sim.errors import ConfigError, InvalidName, ModelError
from dressing_sim.scene.jacket import (
    JacketLayout,
    JacketOptions,
    JacketRig,
    attach_jacket,
    boundary_edges,
    buckling_seed,
    build_jacket,
    build_rig,
    jacket_xml,
    main,
    make_pattern,
    set_vertex_positions,
    triangle_areas,
    vertex_positions,
)

VERTEX_RANGE = {"default": (300, 800), "coarse": (100, 250)}


def winding_number(loop: np.ndarray, point: np.ndarray) -> int:
    """How many times a closed 2D polyline goes counter-clockwise around a point."""
    rel = loop - point
    angles = np.arctan2(rel[:, 1], rel[:, 0])
    steps = np.angle(np.exp(1j * (np.roll(angles, -1) - angles)))
    return round(steps.sum() / (2 * np.pi))


@pytest.fixture(scope="module", params=["default", "coarse"])
def built(request: pytest.FixtureRequest) -> tuple[JacketLayout, mujoco.MjModel]:
    spec = mujoco.MjSpec()
    layout = build_jacket(spec, JacketOptions(resolution=request.param), origin=[0.6, 0.0, 0.9])
    return layout, spec.compile()


# --- pattern and mesh -------------------------------------------------------------------------


def test_vertex_counts_in_range(built: tuple[JacketLayout, mujoco.MjModel]) -> None:
    layout, model = built
    lo, hi = VERTEX_RANGE[layout.options.resolution]
    assert lo <= layout.n_vertices <= hi
    assert model.flex_vertnum[0] == layout.n_vertices


def test_total_mass(built: tuple[JacketLayout, mujoco.MjModel]) -> None:
    layout, model = built
    assert 0.3 <= layout.total_mass <= 0.6
    assert layout.total_mass == pytest.approx(layout.options.mass, rel=1e-9)
    ids = [model.body(n).id for n in layout.body_names()]
    assert model.body_mass[ids].sum() == pytest.approx(layout.options.mass, rel=1e-6)
    assert (layout.vertex_masses > 0).all()


def test_no_small_or_sliver_triangles(built: tuple[JacketLayout, mujoco.MjModel]) -> None:
    layout, _ = built
    areas = triangle_areas(layout.rest_positions, layout.triangles)
    assert areas.min() > 1.0e-4  # 1 cm^2; the smallest are at the grips (2 cm legs)
    p = layout.rest_positions[layout.triangles]
    for k in range(3):
        a = p[:, (k + 1) % 3] - p[:, k]
        b = p[:, (k + 2) % 3] - p[:, k]
        cos = (a * b).sum(1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
        assert np.degrees(np.arccos(cos)).min() > 20.0


def test_mesh_is_flat_centred_and_consistently_oriented(
    built: tuple[JacketLayout, mujoco.MjModel],
) -> None:
    layout, _ = built
    o = layout.options
    p = layout.rest_positions
    np.testing.assert_allclose(p[:, 0], 0.6)
    np.testing.assert_allclose([p[:, 1].min(), p[:, 1].max()], [-o.width / 2, o.width / 2])
    np.testing.assert_allclose(
        [p[:, 2].min(), p[:, 2].max()], [0.9 - o.height / 2, 0.9 + o.height / 2]
    )
    a, b, c = (p[layout.triangles[:, k]] for k in range(3))
    normals = np.cross(b - a, c - a)
    assert (normals[:, 0] > 0).all()  # every triangle faces +x
    assert np.unique(layout.triangles).size == layout.n_vertices  # no dangling vertices
    area = triangle_areas(p, layout.triangles).sum()
    assert area == pytest.approx(o.area, rel=0.02)  # holes are polygons inside the ellipses


def test_armhole_loops_are_closed_boundary_loops(
    built: tuple[JacketLayout, mujoco.MjModel],
) -> None:
    layout, _ = built
    o = layout.options
    boundary = boundary_edges(layout.triangles)
    centres = o.armhole_centers()
    for loop, centre in zip((layout.right_armhole, layout.left_armhole), centres, strict=True):
        assert len(loop) >= 12
        assert len(set(loop.tolist())) == len(loop)
        for a, b in zip(loop, np.roll(loop, -1), strict=True):
            assert (min(a, b), max(a, b)) in boundary
        # The loop winds once counter-clockwise around the armhole centre.
        centre_yz = np.array([centre[0], 0.9 - o.height / 2 + centre[1]])
        assert winding_number(layout.rest_positions[loop][:, 1:], centre_yz) == 1
    assert set(layout.right_armhole.tolist()).isdisjoint(layout.left_armhole.tolist())
    assert (layout.rest_positions[layout.right_armhole, 1] < 0).all()
    # Outer rectangle plus two armholes: Euler characteristic V - E + F = 2 - 1 - 2 = -1.
    tri = layout.triangles
    edges = {tuple(sorted((int(t[i]), int(t[(i + 1) % 3])))) for t in tri for i in range(3)}
    assert layout.n_vertices - len(edges) + len(tri) == -1


def test_shoulder_patches(built: tuple[JacketLayout, mujoco.MjModel]) -> None:
    layout, _ = built
    o = layout.options
    right, left = layout.shoulder_positions
    np.testing.assert_allclose(right, [0.6, -o.shoulder_spacing / 2, 0.9 + o.height / 2])
    np.testing.assert_allclose(left, [0.6, o.shoulder_spacing / 2, 0.9 + o.height / 2])
    for patch, shoulder in ((layout.right_patch, right), (layout.left_patch, left)):
        assert len(patch) == 4
        dist = np.linalg.norm(layout.rest_positions[patch] - shoulder, axis=1)
        assert dist.max() == pytest.approx(o.grip_half_width)
    assert layout.right_shoulder in layout.right_patch
    assert layout.left_shoulder in layout.left_patch


@pytest.mark.parametrize(
    "overrides",
    [
        {"width": 0.7, "shoulder_spacing": 0.36, "armhole_half_width": 0.08},
        {"height": 0.8, "armhole_half_height": 0.16, "strap_width": 0.1},
        {
            "width": 1.2,
            "shoulder_spacing": 0.6,
            "armhole_half_width": 0.15,
            "grip_half_width": 0.01,
        },
        {"resolution": "default", "strap_width": 0.035, "grip_half_width": 0.015},
    ],
)
def test_other_patterns_triangulate_cleanly(overrides: dict[str, object]) -> None:
    o = JacketOptions(**{"resolution": "coarse", **overrides})  # type: ignore[arg-type]
    p = make_pattern(o)
    areas = triangle_areas(p.points, p.triangles)
    assert areas.min() > 0.2 * min(o.grip_half_width, o.edge_length) ** 2
    assert areas.sum() == pytest.approx(o.area, rel=0.03)
    assert np.unique(p.triangles).size == len(p.points)
    boundary = boundary_edges(p.triangles)
    for loop in p.armholes:
        pairs = zip(loop, np.roll(loop, -1), strict=True)
        assert all((min(a, b), max(a, b)) in boundary for a, b in pairs)


def test_pattern_is_deterministic_and_mirror_symmetric() -> None:
    o = JacketOptions(resolution="coarse")
    a, b = make_pattern(o), make_pattern(o)
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.triangles, b.triangles)
    mirrored = a.points * [-1.0, 1.0]
    gap = np.linalg.norm(mirrored[:, None] - a.points[None], axis=2).min(axis=1)
    assert gap.max() < 1e-9


# --- MuJoCo model -----------------------------------------------------------------------------


def test_compiled_flex_matches_layout(built: tuple[JacketLayout, mujoco.MjModel]) -> None:
    layout, model = built
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    ids = [model.body(n).id for n in layout.body_names()]
    np.testing.assert_allclose(data.xpos[ids], layout.rest_positions, atol=1e-6)
    f = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_FLEX, layout.name)
    assert model.flex_dim[f] == 2
    assert model.flex_condim[f] == 3
    assert model.flex_friction[f, 0] == pytest.approx(layout.options.friction)
    assert model.flex_selfcollide[f] == mujoco.mjtFlexSelf.mjFLEXSELF_NONE
    assert model.flex_passive[f] == 0
    tri = model.flex_elem[: 3 * len(layout.triangles)].reshape(-1, 3)
    np.testing.assert_array_equal(tri, layout.triangles)
    assert layout.body_name_pattern.format(7) == layout.body_name(7) == "jacket_7"
    with pytest.raises(ConfigError) as err:
        layout.body_name(len(layout.rest_positions))
    assert err.value.field == "index"
    assert model.eq_type[0] == mujoco.mjtEq.mjEQ_FLEX  # inextensible edges ("edge" model)
    assert model.eq_solref[0, 0] == pytest.approx(layout.options.edge_timeconst)
    fold = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_FLEX, f"{layout.name}_fold")
    assert model.flex_dim[fold] == 1 and model.flex_contype[fold] == 0
    assert model.flex_edgenum[fold] == len(layout.fold_pairs)


def test_elastic_model_uses_shell_elasticity() -> None:
    options = JacketOptions(resolution="coarse", cloth_model="elastic")
    assert options.integrator == "discrete"
    rig = build_rig(options, with_arm=False)
    model = rig.spec.compile()
    f = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_FLEX, rig.layout.name)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE
    assert model.flex_damping[f] == pytest.approx(options.damping)
    assert np.abs(model.flex_stiffness).max() > 0  # elastic stiffness was compiled
    assert model.nflex == 1  # no fold springs: edge stiffness is rejected under "discrete"
    assert (model.eq_type == mujoco.mjtEq.mjEQ_CONNECT).all()


def test_build_on_a_body_needs_its_spec() -> None:
    spec = mujoco.MjSpec()
    holder = spec.worldbody.add_body(name="holder", pos=[0.1, 0.0, 0.0])
    with pytest.raises(ConfigError) as err:
        build_jacket(holder, JacketOptions(resolution="coarse"), origin=[0.5, 0, 1])
    assert err.value.field == "spec"
    layout = build_jacket(
        holder, JacketOptions(resolution="coarse"), origin=[0.5, 0, 1], name="vest", spec=spec
    )
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    pos = data.xpos[model.body(layout.body_name(0)).id]
    np.testing.assert_allclose(pos, layout.rest_positions[0] + [0.1, 0, 0], atol=1e-6)


def test_attach_rejects_unknown_body() -> None:
    spec = mujoco.MjSpec()
    layout = build_jacket(spec, JacketOptions(resolution="coarse"), origin=[0.5, 0, 1])
    with pytest.raises(ModelError):
        attach_jacket(spec, layout, right_body="nope", left_body="nope")


def test_xml_scene_round_trip(tmp_path: Path) -> None:
    options = JacketOptions(resolution="coarse")
    model = mujoco.MjModel.from_xml_string(jacket_xml(options))
    assert model.nflex == 2
    out = tmp_path / "jacket.xml"
    assert main(["--resolution", "coarse", "--out", str(out)]) == 0
    reloaded = mujoco.MjModel.from_xml_path(str(out))
    assert reloaded.nv == model.nv
    assert str(tmp_path) not in out.read_text()  # the scene names no machine paths


# --- simulation -------------------------------------------------------------------------------


class Sim:
    """Steps a rig and records what the tests check."""

    def __init__(self, rig: JacketRig) -> None:
        self.rig = rig
        self.model = rig.spec.compile()
        self.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        self.data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, self.data)
        layout = rig.layout
        self.vertex_ids = np.array([self.model.body(n).id for n in layout.body_names()])
        self.gripper_ids = [self.model.body(g).id for g in rig.grippers]
        self.patches = (layout.right_patch, layout.left_patch)
        # Where each patch vertex sits relative to its gripper when held.
        self.offsets = [
            self.data.xpos[self.vertex_ids[p]] - self.data.xpos[g]
            for p, g in zip(self.patches, self.gripper_ids, strict=True)
        ]
        self.actuator_ids = [[self.model.actuator(a).id for a in axes] for axes in rig.actuators]
        self.max_attach_error = 0.0
        self.max_speed_after_settle = 0.0
        self.max_distance = 0.0

    def step(self, seconds: float, ctrl: Callable[[mujoco.MjData], None] | None = None) -> None:
        m, d = self.model, self.data
        for k in range(round(seconds / m.opt.timestep)):
            if ctrl is not None:
                ctrl(d)
            mujoco.mj_step(m, d)
            assert all(w.number == 0 for w in d.warning), f"MuJoCo warning at t={d.time:.3f}"
            if k % 5:
                continue
            assert np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()
            pos = d.xpos[self.vertex_ids]
            for patch, g, off in zip(self.patches, self.gripper_ids, self.offsets, strict=True):
                err = np.linalg.norm(pos[patch] - d.xpos[g] - off, axis=1).max()
                self.max_attach_error = max(self.max_attach_error, float(err))
            if d.time > 0.5:
                speed = np.linalg.norm(d.cvel[self.vertex_ids, 3:], axis=1).max()
                self.max_speed_after_settle = max(self.max_speed_after_settle, float(speed))
            centre = d.xpos[self.gripper_ids].mean(axis=0)
            dist = np.linalg.norm(pos - centre, axis=1).max()
            self.max_distance = max(self.max_distance, float(dist))


def test_hanging_jacket_is_stable() -> None:
    options = JacketOptions(resolution="coarse")
    sim = Sim(build_rig(options, with_arm=True))
    sim.step(5.0)
    assert sim.data.time == pytest.approx(5.0)  # no silent reset
    size = math.hypot(options.width, options.height)
    assert sim.max_attach_error < 0.01
    assert sim.max_speed_after_settle < 2.0
    assert sim.max_distance < size
    # The jacket hangs below the grippers; the shoulders stay put.
    pos = sim.data.xpos[sim.vertex_ids]
    grip = sim.data.xpos[sim.gripper_ids]
    assert pos[:, 2].min() > grip[:, 2].min() - options.height - 0.05
    np.testing.assert_allclose(grip, sim.rig.layout.shoulder_positions, atol=0.005)


def test_moving_one_gripper_keeps_the_attachment() -> None:
    options = JacketOptions(resolution="coarse")
    sim = Sim(build_rig(options, with_arm=True))
    sim.step(0.5)
    start = sim.data.xpos[sim.gripper_ids[1]].copy()
    # The left gripper moves 0.3 m at 0.2 m/s, forwards and inwards, so that the shoulders never
    # get further apart than the (inextensible) cloth between them.
    direction = np.array([math.sqrt(0.05), -0.2, 0.0]) / 0.3
    x_act, y_act, _ = sim.actuator_ids[1]
    t0 = sim.data.time

    def pull(d: mujoco.MjData) -> None:
        s = min(0.3, 0.2 * (d.time - t0))
        d.ctrl[x_act], d.ctrl[y_act] = s * direction[0], s * direction[1]

    sim.step(2.0, pull)
    moved = sim.data.xpos[sim.gripper_ids[1]] - start
    np.testing.assert_allclose(moved, 0.3 * direction, atol=0.005)
    assert sim.max_attach_error < 0.01
    assert sim.max_distance < math.hypot(options.width, options.height)
    # The servo holds the jacket's weight and is not fighting a stretched jacket.
    force = sim.data.actuator_force[sim.actuator_ids[1]]
    assert np.linalg.norm(force) < 4.0


def test_carrying_the_armhole_along_the_arm() -> None:
    options = JacketOptions(resolution="coarse")
    sim = Sim(build_rig(options, with_arm=True))
    sim.step(0.5)
    x_acts = [axes[0] for axes in sim.actuator_ids]
    t0 = sim.data.time

    def forward(d: mujoco.MjData) -> None:  # both grippers, 0.3 m at 0.2 m/s along the arm
        d.ctrl[x_acts] = min(0.3, 0.2 * (d.time - t0))

    sim.step(2.0, forward)
    assert sim.max_attach_error < 0.01
    assert sim.max_speed_after_settle < 2.0
    # The right armhole still goes round the arm (it is an ordered loop around the arm axis).
    loop = sim.data.xpos[sim.vertex_ids[sim.rig.layout.right_armhole]]
    arm_yz = sim.model.geom(sim.rig.arm).pos[1:]
    assert abs(winding_number(loop[:, 1:], arm_yz)) == 1


def test_seeded_jacket_drapes_and_stays_attached() -> None:
    options = JacketOptions(resolution="coarse")
    sim = Sim(build_rig(options, with_arm=False))
    layout = sim.rig.layout
    seed = buckling_seed(layout, 0.01)
    assert not seed[layout.right_patch].any() and not seed[layout.left_patch].any()
    set_vertex_positions(sim.model, sim.data, layout, layout.rest_positions + seed)
    mujoco.mj_forward(sim.model, sim.data)
    np.testing.assert_allclose(
        vertex_positions(sim.model, sim.data, layout), layout.rest_positions + seed, atol=1e-12
    )
    sim.step(2.0)
    pos = sim.data.xpos[sim.vertex_ids]
    assert np.ptp(pos[:, 0]) > 0.05  # it buckled out of the plane instead of hanging flat
    assert sim.max_attach_error < 0.01
    assert sim.max_speed_after_settle < 2.0


def test_elastic_jacket_hangs_briefly() -> None:
    sim = Sim(build_rig(JacketOptions(resolution="coarse", cloth_model="elastic"), with_arm=False))
    sim.step(1.0)
    assert sim.max_attach_error < 0.01


# --- option validation ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("width", 0.4),
        ("width", 0.62),  # too narrow for the armholes and front panels
        ("height", 2.0),
        ("height", 0.36),  # no cloth left below the armholes
        ("shoulder_spacing", 0.2),
        ("armhole_half_width", 0.03),
        ("armhole_half_height", float("nan")),
        ("strap_width", 0.0),
        ("mass", 0.1),
        ("mass", 1.0),
        ("edge_timeconst", 0.001),
        ("fold_stiffness", -1.0),
        ("fold_damping", 5.0),
        ("young", 0.0),
        ("poisson", 0.5),
        ("thickness", 1.0),
        ("damping", -0.1),
        ("friction", float("inf")),
        ("radius", 0.0),
        ("margin", 0.1),
        ("timestep", 0.0),
        ("solver_iterations", 2),
        ("solver_iterations", 30.5),
        ("solver_tolerance", 0.1),
    ],
)
def test_bad_option_names_the_field(field: str, value: float) -> None:
    with pytest.raises(ConfigError) as err:
        JacketOptions(**{field: value})  # type: ignore[arg-type]
    assert err.value.field == field
    assert field in str(err.value)


@pytest.mark.parametrize("field", ["resolution", "cloth_model"])
@pytest.mark.parametrize("value", ["fine", ["coarse"]])
def test_bad_enumeration_lists_valid_values(field: str, value: object) -> None:
    with pytest.raises(InvalidName) as err:
        JacketOptions(**{field: value})  # type: ignore[arg-type]
    assert err.value.field == field
    assert len(err.value.valid) == 2


def test_armholes_must_not_touch() -> None:
    with pytest.raises(ConfigError) as err:
        JacketOptions(shoulder_spacing=0.3, armhole_half_width=0.14)
    assert err.value.field == "shoulder_spacing"
    with pytest.raises(ConfigError) as err:
        JacketOptions(strap_width=0.03, grip_half_width=0.02)
    assert err.value.field == "grip_half_width"


def test_edge_timeconst_must_cover_two_steps() -> None:
    with pytest.raises(ConfigError) as err:
        JacketOptions(timestep=0.004, edge_timeconst=0.005)
    assert err.value.field == "edge_timeconst"


def test_unstable_fold_springs_are_rejected_at_build() -> None:
    options = JacketOptions(fold_damping=1.0)
    with pytest.raises(ConfigError) as err:
        build_jacket(mujoco.MjSpec(), options, origin=[0.5, 0, 1])
    assert err.value.field == "fold_damping"


def test_bad_origin_and_name() -> None:
    options = JacketOptions(resolution="coarse")
    with pytest.raises(ConfigError) as err:
        build_jacket(mujoco.MjSpec(), options, origin=[0.0, 1.0])
    assert err.value.field == "origin"
    with pytest.raises(ConfigError) as err:
        build_jacket(mujoco.MjSpec(), options, origin=[0, 0, 1], name="my jacket")
    assert err.value.field == "name"
