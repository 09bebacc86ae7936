"""Golden energy curves: rerun a few fast trials and compare them with stored baselines.

Each baseline is one (user, optimiser, seed) trial in a fast configuration (coarse jacket,
perception from the simulator's landmarks, few iterations). ``update`` runs it at its seed to
get the golden curves, then again under perturbations (other sensor-noise seeds, and a
last-digits nudges of three parameters) to measure how far the unchanged physics drifts, and
stores per quantity ``tolerance = max(floor, K_SPREAD * nudge spread)``; the seed spread is
stored beside it as the scale of trial-to-trial variation. ``check`` reruns every
baseline at its seed and compares, per arm: termination (equal), iteration count (equal), the
energy curve (same length, every iteration within its band), the final path error and the
peak windowed wrist force (bands). experiments/baselines/README.md says why.

Rounding differs between kinds of machine, and contact-rich cloth amplifies it past the bands,
so a kind of machine can keep goldens of its own (``update(this_machine=True)``, under
``machines/<kind>/``); ``check`` uses them there and the folder's own files elsewhere.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from dressing_sim._pool import worker_pool
from dressing_sim.dressing.trial import TrialConfig, run_trial
from dressing_sim.errors import BaselineOnBoundary, ConfigError, DatasetError
from dressing_sim.io import ensure_dir, json_diff, save_figure, write_json_atomic
from dressing_sim.optim.rules import resolve_rule
from dressing_sim.provenance import machine, versions
from dressing_sim.sensing.force import ForceConfig
from dressing_sim.users import builtin_user

FORMAT = "dressing_sim.baseline/1"
COMMAND = "dressing-sim regress update"
BASELINE_DIR = Path(__file__).resolve().parents[1] / "experiments" / "baselines"
"""experiments/baselines/ of the source tree this module belongs to."""
MACHINES = "machines"
"""Subfolder of a baseline folder with the goldens of other kinds of machine, one folder each
(named by :func:`machine_folder`)."""

T_MAX = 4
"""Iterations per arm in a baseline: enough for a curve, few enough for a fast check."""
SPREAD_SEEDS: tuple[int, ...] = (1, 2, 3)
"""Seeds of the independent realisations (sensor noise) that measure the spread."""
NUDGE = 1e-9
"""Relative nudge of the sensor-noise level: a last-digits change, as from another CPU or BLAS."""
K_SPREAD = 2.0
"""Band = K_SPREAD x the largest deviation of a nudged run from the golden one (see the README)."""
ENERGY_FLOOR = 0.05
"""Smallest energy band per iteration (N): 1% of tau_f = 5 N."""
SCALARS: dict[str, tuple[str, float]] = {
    "error_final": ("final error (m)", 0.002),
    "peak_wrist": ("peak wrist F (N)", 0.25),
    "approach_wrist": ("wrist before tare (N)", 0.25),
}
"""Per-arm scalars compared within a band: label and floor. The final error is the sum over the
three waypoints (floor 2 mm); the peak windowed wrist force |F| after the tare (floor 5% of
tau_f) and the largest raw wrist reading before it (the approach, with the jacket's weight in
it) see the physics even when the optimiser meets no resistance and the path never changes."""


@dataclass(frozen=True, kw_only=True)
class Baseline:
    """One golden trial."""

    user: str
    optimiser: str
    seed: int = 0
    perception: str = "truth"
    """"truth" (landmarks; no dependence on the trained forest) or "vision" (the full
    pipeline: its W0 errors give the optimiser real resistances to work on)."""
    w0_offset: float = 0.0
    """W0's elbow and shoulder moved this far below the arm (m; ``TrialConfig.w0_offset``):
    a controlled perception error, so the curve has resistances in it."""
    direction: str = "change"
    """Force vector of a resistance (``ForceConfig.direction``): "change" (the paper's) or
    "signed"."""

    @property
    def name(self) -> str:
        suffix = "" if self.perception == "truth" else f"-{self.perception}"
        if self.w0_offset:
            suffix += f"-low{round(100 * self.w0_offset)}cm"
        if self.direction != "change":
            suffix += f"-{self.direction}"
        if self.seed:
            suffix += f"-seed{self.seed}"
        # Your own rule ("rules.py:MyRule") is named by its ``name`` attribute.
        return f"{self.user}-{resolve_rule(self.optimiser, 'optimiser').name}{suffix}"

    @classmethod
    def from_doc(cls, doc: dict[str, Any], path: Path) -> Baseline:
        """The definition of an added baseline, from its file (see :func:`add`)."""
        try:
            config = doc["config"]
            return cls(
                user=str(doc["user"]),
                optimiser=str(doc["optimiser"]),
                seed=int(doc["seed"]),
                perception=str(config["perception"]),
                w0_offset=float(config["w0_offset"]),
                # Files from before the field ran the paper's vector.
                direction=str(config.get("force", {}).get("direction", "change")),
            )
        except (KeyError, TypeError, ValueError) as err:
            raise _bad(path, f"cannot read the baseline's definition ({err!r})") from None


#: The approach the goldens were made with (m), kept when the trial default moved to 0.05 m:
#: the goldens of every machine folder stay valid, and a host can remake only its own kind's.
BASELINE_APPROACH = 0.10

BASELINES: tuple[Baseline, ...] = (
    Baseline(user="user1", optimiser="adam"),
    Baseline(user="user4", optimiser="adam"),
    Baseline(user="user1", optimiser="sgd"),
    Baseline(user="user4", optimiser="sgd"),
    # Seed 1: at seed 0 nudges change the termination (experiments/baselines/README.md).
    Baseline(user="user4", optimiser="adam", perception="vision", seed=1),
    # Aborts in its first iteration since IK keeps the gripper off the torso: guards that path.
    Baseline(user="user1", optimiser="adam", w0_offset=0.10),
    # Meets one resistance, then aborts: the steady curve with a resistance in it.
    Baseline(user="user6", optimiser="adam", w0_offset=0.08, seed=1),
    # A falling force in iteration 2, turned by --direction signed: converges in 3 where the
    # paper's vector runs to t_max (experiments/baselines/README.md).
    Baseline(user="user6", optimiser="adam", w0_offset=0.10, direction="signed"),
)
BASELINE_NAMES: tuple[str, ...] = tuple(b.name for b in BASELINES)


def baseline_config(b: Baseline) -> TrialConfig:
    """The trial configuration of a baseline (coarse jacket, the approach of BASELINE_APPROACH)."""
    return TrialConfig(
        optimiser=b.optimiser,
        jacket="coarse",
        approach=BASELINE_APPROACH,
        perception=b.perception,
        t_max=T_MAX,
        seed=b.seed,
        w0_offset=b.w0_offset,
        force=ForceConfig(direction=b.direction),
    )


def baselines_in(baseline_dir: Path = BASELINE_DIR) -> tuple[Baseline, ...]:
    """The built-in baselines, then every other baseline file in the folder (added ones)."""
    builtin = set(BASELINE_NAMES)
    added = []
    if Path(baseline_dir).is_dir():
        for path in sorted(Path(baseline_dir).glob("*.json")):
            if path.stem not in builtin:
                b = Baseline.from_doc(load_baseline(path), path)
                try:
                    name = b.name  # resolves the rule
                except ConfigError as err:
                    # A rule file is found from the working directory, like any FILE.py:CLASS.
                    raise DatasetError(
                        f"{path}: rule {b.optimiser!r} cannot be loaded ({err}); a rule file "
                        f"is taken relative to the working directory ({Path.cwd()}), so run "
                        "regress from the folder the baseline was added in"
                    ) from None
                if name != path.stem:
                    raise _bad(path, f"its definition is baseline {name!r}, not {path.stem!r}")
                added.append(b)
    return BASELINES + tuple(added)


def _select(
    names: Sequence[str] | None, available: Sequence[Baseline] = BASELINES
) -> tuple[Baseline, ...]:
    if names is None:
        return tuple(available)
    known = {b.name: b for b in available}
    for n in names:
        if n not in known:
            valid = ", ".join(known)
            raise ConfigError("names", f"unknown baseline {n!r}; valid values are: {valid}")
    return tuple(known[n] for n in names)


# ---------------------------------------------------------------------------- running trials


def summarise(record: dict[str, Any]) -> dict[str, Any]:
    """The compared part of a trial record, per arm (small enough to store and to pickle)."""
    return {
        "arms": [
            {
                "side": a["side"],
                "termination": a["termination"],
                "iterations": int(a["iterations"]),
                "energies": [float(e) for e in a["energies"]],
                "error_final": float(a["error_final"]["sum"]),
                "peak_wrist": float(a["peak_wrist_windowed"]),
                "approach_wrist": float(a["peak_wrist_before_tare"]),
            }
            for a in record["arms"]
        ],
        "success": bool(record["success"]),
        "sim_time": float(record["sim_time"]),
        "wall_time": float(record["wall_time"]),
    }


Task = tuple[str, str, str, TrialConfig]
"""(baseline name, run label, user, config)."""


def _run_task(task: Task) -> tuple[str, str, dict[str, Any]]:
    name, label, user, config = task
    return name, label, summarise(run_trial(builtin_user(user), config))


def _check_jobs(jobs: int) -> int:
    """``jobs`` (0: one per core) as a process count; ConfigError before anything is written."""
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 0:
        raise ConfigError("jobs", f"must be an integer >= 0 (0: one per core); got {jobs!r}")
    return jobs or (os.cpu_count() or 1)


def _run_all(tasks: Sequence[Task], jobs: int) -> dict[tuple[str, str], dict[str, Any]]:
    jobs = _check_jobs(jobs)
    if jobs == 1 or len(tasks) <= 1:
        results = [_run_task(t) for t in tasks]
    else:
        # Trials are independent and deterministic: a worker gives the same record as a loop.
        with worker_pool(min(jobs, len(tasks))) as pool:
            results = list(pool.map(_run_task, tasks))
    return {(name, label): summary for name, label, summary in results}


def perturbations(config: TrialConfig, seeds: Sequence[int]) -> list[tuple[str, TrialConfig]]:
    """The spread runs of a baseline: nudges (``nudge:...``) and other seeds (``seed=...``).

    A nudge scales one parameter by ``1 + NUDGE``: the trajectory then differs from the golden
    one by far more than round-off, which bounds what another CPU, compiler or BLAS can do to
    an unchanged tree. Other seeds draw another sensor noise and hand-movement sample: an
    independent realisation, the scale of trial-to-trial variation.
    """
    f = 1.0 + NUDGE
    runs = [
        (
            f"nudge:sensor_noise*(1+{NUDGE:g})",
            replace(config, sensor_noise=config.sensor_noise * f),
        ),
        (f"nudge:approach*(1+{NUDGE:g})", replace(config, approach=config.approach * f)),
        (
            f"nudge:motion.speed*(1+{NUDGE:g})",
            replace(config, motion=replace(config.motion, speed=config.motion.speed * f)),
        ),
    ]
    runs += [(f"seed={s}", replace(config, seed=s)) for s in seeds if s != config.seed]
    return runs


# ---------------------------------------------------------------------------------- update


def measure_spread(gold: dict[str, Any], runs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Largest deviation of the spread runs' arm from the golden arm, per quantity.

    An iteration that no spread run reached has spread None.
    """

    def largest(devs: list[float]) -> float:
        # Python's max() drops a NaN that is not first; a NaN must show in the spread.
        if any(math.isnan(d) for d in devs):
            return math.nan
        return max(devs, default=0.0)

    energy: list[float | None] = []
    for i, g in enumerate(gold["energies"]):
        devs = [abs(r["energies"][i] - g) for r in runs if len(r["energies"]) > i]
        energy.append(largest(devs) if devs else None)
    out: dict[str, Any] = {
        "energy": energy,
        "iterations": max((abs(r["iterations"] - gold["iterations"]) for r in runs), default=0),
        "termination_agrees": f"{sum(r['termination'] == gold['termination'] for r in runs)}"
        f"/{len(runs)}",
    }
    for key in SCALARS:
        out[key] = largest([abs(r[key] - gold[key]) for r in runs])
    return out


def tolerance_from_spread(spread: dict[str, Any]) -> dict[str, Any]:
    """``max(floor, K_SPREAD * spread)`` per quantity; iterations must match exactly."""
    seen = [d for d in spread["energy"] if d is not None]
    # An iteration no spread run reached borrows the largest deviation seen at the others.
    fallback = max(seen, default=0.0)
    out: dict[str, Any] = {
        "energy": [
            max(ENERGY_FLOOR, K_SPREAD * (fallback if d is None else d)) for d in spread["energy"]
        ],
        # A different count is a curve of a different length, which is a difference.
        "iterations": 0,
    }
    for key, (_, floor) in SCALARS.items():
        out[key] = max(floor, K_SPREAD * float(spread[key]))
    return out


def build_baseline(
    b: Baseline,
    config: TrialConfig,
    golden: dict[str, Any],
    runs: dict[str, dict[str, Any]],
) -> dict[str, Any]:
    """The baseline file's content from the golden run and the spread runs (label -> summary)."""
    arms: dict[str, Any] = {}
    nudges = [r for label, r in runs.items() if label.startswith("nudge:")]
    seeds = [r for label, r in runs.items() if not label.startswith("nudge:")]
    for k, gold in enumerate(golden["arms"]):
        nudge = measure_spread(gold, [r["arms"][k] for r in nudges])
        arms[gold["side"]] = {
            "golden": {key: v for key, v in gold.items() if key != "side"},
            "tolerance": tolerance_from_spread(nudge),
            "spread": {
                "nudge": nudge,
                "seeds": measure_spread(gold, [r["arms"][k] for r in seeds]),
            },
            "spread_runs": {
                label: {key: v for key, v in r["arms"][k].items() if key != "side"}
                for label, r in runs.items()
            },
        }
    return {
        "format": FORMAT,
        "name": b.name,
        "user": b.user,
        "optimiser": b.optimiser,
        "seed": b.seed,
        "config": config.to_dict(),
        "versions": versions(),
        "machine": machine(),
        "command": COMMAND,
        "method": {
            "spread_runs": list(runs),
            "k": K_SPREAD,
            "floors": {"energy": ENERGY_FLOOR} | {k: f for k, (_, f) in SCALARS.items()},
            "rule": "tolerance = max(floor, k * largest |nudged run - golden|); termination, "
            "iteration count and curve length must match; seed runs: trial-to-trial scale",
        },
        "sim_time": golden["sim_time"],
        "wall_time": golden["wall_time"],
        "arms": arms,
    }


def update(
    out_dir: Path = BASELINE_DIR,
    *,
    jobs: int = 0,
    spread_seeds: Sequence[int] = SPREAD_SEEDS,
    names: Sequence[str] | None = None,
    allow_boundary: bool = False,
    this_machine: bool = False,
) -> list[Path]:
    """Regenerate the baseline files: one JSON per baseline, written atomically.

    Runs every baseline at its seed and under each perturbation (``jobs`` processes; 0: one
    per core) and returns the paths written. The goldens other kinds of machine keep for these
    baselines are deleted: they were made with the physics this call replaces. With
    ``this_machine`` (for an unchanged tree that fails only on this kind of machine) the files
    go to this machine's folder under ``machines/`` instead, and nothing else is touched.

    Raises:
        BaselineOnBoundary: some baselines sit on a decision boundary (see
            :func:`boundary_reasons`); the others are written, those files are left as they
            were, unless ``allow_boundary``.
    """
    chosen = _select(names, baselines_in(out_dir))
    if this_machine:
        where = Path(out_dir) / MACHINES / machine_folder(machine())
        return _generate(chosen, where, jobs, spread_seeds, allow_boundary)
    paths = _generate(chosen, out_dir, jobs, spread_seeds, allow_boundary)
    for path in paths:
        for stale in sorted((Path(out_dir) / MACHINES).glob(f"*/{path.name}")):
            stale.unlink()
            print(f"deleted {stale}: another machine's golden of the physics just replaced")
    return paths


def boundary_reasons(doc: dict[str, Any]) -> list[str]:
    """Why a baseline sits on a decision boundary: per arm, whether its nudged runs (far
    smaller changes than another seed) change the iteration count or the termination.
    ``check`` demands both exactly, so such a baseline would fail on any other machine."""
    return [f"{side}: {why}" for side, whys in _boundary_by_arm(doc).items() for why in whys]


def _boundary_by_arm(doc: dict[str, Any]) -> dict[str, list[str]]:
    # The reasons of boundary_reasons, keyed by arm (arms on no boundary are left out).
    out: dict[str, list[str]] = {}
    for side, arm in doc["arms"].items():
        nudge = arm["spread"]["nudge"]
        whys = []
        if nudge["iterations"] != 0:
            whys.append(f"nudges change the iteration count by up to {nudge['iterations']}")
        agree, runs = nudge["termination_agrees"].split("/")
        if agree != runs:
            whys.append(f"only {agree} of {runs} nudges end the same way")
        values = [d for d in nudge["energy"] if d is not None] + [nudge[k] for k in SCALARS]
        if not all(math.isfinite(v) for v in values):
            whys.append("a nudged run or the golden run has a value that is not finite")
        if whys:
            out[side] = whys
    return out


def _generate(
    chosen: Sequence[Baseline],
    out_dir: Path,
    jobs: int,
    spread_seeds: Sequence[int],
    allow_boundary: bool = False,
) -> list[Path]:
    """Run each baseline's golden and spread trials and write its file (not one on a
    decision boundary, unless ``allow_boundary``)."""
    _check_jobs(jobs)
    out_dir = ensure_dir(Path(out_dir), "out_dir")
    configs = {b.name: baseline_config(b) for b in chosen}
    spreads = {b.name: perturbations(configs[b.name], spread_seeds) for b in chosen}
    tasks: list[Task] = []
    for b in chosen:
        tasks.append((b.name, "golden", b.user, configs[b.name]))
        tasks += [(b.name, label, b.user, c) for label, c in spreads[b.name]]
    results = _run_all(tasks, jobs)
    paths = []
    refused: dict[str, list[str]] = {}
    for b in chosen:
        runs = {label: results[(b.name, label)] for label, _ in spreads[b.name]}
        golden = results[(b.name, "golden")]
        doc = build_baseline(b, configs[b.name], golden, runs)
        reasons = boundary_reasons(doc)
        if reasons and not allow_boundary:
            refused[b.name] = reasons
            continue
        path = out_dir / f"{b.name}.json"
        write_json_atomic(path, doc)
        paths.append(path)
    if refused:
        listing = "; ".join(f"{name} ({', '.join(r)})" for name, r in refused.items())
        raise BaselineOnBoundary(
            refused,
            f"not written, on a decision boundary: {listing}. Pick another seed or W0 offset "
            "(see experiments/baselines/README.md), or pass --allow-boundary to write it anyway"
            + (f"; written: {', '.join(p.name for p in paths)}" if paths else ""),
        )
    return paths


def add(
    baseline: Baseline,
    out_dir: Path = BASELINE_DIR,
    *,
    jobs: int = 0,
    allow_boundary: bool = False,
) -> Path:
    """Add a baseline of your own (any built-in user, rule, seed, perception, W0 offset, force
    direction) to the folder: its golden run and bands, as ``update`` makes them. Its
    definition is read back from the file, so ``check`` and ``update`` include it from then on.

    Raises:
        ConfigError: a field is invalid, or a baseline of that name is already there.
        BaselineOnBoundary: its nudged runs end differently; nothing is written unless
            ``allow_boundary``.
    """
    builtin_user(baseline.user)  # InvalidName lists the users
    baseline_config(baseline)  # ConfigError names a bad optimiser, perception, offset, direction
    path = Path(out_dir) / f"{baseline.name}.json"
    where = "a built-in baseline" if baseline.name in BASELINE_NAMES else None
    if where is None and path.exists():
        where = f"already in {str(out_dir)!r}"
    if where is not None:
        raise ConfigError(
            "name",
            f"{baseline.name!r} is {where}; regenerate it with `{COMMAND} --names {baseline.name}`",
        )
    return _generate([baseline], out_dir, jobs, SPREAD_SEEDS, allow_boundary)[0]


# ----------------------------------------------------------------------------------- loading


def _bad(path: Path, what: str) -> DatasetError:
    if Path(path).parent.parent.name == MACHINES:
        return DatasetError(
            f"{path}: {what} (one kind of machine's golden: delete it, or regenerate it on "
            f"that machine with `{COMMAND} --this-machine`)"
        )
    if Path(path).stem in BASELINE_NAMES:
        return DatasetError(f"{path}: {what} (regenerate the baselines with `{COMMAND}`)")
    # An added baseline's definition is its file, so `update` cannot rebuild a broken one.
    return DatasetError(
        f"{path}: {what} (an added baseline: delete the file, or add it again with "
        "`dressing-sim regress add`)"
    )


def _is_num(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(float(v))


def _is_int(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def load_baseline(path: Path) -> dict[str, Any]:
    """Read and validate one baseline file; DatasetError names the file and the problem."""
    path = Path(path)
    if not path.is_file():
        raise _bad(path, "baseline file not found")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise _bad(path, f"not readable as JSON ({err})") from None
    if not isinstance(doc, dict):
        raise _bad(path, "the top level is not an object")
    if doc.get("format") != FORMAT:
        raise _bad(path, f"format is {doc.get('format')!r}, expected {FORMAT!r}")
    for key in ("name", "config", "arms"):
        if key not in doc:
            raise _bad(path, f"missing key {key!r}")
    arms = doc["arms"]
    if not isinstance(arms, dict) or not arms:
        raise _bad(path, "'arms' must be a non-empty object keyed by side")
    for side, arm in arms.items():
        try:
            gold, tol = arm["golden"], arm["tolerance"]
            energies, bands = gold["energies"], tol["energy"]
            ok = (
                isinstance(gold["termination"], str)
                and _is_int(gold["iterations"])
                and _is_int(tol["iterations"])
                and isinstance(energies, list)
                and isinstance(bands, list)
                and len(bands) == len(energies)
                and all(_is_num(v) for v in [*energies, *bands])
                and all(_is_num(gold[k]) and _is_num(tol[k]) for k in SCALARS)
            )
        except (KeyError, TypeError) as err:
            raise _bad(path, f"arms.{side}: missing or mistyped field {err}") from None
        if not ok:
            raise _bad(path, f"arms.{side}: golden or tolerance fields of wrong type or length")
    return doc


def load_baselines(
    baseline_dir: Path = BASELINE_DIR,
    names: Sequence[str] | None = None,
    available: Sequence[Baseline] | None = None,
) -> dict[str, dict[str, Any]]:
    """The baseline files of ``names`` (default: every baseline) by name; ``available`` is
    :func:`baselines_in` of the folder when the caller already has it."""
    baseline_dir = Path(baseline_dir)
    if not baseline_dir.is_dir():
        raise DatasetError(
            f"{baseline_dir}: baseline folder not found (create it with `{COMMAND}`)"
        )
    docs = {}
    here = machine()
    own = baseline_dir / MACHINES / machine_folder(here)
    for b in _select(names, baselines_in(baseline_dir) if available is None else available):
        path = own / f"{b.name}.json"
        if not path.is_file():
            path = baseline_dir / f"{b.name}.json"
        doc = load_baseline(path)
        if doc["name"] != b.name:
            raise _bad(path, f"name is {doc['name']!r}, expected {b.name!r}")
        if path.parent == own:
            if _kind(doc.get("machine") or {}) != _kind(here):
                raise _bad(path, "it was made on another kind of machine than its folder names")
            doc["source"] = f"{MACHINES}/{own.name}/{path.name}"
        docs[b.name] = doc
    return docs


def machine_folder(m: dict[str, Any]) -> str:
    """The folder name of a kind of machine under ``machines/``: its widest SIMD extension
    and its BLAS kernels, readable, and a hash of everything :func:`_kind` compares."""
    kind = _kind(m)
    simd, blas = kind
    words = " ".join([simd[-1] if simd else "no-simd", *blas])
    readable = re.sub(r"[^a-z0-9]+", "-", words.lower()).strip("-")[:40]
    digest = hashlib.sha256(json.dumps(kind).encode()).hexdigest()[:8]
    return f"{readable}-{digest}"


# -------------------------------------------------------------------------------- comparing


@dataclass(frozen=True, kw_only=True)
class Row:
    """One compared quantity of one baseline arm."""

    baseline: str
    arm: str
    quantity: str
    golden: str
    fresh: str
    diff: str
    tolerance: str
    ok: bool


def _num(v: float) -> str:
    return f"{v:.6g}"


def compare(
    doc: dict[str, Any], fresh: dict[str, Any], *, config: TrialConfig | None = None
) -> list[Row]:
    """Rows comparing a baseline file's content with a fresh trial summary (see summarise).

    With ``config`` (the baseline's config as the code builds it now), a stored config that
    differs, e.g. a changed default, is a failing row naming the field.
    """
    name = str(doc["name"])
    rows: list[Row] = []

    def row(arm: str, quantity: str, g: str, f: str, d: str, t: str, ok: bool) -> None:
        rows.append(
            Row(baseline=name, arm=arm, quantity=quantity, golden=g, fresh=f, diff=d,
                tolerance=t, ok=ok)
        )  # fmt: skip

    if config is not None:
        for key, (was, now) in json_diff(doc["config"], config.to_dict()).items():
            row("-", f"config.{key}", repr(was), repr(now), "changed", "equal", False)
    fresh_arms = {a["side"]: a for a in fresh["arms"]}
    for side, arm in doc["arms"].items():
        gold, tol = arm["golden"], arm["tolerance"]
        got = fresh_arms.get(side)
        if got is None:
            row(side, "arm", "present", "missing", "-", "-", False)
            continue
        same = got["termination"] == gold["termination"]
        row(side, "termination", gold["termination"], got["termination"], "-", "equal", same)
        di = abs(int(got["iterations"]) - int(gold["iterations"]))
        row(side, "iterations", str(gold["iterations"]), str(got["iterations"]), str(di),
            str(tol["iterations"]), di <= int(tol["iterations"]))  # fmt: skip
        ge, fe, bands = gold["energies"], got["energies"], tol["energy"]
        if len(ge) != len(fe):
            row(side, "energy curve length", str(len(ge)), str(len(fe)),
                str(abs(len(ge) - len(fe))), "0", False)  # fmt: skip
        for i in range(max(len(ge), len(fe))):
            band = float(bands[min(i, len(bands) - 1)]) if bands else ENERGY_FLOOR
            label = f"energy it {i + 1} (N)"
            if i < len(ge) and i < len(fe):
                d = abs(float(fe[i]) - float(ge[i]))
                row(side, label, _num(ge[i]), _num(fe[i]), _num(d), _num(band), d <= band)
            else:
                g = _num(ge[i]) if i < len(ge) else "-"
                f = _num(fe[i]) if i < len(fe) else "-"
                row(side, label, g, f, "-", _num(band), False)
        for key, (label, _) in SCALARS.items():
            d = abs(float(got[key]) - float(gold[key]))
            row(side, label, _num(gold[key]), _num(got[key]), _num(d), _num(tol[key]),
                d <= float(tol[key]))  # fmt: skip
    for side in fresh_arms.keys() - doc["arms"].keys():  # e.g. an arm lost from the file
        row(side, "arm", "missing", "present", "-", "-", False)
    return rows


def format_rows(rows: Sequence[Row], *, only_failures: bool = False) -> str:
    """A fixed-width table of rows; failing rows are marked FAIL."""
    head = ("baseline", "arm", "quantity", "golden", "fresh", "|diff|", "tolerance", "")
    body = [
        (r.baseline, r.arm, r.quantity, r.golden, r.fresh, r.diff, r.tolerance,
         "ok" if r.ok else "FAIL")
        for r in rows
        if not (only_failures and r.ok)
    ]  # fmt: skip
    table = [head, *body]
    widths = [max(len(x[c]) for x in table) for c in range(len(head))]
    lines = ["  ".join(x[c].ljust(widths[c]) for c in range(len(head))).rstrip() for x in table]
    lines.insert(1, "  ".join("-" * w for w in widths).rstrip())
    return "\n".join(lines)


def version_notes(docs: dict[str, dict[str, Any]]) -> list[str]:
    """One note per baseline made with other package versions or on another kind of machine
    (a hint, never a failure)."""
    now, here = versions(), machine()
    notes = []
    for name, doc in docs.items():
        was = doc.get("versions") or {}
        changed = [f"{k} {was[k]} -> {now[k]}" for k in sorted(was) if was[k] != now.get(k, was[k])]
        if changed:
            notes.append(f"note: {name} was made with other versions: {', '.join(changed)}")
        there = doc.get("machine")
        if there is None:
            notes.append(f"note: {name} does not say which machine made it")
        elif _kind(there) != _kind(here):
            notes.append(
                f"note: {name} was made on another machine ({_machine_text(there)}; this one: "
                f"{_machine_text(here)}); its bands cover a run's last digits, not a change of "
                "machine (experiments/baselines/README.md). If only such rows fail on an "
                f"unchanged tree, `{COMMAND} --this-machine` gives this kind of machine its own"
            )
        elif "source" in doc:
            made = "" if there.get("cpu") == here.get("cpu") else f", made on {there.get('cpu')}"
            notes.append(f"note: {name}: this kind of machine's own golden ({doc['source']}{made})")
    return notes


def _kind(m: dict[str, Any]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """What decides a machine's rounding: its SIMD extensions and the BLAS kernels. Not the
    CPU's name: two hosts of one Intel Xeon, one naming its clock and one not, made the
    same baselines bit for bit. Files written before ``machine()`` kept BLAS only may list
    an OpenMP runtime; it is not compared."""
    blas = tuple(str(b) for b in m.get("blas", []) if not str(b).startswith("openmp"))
    return (tuple(str(s) for s in m.get("simd", [])), blas)


def _machine_text(m: dict[str, Any]) -> str:
    return f"{m.get('cpu', '?')}, {' '.join(m.get('simd', []))}, {', '.join(m.get('blas', []))}"


def report_text(rows: Sequence[Row], notes: Sequence[str] = ()) -> str:
    """The check's printed report: the full table, then the failures spelled out."""
    failures = [r for r in rows if not r.ok]
    names = list(dict.fromkeys(r.baseline for r in rows))
    lines = [f"regress check: {len(names)} baseline(s): {', '.join(names)}", "", format_rows(rows)]
    lines += ["", *notes]
    if failures:
        lines.append(f"REGRESSION: {len(failures)} difference(s) outside tolerance:")
        lines += [
            f"  {r.baseline} {r.arm} {r.quantity}: golden {r.golden}, fresh {r.fresh}"
            f" (|diff| {r.diff}, tolerance {r.tolerance})"
            for r in failures
        ]
        lines.append(f"If the physics changed on purpose, run `{COMMAND}` and commit the files.")
    else:
        lines.append("OK: every quantity within tolerance.")
    return "\n".join(lines)


@dataclass(frozen=True, kw_only=True)
class CheckReport:
    """What ``check`` found."""

    ok: bool
    rows: tuple[Row, ...]
    text: str
    plot: Path | None = None
    json_path: Path | None = None

    @property
    def failures(self) -> tuple[Row, ...]:
        return tuple(r for r in self.rows if not r.ok)


def evaluate(
    docs: dict[str, dict[str, Any]],
    fresh: dict[str, dict[str, Any]],
    configs: dict[str, TrialConfig] | None = None,
) -> CheckReport:
    """Compare fresh summaries with baseline files (no physics; ``check`` runs the trials)."""
    rows: list[Row] = []
    for name, doc in docs.items():
        rows += compare(doc, fresh[name], config=None if configs is None else configs[name])
    text = report_text(rows, version_notes(docs))
    return CheckReport(ok=all(r.ok for r in rows), rows=tuple(rows), text=text)


# ---------------------------------------------------------------------------------- check


def plot_curves(
    docs: dict[str, dict[str, Any]],
    fresh: dict[str, dict[str, Any]],
    path: Path,
    rows: Sequence[Row] = (),
) -> Path:
    """Fresh versus golden energy curves (with the band), one panel per baseline and arm;
    panels with a failing row (any quantity) get a red title."""
    failed: dict[tuple[str, str], list[str]] = {}
    for bad_row in rows:
        if not bad_row.ok:
            # "energy it 3 (N)" -> "energy": the title names kinds; the text has the rest.
            kind = bad_row.quantity.split(" (")[0].split(" it ")[0].replace(" curve length", "")
            failed.setdefault((bad_row.baseline, bad_row.arm), []).append(kind)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(docs)
    sides = list(dict.fromkeys(s for d in docs.values() for s in d["arms"]))
    fig, axes = plt.subplots(
        len(names), len(sides), figsize=(4.2 * len(sides), 2.6 * len(names)), squeeze=False
    )
    for r, name in enumerate(names):
        got = {a["side"]: a for a in fresh[name]["arms"]}
        for c, side in enumerate(sides):
            ax = axes[r][c]
            arm = docs[name]["arms"].get(side)
            if arm is not None:
                ge = arm["golden"]["energies"]
                band = arm["tolerance"]["energy"]
                x = list(range(1, len(ge) + 1))
                ax.errorbar(x, ge, yerr=band, fmt="o-", color="C0", capsize=4,
                            label="golden ± tolerance")  # fmt: skip
            if side in got:
                fe = got[side]["energies"]
                ax.plot(range(1, len(fe) + 1), fe, "x--", color="C3", label="fresh")
            bad = failed.get((name, side), [])
            what = f": FAIL ({', '.join(dict.fromkeys(bad))})" if bad else ""
            ax.set_title(f"{name} {side}{what}", fontsize=8, color="C3" if bad else "black")
            ax.set_xlabel("iteration")
            ax.set_ylabel("energy (N)")
            n_gold = len(arm["golden"]["energies"]) if arm else 0
            n = max(n_gold, len(got[side]["energies"]) if side in got else 0)
            ax.set_xticks(range(1, max(n, 1) + 1))
            if r == 0 and c == 0:
                ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    return path


def check(
    baseline_dir: Path = BASELINE_DIR,
    *,
    out: Path,
    jobs: int = 0,
    names: Sequence[str] | None = None,
    config_override: Callable[[TrialConfig], TrialConfig] | None = None,
) -> CheckReport:
    """Rerun the baselines at their seeds and compare them with the stored golden curves.

    Writes ``out/regress.png`` (fresh vs golden curves) and ``out/regress.json`` (rows and
    fresh summaries). ``config_override`` changes each rerun's config (a test perturbs the
    physics with it; the stored config is compared with the unperturbed one). With
    ``jobs > 1`` (0: one per core) the trials run in that many processes, so an override
    must then be picklable (a module-level function, not a lambda).
    """
    available = baselines_in(baseline_dir)
    docs = load_baselines(baseline_dir, names, available)
    _check_jobs(jobs)
    out = ensure_dir(Path(out))
    chosen = _select(list(docs), available)
    configs = {b.name: baseline_config(b) for b in chosen}
    tasks: list[Task] = []
    for b in chosen:
        run = configs[b.name] if config_override is None else config_override(configs[b.name])
        tasks.append((b.name, "fresh", b.user, run))
    results = _run_all(tasks, jobs)
    fresh = {name: results[(name, "fresh")] for name in docs}
    report = evaluate(docs, fresh, configs)
    plot = plot_curves(docs, fresh, out / "regress.png", report.rows)
    json_path = out / "regress.json"
    write_json_atomic(
        json_path,
        {
            "ok": report.ok,
            "baseline_dir": str(baseline_dir),
            "failures": [vars(r) for r in report.failures],
            "rows": [vars(r) for r in report.rows],
            "fresh": fresh,
            "versions": versions(),
        },
    )
    return replace(report, plot=plot, json_path=json_path)


def main_check(
    baseline_dir: Path = BASELINE_DIR,
    out: Path = Path("results/regress"),
    jobs: int = 0,
    names: Sequence[str] | None = None,
) -> int:
    """``dressing-sim regress check``: print the report; 0 when it passes, 1 on a regression."""
    report = check(baseline_dir, out=out, jobs=jobs, names=names)
    print(report.text)
    print(f"wrote {report.plot} and {report.json_path}")
    return 0 if report.ok else 1


def main_update(
    out_dir: Path = BASELINE_DIR,
    jobs: int = 0,
    names: Sequence[str] | None = None,
    allow_boundary: bool = False,
    this_machine: bool = False,
) -> int:
    """``dressing-sim regress update``: regenerate the baseline files and list them; 1 when
    some were not written because they sit on a decision boundary."""
    try:
        written = update(
            out_dir, jobs=jobs, names=names, allow_boundary=allow_boundary,
            this_machine=this_machine,
        )  # fmt: skip
        _describe(written)
    except BaselineOnBoundary as err:
        print(err)
        return 1
    return 0


def main_add(
    baseline: Baseline, out_dir: Path = BASELINE_DIR, jobs: int = 0, allow_boundary: bool = False
) -> int:
    """``dressing-sim regress add``: write one baseline of your own and describe it."""
    try:
        _describe([add(baseline, out_dir, jobs=jobs, allow_boundary=allow_boundary)])
    except BaselineOnBoundary as err:
        print(err)
        return 1
    return 0


def _describe(paths: Sequence[Path]) -> None:
    for path in paths:
        doc = load_baseline(path)
        on_boundary = _boundary_by_arm(doc)
        for side, arm in doc["arms"].items():
            g, t, s = arm["golden"], arm["tolerance"], arm["spread"]
            flag = ""
            if side in on_boundary:
                flag = "  ON A DECISION BOUNDARY (written with --allow-boundary)"
            if s["nudge"]["peak_wrist"] > 0.5 * s["seeds"]["peak_wrist"]:
                flag += "  (chaotic: a nudge moves the peak force about as far as a new seed)"
            print(
                f"{doc['name']} {side}: {g['termination']}, {g['iterations']} it, "
                f"energies {[round(e, 3) for e in g['energies']]}, bands "
                f"{[round(e, 3) for e in t['energy']]} (seed spread "
                f"{[None if e is None else round(e, 3) for e in s['seeds']['energy']]}), "
                f"peak wrist band {t['peak_wrist']:.3g} N (seed spread "
                f"{s['seeds']['peak_wrist']:.3g}), before-tare band {t['approach_wrist']:.3g} N "
                f"(seed spread {s['seeds']['approach_wrist']:.3g}), "
                f"final error band {t['error_final']:.3g} m "
                f"(seed spread {s['seeds']['error_final']:.3g}){flag}"
            )
        print(f"wrote {path}")


__all__ = [
    "BASELINES",
    "BASELINE_DIR",
    "Baseline",
    "CheckReport",
    "Row",
    "add",
    "baseline_config",
    "baselines_in",
    "boundary_reasons",
    "check",
    "compare",
    "evaluate",
    "load_baseline",
    "load_baselines",
    "machine_folder",
    "main_add",
    "main_check",
    "main_update",
    "update",
]
