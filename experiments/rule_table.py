"""Each rule's arm per user, and how many users each rule helped (evaluation only).

    .venv/bin/python experiments/rule_table.py results/compare-low10-{paper,rising,signed}-intel

Per run (a ``dress`` or ``experiment`` output folder) it prints a markdown table with a row per
user (and seed) and a column per rule. Each cell is the arm's termination, the iterations it
completed and its mean error per waypoint against the ground truth, W0 -> final (m). Then, per
rule and learning rate, a row with one figure per resistance test: the users whose error was
lowered (final below W0's) and the arms that aborted. The rates and the resistance test come
from the run's ``config.json``. docs/physics.md's per-rule tables ("Update rules from a
perception error the force can see", "The rate in SGD's own units") are this output.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any, NamedTuple

from dressing_sim.dressing.experiment import read_run
from dressing_sim.dressing.figures import natural_key
from dressing_sim.errors import DatasetError, DressingSimError

RULES = ("adam", "sgd", "momentum", "adagrad", "rmsprop")
"""Column order of the built-in rules; other rules follow in the order met."""

_SHORT = {"safety_abort": "abort"}


class Cell(NamedTuple):
    """One arm of one trial."""

    termination: str
    iterations: int
    """Iterations the arm completed (an aborted one not counted)."""
    initial: float
    """Mean error per waypoint of W0 against the ground-truth path, m."""
    final: float
    """The same for the final path, m."""

    def __str__(self) -> str:
        term = _SHORT.get(self.termination, self.termination)
        return f"{term} {self.iterations}: {self.initial:.3f} -> {self.final:.3f}"

    @property
    def lowered(self) -> bool:
        return self.final < self.initial


Row = tuple[str, int]
"""A trial's user and seed."""


def _config(run: Path) -> dict[str, Any]:
    path = run / "config.json"
    return json.loads(path.read_text()) if path.is_file() else {}


def resistance_test(config: dict[str, Any]) -> str:
    """The run's resistance test as docs/physics.md names it: paper, rising or signed."""
    force = config.get("trial", {}).get("force", {})
    detect, direction = force.get("detect", "both"), force.get("direction", "change")
    name = {"both": "paper"}.get(detect, str(detect))
    if direction == "change":
        return name
    return str(direction) if name == "paper" else f"{name}, {direction}"


def rates(config: dict[str, Any]) -> dict[str, float]:
    """Each rule's learning rate in the run (an ``experiment`` with one rule has none apart)."""
    trial = config.get("trial", {})
    out = dict(config.get("learning_rates", {}))
    if "optimiser" in trial and trial["optimiser"] not in out:
        out[trial["optimiser"]] = trial["learning_rate"]
    return out


def column(rule: str, rate: float | None) -> str:
    """A table column: the rule, and its learning rate where the run says it."""
    return rule if rate is None else f"{rule}, {rate:g}"


def cells(run: Path, side: str = "right") -> dict[Row, dict[str, Cell]]:
    """Every optimised ``side`` arm of ``run`` by (user, seed) and :func:`column`."""
    rate_of = rates(_config(run))
    out: dict[Row, dict[str, Cell]] = {}
    for record in read_run(run):
        row = (str(record["user"]), int(record["seed"]))
        rule = column(str(record["optimiser"]), rate_of.get(str(record["optimiser"])))
        for arm in record["arms"]:
            # As Table II counts arms: older records have no "optimised" field.
            if arm["side"] != side or not arm.get("optimised", arm["termination"] != "skipped"):
                continue
            if rule in out.get(row, {}):
                raise DatasetError(f"{run}: {row[0]} seed {row[1]} {rule} appears twice")
            out.setdefault(row, {})[rule] = Cell(
                termination=str(arm["termination"]),
                iterations=int(arm["iterations"]),
                initial=float(arm["error_initial"]["mean"]),
                final=float(arm["error_final"]["mean"]),
            )
    return out


def merge(tables: list[dict[Row, dict[str, Cell]]]) -> dict[Row, dict[str, Cell]]:
    """One table from runs of the same resistance test (one rule per run, say).

    Raises:
        DatasetError: two of them hold the same trial of the same rule and rate.
    """
    out: dict[Row, dict[str, Cell]] = {}
    for table in tables:
        for row, got in table.items():
            mine = out.setdefault(row, {})
            for rule, cell in got.items():
                if rule in mine:
                    raise DatasetError(
                        f"two runs of one resistance test hold {row[0]} seed {row[1]} {rule}: "
                        "give them to separate commands"
                    )
                mine[rule] = cell
    return out


def columns(*tables: dict[Row, dict[str, Cell]]) -> list[str]:
    """The columns of ``tables``: the built-in rules in their order, then the others as met;
    a rule's rates in increasing order."""
    met = dict.fromkeys(rule for table in tables for row in table.values() for rule in row)

    def order(name: str) -> tuple[int, float]:
        rule, _, rate = name.partition(", ")
        return (RULES.index(rule) if rule in RULES else len(RULES), float(rate or 0.0))

    return sorted(met, key=order)


def markdown(table: dict[Row, dict[str, Cell]]) -> str:
    """``table`` as markdown; the seed is shown only when the table has more than one."""
    rules = columns(table)
    several_seeds = len({seed for _, seed in table}) > 1
    lines = [
        "| user | " + " | ".join(rules) + " |",
        "|---|" + "---|" * len(rules),
    ]
    for user, seed in sorted(table, key=lambda row: (natural_key(row[0]), row[1])):
        got = table[(user, seed)]
        name = f"{user} seed {seed}" if several_seeds else user
        lines.append(
            f"| {name} | " + " | ".join(str(got[r]) if r in got else "" for r in rules) + " |"
        )
    return "\n".join(lines)


def counts(table: dict[Row, dict[str, Cell]]) -> dict[str, tuple[int, int, int]]:
    """Per column: arms whose error was lowered, arms that aborted, arms."""
    out = {}
    for rule in columns(table):
        mine = [row[rule] for row in table.values() if rule in row]
        aborted = sum(c.termination == "safety_abort" for c in mine)
        out[rule] = (sum(c.lowered for c in mine), aborted, len(mine))
    return out


def summary(by_test: dict[str, dict[Row, dict[str, Cell]]]) -> str:
    """One row per rule and rate, one figure per resistance test ("-" where it has none)."""
    found = {test: counts(table) for test, table in by_test.items()}
    names = " / ".join(by_test)
    lines = [
        f"| rule and rate | lowered: {names} | aborts: {names} | arms |",
        "|---|---|---|---|",
    ]
    for rule in columns(*by_test.values()):
        got = [found[test].get(rule) for test in by_test]
        figures = (" / ".join("-" if g is None else str(g[i]) for g in got) for i in range(3))
        lines.append(f"| {rule} | " + " | ".join(figures) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, nargs="+", help="dress or experiment output folders")
    parser.add_argument("--side", choices=("right", "left"), default="right")
    args = parser.parse_args()
    runs: dict[str, list[Path]] = {}
    tables: dict[str, list[dict[Row, dict[str, Cell]]]] = {}
    try:
        for run in args.runs:
            test = resistance_test(_config(run))
            runs.setdefault(test, []).append(run)
            tables.setdefault(test, []).append(cells(run, args.side))
        by_test = {test: merge(got) for test, got in tables.items()}
    except DressingSimError as err:
        parser.exit(2, f"error: {err}\n")
    for test, table in by_test.items():
        folders = ", ".join(map(str, runs[test]))
        print(f"{test} test, {args.side} arm ({folders}):\n\n{markdown(table)}\n")
    print(summary(by_test))


if __name__ == "__main__":
    main()
