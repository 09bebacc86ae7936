"""The command line: files written, and bad input giving exit code 2 with one line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from dressing_sim.cli import main


def test_synthetic_writes_results_table_config_and_figures(tmp_path: Path) -> None:
    out = tmp_path / "run"
    code = main(
        ["synthetic", "--pairs", "4", "--methods", "adam", "sgd", "--out", str(out), "--jobs", "1"]
    )
    assert code == 0
    records = json.loads((out / "results.json").read_text())["records"]
    assert len(records) == 8
    assert {"method", "pair", "error", "iterations", "time", "termination", "energies"} <= set(
        records[0]
    )
    config = json.loads((out / "config.json").read_text())
    assert config["config"]["methods"] == ["adam", "sgd"]
    assert config["config"]["optimiser"]["t_max"] == 40
    assert "numpy" in config["versions"]
    table = (out / "table1.md").read_text()
    assert "Proposed (Adam)" in table and "2.08 (0.93)" in table
    assert (out / "fig2_iterations.png").stat().st_size > 0
    assert (out / "distributions.png").stat().st_size > 0


def test_synthetic_runs_a_users_dataset(tmp_path: Path) -> None:
    data = tmp_path / "pairs.json"
    assert main(["dataset", "--pairs", "2", "--seed", "3", "--out", str(data)]) == 0
    out = tmp_path / "run"
    code = main(
        [
            "synthetic",
            "--dataset",
            str(data),
            "--methods",
            "adam",
            "--out",
            str(out),
            "--no-figures",
        ]
    )
    assert code == 0
    assert len(json.loads((out / "results.json").read_text())["records"]) == 2


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["synthetic", "--methods", "adamw"], "methods"),
        (["synthetic", "--learning-rate", "-1"], "learning_rate"),
        (["synthetic", "--t-max", "0"], "t_max"),
        (["synthetic", "--tau-g", "nan"], "tau_g"),
        (["synthetic", "--pairs", "0"], "pairs"),
    ],
)
def test_bad_values_exit_2_with_one_line_naming_the_field(
    args: list[str], needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "never"
    assert main([*args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]
    assert not out.exists()


def test_malformed_dataset_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "dressing_sim.synthetic-pairs/1", "pairs": [{"optimal": [[0, 0]]}]}')
    assert main(["synthetic", "--dataset", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "pairs[0]" in capsys.readouterr().err
    assert not (tmp_path / "o" / "results.json").exists()


def test_unwritable_output_folder_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["synthetic", "--pairs", "1", "--out", str(blocker / "sub")]) == 2
    assert "out" in capsys.readouterr().err


def test_the_installed_command_exits_2_without_a_traceback() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "dressing_sim.cli", "synthetic", "--methods", "nope"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "valid values are: sgd, momentum, adagrad, rmsprop, adam" in proc.stderr


def test_snapshot_writes_a_png_or_says_why_not(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "scene.png"
    args = ["snapshot", "--out", str(out), "--jacket", "coarse", "--settle", "0.1"]
    args += ["--width", "160", "--height", "120"]
    code = main(args)
    if code == 2:
        err = capsys.readouterr().err
        assert "EGL" in err or "OpenGL" in err
        pytest.skip(f"no rendering backend here: {err.strip()}")
    assert code == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_view_without_a_display_exits_2(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", "--jacket", "coarse"]) == 2
    assert "snapshot" in capsys.readouterr().err


def test_snapshot_rejects_a_bad_jacket(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["snapshot", "--jacket", "fine"]) == 2
    assert "valid values are: default, coarse" in capsys.readouterr().err


def test_bench_vision_rejects_zero_runs(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "vision", "--runs", "0", "--busy"]) == 2
    assert "runs: must be an integer >= 1" in capsys.readouterr().err


def test_bench_synthetic_prints_a_median(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "synthetic", "--pairs", "2", "--repeats", "2", "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    assert "10 optimisations on 1 worker(s): median wall" in out


def test_bench_scene_prints_factors_and_a_split_that_sums_to_one(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from dressing_sim.scene.bench import bench_scene

    rows = bench_scene(seconds=0.02, repeats=1)
    assert {(r["cloth"], r["jacket"]) for r in rows} == {
        (c, j) for c in ("edge", "elastic") for j in ("default", "coarse")
    }
    for row in rows:
        assert row["real_time_factor"] > 0
        assert row["collision"] + row["solver"] + row["rest"] == pytest.approx(1.0)
        assert 0 < row["solver"] < 1
    assert main(["bench", "scene", "--repeats", "0"]) == 2
