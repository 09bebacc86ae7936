"""experiments/solver_cap.py: its caps, and that setting a cap on the model is compiling it."""

from __future__ import annotations

import contextlib
import dataclasses
from types import ModuleType

import mujoco
import numpy as np
import pytest
from experiment_scripts import load_experiment

from dressing_sim.dressing.trial import TrialConfig
from dressing_sim.errors import ConfigError
from dressing_sim.scene import compose
from dressing_sim.users import builtin_user


@pytest.fixture(scope="module")
def sc() -> ModuleType:
    return load_experiment("solver_cap")


def test_caps_are_checked_as_the_jacket_checks_them(sc: ModuleType) -> None:
    assert sc.check_caps([15, 30, 100]) == [15, 30, 100]
    with pytest.raises(ConfigError, match=r"--caps: solver_iterations: .*\[5, 1000\]"):
        sc.check_caps([3])
    with pytest.raises(ConfigError, match="--caps: each cap once"):
        sc.check_caps([30, 30])


def test_a_cap_set_on_the_model_is_the_cap_compiled_in(
    sc: ModuleType, monkeypatch: pytest.MonkeyPatch
) -> None:
    profile = builtin_user("user1")
    config = TrialConfig(jacket="coarse")
    patched = sc.build(profile, config, 8)
    built_in = compose.SceneOptions.jacket_options
    monkeypatch.setattr(
        compose.SceneOptions,
        "jacket_options",
        lambda self: dataclasses.replace(built_in(self), solver_iterations=8),
    )
    compiled = compose.build_scene(profile.body, compose.SceneOptions(jacket="coarse"))
    assert patched.model.opt.iterations == compiled.model.opt.iterations == 8
    # The whole compiled model, byte for byte, so the cap is the only thing set.
    images = []
    for scene in (patched, compiled):
        buffer = np.zeros(mujoco.mj_sizeModel(scene.model), dtype=np.uint8)
        mujoco.mj_saveModel(scene.model, None, buffer)
        images.append(buffer)
    assert np.array_equal(images[0], images[1])
    # ...and the comparison sees a cap: the built-in one gives another image.
    default = sc.build(profile, config, 30)
    buffer = np.zeros(mujoco.mj_sizeModel(default.model), dtype=np.uint8)
    mujoco.mj_saveModel(default.model, None, buffer)
    assert not np.array_equal(buffer, images[0])


# A chain of boxes dropped on a floor: its contacts give the CG solver work, a force sensor and
# a contact sensor give it readings to compare.
_CHAIN = """
<mujoco>
  <option solver="CG" iterations="{cap}" tolerance="1e-8"/>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="b0" pos="0 0 0.3">
      <freejoint/>
      <geom type="box" size="0.1 0.1 0.05" mass="1"/>
      <site name="s0"/>
      <body name="b1" pos="0.05 0 0.12">
        <joint type="ball"/>
        <geom type="box" size="0.08 0.08 0.05" mass="1"/>
        <body name="b2" pos="0.04 0 0.12">
          <joint type="ball"/>
          <geom type="box" size="0.06 0.06 0.05" mass="1"/>
        </body>
      </body>
    </body>
  </worldbody>
  <sensor>
    <force site="s0"/>
    <contact geom1="floor" reduce="netforce" data="force"/>
  </sensor>
</mujoco>
"""


def _run(sc: ModuleType, cap: int, watched: bool) -> tuple[np.ndarray, object]:
    model = mujoco.MjModel.from_xml_string(_CHAIN.format(cap=cap))
    data = mujoco.MjData(model)
    with sc.reading_error(model) if watched else contextlib.nullcontext() as seen:
        for _ in range(400):
            mujoco.mj_step(model, data)
    return data.qpos.copy(), seen


def test_the_watch_changes_nothing_and_sees_an_unconverged_solve(sc: ModuleType) -> None:
    step = mujoco.mj_step
    plain, _ = _run(sc, 1, watched=False)
    qpos, seen = _run(sc, 1, watched=True)
    assert mujoco.mj_step is step  # restored
    assert np.array_equal(plain, qpos)  # the converged solves are on a copy
    got = seen.summary()
    assert got["steps"] == 400 and got["reference_at_cap"] == 0
    # One iteration on a box landing on the floor is far from converged...
    assert got["person"]["error_max"] > 1.0 and got["wrist"]["error_max"] > 1.0
    # ...and the reference is the converged solve: given the reference's own settings, a step
    # solves the same state to the same sensors.
    model = mujoco.MjModel.from_xml_string(_CHAIN.format(cap=sc.REFERENCE_ITERATIONS))
    model.opt.tolerance = sc.REFERENCE_TOLERANCE
    data = mujoco.MjData(model)
    with sc.reading_error(model) as same:
        for _ in range(400):
            mujoco.mj_step(model, data)
    assert max(same.error["person"]) == 0.0 and max(same.error["wrist"]) == 0.0
