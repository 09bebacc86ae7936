"""Physics fidelity: the paper's premise that force grows with the path's offset.

Regenerate the figures in the README and docs/physics.md with ``dressing-sim calibrate --user
user1 --offsets 0 0.03 0.06 0.09 [--jacket default]``; this test runs the downward curve only,
with both jackets and landmark perception.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from dressing_sim.dressing.calibrate import calibration_curve
from dressing_sim.dressing.trial import TrialConfig, approach
from dressing_sim.errors import ConfigError
from dressing_sim.users import builtin_user

TAU_F = TrialConfig().force.threshold  # N; the same for both jackets


# The analyses use the coarse jacket; `dressing-sim dress` and `experiment` use the default one.
@pytest.fixture(scope="module", params=["coarse", "default"])
def down(request: pytest.FixtureRequest) -> list[dict[str, Any]]:
    config = TrialConfig(jacket=request.param, perception="truth")
    return calibration_curve(
        builtin_user("user1"), [0.0, 0.03, 0.06], config, direction=np.array([0.0, 0.0, -1.0])
    )


def test_zero_offset_path_stays_under_the_threshold(down: list[dict[str, Any]]) -> None:
    assert down[0]["first_detection"] is None
    assert down[0]["peak_windowed"] < TAU_F
    assert down[0]["status"] == "ok"


def test_the_approach_takes_hand_elbow_and_shoulder() -> None:
    path = np.zeros((6, 3))  # a resampled path, not W0: its points 1 and 2 are not the upper arm
    with pytest.raises(ConfigError, match="w0"):
        approach(None, None, "right", {}, path, TrialConfig())  # type: ignore[arg-type]


def test_force_grows_with_the_offset_below_the_arm(down: list[dict[str, Any]]) -> None:
    # Grows, as the detector sees it: above the true path's force everywhere, and past tau_f
    # at the last offset, never falling back under it. Not sorted: the curve levels off at
    # about 11 N (docs/physics.md: Calibration), and on the level the order of two readings
    # differs between kinds of machine (the default jacket at 3 and 6 cm: 11.54 and 11.41 N
    # on an AMD EPYC with AVX-512).
    peaks = [row["peak_windowed"] for row in down]
    assert all(p > peaks[0] for p in peaks[1:])
    assert peaks[-1] > TAU_F
    first = next(i for i, p in enumerate(peaks) if p > TAU_F)
    assert all(p > TAU_F for p in peaks[first:])
    # 6 cm below is detected; 3 cm is at the edge of the armhole's slack: with the coarse
    # jacket 10.9 N on one machine, 3.9 N on another, with the default one 5.6 N on one and
    # 11.5 N on another (docs/physics.md: Calibration), so it is not asserted.
    assert down[-1]["first_detection"] is not None


@pytest.mark.xfail(
    strict=True,
    reason="known: below the arm the detected force is drag along the motion, and the paper's "
    "update moves the path further down (docs/physics.md: Calibration)",
)
def test_first_update_below_the_arm_points_back_to_the_path(down: list[dict[str, Any]]) -> None:
    detected = [row["first_detection"] for row in down[1:] if row["first_detection"]]
    assert detected
    assert all(d["corrective"] > 0.0 for d in detected)
