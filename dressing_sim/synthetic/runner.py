"""Run the synthetic benchmark and write its files: results, table, figures, config."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from tqdm import tqdm

from dressing_sim.io import ensure_dir, write_json_atomic, write_text_atomic
from dressing_sim.provenance import provenance
from dressing_sim.synthetic.benchmark import (
    SyntheticConfig,
    run_benchmark,
    run_one,
    summarise,
    table_markdown,
)
from dressing_sim.synthetic.dataset import PathPair
from dressing_sim.synthetic.plots import plot_distributions, plot_iterations

FIGURE_PAIRS = (0, 1)


def run_synthetic(
    config: SyntheticConfig,
    out: Path,
    *,
    figures: bool = True,
    pairs: Sequence[PathPair] | None = None,
) -> dict[str, Any]:
    """Run every method on every pair and write ``out``/{config,results}.json, table1.md, figures.

    ``pairs`` are ``config.load_pairs()``, for a caller that has loaded them already; the
    result's ``files`` names the files written in ``out``. ``results.json`` is rewritten
    atomically after each method, so an interrupted run keeps every finished method and no
    file is ever half-written.
    """
    # The dataset is read (and checked) before the out folder is created.
    pairs = config.load_pairs() if pairs is None else list(pairs)
    out = ensure_dir(out)
    write_json_atomic(
        out / "config.json",
        {"config": config.to_dict(), "pairs": len(pairs), **provenance()},
    )

    def save(method: str, records: list[dict[str, Any]]) -> None:
        write_json_atomic(out / "results.json", {"records": records}, indent=None)

    with tqdm(
        total=len(config.methods) * len(pairs),
        desc="synthetic",
        unit="run",
        file=sys.stderr,
        disable=None,
    ) as bar:
        records = run_benchmark(
            config, pairs, on_record=lambda _: bar.update(), on_method_done=save
        )
    summary = summarise(records)
    source = (
        f"dataset {config.dataset}"
        if config.dataset
        else f"{len(pairs)} pairs from seed {config.seed}"
    )
    table = table_markdown(summary)
    write_text_atomic(
        out / "table1.md",
        f"# Table I: synthetic benchmark ({source})\n\n"
        "Ours beside Gao et al. (IROS 2016). Mean (std) over pairs; "
        "time is one run's wall time.\n\n" + table,
    )
    files = ["results.json", "table1.md", "config.json"]  # what the caller may say it wrote
    if figures:
        method = "adam" if "adam" in config.methods else config.methods[0]
        examples = [
            (i, pairs[i], run_one(pairs[i], config.rule(method), config.optimiser, config.step))
            for i in FIGURE_PAIRS
            if i < len(pairs)
        ]
        plot_iterations(examples, method, out / "fig2_iterations.png")
        plot_distributions(records, out / "distributions.png")
        files += ["fig2_iterations.png", "distributions.png"]
    return {"summary": summary, "table": table, "records": records, "files": files}
