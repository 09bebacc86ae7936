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


def cells(run: Path, side: str = "right") -> dict[Row, dict[str, Cell]]:
    """Every optimised ``side`` arm of ``run`` by (user, seed) and rule."""
    out: dict[Row, dict[str, Cell]] = {}
    for record in read_run(run):
        row = (str(record["user"]), int(record["seed"]))
        rule = str(record["optimiser"])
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


def columns(table: dict[Row, dict[str, Cell]]) -> list[str]:
    """The rules of ``table``: the built-in ones in their order, then the others."""
    met = list(dict.fromkeys(rule for row in table.values() for rule in row))
    return [r for r in RULES if r in met] + [r for r in met if r not in RULES]


def markdown(table: dict[Row, dict[str, Cell]]) -> str:
    """``table`` as markdown; the seed is shown only when the run has more than one."""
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
    """Per rule: arms whose error was lowered, arms that aborted, arms."""
    out = {}
    for rule in columns(table):
        mine = [row[rule] for row in table.values() if rule in row]
        aborted = sum(c.termination == "safety_abort" for c in mine)
        out[rule] = (sum(c.lowered for c in mine), aborted, len(mine))
    return out


def summary(runs: list[tuple[str, dict[str, float], dict[Row, dict[str, Cell]]]]) -> str:
    """One row per rule and rate, one figure per resistance test ("-" where no run has it).

    Runs of the same test are merged, so one rule per run (``dress``, or ``experiment
    --optimiser``) fills the same table as one comparison per test.

    Raises:
        DatasetError: two runs hold the same rule and rate under the same test.
    """
    found: dict[tuple[str, float | None], dict[str, tuple[int, int, int]]] = {}
    tests: dict[str, None] = {}
    for test, rate_of, table in runs:
        tests[test] = None
        for rule, figures in counts(table).items():
            cell = found.setdefault((rule, rate_of.get(rule)), {})
            if test in cell:
                raise DatasetError(
                    f"two runs hold {rule} at the same rate under the {test} test: "
                    "give them to separate commands"
                )
            cell[test] = figures
    names = " / ".join(tests)
    lines = [
        f"| rule and rate | lowered: {names} | aborts: {names} | arms |",
        "|---|---|---|---|",
    ]
    order = {r: i for i, r in enumerate(RULES)}
    for rule, rate in sorted(found, key=lambda k: (order.get(k[0], len(RULES)), k[1] or 0.0)):
        got = [found[(rule, rate)].get(test) for test in tests]
        figures = (" / ".join("-" if g is None else str(g[i]) for g in got) for i in range(3))
        label = rule if rate is None else f"{rule}, {rate:g}"
        lines.append(f"| {label} | " + " | ".join(figures) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, nargs="+", help="dress or experiment output folders")
    parser.add_argument("--side", choices=("right", "left"), default="right")
    args = parser.parse_args()
    runs = []
    for run in args.runs:
        try:
            table = cells(run, args.side)
        except DressingSimError as err:
            parser.exit(2, f"error: {err}\n")
        config = _config(run)
        runs.append((resistance_test(config), rates(config), table))
        print(f"{run} ({resistance_test(config)} test), {args.side} arm:\n\n{markdown(table)}\n")
    try:
        print(summary(runs))
    except DressingSimError as err:
        parser.exit(2, f"error: {err}\n")


if __name__ == "__main__":
    main()
