"""How many of a run's path updates step towards the ground-truth path (for evaluation only).

    .venv/bin/python experiments/towards_truth.py results/table2 results/compare-low10

For every detection in every arm of ``trials.jsonl``: the step is the updated point minus the
detected point, the way back is the nearest point of the arm's ground-truth polyline minus the
detected point; the update steps towards the true path when cos(step, way back) > 0. A step
towards the path can still overshoot it, so each update is also judged by whether the updated
point ends closer to the path than the detected point was. Records with
``resistance_changes`` are also counted apart by whether the detection was on a rising or a
falling force, and a run of several update rules (``--compare-optimisers``) rule by rule;
``--arms`` adds a line per arm (user, trial, side). The
docs/physics.md quotes these counts and the median cosine (From a perception error).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from dressing_sim.dressing.experiment import read_run
from dressing_sim.errors import DressingSimError
from dressing_sim.synthetic.geometry import Polyline


class Update(NamedTuple):
    """One path update, judged against the arm's ground-truth path."""

    optimiser: str
    cos: float
    """Cosine between the step and the way back to the true path."""
    change: float | None
    """Windowed change F it was detected on, N (None in records before ``resistance_changes``)."""
    before: float
    """Distance from the detected point to the true path, m."""
    after: float
    """Distance from the updated point to the true path, m."""
    step: float
    """Length of the step, m."""
    arm: str = ""
    """Which arm: the user, the trial and the side."""


def updates(run: Path) -> list[Update]:
    """Every update of every arm in ``run``; a zero step or a point on the true path is skipped."""
    out = []
    for record in read_run(run):
        for arm in record["arms"]:
            label = (
                f"{record.get('user', '?')} trial {record.get('trial', '?')} {arm.get('side', '?')}"
            )
            truth = Polyline(np.asarray(arm["truth"], dtype=float))
            changes = arm.get("resistance_changes") or [None] * len(arm["detections"])
            for det, change in zip(arm["detections"], changes, strict=True):
                p = np.asarray(det["point"], dtype=float)
                q = np.asarray(det["updated_point"], dtype=float)
                step, back = q - p, truth.closest(p[None])[0][0] - p
                if np.linalg.norm(step) > 1e-12 and np.linalg.norm(back) > 1e-9:
                    after = float(np.linalg.norm(truth.closest(q[None])[0][0] - q))
                    out.append(
                        Update(
                            optimiser=str(record.get("optimiser", "")),
                            cos=float(step @ back / np.linalg.norm(step) / np.linalg.norm(back)),
                            change=change,
                            before=float(np.linalg.norm(back)),
                            after=after,
                            step=float(np.linalg.norm(step)),
                            arm=label,
                        )
                    )
    return out


def summary(what: str, got: list[Update]) -> str:
    """One line of counts over ``got`` (not empty)."""
    cos = np.array([u.cos for u in got])
    closer = np.array([u.after < u.before for u in got])
    return (
        f"{what}: {len(got)} updates, {int((cos > 0).sum())} towards the true path "
        f"({100 * np.mean(cos > 0):.0f}%), median cos {np.median(cos):.2f}; "
        f"{int(closer.sum())} end closer to it ({100 * np.mean(closer):.0f}%); "
        f"median step {100 * np.median([u.step for u in got]):.1f} cm "
        f"from {100 * np.median([u.before for u in got]):.1f} cm off"
    )


def _print(what: str, got: list[Update], indent: str = "") -> None:
    print(indent + summary(what, got))
    # A falling force's (Fx, Fy, Fz) points the other way, so its update is counted apart.
    keeps: tuple[tuple[str, Callable[[float], bool]], ...] = (
        ("rising", lambda c: c > 0),
        ("falling", lambda c: c < 0),
    )
    for sign, keep in keeps:
        part = [u for u in got if u.change is not None and keep(u.change)]
        if part:
            print(indent + "  " + summary(f"from a {sign} force", part))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, nargs="+", help="dress or experiment output folders")
    parser.add_argument("--arms", action="store_true", help="also a line per arm")
    args = parser.parse_args()
    for run in args.runs:
        try:
            got = updates(run)
        except DressingSimError as err:
            parser.exit(2, f"error: {err}\n")
        if not got:
            print(f"{run}: no updates")
            continue
        _print(str(run), got)
        rules = sorted({u.optimiser for u in got})
        if len(rules) > 1:
            for rule in rules:
                _print(rule, [u for u in got if u.optimiser == rule], indent="  ")
        if args.arms:
            # The same user, trial and side recur once per rule in a comparison run.
            for rule, arm in dict.fromkeys((u.optimiser, u.arm) for u in got):
                part = [u for u in got if (u.optimiser, u.arm) == (rule, arm)]
                print("  " + summary(f"{arm} ({rule})" if len(rules) > 1 else arm, part))


if __name__ == "__main__":
    main()
