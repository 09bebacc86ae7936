"""The command line: files written, and bad input giving exit code 2 with one line."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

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


# --- input is checked before anything is written -----------------------------------------


def _one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "Traceback" not in err[0]
    return err[0]


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--rerun-pairs", "-1"], "rerun_pairs"),
        (["--dataset", "missing.json"], "dataset"),
    ],
)
def test_synthetic_checks_its_input_before_the_recording_or_out_exists(
    args: list[str], needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rrd, out = tmp_path / "rec" / "run.rrd", tmp_path / "out"
    args = [*args, "--rerun", "save", str(rrd), "--out", str(out)]
    assert main(["synthetic", "--pairs", "1", *args]) == 2
    assert _one_error_line(capsys).startswith(f"dressing-sim: error: {needle}:")
    assert not rrd.parent.exists() and not out.exists()


def test_synthetic_closes_the_recording_when_the_run_fails(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import dressing_sim.cli as cli
    import dressing_sim.synthetic.runner as runner
    from dressing_sim.errors import ConfigError

    class Sink:
        closed = False

        def close(self) -> None:
            Sink.closed = True

    def fail(*args: object, **kwargs: object) -> None:
        raise ConfigError("out", "disk full")

    monkeypatch.setattr(cli, "_rerun_sink", lambda target, name: Sink())
    monkeypatch.setattr(runner, "run_synthetic", fail)
    args = ["synthetic", "--pairs", "1", "--rerun", "spawn", "--out", str(tmp_path / "o")]
    assert main(args) == 2
    assert "disk full" in _one_error_line(capsys)
    assert Sink.closed


def test_synthetic_without_figures_says_only_what_it_wrote(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    args = ["synthetic", "--pairs", "1", "--methods", "adam", "--jobs", "1", "--no-figures"]
    assert main([*args, "--out", str(out)]) == 0
    wrote = [line for line in capsys.readouterr().out.splitlines() if line.startswith("wrote")]
    assert wrote == [f"wrote {out}/results.json, table1.md, config.json"]
    assert sorted(p.name for p in out.iterdir()) == ["config.json", "results.json", "table1.md"]


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["dress", "--user", "random\u00b2"], "user: unknown value 'random\u00b2'"),
        (["dress", "--user", "random99999999999999999999"], "user: 'random9999"),
        (["experiment", "--users", "user1", "random\u00b2"], "users: unknown value"),
        (["experiment", "--users", "random99999999999999999999"], "users: 'random9999"),
    ],
)
def test_a_user_that_is_no_seed_exits_2_naming_the_user_field(
    args: list[str], needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "never"
    assert main([*args, "--out", str(out)]) == 2
    line = _one_error_line(capsys)
    assert needle in line and "user1" in line and "random<SEED>" in line
    assert not out.exists()


def test_bench_scene_refuses_less_than_one_timestep(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "scene", "--seconds", "0.0009", "--repeats", "1"]) == 2
    assert "seconds: must be a finite number in [0.002, 60] s" in _one_error_line(capsys)
    assert capsys.readouterr().out == ""  # refused before the table's header


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--width", "0"], "width: must be an integer in [1, 1280] pixels"),
        (["--width", "-5"], "width: must be an integer in [1, 1280] pixels"),
        (["--width", "1281"], "width: must be an integer in [1, 1280] pixels"),
        (["--height", "961"], "height: must be an integer in [1, 960] pixels"),
    ],
)
def test_snapshot_checks_the_image_size_before_building_the_scene(
    args: list[str], needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "scene.png"
    assert main(["snapshot", *args, "--out", str(out)]) == 2
    assert needle in _one_error_line(capsys)
    assert not out.exists()


def test_snapshot_size_limit_is_the_scene_framebuffer() -> None:
    from dressing_sim.cli import SNAPSHOT_MAX_SIZE
    from dressing_sim.scene.compose import SceneOptions, build_scene

    vis = build_scene(options=SceneOptions(jacket="coarse")).model.vis.global_
    assert SNAPSHOT_MAX_SIZE == (vis.offwidth, vis.offheight)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["perceive", "--seed", "-1"], "seed"),
        (["perceive", "--jacket", "fine"], "jacket"),
        (["calibrate", "--jacket", "fine"], "jacket"),
        (["calibrate", "--directions", "sideways"], "directions"),
        (["calibrate", "--approach", "0.5"], "approach"),
        (["calibrate", "--approach-rise", "-0.1"], "approach_rise"),
        (["calibrate", "--seed", "-1"], "seed"),
        (["calibrate", "--perception", "eyes"], "perception"),
        (["dress", "--trials", "0", "--rerun", "save", "{rec}"], "trials"),
        (["dress", "--jobs", "2", "--rerun", "save", "{rec}"], "rerun"),
        (["experiment", "--users", "user1", "--jobs", "-1", "--rerun", "save", "{rec}"], "jobs"),
        (["experiment", "--users"], "users"),
        (["calibrate", "--offsets"], "offsets"),
        (["calibrate", "--directions"], "directions"),
    ],
)
def test_bad_input_creates_no_folder_and_no_recording(
    args: list[str], needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out, rec = tmp_path / "out", tmp_path / "rec" / "run.rrd"
    args = [a.format(rec=rec) for a in args]
    assert main([*args, "--out", str(out)]) == 2
    assert _one_error_line(capsys).startswith(f"dressing-sim: error: {needle}:")
    assert not out.exists() and not rec.parent.exists()


def test_perceive_writes_its_config_before_running(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import dressing_sim.scene.compose as compose
    from dressing_sim.errors import ModelError

    def stop(*args: object, **kwargs: object) -> None:
        raise ModelError("stopped after the config")

    monkeypatch.setattr(compose, "build_scene", stop)  # the first step after the config
    out = tmp_path / "p"
    args = ["perceive", "--user", "user3", "--seed", "2", "--jacket", "coarse"]
    assert main([*args, "--out", str(out)]) == 2
    assert "stopped after the config" in _one_error_line(capsys)
    config = json.loads((out / "config.json").read_text())
    assert config["user"]["user"]["name"] == "user3"
    assert (config["seed"], config["jacket"]) == (2, "coarse")
    assert config["trial"]["perception"] == "vision"
    assert "numpy" in config["versions"] and config["command"].startswith("dressing-sim")


def test_calibrate_writes_its_config_and_says_only_what_it_wrote(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import dressing_sim.dressing.calibrate as calibrate

    def curve(profile: object, offsets: list[float], config: object, **kw: object) -> list[Any]:
        # A stand-in for the physics: the rows calibration_curve returns.
        row = {"peak_windowed": 1.0, "peak_person": 0.5, "status": "ok", "first_detection": None}
        return [{"offset": o, "jacket_on": o == 0.0, **row} for o in offsets]

    monkeypatch.setattr(calibrate, "calibration_curve", curve)
    out = tmp_path / "c"
    args = ["calibrate", "--offsets", "0", "0.02", "--directions", "down", "--out", str(out)]
    assert main([*args, "--approach", "0.08", "--approach-rise", "0.02", "--seed", "3"]) == 0
    config = json.loads((out / "config.json").read_text())
    assert (config["trial"]["seed"], config["trial"]["perception"]) == (3, "truth")
    assert config["offsets"] == [0.0, 0.02] and config["directions"] == ["down"]
    assert (config["trial"]["approach"], config["trial"]["approach_rise"]) == (0.08, 0.02)
    assert config["jacket"] == "coarse" and config["user"]["user"]["name"] == "user1"
    assert "numpy" in config["versions"] and config["command"].startswith("dressing-sim")
    printed = capsys.readouterr().out.strip().splitlines()
    assert "jacket on at the end of the run: down 1 of 2" in printed
    assert printed[-1] == f"wrote {out}/config.json, calibration.json and calibration.png"
    assert sorted(p.name for p in out.iterdir()) == [
        "calibration.json",
        "calibration.png",
        "config.json",
    ]


def test_the_run_summary_names_only_files_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import dressing_sim.dressing.experiment as experiment
    from dressing_sim.cli import _run_and_summarise

    monkeypatch.setattr(experiment, "run_trials", lambda *args, **kwargs: [])
    _run_and_summarise([], [], 1, tmp_path, 1, False, None, "Nothing")
    wrote = capsys.readouterr().out.strip().splitlines()[-1]
    assert wrote == f"wrote {tmp_path}/config.json, table2.md, summary.json"  # no plots, no trials
    assert not (tmp_path / "energy_curves.png").exists()


@pytest.mark.parametrize(
    ("args", "needle"),
    [(["--runs", "0"], "runs: must be an integer >= 1"), (["--width", "0"], "width: must be")],
)
def test_vision_bench_module_exits_2_with_one_line(
    args: list[str], needle: str, capsys: pytest.CaptureFixture[str]
) -> None:
    from dressing_sim.vision.bench import main as vision_bench

    assert vision_bench(args) == 2
    line = _one_error_line(capsys)
    assert line.startswith("python -m dressing_sim.vision.bench: error: ") and needle in line


def test_vision_bench_module_run_as_a_script_exits_2_without_a_traceback() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "dressing_sim.vision.bench", "--width", "0"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "width: must be an integer" in proc.stderr


def test_bench_trial_help_says_the_left_arm_needs_both_arms(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit):
        main(["bench", "trial", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "(both arms)" not in text
    assert "by default it gets only its reach check; --both-arms runs it in physics" in text


def test_a_recording_folder_is_checked_first_and_created_when_the_recording_opens(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from dressing_sim.errors import ConfigError
    from dressing_sim.record.sink import RerunTarget, parse_rerun_target

    rrd = tmp_path / "new" / "sub" / "run.rrd"
    assert parse_rerun_target(("save", str(rrd)), create_folder=False) == RerunTarget(
        "save", str(rrd)
    )
    assert not (tmp_path / "new").exists()
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ConfigError, match="is not a folder"):
        parse_rerun_target(("save", str(blocker / "sub" / "run.rrd")), create_folder=False)
    args = ["synthetic", "--pairs", "1", "--methods", "adam", "--jobs", "1", "--no-figures"]
    args += ["--rerun", "save", str(rrd), "--rerun-pairs", "1", "--out", str(tmp_path / "o")]
    assert main(args) == 0
    assert rrd.stat().st_size > 0
    assert f"recorded 1 pairs x 1 methods to {rrd}" in capsys.readouterr().out


def test_the_cli_defaults_are_the_trial_configs() -> None:
    # The flags repeat TrialConfig's defaults (tyro needs them literal); a default changed
    # in one place only would make the CLI run something other than the library.
    from dressing_sim.cli import Calibrate, TrialArgs
    from dressing_sim.dressing.trial import TrialConfig

    assert TrialArgs().config() == TrialConfig()
    calibrate = Calibrate()
    assert (calibrate.approach, calibrate.approach_rise) == (
        TrialConfig().approach,
        TrialConfig().approach_rise,
    )


@pytest.mark.parametrize(
    ("command", "option", "wrapped_text"),
    [
        # A field of the command line's own dataclasses, and one of the package's configs.
        ("dress", "--direction", "signed (turned by the sign of F, so a falling force"),
        ("synthetic", "--max-waypoints", "as soon as a path being built has more"),
    ],
)
def test_help_joins_a_docstring_wrapped_over_lines(
    command: str, option: str, wrapped_text: str
) -> None:
    # So wide that rich wraps nothing: every line break left is one that tyro put in.
    proc = subprocess.run(
        [sys.executable, "-m", "dressing_sim.cli", command, "--help"],
        capture_output=True,
        text=True,
        check=False,
        env={**os.environ, "COLUMNS": "1000"},
    )
    assert proc.returncode == 0, proc.stderr
    rows = proc.stdout.splitlines()
    row = next(i for i, line in enumerate(rows) if option in line)
    # The option's help starts on its own row or, for a long option name, on the next.
    assert wrapped_text in rows[row] + rows[row + 1], "\n".join(rows[row : row + 3])
