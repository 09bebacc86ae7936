"""A trial's rerun recording, saved headless and read back, matches the trial record."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from dressing_sim.dressing.trial import TrialConfig, run_trial
from dressing_sim.record.sink import RerunTarget, open_sink
from dressing_sim.sensing.force import ForceConfig
from dressing_sim.users import builtin_user

# user6 from 10 cm below its arm, the signed test: a trial that meets resistance and then an
# iteration that meets none (27.2, 11.1, 0 N here, as the user6-adam-low10cm-signed baseline),
# so detections and their clearing are in the recording.
USER = "user6"
CONFIG = TrialConfig(
    jacket="coarse",
    perception="truth",
    w0_offset=0.10,
    t_max=3,
    force=ForceConfig(direction="signed"),
)


def _read(path: Path) -> dict[str, list[Any]]:
    from rerun.chunk import RrdReader

    batches: dict[str, list[Any]] = defaultdict(list)
    for chunk in RrdReader(path).stream():
        batches[chunk.entity_path].append(chunk.to_record_batch())
    return batches


def _rows(batches: list[Any], column: str) -> list[Any]:
    return [v for b in batches if column in b.schema.names for v in b.column(column).to_pylist()]


def _comparable(record: dict[str, Any]) -> str:
    """The record without its machine-dependent fields, exactly (NaN included)."""
    return json.dumps({k: v for k, v in record.items() if k not in ("wall_time", "timing")})


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], Path]:
    path = tmp_path_factory.mktemp("recording") / "trial.rrd"
    sink = open_sink(RerunTarget("save", str(path)))
    record = run_trial(builtin_user(USER), CONFIG, sink=sink)
    sink.close()
    return record, path


def test_trial_recording_matches_record(recorded: tuple[dict[str, Any], Path]) -> None:
    record, path = recorded
    # What the checks below need, so that they are not vacuous (true on both kinds of machine).
    energies = record["arms"][0]["energies"]
    assert energies[0] > 0.0 and energies[-1] == 0.0, energies
    batches = _read(path)
    paths = set(batches)
    assert any(p.startswith("/world/robot/") for p in paths)
    assert any(p.startswith("/world/human/") for p in paths)
    assert "/world/jacket" in paths
    assert any(p.startswith("/signals/force/right") for p in paths)
    # The trial's first log line names it.
    assert any(USER in t for row in _rows(batches["/log"], "TextLog:text") for t in row)
    for arm in record["arms"]:
        if arm["termination"] == "skipped":
            continue
        side = arm["side"]
        assert f"/world/paths/{side}/truth" in paths
        assert f"/world/paths/{side}/initial" in paths
        # Each arm's truth and W0 belong to the arm's start, the unreachable arm's too.
        for kind in ("truth", "initial"):
            logged = batches[f"/world/paths/{side}/{kind}"]
            assert _rows(logged, "iteration") == [0], (side, kind)
            assert _rows(logged, "trial") == [0], (side, kind)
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
        # One batch of detections per iteration, every detection in it.
        logged = batches.get(f"/world/detections/{side}", [])
        detections = [b for b in logged if "Arrows3D:labels" in b.schema.names]
        shown = _rows(detections, "iteration")
        # An iteration that met nothing, after one that met something, is cleared.
        cleared = set(
            _rows([b for b in logged if "Clear:is_recursive" in b.schema.names], "iteration")
        )
        quiet = set(range(1, arm["iterations"] + 1)) - set(shown)
        assert {t for t in quiet if shown and t > min(shown)} <= cleared
        assert len(shown) == len(set(shown))
        assert sorted(shown) == sorted({d["iteration"] for d in arm["detections"]})
        assert sum(len(row) for row in _rows(detections, "Arrows3D:labels")) == len(
            arm["detections"]
        )
    assert path.stat().st_size < 50e6


def test_a_recording_does_not_change_the_trial(recorded: tuple[dict[str, Any], Path]) -> None:
    record, _ = recorded
    plain = run_trial(builtin_user(USER), CONFIG)
    assert _comparable(plain) == _comparable(record)


def test_perception_recording_shows_each_arms_forest_labels(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    import dressing_sim.dressing.perceive as perceive_module
    from dressing_sim.dressing.trial import grip_offset
    from dressing_sim.scene.compose import SceneOptions, build_scene
    from dressing_sim.vision import PART_NAMES

    # Fewer hand poses than a trial's 60: enough for the GMM, a third of the rendering.
    monkeypatch.setattr(perceive_module, "N_SAMPLES", 20)
    profile = builtin_user("user1")
    config = TrialConfig(jacket="coarse", perception="vision")

    def perceive(sink: Any = None) -> Any:
        scene = build_scene(profile.body, SceneOptions(jacket="coarse"))
        return perceive_module.perceive(scene, profile, config, grip_offset(scene), sink=sink)

    path = tmp_path / "perception.rrd"
    sink = open_sink(RerunTarget("save", str(path)))
    sink.set_time(trial=0)  # as run_trial did: no sim_time or iteration yet
    result = perceive(sink)
    sink.close()
    batches = _read(path)
    context = batches["/perception"][0].column("AnnotationContext:context").to_pylist()[0][0]
    assert [c["class_description"]["info"]["label"] for c in context] == list(PART_NAMES)
    for side in ("right", "left"):
        labels = batches[f"/perception/{side}/labels"]
        assert _rows(labels, "iteration") == [0]
        assert [t.total_seconds() for t in _rows(labels, "sim_time")] == [0.0]
        fmt = _rows(labels, "SegmentationImage:format")[0][0]
        raw = np.array(_rows(labels, "SegmentationImage:buffer")[0][0], dtype=np.uint8)
        image = raw.view("<u2").reshape(fmt["height"], fmt["width"])
        forest = result.views[side]["estimate"].labels
        np.testing.assert_array_equal(image, forest)
        assert len(np.unique(image)) > 3  # the person's parts, not a blank image
        assert f"/perception/{side}/depth" in batches
        assert f"/world/perception/{side}/gmm" in batches
    # The recording changes nothing perception decides.
    plain = perceive()
    assert json.dumps(plain.summary) == json.dumps(result.summary)
    for side, plan in plain.plans.items():
        np.testing.assert_array_equal(plan.initial_path, result.plans[side].initial_path)
        assert plan.start_pose == result.plans[side].start_pose
