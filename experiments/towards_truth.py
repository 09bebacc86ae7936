"""How many of a run's path updates step towards the ground-truth path (for evaluation only).

    .venv/bin/python experiments/towards_truth.py results/table2 results/compare-low10

For every detection in every arm of ``trials.jsonl``: the step is the updated point minus the
detected point, the way back is the nearest point of the arm's ground-truth polyline minus the
detected point; the update steps towards the true path when cos(step, way back) > 0. A step
towards the path can still overshoot it, so each update is also judged by whether the updated
point ends closer to the path than the detected point was. A resistance felt at the fixed
final waypoint moves nothing (Algorithm 1 keeps the path's ends), so it is left out and
counted apart: with ``--resistance-point gripper`` its "updated minus detected point" is only
how far the gripper trailed that waypoint. Records with
``resistance_changes`` are also counted apart by whether the detection was on a rising or a
falling force, and a run of several update rules (``--compare-optimisers``) rule by rule;
``--arms`` adds a line per arm (user, trial, side).

``--why`` says why each step away goes away. It replays every arm's rule (its learning rate
from the run's ``config.json``) over the recorded forces, checks that the replay gives the
recorded updated points bit for bit, and sorts the steps away by the first of: the force
points away (a step straight against it, -g, would go away too), the rule's first step
turns it (the step the rule takes from a fresh state at t = 1 goes away: for Adam, Adagrad
and RMSProp a step along sign(-g) per axis), or the rule's state from earlier iterations
turns it. SGD's and momentum's first steps are along -g, so theirs never turn it.
docs/physics.md quotes these counts and the median cosine (From a perception error).
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from dressing_sim.dressing.experiment import read_run
from dressing_sim.errors import DatasetError, DressingSimError
from dressing_sim.optim.algorithm import moves_waypoint
from dressing_sim.optim.rules import State, UpdateRule, make_rule, mean_state
from dressing_sim.synthetic.geometry import Polyline

#: Why a step goes away from the true path (``--why``), in the order they are tested.
WHY = ("the force points away", "the rule's first step turns it", "the rule's state turns it")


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
    why: str | None = None
    """For a step away under ``--why``: one of ``WHY``."""


def _rule_for(run: Path) -> Callable[[str], UpdateRule]:
    """Each rule of ``run`` by name, at the learning rate its trials ran with."""
    path = run / "config.json"
    if not path.is_file():
        raise DatasetError(f"{run}: no config.json, so the rules' learning rates are unknown")
    config = json.loads(path.read_text())
    rates = config.get("learning_rates") or {}
    built: dict[str, UpdateRule] = {}

    def rule(name: str) -> UpdateRule:
        if name not in built:
            rate = rates.get(name, config["trial"]["learning_rate"])
            built[name] = make_rule(name, learning_rate=float(rate))
        return built[name]

    return rule


def _replay(arm: dict[str, Any], rule: UpdateRule) -> list[np.ndarray]:
    """The rule's step at each detection of ``arm`` from a fresh state at t = 1, after
    checking that the rule replays the recorded updates bit for bit."""
    dim = len(arm["truth"][0])
    state: State = rule.init_state(dim)
    states: list[State] = []
    iteration = 1
    fresh = []
    for det in arm["detections"]:
        if det["iteration"] != iteration:
            state, states, iteration = mean_state(states, state), [], det["iteration"]
        g = np.asarray(det["force"], dtype=float)
        delta, after = rule.step(state, g, det["iteration"])
        states.append(after)
        fresh.append(-rule.step(rule.init_state(dim), g, 1)[0])
        previous = np.asarray(arm["paths"][det["iteration"] - 1], dtype=float)
        point = np.asarray(det["point"], dtype=float)
        moved = np.asarray(det["updated_point"], dtype=float)
        if moves_waypoint(det["segment"], moved, previous) and not np.array_equal(
            point - delta, moved
        ):
            raise DatasetError(
                f"{rule.name} does not replay iteration {det['iteration']}'s update at "
                f"{point.tolist()} (off by {float(np.abs(point - delta - moved).max()):.3g} m)"
            )
    return fresh


def updates(run: Path, *, why: bool = False) -> tuple[list[Update], int]:
    """Every update of every arm in ``run``, and how many resistances at the fixed final
    waypoint were left out; a zero step or a point on the true path is skipped."""
    out, at_end = [], 0
    rule_for = _rule_for(run) if why else None
    for record in read_run(run):
        optimiser = str(record.get("optimiser", ""))
        for arm in record["arms"]:
            label = (
                f"{record.get('user', '?')} trial {record.get('trial', '?')} {arm.get('side', '?')}"
            )
            truth = Polyline(np.asarray(arm["truth"], dtype=float))
            changes = arm.get("resistance_changes") or [None] * len(arm["detections"])
            fresh: list[np.ndarray | None] = (
                list(_replay(arm, rule_for(optimiser)))
                if rule_for
                else [None] * len(arm["detections"])
            )
            for det, change, first in zip(arm["detections"], changes, fresh, strict=True):
                p = np.asarray(det["point"], dtype=float)
                q = np.asarray(det["updated_point"], dtype=float)
                if not moves_waypoint(det["segment"], q, arm["paths"][det["iteration"] - 1]):
                    at_end += 1
                    continue
                step, back = q - p, truth.closest(p[None])[0][0] - p
                if np.linalg.norm(step) > 1e-12 and np.linalg.norm(back) > 1e-9:
                    after = float(np.linalg.norm(truth.closest(q[None])[0][0] - q))
                    cos = float(step @ back / np.linalg.norm(step) / np.linalg.norm(back))
                    reason = None
                    if first is not None and cos <= 0.0:
                        g = np.asarray(det["force"], dtype=float)
                        if -g @ back <= 0.0:
                            reason = WHY[0]
                        elif first @ back <= 0.0:
                            reason = WHY[1]
                        else:
                            reason = WHY[2]
                    out.append(
                        Update(
                            optimiser=optimiser,
                            cos=cos,
                            change=change,
                            before=float(np.linalg.norm(back)),
                            after=after,
                            step=float(np.linalg.norm(step)),
                            arm=label,
                            why=reason,
                        )
                    )
    return out, at_end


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


def why_line(got: list[Update]) -> str | None:
    """Why the steps away in ``got`` go away (``--why``), or None if none does."""
    away = [u.why for u in got if u.why is not None]
    if not away:
        return None
    return f"{len(away)} away: " + ", ".join(f"{reason} {away.count(reason)}" for reason in WHY)


def _print(what: str, got: list[Update], indent: str = "") -> None:
    print(indent + summary(what, got))
    if (why := why_line(got)) is not None:
        print(indent + "  " + why)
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
    parser.add_argument(
        "--why", action="store_true", help="replay the rules and say why steps go away"
    )
    args = parser.parse_args()
    for run in args.runs:
        try:
            got, at_end = updates(run, why=args.why)
        except DressingSimError as err:
            parser.exit(2, f"error: {err}\n")
        if at_end:
            print(f"{run}: {at_end} resistances at the fixed final waypoint (no update) left out")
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
                if (why := why_line(part)) is not None:
                    print("    " + why)


if __name__ == "__main__":
    main()
