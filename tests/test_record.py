"""Recording runs for rerun: target parsing, the null sink, a headless .rrd read back."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import uuid
from collections import defaultdict
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest

from dressing_sim.errors import ConfigError
from dressing_sim.record import (
    NullSink,
    RecordingError,
    RerunTarget,
    log_synthetic_run,
    open_sink,
    parse_rerun_target,
)
from dressing_sim.record.rerun_sink import TRIAL_GAP

SCENE_XML = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.1"/>
    <body name="arm/upper" pos="0 0 1">
      <freejoint/>
      <geom name="arm/upper_capsule" type="capsule" size="0.05 0.2"/>
    </body>
    <body name="crate" pos="1 0 0.2">
      <geom type="box" size="0.1 0.1 0.1"/>
    </body>
  </worldbody>
</mujoco>
"""


# --- parse_rerun_target ----------------------------------------------------------------


def test_parse_valid_forms(tmp_path: Path) -> None:
    assert parse_rerun_target(("off",)) == RerunTarget("off")
    assert parse_rerun_target(("spawn",)) == RerunTarget("spawn")
    out = tmp_path / "new" / "run.rrd"
    assert parse_rerun_target(("save", str(out))) == RerunTarget("save", str(out))
    assert out.parent.is_dir()  # the folder is created at parse time
    url = "rerun+http://127.0.0.1:9876/proxy"
    assert parse_rerun_target(("connect", url)) == RerunTarget("connect", url)


@pytest.mark.parametrize(
    "tokens",
    [
        (),
        ("loud",),
        ("save",),
        ("connect",),
        ("off", "extra"),
        ("spawn", "extra"),
        ("save", "run.txt"),
        ("save", "a.rrd", "b.rrd"),
        ("connect", "http://127.0.0.1:9876"),
    ],
)
def test_parse_bad_forms(tokens: tuple[str, ...]) -> None:
    with pytest.raises(ConfigError) as info:
        parse_rerun_target(tokens)
    assert info.value.field == "rerun"
    assert "off, spawn, save FILE.rrd, connect URL" in str(info.value)


def test_parse_unwritable_save_folder(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(ConfigError, match="cannot write") as info:
        parse_rerun_target(("save", str(blocker / "sub" / "run.rrd")))
    assert "save FILE.rrd" in str(info.value)


# --- the null sink and lazy import -----------------------------------------------------


def _log_everything(sink: Any, model: mujoco.MjModel, data: mujoco.MjData) -> None:
    sink.set_context(side="right", method="kp")
    sink.set_time(trial=0, iteration=0, sim_time=0.0, pair=0)
    sink.log_model(model)
    sink.log_state(model, data)
    sink.log_cloth(np.zeros((3, 3)), np.array([[0, 1, 2]]))
    sink.log_path("current", np.zeros((2, 3)))
    sink.log_detection(np.zeros(3), np.ones(3), 1.0)
    sink.log_force(np.ones(3), 0.5, 5.0)
    sink.log_person_force(1.0)
    sink.log_energy(0, 1.0)
    sink.log_perception(**_perception())
    log_synthetic_run(
        sink, pair=0, method="kp", paths=[np.zeros((2, 2))], optimal=np.ones((2, 2)), energies=[]
    )
    sink.log_text("hello", "WARN")
    sink.close()


def test_null_sink_accepts_every_call() -> None:
    model = mujoco.MjModel.from_xml_string(SCENE_XML)
    _log_everything(NullSink(), model, mujoco.MjData(model))
    assert isinstance(open_sink(RerunTarget("off")), NullSink)


def test_sink_module_does_not_import_rerun() -> None:
    code = (
        "import sys, dressing_sim.record.sink as s; s.open_sink(s.RerunTarget('off')); "
        "print(any(m == 'rerun' or m.startswith('rerun.') for m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# --- a headless recording read back ----------------------------------------------------


def _perception() -> dict[str, Any]:
    return {
        "depth": np.full((4, 6), 1.5),
        "labels": np.arange(24).reshape(4, 6) % 3,
        "n_labels": 3,
        "detected": {"shoulder": np.array([0.0, 0.2, 1.2]), "elbow": np.array([0.3, 0.2, 1.0])},
        "truth": {"shoulder": np.array([0.0, 0.21, 1.2]), "elbow": np.array([0.3, 0.2, 1.01])},
        "gmm_means": np.zeros((2, 3)),
        "gmm_covariances": np.stack([np.diag([0.01, 0.02, 0.03]), np.eye(3) * 0.01]),
        "start": np.array([0.5, 0.0, 1.0]),
    }


def _read(path: Path) -> dict[str, list[Any]]:
    """Entity path -> its chunks' record batches (rerun.chunk.RrdReader, rerun 0.41)."""
    from rerun.chunk import RrdReader

    batches: dict[str, list[Any]] = defaultdict(list)
    for chunk in RrdReader(path).stream():
        batches[chunk.entity_path].append(chunk.to_record_batch())
    return batches


def test_save_recording_reads_back(tmp_path: Path) -> None:
    model = mujoco.MjModel.from_xml_string(SCENE_XML)
    data = mujoco.MjData(model)
    out = tmp_path / "run.rrd"
    sink = open_sink(parse_rerun_target(("save", str(out))), recording_name="test")
    sink.log_model(model)
    sink.set_context(side="right")
    sink.log_path("initial", np.array([[0.0, 0, 1], [1, 0, 1]]))
    sink.log_path("truth", np.array([[0.0, 0, 1], [1, 0, 1.1]]))
    for step in range(4):
        mujoco.mj_step(model, data)
        sink.set_time(sim_time=data.time)
        sink.log_state(model, data)
        sink.log_force(np.array([0.1, 0.2, step]), 0.1 * step, 5.0)
        sink.log_person_force(0.5 * step, 0.25 * step)
    sink.log_path("executed", np.array([[0.0, 0], [0.5, 0.1]]))  # 2D: lifted to z = 0
    sink.log_detection(np.array([0.5, 0, 1]), np.array([0, 0, -6.0]), 6.0)
    energies = [12.5, 7.25, 3.0]
    for iteration, energy in enumerate(energies):
        sink.log_path("current", np.array([[0.0, 0, 1], [0.5, 0, 1 + 0.1 * iteration]]))
        sink.log_energy(iteration, energy)
    sink.log_perception(**_perception(), label_names=["background", "arm", "torso"])
    sink.log_text("done")
    sink.close()

    from rerun.chunk import RrdReader

    assert RrdReader(out).blueprints(), "the layout travels with the file"
    batches = _read(out)
    expected = {
        "/world/static/geoms/floor",
        "/world/arm/upper",
        "/world/arm/upper/geoms/upper_capsule",
        "/world/crate/geoms/geom_2",
        "/world/paths/right/initial",
        "/world/paths/right/truth",
        "/world/paths/right/current",
        "/world/paths/right/executed",
        "/world/detections/right",
        "/signals/force/right/x",
        "/signals/force/right/norm",
        "/signals/force/right/windowed",
        "/signals/force/right/threshold",
        "/signals/person_force/right",
        "/signals/person_force/right/sustained",
        "/signals/energy/right",
        "/perception",
        "/perception/right/depth",
        "/perception/right/labels",
        "/world/perception/right/joints_detected",
        "/world/perception/right/joints_true",
        "/world/perception/right/gmm",
        "/world/perception/right/start",
        "/log",
    }
    assert expected <= set(batches), expected - set(batches)

    iterations, values = [], []
    for batch in batches["/signals/energy/right"]:
        if "iteration" in batch.schema.names:
            iterations += batch.column("iteration").to_pylist()
            values += [row[0] for row in batch.column("Scalars:scalars").to_pylist()]
    assert iterations == [0, 1, 2]
    assert values == energies

    # The crate is welded to the world: one static pose, not one per frame.
    poses = batches["/world/arm/upper"]
    assert sum(b.num_rows for b in poses) == 4
    last = next(b for b in poses if "Transform3D:translation" in b.schema.names)
    translation = last.column("Transform3D:translation").to_pylist()[-1][0]
    quaternion = last.column("Transform3D:quaternion").to_pylist()[-1][0]
    body = model.body("arm/upper").id
    np.testing.assert_allclose(translation, data.xpos[body], rtol=1e-6)
    np.testing.assert_allclose(quaternion, data.xquat[body][[1, 2, 3, 0]], rtol=1e-6)
    assert "/world/crate" in batches
    assert all("sim_time" not in b.schema.names for b in batches["/world/crate"])


def test_log_synthetic_run_writes_iterations(tmp_path: Path) -> None:
    out = tmp_path / "synthetic.rrd"
    sink = open_sink(RerunTarget("save", str(out)))
    paths = [np.array([[0.0, 0.0], [1.0, k * 0.1]]) for k in range(4)]
    log_synthetic_run(
        sink,
        pair=3,
        method="kp",
        paths=paths,
        optimal=np.array([[0.0, 0], [1, 0.5]]),
        energies=[3.0, 2.0, 1.0],
    )
    sink.close()
    batches = _read(out)
    base = "/synthetic/kp/pair_3"
    path_iterations = [
        i for b in batches[f"{base}/path"] for i in b.column("iteration").to_pylist()
    ]
    assert path_iterations == [0, 1, 2, 3]
    energy = [b for b in batches[f"{base}/energy"] if "iteration" in b.schema.names]
    assert [i for b in energy for i in b.column("iteration").to_pylist()] == [1, 2, 3]
    assert all("pair" in b.schema.names for b in energy)
    assert f"{base}/optimal" in batches
    with pytest.raises(ValueError, match="energies"):
        log_synthetic_run(
            NullSink(), pair=0, method="kp", paths=paths, optimal=paths[0], energies=[]
        )


# --- failures become RecordingError ----------------------------------------------------


def test_spawn_without_viewer_binary(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    empty = tmp_path / "empty-bin"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))
    with pytest.raises(RecordingError, match="cannot spawn the viewer") as info:
        open_sink(RerunTarget("spawn"))
    assert "\n" not in str(info.value)


def _unused_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port: int = probe.getsockname()[1]
    return port


def test_connect_to_unused_port() -> None:
    url = f"rerun+http://127.0.0.1:{_unused_port()}/proxy"
    with pytest.raises(RecordingError, match="no viewer answers") as info:
        open_sink(parse_rerun_target(("connect", url)))
    assert "\n" not in str(info.value)


def test_every_sink_call_on_a_recording(tmp_path: Path) -> None:
    model = mujoco.MjModel.from_xml_string(SCENE_XML)
    out = tmp_path / "all.rrd"
    _log_everything(open_sink(RerunTarget("save", str(out))), model, mujoco.MjData(model))
    batches = _read(out)
    assert "/world/paths/kp/right/current" in batches
    assert "/world/jacket" in batches
    assert os.path.getsize(out) > 0


def test_connect_to_a_listening_server() -> None:
    import rerun as rr

    # An in-process gRPC server (what `rerun` runs) stands in for a viewer.
    port = _unused_port()
    server = rr.RecordingStream("server", recording_id=uuid.uuid4())
    server.serve_grpc(grpc_port=port)
    sink = open_sink(parse_rerun_target(("connect", f"rerun+http://127.0.0.1:{port}/proxy")))
    sink.log_energy(0, 1.0)
    sink.close()


def test_every_geom_type_is_drawn(tmp_path: Path) -> None:
    xml = """
    <mujoco>
      <asset><mesh name="tet" vertex="0 0 0  0.1 0 0  0 0.1 0  0 0 0.1"/></asset>
      <worldbody>
        <body name="parts" pos="0 0 1">
          <freejoint/>
          <geom name="cyl" type="cylinder" size="0.02 0.1"/>
          <geom name="ball" type="sphere" size="0.05" pos="0.2 0 0"/>
          <geom name="egg" type="ellipsoid" size="0.05 0.03 0.02" pos="0.4 0 0"/>
          <geom name="tet" type="mesh" mesh="tet" pos="0.6 0 0"/>
          <geom name="ghost" type="sphere" size="0.05" rgba="1 1 1 0"/>
        </body>
      </worldbody>
    </mujoco>
    """
    model = mujoco.MjModel.from_xml_string(xml)
    out = tmp_path / "geoms.rrd"
    sink = open_sink(RerunTarget("save", str(out)))
    sink.log_model(model)
    sink.close()
    drawn = {p.rsplit("/", 1)[-1] for p in _read(out) if "/geoms/" in p}
    assert drawn == {"cyl", "ball", "egg", "tet"}


# --- defects found by the recording audit ----------------------------------------------


def _rows(batches: list[Any], column: str) -> list[Any]:
    """``column`` over the timed rows of an entity's chunks (static chunks have no timelines)."""
    return [v for b in batches if column in b.schema.names for v in b.column(column).to_pylist()]


def _seconds(values: list[Any]) -> list[float]:
    return [v.total_seconds() for v in values]


def _labels_image(batch: Any, row: int = 0) -> np.ndarray:
    """A SegmentationImage row read back: uint16 little-endian bytes of (height, width)."""
    fmt = batch.column("SegmentationImage:format").to_pylist()[row][0]
    raw = np.array(batch.column("SegmentationImage:buffer").to_pylist()[row][0], dtype=np.uint8)
    return raw.view("<u2").reshape(fmt["height"], fmt["width"])


def _record_two_arms(sink: Any, model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """What a trial logs, both arms, and a synthetic run: without physics."""
    sink.set_time(trial=0, iteration=0, sim_time=0.0)
    sink.log_model(model)
    for k, side in enumerate(("right", "left")):
        sink.set_context(side=side)
        view = _perception()
        view["depth"] = np.full((4, 6), 1.0 + k)
        view["labels"] = np.full((4, 6), k + 1)
        sink.log_perception(**view, label_names=["background", "arm", "torso"])
    for side in ("right", "left"):
        sink.set_context(side=side)
        sink.set_time(iteration=0)
        sink.log_path("truth", np.array([[0.0, 0, 1], [1, 0, 1.1]]))
        sink.log_path("initial", np.array([[0.0, 0, 1], [1, 0, 1]]))
        for _ in range(3):
            mujoco.mj_step(model, data)
            sink.set_time(sim_time=data.time)
            sink.log_state(model, data)
            sink.log_force(np.array([0.1, 0.2, 0.3]), 0.1, 5.0)
            sink.log_person_force(0.5, 0.25)
            sink.log_cloth(np.zeros((3, 3)), np.array([[0, 1, 2]]))
        sink.set_time(iteration=1)
        sink.log_path("current", np.array([[0.0, 0, 1], [1, 0, 1.05]]))
        sink.log_path("executed", np.array([[0.0, 0, 1], [1, 0, 1.02]]))
        sink.log_energy(1, 2.0)
        sink.log_detection(np.array([0.5, 0, 1]), np.array([0, 0, -6.0]), 6.0)
    sink.set_context()
    log_synthetic_run(
        sink,
        pair=0,
        method="kp",
        paths=[np.zeros((2, 2)), np.ones((2, 2))],
        optimal=np.ones((2, 2)),
        energies=[1.0],
    )
    sink.log_text("done")
    sink.close()


def _views(part: Any) -> list[Any]:
    import rerun.blueprint as rrb

    if isinstance(part, rrb.View):
        return [part]
    return [v for sub in part.contents for v in _views(sub)]


def _included(expression: str, origin: str, path: str) -> bool:
    """rerun 0.41's query semantics: an exact path, or a trailing ``/**`` for a subtree."""
    rule = expression.strip()
    assert not rule.startswith("-"), rule
    rule = "/" + rule.removeprefix("+").strip().replace("$origin", origin).strip("/")
    if rule.endswith("/**"):
        base = rule[: -len("/**")]
        assert "*" not in base, f"{expression!r}: `*` is supported only as a trailing /**"
        return path == base or path.startswith(base + "/")
    assert "*" not in rule, f"{expression!r}: `*` is supported only as a trailing /**"
    return path == rule


def test_every_view_of_the_layout_shows_logged_data(tmp_path: Path) -> None:
    from dressing_sim.record.rerun_sink import blueprint

    model = mujoco.MjModel.from_xml_string(SCENE_XML)
    out = tmp_path / "layout.rrd"
    _record_two_arms(open_sink(RerunTarget("save", str(out))), model, mujoco.MjData(model))
    batches = _read(out)
    logged = set(batches)
    bp = blueprint()
    views = _views(bp.root_container)
    assert len(views) >= 10
    for view in views:
        contents = view.contents
        expressions = [contents] if isinstance(contents, str) else list(contents)
        shown = {p for p in logged if any(_included(e, str(view.origin), p) for e in expressions)}
        assert shown, f"view {view.name!r} shows nothing"
    by_name = {str(v.name): v for v in views}
    energy = by_name["synthetic energy"]
    assert _included(str(energy.contents), str(energy.origin), "/synthetic/kp/pair_0/energy")
    # The time panel opens on a timeline that the trial's data is on.
    assert bp.time_panel.timeline in batches["/world/paths/right/current"][0].schema.names


def test_perception_of_each_arm_has_its_own_entities(tmp_path: Path) -> None:
    model = mujoco.MjModel.from_xml_string(SCENE_XML)
    out = tmp_path / "perception.rrd"
    _record_two_arms(open_sink(RerunTarget("save", str(out))), model, mujoco.MjData(model))
    batches = _read(out)
    for k, side in enumerate(("right", "left")):
        depth = batches[f"/perception/{side}/depth"]
        labels = batches[f"/perception/{side}/labels"]
        assert sum(b.num_rows for b in labels) == 1
        np.testing.assert_array_equal(_labels_image(labels[0]), np.full((4, 6), k + 1))
        assert _rows(depth, "iteration") == [0]
        assert _seconds(_rows(depth, "sim_time")) == [0.0]
        for leaf in ("joints_detected", "joints_true", "gmm", "start"):
            assert f"/world/perception/{side}/{leaf}" in batches
    # One class table on the common parent serves both arms' label images.
    context = batches["/perception"][0].column("AnnotationContext:context").to_pylist()[0][0]
    names = [c["class_description"]["info"]["label"] for c in context]
    assert names == ["background", "arm", "torso"]


def test_pose_estimate_keeps_the_forest_label_image() -> None:
    from dataclasses import replace

    from dressing_sim.vision.depth import DepthFrame
    from dressing_sim.vision.pose import PoseEstimator

    labels = np.zeros((4, 6), dtype=np.int64)
    labels[1:3, 2:4] = 1  # torso pixels, no arm: no joints

    class Forest:
        fitted = True

        def predict(self, frame: Any) -> np.ndarray:
            return labels

    frame = DepthFrame(
        depth=np.full((4, 6), 1.5, dtype=np.float32),
        geom_id=np.zeros((4, 6), dtype=np.int32),
        fx=100.0,
        fy=100.0,
        cx=3.0,
        cy=2.0,
        cam_pos=np.zeros(3),
        cam_mat=np.eye(3),
        max_depth=3.0,
    )
    forest: Any = Forest()
    estimate = PoseEstimator(forest).estimate(frame)
    assert estimate.labels is not None
    np.testing.assert_array_equal(estimate.labels, labels)
    # The image is not part of the estimate's value.
    assert estimate == replace(estimate, labels=None)
    assert "labels" not in repr(estimate)


def test_detections_of_one_iteration_are_one_batch(tmp_path: Path) -> None:
    out = tmp_path / "detections.rrd"
    sink = open_sink(RerunTarget("save", str(out)))
    sink.set_context(side="right")
    sink.set_time(trial=0, iteration=1, sim_time=4.0)
    for k in range(3):
        sink.log_detection(np.array([0.1 * k, 0, 1]), np.array([0, 0, -1.0 - k]), 1.0 + k)
    sink.set_time(iteration=1)  # the same time point: still the same batch
    sink.log_detection(np.array([0.5, 0, 1]), np.array([0, 0, -9.0]), 9.0)
    sink.set_time(iteration=2)
    sink.log_detection(np.array([0.7, 0, 1]), np.array([0, 0, -2.0]), 2.0)
    sink.set_context(side="left")  # a new context flushes too
    sink.log_detection(np.array([0.9, 0, 1]), np.array([0, 0, -3.0]), 3.0)
    sink.close()
    batches = _read(out)
    right = [
        b for b in batches["/world/detections/right"] if "Clear:is_recursive" not in b.schema.names
    ]
    assert _rows(right, "iteration") == [1, 2]
    labels = _rows(right, "Arrows3D:labels")
    assert labels == [["1.0 N", "2.0 N", "3.0 N", "9.0 N"], ["2.0 N"]]
    points = _rows(right, "Points3D:positions")
    assert len(points[0]) == 4 and len(_rows(right, "Arrows3D:vectors")[0]) == 4
    np.testing.assert_allclose(_rows(right, "Arrows3D:vectors")[1], [[0, 0, -0.02]])
    assert _rows(batches["/world/detections/left"], "Arrows3D:labels") == [["3.0 N"]]


def _shown_detections(batches: list[Any], at: float) -> list[str]:
    """The detection labels the viewer shows at run_time ``at`` (s): rerun's latest-at, the
    latest row at or before it, the later-logged row winning a tie; a Clear shows none."""
    rows: list[tuple[float, bytes, list[str]]] = []
    for b in batches:
        times = _seconds(b.column("run_time").to_pylist())
        ids = b.column("rerun.controls.RowId").to_pylist()
        has = "Arrows3D:labels" in b.schema.names
        labels = b.column("Arrows3D:labels").to_pylist() if has else [[] for _ in times]
        rows += zip(times, ids, labels, strict=True)
    before = [r for r in rows if r[0] <= at]
    return max(before, key=lambda r: (r[0], r[1]))[2] if before else []


def test_an_iteration_without_detections_shows_none(tmp_path: Path) -> None:
    out = tmp_path / "stale.rrd"
    sink = open_sink(RerunTarget("save", str(out)))
    sink.set_time(trial=0, iteration=0, sim_time=0.0)
    for side, start in (("right", 0.0), ("left", 20.0)):
        sink.set_context(side=side)
        sink.set_time(iteration=0)
        sink.set_time(iteration=1, sim_time=start + 5.0)
        sink.log_detection(np.array([0.5, 0, 1]), np.array([0, 0, -6.0]), 6.0)
        sink.set_time(iteration=2, sim_time=start + 9.0)  # met nothing
        sink.set_time(iteration=3, sim_time=start + 12.0)
        sink.log_detection(np.array([0.5, 0, 1]), np.array([0, 0, -7.0]), 7.0)
    sink.set_time(trial=1, iteration=0, sim_time=0.0)  # run_time 32 s + the trial gap
    sink.close()
    batches = _read(out)
    right = batches["/world/detections/right"]
    left = batches["/world/detections/left"]
    # Iteration 2 shows nothing, not iteration 1's; the left arm leaves the right's alone.
    assert [_shown_detections(right, t) for t in (5, 10, 13, 30)] == [
        ["6.0 N"],
        [],
        ["7.0 N"],
        ["7.0 N"],
    ]
    assert [_shown_detections(left, t) for t in (13, 25, 30, 32)] == [[], ["6.0 N"], [], ["7.0 N"]]
    # A new trial clears both.
    later = 32.0 + TRIAL_GAP
    assert _shown_detections(right, later) == [] and _shown_detections(left, later) == []


def test_trials_of_one_recording_keep_their_own_scene_and_truth(tmp_path: Path) -> None:
    model = mujoco.MjModel.from_xml_string(SCENE_XML)
    out = tmp_path / "trials.rrd"
    sink = open_sink(RerunTarget("save", str(out)))
    for trial in (0, 1):
        data = mujoco.MjData(model)
        sink.set_time(trial=trial, iteration=0, sim_time=0.0)
        sink.log_model(model)
        sink.set_context(side="right")
        sink.log_path("truth", np.array([[0.0, 0, 1], [1, 0, 1.0 + trial]]))
        for _ in range(3):
            mujoco.mj_step(model, data)
            sink.set_time(sim_time=data.time)
            sink.log_state(model, data)
    sink.close()
    batches = _read(out)
    for entity in (
        "/world/paths/right/truth",
        "/world/arm/upper/geoms/upper_capsule",
        "/world/crate",
    ):
        assert _rows(batches[entity], "trial") == [0, 1], entity
    strips = _rows(batches["/world/paths/right/truth"], "LineStrips3D:strips")
    assert [s[0][-1][2] for s in strips] == [1.0, 2.0]  # each trial's own truth
    # run_time: trial 1 begins after trial 0 ended; sim_time restarts.
    poses = batches["/world/arm/upper"]
    trials = _rows(poses, "trial")
    run = _seconds(_rows(poses, "run_time"))
    sim = _seconds(_rows(poses, "sim_time"))
    first = [r for r, t in zip(run, trials, strict=True) if t == 0]
    second = [r for r, t in zip(run, trials, strict=True) if t == 1]
    assert min(second) > max(first)
    assert sim[:3] == sim[3:]
    np.testing.assert_allclose(first, sim[:3])
    # One scene, no timeline: static as before (test_save_recording_reads_back).


def test_run_trials_numbers_the_recording_across_users_and_rules(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    import dressing_sim.dressing.experiment as experiment
    from dressing_sim.dressing.trial import TrialConfig
    from dressing_sim.users import builtin_user

    seen: list[tuple[str, str, int, int | None]] = []

    def fake_trial(
        profile: Any, config: Any, *, trial: int, sink: Any = None, **kw: Any
    ) -> dict[str, Any]:
        seen.append((profile.name, config.optimiser, trial, kw.get("recording_trial")))
        return {"user": profile.name, "optimiser": config.optimiser, "trial": trial}

    monkeypatch.setattr(experiment, "run_trial", fake_trial)
    configs = [TrialConfig(optimiser=o, perception="truth") for o in ("adam", "sgd")]
    users = [builtin_user("user1"), builtin_user("user2")]
    records = experiment.run_trials(users, configs, 2, tmp_path, sink=NullSink())
    assert [r["trial"] for r in records] == [0, 1] * 4  # the records keep their own numbers
    assert [s[3] for s in seen] == list(range(8))  # unique on the recording's timeline
    assert seen[2] == ("user1", "sgd", 0, 2)


def test_run_trial_starts_every_timeline() -> None:
    from dressing_sim.dressing.trial import TrialConfig, run_trial
    from dressing_sim.users import builtin_user

    class Started(Exception):
        pass

    class First(NullSink):
        def __init__(self) -> None:
            self.times: dict[str, Any] = {}
            self.text = ""

        def set_time(self, **kw: Any) -> None:
            self.times.update({k: v for k, v in kw.items() if v is not None})

        def log_text(self, text: str, level: str = "INFO") -> None:
            self.text = text
            raise Started  # stop before the scene is built: no physics

    sink = First()
    with pytest.raises(Started):
        run_trial(builtin_user("user2"), TrialConfig(), trial=1, sink=sink, recording_trial=7)
    assert sink.times == {"trial": 7, "iteration": 0, "sim_time": 0.0}
    assert "user2" in sink.text and "trial 1" in sink.text


@pytest.mark.parametrize(
    "url", ["rerun+http://127.0.0.1/proxy", "rerun+https://viewer.invalid/proxy", "rerun://h/proxy"]
)
def test_connect_check_uses_the_sdk_default_port(monkeypatch: pytest.MonkeyPatch, url: str) -> None:
    import dressing_sim.record.rerun_sink as rerun_sink

    tried: list[tuple[str, int]] = []

    def refuse(address: tuple[str, int], timeout: float = 0.0) -> Any:
        tried.append(address)
        raise ConnectionRefusedError("refused")

    monkeypatch.setattr(rerun_sink.socket, "create_connection", refuse)
    with pytest.raises(RecordingError, match="no viewer answers"):
        open_sink(RerunTarget("connect", url))
    assert [port for _, port in tried] == [9876]


def test_save_to_a_missing_folder_is_a_recording_error(tmp_path: Path) -> None:
    # A RerunTarget made directly skips parse_rerun_target's folder check.
    with pytest.raises(RecordingError, match="cannot save") as info:
        open_sink(RerunTarget("save", str(tmp_path / "gone" / "run.rrd")))
    assert "\n" not in str(info.value)
