"""experiments/vision_accuracy.py: the README's vision accuracy table is what the command prints.

Regenerate the README table with ``python experiments/vision_accuracy.py`` (about 30 s).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from experiment_scripts import load_experiment

README = Path(__file__).resolve().parents[1] / "README.md"


def _readme_table() -> list[str]:
    lines = README.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().startswith("| joint | robot at"))
    table = []
    for line in lines[start:]:
        if not line.strip().startswith("|"):
            break
        table.append(line.strip())
    return table


def test_percentages_round_half_up() -> None:
    script = load_experiment("vision_accuracy")
    assert script._percent(21 / 40) == "53 %"
    assert script._percent(0.5249) == "52 %"
    assert (
        script._cell(
            {"n": 0.0, "mean_cm": float("nan"), "max_cm": float("nan"), "detection_rate": 0.0}
        )
        == "none seen, 0 %"
    )


@pytest.mark.slow
def test_readme_table_is_the_commands_output() -> None:
    script = load_experiment("vision_accuracy")
    printed = script.table([100, 101], 4, 5)
    rows = [line for line in printed if line.startswith("|")]
    assert rows == _readme_table()
