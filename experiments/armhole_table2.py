"""Table II's trials with another armhole size (a model change tried, not adopted).

    .venv/bin/python experiments/armhole_table2.py --half-width 0.085 --half-height 0.105 \
        --users user1 user2 user3 --out results/snug-a

The jacket's armhole semi-axes are a model parameter (``JacketOptions``), not a trial flag, so
this script replaces ``SceneOptions.jacket_options`` in its own process and runs the trials
there (``run_trials`` with one job: its workers are fresh interpreters that would not see the
change). Run two at once on different users to use two cores. Everything else is
``dressing-sim experiment --jacket coarse``: Adam, vision, the paper's test, seeds 0-4. The
README quotes the result (What the physics does, "Model changes tried and reverted").
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from dressing_sim.dressing.experiment import run_trials
from dressing_sim.dressing.trial import TrialConfig
from dressing_sim.scene import compose
from dressing_sim.scene.jacket import JacketOptions
from dressing_sim.users import builtin_user


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--half-width", type=float, required=True, help="armhole semi-axis (m)")
    parser.add_argument("--half-height", type=float, required=True, help="armhole semi-axis (m)")
    parser.add_argument("--users", nargs="+", default=["user1", "user2", "user3"])
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    built_in = compose.SceneOptions.jacket_options

    def jacket_options(self: compose.SceneOptions) -> JacketOptions:
        return dataclasses.replace(
            built_in(self),
            armhole_half_width=args.half_width,
            armhole_half_height=args.half_height,
        )

    compose.SceneOptions.jacket_options = jacket_options  # type: ignore[method-assign]
    profiles = [builtin_user(u) for u in args.users]
    run_trials(profiles, [TrialConfig(jacket="coarse")], args.trials, args.out, jobs=1)


if __name__ == "__main__":
    main()
