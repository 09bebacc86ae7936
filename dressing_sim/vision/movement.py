"""Movement space of the user's hand as a Gaussian mixture (paper Section IV-A).

The user moves a hand around its range; the vision pipeline gives its positions (N, 3)
(world frame, m). A Gaussian mixture model of those positions is the hand's movement
space, and its component means are the candidate starting dressing positions.

Model selection. The paper (via Gao et al. [4]) fits the mixture with Figueiredo & Jain's
unsupervised EM [23], which also selects the number of components. Here scikit-learn's
``GaussianMixture`` (full covariances, EM with k-means initialisation, ``n_init`` restarts,
fixed ``random_state``) is fitted for every k from 1 to ``max_components`` and the k with
the lowest Bayesian information criterion is kept. Both criteria penalise the parameter
count against the likelihood; BIC is the standard choice and deterministic for a seed.
At least 10 points per component are required, so k never exceeds ``N // 10``.

Start rule (:func:`choose_start`): the heaviest component (largest weight) whose mean the
gripper can reach; the caller decides reachability. Heaviest means the posture the user
spent most time in, so the one most likely comfortable to hold during dressing.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressing_sim.errors import ConfigError, DatasetError
from dressing_sim.io import save_figure, write_json_atomic

FloatArray = NDArray[np.float64]

#: Fewest points accepted per candidate component (and so in total).
MIN_POINTS_PER_COMPONENT = 10
#: EM restarts per k; the best likelihood is kept.
N_INIT = 3
_FORMAT = "dressing_sim.movement_space"
_VERSION = 1


@dataclass(frozen=True, eq=False)
class MovementSpace:
    """A fitted Gaussian mixture of hand positions."""

    weights: FloatArray
    """(k,) mixture weights, summing to 1."""
    means: FloatArray
    """(k, 3) component means (m, world)."""
    covariances: FloatArray
    """(k, 3, 3) component covariances (m^2)."""
    bic: dict[int, float]
    """BIC of every candidate k that was fitted (lower is better)."""
    n_points: int
    """Number of points the model was fitted to."""
    seed: int
    """Seed of the fit (the ``random_state`` of every GaussianMixture)."""

    @property
    def n_components(self) -> int:
        return int(self.weights.shape[0])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary; floats survive a JSON round trip exactly."""
        return {
            "format": _FORMAT,
            "version": _VERSION,
            "weights": self.weights.tolist(),
            "means": self.means.tolist(),
            "covariances": self.covariances.tolist(),
            "bic": {str(k): v for k, v in sorted(self.bic.items())},
            "n_points": self.n_points,
            "seed": self.seed,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> MovementSpace:
        """Inverse of :meth:`to_dict`.

        Raises:
            DatasetError: a field is missing or has the wrong shape or values.
        """
        try:
            if data.get("format") != _FORMAT or data.get("version") != _VERSION:
                raise ValueError(f"not a {_FORMAT} version {_VERSION} document")
            weights = np.asarray(data["weights"], dtype=np.float64)
            means = np.asarray(data["means"], dtype=np.float64)
            covs = np.asarray(data["covariances"], dtype=np.float64)
            bic = {int(k): float(v) for k, v in data["bic"].items()}
            n_points, seed = int(data["n_points"]), int(data["seed"])
        except (KeyError, TypeError, ValueError, AttributeError) as err:
            raise DatasetError(f"movement space: malformed: {err}") from None
        k = weights.shape[0] if weights.ndim == 1 else -1
        if k < 1 or means.shape != (k, 3) or covs.shape != (k, 3, 3):
            raise DatasetError(
                "movement space: weights (k,), means (k, 3) and covariances (k, 3, 3) "
                f"disagree: {weights.shape}, {means.shape}, {covs.shape}"
            )
        if not all(np.all(np.isfinite(a)) for a in (weights, means, covs)):
            raise DatasetError("movement space: non-finite parameters")
        if np.any(weights < 0.0) or abs(float(weights.sum()) - 1.0) > 1e-6:
            raise DatasetError(f"movement space: weights must be >= 0 and sum to 1; got {weights}")
        for c in covs:
            # What log_density factorises: symmetric and positive definite.
            if not np.allclose(c, c.T) or np.any(np.linalg.eigvalsh(c) <= 0.0):
                raise DatasetError(
                    "movement space: a covariance is not symmetric positive definite"
                )
        return cls(weights, means, covs, bic, n_points, seed)

    def save_json(self, path: str | os.PathLike[str]) -> None:
        """Write :meth:`to_dict` as JSON, atomically (temporary file, then rename)."""
        write_json_atomic(Path(path), self.to_dict())

    @classmethod
    def load_json(cls, path: str | os.PathLike[str]) -> MovementSpace:
        """Read a file written by :meth:`save_json`.

        Raises:
            DatasetError: missing, unreadable or malformed file.
        """
        try:
            with open(path) as fh:
                data = json.load(fh)
        except (OSError, json.JSONDecodeError) as err:
            raise DatasetError(f"movement space {str(path)!r}: cannot read: {err}") from None
        if not isinstance(data, dict):
            raise DatasetError(f"movement space {str(path)!r}: not a JSON object")
        return cls.from_dict(data)

    def log_density(self, points: ArrayLike) -> FloatArray:
        """Log probability density of the mixture at (M, 3) or (3,) points (log 1/m^3)."""
        x = np.atleast_2d(np.asarray(points, dtype=np.float64))
        if x.ndim != 2 or x.shape[1] != 3:
            raise ConfigError("points", f"must have shape (M, 3) or (3,); got {x.shape}")
        chol = np.linalg.cholesky(self.covariances)  # (k, 3, 3), lower
        diff = x[None, :, :] - self.means[:, None, :]  # (k, M, 3)
        # Solve L z = diff for each component: Mahalanobis distance = |z|^2.
        z = np.linalg.solve(chol[:, None, :, :], diff[..., None])[..., 0]
        maha = np.sum(z * z, axis=-1)  # (k, M)
        log_det = 2.0 * np.sum(np.log(np.diagonal(chol, axis1=1, axis2=2)), axis=1)  # (k,)
        log_comp = np.log(self.weights)[:, None] - 0.5 * (
            3.0 * math.log(2.0 * math.pi) + log_det[:, None] + maha
        )
        top = np.max(log_comp, axis=0)
        return np.asarray(top + np.log(np.sum(np.exp(log_comp - top), axis=0)))


def _check_points(points: ArrayLike) -> FloatArray:
    x = np.asarray(points, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 3:
        raise ConfigError("points", f"must have shape (N, 3); got {x.shape}")
    if x.shape[0] < MIN_POINTS_PER_COMPONENT:
        raise ConfigError(
            "points", f"needs at least {MIN_POINTS_PER_COMPONENT} hand positions; got {x.shape[0]}"
        )
    if not np.all(np.isfinite(x)):
        raise ConfigError("points", "contains non-finite values (NaN or Inf)")
    return x


def mixture_model(n_components: int, seed: int) -> Any:
    """The unfitted scikit-learn ``GaussianMixture`` that :func:`fit_movement_space` fits
    for ``n_components`` components."""
    from sklearn.mixture import GaussianMixture  # heavy import, only when fitting

    return GaussianMixture(
        n_components=n_components,
        covariance_type="full",
        n_init=N_INIT,
        random_state=seed,
        reg_covar=1e-6,  # m^2: keeps a flat cluster's covariance invertible (1 mm)
    )


def fit_movement_space(
    points: ArrayLike, *, max_components: int = 6, seed: int = 0
) -> MovementSpace:
    """Fit GMMs with k = 1..max_components to hand positions (N, 3) (m) and keep the lowest BIC.

    Raises:
        ConfigError: fewer than 10 points, non-finite values, a bad shape, or
            ``max_components`` / ``seed`` out of range.
    """
    from threadpoolctl import threadpool_limits

    x = _check_points(points)
    if isinstance(max_components, bool) or not isinstance(max_components, (int, np.integer)):
        raise ConfigError(
            "max_components", f"must be an integer in [1, 20]; got {max_components!r}"
        )
    if not 1 <= max_components <= 20:
        raise ConfigError(
            "max_components", f"must be an integer in [1, 20]; got {max_components!r}"
        )
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**32:
        raise ConfigError("seed", f"must be an integer in [0, 2**32); got {seed!r}")
    k_max = min(int(max_components), x.shape[0] // MIN_POINTS_PER_COMPONENT)

    best: Any = None
    bic: dict[int, float] = {}
    # One BLAS / OpenMP thread: on these tiny (N, 3) problems OpenBLAS's threads gain nothing,
    # and when another process holds the other core (`--jobs`) the fit took several times as
    # long (python -m dressing_sim.vision.bench --busy).
    with threadpool_limits(limits=1):
        for k in range(1, k_max + 1):
            gmm = mixture_model(k, int(seed))
            gmm.fit(x)
            bic[k] = float(gmm.bic(x))
            if best is None or bic[k] < bic[best.n_components]:
                best = gmm
    return MovementSpace(
        weights=np.asarray(best.weights_, dtype=np.float64).copy(),
        means=np.asarray(best.means_, dtype=np.float64).copy(),
        covariances=np.asarray(best.covariances_, dtype=np.float64).copy(),
        bic=bic,
        n_points=int(x.shape[0]),
        seed=int(seed),
    )


def choose_start(
    space: MovementSpace, reachable: Callable[[np.ndarray], bool]
) -> tuple[int, FloatArray]:
    """Starting dressing position: the heaviest component whose mean the gripper can reach.

    Components are tried by decreasing weight (ties by index); ``reachable`` gets a copy of
    each mean (m, world). Returns the component index and its mean.

    Raises:
        ConfigError: ("start_position") no component mean is reachable.
    """
    order = sorted(range(space.n_components), key=lambda i: (-float(space.weights[i]), i))
    for i in order:
        mean = space.means[i].copy()
        if bool(reachable(mean.copy())):
            return i, mean
    raise ConfigError(
        "start_position",
        f"none of the {space.n_components} movement-space means is reachable by the gripper; "
        "record a wider hand movement range or move the person closer",
    )


def _ellipse(cov2: FloatArray, scale: float, n: int = 64) -> FloatArray:
    # Points of the scale-sigma contour of a 2D Gaussian, relative to its mean.
    vals, vecs = np.linalg.eigh(cov2)
    t = np.linspace(0.0, 2.0 * math.pi, n)
    circle = np.stack([np.cos(t), np.sin(t)])
    return np.asarray((vecs @ (scale * np.sqrt(np.maximum(vals, 0.0))[:, None] * circle)).T)


def plot_movement_space(
    space: MovementSpace,
    points: ArrayLike,
    start: ArrayLike | None,
    path: str | os.PathLike[str],
) -> None:
    """Save a PNG with top (x-y) and side (x-z) views of the points, each component's
    2-sigma ellipse and weight, and the chosen start (None to omit it)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    x = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    fig = Figure(figsize=(10.0, 4.6))
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2)
    for ax, (a, b), title in zip(
        axes, ((0, 1), (0, 2)), ("top view (x-y)", "side view (x-z)"), strict=True
    ):
        ax.scatter(x[:, a], x[:, b], s=4, c="0.6", label="hand positions")
        for i in range(space.n_components):
            m = space.means[i]
            cov2 = space.covariances[i][np.ix_([a, b], [a, b])]
            ring = _ellipse(cov2, 2.0) + m[[a, b]]
            ax.plot(ring[:, 0], ring[:, 1], lw=1.5, label="2-sigma" if i == 0 else None)
            ax.plot(m[a], m[b], "k+", ms=8)
            ax.annotate(
                f"{i}: w={space.weights[i]:.2f}",
                (m[a], m[b]),
                fontsize=8,
                xytext=(4, 4),
                textcoords="offset points",
            )
        if start is not None:
            s = np.asarray(start, dtype=np.float64)
            ax.plot(s[a], s[b], "r*", ms=14, label="start")
        ax.set_xlabel("xyz"[a] + " (m)")
        ax.set_ylabel("xyz"[b] + " (m)")
        ax.set_title(title)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, lw=0.3)
    axes[0].legend(fontsize=8, loc="best")
    fig.suptitle(f"hand movement space: k={space.n_components} (BIC), {space.n_points} points")
    fig.tight_layout()
    save_figure(fig, path, dpi=100)
