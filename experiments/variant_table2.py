"""Table II's trials with a jacket, rig or IK parameter changed (model changes tried, not adopted).

    .venv/bin/python experiments/variant_table2.py \
        --jacket armhole_half_width=0.085 armhole_half_height=0.105 \
        --users user1 user2 user3 --out results/snug-a
    .venv/bin/python experiments/variant_table2.py --jacket friction=0.3 --out results/slip-a
    .venv/bin/python experiments/variant_table2.py --rig tether=0.32 --out results/tether-a
    .venv/bin/python experiments/variant_table2.py --jacket solver_iterations=100 --out results/cg-a
    .venv/bin/python experiments/variant_table2.py --ik-damping 0.01 --ik-below 0.02 \
        --w0-offset 0.1 --users user1 user2 user3 user4 user5 user6 --out results/damped-low10

Jacket parameters (``JacketOptions``: armhole size, friction, stiffness, the solver's
iteration cap...) are part of the model, not trial flags, so this script replaces
``SceneOptions.jacket_options`` in its own process and runs the trials there (``run_trials``
with one job: its workers are fresh interpreters that would not see the change).
``config.json`` holds the trial config (with the rig's) and the jacket's options as this
process built them. Run two at once on different users to use two cores. Everything else is
``dressing-sim experiment --jacket coarse``: Adam, vision, the paper's test, seeds 0-4, and
W0 from vision unless ``--w0-offset`` moves it below the true path (``TrialConfig.w0_offset``).
``experiments/compare_runs.py`` pairs the result with ``results/table2``. docs/physics.md quotes the
results ("Model changes tried and reverted").

``--ik-damping MU [--ik-below S]`` damps IK's control-tick solves as
``experiments/ik_limits.py --damping MU [--below S]`` does (``ik_limits.damped``), here over
whole runs. ``config.json`` holds MU and S, and ``damped_solves.jsonl`` how many of each
trial's solves were damped, a line per trial as it ends. docs/physics.md quotes the results
("A damped solve").
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Any

from dressing_sim.dressing.experiment import check_run, run_trials, save_config
from dressing_sim.dressing.rig import RigConfig
from dressing_sim.dressing.trial import TrialConfig
from dressing_sim.errors import ConfigError, InvalidName
from dressing_sim.io import append_jsonl, ensure_dir
from dressing_sim.scene import compose
from dressing_sim.scene.jacket import JacketOptions
from dressing_sim.users import builtin_user

#: A line per trial: how many of its control-tick IK solves ``--ik-damping`` damped.
DAMPED_FILE = "damped_solves.jsonl"


def parse_settings(items: list[str], options: type, group: str) -> dict[str, Any]:
    """``name=value`` pairs for the number fields of the dataclass ``options``."""
    kinds = {
        f.name: (int if f.type in (int, "int") else float)
        for f in dataclasses.fields(options)
        if f.type in (float, "float", int, "int")
    }
    names = list(kinds)
    out: dict[str, Any] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if name not in names:
            raise InvalidName(f"--{group}", name, names)
        if not sep:
            raise ConfigError(f"--{group} {name}", "give a value as name=value")
        kind = kinds[name]
        try:
            out[name] = kind(value)
        except ValueError:
            what = "an integer" if kind is int else "a number"
            raise ConfigError(f"--{group} {name}", f"{value!r} is not {what}") from None
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jacket", nargs="+", default=[], metavar="NAME=VALUE")
    parser.add_argument("--rig", nargs="+", default=[], metavar="NAME=VALUE")
    parser.add_argument("--users", nargs="+", default=["user1", "user2", "user3"])
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--w0-offset", type=float, default=0.0)
    parser.add_argument("--ik-damping", type=float, default=None)
    parser.add_argument("--ik-below", type=float, default=None)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    # Imported here, not at the top: tests load this script on its own, and only this needs it.
    import ik_limits

    try:
        jacket = parse_settings(args.jacket, JacketOptions, "jacket")
        rig = RigConfig(**parse_settings(args.rig, RigConfig, "rig"))
        config = TrialConfig(jacket="coarse", rig=rig, w0_offset=args.w0_offset)
        ik_limits.check_damping(args.ik_damping, args.ik_below, prefix="--ik-")
        # What the patched scene will build, checked here so that a bad value fails first.
        resolved = dataclasses.replace(
            compose.SceneOptions(jacket=config.jacket).jacket_options(), **jacket
        )
        profiles = [builtin_user(u) for u in args.users]
        check_run(args.trials, 1, recording=False)
        out = ensure_dir(args.out)
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    built_in = compose.SceneOptions.jacket_options

    def jacket_options(self: compose.SceneOptions) -> JacketOptions:
        return dataclasses.replace(built_in(self), **jacket)

    compose.SceneOptions.jacket_options = jacket_options  # type: ignore[method-assign]
    payload = {
        "users": list(args.users),
        "trials": args.trials,
        "trial": config.to_dict(),
        "jacket_options": dataclasses.asdict(resolved),
        "ik_damping": {"mu": args.ik_damping, "below": args.ik_below},
    }
    save_config(out, payload, command=" ".join(["python", *sys.argv]))
    (out / DAMPED_FILE).unlink(missing_ok=True)
    with ik_limits.damped(args.ik_damping, args.ik_below) as count:

        def counted(record: dict[str, Any]) -> None:
            line = {k: record[k] for k in ("user", "trial", "seed", "optimiser")}
            append_jsonl(out / DAMPED_FILE, {**line, "damped_solves": count[0]})
            count[0] = 0

        damping = args.ik_damping is not None
        run_trials(
            profiles, [config], args.trials, out, jobs=1, on_record=counted if damping else None
        )


if __name__ == "__main__":
    main()
