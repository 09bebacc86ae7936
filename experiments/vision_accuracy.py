"""The shipped forest's joint accuracy on held-out bodies (the README's vision accuracy table)

    .venv/bin/python experiments/vision_accuracy.py [--seeds 100 101] [--bodies 4] [--poses 5]

Simulates ``--bodies`` random bodies x ``--poses`` postures per seed (seeds the forest was not
trained on: it was trained on seed 0), twice: with the robot at its holding pose, and with the
robot's arms and the jacket moved over the person. Prints, per joint, the mean / max error of
the joints vision reports (cm) and the share it reports rather than calls occluded, and the
per-pixel accuracy of the body-part labels. :func:`dressing_sim.vision.evaluate` computes
them. About 30 s at the defaults.
"""

from __future__ import annotations

import argparse
import math
import sys

from dressing_sim._checks import integer
from dressing_sim.errors import ConfigError
from dressing_sim.vision import PoseEstimator, evaluate
from dressing_sim.vision.forest import make_training_set

COLUMNS = (
    ("robot at its holding pose", False),
    ("robot and jacket moved over the person", True),
)


def _percent(rate: float) -> str:
    # Half up, as the README's table is written: 21 of 40 is 53 %, where format() gives 52 %.
    return f"{math.floor(100 * rate + 0.5):d} %"


def _cell(row: dict[str, float]) -> str:
    if row["n"] == 0:
        return f"none seen, {_percent(row['detection_rate'])}"
    return f"{row['mean_cm']:.1f} / {row['max_cm']:.1f}, {_percent(row['detection_rate'])}"


def table(seeds: list[int], bodies: int, poses: int) -> list[str]:
    """The table's markdown lines and the per-pixel accuracy line."""
    estimator = PoseEstimator.load_or_train()
    results = []
    for _, occluders in COLUMNS:
        items = [
            it for s in seeds for it in make_training_set(s, bodies, poses, occluders=occluders)
        ]
        results.append(evaluate(estimator, [], items=items))
    lines = [
        "| joint | " + " | ".join(name for name, _ in COLUMNS) + " |",
        "|---" * (len(COLUMNS) + 1) + "|",
    ]
    for joint in ("hand", "elbow", "shoulder"):
        for side in ("right", "left"):
            key = f"{side}_{joint}"
            lines.append(f"| {side} {joint} | " + " | ".join(_cell(r[key]) for r in results) + " |")
    accuracy = ", ".join(f"{r['pixels']['accuracy']:.3f}" for r in results)
    lines.append(f"\nper-pixel accuracy (the two columns): {accuracy}")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[100, 101])
    parser.add_argument("--bodies", type=int, default=4, help="random bodies per seed")
    parser.add_argument("--poses", type=int, default=5, help="postures per body")
    args = parser.parse_args()
    try:
        for seed in args.seeds:
            integer("--seeds", seed, 1, 2**32 - 1, note="(seed 0 trained the shipped forest)")
        integer("--bodies", args.bodies, 1, 100)
        integer("--poses", args.poses, 1, 100)
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    n = len(args.seeds) * args.bodies * args.poses
    print(f"seeds {args.seeds}: {n} images per column (mean / max error cm, detection rate)\n")
    print("\n".join(table(args.seeds, args.bodies, args.poses)))


if __name__ == "__main__":
    main()
