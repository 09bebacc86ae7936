"""How many of a run's path updates step towards the ground-truth path (for evaluation only).

    .venv/bin/python experiments/towards_truth.py results/table2 results/compare-low10

For every detection in every arm of ``trials.jsonl``: the step is the updated point minus the
detected point, the way back is the nearest point of the arm's ground-truth polyline minus the
detected point; the update steps towards the true path when cos(step, way back) > 0. Records
with ``resistance_changes`` are also counted apart by whether the detection was on a rising or
a falling force. The README quotes these counts and the median cosine (What the physics does;
From a perception error).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from dressing_sim.dressing.experiment import TRIALS_FILE, read_trials
from dressing_sim.synthetic.geometry import Polyline


def updates(run: Path) -> list[tuple[float, float | None]]:
    """Per update: its cosine with the way back to the true path, and the windowed change the
    detection was made on (None in records from before ``resistance_changes``)."""
    out = []
    for record in read_trials(run / TRIALS_FILE):
        for arm in record["arms"]:
            truth = Polyline(np.asarray(arm["truth"], dtype=float))
            changes = arm.get("resistance_changes") or [None] * len(arm["detections"])
            for det, change in zip(arm["detections"], changes, strict=True):
                p = np.asarray(det["point"], dtype=float)
                step = np.asarray(det["updated_point"], dtype=float) - p
                back = truth.closest(p[None])[0][0] - p
                if np.linalg.norm(step) > 1e-12 and np.linalg.norm(back) > 1e-9:
                    cos = float(step @ back / np.linalg.norm(step) / np.linalg.norm(back))
                    out.append((cos, change))
    return out


def _line(what: str, cos: np.ndarray) -> str:
    return (
        f"{what}: {len(cos)} updates, {int((cos > 0).sum())} towards the true path "
        f"({100 * np.mean(cos > 0):.0f}%), median cos {np.median(cos):.2f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, nargs="+", help="dress or experiment output folders")
    for run in parser.parse_args().runs:
        got = updates(run)
        if not got:
            print(f"{run}: no updates")
            continue
        print(_line(str(run), np.array([cos for cos, _ in got])))
        # A falling force's (Fx, Fy, Fz) points the other way, so its update is counted apart.
        for what, keep in (("rising", lambda c: c > 0), ("falling", lambda c: c < 0)):
            cos = np.array([cos for cos, change in got if change is not None and keep(change)])
            if len(cos):
                print("  " + _line(f"from a {what} force", cos))


if __name__ == "__main__":
    main()
