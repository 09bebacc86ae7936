"""Was the hand in the armhole when the path started? Against whether the armhole ended on.

    .venv/bin/python experiments/armhole_start.py results/table2 [--short 0.03]

Every arm the optimiser ran records ``armhole_start`` (``dressing_sim.dressing.trial.
armhole_at_start``): once the approach has ended, how far the armhole centre is beyond the
hand along the approach (``to_hand``, m; negative when it is short of the hand, on the robot's
side), split into perception's part (``aim_to_hand``: the perceived hand, where the robot aims
the armhole, minus the hand) and the cloth's (``to_aim``: the armhole centre minus the aim),
and how far the armhole centre is from the hand across the approach (``across_hand``, m, at
least 0). This prints those arms sorted by ``to_hand`` with whether the armhole ended on, then
how many ended on among the arms whose armhole started more than ``--short`` short of the hand
and among the rest, and the median of each part for the arms that ended on and off.
docs/physics.md quotes these counts ("Where the armhole is lost").
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path
from typing import NamedTuple

from dressing_sim.dressing.experiment import read_run
from dressing_sim.errors import DressingSimError

PARTS = ("to_hand", "aim_to_hand", "to_aim", "across_hand")
UNSIGNED = {"across_hand"}
"""Parts that are distances, shown without a sign."""


class Start(NamedTuple):
    """One arm: where its armhole started and whether it ended on."""

    user: str
    seed: int
    side: str
    on: bool
    to_hand: float
    aim_to_hand: float
    to_aim: float
    across_hand: float | None
    """None in records from before the field."""


def starts(run: Path) -> list[Start]:
    """The arms of ``run`` that recorded ``armhole_start``, sorted by ``to_hand``."""
    out = []
    for record in read_run(run):
        for arm in record["arms"]:
            start = arm.get("armhole_start")
            if not start:
                continue
            out.append(
                Start(
                    user=str(record["user"]),
                    seed=int(record["seed"]),
                    side=str(arm["side"]),
                    on=bool(arm["jacket_on"]["on"]),
                    to_hand=float(start["to_hand"]),
                    aim_to_hand=float(start["aim_to_hand"]),
                    to_aim=float(start["to_aim"]),
                    across_hand=None if "across_hand" not in start else float(start["across_hand"]),
                )
            )
    return sorted(out, key=lambda s: (s.to_hand, s.user, s.seed, s.side))


def _cm(part: str, value: float | None) -> str:
    if value is None:
        return "-"
    return f"{100 * value:.1f}" if part in UNSIGNED else f"{100 * value:+.1f}"


def _median_cm(part: str, values: list[float | None]) -> str:
    known = [v for v in values if v is not None]
    return _cm(part, statistics.median(known)) if known else "-"


def summary(got: list[Start], short: float) -> str:
    """The split at ``short`` (m) and the medians of each part, on against off."""
    far = [s for s in got if s.to_hand < -short]
    near = [s for s in got if s.to_hand >= -short]
    lines = [
        f"{sum(s.on for s in got)} of {len(got)} armholes ended on",
        f"  started more than {100 * short:.1f} cm short of the hand: "
        f"{sum(s.on for s in far)} of {len(far)} on",
        f"  the rest: {sum(s.on for s in near)} of {len(near)} on",
        "  medians (cm)       to_hand  aim_to_hand  to_aim  across_hand",
    ]
    for label, group in (
        ("ended on", [s for s in got if s.on]),
        ("ended off", [s for s in got if not s.on]),
    ):
        cols = [_median_cm(k, [getattr(s, k) for s in group]) for k in PARTS]
        widths = (7, 11, 6, 11)
        cells = "  ".join(f"{c:>{w}}" for c, w in zip(cols, widths, strict=True))
        lines.append(f"  {label:<9} ({len(group):>2})  {cells}")
    return "\n".join(lines)


def table(got: list[Start]) -> str:
    rows = [
        "| user | seed | side | to_hand (cm) | aim_to_hand (cm) | to_aim (cm) "
        "| across_hand (cm) | on |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in got:
        cells = [s.user, str(s.seed), s.side, *(_cm(k, getattr(s, k)) for k in PARTS)]
        rows.append(f"| {' | '.join(cells)} | {'yes' if s.on else 'no'} |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders with trials.jsonl")
    parser.add_argument(
        "--short", type=float, default=0.03, help="split at this far short of the hand (m)"
    )
    args = parser.parse_args(argv)
    if not 0.0 <= args.short <= 0.5:
        parser.error(f"--short must be in 0-0.5 m, got {args.short}")
    for run in args.runs:
        try:
            got = starts(run)
        except DressingSimError as err:
            parser.exit(2, f"error: {err}\n")
        print(f"## {run}")
        if not got:
            print("no arm records armhole_start (records from before the field?)")
            continue
        print(table(got))
        print()
        print(summary(got, args.short))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
