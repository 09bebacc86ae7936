"""How many of a run's path updates step towards the ground-truth path (for evaluation only).

    .venv/bin/python experiments/towards_truth.py results/table2 results/compare-low10

For every detection in every arm of ``trials.jsonl``: the step is the updated point minus the
detected point, the way back is the nearest point of the arm's ground-truth polyline minus the
detected point; the update steps towards the true path when cos(step, way back) > 0. The README
quotes these counts and the median cosine (What the physics does; From a perception error).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from dressing_sim.dressing.experiment import TRIALS_FILE, read_trials
from dressing_sim.synthetic.geometry import Polyline


def update_cosines(run: Path) -> list[float]:
    out = []
    for record in read_trials(run / TRIALS_FILE):
        for arm in record["arms"]:
            truth = Polyline(np.asarray(arm["truth"], dtype=float))
            for det in arm["detections"]:
                p = np.asarray(det["point"], dtype=float)
                step = np.asarray(det["updated_point"], dtype=float) - p
                back = truth.closest(p[None])[0][0] - p
                if np.linalg.norm(step) > 1e-12 and np.linalg.norm(back) > 1e-9:
                    out.append(float(step @ back / np.linalg.norm(step) / np.linalg.norm(back)))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, nargs="+", help="dress or experiment output folders")
    for run in parser.parse_args().runs:
        cos = np.array(update_cosines(run))
        if not len(cos):
            print(f"{run}: no updates")
            continue
        print(
            f"{run}: {len(cos)} updates, {int((cos > 0).sum())} towards the true path "
            f"({100 * np.mean(cos > 0):.0f}%), median cos {np.median(cos):.2f}"
        )


if __name__ == "__main__":
    main()
