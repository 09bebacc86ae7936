"""Trials per user and optimiser, written as they finish; the Table II summary and plots.

``trials.jsonl`` gets one line per finished trial, appended and flushed to disk as soon as the
trial ends, so an interrupted run keeps every finished trial; ``resume`` skips the (user,
optimiser, trial) keys already in the file, once their ``settings`` digests show them to be
the trials this run would make. Each trial depends only on its profile, config and seed
(``seed + trial``), so records are the same whether trials run serially or in parallel.
"""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import Future, as_completed
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from dressing_sim._checks import integer
from dressing_sim._pool import worker_pool
from dressing_sim.dressing.figures import natural_key, plot_path_iterations
from dressing_sim.dressing.trial import TrialConfig, run_trial, settings_digest
from dressing_sim.errors import ConfigError, DatasetError
from dressing_sim.io import (
    append_jsonl,
    ensure_dir,
    finite_or_null,
    json_diff,
    save_figure,
    write_json_atomic,
    write_text_atomic,
)
from dressing_sim.provenance import provenance
from dressing_sim.record.sink import Sink
from dressing_sim.users import UserProfile

#: The paper's Table II (real Baxter, 5 trials per user): mean (std).
PAPER_TABLE_II: dict[str, dict[str, tuple[float, float]]] = {
    "user1": {"iterations": (2.6, 1.34), "time": (57.32, 50.69), "energy": (25.15, 32.80)},
    "user2": {"iterations": (2.4, 0.89), "time": (57.79, 24.09), "energy": (25.94, 11.06)},
    "user3": {"iterations": (2.4, 0.55), "time": (143.04, 44.12), "energy": (56.24, 43.36)},
    "user4": {"iterations": (2.4, 0.55), "time": (60.31, 19.40), "energy": (20.79, 8.93)},
    "user5": {"iterations": (2.4, 0.89), "time": (47.78, 23.90), "energy": (18.43, 15.60)},
    "user6": {"iterations": (2.6, 0.55), "time": (48.35, 18.52), "energy": (21.31, 12.45)},
}
TRIALS_FILE = "trials.jsonl"
SUMMARY_FILES = ("table2.md", "summary.json")
PLOT_FILES = ("energy_curves.png", "paths.png")
"""What :func:`write_summary` writes (the plots only when there are records); a fresh run
deletes the old ones."""


def trial_key(record: dict[str, Any]) -> tuple[str, str, int]:
    return (str(record["user"]), str(record["optimiser"]), int(record["trial"]))


def read_trials(path: Path) -> list[dict[str, Any]]:
    """Every complete line of a trials file (a torn last line from a kill is skipped)."""
    if not path.exists():
        return []
    records = []
    with path.open(encoding="utf-8") as fh:
        lines = fh.read().split("\n")
    for k, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            if k == len(lines) - 1 or all(not rest.strip() for rest in lines[k + 1 :]):
                continue  # the last line was being written when the run stopped
            raise DatasetError(f"{path}: line {k + 1} is not valid JSON") from None
    return records


def read_run(run: Path) -> list[dict[str, Any]]:
    """The trial records of a ``dress`` or ``experiment`` output folder.

    Raises:
        DatasetError: the folder has no trials file (a mistyped folder is not an empty run).
    """
    path = Path(run) / TRIALS_FILE
    if not path.is_file():
        raise DatasetError(f"{run}: no {TRIALS_FILE} here (not a dress or experiment output)")
    return read_trials(path)


def _planned(
    profiles: Sequence[UserProfile], configs: Sequence[TrialConfig], trials: int
) -> dict[tuple[str, str, int], tuple[UserProfile, TrialConfig]]:
    """Each trial a run would hold, by key, with the config it runs (seed ``seed + trial``)."""
    return {
        (p.name, c.optimiser, t): (p, replace(c, seed=c.seed + t))
        for p in profiles
        for c in configs
        for t in range(trials)
    }


def check_resume(
    out: Path,
    profiles: Sequence[UserProfile],
    configs: Sequence[TrialConfig],
    trials: int,
    *,
    payload: dict[str, Any] | None = None,
    rules: Sequence[str] = (),
) -> list[dict[str, Any]]:
    """The records in ``out/trials.jsonl``, once a resume is found to run the same trials.

    With ``payload`` (the config :func:`save_config` would write, and its ``rules``), the
    saved ``config.json`` is compared first, so the refusal can name the fields. Then each
    finished trial the run would keep must have the ``settings`` digest these settings give
    (records from before records carried one are kept unchecked); records of other users or
    rules are kept as they are.

    Raises:
        ConfigError: the saved config or a finished trial was made with other settings.
        DatasetError: the file holds a line that is not JSON.
    """
    if payload is not None:
        _refuse_config_conflicts(out / "config.json", _with_own_rules(payload, rules))
    done = read_trials(out / TRIALS_FILE)
    planned = _planned(profiles, configs, trials)
    stale = []
    for record in done:
        key = trial_key(record)
        if key in planned and "settings" in record:
            if record["settings"] != settings_digest(*planned[key]):
                stale.append(key)
    if stale:
        user, rule, t = stale[0]
        raise ConfigError(
            "resume",
            f"{len(stale)} finished trial(s) in {out / TRIALS_FILE} were run with other "
            f"settings than these (the first: {user}, {rule}, trial {t}); resume with the "
            "same settings or use another --out",
        )
    return done


def _run_one(args: tuple[dict[str, Any], TrialConfig, int]) -> dict[str, Any]:
    # Profiles travel as their dict form: they hold read-only mappings that do not pickle,
    # and from_dict(to_dict(p)) == p exactly.
    data, config, trial = args
    return run_trial(UserProfile.from_dict(data), config, trial=trial)


def check_run(trials: int, jobs: int, *, recording: bool) -> int:
    """Check a run's trial and worker counts before anything is written; the workers to use.

    Raises:
        ConfigError: ``trials`` < 1, ``jobs`` < 0, or a recording with more than one worker.
    """
    integer("trials", trials, 1)
    integer("jobs", jobs, 0, note="(0: one per core)")
    jobs = jobs or (os.cpu_count() or 1)
    if recording and jobs > 1:
        raise ConfigError("rerun", "recording needs --jobs 1 (one process writes the recording)")
    return jobs


def collect(
    futures: Sequence[Future[dict[str, Any]]], finished: Callable[[dict[str, Any]], None]
) -> None:
    """Hand each record to ``finished`` as its trial ends; re-raise the first error at the end.

    After an error the trials not yet started are cancelled, but those already running are
    waited for and kept: leaving the pool would wait for them anyway and drop their records.
    """
    error: BaseException | None = None
    for future in as_completed(futures):
        if future.cancelled():
            continue
        try:
            record = future.result()
        except Exception as exc:
            if error is None:
                error = exc
                for other in futures:
                    other.cancel()
            continue
        finished(record)
    if error is not None:
        raise error


def run_trials(
    profiles: Sequence[UserProfile],
    configs: Sequence[TrialConfig],
    trials: int,
    out: Path,
    *,
    jobs: int = 1,
    resume: bool = False,
    sink: Sink | None = None,
    on_record: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Run ``trials`` trials per (profile, config) and append each record to trials.jsonl.

    With ``resume`` the finished trials in the file are kept and only the others run.

    Raises:
        ConfigError: ``resume`` and a finished trial was run with other settings
            (:func:`check_resume`); a bad ``trials`` or ``jobs``; a recording with ``jobs`` > 1.
    """
    jobs = check_run(trials, jobs, recording=sink is not None)
    out = ensure_dir(out)
    path = out / TRIALS_FILE
    done = check_resume(out, profiles, configs, trials) if resume else []
    if not resume:  # nothing of an earlier run may sit beside this one's records
        for stale in (TRIALS_FILE, *SUMMARY_FILES, *PLOT_FILES):
            (out / stale).unlink(missing_ok=True)
    keys = {trial_key(r) for r in done}
    todo = [
        (profile, config, t)
        for (_, _, t), (profile, config) in _planned(profiles, configs, trials).items()
        if (profile.name, config.optimiser, t) not in keys
    ]
    records = list(done)

    def finished(record: dict[str, Any]) -> None:
        append_jsonl(path, record)
        records.append(record)
        if on_record is not None:
            on_record(record)

    if jobs == 1 or len(todo) <= 1:
        # One recording holds the whole run: its trial timeline numbers the trials of every
        # user and rule in the run's order (t restarts at 0 for each), so none overwrite.
        shown = {key: k for k, key in enumerate(_planned(profiles, configs, trials))}
        for profile, config, t in todo:
            if sink is None:
                finished(run_trial(profile, config, trial=t))
            else:
                k = shown[(profile.name, config.optimiser, t)]
                finished(run_trial(profile, config, trial=t, sink=sink, recording_trial=k))
    else:
        with worker_pool(min(jobs, len(todo))) as pool:
            futures = [pool.submit(_run_one, (p.to_dict(), c, t)) for p, c, t in todo]
            collect(futures, finished)
    records.sort(key=trial_key)
    return records


def _ms(values: Sequence[float]) -> tuple[float, float]:
    arr = np.asarray(values, dtype=float)
    if arr.size == 0:
        return (math.nan, math.nan)
    return float(arr.mean()), float(arr.std(ddof=1)) if arr.size > 1 else 0.0


def _fmt(ms: tuple[float, float], digits: int = 2) -> str:
    if math.isnan(ms[0]):
        return "-"
    return f"{ms[0]:.{digits}f} ({ms[1]:.{digits}f})"


def summarise(records: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per (user, optimiser): Table II figures plus success, errors and forces."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        groups.setdefault(f"{r['user']}|{r['optimiser']}", []).append(r)
    out: dict[str, dict[str, Any]] = {}
    for key, rs in sorted(groups.items(), key=lambda kv: natural_key(kv[0])):
        arms = [a for r in rs for a in r["arms"] if _optimised(a)]
        # A trial that ended before an arm was dressed (perception failed, no start in reach)
        # has no iterations, energy or dressing time to average: counted as zeros, it would
        # pull the Table II means down. It is counted under before_dressing instead.
        dressed = [r for r in rs if r["arms"]]
        out[key] = {
            "user": rs[0]["user"],
            "optimiser": rs[0]["optimiser"],
            "trials": len(rs),
            "dressed": len(dressed),
            # Both arms' iterations, as the paper counts them per experiment, like its time and
            # energy: an arm that is not attempted adds none.
            "iterations": _ms([float(r["iterations"]) for r in dressed]),
            "time": _ms([r["wall_time"] for r in dressed]),
            "sim_time": _ms([r["sim_time"] for r in dressed]),
            "energy": _ms([r["energy"] for r in dressed]),
            "success": sum(bool(r["success"]) for r in rs),
            "right_on": sum(
                bool(a["jacket_on"].get("on"))
                for r in rs
                for a in r["arms"]
                if a["side"] == "right"
            ),
            "left_on": sum(
                bool(a["jacket_on"].get("on")) for r in rs for a in r["arms"] if a["side"] == "left"
            ),
            "converged_arms": sum(a["termination"] == "converged" for a in arms),
            "arms": 2 * len(rs),
            "error_initial": _ms([a["error_initial"]["sum"] for a in arms]),
            "error_final": _ms([a["error_final"]["sum"] for a in arms]),
            "error_initial_mean": _ms([a["error_initial"]["mean"] for a in arms]),
            "error_final_mean": _ms([a["error_final"]["mean"] for a in arms]),
            "peak_person_force": max(r["peak_person_force"] for r in rs),
            "peak_person_force_sustained": _sustained(rs),
            "terminations": _counts(a["termination"] for r in rs for a in r["arms"]),
            # The trials left out of `dressed`, which have no arms to count above.
            "before_dressing": _counts(r["termination"] for r in rs if not r["arms"]),
        }
    return out


def _optimised(arm: dict[str, Any]) -> bool:
    """Did Algorithm 1 run on this arm? Records from before the field say so by termination."""
    return bool(arm.get("optimised", arm["termination"] != "skipped"))


def _fmt_error(ms: tuple[float, float]) -> str:
    return "-" if math.isnan(ms[0]) else f"{ms[0]:.3f}"


def _sustained(records: Sequence[dict[str, Any]]) -> float:
    """Largest force-window mean force on the person; NaN if the records predate it."""
    key = "peak_person_force_sustained"
    return max((r[key] for r in records if key in r), default=math.nan)


def _fmt_trials(s: dict[str, Any]) -> str:
    n, dressed = s["trials"], s["dressed"]
    return str(n) if dressed == n else f"{n} ({dressed} dressed)"


def _fmt_force(v: float) -> str:
    return "-" if math.isnan(v) else f"{v:.1f}"


def _counts(items: Any) -> dict[str, int]:
    counts: dict[str, int] = {}
    for item in items:
        counts[item] = counts.get(item, 0) + 1
    return counts


def table_ii(summary: dict[str, dict[str, Any]]) -> str:
    """Markdown Table II: ours (iterations, wall time, energy per trial) beside the paper's."""
    lines = [
        "| user | optimiser | trials | iterations per trial | time (s) | energy (N) "
        "| paper iterations | paper time (s) | paper energy (N) | jacket on (right, left, both) "
        "| arms converged "
        "| error W0 -> final, arms optimised (m) | mean per waypoint (m) "
        "| peak force on person, one tick / force-window mean (N) "
        "| arm terminations |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summary.values():
        paper = PAPER_TABLE_II.get(s["user"])
        p = [_fmt(paper[k]) for k in ("iterations", "time", "energy")] if paper else ["-"] * 3
        terms = ", ".join(f"{k} {v}" for k, v in sorted(s["terminations"].items()))
        early = s["before_dressing"]
        if early:
            before = "before dressing: " + ", ".join(f"{k} {v}" for k, v in sorted(early.items()))
            terms = f"{terms}; {before}" if terms else before
        lines.append(
            f"| {s['user']} | {s['optimiser']} | {_fmt_trials(s)} | {_fmt(s['iterations'])} "
            f"| {_fmt(s['time'], 1)} | {_fmt(s['energy'])} | {p[0]} | {p[1]} | {p[2]} "
            f"| {s['right_on']}, {s['left_on']}, {s['success']} of {s['trials']} "
            f"| {s['converged_arms']}/{s['arms']} "
            f"| {_fmt_error(s['error_initial'])} -> {_fmt_error(s['error_final'])} "
            f"| {_fmt_error(s['error_initial_mean'])} -> {_fmt_error(s['error_final_mean'])} "
            f"| {s['peak_person_force']:.1f} / {_fmt_force(s['peak_person_force_sustained'])} "
            f"| {terms} |"
        )
    return "\n".join(lines) + "\n"


def plot_energy_curves(records: Sequence[dict[str, Any]], path: Path) -> None:
    """Energy per iteration, one panel per (user, arm), one line per trial."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    users = sorted({r["user"] for r in records})
    fig, axes = plt.subplots(len(users), 2, figsize=(8, 2.2 * len(users)), squeeze=False)
    for i, user in enumerate(users):
        for j, side in enumerate(("right", "left")):
            ax = axes[i][j]
            for r in records:
                if r["user"] != user:
                    continue
                for arm in r["arms"]:
                    if arm["side"] == side and arm["energies"]:
                        e = arm["energies"]
                        ax.plot(
                            range(1, len(e) + 1),
                            e,
                            marker="o",
                            label=f"{r['optimiser']} t{r['trial']}",
                        )
            ax.set_title(f"{user}, {side} arm", fontsize=9)
            ax.set_xlabel("iteration")
            ax.set_ylabel("energy (N)")
    fig.tight_layout()
    save_figure(fig, path, dpi=90)


def write_summary(records: Sequence[dict[str, Any]], out: Path, title: str) -> str:
    summary = summarise(records)
    table = table_ii(summary)
    (table_file, summary_file), (curves_file, paths_file) = SUMMARY_FILES, PLOT_FILES
    write_text_atomic(
        out / table_file,
        f"# {title}\n\nOurs (simulation) beside Gao et al. (IROS 2016, real Baxter). Mean (std) "
        "over the trials that reached dressing (the trials column says how many, when not all "
        "did). Iterations, time (our wall time) and energy are per trial, both arms together, "
        "as the paper's are; an arm not attempted adds none.\n\n" + table,
    )
    # A group with no optimised arm has NaN means: null in the file.
    write_json_atomic(out / summary_file, finite_or_null(summary))
    if records:
        plot_energy_curves(records, out / curves_file)
        plot_path_iterations(records, out / paths_file)
    return table


def save_config(
    out: Path,
    payload: dict[str, Any],
    rules: Sequence[str] = (),
    *,
    command: str | None = None,
) -> None:
    """Write the resolved config; your own update rules are saved with their code's SHA-256.

    ``command`` replaces the recorded ``dressing-sim ...`` command line, for scripts that run
    trials themselves. A resume calls :func:`check_resume` with the same ``payload`` first.
    """
    made = provenance()
    if command is not None:
        made["command"] = command
    write_json_atomic(out / "config.json", {**_with_own_rules(payload, rules), **made})


def _with_own_rules(payload: dict[str, Any], rules: Sequence[str]) -> dict[str, Any]:
    from dressing_sim.optim.rules import rule_source

    own = [src for r in rules if (src := rule_source(r)) is not None]
    return {**payload, **({"own_rules": own} if own else {})}


def _refuse_config_conflicts(path: Path, new: dict[str, Any]) -> None:
    if not path.exists():
        return
    try:
        conflicts = resume_conflicts(json.loads(path.read_text(encoding="utf-8")), new)
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as err:
        raise ConfigError("resume", f"cannot read {path}: {err!r}") from None
    if conflicts:
        raise ConfigError(
            "resume",
            f"{path} was written with other settings ({', '.join(conflicts)}); "
            "resume with the same settings or use another --out",
        )


def resume_conflicts(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    """The settings in which two saved configs would give different trials, by name.

    Users, rules and the number of trials may grow on a resume (its trials are added); the
    trial settings, each rule's learning rate, a dress run's user profile and your own rules'
    code must stay the same.
    """

    def settings(config: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
        trial = dict(config["trial"])
        rate = trial.pop("learning_rate", None)
        rules = config.get("optimisers") or [trial.get("optimiser")]
        trial.pop("optimiser", None)
        # Configs from before "learning_rates" ran every rule at the trial's rate.
        rates = config.get("learning_rates") or {r: rate for r in rules}
        return trial, rates

    if "trial" not in old or "trial" not in new:
        return ["trial"]  # e.g. a folder written by another command
    (old_trial, old_rates), (new_trial, new_rates) = settings(old), settings(new)
    out = [f"trial.{key}" for key in json_diff(old_trial, new_trial)]
    out += [
        f"learning rate of {r}"
        for r in sorted(old_rates.keys() & new_rates.keys())
        if old_rates[r] != new_rates[r]
    ]
    if json_diff(old.get("user"), new.get("user")):
        out.append("user")
    old_code = {src["spec"]: src.get("sha256") for src in old.get("own_rules", [])}
    out += [
        f"code of {src['spec']}"
        for src in new.get("own_rules", [])
        if src["spec"] in old_code and old_code[src["spec"]] != src.get("sha256")
    ]
    return out


def progress_bar(total: int, desc: str) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="trial", file=sys.stderr, disable=None)
