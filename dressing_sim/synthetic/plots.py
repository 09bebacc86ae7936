"""Figures of the synthetic benchmark."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from dressing_sim.io import save_figure
from dressing_sim.optim.algorithm import OptimisationResult
from dressing_sim.synthetic.dataset import PathPair


def plot_iterations(
    examples: list[tuple[int, PathPair, OptimisationResult]], method: str, out: Path
) -> None:
    """A Fig. 2-like plot: initial (magenta), optimal (red), iterations (blue), final waypoints."""
    fig, axes = plt.subplots(1, len(examples), figsize=(6 * len(examples), 4.5), squeeze=False)
    for ax, (index, pair, result) in zip(axes[0], examples, strict=True):
        ax.plot(*pair.optimal.T, color="red", lw=2, label="optimal")
        ax.plot(*pair.initial.T, color="magenta", lw=2, ls="--", marker="o", label="initial")
        for k, path in enumerate(result.paths[1:], start=1):
            ax.plot(*path.T, color="tab:blue", lw=1, alpha=0.25 + 0.75 * k / len(result.paths))
        ax.plot(*result.final_path.T, "k.", ms=5, label="final waypoints")
        ax.set_title(
            f"pair {index}, {method}: {result.iterations} iterations, {result.termination}"
        )
        ax.set_aspect("equal")
        ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    save_figure(fig, out, dpi=120)


def plot_distributions(records: list[dict[str, Any]], out: Path) -> None:
    """Error and iteration distributions per method."""
    methods = list(dict.fromkeys(r["method"] for r in records))
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for ax, key, label in zip(
        axes,
        ("error", "mean_distance", "iterations"),
        ("error (sum of waypoint distances)", "mean distance per waypoint", "iterations"),
        strict=True,
    ):
        data = [np.array([r[key] for r in records if r["method"] == m]) for m in methods]
        ax.boxplot(data, tick_labels=methods)
        ax.set_title(label)
        if key != "iterations":
            ax.set_yscale("log")
    fig.tight_layout()
    save_figure(fig, out, dpi=120)
