"""The dressing scene: Baxter holding the jacket behind a seated person, and a top camera.

Composition (MjSpec): the robot is attached from ``assets/baxter/baxter.xml`` under the
prefix ``robot/``; the person is built from a :class:`HumanBody` under ``human/``; the
jacket is a flexcomp ``jacket/cloth`` whose two shoulder patches are held by ``connect``
equalities between sites on the vertex bodies and sites on the grippers. The grippers'
holding pose comes from mink IK, so the scene starts with the jacket already held.

Contact filtering (why the bits below): the cloth touches the person, the stool and the
floor; the robot touches itself and the person; the cloth passes through the robot, whose
grippers hold it by constraints rather than by friction between fingers and cloth.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np
from dm_control.mujoco import Physics, wrapper

from dressing_sim._checks import real
from dressing_sim.errors import ConfigError, InvalidName, ModelError
from dressing_sim.scene.human import HumanBody, HumanHandles, build_human
from dressing_sim.scene.jacket import (
    JacketLayout,
    JacketOptions,
    build_jacket,
    configure_physics,
)
from dressing_sim.scene.robot import SIDES, arm_joint_names, load_baxter_spec, solve_arm_pose

JACKET_RESOLUTIONS = ("default", "coarse")
CLOTH_MODELS = ("edge", "elastic")
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 2, 3
CLOTH_CONTYPE, CLOTH_CONAFFINITY = 4, 1
TOP_CAMERA = "top_depth"


@dataclass(frozen=True, kw_only=True)
class SceneOptions:
    """How the scene is built."""

    jacket: str = "default"
    """Jacket resolution: "default" (355 vertices) or "coarse" (162, for CI)."""
    cloth: str = "edge"
    """Cloth model: "edge" (edge-length constraints and fold springs, implicitfast) or
    "elastic" (MuJoCo's 2D elasticity, stretch and bend, under the discrete integrator;
    about 4x slower)."""
    timestep: float = 0.002
    """Physics timestep (s); the jacket and the robot gains were validated at 2 ms."""
    hold_above_shoulder: float = 0.12
    """Height of the grippers (the jacket's shoulder points) above the person's shoulders (m)."""
    hold_behind_back: float = 0.30
    """Distance of the held jacket's plane behind the person's back (m)."""
    camera_height: float = 2.3
    """Height of the top-view depth camera above the floor (m)."""
    camera_fovy: float = 60.0
    """Vertical field of view of the top camera (degrees)."""

    def __post_init__(self) -> None:
        if self.jacket not in JACKET_RESOLUTIONS:
            raise InvalidName("jacket", self.jacket, JACKET_RESOLUTIONS)
        if self.cloth not in CLOTH_MODELS:
            raise InvalidName("cloth", self.cloth, CLOTH_MODELS)
        # The jacket's own bounds: its range, and for the edge cloth a constraint time
        # constant of at least two timesteps.
        jacket = JacketOptions(cloth_model=self.cloth)
        hi = 0.5 * jacket.edge_timeconst if self.cloth == "edge" else 4e-3
        real("timestep", self.timestep, 2.5e-4, hi, "s")
        real("hold_above_shoulder", self.hold_above_shoulder, -0.3, 0.5, "m")
        real("hold_behind_back", self.hold_behind_back, 0.05, 0.8, "m")
        real("camera_height", self.camera_height, 1.5, 4.0, "m")
        real("camera_fovy", self.camera_fovy, 20.0, 120.0, "deg")

    def jacket_options(self) -> JacketOptions:
        return JacketOptions(resolution=self.jacket, timestep=self.timestep, cloth_model=self.cloth)


@dataclass(frozen=True)
class SceneHandles:
    """Full (prefixed) names of what later code reads and drives."""

    endpoint_site: dict[str, str]
    ft_site: dict[str, str]
    wrist_force: dict[str, str]
    wrist_torque: dict[str, str]
    gripper_body: dict[str, str]
    arm_joints: dict[str, list[str]]
    arm_actuators: dict[str, list[str]]
    gripper_actuator: dict[str, str]
    top_camera: str
    human: HumanHandles
    jacket: JacketLayout
    grip_equalities: dict[str, list[str]] = field(default_factory=dict)


@dataclass(eq=False)
class DressingScene:
    """A compiled scene and its dm_control Physics; it starts from the ``hold`` keyframe."""

    physics: Physics
    handles: SceneHandles
    body: HumanBody
    options: SceneOptions

    @property
    def model(self) -> mujoco.MjModel:
        return self.physics.model.ptr

    @property
    def data(self) -> mujoco.MjData:
        return self.physics.data.ptr

    def reset(self) -> None:
        """Back to the holding pose, everything at rest."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("hold").id)
        mujoco.mj_forward(self.model, self.data)

    def run_for(self, seconds: float) -> None:
        """Advance the physics by ``seconds`` of simulated time."""
        real("seconds", seconds, 0.0, math.inf, "s")
        for _ in range(round(seconds / self.model.opt.timestep)):
            mujoco.mj_step(self.model, self.data)

    def wrist_force_world(self, side: str) -> np.ndarray:
        """The wrist force sensor reading rotated into the world frame (N)."""
        reading = self.physics.named.data.sensordata[self.handles.wrist_force[_side(side)]]
        xmat = self.physics.named.data.site_xmat[self.handles.ft_site[side]].reshape(3, 3)
        return xmat @ reading

    def below_sensor_mass(self, side: str) -> float:
        """Mass of the robot bodies below a wrist sensor (hand and gripper), kg."""
        hand = self.model.body(f"robot/{_side(side)}_hand").id
        return float(self.model.body_subtreemass[hand])


def shoulder_positions(body: HumanBody) -> dict[str, np.ndarray]:
    """World positions of the person's shoulder joints (m), from the profile."""
    c, s = math.cos(body.yaw), math.sin(body.yaw)
    left = np.array([-s, c, 0.0])
    centre = np.array([body.x, body.y, body.shoulder_height])
    half = 0.5 * body.shoulder_width
    return {"right": centre - half * left, "left": centre + half * left}


def _jacket_origin(body: HumanBody, options: SceneOptions, jopts: JacketOptions) -> np.ndarray:
    if abs(body.yaw) > 1e-9:
        # The jacket sheet is generated in the world y-z plane (identity flexcomp pose).
        raise ConfigError("yaw", "the dressing scene needs a person facing +x (yaw 0)")
    back = body.back_x
    z_hold = body.shoulder_height + options.hold_above_shoulder
    # build_jacket centres the pattern's bounding box at the origin.
    return np.array([back - options.hold_behind_back, body.y, z_hold - 0.5 * jopts.height])


def _filter_contacts(spec: mujoco.MjSpec, cloth: str) -> None:
    for geom in spec.geoms:
        body = geom.parent
        if body.name.startswith("robot/") and (geom.contype or geom.conaffinity):
            geom.contype, geom.conaffinity = ROBOT_CONTYPE, ROBOT_CONAFFINITY
    flex = next((f for f in spec.flexes if f.name == cloth), None)
    if flex is None:
        raise ModelError(f"jacket flex {cloth!r} not found")
    flex.contype, flex.conaffinity = CLOTH_CONTYPE, CLOTH_CONAFFINITY


def build_scene(
    body: HumanBody | None = None, options: SceneOptions | None = None
) -> DressingScene:
    """Compose and compile the scene for ``body`` (default: the 50th-percentile person)."""
    body = body or HumanBody.default()
    options = options or SceneOptions()
    jopts = options.jacket_options()

    spec = mujoco.MjSpec()
    spec.modelname = "dressing_scene"
    spec.compiler.degree = False
    configure_physics(spec, jopts)
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    spec.worldbody.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3, 3, 0.05], rgba=[0.8, 0.8, 0.8, 1]
    )
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.worldbody.add_light(pos=[0.5, 0, 3.0], dir=[0, 0, -1], diffuse=[0.7, 0.7, 0.7])
    spec.worldbody.add_light(pos=[2.5, -1.5, 2.5], dir=[-1, 0.6, -0.8], diffuse=[0.4, 0.4, 0.4])

    robot = load_baxter_spec()
    robot.option.integrator = spec.option.integrator  # avoid an attach conflict warning
    robot.option.timestep = spec.option.timestep
    spec.attach(robot, prefix="robot/", frame=spec.worldbody.add_frame())
    human = build_human(spec, body, name="human")

    origin = _jacket_origin(body, options, jopts)
    cloth = "jacket/cloth"
    layout = build_jacket(spec, jopts, origin=origin, name=cloth)
    _filter_contacts(spec, cloth)

    shoulders = layout.shoulder_positions
    targets = {"right": shoulders[0], "left": shoulders[1]}
    robot_model = load_baxter_spec().compile()
    pose = solve_arm_pose(targets, model=robot_model)
    if pose.position_error > 1e-3 or pose.orientation_error > 1e-2:
        # The grip sites are placed from this pose: a tilted gripper would hold the patch askew.
        raise ModelError(
            "the robot cannot reach the jacket's holding points "
            f"(error {pose.position_error:.3f} m, {pose.orientation_error:.3f} rad)"
        )

    # Robot-only FK at the holding pose gives each patch vertex's offset in its gripper frame.
    robot_data = mujoco.MjData(robot_model)
    robot_data.qpos[:] = pose.qpos
    mujoco.mj_forward(robot_model, robot_data)
    grips: dict[str, list[str]] = {}
    tc = 2.0 * jopts.timestep
    for side, patch in (("right", layout.right_patch), ("left", layout.left_patch)):
        gid = robot_model.body(f"{side}_gripper").id
        g_pos, g_mat = robot_data.xpos[gid], robot_data.xmat[gid].reshape(3, 3)
        gripper = spec.body(f"robot/{side}_gripper")
        grips[side] = []
        for v in patch:
            v = int(v)
            offset = g_mat.T @ (layout.rest_positions[v] - g_pos)
            gsite = gripper.add_site(name=f"robot/{side}_grip_{v}", pos=offset, group=5)
            vsite = spec.body(layout.body_name(v)).add_site(name=f"{cloth}_grip_{v}", group=5)
            eq = spec.add_equality(
                name=f"jacket/grip_{side}_{v}",
                type=mujoco.mjtEq.mjEQ_CONNECT,
                objtype=mujoco.mjtObj.mjOBJ_SITE,
                name1=vsite.name,
                name2=gsite.name,
                solref=[tc, 1.0],
            )
            grips[side].append(eq.name)

    cam_pos = [body.x, body.y, options.camera_height]
    spec.worldbody.add_camera(name=TOP_CAMERA, pos=cam_pos, fovy=options.camera_fovy)

    try:
        model = spec.compile()
    except ValueError as err:
        raise ModelError(f"the dressing scene does not compile: {err}") from None

    # The holding state: robot joints from IK, person at rest. The fingers start at home's
    # open width and their ctrl 0 closes them, before the first tare.
    data = mujoco.MjData(model)
    robot_joint_names = [robot_model.joint(i).name for i in range(robot_model.njnt)]
    for name, q in zip(robot_joint_names, pose.qpos, strict=True):
        data.qpos[model.jnt_qposadr[model.joint(f"robot/{name}").id]] = q
    handles = _handles(model, human, layout, grips)
    ctrl = np.zeros(model.nu)
    for side in SIDES:
        for joint, act in zip(handles.arm_joints[side], handles.arm_actuators[side], strict=True):
            ctrl[model.actuator(act).id] = data.qpos[model.jnt_qposadr[model.joint(joint).id]]
    spec.add_key(name="hold", qpos=data.qpos.copy(), ctrl=ctrl)
    model = spec.compile()

    physics = Physics.from_model(wrapper.MjModel(model))
    scene = DressingScene(physics, handles, body, options)
    scene.reset()
    return scene


def _handles(
    model: mujoco.MjModel, human: HumanHandles, layout: JacketLayout, grips: dict[str, list[str]]
) -> SceneHandles:
    r = "robot/"
    handles = SceneHandles(
        endpoint_site={s: f"{r}{s}_endpoint" for s in SIDES},
        ft_site={s: f"{r}{s}_ft" for s in SIDES},
        wrist_force={s: f"{r}{s}_wrist_force" for s in SIDES},
        wrist_torque={s: f"{r}{s}_wrist_torque" for s in SIDES},
        gripper_body={s: f"{r}{s}_gripper" for s in SIDES},
        arm_joints={s: arm_joint_names(s, r) for s in SIDES},
        arm_actuators={s: arm_joint_names(s, r) for s in SIDES},
        gripper_actuator={s: f"{r}{s}_gripper" for s in SIDES},
        top_camera=TOP_CAMERA,
        human=human,
        jacket=layout,
        grip_equalities=grips,
    )
    # Fail here, not later, if an asset renamed something.
    for side in SIDES:
        lookups: list[tuple[Callable[[str], object], str]] = [
            (model.site, handles.endpoint_site[side]),
            (model.site, handles.ft_site[side]),
            (model.sensor, handles.wrist_force[side]),
            (model.sensor, handles.wrist_torque[side]),
            (model.body, handles.gripper_body[side]),
            (model.actuator, handles.gripper_actuator[side]),
        ]
        lookups += [(model.actuator, name) for name in handles.arm_actuators[side]]
        lookups += [(model.joint, name) for name in handles.arm_joints[side]]
        for find, name in lookups:
            try:
                find(name)
            except KeyError:
                raise ModelError(f"the scene has no {name!r} (a renamed asset?)") from None
    return handles


def _side(side: str) -> str:
    if side not in SIDES:
        raise InvalidName("side", side, SIDES)
    return side
