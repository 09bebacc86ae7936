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
        "/perception/depth",
        "/perception/labels",
        "/world/perception/joints_detected",
        "/world/perception/joints_true",
        "/world/perception/gmm",
        "/world/perception/start",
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
