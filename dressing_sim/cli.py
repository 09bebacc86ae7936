"""The ``dressing-sim`` command line."""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Union

import tyro

from dressing_sim.errors import ConfigError, DressingSimError
from dressing_sim.synthetic.benchmark import SyntheticConfig

if TYPE_CHECKING:  # the scene pulls in MuJoCo and dm_control: import it only when used
    from dressing_sim.scene.compose import DressingScene


@dataclass(frozen=True, kw_only=True)
class Synthetic:
    """Run the synthetic benchmark (paper Section V-A, Table I)."""

    config: tyro.conf.OmitArgPrefixes[SyntheticConfig] = field(default_factory=SyntheticConfig)
    out: Path = Path("results/synthetic")
    """Output folder (created if missing)."""
    figures: bool = True
    """Write the Fig. 2-like iteration plot and the distributions plot."""

    def run(self) -> int:
        from dressing_sim.synthetic.runner import run_synthetic

        result = run_synthetic(self.config, self.out, figures=self.figures)
        print(result["table"], end="")
        print(f"wrote {self.out}/results.json, table1.md, config.json and figures")
        return 0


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

        if self.repeats < 1:
            raise ConfigError("repeats", f"must be >= 1, got {self.repeats}")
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
        from dressing_sim.scene.bench import bench_scene

        if self.repeats < 1:
            raise ConfigError("repeats", f"must be >= 1, got {self.repeats}")
        if not 0 < self.seconds <= 60:
            raise ConfigError("seconds", f"must be in (0, 60] s, got {self.seconds}")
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


@dataclass(frozen=True)
class Bench:
    """Benchmarks that print figures."""

    target: tyro.conf.OmitSubcommandPrefixes[
        Union[  # noqa: UP007
            Annotated[BenchSynthetic, tyro.conf.subcommand("synthetic")],
            Annotated[BenchScene, tyro.conf.subcommand("scene")],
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

        if not 0 <= self.settle <= 30:
            raise ConfigError("settle", f"must be in [0, 30] s, got {self.settle}")
        scene = self.scene.build()
        scene.run_for(self.settle)  # let the jacket drape
        snapshot(scene, self.out, width=self.width, height=self.height)
        print(f"wrote {self.out}")
        return 0


Command = Union[  # noqa: UP007
    Annotated[Synthetic, tyro.conf.subcommand("synthetic")],
    Annotated[Dataset, tyro.conf.subcommand("dataset")],
    Annotated[Bench, tyro.conf.subcommand("bench")],
    Annotated[View, tyro.conf.subcommand("view")],
    Annotated[Snapshot, tyro.conf.subcommand("snapshot")],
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
