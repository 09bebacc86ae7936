"""Dress one user's right arm from each of the start poses perception samples (a sweep).

    .venv/bin/python experiments/start_sweep.py --user user4 --poses 0-29 --out results/sweep-a
    .venv/bin/python experiments/start_sweep.py --user user4 --poses 30-59 --out results/sweep-b
    .venv/bin/python experiments/start_sweep.py --summary results/sweep-a results/sweep-b
    .venv/bin/python experiments/start_sweep.py --user-file experiments/profiles/user4-still.toml \
        --poses 0-29 --out results/sweep-still-a

Perception samples 60 arm poses from the user's reach box and starts the dressing at the seen
pose nearest the movement-space GMM's heaviest reachable mean, so which pose becomes the start
depends on which hands the camera saw. This script takes that choice away: for each pose index
it runs a trial with ``--perception truth`` (W0 from the simulator's landmarks) whose right arm
starts at that pose, and records whether the first pass meets resistance. It answers which
poses make the cloth catch, whatever picks them. It patches the perception module in its own
process: ``fit_movement_space`` keeps the sampled hands and ``choose_start`` returns the one
asked for. The right arm runs ``--t-max`` iterations (1 by default: the question is the first
pass); the left arm is perceived as usual (it is out of the jacket's reach). Each pose's line
is appended to ``sweep.jsonl`` as it ends; ``config.json`` holds the trial config.

``--summary`` reads sweeps and prints per user how many poses resisted and how well the start
predicts it: the leave-one-out accuracy of a depth-2 decision tree on the start's joint angles
and hand position, beside always guessing the commoner outcome. ``--ranges USER`` adds, per
feature, its range over the poses that resisted and those that did not; ``--against`` another
sweep of the same poses (say with ``--w0-offset 0.002``) lists the poses whose outcome changed.
``--central USER`` asks whether poses near the GMM's start resist less (see :func:`central`).
``--user-file`` sweeps a profile file instead of a built-in user; a variant that keeps the
user's reach box (``experiments/profiles/user4-still.toml``) samples the same poses, and when
each side of ``--against`` holds one user, poses are matched by index across the two names.
docs/physics.md quotes it ("Which starts catch").
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from dressing_sim.dressing import perceive as perceive_module
from dressing_sim.dressing.experiment import save_config
from dressing_sim.dressing.trial import TrialConfig, run_trial
from dressing_sim.errors import ConfigError
from dressing_sim.io import append_jsonl, ensure_dir
from dressing_sim.users import UserProfile, builtin_user, load_profile


def parse_range(text: str) -> list[int]:
    """``"0-29"`` or ``"3,7,12"`` -> pose indices in [0, N_SAMPLES)."""
    n = perceive_module.N_SAMPLES
    try:
        if "-" in text:
            lo, hi = (int(v) for v in text.split("-", 1))
            out = list(range(lo, hi + 1))
        else:
            out = [int(v) for v in text.split(",")]
    except ValueError:
        raise ConfigError(
            "--poses", f"give A-B or a comma list of integers; got {text!r}"
        ) from None
    if not out or min(out) < 0 or max(out) >= n:
        raise ConfigError("--poses", f"indices must be in [0, {n - 1}]; got {text!r}")
    return out


class _StartOutOfReach(Exception):
    """The asked pose's hand (plus the grip offset) is beyond the gripper's reach."""


@contextlib.contextmanager
def asked_start(index: int) -> Iterator[None]:
    """Within it, perception starts the right arm at sampled pose ``index``."""
    fit, choose = perceive_module.fit_movement_space, perceive_module.choose_start
    hands: list[np.ndarray] = []

    def keep_hands(points: np.ndarray, **kw: Any) -> Any:
        hands.append(np.array(points))
        return fit(points, **kw)

    def pose_asked(space: Any, reachable: Any) -> tuple[int, np.ndarray]:
        if len(hands) == 1:  # the right arm, perceived first; truth sees every hand
            hand = hands[0][index].copy()
            if not reachable(hand.copy()):
                raise _StartOutOfReach(hand.tolist())
            return -1, hand
        return choose(space, reachable)

    perceive_module.fit_movement_space = keep_hands
    perceive_module.choose_start = pose_asked
    try:
        yield
    finally:
        perceive_module.fit_movement_space, perceive_module.choose_start = fit, choose


def sweep(profile: UserProfile, poses: list[int], config: TrialConfig, out: Path) -> None:
    user = profile.name
    for index in poses:
        try:
            with asked_start(index):
                rec = run_trial(profile, config)
        except _StartOutOfReach as err:
            line = {"user": user, "pose_index": index, "pose": None, "hand": err.args[0]}
            append_jsonl(out / "sweep.jsonl", {**line, "termination": "start_out_of_reach"})
            print(f"pose {index}: out of the gripper's reach", flush=True)
            continue
        if not rec["arms"]:
            raise SystemExit(f"pose {index}: the trial failed: {rec['message']}")
        arm = rec["arms"][0]
        summary = rec["perception"].get("right", {})
        dets = arm["detections"]
        append_jsonl(
            out / "sweep.jsonl",
            {
                "user": user,
                "pose_index": index,
                "pose": summary.get("start_pose"),
                "hand": summary.get("start_mean"),
                "termination": arm["termination"],
                "message": arm.get("message", ""),
                "resisted": bool(dets),
                "first_detection": dets[0] if dets else None,
                "energies": arm["energies"],
                "peak_person": arm["peak_person"],
                "jacket_on": arm["jacket_on"]["on"] if arm.get("jacket_on") else None,
                "initial_path": arm["paths"][0] if arm["paths"] else None,
            },
        )
        print(f"pose {index}: {arm['termination']}, resisted {bool(dets)}", flush=True)


def read_sweeps(folders: list[Path]) -> list[dict[str, Any]]:
    """Every pose line of the folders' ``sweep.jsonl``."""
    return [json.loads(line) for f in folders for line in (f / "sweep.jsonl").open()]


def _was_dressed(row: dict[str, Any]) -> bool:
    return row["pose"] is not None and row["termination"] != "unreachable"


def _dressed(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [r for r in rows if _was_dressed(r)]


def _features(rows: list[dict[str, Any]]) -> tuple[list[str], np.ndarray]:
    """The pose's joint angles and the hand's coordinates that vary over ``rows``."""
    names = [*rows[0]["pose"], "hand x", "hand y", "hand z"]
    x = np.array([[*r["pose"].values(), *r["hand"]] for r in rows], dtype=float)
    keep = np.ptp(x, axis=0) > 0.0
    return [n for n, k in zip(names, keep, strict=True) if k], x[:, keep]


def predictability(rows: list[dict[str, Any]]) -> tuple[float, float]:
    """Leave-one-out accuracy of a depth-2 tree on the start's features, and of the majority."""
    from sklearn.model_selection import LeaveOneOut, cross_val_score
    from sklearn.tree import DecisionTreeClassifier

    _, x = _features(rows)
    y = np.array([r["resisted"] for r in rows])
    majority = max(float(y.mean()), 1.0 - float(y.mean()))
    if len(set(y.tolist())) < 2:
        return 1.0, majority
    tree = DecisionTreeClassifier(max_depth=2, random_state=0)
    return float(cross_val_score(tree, x, y, cv=LeaveOneOut()).mean()), majority


def summarise(folders: list[Path]) -> str:
    """Per user: poses, resisted, safety aborts (with or without a detection before them),
    armhole on, and how well the start predicts resistance."""
    rows = read_sweeps(folders)
    lines = [
        "| user | poses | dressed | resisted | safety aborts | armhole on "
        "| tree, leave-one-out | majority |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for user in sorted({r["user"] for r in rows}):
        mine = [r for r in rows if r["user"] == user]
        ran = _dressed(mine)
        tree, majority = predictability(ran) if ran else (0.0, 0.0)
        on = sum(bool(r["jacket_on"]) for r in ran)
        aborts = sum(r["termination"] == "safety_abort" for r in ran)
        lines.append(
            f"| {user} | {len(mine)} | {len(ran)} | {sum(r['resisted'] for r in ran)} "
            f"| {aborts} | {on} | {tree:.2f} | {majority:.2f} |"
        )
    return "\n".join(lines)


def ranges(folders: list[Path], user: str) -> str:
    """Per varying start feature, its range over the poses that resisted and those that did not."""
    ran = _dressed([r for r in read_sweeps(folders) if r["user"] == user])
    if not ran:
        raise ConfigError("--ranges", f"no dressed pose of {user} in these sweeps")
    names, x = _features(ran)
    hit = np.array([r["resisted"] for r in ran])
    lines = [
        "| quantity | resisted: min / median / max | did not: min / median / max |",
        "|---|---|---|",
    ]
    for j, name in enumerate(names):
        cells = [
            f"{v.min():.3f} / {float(np.median(v)):.3f} / {v.max():.3f}" if v.size else "none"
            for v in (x[hit, j], x[~hit, j])
        ]
        lines.append(f"| {name} | {cells[0]} | {cells[1]} |")
    return "\n".join(lines)


def _seed(folder: Path) -> int:
    return int(json.loads((folder / "config.json").read_text())["trial"]["seed"])


def auc(score: np.ndarray, positive: np.ndarray) -> float:
    """P(a positive's score > a negative's), ties counting half (the Mann-Whitney U / n1 n0)."""
    pos, neg = score[positive], score[~positive]
    greater = (pos[:, None] > neg[None, :]).sum() + 0.5 * (pos[:, None] == neg[None, :]).sum()
    return float(greater / (pos.size * neg.size))


def central(folders: list[Path], user: str, *, nearest: int = 10) -> str:
    """Do poses near the GMM's start resist less? Distance of each pose's hand from the start.

    The movement space is fitted again to the sweep's hands in pose order with the sweep's
    seed, as ``--perception truth`` fits it (the simulator sees every hand), and the start is
    its heaviest mean: perception's start when the gripper can reach it. Needs all the poses.
    Prints the poses resisting among the ``nearest`` to it, the AUC of distance for resisting
    against quiet poses (0.5: distance tells nothing) and a two-sided permutation p-value
    (10,000 shuffles of the outcomes, seed 0).
    """
    from dressing_sim.vision.movement import fit_movement_space

    found = {f: [r for r in read_sweeps([f]) if r["user"] == user] for f in folders}
    seeds = {_seed(f) for f, rows in found.items() if rows}
    rows = sorted((r for rows in found.values() for r in rows), key=lambda r: r["pose_index"])
    n = perceive_module.N_SAMPLES
    if [r["pose_index"] for r in rows] != list(range(n)) or len(seeds) != 1:
        raise ConfigError("--central", f"needs one sweep of all {n} poses of {user} at one seed")
    hands = np.array([r["hand"] for r in rows], dtype=float)
    space = fit_movement_space(hands, seed=seeds.pop())
    start = space.means[int(np.argmax(space.weights))]
    # Perception starts at the seen pose nearest the mean, reachable or not.
    first = int(np.argmin(np.linalg.norm(hands - start, axis=1)))
    ran = [i for i, r in enumerate(rows) if _was_dressed(r)]
    dist = np.linalg.norm(hands[ran] - start, axis=1)
    hit = np.array([rows[i]["resisted"] for i in ran])
    order = np.argsort(dist, kind="stable")
    close = int(hit[order[:nearest]].sum())
    line = (
        f"{user}: the start is nearest pose {rows[first]['pose_index']}; "
        f"{close} of the {nearest} poses nearest it resisted ({nearest * hit.mean():.1f} "
        f"at the sweep's rate, {int(hit.sum())} of {hit.size})"
    )
    if 0 < hit.sum() < hit.size:
        observed = auc(dist, hit)
        rng = np.random.default_rng(0)
        shuffled = np.array([auc(dist, rng.permutation(hit)) for _ in range(10_000)])
        p = float(np.mean(np.abs(shuffled - 0.5) >= abs(observed - 0.5) - 1e-12))
        line += (
            f"; median distance {float(np.median(dist[hit])):.3f} m resisting, "
            f"{float(np.median(dist[~hit])):.3f} m quiet; AUC {observed:.2f}, p = {p:.3f}"
        )
    return line


def flips(a: list[Path], b: list[Path]) -> list[tuple[str, int, bool, bool]]:
    """(user, pose, resisted in a, in b) for every pose dressed in both whose outcome changed.

    When ``a`` and ``b`` each hold one user, poses are matched by index whatever the names,
    so a variant profile compares with its user ("user4 / user4-still").
    """
    rows_a, rows_b = _dressed(read_sweeps(a)), _dressed(read_sweeps(b))
    names_a, names_b = {r["user"] for r in rows_a}, {r["user"] for r in rows_b}
    if len(names_a) == 1 and len(names_b) == 1 and names_a != names_b:
        label = f"{names_a.pop()} / {names_b.pop()}"
        first = {(label, r["pose_index"]): r["resisted"] for r in rows_a}
        second = {(label, r["pose_index"]): r["resisted"] for r in rows_b}
    else:
        first = {(r["user"], r["pose_index"]): r["resisted"] for r in rows_a}
        second = {(r["user"], r["pose_index"]): r["resisted"] for r in rows_b}
    both = sorted(first.keys() & second.keys())
    return [(u, i, first[u, i], second[u, i]) for u, i in both if first[u, i] != second[u, i]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--user", default="user4")
    parser.add_argument("--user-file", type=Path, help="a profile TOML instead of --user")
    parser.add_argument("--poses", default="0-59", help="A-B or a comma list")
    parser.add_argument("--seed", type=int, default=0, help="the trial seed (which poses)")
    parser.add_argument("--t-max", type=int, default=1)
    parser.add_argument("--w0-offset", type=float, default=0.0, help="m, as the CLI's flag")
    parser.add_argument("--out", type=Path)
    parser.add_argument("--summary", type=Path, nargs="+", help="sweep folders to summarise")
    parser.add_argument("--ranges", metavar="USER", help="with --summary: one user's features")
    parser.add_argument("--against", type=Path, nargs="+", help="with --summary: count flips")
    parser.add_argument(
        "--central", metavar="USER", help="with --summary: resistance by distance from the start"
    )
    args = parser.parse_args()
    if args.summary:
        missing = [
            str(f)
            for f in [*args.summary, *(args.against or [])]
            if not (f / "sweep.jsonl").is_file()
        ]
        if missing:
            print(
                f"error: --summary/--against: no sweep.jsonl in {', '.join(missing)}",
                file=sys.stderr,
            )
            raise SystemExit(2)
        print(summarise(args.summary))
        try:
            if args.ranges:
                print(ranges(args.summary, args.ranges))
            if args.central:
                print(central(args.summary, args.central))
        except ConfigError as err:
            print(f"error: {err}", file=sys.stderr)
            raise SystemExit(2) from None
        if args.against:
            changed = flips(args.summary, args.against)
            print(
                f"{len(changed)} poses changed:",
                *(f"{u} {i}: {p} -> {q}" for u, i, p, q in changed),
                sep="\n",
            )
        return
    try:
        if args.out is None:
            raise ConfigError("--out", "give a folder for sweep.jsonl")
        profile = load_profile(args.user_file) if args.user_file else builtin_user(args.user)
        poses = parse_range(args.poses)
        config = TrialConfig(
            jacket="coarse",
            perception="truth",
            t_max=args.t_max,
            seed=args.seed,
            w0_offset=args.w0_offset,
        )
        out = ensure_dir(args.out)
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    payload = {
        "user": profile.name,
        "user_file": str(args.user_file) if args.user_file else None,
        "profile": profile.to_dict(),
        "poses": poses,
        "trial": config.to_dict(),
    }
    save_config(out, payload, command=" ".join(["python", *sys.argv]))
    sweep(profile, poses, config, out)


if __name__ == "__main__":
    main()
