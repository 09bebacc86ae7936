"""The rerun implementation of :class:`~dressing_sim.record.sink.Sink` (rerun-sdk 0.41).

Imported lazily by :func:`~dressing_sim.record.sink.open_sink`. It logs to its own
``rr.RecordingStream`` (never the global one), so several recordings can coexist in one
process and nothing leaks into user code that also uses rerun. Entity paths and
timelines: ``docs/rerun.md``.
"""

from __future__ import annotations

import re
import socket
import uuid
from collections.abc import Sequence
from urllib.parse import urlsplit

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from dressing_sim.record.sink import PATH_KINDS, RecordingError, RerunTarget

# A detection arrow is drawn ARROW_SCALE metres long per newton of force.
ARROW_SCALE = 0.01
# A plane of size 0 is infinite in MuJoCo; draw it this many metres on each side.
INFINITE_PLANE_HALF = 5.0
# How long connect waits for a TCP answer before giving up (the SDK itself would retry
# silently for seconds and only fail at the first flush).
CONNECT_TIMEOUT = 2.0
# The port the SDK connects to when the URL names none, whatever the scheme (connect_grpc's
# default URL is rerun+http://127.0.0.1:9876/proxy; rerun+http://host/proxy goes to 9876 too).
DEFAULT_PORT = 9876
# In a recording of several trials each trial's run_time starts this long after the end of
# the one before (s), so the trials follow one another on one time axis.
TRIAL_GAP = 1.0
# The arms the default layout has perception views for (scene.robot.SIDES; not imported:
# that module pulls in the IK).
LAYOUT_SIDES = ("right", "left")
# close() waits at most this long for a viewer to take the remaining data.
FLUSH_TIMEOUT = 10.0
# Body poses are buffered and sent as columns, this many frames at a time: one rr.log per
# body per frame cost about 70 us each (7 ms a frame for 100 bodies). Quaternions, not
# mat3x3: the SDK converts matrices one by one in Python.
STATE_BATCH = 50
_SEQUENCE_TIMELINES = ("trial", "iteration", "pair")

_PATH_COLORS = {
    "initial": (150, 150, 150),
    "current": (30, 120, 255),
    "truth": (40, 200, 60),
    "executed": (255, 140, 0),
}
_FORCE_SERIES = {
    "x": (230, 60, 60),
    "y": (60, 200, 60),
    "z": (60, 110, 230),
    "norm": (30, 30, 30),
    "windowed": (200, 0, 200),
    "threshold": (255, 0, 0),
}
_BAD_PATH_CHARS = re.compile(r"[^A-Za-z0-9_.\-]")


def entity_part(name: str) -> str:
    """One entity path segment: characters rerun would need escaped become ``_``."""
    return _BAD_PATH_CHARS.sub("_", name) or "_"


def body_entity(name: str, body_id: int) -> str:
    """``world/<body name>`` with ``/`` kept as hierarchy (unnamed bodies: ``body_<id>``)."""
    parts = [entity_part(p) for p in name.split("/") if p] or [f"body_{body_id}"]
    return "/".join(["world", *parts])


def blueprint() -> rrb.Blueprint:
    """The layout a recording opens with: scene + signals, perception, synthetic, log.

    It opens on ``run_time``: the simulated time, continued across the trials of a run.
    """
    signals = rrb.Vertical(
        rrb.TimeSeriesView(origin="signals/force", name="wrist force (N)"),
        rrb.TimeSeriesView(origin="signals/person_force", name="person force (N)"),
        rrb.TimeSeriesView(origin="signals/energy", name="energy per iteration"),
    )
    # Looking at the person's right side from the front-right, where the robot works.
    eye = rrb.EyeControls3D(
        position=[1.9, -1.7, 1.7], look_target=[0.55, -0.1, 0.85], eye_up=[0, 0, 1]
    )
    dressing = rrb.Horizontal(
        rrb.Spatial3DView(origin="world", name="scene", eye_controls=eye),
        signals,
        column_shares=[3, 2],
    )
    # One row per arm: each arm is perceived at its own start pose, with its own GMM.
    perception = rrb.Vertical(
        *(
            rrb.Horizontal(
                rrb.Spatial2DView(origin=f"perception/{side}/depth", name=f"{side} depth"),
                rrb.Spatial2DView(origin=f"perception/{side}/labels", name=f"{side} labels"),
                rrb.Spatial3DView(
                    origin="world",
                    contents=f"$origin/perception/{side}/**",
                    name=f"{side} joints and GMM",
                ),
            )
            for side in LAYOUT_SIDES
        ),
        name="perception",
    )
    synthetic = rrb.Horizontal(
        rrb.Spatial2DView(origin="synthetic", name="synthetic paths"),
        # A query takes `**` only as a trailing `/**`; a time-series view draws only the
        # Scalars of the subtree, which are the energies.
        rrb.TimeSeriesView(origin="synthetic", contents="$origin/**", name="synthetic energy"),
        name="synthetic",
    )
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Tabs(rrb.Vertical(dressing, name="dressing"), perception, synthetic),
            rrb.TextLogView(origin="log", name="log"),
            row_shares=[5, 1],
        ),
        rrb.TimePanel(timeline="run_time"),
        collapse_panels=True,
    )


def _check_listening(url: str) -> None:
    parts = urlsplit(url)
    host = parts.hostname or "127.0.0.1"
    try:
        port = parts.port or DEFAULT_PORT
        with socket.create_connection((host, port), timeout=CONNECT_TIMEOUT):
            pass
    except (OSError, ValueError) as err:
        raise RecordingError(
            f"rerun: no viewer answers at {url} ({err}); start one with `rerun` "
            "(it listens on rerun+http://127.0.0.1:9876/proxy) or use --rerun save FILE.rrd"
        ) from None


def _first_line(err: BaseException, fallback: str) -> str:
    text = str(err).strip()
    return text.splitlines()[0] if text else fallback


def _rgba(model: mujoco.MjModel, geom: int) -> np.ndarray:
    mat = model.geom_matid[geom]
    rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[geom]
    return np.clip(np.asarray(rgba) * 255.0, 0, 255).astype(np.uint8)


def _quat_xyzw(wxyz: np.ndarray) -> rr.Quaternion:
    return rr.Quaternion(xyzw=[wxyz[1], wxyz[2], wxyz[3], wxyz[0]])


def _as3d(points: np.ndarray) -> np.ndarray:
    """(n,3) as is; (n,2) lifted to z = 0 so 2D paths share the 3D world view."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise ValueError(f"expected an (n, 2) or (n, 3) array of points, got shape {pts.shape}")
    if pts.shape[1] == 2:
        pts = np.column_stack([pts, np.zeros(len(pts))])
    return pts


def _geom_archetype(model: mujoco.MjModel, geom: int) -> rr.AsComponents | None:
    """The geom's shape in its own frame (the geom pose is logged as a Transform3D)."""
    kind = model.geom_type[geom]
    size = model.geom_size[geom]
    color = _rgba(model, geom)
    g = mujoco.mjtGeom
    if kind == g.mjGEOM_CAPSULE:
        # rerun capsules start at the origin and run along +z; MuJoCo's are centred.
        return rr.Capsules3D(
            lengths=[2 * size[1]],
            radii=[size[0]],
            translations=[[0.0, 0.0, -size[1]]],
            colors=[color],
            fill_mode="solid",
        )
    if kind == g.mjGEOM_CYLINDER:
        return rr.Cylinders3D(
            lengths=[2 * size[1]], radii=[size[0]], colors=[color], fill_mode="solid"
        )
    if kind == g.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], colors=[color], fill_mode="solid")
    if kind == g.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[color], fill_mode="solid")
    if kind == g.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size], colors=[color], fill_mode="solid")
    if kind == g.mjGEOM_PLANE:
        half = [s if s > 0 else INFINITE_PLANE_HALF for s in size[:2]]
        return rr.Boxes3D(half_sizes=[[half[0], half[1], 1e-4]], colors=[color], fill_mode="solid")
    if kind == g.mjGEOM_MESH:
        mesh = model.geom_dataid[geom]
        v0, nv = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        f0, nf = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
        return rr.Mesh3D(
            vertex_positions=model.mesh_vert[v0 : v0 + nv],
            triangle_indices=model.mesh_face[f0 : f0 + nf],
            albedo_factor=color,
        )
    return None  # heightfields and SDFs are not drawn


class RerunSink:
    """A :class:`~dressing_sim.record.sink.Sink` writing to one ``rr.RecordingStream``."""

    def __init__(
        self,
        target: RerunTarget,
        *,
        app_id: str = "dressing_sim",
        recording_name: str | None = None,
    ) -> None:
        self._rec = rr.RecordingStream(app_id, recording_id=uuid.uuid4())
        self._side: str | None = None
        self._method: str | None = None
        self._bodies: dict[int, str] = {}  # body id -> entity, for bodies that move
        self._fixed: dict[int, str] = {}  # welded to the world: one pose per log_model
        self._fixed_static = True  # ... static like the geometry (see log_model)
        self._styled: set[str] = set()
        self._closed = False
        self._times: dict[str, float] = {}  # the sticky timelines, mirrored for send_columns
        self._frames: list[tuple[dict[str, float], np.ndarray, np.ndarray]] = []
        self._run_offset = 0.0  # run_time at which the current trial's sim_time 0 lies
        self._run_end = 0.0  # the largest run_time logged so far
        # Detections at one time point, sent as one batch: separate logs with the same
        # timeline values would leave only the last visible (latest-at).
        self._detections: list[tuple[np.ndarray, np.ndarray, float]] = []
        self._detections_entity = ""
        # Detections entity -> the iteration whose batch it shows. A context entering another
        # iteration, or a new trial, clears it: else latest-at keeps showing an earlier
        # iteration's detections through iterations that met none.
        self._shown: dict[str, float | None] = {}
        bp = blueprint()
        if target.mode == "spawn":
            try:
                self._rec.spawn(default_blueprint=bp)
            except RuntimeError as err:
                why = _first_line(err, "spawn failed")
                raise RecordingError(
                    f"rerun: cannot spawn the viewer ({why}); the `rerun` command comes with "
                    "`pip install rerun-sdk==0.41.*`: activate that environment so `rerun` is on "
                    "PATH, or use --rerun save FILE.rrd and open it later with `rerun FILE.rrd`"
                ) from None
        elif target.mode == "save":
            assert target.location is not None
            try:
                self._rec.save(target.location, default_blueprint=bp)
            except RuntimeError as err:
                raise RecordingError(
                    f"rerun: cannot save to {target.location!r} ({_first_line(err, 'save failed')})"
                ) from None
        elif target.mode == "connect":
            assert target.location is not None
            _check_listening(target.location)
            try:
                self._rec.connect_grpc(target.location, default_blueprint=bp)
            except RuntimeError as err:
                raise RecordingError(f"rerun: cannot connect to {target.location}: {err}") from None
        else:
            raise RecordingError(f"rerun: mode {target.mode!r} does not open a recording")
        if recording_name:
            self._rec.send_recording_name(recording_name)

    # --- timelines and context -------------------------------------------------------

    def set_time(
        self,
        *,
        trial: int | None = None,
        iteration: int | None = None,
        sim_time: float | None = None,
        pair: int | None = None,
    ) -> None:
        """Set the given timelines; ``run_time`` follows ``sim_time`` and ``trial``.

        ``run_time`` is ``sim_time`` plus the current trial's offset: a trial value other than
        the current one starts a new trial, whose offset is TRIAL_GAP after the largest
        run_time so far (its run_time is that offset until its sim_time is given).
        """
        new: dict[str, float] = {}
        for name, given in (("trial", trial), ("iteration", iteration), ("pair", pair)):
            if given is not None:
                new[name] = int(given)
        if sim_time is not None:
            new["sim_time"] = float(sim_time)
        if "trial" in new and "trial" in self._times and new["trial"] != self._times["trial"]:
            self._run_offset = self._run_end + TRIAL_GAP
            new["run_time"] = self._run_offset + new.get("sim_time", 0.0)
        elif "sim_time" in new:
            new["run_time"] = self._run_offset + new["sim_time"]
        if all(self._times.get(name) == value for name, value in new.items()):
            return
        self._flush_detections()  # they belong to the time point being left
        new_trial = "trial" in new and new["trial"] != self._times.get("trial")
        for name, value in new.items():
            if name in _SEQUENCE_TIMELINES:
                self._rec.set_time(name, sequence=int(value))
            else:
                self._rec.set_time(name, duration=float(value))
            self._times[name] = value
        self._run_end = max(self._run_end, self._times.get("run_time", 0.0))
        if "iteration" in new or new_trial:  # not on every tick's sim_time
            self._clear_stale_detections(every=new_trial)

    def _clear_stale_detections(self, *, every: bool = False) -> None:
        """Clear the current context's detections if they are another iteration's (``every``:
        all contexts' detections, at a new trial). Logged at the new time point, before any
        batch of its own, which then wins latest-at."""
        iteration = self._times.get("iteration")
        current = self._scoped("world/detections")
        for entity, shown in list(self._shown.items()):
            if every or (entity == current and shown != iteration):
                self._rec.log(entity, rr.Clear(recursive=False))
                del self._shown[entity]

    def set_context(self, *, side: str | None = None, method: str | None = None) -> None:
        """Set both segments; ``None`` removes a segment from the paths."""
        self._flush_detections()
        self._side = entity_part(side) if side else None
        self._method = entity_part(method) if method else None
        self._clear_stale_detections()

    def _untimed(self) -> bool:
        """No timeline set yet: what is logged now is static (a recording of one scene)."""
        return not self._times

    def _scoped(self, base: str, *leaf: str) -> str:
        return "/".join([base, *(p for p in (self._method, self._side) if p), *leaf])

    def _style(self, entity: str, name: str, color: tuple[int, int, int]) -> None:
        # Series style is static and only needs sending once per entity.
        if entity not in self._styled:
            self._styled.add(entity)
            self._rec.log(entity, rr.SeriesLines(names=[name], colors=[color]), static=True)

    # --- the scene -------------------------------------------------------------------

    def log_model(
        self, model: mujoco.MjModel, *, skip_prefixes: Sequence[str] = ("jacket/",)
    ) -> None:
        """The geometry: static before any timeline is set, else on the current timelines
        (so each trial of a run keeps its own scene: users differ in body shape)."""
        self._rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        static = self._untimed()
        names = [model.body(b).name for b in range(model.nbody)]
        entities = {b: body_entity(names[b], b) for b in range(1, model.nbody)}
        entities[0] = "world/static"
        # A body whose path is another body's ancestor would pass its transform on: move
        # its own geometry one level down.
        paths = set(entities.values())
        for b, path in entities.items():
            if any(other.startswith(path + "/") for other in paths):
                entities[b] = path + "/self"
        self._flush_state()
        self._bodies, self._fixed = {}, {}
        self._fixed_static = static
        for b in range(model.nbody):
            if any(names[b].startswith(p) for p in skip_prefixes):
                continue
            start, count = model.body_geomadr[b], model.body_geomnum[b]
            logged = 0
            for geom in range(start, start + count):
                shape = _geom_archetype(model, geom)
                if shape is None or model.geom_rgba[geom][3] == 0:
                    continue
                gname = model.geom(geom).name.rsplit("/", 1)[-1] or f"geom_{geom}"
                entity = f"{entities[b]}/geoms/{entity_part(gname)}"
                pose = rr.Transform3D(
                    translation=model.geom_pos[geom], quaternion=_quat_xyzw(model.geom_quat[geom])
                )
                self._rec.log(entity, pose, shape, static=static)
                logged += 1
            if logged and b > 0:
                fixed = model.body_weldid[b] == 0 and model.body_mocapid[b] < 0
                (self._fixed if fixed else self._bodies)[b] = entities[b]

    def log_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Buffer this frame's body poses; they are sent every STATE_BATCH frames and on close."""
        if self._fixed:
            # Once per log_model, static if its geometry is (see log_model).
            for b, entity in self._fixed.items():
                pose = rr.Transform3D(translation=data.xpos[b], mat3x3=data.xmat[b].reshape(3, 3))
                self._rec.log(entity, pose, static=self._fixed_static)
            self._fixed = {}
        if not self._bodies:
            return
        if not self._times:  # no timeline yet: columns would make the poses static
            for b, entity in self._bodies.items():
                pose = rr.Transform3D(translation=data.xpos[b], mat3x3=data.xmat[b].reshape(3, 3))
                self._rec.log(entity, pose)
            return
        if self._frames and self._frames[-1][0].keys() != self._times.keys():
            self._flush_state()  # a column batch needs the same timelines on every row
        ids = list(self._bodies)
        # xquat is w-first; rerun wants x, y, z, w.
        xyzw = data.xquat[ids][:, [1, 2, 3, 0]]
        self._frames.append((dict(self._times), data.xpos[ids].copy(), xyzw))
        if len(self._frames) >= STATE_BATCH:
            self._flush_state()

    def _flush_state(self) -> None:
        if not self._frames:
            return
        frames, self._frames = self._frames, []
        indexes = []
        for name in frames[0][0]:
            values = [times[name] for times, _, _ in frames]
            if name in _SEQUENCE_TIMELINES:
                indexes.append(rr.TimeColumn(name, sequence=[int(v) for v in values]))
            else:
                indexes.append(rr.TimeColumn(name, duration=values))
        xpos = np.stack([f[1] for f in frames])  # (frames, bodies, 3)
        xquat = np.stack([f[2] for f in frames])  # (frames, bodies, 4), x y z w
        for column, entity in enumerate(self._bodies.values()):
            self._rec.send_columns(
                entity,
                indexes=indexes,
                columns=rr.Transform3D.columns(
                    translation=xpos[:, column], quaternion=xquat[:, column]
                ),
            )

    def log_cloth(self, vertices: np.ndarray, triangles: np.ndarray) -> None:
        self._rec.log(
            "world/jacket",
            rr.Mesh3D(
                vertex_positions=np.asarray(vertices, dtype=np.float32),
                triangle_indices=np.asarray(triangles, dtype=np.uint32),
                albedo_factor=(90, 60, 160, 255),
            ),
        )

    def log_path(self, kind: str, points: np.ndarray) -> None:
        if kind not in PATH_KINDS:
            raise ValueError(f"unknown path kind {kind!r}; valid: {', '.join(PATH_KINDS)}")
        pts = _as3d(points)
        color = _PATH_COLORS[kind]
        entity = self._scoped("world/paths", kind)
        parts: list[rr.AsComponents] = [rr.LineStrips3D([pts], colors=[color], radii=[0.003])]
        if kind == "current":
            parts.append(rr.Points3D(pts, colors=[color], radii=[0.008]))
        # The ground truth is static only in a recording without timelines: a run's trials
        # (and a trial's arms) each keep their own.
        self._rec.log(entity, *parts, static=kind == "truth" and self._untimed())

    def log_detection(self, point: np.ndarray, force: np.ndarray, magnitude: float) -> None:
        """Buffered: the detections of one time point go out as one batch when a timeline or
        the context changes, or on close."""
        entity = self._scoped("world/detections")
        if entity != self._detections_entity:
            self._flush_detections()
            self._detections_entity = entity
        origin = np.asarray(point, dtype=float).reshape(3)
        vector = np.asarray(force, dtype=float).reshape(3) * ARROW_SCALE
        self._detections.append((origin, vector, float(magnitude)))

    def _flush_detections(self) -> None:
        if not self._detections:
            return
        batch, self._detections = self._detections, []
        origins = np.array([o for o, _, _ in batch])
        red = [(255, 0, 0)]
        self._rec.log(
            self._detections_entity,
            rr.Points3D(origins, colors=red, radii=[0.012]),
            rr.Arrows3D(
                origins=origins,
                vectors=np.array([v for _, v, _ in batch]),
                colors=red,
                labels=[f"{m:.1f} N" for _, _, m in batch],
            ),
        )
        self._shown[self._detections_entity] = self._times.get("iteration")

    # --- signals ---------------------------------------------------------------------

    def log_force(self, raw: np.ndarray, windowed: float, threshold: float) -> None:
        f = np.asarray(raw, dtype=float).reshape(3)
        values = {
            "x": f[0],
            "y": f[1],
            "z": f[2],
            "norm": float(np.linalg.norm(f)),
            "windowed": windowed,
            "threshold": threshold,
        }
        for name, value in values.items():
            entity = self._scoped("signals/force", name)
            self._style(entity, name, _FORCE_SERIES[name])
            self._rec.log(entity, rr.Scalars([float(value)]))

    def log_person_force(self, value: float, sustained: float | None = None) -> None:
        entity = self._scoped("signals/person_force")
        self._style(entity, "person force", (200, 80, 0))
        self._rec.log(entity, rr.Scalars([float(value)]))
        if sustained is not None:
            # The mean over the force window: what the safety tiers are stated for.
            entity = self._scoped("signals/person_force", "sustained")
            self._style(entity, "person force, window mean", (120, 40, 0))
            self._rec.log(entity, rr.Scalars([float(sustained)]))

    def log_energy(self, iteration: int, energy: float) -> None:
        self.set_time(iteration=iteration)
        entity = self._scoped("signals/energy")
        self._style(entity, self._side or "energy", (30, 120, 255))
        self._rec.log(entity, rr.Scalars([float(energy)]))

    # --- perception ------------------------------------------------------------------

    def log_perception(
        self,
        *,
        depth: np.ndarray,
        labels: np.ndarray,
        n_labels: int,
        detected: dict[str, np.ndarray],
        truth: dict[str, np.ndarray],
        gmm_means: np.ndarray,
        gmm_covariances: np.ndarray,
        start: np.ndarray,
        label_names: Sequence[str] | None = None,
    ) -> None:
        """One arm's perception under ``perception/(ctx)`` and ``world/perception/(ctx)``."""
        # The class names sit on the common parent, so every arm's label image finds them.
        if "perception" not in self._styled:
            self._styled.add("perception")
            names = list(label_names or [])
            infos = [
                rr.AnnotationInfo(id=i, label=names[i] if i < len(names) else f"part_{i}")
                for i in range(int(n_labels))
            ]
            self._rec.log("perception", rr.AnnotationContext(infos), static=True)
        self._rec.log(
            self._scoped("perception", "depth"),
            rr.DepthImage(np.asarray(depth, np.float32), meter=1.0),
        )
        self._rec.log(
            self._scoped("perception", "labels"),
            rr.SegmentationImage(np.asarray(labels).astype(np.uint16)),
        )
        for entity, joints, color in (
            (self._scoped("world/perception", "joints_detected"), detected, (255, 60, 60)),
            (self._scoped("world/perception", "joints_true"), truth, (60, 200, 60)),
        ):
            if joints:
                self._rec.log(
                    entity,
                    rr.Points3D(
                        np.array([np.asarray(p, float).reshape(3) for p in joints.values()]),
                        labels=list(joints),
                        colors=[color],
                        radii=[0.015],
                    ),
                )
        self._log_gmm(np.asarray(gmm_means, float), np.asarray(gmm_covariances, float))
        self._rec.log(
            self._scoped("world/perception", "start"),
            rr.Points3D([np.asarray(start, float).reshape(3)], colors=[(0, 0, 0)], radii=[0.02]),
        )

    def _log_gmm(self, means: np.ndarray, covariances: np.ndarray) -> None:
        """One 2-sigma ellipsoid per component: axes along the covariance eigenvectors."""
        if covariances.ndim == 2:  # diagonal covariances
            covariances = np.array([np.diag(c) for c in covariances])
        half_sizes, quats = [], []
        for cov in covariances:
            values, vectors = np.linalg.eigh(cov)
            if np.linalg.det(vectors) < 0:
                vectors[:, 0] = -vectors[:, 0]  # a proper rotation has det +1
            quat = np.zeros(4)
            mujoco.mju_mat2Quat(quat, vectors.reshape(9))
            half_sizes.append(2.0 * np.sqrt(np.clip(values, 0.0, None)))
            quats.append(_quat_xyzw(quat))
        self._rec.log(
            self._scoped("world/perception", "gmm"),
            rr.Ellipsoids3D(
                centers=means.reshape(-1, 3),
                half_sizes=half_sizes,
                quaternions=quats,
                colors=[(255, 200, 0, 120)],
            ),
        )

    # --- synthetic benchmark ---------------------------------------------------------

    @staticmethod
    def _synthetic(method: str, pair: int, leaf: str) -> str:
        return f"synthetic/{entity_part(method)}/pair_{int(pair)}/{leaf}"

    def _strip(
        self,
        entity: str,
        path: np.ndarray,
        color: tuple[int, int, int],
        points: bool,
        static: bool = False,
    ) -> None:
        pts = np.asarray(path, dtype=float)
        parts: list[rr.AsComponents]
        if pts.ndim == 2 and pts.shape[1] == 2:
            parts = [rr.LineStrips2D([pts], colors=[color], radii=[0.005])]
            if points:
                parts.append(rr.Points2D(pts, colors=[color], radii=[0.012]))
        else:
            pts = _as3d(pts)
            parts = [rr.LineStrips3D([pts], colors=[color], radii=[0.005])]
            if points:
                parts.append(rr.Points3D(pts, colors=[color], radii=[0.012]))
        self._rec.log(entity, *parts, static=static)

    def log_synthetic_optimal(self, *, method: str, pair: int, optimal: np.ndarray) -> None:
        self._strip(self._synthetic(method, pair, "optimal"), optimal, (40, 200, 60), False, True)

    def log_synthetic_iteration(
        self, *, method: str, pair: int, path: np.ndarray, energy: float | None
    ) -> None:
        self._strip(self._synthetic(method, pair, "path"), path, (30, 120, 255), True)
        if energy is not None:
            self._rec.log(self._synthetic(method, pair, "energy"), rr.Scalars([float(energy)]))

    # --- misc ------------------------------------------------------------------------

    def log_text(self, text: str, level: str = "INFO") -> None:
        self._rec.log("log", rr.TextLog(text, level=level.upper()))

    def close(self) -> None:
        """Flush and detach; a viewer that stopped taking data is reported, not ignored."""
        if self._closed:
            return
        self._closed = True
        self._flush_detections()
        self._flush_state()
        try:
            self._rec.flush(timeout_sec=FLUSH_TIMEOUT)
        except RuntimeError as err:
            raise RecordingError(f"rerun: could not deliver the recording: {err}") from None
        finally:
            self._rec.disconnect()
