"""Redraw ``docs/fig3_paths.png``: chosen rows of a run's path-iteration figure.

    .venv/bin/dressing-sim experiment --compare-optimisers --trials 1 --jacket coarse \\
        --w0-offset 0.1 --detect rising --jobs 2 --out results/compare-low10-rising
    .venv/bin/python experiments/fig3_paths.py results/compare-low10-rising \\
        --optimiser adam --users user2 user6 --out docs/fig3_paths.png

Each (user, optimiser) row is its first trial, as in the run's own ``paths.png``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dressing_sim.dressing.experiment import read_run
from dressing_sim.dressing.figures import plot_path_iterations
from dressing_sim.errors import DressingSimError


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="a dress or experiment output folder")
    parser.add_argument("--optimiser", default="adam")
    parser.add_argument("--users", nargs="+", default=["user2", "user6"])
    parser.add_argument("--out", type=Path, default=Path("docs/fig3_paths.png"))
    args = parser.parse_args()
    try:
        found = read_run(args.run)
    except DressingSimError as err:
        parser.exit(2, f"error: {err}\n")
    records = [r for r in found if r["optimiser"] == args.optimiser and r["user"] in args.users]
    if not records:
        parser.error(f"no trials of {args.optimiser} for {', '.join(args.users)} in {args.run}")
    plot_path_iterations(records, args.out)
    print(f"wrote {args.out} ({len(records)} trials)")


if __name__ == "__main__":
    main()
