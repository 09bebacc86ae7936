"""Benchmark of one full dressing trial: wall time, its split, memory, and the cost of recording.

Each repeat runs the same trial (same user, config and seed) once without recording and once
saving a rerun recording, in alternating order, so the overhead is a ratio measured on the
same machine at the same time. Figures are medians over the repeats. Memory is the process's
peak resident set: what one ``--jobs`` worker needs.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from dressing_sim.dressing.trial import TrialConfig, run_trial
from dressing_sim.provenance import peak_rss_mb
from dressing_sim.scene.bench import step_stats
from dressing_sim.scene.compose import DressingScene
from dressing_sim.users import UserProfile


def bench_trial(
    profile: UserProfile, config: TrialConfig, *, repeats: int = 3, record: bool = True
) -> dict[str, Any]:
    """Median wall time of a trial, its physics / IK / other split, and recording overhead."""
    from dressing_sim.record.sink import RerunTarget, open_sink
    from dressing_sim.scene.compose import SceneOptions, build_scene

    plain: list[dict[str, Any]] = []
    logged: list[float] = []
    sizes: list[int] = []
    build: list[float] = []
    rss_plain: float | None = None  # before any recording has been made
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeats):
            order = (False, True) if k % 2 == 0 else (True, False)
            for with_sink in order if record else (False,):
                t0 = time.perf_counter()
                scene = build_scene(profile.body, SceneOptions(jacket=config.jacket))
                build.append(time.perf_counter() - t0)
                if with_sink:
                    path = Path(tmp) / f"trial{k}.rrd"
                    sink = open_sink(RerunTarget("save", str(path)))
                    t0 = time.perf_counter()
                    run_trial(profile, config, sink=sink, scene=scene)
                    sink.close()
                    logged.append(time.perf_counter() - t0)
                    sizes.append(path.stat().st_size)
                else:
                    t0 = time.perf_counter()
                    rec = run_trial(profile, config, scene=scene)
                    rec["bench_wall"] = time.perf_counter() - t0
                    plain.append(rec)
                    if not logged:
                        rss_plain = peak_rss_mb()
    wall = statistics.median(r["bench_wall"] for r in plain)
    split = {
        key: statistics.median(r["timing"][key] for r in plain)
        for key in ("physics", "ik", "other", "sim_time")
    }
    out: dict[str, Any] = {
        "user": profile.name,
        "jacket": config.jacket,
        "perception": config.perception,
        "repeats": repeats,
        "wall": wall,
        "walls": [r["bench_wall"] for r in plain],
        "scene_build": statistics.median(build),
        "split": split,
        "real_time_factor": split["sim_time"] / wall if wall > 0 else 0.0,
        "termination": plain[0]["termination"],
        "iterations": plain[0]["iterations"],
        "arms": [(a["side"], a["termination"], int(a["iterations"])) for a in plain[0]["arms"]],
        "beyond_jacket_reach": config.beyond_jacket_reach,
        "peak_person_force": float(plain[0]["peak_person_force"]),
        "peak_person_force_sustained": float(plain[0]["peak_person_force_sustained"]),
        "peak_rss_mb": rss_plain,
    }
    if record and logged:
        out["wall_recorded"] = statistics.median(logged)
        out["overhead"] = statistics.median(logged) / wall - 1.0
        out["recording_mb"] = statistics.median(sizes) / 1e6
        out["peak_rss_recorded_mb"] = peak_rss_mb()
    return out


def profile_physics(
    profile: UserProfile, config: TrialConfig, *, scene: DressingScene | None = None
) -> dict[str, Any]:
    """One more trial under :func:`step_stats`: where mj_step's time goes, and the solver.

    ``scene`` is built for the trial when not given (give one to change its model first)."""
    from dressing_sim.scene.compose import SceneOptions, build_scene

    scene = scene or build_scene(profile.body, SceneOptions(jacket=config.jacket))
    with step_stats() as stats:
        run_trial(profile, config, scene=scene)
    return stats.summary(int(scene.model.opt.iterations))


def format_physics(result: dict[str, Any]) -> str:
    stages = [
        f"{stage} {share:.0%}"
        + (" (" + ", ".join(f"{k} {v:.0%}" for k, v in parts.items()) + ")" if parts else "")
        for stage, (share, parts) in result["shares"].items()
    ]
    lines = [
        "  physics, one more trial under MuJoCo's timers (shares of mj_step): "
        + (
            ", ".join(stages)
            if stages
            else "timers not available (the data was reset during the trial)"
        ),
        f"  constraint solver: median {result['iterations_median']:.0f} iterations "
        f"(10th percentile {result['iterations_p10']:.0f}), at its cap of "
        f"{result['iteration_cap']} in {result['at_cap']:.0%} of {result['steps']} steps; "
        f"median {result['rows_median']:.0f} rows, {result['equality_rows_median']:.0f} of "
        "them equalities",
    ]
    return "\n".join(lines) + "\n"


def format_bench(result: dict[str, Any]) -> str:
    s = result["split"]
    lines = [
        f"trial benchmark: {result['user']}, {result['jacket']} jacket, perception "
        f"{result['perception']}, {result['repeats']} repeats (median)",
        f"  wall per trial: {result['wall']:.2f} s (runs: "
        + ", ".join(f"{w:.2f}" for w in result["walls"])
        + f"); scene build {result['scene_build']:.2f} s",
        f"  split: physics {s['physics']:.2f} s, IK {s['ik']:.2f} s, other {s['other']:.2f} s; "
        f"simulated {s['sim_time']:.1f} s ({result['real_time_factor']:.2f}x real time)",
        "  outcome: "
        + ", ".join(f"{side} {term} ({it} iterations)" for side, term, it in result["arms"])
        + (
            " (second arm attempted beyond the jacket's reach)"
            if result["beyond_jacket_reach"]
            else ""
        )
        + f"; peak force on the person {result['peak_person_force']:.1f} N (one tick), "
        f"{result['peak_person_force_sustained']:.1f} N (force-window mean)",
    ]
    if result["peak_rss_mb"] is not None:
        lines.append(
            f"  peak memory of the process: {result['peak_rss_mb']:.0f} MB (resident), what "
            "one --jobs worker needs"
        )
    if "overhead" in result:
        recorded = result["peak_rss_recorded_mb"]
        lines.append(
            f"  with a saved rerun recording: {result['wall_recorded']:.2f} s "
            f"({100 * result['overhead']:+.1f}%), file {result['recording_mb']:.1f} MB"
            + (f", peak memory {recorded:.0f} MB" if recorded is not None else "")
        )
    return "\n".join(lines) + "\n"
