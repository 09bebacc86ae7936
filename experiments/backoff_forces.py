"""What backing off after a safety abort did to the force on the person.

    .venv/bin/python experiments/backoff_forces.py results/compare-low10-{paper,rising,signed}-intel

For every arm of ``trials.jsonl`` that ended in ``safety_abort``: the largest force on the
person at the tick that aborted (from the message) and the largest while the gripper then
backed off 5 cm along the path (``peak_person_backoff``, or the message in records from before
that field). It prints how many aborts there were, in how many backing off pressed harder than
the abort did, and in how many it stayed above the abort tier. Records with ``backoff`` also
say where the retreat ended: the force on the person at its last tick, how far the gripper
moved, and how much of the contact force on the person came from the robot and how much from
the cloth. Over several runs it prints the counts over their distinct aborts too.
docs/physics.md quotes these counts ("Backing off after an abort").
"""

from __future__ import annotations

import argparse
import re
import statistics
from pathlib import Path
from typing import Any, NamedTuple

from dressing_sim.dressing.experiment import read_run
from dressing_sim.errors import DressingSimError

_AT = re.compile(r"largest force on the person ([0-9.]+) N \((\w+)\)")
_BACK = re.compile(r"backing off, the force on the person peaked at ([0-9.]+) N \((\w+)\)")


class Abort(NamedTuple):
    """One aborted arm."""

    user: str
    optimiser: str
    at_abort: float
    """Largest force on the person at the tick that aborted, N (one decimal, from the message)."""
    part: str
    backing_off: float | None
    """Largest force on the person while backing off, N: 0 when the gripper had not moved,
    None in records from before the back-off was reported."""
    backing_off_part: str
    retreat: dict[str, Any] | None = None
    """The record's ``backoff`` (where the retreat ended, how far the gripper moved, what
    touched the person); None in records from before it."""

    @property
    def at_end(self) -> float | None:
        """Largest force on the person at the retreat's last tick, N."""
        if not self.retreat:
            return None
        return max(self.retreat["person_end"].values(), default=0.0)


def _backing_off(arm: dict[str, Any]) -> tuple[float | None, str]:
    if "peak_person_backoff" in arm:
        felt = arm["peak_person_backoff"]
        if not felt:
            return 0.0, ""
        part = max(felt, key=lambda k: felt[k])
        return float(felt[part]), part
    found = _BACK.search(arm["message"])
    return (float(found.group(1)), found.group(2)) if found else (None, "")


def aborts(run: Path) -> list[Abort]:
    """Every aborted arm of ``run`` whose message names the force on the person."""
    out = []
    for record in read_run(run):
        for arm in record["arms"]:
            at = _AT.search(arm.get("message", ""))
            if arm["termination"] != "safety_abort" or at is None:
                continue
            back, back_part = _backing_off(arm)
            out.append(
                Abort(
                    user=str(record.get("user", "")),
                    optimiser=str(record.get("optimiser", "")),
                    at_abort=float(at.group(1)),
                    part=at.group(2),
                    backing_off=back,
                    backing_off_part=back_part,
                    retreat=arm.get("backoff") or None,
                )
            )
    return out


def distinct(got: list[Abort]) -> list[Abort]:
    """``got`` without repeats, by user and the forces at the abort and while backing off.

    Labels do not tell trials apart: an arm that aborts before its first resistance does the
    same under every resistance test, and one that aborts before its second update does the
    same under rules whose first step is the same (Adam and Adagrad step the learning rate per
    axis, SGD and momentum the rate times the force). Of two copies the one with ``retreat``
    is kept."""
    seen: dict[tuple[object, ...], Abort] = {}
    for a in got:
        back = None if a.backing_off is None else round(a.backing_off, 1)
        key = (a.user, a.at_abort, a.part, back, a.backing_off_part)
        if key not in seen or (a.retreat and not seen[key].retreat):
            seen[key] = a
    return list(seen.values())


def summary(got: list[Abort], abort_tier: float) -> str:
    """The counts over ``got`` (not empty), one line each."""
    known = [(a, a.backing_off) for a in got if a.backing_off is not None]
    lines = [
        f"{len(got)} aborts, a median {statistics.median(a.at_abort for a in got):.1f} N "
        "on the person at the abort"
    ]
    if len(known) < len(got):
        lines.append(f"  {len(got) - len(known)} from before the back-off was recorded")
    if known:
        back = [b for _, b in known]
        # The message rounds the abort's force to 0.1 N: compare at that resolution.
        harder = sorted(r for a, b in known if (r := round(b, 1) - a.at_abort) > 0)
        lines += [
            f"  backing off: a median {statistics.median(back):.1f} N, at most {max(back):.1f} N",
            f"  harder than at the abort in {len(harder)} of {len(known)}"
            + (f" (by {', '.join(f'{r:.1f}' for r in harder)} N)" if harder else ""),
            f"  above the abort tier ({abort_tier:g} N) in {sum(b > abort_tier for b in back)}",
            f"  on the part that aborted in {sum(a.backing_off_part == a.part for a, _ in known)}",
        ]
    return "\n".join(lines + _retreat_lines(got, abort_tier))


def _retreat_lines(got: list[Abort], abort_tier: float) -> list[str]:
    """Where the retreats ended: the largest force is over the retreat's first tick too, one
    tick after the abort, so only the last tick and the gripper's travel show relief."""
    ends = [(a, a.at_end, a.retreat) for a in got if a.retreat and a.at_end is not None]
    if not ends:
        return []
    at_end = [e for _, e, _ in ends]
    travel = [r["travel"] * 100 for _, _, r in ends]
    commanded = [r["commanded"] * 100 for _, _, r in ends]
    lines = [
        f"  at the retreat's last tick ({len(ends)} recorded): a median"
        f" {statistics.median(at_end):.1f} N, {min(at_end):.1f}-{max(at_end):.1f} N",
        f"    lower than at the abort in {sum(round(e, 1) < a.at_abort for a, e, _ in ends)},"
        f" still above the abort tier in {sum(e > abort_tier for e in at_end)}",
        f"    the gripper moved a median {statistics.median(travel):.1f} cm"
        f" ({min(travel):.1f}-{max(travel):.1f}) of the {statistics.median(commanded):.1f} cm"
        " commanded",
    ]
    lagged = [r for _, _, r in ends if "lag_start" in r]
    if lagged:
        start = [r["lag_start"] * 100 for r in lagged]
        end = [r["lag_end"] * 100 for r in lagged]
        lines.append(
            f"    it lagged its target by a median {statistics.median(start):.1f} cm"
            f" ({min(start):.1f}-{max(start):.1f}) at the abort,"
            f" {statistics.median(end):.1f} cm at the last tick"
        )
    counted = [r for _, _, r in ends if "above_abort" in r]
    if counted:
        above = [r["above_abort"] for r in counted]
        ticks = [r["ticks"] for r in counted]
        lines.append(
            f"    ticks above the abort tier: some in {sum(a > 0 for a in above)};"
            f" at most {max(above)} of {ticks[above.index(max(above))]},"
            f" {sum(above)} of {sum(ticks)} in all"
        )
    for key, when in (("sources_start", "at the abort"), ("sources_end", "at the last tick")):
        robot = [r[key]["robot"] for _, _, r in ends]
        cloth = [r[key]["cloth"] for _, _, r in ends]
        more = sum(r[key]["robot"] > r[key]["cloth"] for _, _, r in ends)
        lines.append(
            f"    {when}, normal force on the person from the robot a median"
            f" {statistics.median(robot):.1f} N, from the cloth {statistics.median(cloth):.1f} N;"
            f" the robot's the larger in {more}"
        )
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, nargs="+", help="dress or experiment output folders")
    parser.add_argument("--abort", type=float, default=35.0, help="the abort tier (N)")
    args = parser.parse_args()
    everything: list[Abort] = []
    for run in args.runs:
        try:
            got = aborts(run)
        except DressingSimError as err:
            parser.exit(2, f"error: {err}\n")
        everything += got
        print(f"{run}: " + (summary(got, args.abort) if got else "no aborts"))
    if len(args.runs) > 1 and everything:
        print("all runs: " + summary(distinct(everything), args.abort))


if __name__ == "__main__":
    main()
