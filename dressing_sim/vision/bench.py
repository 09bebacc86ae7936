"""Timing of the vision pipeline: ``python -m dressing_sim.vision.bench``.

Prints the median wall time per depth image (ray casting, with the jacket), per feature
extraction (against the plain formula, as a ratio measured in the same run), and per pose
estimate (forest prediction + joint extraction) over several runs; and the movement-space
fit on one BLAS thread against OpenBLAS's default thread count (a ratio measured in the same
run), optionally with another process spinning (``--busy``), as under ``--jobs``.

No thread limit is set for the first three: the ray cast and the forest (``n_jobs=1``) run
on one thread, while NumPy's matrix products may use OpenBLAS's default threads. Only the
movement-space fit is held to one thread (by ``fit_movement_space`` itself).
"""

from __future__ import annotations

import argparse
import multiprocessing
import statistics
import sys
import time
from collections.abc import Callable, Sequence

import numpy as np

from dressing_sim._checks import integer
from dressing_sim.errors import DressingSimError
from dressing_sim.scene.compose import SceneOptions, build_scene
from dressing_sim.scene.human import HumanBody
from dressing_sim.vision.depth import CameraConfig, DepthFrame, capture_depth
from dressing_sim.vision.forest import (
    BG_DEPTH,
    foreground_mask,
    pixel_features,
    prepared_depth,
    randomise_scene,
)
from dressing_sim.vision.movement import MovementSpace, fit_movement_space, mixture_model
from dressing_sim.vision.pose import PoseEstimator


def median_time(fn: Callable[[], object], runs: int) -> float:
    """Median wall time of ``fn`` over ``runs`` calls (s), after one warm-up call."""
    fn()
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def plain_pixel_features(
    frame: DepthFrame,
    image: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
) -> np.ndarray:
    """The features as first written (both probes, 64-bit indices): the baseline to beat."""
    h, w = image.shape
    d = image[rows, cols].astype(np.float64)
    flat = np.concatenate([image.ravel(), np.array([BG_DEPTH], dtype=np.float32)])

    def probe(off: np.ndarray) -> np.ndarray:
        pr = rows[:, None] + np.rint(off[None, :, 0] * (frame.fy / d)[:, None]).astype(np.int64)
        pc = cols[:, None] + np.rint(off[None, :, 1] * (frame.fx / d)[:, None]).astype(np.int64)
        inside = (pr >= 0) & (pr < h) & (pc >= 0) & (pc < w)
        return flat[np.where(inside, pr * w + pc, h * w)]

    out = np.empty((len(rows), u.shape[0] + 3), dtype=np.float32)
    out[:, : u.shape[0]] = probe(u) - probe(v)
    out[:, -3] = d
    out[:, -2] = (cols - frame.cx) * d / frame.fx
    out[:, -1] = -(rows - frame.cy) * d / frame.fy
    return out


def feature_speedup(
    frame: DepthFrame, u: np.ndarray, v: np.ndarray, runs: int
) -> tuple[float, float, int]:
    """Median time of :func:`pixel_features` (s), its median speed-up over the plain formula
    (alternating runs), and the number of foreground pixels. Checks the values are equal."""
    fg = foreground_mask(frame)
    rows, cols = np.nonzero(fg)
    image = prepared_depth(frame, fg)
    if not np.array_equal(
        pixel_features(frame, image, rows, cols, u, v),
        plain_pixel_features(frame, image, rows, cols, u, v),
    ):
        raise AssertionError("pixel_features differs from the plain formula")
    fast, ratios = [], []
    for _ in range(runs):
        t0 = time.perf_counter()
        plain_pixel_features(frame, image, rows, cols, u, v)
        t1 = time.perf_counter()
        pixel_features(frame, image, rows, cols, u, v)
        t2 = time.perf_counter()
        fast.append(t2 - t1)
        ratios.append((t1 - t0) / (t2 - t1))
    return statistics.median(fast), statistics.median(ratios), len(rows)


def _spin() -> None:
    while True:
        pass


def _fit_default_threads(points: np.ndarray, max_components: int) -> list[np.ndarray]:
    # fit_movement_space's fits without its thread limit (and without the BIC, so if anything
    # this side does less work).
    return [mixture_model(k, 0).fit(points).means_ for k in range(1, max_components + 1)]


def movement_fit_speedup(runs: int, busy: bool) -> tuple[float, float, float]:
    """Median time of :func:`fit_movement_space` on 60 hand positions (s), the median time
    of the same fits on the default thread count, and the median ratio (alternating runs).
    With ``busy`` another process spins on a core meanwhile. Checks the fits are equal."""
    rng = np.random.default_rng(0)
    points = np.vstack(
        [
            rng.normal([0.45, -0.25, 0.95], 0.03, size=(40, 3)),
            rng.normal([0.30, -0.45, 1.25], 0.03, size=(20, 3)),
        ]
    )
    k_max = 6
    space: MovementSpace = fit_movement_space(points, max_components=k_max, seed=0)
    if not np.array_equal(_fit_default_threads(points, k_max)[space.n_components - 1], space.means):
        raise AssertionError("the one-thread fit differs from the default-thread fit")
    spinner = multiprocessing.Process(target=_spin, daemon=True) if busy else None
    if spinner is not None:
        spinner.start()
    try:
        one, default, ratios = [], [], []
        for _ in range(runs):
            t0 = time.perf_counter()
            _fit_default_threads(points, k_max)
            t1 = time.perf_counter()
            fit_movement_space(points, max_components=k_max, seed=0)
            t2 = time.perf_counter()
            one.append(t2 - t1)
            default.append(t1 - t0)
            ratios.append((t1 - t0) / (t2 - t1))
    finally:
        if spinner is not None:
            spinner.terminate()
            spinner.join()
    return statistics.median(one), statistics.median(default), statistics.median(ratios)


def run_bench(*, runs: int = 20, width: int = 160, height: int = 120, busy: bool = False) -> None:
    """Time the pipeline and print the figures (see the module docstring).

    Raises:
        ConfigError: ``runs`` < 1, or a width or height the depth camera refuses; both
            before anything is built or timed.
    """
    integer("runs", runs, 1)  # statistics.median needs at least one time
    camera = CameraConfig(width=width, height=height)
    estimator = PoseEstimator.load_or_train()
    scene = build_scene(HumanBody.default(), SceneOptions(jacket="coarse"))
    randomise_scene(scene, np.random.default_rng(0), occluders=True)
    cam = scene.handles.top_camera
    frame = capture_depth(scene.model, scene.data, cam, camera)
    t_depth = median_time(lambda: capture_depth(scene.model, scene.data, cam, camera), runs)
    forest = estimator.forest
    t_feat, speedup, pixels = feature_speedup(frame, forest.u, forest.v, runs)
    t_pred = median_time(lambda: estimator.forest.predict(frame), runs)
    t_pose = median_time(lambda: estimator.estimate(frame), runs)
    print(f"image {width}x{height}, median of {runs} runs")
    print(f"depth image:   {1e3 * t_depth:7.1f} ms")
    print(
        f"features:      {1e3 * t_feat:7.1f} ms ({pixels} pixels; {speedup:.2f}x the plain "
        "formula, same values)"
    )
    print(f"forest labels: {1e3 * t_pred:7.1f} ms (features + trees)")
    print(f"pose estimate: {1e3 * t_pose:7.1f} ms (labels + joints)")
    fit_runs = max(3, runs // 4)
    t_one, t_default, ratio = movement_fit_speedup(fit_runs, busy)
    print(
        f"movement fit:  {1e3 * t_one:7.1f} ms on one thread, {1e3 * t_default:.1f} ms on "
        f"OpenBLAS's default threads ({ratio:.1f}x; same fit; median of {fit_runs}"
        + (", beside a spinning process)" if busy else ")")
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; bad input prints one line and returns exit code 2, like ``dressing-sim``."""
    parser = argparse.ArgumentParser(
        prog="python -m dressing_sim.vision.bench",
        description=__doc__.splitlines()[0] if __doc__ else None,
    )
    parser.add_argument("--runs", type=int, default=20, help="timed runs per measurement (>= 1)")
    parser.add_argument("--width", type=int, default=160, help="image width (pixels, 8-2048)")
    parser.add_argument("--height", type=int, default=120, help="image height (pixels, 8-2048)")
    parser.add_argument(
        "--busy", action="store_true", help="time the movement-space fit beside a spinning process"
    )
    args = parser.parse_args(argv)
    try:
        run_bench(runs=args.runs, width=args.width, height=args.height, busy=args.busy)
    except DressingSimError as err:
        print(f"{parser.prog}: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
