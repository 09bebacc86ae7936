"""The READMEs' markdown tables are well formed, and Table II lists every built-in user."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from dressing_sim.users import USER_NAMES

ROOT = Path(__file__).resolve().parents[1]
READMES = sorted([ROOT / "README.md", *ROOT.glob("assets/*/README.md")])


def _cells(row: str) -> list[str]:
    # A pipe inside a code span or escaped as \| belongs to the cell, not the table.
    row = re.sub(r"`[^`]*`", "code", row.replace("\\|", "/"))
    return [c.strip() for c in row.strip().strip("|").split("|")]


def _tables(text: str) -> list[tuple[int, list[str]]]:
    tables: list[tuple[int, list[str]]] = []
    block: list[str] = []
    start = 0
    for number, line in enumerate([*text.split("\n"), ""], start=1):
        if line.startswith("|"):
            if not block:
                start = number
            block.append(line)
        elif block:
            tables.append((start, block))
            block = []
    return tables


@pytest.mark.parametrize("path", READMES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_table_has_a_separator_equal_widths_and_no_repeated_rows(path: Path) -> None:
    for line, rows in _tables(path.read_text()):
        where = f"{path.name}:{line}"
        assert len(rows) >= 3, where
        assert re.fullmatch(r"\|(\s*:?-+:?\s*\|)+", rows[1].strip()), where
        widths = [len(_cells(r)) for r in rows]
        assert len(set(widths)) == 1, f"{where}: cells per row {widths}"
        assert len(set(rows)) == len(rows), f"{where}: a row appears twice"


def test_table2_lists_each_builtin_user_once() -> None:
    text = (ROOT / "README.md").read_text()
    # The section's own text, before its subsections (which hold the optimiser comparisons).
    section = text.split("## What the physics does", 1)[1].split("\n### ", 1)[0]
    tables = [rows for _, rows in _tables(section) if rows[0].startswith("| user | optimiser")]
    # The paper's test and --detect rising on the AMD machine, the paper's test on the Intel one.
    assert len(tables) == 3, "Table II: paper test, --detect rising, paper test on the Intel Xeon"
    for rows in tables:
        assert [_cells(r)[0] for r in rows[2:]] == sorted(USER_NAMES)
