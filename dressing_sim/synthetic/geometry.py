"""Vectorised distances between points and polylines."""

from __future__ import annotations

import math

import numpy as np


class Polyline:
    """A polyline with its segment data precomputed for fast point queries.

    Distances of M points to all S segments are computed at once with two (M, D) x (D, S)
    products, since the oracle asks many small queries and per-call overhead dominates.
    """

    def __init__(self, points: np.ndarray) -> None:
        self.points = np.asarray(points, dtype=float)
        a = self.points[:-1]
        ab = self.points[1:] - a
        length2 = np.einsum("sd,sd->s", ab, ab)
        self._a = a
        self._ab = ab
        self._length2 = length2
        # Zero-length segments project every point onto their start.
        self._inv_length2 = np.divide(1.0, length2, out=np.zeros_like(length2), where=length2 > 0)
        self._a_dot_ab = np.einsum("sd,sd->s", a, ab)
        self._a2 = np.einsum("sd,sd->s", a, a)
        # One product gives both (p . ab) and (p . a) for all segments.
        self._stacked_t = np.ascontiguousarray(np.vstack([ab, a]).T)
        self._n = len(a)

    def projection(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per point and segment: the clipped parameter s (M, S) and the squared distance."""
        both = points @ self._stacked_t
        r = both[:, : self._n] - self._a_dot_ab  # (p - a) . ab
        s = r * self._inv_length2
        np.maximum(s, 0.0, out=s)
        np.minimum(s, 1.0, out=s)
        p2 = (points * points).sum(axis=1)
        # |p - a - s ab|^2 = |p|^2 - 2 p.a + |a|^2 + s (s |ab|^2 - 2 r)
        d2 = (p2[:, None] + self._a2) - 2.0 * both[:, self._n :] + s * (s * self._length2 - 2.0 * r)
        np.maximum(d2, 0.0, out=d2)
        return s, d2

    def closest_row(self, s: np.ndarray, d2: np.ndarray, row: int) -> np.ndarray:
        """The closest polyline point for one row of a ``projection`` result."""
        best = int(np.argmin(d2[row]))
        return self._a[best] + s[row, best] * self._ab[best]

    def distances(self, points: np.ndarray) -> np.ndarray:
        """Distance from each of ``points`` (M, D) to the polyline."""
        _, d2 = self.projection(points)
        return np.sqrt(d2.min(axis=1))

    def closest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Closest polyline points (M, D) and distances (M,) for ``points`` (M, D)."""
        s, d2 = self.projection(points)
        best = np.argmin(d2, axis=1)
        rows = np.arange(len(points))
        proj = self._a[best] + s[rows, best][:, None] * self._ab[best]
        return proj, np.sqrt(d2[rows, best])


def distances_to_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Distance from each of ``points`` (M, D) to ``polyline`` (K, D)."""
    return Polyline(polyline).distances(np.asarray(points, dtype=float))


def straight_line_plan(start: np.ndarray, goal: np.ndarray, step: float) -> np.ndarray:
    """Points from ``start`` (excluded) to ``goal`` (included, exactly) at most ``step`` apart."""
    diff = goal - start
    length = math.sqrt(float(diff @ diff))
    n = max(1, math.ceil(length / step - 1e-9))
    if n == 1:
        return goal[None, :].copy()
    plan = start + (np.arange(1, n + 1)[:, None] / n) * diff
    plan[-1] = goal
    return plan
