"""Headless depth images from a scene camera by MuJoCo ray casting (no OpenGL).

One ``mj_multiRay`` call casts a ray through every pixel centre. Ray directions are stored in
the camera frame with a unit component along the optical axis, so the returned ray parameter
*is* the depth along the optical axis (``mj_multiRay`` does not normalise ``vec``). MuJoCo's
ray functions skip flexes, so the jacket's triangles are intersected here (vectorised
Moller-Trumbore over each triangle's pixel bounding box) and merged by a z-test.

Pixel convention: ``depth[r, c]`` is the ray through pixel centre (r, c), row 0 at the top of
the image (camera +y), column 0 at the left (camera -x); the camera looks along its -z axis as
in MuJoCo. ``cx = (W - 1) / 2``, ``cy = (H - 1) / 2`` in these integer pixel indices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np
from numpy.typing import NDArray

from dressing_sim._checks import boolean, integer, real
from dressing_sim.errors import ModelError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Geom groups a depth sensor sees: the visual groups the default renderer shows (0-2);
#: group 3 holds the robot's collision duplicates and the jacket's hidden fold springs.
VISIBLE_GROUPS: tuple[int, ...] = (0, 1, 2)


@dataclass(frozen=True, kw_only=True)
class CameraConfig:
    """Resolution and range of the simulated depth sensor."""

    width: int = 160
    """Image width (pixels)."""
    height: int = 120
    """Image height (pixels); the camera's ``fovy`` spans it."""
    max_depth: float = 4.0
    """Range of the sensor (m): surfaces further along the optical axis are not seen and
    read ``max_depth``."""
    flex: bool = True
    """Intersect visible 2D flexes (the jacket) too; costs ~1-3 ms for the coarse jacket."""

    def __post_init__(self) -> None:
        integer("width", self.width, 8, 2048, "pixels")
        integer("height", self.height, 8, 2048, "pixels")
        real("max_depth", self.max_depth, 0.1, 50.0, "m")
        boolean("flex", self.flex)


@dataclass(frozen=True, eq=False)
class DepthFrame:
    """One depth image with the geometry needed to back-project it."""

    depth: NDArray[np.float32]
    """(H, W) depth along the optical axis (m); ``max_depth`` where nothing was hit."""
    geom_id: NDArray[np.int32]
    """(H, W) geom id of the hit surface; -1 for nothing, ``-2 - flex_id`` for a flex hit."""
    fx: float
    """Focal length in pixels along the columns."""
    fy: float
    """Focal length in pixels along the rows."""
    cx: float
    """Column of the optical axis (pixel index)."""
    cy: float
    """Row of the optical axis (pixel index)."""
    cam_pos: FloatArray
    """(3,) camera position in the world (m)."""
    cam_mat: FloatArray
    """(3, 3) camera orientation, columns = camera x, y, z axes in world coordinates."""
    max_depth: float
    """The sensor range the frame was captured with (m)."""

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.depth.shape[0]), int(self.depth.shape[1]))

    @property
    def valid(self) -> NDArray[np.bool_]:
        """(H, W) True where a surface was hit within range."""
        return self.geom_id != -1

    def rays_camera(self, rows: IntArray, cols: IntArray) -> FloatArray:
        """(n, 3) ray directions in the camera frame with unit optical-axis component."""
        rows, cols = np.asarray(rows), np.asarray(cols)
        return np.stack(
            [(cols - self.cx) / self.fx, -(rows - self.cy) / self.fy, -np.ones(rows.shape)],
            axis=-1,
        )

    def to_camera(self, rows: IntArray, cols: IntArray) -> FloatArray:
        """(n, 3) camera-frame points of the given pixels (m)."""
        d = self.depth[np.asarray(rows), np.asarray(cols)].astype(np.float64)
        return self.rays_camera(rows, cols) * d[..., None]

    def to_world(self, rows: IntArray, cols: IntArray) -> FloatArray:
        """(n, 3) world points of the given pixels (m): back-projection of their depth."""
        return self.to_camera(rows, cols) @ self.cam_mat.T + self.cam_pos

    def ray_world(self, rows: IntArray, cols: IntArray) -> FloatArray:
        """(n, 3) unit world directions of the rays through the given pixels."""
        v = self.rays_camera(rows, cols) @ self.cam_mat.T
        return v / np.linalg.norm(v, axis=-1, keepdims=True)


def intrinsics(model: mujoco.MjModel, camera_id: int, config: CameraConfig) -> tuple[float, ...]:
    """(fx, fy, cx, cy) of a MuJoCo perspective camera at the configured resolution."""
    fovy = math.radians(float(model.cam_fovy[camera_id]))
    fy = 0.5 * config.height / math.tan(0.5 * fovy)
    return fy, fy, 0.5 * (config.width - 1), 0.5 * (config.height - 1)


@lru_cache(maxsize=16)
def _camera_rays(width: int, height: int, fx: float, fy: float) -> FloatArray:
    """(H*W, 3) camera-frame ray directions, cached per resolution and focal length."""
    rows, cols = np.meshgrid(np.arange(height), np.arange(width), indexing="ij")
    cx, cy = 0.5 * (width - 1), 0.5 * (height - 1)
    rays = np.stack(
        [(cols - cx) / fx, -(rows - cy) / fy, -np.ones_like(cols, dtype=np.float64)], axis=-1
    )
    rays = rays.reshape(-1, 3)
    rays.setflags(write=False)
    return rays


class RayCache:
    """The last image's rays, so the next image of the same camera casts only where geoms moved.

    A ray's hit depends only on the geoms it could meet. Pixels outside the image bounds of
    every geom that moved since the cached image (at its old and its new pose, each bounded by
    its bounding sphere) read the cached hit; the rest are cast again. The image is the same
    bit for bit as a full cast (``tests/test_vision.py``). Use one cache per scene and camera
    while only a few geoms move between images (a person moving an arm under a still camera);
    the model itself (geom sizes, groups) must not change. Flexes are intersected in full
    every time.
    """

    def __init__(self) -> None:
        self._key: tuple[object, ...] | None = None
        self._poses: FloatArray | None = None
        self._hits: tuple[NDArray[np.int32], FloatArray] | None = None
        self.cast = 0
        """Rays cast so far through this cache (for benchmarks)."""

    def cast_rays(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        cam_id: int,
        pos: FloatArray,
        mat: FloatArray,
        rays: FloatArray,
        intr: tuple[float, float, float, float],
        config: CameraConfig,
    ) -> tuple[NDArray[np.int32], FloatArray]:
        """Geom id and distance of every ray from the camera at ``pos`` with axes ``mat``, cast
        again only near the geoms that moved."""
        geoms = _visible_geoms(model)
        poses = np.concatenate([data.geom_xpos[geoms], data.geom_xmat[geoms]], axis=1)
        key = (id(model), cam_id, config, pos.tobytes(), mat.tobytes())
        todo, hits = None, self._hits
        if self._key == key and self._poses is not None and hits is not None:
            moved = np.any(poses != self._poses, axis=1)
            centres = np.concatenate([poses[moved, :3], self._poses[moved, :3]])
            todo = _moved_pixels(model, np.tile(geoms[moved], 2), centres, pos, mat, intr, config)
        if todo is None or hits is None:
            gid, dist = _multi_ray(model, data, pos, rays, config.max_depth)
            self.cast += len(rays)
        else:
            gid, dist = hits[0].copy(), hits[1].copy()
            idx = np.flatnonzero(todo)
            if len(idx):
                gid[idx], dist[idx] = _multi_ray(model, data, pos, rays[idx], config.max_depth)
            self.cast += len(idx)
        self._key, self._poses, self._hits = key, poses, (gid.copy(), dist.copy())
        return gid, dist


def _multi_ray(
    model: mujoco.MjModel, data: mujoco.MjData, pos: FloatArray, rays: FloatArray, cutoff: float
) -> tuple[NDArray[np.int32], FloatArray]:
    """``mj_multiRay`` from ``pos`` along each row of ``rays``, against the visible groups."""
    n = len(rays)
    geomgroup = np.zeros(mujoco.mjNGROUP, dtype=np.uint8)
    geomgroup[list(VISIBLE_GROUPS)] = 1
    gid = np.empty(n, dtype=np.int32)
    dist = np.empty(n, dtype=np.float64)
    vec = np.ascontiguousarray(rays).ravel()
    mujoco.mj_multiRay(
        model,
        data,
        pos,
        vec,
        geomgroup,
        1,
        -1,
        gid,
        dist,
        None,
        n,
        cutoff,
    )
    return gid, dist


def _visible_geoms(model: mujoco.MjModel) -> IntArray:
    return np.flatnonzero(np.isin(model.geom_group, VISIBLE_GROUPS))


def _moved_pixels(
    model: mujoco.MjModel,
    geoms: IntArray,
    centres: FloatArray,
    pos: FloatArray,
    mat: FloatArray,
    intr: tuple[float, float, float, float],
    config: CameraConfig,
) -> NDArray[np.bool_] | None:
    """(H*W,) pixels whose ray may meet one of the bounding spheres, or None for all of them."""
    fx, fy, cx, cy = intr
    w, h = config.width, config.height
    r = model.geom_rbound[geoms]
    if np.any(r <= 0.0):  # a plane or a height field: unbounded
        return None
    cam = (centres - pos) @ mat
    z = -cam[:, 2]
    if np.any(z - r <= 1e-3):  # reaching behind the camera
        return None
    # The sphere lies in the cube around it, and x/z, y/z over the cube are extreme at its
    # corners; one pixel more on each side covers the rounding to pixel centres.
    span = r[:, None] * np.array([-1.0, 1.0])
    xs, ys, zs = cam[:, :1] + span, cam[:, 1:2] + span, z[:, None] + span
    cols = cx + fx * xs[:, :, None] / zs[:, None, :]
    rows = cy - fy * ys[:, :, None] / zs[:, None, :]
    c0 = np.clip(np.floor(cols.min(axis=(1, 2))).astype(np.int64) - 1, 0, w)
    c1 = np.clip(np.ceil(cols.max(axis=(1, 2))).astype(np.int64) + 2, 0, w)
    r0 = np.clip(np.floor(rows.min(axis=(1, 2))).astype(np.int64) - 1, 0, h)
    r1 = np.clip(np.ceil(rows.max(axis=(1, 2))).astype(np.int64) + 2, 0, h)
    mask = np.zeros((h, w), dtype=bool)
    for k in range(len(r)):
        mask[r0[k] : r1[k], c0[k] : c1[k]] = True
    return mask.ravel()


def capture_depth(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    camera: str = "top_depth",
    config: CameraConfig | None = None,
    *,
    cache: RayCache | None = None,
) -> DepthFrame:
    """Depth image of ``camera`` at the current kinematics (call ``mj_forward`` first).

    With a ``cache`` only the rays near geoms that moved since its last image are cast again
    (see :class:`RayCache`); the image is the same.
    """
    config = config or CameraConfig()
    cam_id = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera))
    if cam_id < 0:
        raise ModelError(f"model has no camera named {camera!r}")
    if int(model.cam_projection[cam_id]) != int(mujoco.mjtProjection.mjPROJ_PERSPECTIVE):
        raise ModelError(f"camera {camera!r} is not a perspective camera")
    fx, fy, cx, cy = intrinsics(model, cam_id, config)
    rays_cam = _camera_rays(config.width, config.height, fx, fy)
    pos = np.array(data.cam_xpos[cam_id], dtype=np.float64)
    mat = np.array(data.cam_xmat[cam_id], dtype=np.float64).reshape(3, 3)
    rays = np.ascontiguousarray(rays_cam @ mat.T)
    if cache is None:
        gid, dist = _multi_ray(model, data, pos, rays, config.max_depth)
    else:
        gid, dist = cache.cast_rays(model, data, cam_id, pos, mat, rays, (fx, fy, cx, cy), config)
    hit = (gid >= 0) & (dist >= 0.0) & (dist <= config.max_depth)
    depth = np.where(hit, dist, np.inf)
    gid = np.where(hit, gid, -1)
    if config.flex and model.nflex:
        _intersect_flexes(model, data, pos, mat, (fx, fy, cx, cy), config, rays, depth, gid)
    depth = np.where(np.isfinite(depth), depth, config.max_depth).astype(np.float32)
    shape = (config.height, config.width)
    return DepthFrame(
        depth=depth.reshape(shape),
        geom_id=gid.astype(np.int32).reshape(shape),
        fx=fx,
        fy=fy,
        cx=cx,
        cy=cy,
        cam_pos=pos,
        cam_mat=mat,
        max_depth=float(config.max_depth),
    )


def _intersect_flexes(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    pos: FloatArray,
    mat: FloatArray,
    intr: tuple[float, float, float, float],
    config: CameraConfig,
    rays: FloatArray,
    depth: FloatArray,
    gid: NDArray[np.int32],
) -> None:
    """z-test the visible 2D flexes' triangles into ``depth``/``gid`` (in place)."""
    fx, fy, cx, cy = intr
    w, h = config.width, config.height
    for f in range(model.nflex):
        if int(model.flex_dim[f]) != 2 or int(model.flex_group[f]) not in VISIBLE_GROUPS:
            continue
        adr, num = int(model.flex_elemdataadr[f]), int(model.flex_elemnum[f])
        tri = model.flex_elem[adr : adr + 3 * num].reshape(num, 3) + int(model.flex_vertadr[f])
        verts = np.asarray(data.flexvert_xpos)[tri]  # (T, 3, 3) world
        cam = (verts - pos) @ mat  # camera frame
        z = -cam[..., 2]
        front = np.all(z > 1e-3, axis=1) & np.any(z < config.max_depth, axis=1)
        if not np.any(front):
            continue
        verts, cam, z = verts[front], cam[front], z[front]
        col = cx + fx * cam[..., 0] / z
        row = cy - fy * cam[..., 1] / z
        c0 = np.clip(np.floor(col.min(axis=1)).astype(np.int64), 0, w)
        c1 = np.clip(np.ceil(col.max(axis=1)).astype(np.int64) + 1, 0, w)
        r0 = np.clip(np.floor(row.min(axis=1)).astype(np.int64), 0, h)
        r1 = np.clip(np.ceil(row.max(axis=1)).astype(np.int64) + 1, 0, h)
        nw, nh = np.maximum(c1 - c0, 0), np.maximum(r1 - r0, 0)
        counts = nw * nh
        total = int(counts.sum())
        if total == 0:
            continue
        # Expand each triangle's bounding box into (triangle, pixel) candidate pairs.
        t_idx = np.repeat(np.arange(len(counts)), counts)
        start = np.cumsum(counts) - counts
        k = np.arange(total) - start[t_idx]
        pr = r0[t_idx] + k // np.maximum(nw[t_idx], 1)
        pc = c0[t_idx] + k % np.maximum(nw[t_idx], 1)
        pix = pr * w + pc
        d = rays[pix]
        a, b, c = verts[t_idx, 0], verts[t_idx, 1], verts[t_idx, 2]
        e1, e2 = b - a, c - a
        p = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, p)
        ok = np.abs(det) > 1e-12
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = pos - a
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = np.einsum("ij,ij->i", d, q) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
        ok &= (u >= 0.0) & (v >= 0.0) & (u + v <= 1.0) & (t > 0.0) & (t <= config.max_depth)
        if not np.any(ok):
            continue
        pix, t = pix[ok], t[ok]
        # Nearest hit per pixel: sort by depth and keep the first of each pixel.
        order = np.lexsort((t, pix))
        pix, t = pix[order], t[order]
        first = np.ones(len(pix), dtype=bool)
        first[1:] = pix[1:] != pix[:-1]
        pix, t = pix[first], t[first]
        closer = t < depth[pix]
        depth[pix[closer]] = t[closer]
        gid[pix[closer]] = -2 - f
