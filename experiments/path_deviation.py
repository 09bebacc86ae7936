"""How far whole paths lie from the ground-truth path, not only their waypoints (evaluation only).

    .venv/bin/python experiments/path_deviation.py results/table2 results/compare-low10

The paper's error sums distances over the final waypoints, and every detection adds one, so
it mixes how far the path is with how many points it has. This samples each path every
``--spacing`` (1 cm) along its length and takes the mean distance of the samples to the arm's
ground-truth polyline, for W0 and for the final path. Only arms whose path changed are
counted; per run and optimiser it prints how many moved closer and the medians (m). The
docs/physics.md quotes these figures beside the per-waypoint ones (From a perception
error).

With ``--w0`` it prints instead, per user over every right arm, how far W0 lies from the
true path along its length (mean and largest distance) beside vision's landmark errors: the
first includes the arm's own motion during dressing, which the landmarks, seen at the start
pose, cannot show.
"""

from __future__ import annotations

import argparse
import itertools
from collections import defaultdict
from pathlib import Path

import numpy as np

from dressing_sim._checks import real
from dressing_sim.dressing.experiment import read_run
from dressing_sim.errors import DressingSimError
from dressing_sim.synthetic.geometry import distances_to_polyline, straight_line_plan


def sample_polyline(points: np.ndarray, spacing: float) -> np.ndarray:
    """Points along the polyline ``points`` (n, 3), at most ``spacing`` apart, ends included."""
    legs = [straight_line_plan(a, b, spacing) for a, b in itertools.pairwise(points)]
    return np.vstack([points[:1], *legs])


def mean_deviation(path: np.ndarray, truth: np.ndarray, spacing: float) -> float:
    """Mean distance (m) of ``path``, sampled every ``spacing`` along it, to ``truth``."""
    return float(distances_to_polyline(sample_polyline(path, spacing), truth).mean())


def deviations(
    run: Path, spacing: float, show_arms: bool = False
) -> dict[str, list[tuple[float, float]]]:
    """Per optimiser: (W0, final) mean deviation of every arm whose path changed; with
    ``show_arms`` each such arm is printed beside the paper's per-waypoint error."""
    out: dict[str, list[tuple[float, float]]] = defaultdict(list)
    for record in read_run(run):
        for arm in record["arms"]:
            initial = np.asarray(arm["initial_path"], dtype=float)
            final = np.asarray(arm["final_path"], dtype=float)
            if initial.shape == final.shape and np.array_equal(initial, final):
                continue
            truth = np.asarray(arm["truth"], dtype=float)
            pair = (mean_deviation(initial, truth, spacing), mean_deviation(final, truth, spacing))
            out[record["optimiser"]].append(pair)
            if show_arms:
                print(
                    f"  {record['user']} seed {record['seed']} {arm['side']} "
                    f"{record['optimiser']} ({arm['termination']}): along the path "
                    f"{pair[0]:.3f} -> {pair[1]:.3f} m; per waypoint "
                    f"{arm['error_initial']['mean']:.3f} -> {arm['error_final']['mean']:.3f} m"
                )
    return out


def w0_by_user(run: Path, spacing: float) -> None:
    """Print, per user, W0's distance to the true path and vision's landmark errors (m)."""
    rows: dict[str, list[list[float]]] = defaultdict(list)
    for record in read_run(run):
        arm = next((a for a in record["arms"] if a["side"] == "right"), None)
        if arm is None:  # a trial that failed before dressing has no arms
            continue
        truth = np.asarray(arm["truth"], dtype=float)
        w0 = np.asarray(arm["initial_path"], dtype=float)
        d = distances_to_polyline(sample_polyline(w0, spacing), truth)
        seen = record.get("perception", {}).get("right", {}).get("joint_error", {})
        lm = [seen.get(k, np.nan) for k in ("hand", "elbow", "shoulder")]
        rows[record["user"]].append([float(d.mean()), float(d.max()), *lm])
    for user, values in sorted(rows.items()):
        v = np.array(values, dtype=float).mean(axis=0)
        print(
            f"{run} {user} ({len(values)} arms): W0 from the true path {v[0]:.3f} m on average, "
            f"{v[1]:.3f} m at most; landmark errors hand {v[2]:.3f}, elbow {v[3]:.3f}, "
            f"shoulder {v[4]:.3f} m"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, nargs="+", help="dress or experiment output folders")
    parser.add_argument("--spacing", type=float, default=0.01, help="sample spacing (m)")
    parser.add_argument("--arms", action="store_true", help="print every changed arm too")
    parser.add_argument("--w0", action="store_true", help="W0 against the truth, per user")
    args = parser.parse_args()
    try:
        real("--spacing", args.spacing, 0.0, unit="m", lo_open=True)
        for run in args.runs:
            report(run, args.spacing, w0=args.w0, arms=args.arms)
    except DressingSimError as err:
        parser.exit(2, f"error: {err}\n")


def report(run: Path, spacing: float, *, w0: bool, arms: bool) -> None:
    """Print one run's figures: W0 per user with ``w0``, else the changed paths per rule."""
    if w0:
        w0_by_user(run, spacing)
        return
    per_rule = deviations(run, spacing, arms)
    if not per_rule:
        print(f"{run}: no path changed")
        return
    for rule, pairs in sorted(per_rule.items()):
        d = np.array(pairs)
        closer = int((d[:, 1] < d[:, 0]).sum())
        print(
            f"{run} {rule}: {len(d)} paths changed, {closer} closer along their length; "
            f"median mean deviation {np.median(d[:, 0]):.3f} -> {np.median(d[:, 1]):.3f} m"
        )


if __name__ == "__main__":
    main()
