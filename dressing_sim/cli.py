"""The ``dressing-sim`` command line."""

from __future__ import annotations

import inspect
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Union

import tyro

from dressing_sim._checks import integer, real
from dressing_sim.errors import ConfigError, DressingSimError
from dressing_sim.synthetic.benchmark import SyntheticConfig

if TYPE_CHECKING:  # the scene pulls in MuJoCo and dm_control: import it only when used
    from dressing_sim.scene.compose import DressingScene


def _join_docstring_lines() -> None:
    """Let a field docstring's wrapped lines read as one paragraph in ``--help``.

    tyro 1.0 takes field docstrings as written, continuation indent included, and starts a new
    line before any line that does not begin with a letter: every wrapped docstring came out
    broken after its first line. Dedenting them first (``inspect.cleandoc``) restores tyro's
    own rule (blank lines and list items still break). A tyro without the hook is left as is.
    """
    docstrings = getattr(tyro, "_docstrings", None)
    parse = getattr(docstrings, "parse_docstring_from_object", None)
    if docstrings is None or parse is None or getattr(parse, "dedented", False):
        return

    def dedented(obj: object) -> dict[str, str]:
        return {name: inspect.cleandoc(text) for name, text in parse(obj).items()}

    dedented.dedented = True  # type: ignore[attr-defined]
    docstrings.parse_docstring_from_object = dedented


_join_docstring_lines()


@dataclass(frozen=True, kw_only=True)
class Synthetic:
    """Run the synthetic benchmark (paper Section V-A, Table I)."""

    config: tyro.conf.OmitArgPrefixes[SyntheticConfig] = field(default_factory=SyntheticConfig)
    out: Path = Path("results/synthetic")
    """Output folder (created if missing)."""
    figures: bool = True
    """Write the Fig. 2-like iteration plot and the distributions plot."""
    rerun: tuple[str, ...] = ("off",)
    """Recording: off, spawn, save FILE.rrd or connect URL."""
    rerun_pairs: int = 10
    """Pairs whose every iteration is recorded, for every method (the first N)."""

    def run(self) -> int:
        from dressing_sim.io import ensure_dir
        from dressing_sim.synthetic.runner import run_synthetic

        target = _rerun_target(self.rerun)
        integer("rerun_pairs", self.rerun_pairs, 0)
        pairs = self.config.load_pairs()  # a missing or malformed dataset is refused here
        out = ensure_dir(self.out)
        sink = _rerun_sink(target, "synthetic")  # opened once every input has been checked
        try:
            result = run_synthetic(self.config, out, figures=self.figures, pairs=pairs)
            print(result["table"], end="")
            print(f"wrote {out}/{', '.join(result['files'])}")
            if sink is not None:
                _record_synthetic(sink, self.config, pairs[: self.rerun_pairs])
        finally:
            if sink is not None:
                sink.close()
        if sink is not None:
            where = f" to {target.location}" if target.mode == "save" else ""
            recorded = min(self.rerun_pairs, len(pairs))
            print(f"recorded {recorded} pairs x {len(self.config.methods)} methods{where}")
        return 0


def _record_synthetic(sink: Any, config: SyntheticConfig, pairs: Sequence[Any]) -> None:
    """Log every iteration of every method on ``pairs``, run again (results keep no paths)."""
    from dressing_sim.record.sink import log_synthetic_run
    from dressing_sim.synthetic.benchmark import run_one

    for method in config.methods:
        rule = config.rule(method)
        for k, pair in enumerate(pairs):
            res = run_one(pair, rule, config.optimiser, config.step)
            log_synthetic_run(
                sink,
                pair=k,
                method=method,
                paths=res.paths,
                optimal=pair.optimal,
                energies=res.energies,
            )


@dataclass(frozen=True, kw_only=True)
class Dataset:
    """Write generated synthetic pairs to a dataset file (the documented JSON format)."""

    out: Path
    """File to write."""
    seed: int = 0
    """Seed of the generator."""
    pairs: int = 100
    """Number of pairs."""

    def run(self) -> int:
        from dressing_sim.synthetic.dataset import (
            GeneratorConfig,
            generate_pairs,
            generator_meta,
            save_pairs,
        )

        if self.out.parent and not self.out.parent.exists():
            raise ConfigError("out", f"folder {str(self.out.parent)!r} does not exist")
        config = GeneratorConfig()
        pairs = generate_pairs(self.pairs, self.seed, config)
        meta = {
            **generator_meta(self.seed, self.pairs, config),
            "regenerate": f"dressing-sim dataset --seed {self.seed} --pairs {self.pairs} "
            f"--out {self.out.name}",
        }
        try:
            save_pairs(self.out, pairs, meta)
        except OSError as err:
            raise ConfigError("out", f"cannot write {str(self.out)!r}: {err.strerror}") from None
        print(f"wrote {len(pairs)} pairs to {self.out}")
        return 0


@dataclass(frozen=True, kw_only=True)
class BenchSynthetic:
    """Time the full synthetic Table I (all methods x all pairs)."""

    repeats: int = 3
    """Number of timed runs; the median is reported."""
    jobs: int = 0
    """Worker processes (0: one per core)."""
    pairs: int = 100
    """Number of generated pairs."""

    def run(self) -> int:
        from dressing_sim.synthetic.benchmark import time_table_i

        integer("repeats", self.repeats, 1)
        stats = time_table_i(SyntheticConfig(pairs=self.pairs, jobs=self.jobs), self.repeats)
        walls = ", ".join(f"{w:.2f}" for w in stats["wall_times"])
        print(
            f"synthetic Table I: {stats['runs']} optimisations on {stats['jobs']} worker(s): "
            f"median wall {stats['median']:.2f} s over {self.repeats} runs ({walls})"
        )
        return 0


@dataclass(frozen=True, kw_only=True)
class BenchScene:
    """Real-time factor of the full scene per jacket resolution, and its cost split."""

    seconds: float = 3.0
    """Simulated seconds per timed run."""
    repeats: int = 3
    """Timed runs per resolution; the median is reported."""

    def run(self) -> int:
        from dressing_sim.scene.bench import bench_scene, check_bench

        check_bench(self.seconds, self.repeats)  # before the table's header is printed
        print(
            "| cloth | integrator | jacket | vertices | timestep (s) "
            "| real-time factor (median) | runs | collision | constraint solver | rest |"
        )
        print("|---|---|---|---|---|---|---|---|---|---|")
        for row in bench_scene(self.seconds, self.repeats):
            runs = ", ".join(f"{r:.2f}" for r in row["runs"])
            print(
                f"| {row['cloth']} | {row['integrator']} | {row['jacket']} "
                f"| {row['vertices']} | {row['timestep']} "
                f"| {row['real_time_factor']:.2f}x | {runs} | {row['collision']:.0%} "
                f"| {row['solver']:.0%} | {row['rest']:.0%} |"
            )
        return 0


@dataclass(frozen=True, kw_only=True)
class BenchTrial:
    """Wall time of one full dressing trial, its split, and recording overhead. The left arm is
    run only within the jacket's reach (no built-in user's is), so by default it gets only its
    reach check; --both-arms runs it in physics."""

    user: str = "user1"
    """Built-in user to dress."""
    repeats: int = 3
    """Timed runs (each also once with a recording); the median is reported."""
    record: bool = True
    """Also time the trial with a saved rerun recording."""
    both_arms: bool = False
    """Run the left arm in physics even though the jacket does not reach it (it drags the
    dressed side), so the time is that of a trial with both arms moving."""
    timers: bool = False
    """Run one more trial under MuJoCo's timers: where mj_step's time goes (shares only, the
    timer callback slows each step) and how many iterations the constraint solver takes."""
    trial: tyro.conf.OmitArgPrefixes[TrialArgs] = field(default_factory=lambda: TrialArgs())

    def run(self) -> int:
        from dressing_sim.dressing.bench import (
            bench_trial,
            format_bench,
            format_physics,
            profile_physics,
        )

        integer("repeats", self.repeats, 1)
        config = self.trial.config()
        if self.both_arms:
            config = replace(config, beyond_jacket_reach=True)
        result = bench_trial(
            _profile(self.user, None), config, repeats=self.repeats, record=self.record
        )
        print(format_bench(result), end="", flush=True)
        if self.timers:
            print(format_physics(profile_physics(_profile(self.user, None), config)), end="")
        return 0


@dataclass(frozen=True, kw_only=True)
class BenchVision:
    """Time per depth image and per pose estimate (no thread limit set), and the movement-space
    fit on one thread against OpenBLAS's default threads."""

    runs: int = 20
    """Timed runs per measurement; the median is reported."""
    busy: bool = False
    """Time the movement-space fit beside a spinning process, as under --jobs."""

    def run(self) -> int:
        from dressing_sim.vision.bench import run_bench

        run_bench(runs=self.runs, busy=self.busy)  # checks runs before building anything
        return 0


@dataclass(frozen=True)
class Bench:
    """Benchmarks that print figures."""

    target: tyro.conf.OmitSubcommandPrefixes[
        Union[  # noqa: UP007
            Annotated[BenchSynthetic, tyro.conf.subcommand("synthetic")],
            Annotated[BenchScene, tyro.conf.subcommand("scene")],
            Annotated[BenchTrial, tyro.conf.subcommand("trial")],
            Annotated[BenchVision, tyro.conf.subcommand("vision")],
        ]
    ]

    def run(self) -> int:
        return self.target.run()


@dataclass(frozen=True, kw_only=True)
class SceneArgs:
    """Which scene to build (user profiles arrive with the users work; until then a body
    is scaled from stature and mass)."""

    jacket: str = "default"
    """Jacket resolution: default or coarse."""
    cloth: str = "edge"
    """Cloth model: edge (fast) or elastic (MuJoCo 2D elasticity, discrete integrator)."""
    stature: float | None = None
    """Body height of the person (m); default: the built-in 50th-percentile body."""
    mass: float = 75.0
    """Body mass of the person (kg), used with ``stature``."""

    def build(self) -> DressingScene:
        from dressing_sim.scene.compose import SceneOptions, build_scene
        from dressing_sim.scene.human import HumanBody

        options = SceneOptions(jacket=self.jacket, cloth=self.cloth)
        body = None if self.stature is None else HumanBody.from_stature(self.stature, self.mass)
        return build_scene(body, options)


@dataclass(frozen=True, kw_only=True)
class View:
    """Open the MuJoCo interactive viewer on the dressing scene."""

    scene: tyro.conf.OmitArgPrefixes[SceneArgs] = field(default_factory=SceneArgs)

    def run(self) -> int:
        from dressing_sim.scene.render import view

        view(self.scene.build())
        return 0


#: Largest snapshot (width, height): ``build_scene`` gives the model a 1280 x 960 offscreen
#: framebuffer (``visual.global.offwidth/offheight``), and MuJoCo renders no larger image.
SNAPSHOT_MAX_SIZE = (1280, 960)


@dataclass(frozen=True, kw_only=True)
class Snapshot:
    """Render a still of the dressing scene headless (EGL) to a PNG file."""

    out: Path = Path("scene.png")
    """PNG file to write."""
    settle: float = 1.5
    """Simulated seconds to let the jacket drape first."""
    width: int = 960
    """Image width (pixels)."""
    height: int = 720
    """Image height (pixels)."""
    scene: tyro.conf.OmitArgPrefixes[SceneArgs] = field(default_factory=SceneArgs)

    def run(self) -> int:
        from dressing_sim.scene.render import snapshot

        real("settle", self.settle, 0.0, 30.0, "s")
        # Checked here: past the framebuffer MuJoCo fails deep in the renderer, and a negative
        # size can abort Python.
        integer("width", self.width, 1, SNAPSHOT_MAX_SIZE[0], "pixels")
        integer("height", self.height, 1, SNAPSHOT_MAX_SIZE[1], "pixels")
        if self.out.suffix.lower() != ".png":
            raise ConfigError("out", f"must be a .png file, got {str(self.out)!r}")
        if not self.out.parent.is_dir():
            raise ConfigError("out", f"folder {str(self.out.parent)!r} does not exist")
        scene = self.scene.build()
        scene.run_for(self.settle)  # let the jacket drape
        snapshot(scene, self.out, width=self.width, height=self.height)
        print(f"wrote {self.out}")
        return 0


def _rerun_target(tokens: tuple[str, ...]) -> Any:
    """The checked --rerun target; checked before anything is written (a save folder is only
    checked writable here), created and opened by :func:`_rerun_sink`."""
    from dressing_sim.record.sink import parse_rerun_target

    return parse_rerun_target(tokens, create_folder=False)


def _rerun_sink(target: Any, name: str) -> Any:
    """The open recording of ``target`` (None for off); call it once all input is checked."""
    from dressing_sim.io import ensure_dir
    from dressing_sim.record.sink import open_sink

    if target.mode == "off":
        return None
    if target.mode == "save":
        ensure_dir(Path(target.location).parent, "rerun")
    return open_sink(target, recording_name=name)


@dataclass(frozen=True, kw_only=True)
class UserShow:
    """Print a user profile (TOML) to stdout."""

    name: tyro.conf.Positional[str]
    """A built-in user (user1 ... user6) or random<SEED>."""

    def run(self) -> int:
        from dressing_sim.users import format_profile

        print(format_profile(_profile(self.name, None)), end="")
        return 0


@dataclass(frozen=True, kw_only=True)
class UserNew:
    """Write a random user profile (TOML) from a seed."""

    seed: int
    """Seed of the random user."""
    out: Path
    """TOML file to write."""

    def run(self) -> int:
        from dressing_sim.users import random_user, save_profile

        integer("seed", self.seed, 0)
        if self.out.suffix != ".toml":
            raise ConfigError("out", f"must be a .toml file, got {str(self.out)!r}")
        try:
            save_profile(random_user(self.seed), self.out)
        except OSError as err:
            raise ConfigError("out", f"cannot write {str(self.out)!r}: {err.strerror}") from None
        print(f"wrote {self.out}")
        return 0


@dataclass(frozen=True)
class User:
    """Show or create simulated user profiles."""

    action: tyro.conf.OmitSubcommandPrefixes[
        Union[  # noqa: UP007
            Annotated[UserShow, tyro.conf.subcommand("show")],
            Annotated[UserNew, tyro.conf.subcommand("new")],
        ]
    ]

    def run(self) -> int:
        return self.action.run()


def _profile(
    user: str | None,
    user_file: Path | None,
    random_seed: int | None = None,
    *,
    field: str = "user",
) -> Any:
    """The profile chosen by --user (``field`` names that flag in errors), --user-file or
    --random-user."""
    from dressing_sim.errors import InvalidName
    from dressing_sim.users import USER_NAMES, builtin_user, load_profile, random_user
    from dressing_sim.users.profile import MAX_SEED

    chosen = [x is not None for x in (user, user_file, random_seed)]
    if sum(chosen) > 1:
        raise ConfigError("user", "give only one of --user, --user-file and --random-user")
    if user_file is not None:
        return load_profile(user_file)
    if random_seed is not None:
        integer("random_user", random_seed, 0, MAX_SEED, note="(a seed)")
        return random_user(random_seed)
    name = user or "user1"
    valid = (*USER_NAMES, "random<SEED>")
    digits = name[6:]
    # isdigit() alone passes digits int() refuses ("²"); only ASCII digits make a seed.
    if name.startswith("random") and digits.isascii() and digits.isdigit():
        if int(digits) > MAX_SEED:
            raise ConfigError(
                field,
                f"{name!r} has a seed above {MAX_SEED}; valid values are: "
                f"{', '.join(valid)} (SEED an integer in [0, {MAX_SEED}])",
            )
        return random_user(int(digits))
    if name not in USER_NAMES:
        raise InvalidName(field, name, valid)
    return builtin_user(name)


@dataclass(frozen=True, kw_only=True)
class TrialArgs:
    """Options of a dressing trial."""

    optimiser: str = "adam"
    """Update rule: adam, sgd, momentum, adagrad, rmsprop, or your own as MODULE:CLASS or
    FILE.py:CLASS."""
    learning_rate: float = 0.02
    """Learning rate of the rule (m; m per N for sgd and momentum)."""
    t_max: int = 8
    """Most iterations per arm."""
    tau_energy: float = 0.0
    """Energy (N) at or below which an arm's path has converged."""
    seed: int = 0
    """Seed of the first trial (trial k uses seed + k)."""
    jacket: str = "default"
    """Jacket resolution: default or coarse."""
    perception: str = "vision"
    """vision (depth camera, forest, GMM) or truth (simulator landmarks; ablation)."""
    threshold: float = 5.0
    """Resistance threshold tau_f on the windowed force (N)."""
    window: int = 15
    """Force window N (samples at 100 Hz)."""
    detect: str = "both"
    """Resistance test: both (|F| > threshold, the paper's) or rising (F > threshold)."""
    direction: str = "change"
    """Force vector of a resistance: change ((Fx, Fy, Fz), the paper's) or signed (turned
    by the sign of F, so a falling force points the way the load pushed)."""
    sensor_noise: float = 0.3
    """Per-axis wrist sensor noise (N); 0 turns it off."""
    warn: float = 15.0
    """Safety warn tier (N): a windowed wrist force above it is recorded as a snag."""
    abort: float = 35.0
    """Safety abort tier (N): a windowed wrist force or a force on the person above it stops
    the motion; below 65 (the lowest ISO limit)."""
    approach: float = 0.05
    """How far beyond the hand the armhole starts its approach (m); 0.02-0.3."""
    approach_rise: float = 0.0
    """How far below the start the approach comes in before rising straight up to it (m);
    0-0.2, 0 by default (under study)."""
    w0_offset: float = 0.0
    """Move W0's elbow and shoulder this far below the perceived arm (m): a controlled
    perception error; 0-0.2."""
    resistance_point: str = "target"
    """Point a resistance returns to Algorithm 1: target (the commanded gripper point, the
    default) or gripper (where the simulated gripper is, about 1 cm behind)."""
    beyond_jacket_reach: bool = False
    """Dress the left arm even when the jacket does not reach it (the robot drags the dressed
    side across the back); to study that failure."""

    def config(self, optimiser: str | None = None) -> Any:
        from dressing_sim.dressing.trial import TrialConfig
        from dressing_sim.sensing.force import ForceConfig
        from dressing_sim.sensing.safety import SafetyConfig

        # ForceConfig and TrialConfig check every field, under the same names as the flags.
        return TrialConfig(
            optimiser=optimiser or self.optimiser,
            learning_rate=self.learning_rate,
            t_max=self.t_max,
            tau_energy=self.tau_energy,
            seed=self.seed,
            jacket=self.jacket,
            perception=self.perception,
            sensor_noise=self.sensor_noise,
            force=ForceConfig(
                threshold=self.threshold,
                window=self.window,
                detect=self.detect,
                direction=self.direction,
            ),
            safety=SafetyConfig(warn=self.warn, abort=self.abort),
            approach=self.approach,
            approach_rise=self.approach_rise,
            w0_offset=self.w0_offset,
            resistance_point=self.resistance_point,
            beyond_jacket_reach=self.beyond_jacket_reach,
        )


def _run_and_summarise(
    profiles: list[Any],
    configs: list[Any],
    trials: int,
    out: Path,
    jobs: int,
    resume: bool,
    sink: Any,
    title: str,
) -> list[dict[str, Any]]:
    """Run the trials with a progress bar, close the recording, print and write the summary."""
    from dressing_sim.dressing.experiment import (
        PLOT_FILES,
        SUMMARY_FILES,
        TRIALS_FILE,
        progress_bar,
        run_trials,
        write_summary,
    )

    try:
        with progress_bar(len(profiles) * len(configs) * trials, title) as bar:
            records = run_trials(
                profiles,
                configs,
                trials,
                out,
                jobs=jobs,
                resume=resume,
                sink=sink,
                on_record=lambda _: bar.update(),
            )
    finally:
        if sink is not None:
            sink.close()
    print(write_summary(records, out, title), end="")
    # The records are in trials.jsonl, and write_summary plots only when there are some.
    written = [TRIALS_FILE] if records else []
    written += ["config.json", *SUMMARY_FILES, *(PLOT_FILES if records else ())]
    print(f"wrote {out}/{', '.join(written)}")
    return records


def _arm_notes(records: Sequence[dict[str, Any]]) -> str:
    """Why each arm that did not finish stopped, one line per arm (from the trial records)."""
    lines = []
    for r in records:
        for arm in r.get("arms", []):
            if arm["termination"] not in ("converged", "t_max") and arm.get("message"):
                why = _why(arm["termination"], arm["message"])
                lines.append(f"trial {r['trial']}, {arm['side']} arm: {why}")
        if not r.get("arms") and r.get("message"):
            lines.append(f"trial {r['trial']}: {_why(r['termination'], r['message'])}")
    return "".join(f"{line}\n" for line in lines)


def _why(termination: str, message: str) -> str:
    # A probe's abort message already starts with its reason ("safety_abort: ...").
    return message if message.startswith(f"{termination}:") else f"{termination}: {message}"


@dataclass(frozen=True, kw_only=True)
class Dress:
    """Dress one simulated user: perceive, then the right and the left arm, per trial."""

    user: str | None = None
    """Built-in user (user1 ... user6) or random<SEED>; default user1."""
    user_file: Path | None = None
    """A user profile TOML file instead of --user."""
    random_user: int | None = None
    """A random user from this seed instead of --user."""
    trials: int = 1
    """Number of trials."""
    jobs: int = 1
    """Worker processes (0: one per core)."""
    out: Path = Path("results/dress")
    """Output folder: trials.jsonl, table2.md, summary.json, config.json, energy_curves.png,
    paths.png."""
    resume: bool = False
    """Keep the trials already in OUT/trials.jsonl and run only the missing ones."""
    rerun: tuple[str, ...] = ("off",)
    """Recording: off, spawn, save FILE.rrd or connect URL."""
    trial: tyro.conf.OmitArgPrefixes[TrialArgs] = field(default_factory=TrialArgs)

    def run(self) -> int:
        from dressing_sim.dressing.experiment import check_resume, check_run, save_config
        from dressing_sim.io import ensure_dir

        profile = _profile(self.user, self.user_file, self.random_user)
        config = self.trial.config()
        target = _rerun_target(self.rerun)
        check_run(self.trials, self.jobs, recording=target.mode != "off")
        payload = {"user": profile.to_dict(), "trial": config.to_dict(), "trials": self.trials}
        rules = [config.optimiser]
        if self.resume:  # only reads OUT: refused before anything is written
            check_resume(self.out, [profile], [config], self.trials, payload=payload, rules=rules)
        out = ensure_dir(self.out)
        save_config(out, payload, rules=rules)
        sink = _rerun_sink(target, f"dress {profile.name}")
        records = _run_and_summarise(
            [profile],
            [config],
            self.trials,
            out,
            self.jobs,
            self.resume,
            sink,
            f"Dressing {profile.name}",
        )
        print(_arm_notes(records), end="")
        return 0


def _rule_rates(items: Sequence[str], names: Sequence[str]) -> dict[str, float]:
    """``RULE=RATE`` items as a mapping; each rule must be one the experiment runs, once."""
    from dressing_sim.dressing.trial import LEARNING_RATES
    from dressing_sim.errors import InvalidName

    rates: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep:
            raise ConfigError("rule_rates", f"expected RULE=RATE, got {item!r}")
        if name not in names:
            raise InvalidName("rule_rates", name, names)
        if name in rates:
            raise ConfigError("rule_rates", f"{name!r} is given twice")
        rate: object = value  # a string that is no number is refused as itself
        try:
            rate = float(value)
        except ValueError:
            pass
        # TrialConfig.learning_rate's range, under this flag's name.
        rates[name] = real(f"rule_rates: {name}", rate, *LEARNING_RATES)
    return rates


@dataclass(frozen=True, kw_only=True)
class Experiment:
    """The paper's Table II: the six built-in users x trials; or all five rules on them."""

    users: tuple[str, ...] = ("user1", "user2", "user3", "user4", "user5", "user6")
    """Users to dress: built-in (user1 ... user6) or random<SEED>."""
    trials: int = 5
    """Trials per user (and rule)."""
    compare_optimisers: bool = False
    """Run all five update rules on the same users and seeds (a physics Table I)."""
    extra_optimisers: tuple[str, ...] = ()
    """Your own update rules (MODULE:CLASS or FILE.py:CLASS), run on the same users and seeds
    after the others."""
    rule_rates: tuple[str, ...] = ()
    """Learning rates of single rules as RULE=RATE, instead of --learning-rate for that rule
    (e.g. sgd=0.004 momentum=0.004: sgd's and momentum's rate is in m per N)."""
    jobs: int = 0
    """Worker processes (0: one per core)."""
    out: Path = Path("results/experiment")
    """Output folder."""
    resume: bool = False
    """Keep finished trials in OUT/trials.jsonl and run only the missing ones."""
    rerun: tuple[str, ...] = ("off",)
    """Recording: off, spawn, save FILE.rrd or connect URL (needs --jobs 1)."""
    trial: tyro.conf.OmitArgPrefixes[TrialArgs] = field(default_factory=TrialArgs)

    def configs(self) -> list[Any]:
        """One checked TrialConfig per update rule, in the order they run."""
        from dressing_sim.optim.rules import RULES

        names = tuple(RULES) if self.compare_optimisers else (self.trial.optimiser,)
        names += tuple(n for n in self.extra_optimisers if n not in names)
        rates = _rule_rates(self.rule_rates, names)
        configs = [self.trial.config(n) for n in names]
        return [
            replace(c, learning_rate=rates.get(n, c.learning_rate))
            for n, c in zip(names, configs, strict=True)
        ]

    def run(self) -> int:
        from dressing_sim.dressing.experiment import check_resume, check_run, save_config
        from dressing_sim.io import ensure_dir

        if not self.users:  # `--users` with no values would run nothing
            raise ConfigError("users", "give at least one user: user1 ... user6 or random<SEED>")
        profiles = [_profile(u, None, field="users") for u in self.users]
        configs = self.configs()
        names = [c.optimiser for c in configs]
        target = _rerun_target(self.rerun)
        check_run(self.trials, self.jobs, recording=target.mode != "off")
        payload = {
            "users": list(self.users),
            "optimisers": list(names),
            "trial": configs[0].to_dict(),
            "learning_rates": {n: c.learning_rate for n, c in zip(names, configs, strict=True)},
            "trials": self.trials,
        }
        if self.resume:  # only reads OUT: refused before anything is written
            check_resume(self.out, profiles, configs, self.trials, payload=payload, rules=names)
        out = ensure_dir(self.out)
        save_config(out, payload, rules=names)
        sink = _rerun_sink(target, "experiment")
        title = "Physics Table I: update rules" if len(names) > 1 else "Table II"
        _run_and_summarise(profiles, configs, self.trials, out, self.jobs, self.resume, sink, title)
        return 0


@dataclass(frozen=True, kw_only=True)
class Perceive:
    """Vision for one user: depth image, part labels, joints, movement-space GMM, W0."""

    user: str | None = None
    """Built-in user (user1 ... user6) or random<SEED>; default user1."""
    user_file: Path | None = None
    """A user profile TOML file instead of --user."""
    seed: int = 0
    """Seed of the hand-movement samples."""
    jacket: str = "default"
    """Jacket resolution: default or coarse."""
    out: Path = Path("results/perceive")
    """Output folder."""

    def run(self) -> int:
        from dressing_sim.dressing.perceive_cli import write_perception

        profile = _profile(self.user, self.user_file)
        print(write_perception(profile, self.out, seed=self.seed, jacket=self.jacket), end="")
        return 0


@dataclass(frozen=True, kw_only=True)
class Calibrate:
    """Physics fidelity: peak windowed wrist force as the path is moved off the ground truth."""

    user: str = "user1"
    """Built-in user (user1 ... user6) or random<SEED>."""
    offsets: tuple[float, ...] = (0.0, 0.02, 0.04, 0.06, 0.08, 0.10)
    """Offsets of the path from the ground truth (m)."""
    directions: tuple[str, ...] = ("down", "up", "back", "out")
    """Offset directions (robot frame): down, up, back, out."""
    jacket: str = "coarse"
    """Jacket resolution: default or coarse. Coarse here, unlike dress and experiment: from
    user1's seed-0 start the default jacket's armhole ends off in every row (README, "The
    calibration curve")."""
    approach: float = 0.05
    """How far beyond the hand the armhole starts its approach (m); 0.02-0.3."""
    approach_rise: float = 0.0
    """How far below the start the approach comes in before rising straight up to it (m);
    0-0.2."""
    seed: int = 0
    """Trial seed: which reach poses perception samples, so which start the path runs from."""
    perception: str = "truth"
    """What picks the start and W0, which the jacket is squared to: truth (the simulator's
    landmarks) or vision (as in a trial). The path is always the ground truth."""
    out: Path = Path("results/calibration")
    """Output folder."""

    def run(self) -> int:
        import math

        from dressing_sim.dressing.calibrate_cli import write_calibration

        if not self.offsets:  # `--offsets` with no values would write empty results
            raise ConfigError("offsets", "give at least one offset in [0, 0.3] m")
        for o in self.offsets:
            if not (math.isfinite(o) and 0.0 <= o <= 0.3):
                raise ConfigError("offsets", f"must be finite offsets in [0, 0.3] m, got {o}")
        profile = _profile(self.user, None)
        print(
            write_calibration(
                profile,
                self.offsets,
                self.directions,
                self.out,
                jacket=self.jacket,
                approach=self.approach,
                approach_rise=self.approach_rise,
                seed=self.seed,
                perception=self.perception,
            ),
            end="",
        )
        return 0


@dataclass(frozen=True, kw_only=True)
class RegressCheck:
    """Rerun the golden baselines and compare energy curves, iterations and final errors."""

    baselines: Path = Path("experiments/baselines")
    """Folder of golden baseline files."""
    out: Path = Path("results/regress")
    """Where the comparison plot and JSON go."""
    jobs: int = 0
    """Worker processes (0: one per core)."""
    names: tuple[str, ...] = ()
    """Only these baselines (default: all)."""

    def run(self) -> int:
        from dressing_sim.regress import main_check

        return main_check(self.baselines, self.out, self.jobs, self.names or None)


@dataclass(frozen=True, kw_only=True)
class RegressUpdate:
    """Regenerate the golden baselines (and their tolerance bands) from this tree."""

    baselines: Path = Path("experiments/baselines")
    """Folder to write."""
    jobs: int = 0
    """Worker processes (0: one per core)."""
    names: tuple[str, ...] = ()
    """Only these baselines (default: all)."""
    allow_boundary: bool = False
    """Write a baseline even when its nudged runs end differently (another iteration count
    or termination), which any other machine would fail."""
    this_machine: bool = False
    """Write this kind of machine's own goldens (under machines/), leaving the folder's files
    as they are: for an unchanged tree that fails only on this kind of machine."""

    def run(self) -> int:
        from dressing_sim.regress import main_update

        return main_update(
            self.baselines, self.jobs, self.names or None, self.allow_boundary, self.this_machine
        )


@dataclass(frozen=True, kw_only=True)
class RegressAdd:
    """Add a golden baseline of your own; check and update include it from then on."""

    user: str
    """Built-in user (user1 ... user6)."""
    optimiser: str = "adam"
    """Update rule: a built-in name, or your own as MODULE:CLASS or FILE.py:CLASS, a path
    from the folder check runs in."""
    seed: int = 0
    """Seed of the trial."""
    perception: str = "truth"
    """truth (landmarks; fast, no resistance unless W0 is offset) or vision (the forest's W0)."""
    w0_offset: float = 0.0
    """Move W0's elbow and shoulder this far below the arm (m), so the curve meets resistance."""
    direction: str = "change"
    """Force vector of a resistance: change (the paper's) or signed (see dress --direction)."""
    baselines: Path = Path("experiments/baselines")
    """Folder to add the file to."""
    jobs: int = 0
    """Worker processes (0: one per core)."""
    allow_boundary: bool = False
    """Write it even when its nudged runs end differently (see regress update)."""

    def run(self) -> int:
        from dressing_sim.regress import Baseline, main_add

        baseline = Baseline(
            user=self.user,
            optimiser=self.optimiser,
            seed=self.seed,
            perception=self.perception,
            w0_offset=self.w0_offset,
            direction=self.direction,
        )
        return main_add(baseline, self.baselines, self.jobs, self.allow_boundary)


@dataclass(frozen=True)
class Regress:
    """Regression on golden energy curves."""

    action: tyro.conf.OmitSubcommandPrefixes[
        Union[  # noqa: UP007
            Annotated[RegressCheck, tyro.conf.subcommand("check")],
            Annotated[RegressUpdate, tyro.conf.subcommand("update")],
            Annotated[RegressAdd, tyro.conf.subcommand("add")],
        ]
    ]

    def run(self) -> int:
        return self.action.run()


Command = Union[  # noqa: UP007
    Annotated[Synthetic, tyro.conf.subcommand("synthetic")],
    Annotated[Dataset, tyro.conf.subcommand("dataset")],
    Annotated[Bench, tyro.conf.subcommand("bench")],
    Annotated[View, tyro.conf.subcommand("view")],
    Annotated[Snapshot, tyro.conf.subcommand("snapshot")],
    Annotated[User, tyro.conf.subcommand("user")],
    Annotated[Perceive, tyro.conf.subcommand("perceive")],
    Annotated[Dress, tyro.conf.subcommand("dress")],
    Annotated[Experiment, tyro.conf.subcommand("experiment")],
    Annotated[Calibrate, tyro.conf.subcommand("calibrate")],
    Annotated[Regress, tyro.conf.subcommand("regress")],
]


def main(argv: list[str] | None = None) -> int:
    """Entry point; user errors print one line and return exit code 2."""
    try:
        command = tyro.cli(Command, args=argv, prog="dressing-sim")
        return int(command.run())
    except DressingSimError as err:
        print(f"dressing-sim: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("dressing-sim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
