"""``dressing-sim calibrate``: peak windowed wrist force against path offset, plotted."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from dressing_sim.errors import ConfigError, InvalidName
from dressing_sim.io import ensure_dir, save_figure, write_json_atomic
from dressing_sim.users import UserProfile

#: Offset directions in the robot base (world) frame, for the right arm.
DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "down": (0.0, 0.0, -1.0),
    "up": (0.0, 0.0, 1.0),
    "back": (-1.0, 0.0, 0.0),
    "out": (0.0, -1.0, 0.0),
}


def write_calibration(
    profile: UserProfile,
    offsets: Sequence[float],
    directions: Sequence[str],
    out: Path,
    *,
    jacket: str = "coarse",
    approach: float,
    approach_rise: float,
    seed: int,
    perception: str,
) -> str:
    """Run :func:`calibration_curve` per direction; write calibration.json and .png.

    ``out``/config.json (user, jacket, offsets, directions, the trial config, versions and
    the command line) is written once the input is checked, before anything runs.
    """
    from dressing_sim.dressing.calibrate import calibration_curve
    from dressing_sim.dressing.experiment import save_config
    from dressing_sim.dressing.trial import TrialConfig
    from dressing_sim.provenance import provenance

    if not directions:  # `--directions` with no values would run nothing
        raise ConfigError("directions", f"give at least one of: {', '.join(DIRECTIONS)}")
    for name in directions:
        if name not in DIRECTIONS:
            raise InvalidName("directions", name, DIRECTIONS)
    if not offsets:
        raise ConfigError("offsets", "give at least one offset")
    # Checks jacket, approach, approach_rise, seed and perception under the flags' names.
    config = TrialConfig(
        jacket=jacket,
        perception=perception,
        approach=approach,
        approach_rise=approach_rise,
        seed=seed,
    )
    out = ensure_dir(out)
    payload = {
        "user": profile.to_dict(),
        "jacket": jacket,
        "offsets": list(offsets),
        "directions": list(directions),
        "trial": config.to_dict(),
    }
    save_config(out, payload)
    curves: dict[str, list[dict[str, Any]]] = {}
    for name in directions:
        curves[name] = calibration_curve(
            profile, offsets, config, direction=np.array(DIRECTIONS[name])
        )
        write_json_atomic(
            out / "calibration.json",
            {"user": profile.name, "jacket": jacket, "curves": curves, **provenance()},
        )
    _plot(curves, config, out / "calibration.png", profile.name)
    lines = [
        f"calibration of {profile.name} ({jacket} jacket), right arm, ground-truth path offset,"
        f" from the start of seed {seed} ({perception} perception)"
    ]
    lines.append("| direction | " + " | ".join(f"{100 * o:.0f} cm" for o in offsets) + " |")
    lines.append("|---|" + "---|" * len(offsets))
    for name, rows in curves.items():
        cells = []
        for r in rows:
            mark = " (abort)" if r["status"].startswith("safety_abort") else ""
            cells.append(f"{r['peak_windowed']:.1f} / {r['peak_person']:.1f}{mark}")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines.append("cells: peak windowed wrist force |F| / peak force on the person (N)")
    # A path the armhole never went round says little about the premise: say which ended on.
    on = ", ".join(
        f"{name} {sum(bool(r['jacket_on']) for r in rows)} of {len(rows)}"
        for name, rows in curves.items()
    )
    lines.append(f"jacket on at the end of the run: {on}")
    lines.append("")
    lines.append("first detection: would Algorithm 1's step correct the offset?")
    lines.append("| direction | offset | corrective | along motion | cloth / robot on person (N) |")
    lines.append("|---|---|---|---|---|")
    for name, rows in curves.items():
        for r in rows:
            fd = r["first_detection"]
            if fd is None:
                continue
            src = fd["sources"]
            lines.append(
                f"| {name} | {100 * r['offset']:.0f} cm | {_fmt(fd['corrective'])} | "
                f"{_fmt(fd['along_motion'])} | {src['cloth']:.1f} / {src['robot']:.1f} |"
            )
    lines.append(
        "corrective: cos(update step, way back to the true path), > 0 corrects; along motion: "
        "cos(force, gripper motion), near 1 is drag"
    )
    lines.append(f"wrote {out}/config.json, calibration.json and calibration.png")
    return "\n".join(lines) + "\n"


def _fmt(value: float | None) -> str:
    return "-" if value is None else f"{value:+.2f}"


def _plot(curves: dict[str, list[dict[str, Any]]], config: Any, path: Path, user: str) -> None:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for name, rows in curves.items():
        x = [100 * r["offset"] for r in rows]
        ax.plot(x, [r["peak_windowed"] for r in rows], marker="o", label=f"{name}: wrist |F|")
        ax.plot(
            x, [r["peak_person"] for r in rows], marker="x", ls="--", label=f"{name}: on person"
        )
    ax.axhline(config.force.threshold, color="k", lw=0.8, label="tau_f")
    ax.axhline(config.safety.abort, color="r", lw=0.8, label="abort tier")
    ax.set_xlabel("path offset from the ground truth (cm)")
    ax.set_ylabel("peak force (N)")
    ax.set_title(f"{user}: force against offset", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=100)
