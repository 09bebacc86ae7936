"""Table II's trials with vision's start but the simulator's landmarks in W0 (an ablation).

    .venv/bin/python experiments/start_vs_landmarks.py --users user1 user2 user3 \
        --out results/vision-start-true-marks-a

Vision enters a trial twice: the movement-space GMM is fitted to the hand positions it sees,
which picks the start pose, and the hand, elbow and shoulder it finds at that pose make W0.
``--perception truth`` replaces both. This script replaces only the second: perception runs
as usual (vision, the same poses and GMM, so the same start), then each arm's W0 is rebuilt
from the simulator's landmark sites at that start pose, plus the same grip offset. Comparing
its trials with ``results/table2`` (``experiments/compare_runs.py``) separates the effect of
vision's landmark errors from that of the start it picks. Each record's ``perception`` summary
and ``perceived`` landmarks still describe what vision saw; ``initial_path`` is the W0 used.

It patches ``perceive`` in its own process and runs the trials there (``run_trials`` with one
job: its workers are fresh interpreters that would not see the patch); run two at once on
different users to use two cores. Everything else is ``dressing-sim experiment --jacket
coarse`` (or ``--jacket default``): Adam, the paper's test, seeds 0-4. docs/physics.md quotes
the results ("How fragile these counts are", "Table II with the default jacket").
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Any

import numpy as np

from dressing_sim.dressing import perceive as perceive_module
from dressing_sim.dressing.experiment import run_trials, save_config
from dressing_sim.dressing.trial import TrialConfig
from dressing_sim.io import ensure_dir
from dressing_sim.users import builtin_user


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--users", nargs="+", default=["user1", "user2", "user3"])
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--jacket", choices=("coarse", "default"), default="coarse")
    args = parser.parse_args()
    seen = perceive_module.perceive

    def with_true_landmarks(
        scene: Any, profile: Any, config: Any, offset: np.ndarray, **kw: Any
    ) -> perceive_module.Perception:
        out = seen(scene, profile, config, offset, **kw)
        for side, plan in out.plans.items():
            truth = out.views[side]["truth"]
            # W0's waypoints in perception's order: hand, elbow, shoulder.
            marks = perceive_module.LANDMARKS
            w0 = np.array([truth[lm] for lm in marks], dtype=float) + offset
            out.plans[side] = dataclasses.replace(plan, initial_path=w0)
        return out

    perceive_module.perceive = with_true_landmarks
    profiles = [builtin_user(u) for u in args.users]
    config = TrialConfig(jacket=args.jacket)
    out = ensure_dir(args.out)
    payload = {
        "users": list(args.users),
        "trials": args.trials,
        "trial": config.to_dict(),
        "w0": "the simulator's landmark sites at vision's start pose, plus the grip offset",
    }
    save_config(out, payload, command=" ".join(["python", *sys.argv]))
    run_trials(profiles, [config], args.trials, out, jobs=1)


if __name__ == "__main__":
    main()
