"""Sleeveless jacket: flat pattern, triangulation, MuJoCo flex and gripper attachment.

The jacket is one flat sheet (back panel in the middle, the two open front panels at the sides)
with two elliptical armholes. It is added to an ``MjSpec`` as a ``dof="full"`` flexcomp, so every
vertex is a point-mass body ``<name>_<i>`` with three slide joints, and it hangs from two jointed
gripper bodies through ``connect`` equalities (an elastic flex cannot be pinned to a mocap body).

Pattern coordinates: ``u`` runs along world ``+y`` (``u < 0`` is the jacket's right side, held by
the robot's right gripper), ``v`` runs along world ``+z`` from the hem (``v = 0``) to the top edge
(``v = height``). The sheet lies in the y-z plane with its normal along ``+x``.

Two cloth models (``JacketOptions.cloth_model``):

* ``"edge"`` (default): inextensible edges (flex edge equality constraints) plus a hidden 1D
  "fold" flex of springs across every interior edge that resists sharp folds and damps flapping.
  Needs ``integrator="implicitfast"``; about 3x cheaper than ``"elastic"`` at the same size.
* ``"elastic"``: continuum shell elasticity (``young``, ``poisson``, ``thickness``, Rayleigh
  ``damping``, stretching and bending). Needs ``integrator="discrete"``.

``python -m dressing_sim.scene.jacket --resolution coarse --out jacket.xml`` writes a standalone
test scene: the jacket held by two slide-jointed grippers, with an arm through the right armhole.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeVar

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressing_sim._checks import integer, real
from dressing_sim.errors import ConfigError, InvalidName, ModelError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
ArrayT = TypeVar("ArrayT", bound=np.ndarray)

#: Target triangle edge length (m) per resolution.
RESOLUTIONS: dict[str, float] = {"default": 0.040, "coarse": 0.062}
#: Cloth models and the MuJoCo integrator each one needs.
CLOTH_MODELS: dict[str, str] = {"edge": "implicitfast", "elastic": "discrete"}
# Fold springs are integrated explicitly. Bounds on dt * sum(c) / m and dt^2 * sum(k) / m at
# the most sensitive vertex (a light grip vertex): a released jacket dropped onto a sphere
# diverged at 18 and 30 and was stable at 9 and 6; these keep a margin of about 3.
_FOLD_DAMPING_BOUND = 6.0
_FOLD_STIFFNESS_BOUND = 10.0


@dataclass(frozen=True, kw_only=True)
class JacketOptions:
    """Geometry, material and simulation settings of the jacket."""

    resolution: str = "default"
    """Mesh resolution: "default" (355 vertices) or "coarse" (162 vertices)."""
    width: float = 0.86
    """Width of the flat pattern along y, both front panels and the back panel (m); 0.6-1.2."""
    height: float = 0.56
    """Height of the flat pattern along z, hem to top edge (m); 0.35-0.8."""
    shoulder_spacing: float = 0.40
    """Distance between the two shoulder points, which is also the distance between the
    armhole centres (m); 0.25-0.6."""
    armhole_half_width: float = 0.10
    """Horizontal semi-axis of each elliptical armhole (m); 0.07-0.15."""
    armhole_half_height: float = 0.12
    """Vertical semi-axis of each elliptical armhole (m); 0.07-0.16."""
    strap_width: float = 0.05
    """Cloth between the top of an armhole and the top edge, the shoulder strap (m); 0.03-0.12."""
    grip_half_width: float = 0.02
    """Half width of the cloth each gripper pinches at a shoulder point (m); 0.01-0.04 and at
    most strap_width - 0.015."""
    mass: float = 0.4
    """Total mass of the jacket (kg); 0.3-0.6. Lumped to the vertices by area."""
    cloth_model: str = "edge"
    """Cloth model: "edge" (edge equality constraints and fold springs, needs integrator
    "implicitfast") or "elastic" (shell elasticity, needs integrator "discrete")."""
    edge_timeconst: float = 0.004
    """Time constant of the edge equality constraints (s), "edge" model; 0.004-0.1 and at
    least 2 * timestep. Smaller is less stretchy (MuJoCo scales it by the tiny vertex masses)."""
    fold_stiffness: float = 100.0
    """Stiffness of each fold spring, which joins the two far vertices of each pair of
    neighbouring triangles (N/m), "edge" model; 0-1000."""
    fold_damping: float = 0.1
    """Damping of each fold spring (N s/m), "edge" model; 0-1."""
    young: float = 1.5e7
    """Young's modulus of the shell (Pa), "elastic" model; 1e3-1e8."""
    poisson: float = 0.3
    """Poisson ratio (dimensionless), "elastic" model; 0-0.49."""
    thickness: float = 2.0e-4
    """Shell thickness used for the stiffness (m), "elastic" model; 1e-4-5e-3."""
    damping: float = 2.0e-3
    """Rayleigh damping coefficient of the elasticity (s), "elastic" model; 0-0.1."""
    friction: float = 0.6
    """Sliding friction coefficient of cloth contacts (dimensionless); 0-2."""
    radius: float = 4.0e-3
    """Collision radius (half the collision thickness) of the flex triangles (m); 1e-3-1e-2."""
    margin: float = 2.0e-3
    """Contact margin of the flex (m); 0-1e-2."""
    timestep: float = 2.0e-3
    """Simulation timestep the jacket is meant for (s); 2.5e-4-4e-3."""
    solver_iterations: int = 30
    """Constraint solver iteration cap set by :func:`configure_physics`; 5-1000."""
    solver_tolerance: float = 1.0e-6
    """Constraint solver tolerance set by :func:`configure_physics` (dimensionless); 1e-12-1e-3."""

    def __post_init__(self) -> None:
        if not isinstance(self.resolution, str) or self.resolution not in RESOLUTIONS:
            raise InvalidName("resolution", self.resolution, RESOLUTIONS)
        if not isinstance(self.cloth_model, str) or self.cloth_model not in CLOTH_MODELS:
            raise InvalidName("cloth_model", self.cloth_model, CLOTH_MODELS)
        real("width", self.width, 0.6, 1.2, "m")
        real("height", self.height, 0.35, 0.8, "m")
        real("shoulder_spacing", self.shoulder_spacing, 0.25, 0.6, "m")
        real("armhole_half_width", self.armhole_half_width, 0.07, 0.15, "m")
        real("armhole_half_height", self.armhole_half_height, 0.07, 0.16, "m")
        real("strap_width", self.strap_width, 0.03, 0.12, "m")
        real("grip_half_width", self.grip_half_width, 0.01, 0.04, "m")
        if self.grip_half_width > self.strap_width - 0.015:
            raise ConfigError(
                "grip_half_width",
                f"must be at most strap_width - 0.015 = {self.strap_width - 0.015:g} m",
            )
        real("mass", self.mass, 0.3, 0.6, "kg")
        real("edge_timeconst", self.edge_timeconst, 0.004, 0.1, "s")
        real("fold_stiffness", self.fold_stiffness, 0.0, 1000.0, "N/m")
        real("fold_damping", self.fold_damping, 0.0, 1.0, "N s/m")
        real("young", self.young, 1e3, 1e8, "Pa")
        real("poisson", self.poisson, 0.0, 0.49)
        real("thickness", self.thickness, 1e-4, 5e-3, "m")
        real("damping", self.damping, 0.0, 0.1, "s")
        real("friction", self.friction, 0.0, 2.0)
        real("radius", self.radius, 1e-3, 1e-2, "m")
        real("margin", self.margin, 0.0, 1e-2, "m")
        real("timestep", self.timestep, 2.5e-4, 4e-3, "s")
        integer("solver_iterations", self.solver_iterations, 5, 1000)
        real("solver_tolerance", self.solver_tolerance, 1e-12, 1e-3)
        if self.cloth_model == "edge" and self.edge_timeconst < 2 * self.timestep:
            raise ConfigError(
                "edge_timeconst", f"must be at least 2 * timestep = {2 * self.timestep:g} s"
            )
        # Cloth must remain outside and between the armholes, and below them.
        outside = 0.5 * (self.width - self.shoulder_spacing) - self.armhole_half_width
        if outside < 0.04:
            need = self.shoulder_spacing + 2 * self.armhole_half_width + 0.08
            raise ConfigError(
                "width",
                f"must leave 0.04 m of front panel outside each armhole: width >= {need:g} m",
            )
        if self.shoulder_spacing - 2 * self.armhole_half_width < 0.04:
            need = 2 * self.armhole_half_width + 0.04
            raise ConfigError(
                "shoulder_spacing",
                f"must leave 0.04 m of back panel between the armholes: >= {need:g} m",
            )
        if self.strap_width + 2 * self.armhole_half_height > self.height - 0.08:
            need = self.strap_width + 2 * self.armhole_half_height + 0.08
            raise ConfigError(
                "height", f"must leave 0.08 m of cloth below the armholes: height >= {need:g} m"
            )

    @property
    def edge_length(self) -> float:
        """Target triangle edge length of the chosen resolution (m)."""
        return RESOLUTIONS[self.resolution]

    @property
    def integrator(self) -> str:
        """The MuJoCo integrator the cloth model requires: "implicitfast" or "discrete"."""
        return CLOTH_MODELS[self.cloth_model]

    @property
    def area(self) -> float:
        """Cloth area of the pattern, rectangle minus the two armholes (m^2)."""
        holes = 2 * math.pi * self.armhole_half_width * self.armhole_half_height
        return self.width * self.height - holes

    @property
    def areal_density(self) -> float:
        """Effective mass per cloth area (kg/m^2)."""
        return self.mass / self.area

    def armhole_centers(self) -> FloatArray:
        """Pattern coordinates (u, v) of the right and left armhole centres (m), shape (2, 2)."""
        v = self.height - self.strap_width - self.armhole_half_height
        s = 0.5 * self.shoulder_spacing
        return np.array([[-s, v], [s, v]])

    def shoulder_points(self) -> FloatArray:
        """Pattern coordinates (u, v) of the right and left shoulder points (m), shape (2, 2)."""
        s = 0.5 * self.shoulder_spacing
        return np.array([[-s, self.height], [s, self.height]])


# ----------------------------------------------------------------------------------------------
# Flat pattern and triangulation
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Pattern:
    """A triangulated flat pattern in (u, v) coordinates (m)."""

    points: FloatArray
    """Vertex coordinates, shape (N, 2)."""
    triangles: IntArray
    """Counter-clockwise vertex triples, shape (T, 3)."""
    armholes: tuple[IntArray, IntArray]
    """Ordered vertex loops of the right and left armholes (counter-clockwise around the hole)."""
    shoulders: tuple[int, int]
    """Vertex indices of the right and left shoulder points."""
    grips: tuple[IntArray, IntArray]
    """Vertex indices of the right and left grip patches (shoulder point first)."""


def _ellipse_loop(center: FloatArray, rx: float, rz: float, n: int) -> FloatArray:
    """n points equally spaced in arc length on an ellipse, counter-clockwise from angle 0."""
    t = np.linspace(0.0, 2.0 * np.pi, 4097)
    curve = np.stack([rx * np.cos(t), rz * np.sin(t)], axis=1)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(curve, axis=0), axis=1))])
    ts = np.interp(np.arange(n) * arc[-1] / n, arc, t)
    return center + np.stack([rx * np.cos(ts), rz * np.sin(ts)], axis=1)


def _ellipse_distance(p: FloatArray, center: FloatArray, rx: float, rz: float) -> FloatArray:
    """Approximate distance of points to an ellipse curve (negative inside)."""
    t = np.linspace(0.0, 2.0 * np.pi, 720, endpoint=False)
    curve = center + np.stack([rx * np.cos(t), rz * np.sin(t)], axis=1)
    dist = np.min(np.linalg.norm(p[:, None, :] - curve[None, :, :], axis=2), axis=1)
    inside = ((p[:, 0] - center[0]) / rx) ** 2 + ((p[:, 1] - center[1]) / rz) ** 2 < 1.0
    return np.where(inside, -dist, dist)


def _lattice(width: float, height: float, h: float) -> FloatArray:
    """Equilateral-ish triangular lattice covering the rectangle, with points on all four edges."""
    n_rows = max(2, round(height / (h * math.sqrt(3.0) / 2.0)) + 1)
    n_cols = max(2, round(width / h) + 1)
    dx = width / (n_cols - 1)
    rows = []
    for r, v in enumerate(np.linspace(0.0, height, n_rows)):
        if r % 2 == 0:
            u = np.linspace(0.0, width, n_cols)
        else:  # offset row, closed by points on both side edges
            u = np.concatenate([[0.0], (np.arange(n_cols - 1) + 0.5) * dx, [width]])
        rows.append(np.stack([u - 0.5 * width, np.full_like(u, v)], axis=1))
    return np.concatenate(rows)


def _delaunay(points: FloatArray) -> IntArray:
    """Bowyer-Watson Delaunay triangulation; returns counter-clockwise triangles."""
    lo = points.min(axis=0)
    scale = float(np.ptp(points, axis=0).max())
    p = np.vstack([(points - lo) / scale, [[-1e3, -1e3], [1e3, -1e3], [0.0, 1e3]]])
    n = len(points)
    tris = np.array([[n, n + 1, n + 2]])

    def circumcircles(t: IntArray) -> tuple[FloatArray, FloatArray]:
        a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
        d = 2.0 * (
            a[:, 0] * (b[:, 1] - c[:, 1])
            + b[:, 0] * (c[:, 1] - a[:, 1])
            + c[:, 0] * (a[:, 1] - b[:, 1])
        )
        a2, b2, c2 = (a**2).sum(1), (b**2).sum(1), (c**2).sum(1)
        ux = (a2 * (b[:, 1] - c[:, 1]) + b2 * (c[:, 1] - a[:, 1]) + c2 * (a[:, 1] - b[:, 1])) / d
        uy = (a2 * (c[:, 0] - b[:, 0]) + b2 * (a[:, 0] - c[:, 0]) + c2 * (b[:, 0] - a[:, 0])) / d
        centre = np.stack([ux, uy], axis=1)
        return centre, ((a - centre) ** 2).sum(1)

    centres, r2 = circumcircles(tris)
    for i in range(n):
        bad = ((centres - p[i]) ** 2).sum(1) < r2 * (1.0 - 1e-10)
        cavity = tris[bad]
        edges = np.concatenate([cavity[:, [0, 1]], cavity[:, [1, 2]], cavity[:, [2, 0]]])
        # Edges shared by two cavity triangles appear once in each direction: drop them.
        fwd = {(int(a), int(b)) for a, b in edges}
        boundary = np.array([e for e in fwd if (e[1], e[0]) not in fwd], dtype=np.int64)
        new = np.column_stack([boundary, np.full(len(boundary), i)])
        c_new, r_new = circumcircles(new)
        tris = np.vstack([tris[~bad], new])
        centres = np.vstack([centres[~bad], c_new])
        r2 = np.concatenate([r2[~bad], r_new])
    tris = tris[(tris < n).all(axis=1)]
    return _orient_ccw(points, tris)


def _signed_areas(points: FloatArray, tris: IntArray) -> FloatArray:
    a, b, c = points[tris[:, 0]], points[tris[:, 1]], points[tris[:, 2]]
    return 0.5 * (
        (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    )


def _orient_ccw(points: FloatArray, tris: IntArray) -> IntArray:
    flip = _signed_areas(points, tris) < 0
    tris = tris.copy()
    tris[flip] = tris[flip][:, [0, 2, 1]]
    return tris


def _inside_polygon(q: FloatArray, poly: FloatArray) -> NDArray[np.bool_]:
    """Points strictly inside a convex counter-clockwise polygon."""
    edge = np.roll(poly, -1, axis=0) - poly
    rel = q[:, None, :] - poly[None, :, :]
    cross = edge[None, :, 0] * rel[:, :, 1] - edge[None, :, 1] * rel[:, :, 0]
    return np.asarray((cross > 0).all(axis=1), dtype=bool)


def _neighbours(n: int, tris: IntArray) -> list[set[int]]:
    nb: list[set[int]] = [set() for _ in range(n)]
    for a, b, c in tris:
        nb[a] |= {b, c}
        nb[b] |= {a, c}
        nb[c] |= {a, b}
    return nb


def make_pattern(options: JacketOptions) -> Pattern:
    """Triangulate the flat jacket pattern.

    Points: the armhole loops (equal arc-length spacing); each grip patch (the shoulder point on
    the top edge, a point ``grip_half_width`` to either side of it on the edge and one below
    it); and a triangular lattice with points on the rectangle's edges, minus lattice points
    inside or near an armhole or a grip point. A Delaunay triangulation of these points keeps
    the armhole loop edges (lattice points are kept out of their diametral circles); hole
    triangles are dropped, and a few Laplacian smoothing passes on interior lattice points even
    out the triangles next to the holes.
    """
    h = options.edge_length
    w, ht = options.width, options.height
    rx, rz = options.armhole_half_width, options.armhole_half_height
    g = options.grip_half_width
    centres = options.armhole_centers()
    perimeter = math.pi * (3 * (rx + rz) - math.sqrt((3 * rx + rz) * (rx + 3 * rz)))
    n_loop = max(12, 2 * round(perimeter / h / 2))  # even: left and right holes mirror
    loops = [_ellipse_loop(c, rx, rz, n_loop) for c in centres]
    grips = [
        s + np.array([[0.0, 0.0], [-g, 0.0], [g, 0.0], [0.0, -g]])
        for s in options.shoulder_points()
    ]

    lattice = _lattice(w, ht, h)
    keep = np.ones(len(lattice), dtype=bool)
    for c in centres:
        keep &= _ellipse_distance(lattice, c, rx, rz) > 0.6 * h
    for p in np.concatenate(grips):
        keep &= np.linalg.norm(lattice - p, axis=1) > 0.6 * h
    lattice = lattice[keep]

    points = np.vstack([loops[0], loops[1], grips[0], grips[1], lattice])
    loop_idx = [np.arange(n_loop), n_loop + np.arange(n_loop)]
    grip_idx = [2 * n_loop + np.arange(4), 2 * n_loop + 4 + np.arange(4)]
    first_free = 2 * n_loop + 8
    on_edge = (
        np.isclose(np.abs(points[:, 0]), 0.5 * w)
        | np.isclose(points[:, 1], 0.0)
        | np.isclose(points[:, 1], ht)
    )
    movable = (np.arange(len(points)) >= first_free) & ~on_edge

    def triangulate(pts: FloatArray) -> IntArray:
        tris = _delaunay(pts)
        centroids = pts[tris].mean(axis=1)
        hole = np.zeros(len(tris), dtype=bool)
        for idx in loop_idx:
            hole |= _inside_polygon(centroids, pts[idx])
        return tris[~hole]

    tris = triangulate(points)
    for _ in range(4):
        nb = _neighbours(len(points), tris)
        smoothed = points.copy()
        for i in np.flatnonzero(movable):
            smoothed[i] = points[sorted(nb[i])].mean(axis=0)
        points = smoothed
        tris = triangulate(points)

    used = np.unique(tris)
    if len(used) != len(points):  # drop dangling vertices (none expected)
        remap = -np.ones(len(points), dtype=np.int64)
        remap[used] = np.arange(len(used))
        points, tris = points[used], remap[tris]
        loop_idx = [remap[i] for i in loop_idx]
        grip_idx = [remap[i] for i in grip_idx]
        if any((i < 0).any() for i in loop_idx + grip_idx):
            raise ModelError("jacket triangulation lost an armhole or grip vertex")
    return Pattern(
        points=points,
        triangles=tris.astype(np.int64),
        armholes=(loop_idx[0].astype(np.int64), loop_idx[1].astype(np.int64)),
        shoulders=(int(grip_idx[0][0]), int(grip_idx[1][0])),
        grips=(grip_idx[0].astype(np.int64), grip_idx[1].astype(np.int64)),
    )


def triangle_areas(points: FloatArray, triangles: IntArray) -> FloatArray:
    """Unsigned triangle areas (m^2) of a 2D or 3D mesh."""
    p = np.asarray(points, dtype=float)
    if p.shape[1] == 2:
        p = np.column_stack([p, np.zeros(len(p))])
    a, b, c = p[triangles[:, 0]], p[triangles[:, 1]], p[triangles[:, 2]]
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def boundary_edges(triangles: IntArray) -> set[tuple[int, int]]:
    """Undirected edges (sorted pairs) used by exactly one triangle."""
    count: dict[tuple[int, int], int] = {}
    for tri in triangles:
        for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
            key = (int(min(a, b)), int(max(a, b)))
            count[key] = count.get(key, 0) + 1
    return {e for e, k in count.items() if k == 1}


# ----------------------------------------------------------------------------------------------
# MuJoCo model
# ----------------------------------------------------------------------------------------------


def _frozen(a: ArrayT) -> ArrayT:
    """A read-only copy: the layout is shared and must not change under its users."""
    a = a.copy()
    a.setflags(write=False)
    return a


def fold_pairs(triangles: IntArray) -> IntArray:
    """Fold-spring vertex pairs: the two vertices opposite each interior edge, (F, 2)."""
    opposite: dict[tuple[int, int], list[int]] = {}
    for tri in triangles:
        for k in range(3):
            a, b, c = int(tri[k]), int(tri[(k + 1) % 3]), int(tri[(k + 2) % 3])
            opposite.setdefault((min(a, b), max(a, b)), []).append(c)
    # Two hinges can share their far vertices, and near a low-degree vertex the far vertices
    # can already be joined by a mesh edge: keep each spring once and none on a mesh edge.
    pairs = {(min(v), max(v)) for v in opposite.values() if len(v) == 2} - set(opposite)
    return np.array(sorted(pairs), dtype=np.int64).reshape(-1, 2)


@dataclass(frozen=True, eq=False)
class JacketLayout:
    """What :func:`build_jacket` created: rest geometry and the vertex sets callers need."""

    name: str
    """Flexcomp name; vertex i is body ``f"{name}_{i}"``."""
    rest_positions: FloatArray
    """Vertex rest positions (m) in the parent body's frame (the world at the worldbody), (N, 3)."""
    triangles: IntArray
    """Triangles, counter-clockwise in the (y, z) plane (normal +x), shape (T, 3)."""
    vertex_masses: FloatArray
    """Lumped vertex masses (kg), shape (N,)."""
    right_patch: IntArray
    """Vertices held by the right gripper: the right shoulder vertex, the two top-edge vertices
    ``grip_half_width`` to either side of it and the one that far below it."""
    left_patch: IntArray
    """Vertices held by the left gripper, laid out as the right ones."""
    right_armhole: IntArray
    """Ordered closed boundary loop of the right armhole (y < 0), counter-clockwise in (y, z)."""
    left_armhole: IntArray
    """Ordered closed boundary loop of the left armhole (y > 0), counter-clockwise in (y, z)."""
    right_shoulder: int
    """Vertex index of the right shoulder point (top edge, above the right armhole)."""
    left_shoulder: int
    """Vertex index of the left shoulder point."""
    fold_pairs: IntArray
    """Vertex pairs of the fold springs ("edge" model; empty for "elastic"), shape (F, 2)."""
    options: JacketOptions = field(repr=False)
    """The options the jacket was built with."""

    @property
    def body_name_pattern(self) -> str:
        """``str.format`` pattern of a vertex's body name, e.g. ``"jacket_{}"``."""
        return f"{self.name}_{{}}"

    def body_name(self, index: int) -> str:
        """Name of the body of vertex ``index``."""
        if not 0 <= index < len(self.rest_positions):
            raise ConfigError(
                "index", f"vertex {index} out of range 0..{len(self.rest_positions) - 1}"
            )
        return f"{self.name}_{index}"

    def body_names(self) -> list[str]:
        """Body names of all vertices, in vertex order."""
        return [f"{self.name}_{i}" for i in range(len(self.rest_positions))]

    @property
    def n_vertices(self) -> int:
        """Number of vertices (= number of vertex bodies)."""
        return len(self.rest_positions)

    @property
    def total_mass(self) -> float:
        """Total jacket mass (kg)."""
        return float(self.vertex_masses.sum())

    @property
    def shoulder_positions(self) -> FloatArray:
        """Rest positions of the right and left shoulder points (m), shape (2, 3)."""
        return self.rest_positions[[self.right_shoulder, self.left_shoulder]]


def _obj_text(points: FloatArray, triangles: IntArray) -> str:
    verts = "".join(f"v {x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in points)
    faces = "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in triangles)
    return verts + faces


def _check_fold_springs(options: JacketOptions, masses: FloatArray, pairs: IntArray) -> None:
    """Reject fold springs too stiff or too damped for explicit integration at the timestep."""
    count = np.bincount(pairs.ravel(), minlength=len(masses))
    worst = float(np.max(count / masses))  # springs per kg at the most sensitive vertex
    dt = options.timestep
    if dt * options.fold_damping * worst > _FOLD_DAMPING_BOUND:
        limit = _FOLD_DAMPING_BOUND / (dt * worst)
        raise ConfigError(
            "fold_damping",
            f"too high for this resolution and timestep (unstable); must be <= {limit:.3g} N s/m",
        )
    if dt**2 * options.fold_stiffness * worst > _FOLD_STIFFNESS_BOUND:
        limit = _FOLD_STIFFNESS_BOUND / (dt**2 * worst)
        raise ConfigError(
            "fold_stiffness",
            f"too high for this resolution and timestep (unstable); must be <= {limit:.3g} N/m",
        )


def build_jacket(
    spec_or_parent: mujoco.MjSpec | mujoco.MjsBody,
    options: JacketOptions,
    *,
    origin: ArrayLike,
    name: str = "jacket",
    spec: mujoco.MjSpec | None = None,
) -> JacketLayout:
    """Add the jacket as a ``dof="full"`` flexcomp centred at ``origin``, sheet in the y-z plane.

    ``origin`` (m) is the centre of the flat pattern's bounding rectangle in the parent's frame,
    which is the world when ``spec_or_parent`` is an ``MjSpec``. When it is a body, pass the
    body's ``MjSpec`` as ``spec`` too (a body does not expose its spec, which is needed for the
    jacket's equality constraints and fold springs); that body must not have joints, since
    MuJoCo rejects an unpinned flexcomp under a jointed body.

    The flexcomp is made with ``MjsBody.make_flex`` (type "mesh") from an in-memory OBJ file,
    which keeps the vertex order; vertices are placed directly, the flexcomp pose is identity.
    ``make_flex`` expands at once into vertex bodies ``<name>_<i>`` and a flex, whose masses
    (lumped by area), material and contact settings are then set here. Contact: condim 3 with
    friction, no self-collision, not passive. The "edge" model adds a 1D flex
    ``<name>_fold`` of fold springs on the same bodies (no collisions, visual group 3).

    The integrator and solver are not touched: call :func:`configure_physics`.
    """
    if isinstance(spec_or_parent, mujoco.MjSpec):
        spec, parent = spec_or_parent, spec_or_parent.worldbody
    elif isinstance(spec_or_parent, mujoco.MjsBody):
        parent = spec_or_parent
        if spec is None:
            raise ConfigError("spec", "is required when the jacket is added to a body")
    else:
        raise ConfigError(
            "spec_or_parent", f"must be an MjSpec or an MjsBody; got {type(spec_or_parent)}"
        )
    o = np.asarray(origin, dtype=float)
    if o.shape != (3,) or not np.isfinite(o).all():
        raise ConfigError("origin", f"must be 3 finite coordinates (m); got {origin!r}")
    if not name or any(c.isspace() for c in name):
        raise ConfigError("name", f"must be a non-empty name without spaces; got {name!r}")
    if spec.body(f"{name}_0") is not None:
        raise ConfigError("name", f"the spec already has a body {name}_0")

    pattern = make_pattern(options)
    uv, tris = pattern.points, pattern.triangles
    rest = o + np.column_stack([np.zeros(len(uv)), uv[:, 0], uv[:, 1] - 0.5 * options.height])
    # Lumped mass: each vertex carries a third of the area of its triangles.
    share = np.zeros(len(uv))
    np.add.at(share, tris.ravel(), np.repeat(triangle_areas(uv, tris) / 3.0, 3))
    masses = options.mass * share / share.sum()
    elastic = options.cloth_model == "elastic"
    pairs = np.zeros((0, 2), dtype=np.int64) if elastic else fold_pairs(tris)
    if not elastic:
        _check_fold_springs(options, masses, pairs)

    vfs = mujoco.MjVfs()
    filename = f"{name}_pattern.obj"
    vfs[filename] = _obj_text(rest, tris).encode()
    try:
        flex = parent.make_flex(
            name=name,
            type="mesh",
            file=filename,
            vfs=vfs,
            dim=2,
            dof="full",
            radius=options.radius,
            mass=options.mass,
            equality=0 if elastic else 1,
            elastic2d=3 if elastic else 0,  # 3 = "both": stretching and bending
        )
    except ValueError as exc:
        raise ModelError(f"could not create flexcomp {name!r}: {exc}") from exc
    finally:
        vfs.close()

    flex.selfcollide = mujoco.mjtFlexSelf.mjFLEXSELF_NONE
    flex.condim = 3
    flex.friction = [options.friction, 0.005, 1e-4]
    flex.margin = options.margin
    flex.passive = False
    flex.rgba = [0.2, 0.35, 0.6, 1.0]
    if elastic:
        flex.young = options.young
        flex.poisson = options.poisson
        flex.thickness = options.thickness
        flex.damping = options.damping
    else:
        for eq in spec.equalities:
            if eq.type == mujoco.mjtEq.mjEQ_FLEX and eq.name1 == name:
                eq.solref = [options.edge_timeconst, 1.0]

    for i, m in enumerate(masses):
        body = spec.body(f"{name}_{i}")
        if body is None:
            raise ModelError(f"flexcomp {name!r} did not create body {name}_{i}")
        body.mass = float(m)
        body.inertia = [float(m) * 1e-6] * 3  # slide joints only: any positive value works
        body.explicitinertial = True

    if len(pairs) and (options.fold_stiffness > 0 or options.fold_damping > 0):
        fold = spec.add_flex(name=f"{name}_fold", dim=1)
        fold.vertbody = [f"{name}_{i}" for i in range(len(uv))]
        fold.vert = np.zeros(3 * len(uv))
        fold.elem = pairs.ravel().tolist()
        fold.edgestiffness = options.fold_stiffness
        fold.edgedamping = options.fold_damping
        fold.contype = 0
        fold.conaffinity = 0
        fold.selfcollide = mujoco.mjtFlexSelf.mjFLEXSELF_NONE
        fold.radius = 1e-3
        fold.group = 3

    patches = [np.sort(p) for p in pattern.grips]
    return JacketLayout(
        name=name,
        rest_positions=_frozen(rest),
        triangles=_frozen(tris),
        vertex_masses=_frozen(masses),
        right_patch=_frozen(patches[0]),
        left_patch=_frozen(patches[1]),
        right_armhole=_frozen(pattern.armholes[0]),
        left_armhole=_frozen(pattern.armholes[1]),
        right_shoulder=pattern.shoulders[0],
        left_shoulder=pattern.shoulders[1],
        fold_pairs=_frozen(pairs),
        options=options,
    )


def attach_jacket(
    spec: mujoco.MjSpec,
    layout: JacketLayout,
    *,
    right_body: str,
    left_body: str,
    name: str = "jacket",
    timeconst: float | None = None,
) -> tuple[str, ...]:
    """Hold the shoulder patches with ``connect`` equalities to two jointed gripper bodies.

    Each patch vertex is connected at its own centre (vertex bodies are point masses, so a weld
    would only add redundant rotation rows). MuJoCo computes the matching point in the gripper's
    frame from ``qpos0``, so build the model with the grippers where they hold the jacket.
    ``timeconst`` (s) defaults to 2 * the jacket's timestep, the stiffest MuJoCo recommends.
    Returns the equality names, ``f"{name}_grip_{side}_{vertex}"``.
    """
    tc = 2.0 * layout.options.timestep if timeconst is None else timeconst
    real("timeconst", tc, 0.0, math.inf, "s", lo_open=True)
    names = []
    for side, body, patch in (
        ("right", right_body, layout.right_patch),
        ("left", left_body, layout.left_patch),
    ):
        if spec.body(body) is None:
            raise ModelError(f"gripper body {body!r} not found in the spec")
        for v in patch:
            eq_name = f"{name}_grip_{side}_{int(v)}"
            spec.add_equality(
                name=eq_name,
                type=mujoco.mjtEq.mjEQ_CONNECT,
                objtype=mujoco.mjtObj.mjOBJ_BODY,
                name1=layout.body_name(int(v)),
                name2=body,
                data=np.zeros(12),  # anchor at the vertex; the gripper side comes from qpos0
                solref=[tc, 1.0],
            )
            names.append(eq_name)
    return tuple(names)


def _vertex_qpos_addresses(model: mujoco.MjModel, layout: JacketLayout) -> IntArray:
    adr = []
    for name in layout.body_names():
        body = model.body(name)
        if body.jntnum[0] != 3:
            raise ModelError(f"vertex body {name!r} has {body.jntnum[0]} joints, expected 3")
        adr.append(model.jnt_qposadr[body.jntadr[0]])
    return np.asarray(adr, dtype=np.int64)


def vertex_positions(
    model: mujoco.MjModel, data: mujoco.MjData, layout: JacketLayout
) -> FloatArray:
    """Current vertex positions (m) in the parent's frame, from ``qpos``, shape (N, 3)."""
    adr = _vertex_qpos_addresses(model, layout)
    return layout.rest_positions + data.qpos[adr[:, None] + np.arange(3)]


def set_vertex_positions(
    model: mujoco.MjModel, data: mujoco.MjData, layout: JacketLayout, positions: ArrayLike
) -> None:
    """Write vertex positions (m, parent frame, shape (N, 3)) into ``qpos``; velocities untouched.

    Each vertex body has x, y, z slide joints whose ``qpos`` is the offset from the rest
    position. Call ``mj_forward`` afterwards.
    """
    p = np.asarray(positions, dtype=float)
    if p.shape != layout.rest_positions.shape or not np.isfinite(p).all():
        raise ConfigError("positions", f"must be finite, shape {layout.rest_positions.shape}")
    adr = _vertex_qpos_addresses(model, layout)
    data.qpos[adr[:, None] + np.arange(3)] = p - layout.rest_positions


def buckling_seed(layout: JacketLayout, amplitude: float = 0.01) -> FloatArray:
    """Small smooth out-of-plane (x) displacements that let a hanging jacket drape, (N, 3), m.

    The "edge" cloth is inextensible, so the perfectly flat sheet held at two points is an
    (unstable) equilibrium that the simulation keeps forever; this seed, zero along the top
    edge, at the hem and at the grip patches, breaks the symmetry. Add it to
    ``rest_positions`` and let the jacket settle for a few seconds before the task starts.
    """
    real("amplitude", amplitude, 0.0, 0.05, "m")
    o = layout.options
    p = layout.rest_positions
    u = p[:, 1] - 0.5 * (p[:, 1].min() + p[:, 1].max())
    v = (p[:, 2] - p[:, 2].min()) / o.height
    seed = np.zeros_like(p)
    seed[:, 0] = amplitude * np.sin(2.5 * np.pi * u / o.width) * np.sin(np.pi * v)
    seed[np.concatenate([layout.right_patch, layout.left_patch])] = 0.0  # held by the grippers
    return seed


def configure_physics(spec: mujoco.MjSpec, options: JacketOptions) -> None:
    """Set the timestep, integrator and solver settings the jacket was tuned with.

    CG was faster than Newton for both cloth models on this mesh (the edge model's ~1200
    equality rows dominate the solve), and 30 iterations at tolerance 1e-6 kept the edge
    strain unchanged from a converged solve.
    """
    spec.option.timestep = options.timestep
    if options.integrator == "discrete":
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
    else:
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.solver = mujoco.mjtSolver.mjSOL_CG
    spec.option.iterations = options.solver_iterations
    spec.option.tolerance = options.solver_tolerance


# ----------------------------------------------------------------------------------------------
# Test rig
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class JacketRig:
    """A standalone scene: the jacket held by two slide-jointed grippers, an optional arm."""

    spec: mujoco.MjSpec
    """The scene (physics options already configured)."""
    layout: JacketLayout
    """The jacket."""
    grippers: tuple[str, str]
    """Body names of the right and left grippers."""
    actuators: tuple[tuple[str, str, str], tuple[str, str, str]]
    """Position actuators (x, y, z) of the right and left grippers; ``ctrl`` is the
    displacement from the starting position (m)."""
    arm: str | None
    """Name of the static capsule geom through the right armhole, if any."""


def build_rig(
    options: JacketOptions,
    *,
    with_arm: bool = True,
    shoulder_height: float = 1.2,
    x: float = 0.5,
    kp: float = 3000.0,
) -> JacketRig:
    """Jacket hanging at its shoulder points (``shoulder_height``, m) from two grippers.

    Each gripper is a 0.3 kg gravity-compensated body with x, y, z slide joints driven by
    critically damped position actuators of stiffness ``kp`` (N/m). With ``with_arm``, a static
    capsule (radius 4.5 cm) runs along x through the right armhole, as a person's upper arm does
    when the robot starts dressing.
    """
    spec = mujoco.MjSpec()
    spec.modelname = "jacket_rig"
    configure_physics(spec, options)
    spec.worldbody.add_light(pos=[0.0, 0.0, 3.0], dir=[0.0, 0.0, -1.0])
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2, 2, 0.1])
    origin = np.array([x, 0.0, shoulder_height - 0.5 * options.height])
    layout = build_jacket(spec, options, origin=origin, name="jacket")
    grippers = []
    actuators = []
    for side, pos in zip(("right", "left"), layout.shoulder_positions, strict=True):
        body = spec.worldbody.add_body(name=f"gripper_{side}", pos=pos, gravcomp=1.0)
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.015, 0.02, 0.015],
            mass=0.3,
            contype=0,
            conaffinity=0,
            rgba=[0.3, 0.3, 0.3, 1.0],
        )
        names = []
        for axis_name, axis in zip("xyz", np.eye(3), strict=True):
            joint = body.add_joint(
                name=f"gripper_{side}_{axis_name}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis
            )
            act = spec.add_actuator(
                name=joint.name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT
            )
            act.set_to_position(kp=kp, dampratio=1.0)
            names.append(act.name)
        grippers.append(body.name)
        actuators.append((names[0], names[1], names[2]))
    attach_jacket(spec, layout, right_body=grippers[0], left_body=grippers[1])
    arm = None
    if with_arm:
        u, v = options.armhole_centers()[0]
        z = origin[2] + v - 0.5 * options.height
        spec.worldbody.add_geom(
            name="arm",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[x - 0.25, u, z, x + 0.35, u, z],
            size=[0.045, 0.0, 0.0],
            rgba=[0.9, 0.7, 0.6, 1.0],
        )
        arm = "arm"
    return JacketRig(
        spec=spec,
        layout=layout,
        grippers=(grippers[0], grippers[1]),
        actuators=(actuators[0], actuators[1]),
        arm=arm,
    )


def jacket_xml(options: JacketOptions, *, with_arm: bool = True) -> str:
    """MJCF text of the standalone rig scene (see :func:`build_rig`)."""
    return build_rig(options, with_arm=with_arm).spec.to_xml()


def main(argv: Sequence[str] | None = None) -> int:
    """Write the standalone jacket test scene as MJCF."""
    parser = argparse.ArgumentParser(
        prog="python -m dressing_sim.scene.jacket", description=main.__doc__
    )
    parser.add_argument("--resolution", default="default", choices=sorted(RESOLUTIONS))
    parser.add_argument("--cloth-model", default="edge", choices=sorted(CLOTH_MODELS))
    parser.add_argument("--no-arm", action="store_true", help="leave out the arm capsule")
    parser.add_argument("--out", type=Path, default=Path("jacket.xml"), help="output MJCF file")
    args = parser.parse_args(argv)
    options = JacketOptions(resolution=args.resolution, cloth_model=args.cloth_model)
    args.out.write_text(jacket_xml(options, with_arm=not args.no_arm))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
