"""A trial's rerun recording, saved headless and read back, matches the trial record."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

from dressing_sim.dressing.trial import TrialConfig, run_trial
from dressing_sim.record.sink import RerunTarget, open_sink
from dressing_sim.users import builtin_user


def _read(path: Path) -> dict[str, list[Any]]:
    from rerun.chunk import RrdReader

    batches: dict[str, list[Any]] = defaultdict(list)
    for chunk in RrdReader(path).stream():
        batches[chunk.entity_path].append(chunk.to_record_batch())
    return batches


def test_trial_recording_matches_record(tmp_path: Path) -> None:
    path = tmp_path / "trial.rrd"
    sink = open_sink(RerunTarget("save", str(path)))
    config = TrialConfig(jacket="coarse", perception="truth", t_max=2)
    record = run_trial(builtin_user("user1"), config, sink=sink)
    sink.close()
    batches = _read(path)
    paths = set(batches)
    assert any(p.startswith("/world/robot/") for p in paths)
    assert any(p.startswith("/world/human/") for p in paths)
    assert "/world/jacket" in paths
    assert any(p.startswith("/signals/force/right") for p in paths)
    for arm in record["arms"]:
        if arm["termination"] == "skipped":
            continue
        side = arm["side"]
        assert f"/world/paths/{side}/truth" in paths
        assert f"/world/paths/{side}/initial" in paths
        if arm["termination"] == "unreachable" and arm["iterations"] == 0:
            assert "/log" in paths  # why the arm was not attempted
        # the series style is a static chunk without timelines; the values come after it
        energy = [
            b for b in batches.get(f"/signals/energy/{side}", []) if "iteration" in b.schema.names
        ]
        iterations = [i for b in energy for i in b.column("iteration").to_pylist()]
        values = [row[0] for b in energy for row in b.column("Scalars:scalars").to_pylist()]
        assert iterations == list(range(1, arm["iterations"] + 1))
        assert values == arm["energies"]
    assert path.stat().st_size < 50e6
