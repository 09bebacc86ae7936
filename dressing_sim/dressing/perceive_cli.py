"""``dressing-sim perceive``: write what vision sees of one user, before any dressing."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from dressing_sim.io import ensure_dir, save_figure, write_json_atomic
from dressing_sim.users import UserProfile


def _save_image(
    path: Path, image: np.ndarray, cmap: str, title: str, vmax: float | None = None
) -> None:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 4))
    shown = ax.imshow(image, cmap=cmap, vmin=0, vmax=vmax, interpolation="nearest")
    fig.colorbar(shown, ax=ax)
    ax.set_title(title, fontsize=9)
    ax.axis("off")
    fig.tight_layout()
    save_figure(fig, path, dpi=100)


def write_perception(profile: UserProfile, out: Path, *, seed: int, jacket: str) -> str:
    """Run perception for ``profile`` and write its files; return a text summary.

    ``out``/config.json (user, seed, jacket, the trial config perception runs with, versions
    and the command line) is written once the input is checked, before perception runs.
    """
    from dressing_sim.dressing.experiment import save_config
    from dressing_sim.dressing.perceive import perceive
    from dressing_sim.dressing.trial import TrialConfig, grip_offset
    from dressing_sim.scene.compose import SceneOptions, build_scene
    from dressing_sim.vision import PART_NAMES, label_frame
    from dressing_sim.vision.movement import plot_movement_space

    config = TrialConfig(seed=seed, jacket=jacket, perception="vision")  # checks seed, jacket
    options = SceneOptions(jacket=jacket)
    out = ensure_dir(out)
    payload = {
        "user": profile.to_dict(),
        "seed": seed,
        "jacket": jacket,
        "trial": config.to_dict(),
    }
    save_config(out, payload)
    scene = build_scene(profile.body, options)
    offset = grip_offset(scene)
    result = perceive(scene, profile, config, offset)
    lines = [f"perception of {profile.name} (seed {seed})"]
    summary: dict[str, Any] = {"user": profile.name, "seed": seed, "grip_offset": offset.tolist()}
    from dressing_sim.dressing.perceive import _Eyes

    eyes = _Eyes(scene, "vision")
    for side, view in result.views.items():
        frame = view["frame"]
        labels = eyes.estimator.forest.predict(frame)
        truth_labels = label_frame(scene.model, frame, scene.handles.human)
        np.save(out / f"{side}_depth.npy", frame.depth)
        _save_image(out / f"{side}_depth.png", frame.depth, "viridis", f"{side} start: depth (m)")
        _save_image(
            out / f"{side}_labels.png",
            labels,
            "tab20",
            f"{side} start: forest labels",
            len(PART_NAMES),
        )
        _save_image(
            out / f"{side}_labels_true.png",
            truth_labels,
            "tab20",
            "labels from geom ids",
            len(PART_NAMES),
        )
        result.spaces[side].save_json(out / f"{side}_movement_space.json")
        plot_movement_space(
            result.spaces[side],
            result.samples[side],
            view["start"],
            out / f"{side}_movement_space.png",
        )
        errors = {
            k: float(np.linalg.norm(view["detected"][k] - view["truth"][k])) for k in view["truth"]
        }
        summary[side] = {
            "detected": {k: v.tolist() for k, v in view["detected"].items()},
            "truth": {k: v.tolist() for k, v in view["truth"].items()},
            "error_m": errors,
            "confidence": view["estimate"].confidence[side],
            "occluded": view["estimate"].occluded,
            "initial_path": result.plans[side].initial_path.tolist(),
            "start_pose_rad": result.plans[side].start_pose,
            **result.summary[side],
        }
        errs = ", ".join(f"{k} {100 * v:.1f} cm" for k, v in errors.items())
        lines.append(
            f"{side}: {result.spaces[side].n_components} GMM components, start at "
            f"{np.round(view['start'], 3).tolist()}; joint errors {errs}"
        )
    write_json_atomic(out / "perception.json", summary)
    arms = ", ".join(result.views)
    lines.append(
        f"wrote {out}/config.json, perception.json, and per arm ({arms}) depth .npy/.png, "
        "labels, true labels and movement space .json/.png"
    )
    return "\n".join(lines) + "\n"
