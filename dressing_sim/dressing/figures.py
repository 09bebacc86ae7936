"""The paper's Fig. 3 in physics: each iteration's gripper path beside the ground truth.

Paths are drawn in the arm's own frame, so trials of different users read alike: ``along`` is
the horizontal distance from the hand's waypoint towards the shoulder's, ``across`` the
horizontal distance to its left, and ``height`` the vertical distance from the hand's
waypoint. The side view (along, height) shows what the force can see: a path below the arm
meets resistance, one above it does not (see the calibration curve). In each panel W0 is
dotted and the colours run from W1 (dark) to the arm's final path (yellow).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from dressing_sim.io import save_figure

_UP = np.array([0.0, 0.0, 1.0])


def arm_frame(truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Origin and rows (along, across, up) of the frame of a ground-truth path (hand first)."""
    truth = np.asarray(truth, dtype=float)
    origin = truth[0]
    run = truth[-1] - origin
    run[2] = 0.0
    norm = float(np.linalg.norm(run))
    along = run / norm if norm > 1e-9 else np.array([1.0, 0.0, 0.0])
    across = np.cross(_UP, along)
    return origin, np.stack([along, across, _UP])


def to_arm_frame(points: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """``points`` (N, 3) in the frame of :func:`arm_frame`: columns along, across, height (m)."""
    origin, rows = arm_frame(truth)
    return (np.asarray(points, dtype=float).reshape(-1, 3) - origin) @ rows.T


def natural_key(text: str) -> list[str | int]:
    """Sort key that puts random2 before random10."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", text)]


def _first_trials(records: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The lowest-numbered trial of each (user, optimiser), in user then optimiser order."""
    first: dict[tuple[str, str], dict[str, Any]] = {}
    for r in records:
        key = (r["user"], r["optimiser"])
        if key not in first or r["trial"] < first[key]["trial"]:
            first[key] = r
    return [first[k] for k in sorted(first, key=lambda k: (natural_key(k[0]), k[1]))]


def _moved(arm: dict[str, Any] | None) -> bool:
    return arm is not None and len(arm.get("paths", [])) > 1


def plot_path_iterations(records: Sequence[dict[str, Any]], path: Path) -> list[str]:
    """One row per (user, optimiser), its first trial; side and top views of each arm that
    ran an iteration in any row (the left arm is left out when no row dressed it). Returns
    the arms drawn."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    rows = _first_trials(records)
    sides = [
        s
        for s in ("right", "left")
        if any(_moved(a) for r in rows for a in r.get("arms", []) if a["side"] == s)
    ] or ["right"]
    fig, axes = plt.subplots(
        len(rows),
        2 * len(sides),
        figsize=(9.0 * len(sides), 3.0 * len(rows)),
        squeeze=False,
        constrained_layout=True,
    )
    cmap = plt.get_cmap("viridis")
    for i, record in enumerate(rows):
        arms = {a["side"]: a for a in record.get("arms", [])}
        for j, side in enumerate(sides):
            side_ax, top_ax = axes[i][2 * j], axes[i][2 * j + 1]
            arm = arms.get(side)
            title = f"{record['user']}, {record['optimiser']}, trial {record['trial']}, {side}"
            side_ax.set_title(f"{title}: side view", fontsize=8)
            top_ax.set_title("top view", fontsize=8)
            for ax, label in ((side_ax, "height (m)"), (top_ax, "across (m)")):
                ax.set_xlabel("along the arm (m)", fontsize=7)
                ax.set_ylabel(label, fontsize=7)
                ax.tick_params(labelsize=7)
            if arm is None or not arm.get("truth"):
                side_ax.text(0.5, 0.5, "no arm record", ha="center", transform=side_ax.transAxes)
                continue
            _draw_arm(side_ax, top_ax, arm, cmap)
            energies = ", ".join(f"{e:.1f}" for e in arm.get("energies", []))
            side_ax.text(
                0.02,
                0.96,
                f"{arm['termination']}; energy {energies or '-'} N",
                transform=side_ax.transAxes,
                fontsize=7,
                va="top",
            )
            if i == 0 and j == 0:
                top_ax.legend(fontsize=6, loc="upper left", ncol=4)
    save_figure(fig, path, dpi=80)
    return sides


def _layers(arm: dict[str, Any], cmap: Any) -> list[tuple[np.ndarray, dict[str, Any]]]:
    """What one arm's panels show, in the arm's frame: truth, each W^t, the resistances."""
    truth = np.asarray(arm["truth"], dtype=float)
    truth_style = {"color": "tab:green", "lw": 2.5, "alpha": 0.6, "label": "truth"}
    layers = [(to_arm_frame(truth, truth), truth_style)]
    paths = arm.get("paths", [])
    for k, p in enumerate(paths):
        colour = (
            {"color": "tab:blue", "ls": ":"} if k == 0 else {"color": cmap(k / (len(paths) - 1))}
        )
        style = {"marker": "o", "ms": 3, "lw": 1, "label": f"W{k}", **colour}
        layers.append((to_arm_frame(np.asarray(p), truth), style))
    dets = [d["point"] for d in arm.get("detections", [])]
    if dets:
        style = {"ls": "none", "marker": "x", "ms": 5, "color": "tab:red", "label": "resistance"}
        layers.append((to_arm_frame(np.asarray(dets), truth), style))
    return layers


def _draw_arm(side_ax: Any, top_ax: Any, arm: dict[str, Any], cmap: Any) -> None:
    layers = _layers(arm, cmap)
    every = np.vstack([q for q, _ in layers])
    for ax, col in ((side_ax, 2), (top_ax, 1)):
        for q, style in layers:
            ax.plot(q[:, 0], q[:, col], **style)
        ax.set_xlim(*_padded(every[:, 0]))
    # The side view is to scale; the top view spans at least +-0.1 m across, so a
    # centimetre's drift does not look like a swerve.
    side_ax.set_ylim(*_padded(every[:, 2]))
    side_ax.set_aspect("equal", adjustable="box")
    lo, hi = _padded(every[:, 1])
    top_ax.set_ylim(min(lo, -0.1), max(hi, 0.1))


def _padded(values: np.ndarray, pad: float = 0.05) -> tuple[float, float]:
    return float(values.min()) - pad, float(values.max()) + pad


__all__ = ["arm_frame", "natural_key", "plot_path_iterations", "to_arm_frame"]
