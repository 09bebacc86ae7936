"""Ctrl-C during an experiment keeps every finished trial; --resume completes without duplicates."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

from dressing_sim.dressing.experiment import read_trials, trial_key

ARGS = [
    "experiment",
    "--users",
    "user2",
    "--trials",
    "2",
    "--jobs",
    "1",
    "--jacket",
    "coarse",
    "--perception",
    "truth",
    "--t-max",
    "1",
]


def _cli(out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "dressing_sim.cli", *ARGS, "--out", str(out), *extra]


def test_interrupt_then_resume(tmp_path: Path) -> None:
    out = tmp_path / "exp"
    trials = out / "trials.jsonl"
    # A shell without job control starts background jobs with SIGINT ignored, and Python then
    # installs no KeyboardInterrupt handler: give the child the default disposition back.
    proc = subprocess.Popen(
        _cli(out),
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if trials.exists() and trials.read_text(encoding="utf-8").count("\n") >= 1:
            break
        time.sleep(0.2)
    assert proc.poll() is None, "the experiment ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    kept = read_trials(trials)
    assert len(kept) == 1
    assert trials.read_text(encoding="utf-8").endswith("\n")  # no torn line

    done = subprocess.run(_cli(out, "--resume"), capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    records = read_trials(trials)
    keys = [trial_key(r) for r in records]
    assert len(keys) == 2 == len(set(keys))
    assert records[: len(kept)] == kept  # finished trials were not rerun or rewritten
