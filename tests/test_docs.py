"""The markdown docs: tables well formed, links that resolve, Table II lists every built-in user,
the command table every experiment script."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from dressing_sim.users import USER_NAMES

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted(
    [
        ROOT / "README.md",
        *ROOT.glob("assets/*/README.md"),
        *ROOT.glob("docs/*.md"),
        ROOT / "experiments" / "baselines" / "README.md",
    ]
)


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


@pytest.mark.parametrize("path", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_table_has_a_separator_equal_widths_and_no_repeated_rows(path: Path) -> None:
    for line, rows in _tables(path.read_text()):
        where = f"{path.name}:{line}"
        assert len(rows) >= 3, where
        assert re.fullmatch(r"\|(\s*:?-+:?\s*\|)+", rows[1].strip()), where
        widths = [len(_cells(r)) for r in rows]
        assert len(set(widths)) == 1, f"{where}: cells per row {widths}"
        assert len(set(rows)) == len(rows), f"{where}: a row appears twice"


def _table2s(text: str) -> list[list[str]]:
    return [rows for _, rows in _tables(text) if rows[0].startswith("| user | optimiser")]


def test_table2_lists_each_builtin_user_once() -> None:
    # The section's own text, before its subsections (which hold the optimiser comparisons).
    physics = (ROOT / "docs" / "physics.md").read_text()
    full = _table2s(physics.split("\n## Table II\n", 1)[1].split("\n## ", 1)[0])
    # The paper's test and --detect rising on the AMD machine, the paper's test on the Intel one.
    assert len(full) == 3, "Table II: paper test, --detect rising, paper test on the Intel Xeon"
    default = _table2s(
        physics.split("\n## Table II with the default jacket\n", 1)[1].split("\n## ", 1)[0]
    )
    assert len(default) == 1, "Table II with the default jacket: the paper's test"
    approach05 = _table2s(
        physics.split("\n### The 0.05 m approach as the default (2026-12-18)\n", 1)[1].split(
            "\n## ", 1
        )[0]
    )
    assert len(approach05) == 2, "the 0.05 m approach: the default jacket's, the coarse one's"
    readme = (ROOT / "README.md").read_text()
    summary = _table2s(readme.split("\n## Results in physics\n", 1)[1].split("\n## ", 1)[0])
    assert summary == approach05, (
        "the README's Table IIs are docs/physics.md's with the 0.05 m approach: the default "
        "jacket's, then the coarse jacket's"
    )
    for rows in [*full, *default, *approach05]:
        assert [_cells(r)[0] for r in rows[2:]] == sorted(USER_NAMES)


def _slug(heading: str) -> str:
    # GitHub's anchor: code marks dropped, lower case, punctuation but - and _ removed.
    text = re.sub(r"`([^`]*)`", r"\1", heading).strip().lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def _anchors(text: str) -> set[str]:
    seen: dict[str, int] = {}
    fenced = False
    for line in text.split("\n"):
        if line.startswith("```"):
            fenced = not fenced
        elif not fenced and (m := re.match(r"#{1,6} (.*)", line)):
            slug = _slug(m.group(1))
            seen[slug] = seen.get(slug, 0) + 1
    # A repeated heading gets -1, -2, ... after the first.
    return {s if i == 0 else f"{s}-{i}" for s, n in seen.items() for i in range(n)}


def _links(text: str) -> list[str]:
    text = re.sub(r"```.*?```", "", text, flags=re.S)
    text = re.sub(r"`[^`\n]*`", "", text)
    return [m for m in re.findall(r"\]\(([^)\s]+)\)", text) if not re.match(r"[a-z]+:", m)]


def test_slugs_follow_githubs_rule() -> None:
    assert _slug("Collision avoidance's bound, and the detections") == (
        "collision-avoidances-bound-and-the-detections"
    )
    assert _slug("Vision (dressing_sim/vision/)") == "vision-dressing_simvision"
    assert _slug("Update rules from `--w0-offset`") == "update-rules-from---w0-offset"
    assert _anchors("# A\n## A\n```\n# A\n```\n### A") == {"a", "a-1", "a-2"}


@pytest.mark.parametrize("path", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_reaches_its_file_and_heading(path: Path) -> None:
    broken = []
    for link in _links(path.read_text()):
        target, _, anchor = link.partition("#")
        file = (path.parent / target).resolve() if target else path
        if not file.exists():
            broken.append(f"{link}: no such file")
        elif anchor and file.suffix == ".md" and anchor not in _anchors(file.read_text()):
            broken.append(f"{link}: no heading with that anchor")
    assert not broken, f"{path.relative_to(ROOT)}: {broken}"


def test_the_readme_command_table_lists_every_experiment_script() -> None:
    rows = [line for line in (ROOT / "README.md").read_text().split("\n") if line.startswith("| `")]
    listed = {m for row in rows for m in re.findall(r"experiments/(\w+)\.py", row.split("|")[1])}
    scripts = {p.stem for p in (ROOT / "experiments").glob("*.py")}
    assert scripts, "no experiment scripts found"
    assert scripts - listed == set(), "experiment scripts missing from the README's command table"


def test_physics_md_lists_each_of_its_sections_at_the_top() -> None:
    text = (ROOT / "docs" / "physics.md").read_text()
    head, _, body = text.partition("\n## ")
    sections = {_slug(h) for h in re.findall(r"^## (.*)$", "## " + body, flags=re.M)}
    listed = set(re.findall(r"\]\(#([^)]+)\)", head))
    assert sections, "no sections found"
    assert sections - listed == set(), "sections missing from docs/physics.md's list"
