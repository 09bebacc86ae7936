"""Gripper motion: straight Cartesian segments tracked by mink IK over the whole robot.

One mink ``Configuration`` on a robot-only model (Baxter plus static copies of the person's
torso and head, so collision avoidance can see them) solves, every control tick, a frame task
per endpoint site with the gripper orientation held fixed, a posture task, joint-range and
velocity limits and collision avoidance (arm against arm, arms against torso and head). The
result is written to the scene's position actuators. The cloth and the person's arms are not
in the IK model: the gripper is meant to touch the arm through the jacket, and the force
pipeline, not IK, decides what that contact means.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import mink
import mujoco
import numpy as np
from mink.limits import Constraint

from dressing_sim._checks import real
from dressing_sim.errors import ProbeAborted
from dressing_sim.scene.compose import DressingScene
from dressing_sim.scene.robot import ARM_JOINTS, GRIP_DOWN, SIDES, load_baxter_spec

#: Baxter joint speed limits (rad/s): shoulder and elbow joints 2.0, wrist joints 4.0, the
#: maximum joint speeds of Rethink's SDK wiki (quoted second-hand). The URDF's velocity
#: limits are lower for the shoulder and elbow (1.5); the README's Motion paragraph says
#: what that would change.
JOINT_SPEED = {"s": 2.0, "e": 2.0, "w": 4.0}
#: Distance from a shoulder mount beyond which a target is out of reach (m); Baxter's arm is
#: 1.21 m from s0 to the gripper's endpoint at full stretch, so this keeps a margin.
MAX_REACH = 1.0


@dataclass(frozen=True, kw_only=True)
class MotionConfig:
    """How the grippers move."""

    speed: float = 0.10
    """Cartesian gripper speed along a segment (m/s); 0.01-0.5. At 0.1 m/s the joints stay
    below Baxter's limits along a path; the limits bind when IK moves an arm out of a
    collision (at the start, and near the person's shoulders)."""
    control_rate: float = 100.0
    """IK and control rate (Hz), also the force sampling rate; 20-500."""
    settle_time: float = 0.5
    """Longest time to wait at a segment's end for the gripper to arrive (s); 0-5."""
    arrive_tolerance: float = 0.01
    """Gripper distance from a target that counts as arrived (m); 0.001-0.05."""
    collision_margin: float = 0.02
    """Smallest distance IK keeps between the arms, and between an arm and the torso or
    head (m); 0-0.1."""

    def __post_init__(self) -> None:
        real("motion.speed", self.speed, 0.01, 0.5, "m/s")
        real("motion.control_rate", self.control_rate, 20.0, 500.0, "Hz")
        real("motion.settle_time", self.settle_time, 0.0, 5.0, "s")
        real("motion.arrive_tolerance", self.arrive_tolerance, 0.001, 0.05, "m")
        real("motion.collision_margin", self.collision_margin, 0.0, 0.1, "m")

    @property
    def step(self) -> float:
        """Distance the commanded point advances per control tick (m)."""
        return self.speed / self.control_rate


class StepCollisionLimit(mink.CollisionAvoidanceLimit):
    """mink's collision avoidance with its bound in the units of mink's QP.

    The QP's variable is the step ``dq = v * dt`` (``VelocityLimit`` bounds it by
    ``v_max * dt``), but ``CollisionAvoidanceLimit`` bounds a distance's decrease by
    ``gain * (d - d_min) / dt``, a velocity. At 100 Hz that let one step close 85 times the
    remaining gap: an arm ran into the margin at full speed and overshot it by up to a whole
    step. Traced in a trial: a finger went from 2.1 cm off the person's shoulders to 1.6 mm
    inside them in one 10 ms step. Times ``dt``, each step closes at most ``gain`` of the gap.
    """

    def compute_qp_inequalities(self, configuration: mink.Configuration, dt: float) -> Constraint:
        c = super().compute_qp_inequalities(configuration, dt)
        if c.h is None:
            return c
        return Constraint(G=c.G, h=c.h * dt)


class Unreachable(ProbeAborted):
    """A gripper target is not finite or is out of the robot's reach."""

    def __init__(self, message: str) -> None:
        super().__init__("unreachable", message)


class RobotIK:
    """Differential IK for both Baxter arms, stepped once per control tick."""

    def __init__(self, scene: DressingScene, config: MotionConfig) -> None:
        self.config = config
        self._scene = scene
        spec = load_baxter_spec()
        person = _add_person_obstacles(spec, scene)
        self.model = spec.compile()
        m = self.model
        names = [m.joint(i).name for i in range(m.njnt)]
        self._scene_qadr = np.array(
            [scene.model.jnt_qposadr[scene.model.joint(f"robot/{n}").id] for n in names]
        )
        self._arm_qidx = {s: np.array([names.index(f"{s}_{j}") for j in ARM_JOINTS]) for s in SIDES}
        self._actuators = {
            s: np.array([scene.model.actuator(a).id for a in scene.handles.arm_actuators[s]])
            for s in SIDES
        }
        self.configuration = mink.Configuration(m, scene.data.qpos[self._scene_qadr].copy())
        self.tasks = {
            s: mink.FrameTask(
                f"{s}_endpoint", "site", position_cost=1.0, orientation_cost=0.5, lm_damping=1e-2
            )
            for s in SIDES
        }
        self.posture = mink.PostureTask(m, cost=1e-3)
        self.posture.set_target(self.configuration.q.copy())
        speeds = {f"{s}_{j}": JOINT_SPEED[j[0]] for s in SIDES for j in ARM_JOINTS}
        arm_geoms = {s: arm_collision_geoms(m, s) for s in SIDES}
        obstacles: list[int | str] = [*person, *_body_collision_geoms(m)]
        self.collision = StepCollisionLimit(
            m,
            [
                (arm_geoms["right"], arm_geoms["left"]),
                (arm_geoms["right"] + arm_geoms["left"], obstacles),
            ],
            minimum_distance_from_collisions=config.collision_margin,
            collision_detection_distance=config.collision_margin + 0.05,
        )
        self.limits: list[mink.Limit] = [
            mink.ConfigurationLimit(m),
            mink.VelocityLimit(m, speeds),
            self.collision,
        ]
        self._mounts = {s: m.body(f"{s}_upper_shoulder").id for s in SIDES}
        self.solve_time = 0.0
        """Seconds spent in IK since construction (for the benchmark's split)."""

    def untangle(
        self, *, clearance: float | None = None, iterations: int = 300, max_step: float = 0.02
    ) -> list[np.ndarray]:
        """Joint angles with both endpoints where they are now and no arm geom within
        ``clearance`` of the other arm, the robot's body or the person (m; default: the
        collision margin plus 1 cm).

        The holding pose comes from IK without collision avoidance, and Baxter's two arms are
        identical copies, not mirror images: the left arm's holding pose can press its elbow
        and forearm into the robot's torso (about 2 cm deep, 200-500 N of contact). The
        ``CollisionAvoidanceLimit`` only stops a distance from shrinking further, so the
        penetration would persist all trial, the left gripper would lag its target and the
        cloth would be stretched between the grippers. This moves the arms out through their
        null space (damped least squares on the endpoint errors and the penetration depths,
        gradients of the distances by finite differences). It changes the IK configuration
        and the posture target, not the scene; returns the joint angles of every iteration
        (each at most ``max_step`` rad from the previous one), the last being the new pose.
        """
        m = self.model
        clearance = self.config.collision_margin + 0.01 if clearance is None else clearance
        pairs = list(self.collision.geom_id_pairs)
        dofs = np.concatenate([self._arm_qidx[s] for s in SIDES])
        data = mujoco.MjData(m)
        q = self.configuration.q.copy()
        data.qpos[:] = q
        mujoco.mj_forward(m, data)
        goal = {s: data.site_xpos[m.site(f"{s}_endpoint").id].copy() for s in SIDES}
        goal_rot = {s: data.site_xmat[m.site(f"{s}_endpoint").id].copy() for s in SIDES}
        fromto = np.zeros(6)
        reach = clearance + 0.05
        trajectory = [q.copy()]

        def distances(qq: np.ndarray, which: list[tuple[int, int]]) -> np.ndarray:
            data.qpos[:] = qq
            mujoco.mj_kinematics(m, data)
            return np.array(
                [mujoco.mj_geomDistance(m, data, a, b, reach, fromto) for a, b in which]
            )

        for _ in range(iterations):
            dist = distances(q, pairs)
            if float(dist.min()) >= self.config.collision_margin + 0.002:
                break
            close = [pairs[i] for i in np.flatnonzero(dist < clearance)]
            d0 = dist[dist < clearance]
            jd = np.zeros((len(close), len(dofs)))
            eps = 1e-4
            for k, j in enumerate(dofs):
                qq = q.copy()
                qq[j] += eps
                jd[:, k] = (distances(qq, close) - d0) / eps
            data.qpos[:] = q
            mujoco.mj_forward(m, data)
            rows, errs = [3.0 * jd], [3.0 * (clearance + 0.005 - d0)]
            for s in SIDES:
                sid = m.site(f"{s}_endpoint").id
                jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
                mujoco.mj_jacSite(m, data, jp, jr, sid)
                rot = data.site_xmat[sid].reshape(3, 3) @ goal_rot[s].reshape(3, 3).T
                quat = np.zeros(4)
                mujoco.mju_mat2Quat(quat, rot.T.reshape(9).copy())
                rerr = np.zeros(3)
                mujoco.mju_quat2Vel(rerr, quat, 1.0)
                rows += [10.0 * jp[:, dofs], 3.0 * jr[:, dofs]]
                errs += [10.0 * (goal[s] - data.site_xpos[sid]), 3.0 * rerr]
            a, e = np.vstack(rows), np.concatenate(errs)
            dq = np.linalg.solve(a.T @ a + 1e-4 * np.eye(len(dofs)), a.T @ e)
            scale = max(1.0, float(np.abs(dq).max()) / max_step)
            q[dofs] += dq / scale
            q[dofs] = np.clip(q[dofs], m.jnt_range[dofs, 0] + 1e-3, m.jnt_range[dofs, 1] - 1e-3)
            trajectory.append(q.copy())
        self.configuration.update(q.copy())
        self.posture.set_target(q.copy())
        return trajectory

    def drive_to(self, side_q: np.ndarray) -> None:
        """Write joint angles (of the IK model) to the scene's arm actuators."""
        ctrl = self._scene.data.ctrl
        for side in SIDES:
            ctrl[self._actuators[side]] = side_q[self._arm_qidx[side]]

    def endpoint(self, side: str) -> np.ndarray:
        """Where IK has put the endpoint site (the commanded pose, m)."""
        frame = self.configuration.get_transform_frame_to_world(f"{side}_endpoint", "site")
        return np.asarray(frame.translation(), dtype=float).copy()

    def check_target(self, side: str, target: np.ndarray) -> np.ndarray:
        target = np.asarray(target, dtype=float)
        if target.shape != (3,) or not np.all(np.isfinite(target)):
            raise Unreachable(f"{side} gripper target is not 3 finite coordinates: {target!r}")
        mount = self.configuration.data.xpos[self._mounts[side]]
        dist = float(np.linalg.norm(target - mount))
        if dist > MAX_REACH:
            raise Unreachable(
                f"{side} gripper target {np.round(target, 3).tolist()} is {dist:.2f} m from the "
                f"shoulder, beyond the reach of {MAX_REACH} m"
            )
        if target[2] < 0.05:
            raise Unreachable(f"{side} gripper target is at the floor (z = {target[2]:.3f} m)")
        return target

    def step(self, targets: Mapping[str, np.ndarray]) -> None:
        """One IK step towards ``targets`` (side -> world xyz), written to the actuators."""
        import time

        t0 = time.perf_counter()
        for side, target in targets.items():
            pose = mink.SE3.from_rotation_and_translation(
                mink.SO3.from_matrix(GRIP_DOWN), self.check_target(side, target)
            )
            self.tasks[side].set_target(pose)
        dt = 1.0 / self.config.control_rate
        tasks: list[mink.Task] = [self.tasks[s] for s in targets]
        tasks.append(self.posture)
        try:
            velocity = mink.solve_ik(self.configuration, tasks, dt, "daqp", limits=self.limits)
        except mink.NoSolutionFound as err:
            raise Unreachable(f"IK found no feasible joint velocity: {err}") from None
        if not np.all(np.isfinite(velocity)):
            raise Unreachable("IK returned a non-finite joint velocity")
        self.configuration.integrate_inplace(velocity, dt)
        ctrl = self._scene.data.ctrl
        for side in SIDES:
            ctrl[self._actuators[side]] = self.configuration.q[self._arm_qidx[side]]
        self.solve_time += time.perf_counter() - t0


def arm_collision_geoms(model: mujoco.MjModel, side: str) -> list[int]:
    """Collision geoms of one arm, from the upper shoulder down to the fingers."""
    root = model.body(f"{side}_upper_shoulder").id
    out = []
    for g in range(model.ngeom):
        if not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        b = int(model.geom_bodyid[g])
        while b not in (0, root):
            b = int(model.body_parentid[b])
        if b == root:
            out.append(g)
    return out


def _body_collision_geoms(model: mujoco.MjModel) -> list[int]:
    """Collision geoms of the robot's torso, head and pedestal (not on either arm)."""
    arms = set(arm_collision_geoms(model, "right")) | set(arm_collision_geoms(model, "left"))
    return [
        g
        for g in range(model.ngeom)
        if (model.geom_contype[g] or model.geom_conaffinity[g])
        and g not in arms
        and not model.geom(g).name.startswith("person_")
        and model.geom_bodyid[g] != 0
    ]


def _add_person_obstacles(spec: mujoco.MjSpec, scene: DressingScene) -> list[str]:
    """Copy the person's torso and head geoms, where they are in the scene, into ``spec``."""
    m, d = scene.model, scene.data
    parts = scene.handles.human.geom_ids(m)
    names = []
    for part in ("torso", "head"):
        for k, g in enumerate(parts[part]):
            quat = np.zeros(4)
            mujoco.mju_mat2Quat(quat, d.geom_xmat[g])
            name = f"person_{part}_{k}"
            spec.worldbody.add_geom(
                name=name,
                type=mujoco.mjtGeom(int(m.geom_type[g])),
                size=m.geom_size[g].copy(),
                pos=d.geom_xpos[g].copy(),
                quat=quat,
                # mink pairs only geoms whose contype and conaffinity match; with 0 here it
                # dropped every pair with the person. This model is never stepped, so these
                # bits create no contacts.
                contype=1,
                conaffinity=1,
                group=5,
            )
            names.append(name)
    return names
