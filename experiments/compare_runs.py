"""What changed, arm by arm, between two runs of the same trials (evaluation only).

    .venv/bin/python experiments/compare_runs.py results/table2 --against results/table2-low2mm

Each side may be several folders (a run split over processes). Trials are paired by user,
seed and optimiser (a trial on one side only is counted, not compared). Per side it prints the
counts that Table II's prose quotes: armholes on, arms that met resistance (a detection above
tau_f, aborted iterations included) and safety aborts; then, over the pairs, how many arms
changed each of them, and each changed arm with both values. A model change is worth reporting
only when it moves these counts by more than a millimetre's change of W0 does (docs/physics.md,
"How fragile these counts are").
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dressing_sim.dressing.experiment import read_run
from dressing_sim.errors import DatasetError, DressingSimError


@dataclass(frozen=True, kw_only=True)
class ArmOutcome:
    """What Table II's prose counts for one arm."""

    on: bool
    """The armhole encircles the upper arm near the shoulder at the end of the trial."""
    resisted: bool
    """Some detection above tau_f, in a finished or an aborted iteration."""
    termination: str
    """converged, t_max, safety_abort, unstable, unreachable or not attempted."""


def outcomes(*runs: Path) -> dict[tuple[str, int, str, str], ArmOutcome]:
    """Every arm of the runs by (user, seed, optimiser, side)."""
    out: dict[tuple[str, int, str, str], ArmOutcome] = {}
    records = [(run, r) for run in runs for r in read_run(run)]
    for run, record in records:
        ends: dict[str, Any] = record.get("jacket_on_end", {})
        for arm in record["arms"]:
            key = (record["user"], int(record["seed"]), record["optimiser"], arm["side"])
            if key in out:
                raise DatasetError(f"{run}: {key} appears twice on one side")
            out[key] = ArmOutcome(
                on=bool(ends.get(arm["side"], {}).get("on", False)),
                resisted=bool(arm["detections"]),
                termination=str(arm["termination"]),
            )
    return out


def counts(arms: dict[tuple[str, int, str, str], ArmOutcome], side: str = "right") -> str:
    mine = [a for k, a in arms.items() if k[3] == side]
    on = sum(a.on for a in mine)
    resisted = sum(a.resisted for a in mine)
    aborts = sum(a.termination == "safety_abort" for a in mine)
    return (
        f"{len(mine)} {side} arms: armhole on {on}, met resistance {resisted}, "
        f"safety aborts {aborts}"
    )


def changes(
    a: dict[tuple[str, int, str, str], ArmOutcome],
    b: dict[tuple[str, int, str, str], ArmOutcome],
) -> dict[str, list[tuple[tuple[str, int, str, str], Any, Any]]]:
    """Per outcome field, the paired arms where it differs, with both values."""
    diff: dict[str, list[tuple[tuple[str, int, str, str], Any, Any]]] = {
        "on": [],
        "resisted": [],
        "termination": [],
    }
    for key in sorted(a.keys() & b.keys()):
        for field, values in diff.items():
            x, y = getattr(a[key], field), getattr(b[key], field)
            if x != y:
                values.append((key, x, y))
    return diff


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", type=Path, nargs="+", help="dress or experiment output folders")
    parser.add_argument(
        "--against", type=Path, nargs="+", required=True, help="folders with the same trials"
    )
    parser.add_argument("--side", choices=("right", "left"), default="right")
    args = parser.parse_args()
    try:
        a, b = outcomes(*args.a), outcomes(*args.against)
    except DressingSimError as err:
        parser.exit(2, f"error: {err}\n")
    print(f"{' + '.join(map(str, args.a))}: {counts(a, args.side)}")
    print(f"{' + '.join(map(str, args.against))}: {counts(b, args.side)}")
    paired = {k for k in a.keys() & b.keys() if k[3] == args.side}
    print(f"paired {args.side} arms: {len(paired)}")
    for field, values in changes(a, b).items():
        mine = [v for v in values if v[0][3] == args.side]
        print(f"  {field} differs for {len(mine)}")
        for (user, seed, rule, _), x, y in mine:
            print(f"    {user} seed {seed} {rule}: {x} -> {y}")


if __name__ == "__main__":
    main()
