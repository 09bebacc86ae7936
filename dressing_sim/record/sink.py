"""Where a run's recording goes, and the logging interface the core talks to.

Nothing here imports rerun: with ``--rerun off`` (the default) the core only ever sees a
:class:`NullSink`, and the rerun SDK is imported by :func:`open_sink` only when a
recording is asked for. Entity paths and timelines are documented in ``docs/rerun.md``.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np

from dressing_sim.errors import ConfigError, DressingSimError

if TYPE_CHECKING:
    import mujoco

MODES = ("off", "spawn", "save", "connect")
VALID_FORMS = "valid: off, spawn, save FILE.rrd, connect URL"
URL_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")
PATH_KINDS = ("initial", "current", "truth", "executed")


class RecordingError(DressingSimError):
    """A recording could not be opened or delivered (no viewer binary, no viewer listening)."""


@dataclass(frozen=True)
class RerunTarget:
    """Where to send the recording: nowhere, a spawned viewer, an ``.rrd`` file or a URL."""

    mode: str = "off"
    location: str | None = None

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ConfigError("rerun", f"unknown mode {self.mode!r}; {VALID_FORMS}")
        needs_location = self.mode in ("save", "connect")
        if needs_location != (self.location is not None):
            raise ConfigError("rerun", f"{self.mode!r} takes {_arity(self.mode)}; {VALID_FORMS}")


def _arity(mode: str) -> str:
    return {"save": "a FILE.rrd", "connect": "a URL"}.get(mode, "no argument")


def parse_rerun_target(tokens: Sequence[str], *, create_folder: bool = True) -> RerunTarget:
    """Parse the CLI form ``--rerun off|spawn|save FILE.rrd|connect URL`` (tokens after the flag).

    A save path must end in ``.rrd`` and its folder is created (and checked writable) here,
    so a bad path fails before any simulation runs. With ``create_folder=False`` nothing is
    created: the folder, or the nearest existing folder above it, is only checked writable,
    so a command can check all its input before it writes anything (it creates the folder
    when it opens the recording).
    """
    tokens = tuple(tokens)
    if not tokens:
        raise ConfigError("rerun", f"missing mode; {VALID_FORMS}")
    mode, args = tokens[0], tokens[1:]
    if mode not in MODES:
        raise ConfigError("rerun", f"unknown mode {mode!r}; {VALID_FORMS}")
    expected = 1 if mode in ("save", "connect") else 0
    if len(args) != expected:
        got = "missing argument" if len(args) < expected else f"extra argument {args[expected]!r}"
        raise ConfigError("rerun", f"{got}: {mode!r} takes {_arity(mode)}; {VALID_FORMS}")
    if mode == "save":
        return RerunTarget("save", _check_save_path(args[0], create_folder))
    if mode == "connect":
        if not args[0].startswith(URL_SCHEMES):
            schemes = ", ".join(URL_SCHEMES)
            raise ConfigError(
                "rerun",
                f"URL {args[0]!r} must start with one of {schemes} "
                f"(e.g. rerun+http://127.0.0.1:9876/proxy); {VALID_FORMS}",
            )
        return RerunTarget("connect", args[0])
    return RerunTarget(mode)


def _check_save_path(location: str, create_folder: bool = True) -> str:
    path = Path(location)
    if path.suffix != ".rrd":
        raise ConfigError("rerun", f"save path {location!r} must end in .rrd; {VALID_FORMS}")
    folder = path.parent
    try:
        if create_folder:
            folder.mkdir(parents=True, exist_ok=True)
            probed = folder
        else:  # the folder mkdir would create things in: the nearest one that exists
            probed = next(p for p in (folder, *folder.parents) if p.exists())
            if not probed.is_dir():
                raise ConfigError(
                    "rerun",
                    f"cannot write to folder {str(folder)!r}: {str(probed)!r} is not a "
                    f"folder; {VALID_FORMS}",
                )
        # os.access can lie (root, network mounts): create a real file to be sure.
        with tempfile.NamedTemporaryFile(dir=probed, prefix=".rerun-write-test-"):
            pass
    except OSError as err:
        reason = err.strerror or str(err)
        raise ConfigError(
            "rerun", f"cannot write to folder {str(folder)!r}: {reason}; {VALID_FORMS}"
        ) from None
    if path.is_dir():
        raise ConfigError("rerun", f"save path {location!r} is a folder; {VALID_FORMS}")
    return os.fspath(path)


class Sink(Protocol):
    """What the core logs. Every argument is a plain numpy / python value.

    Timelines are sticky: :meth:`set_time` sets the given ones and leaves the others, and
    every later call is stamped with all timelines set so far. :meth:`set_context` picks
    the arm (``side``) and ``method`` segments of the per-run entity paths.
    """

    def set_time(
        self,
        *,
        trial: int | None = None,
        iteration: int | None = None,
        sim_time: float | None = None,
        pair: int | None = None,
    ) -> None: ...

    def set_context(self, *, side: str | None = None, method: str | None = None) -> None: ...

    def log_model(
        self, model: mujoco.MjModel, *, skip_prefixes: Sequence[str] = ("jacket/",)
    ) -> None: ...

    def log_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> None: ...

    def log_cloth(self, vertices: np.ndarray, triangles: np.ndarray) -> None: ...

    def log_path(self, kind: str, points: np.ndarray) -> None: ...

    def log_detection(self, point: np.ndarray, force: np.ndarray, magnitude: float) -> None: ...

    def log_force(self, raw: np.ndarray, windowed: float, threshold: float) -> None: ...

    def log_person_force(self, value: float, sustained: float | None = None) -> None: ...

    def log_energy(self, iteration: int, energy: float) -> None: ...

    def log_perception(
        self,
        *,
        depth: np.ndarray,
        labels: np.ndarray,
        n_labels: int,
        detected: dict[str, np.ndarray],
        truth: dict[str, np.ndarray],
        gmm_means: np.ndarray,
        gmm_covariances: np.ndarray,
        start: np.ndarray,
        label_names: Sequence[str] | None = None,
    ) -> None: ...

    def log_synthetic_optimal(self, *, method: str, pair: int, optimal: np.ndarray) -> None: ...

    def log_synthetic_iteration(
        self, *, method: str, pair: int, path: np.ndarray, energy: float | None
    ) -> None: ...

    def log_text(self, text: str, level: str = "INFO") -> None: ...

    def close(self) -> None: ...


class NullSink:
    """The default sink: accepts every call and does nothing, at the cost of a method call."""

    def set_time(
        self,
        *,
        trial: int | None = None,
        iteration: int | None = None,
        sim_time: float | None = None,
        pair: int | None = None,
    ) -> None:
        pass

    def set_context(self, *, side: str | None = None, method: str | None = None) -> None:
        pass

    def log_model(
        self, model: mujoco.MjModel, *, skip_prefixes: Sequence[str] = ("jacket/",)
    ) -> None:
        pass

    def log_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        pass

    def log_cloth(self, vertices: np.ndarray, triangles: np.ndarray) -> None:
        pass

    def log_path(self, kind: str, points: np.ndarray) -> None:
        pass

    def log_detection(self, point: np.ndarray, force: np.ndarray, magnitude: float) -> None:
        pass

    def log_force(self, raw: np.ndarray, windowed: float, threshold: float) -> None:
        pass

    def log_person_force(self, value: float, sustained: float | None = None) -> None:
        pass

    def log_energy(self, iteration: int, energy: float) -> None:
        pass

    def log_perception(
        self,
        *,
        depth: np.ndarray,
        labels: np.ndarray,
        n_labels: int,
        detected: dict[str, np.ndarray],
        truth: dict[str, np.ndarray],
        gmm_means: np.ndarray,
        gmm_covariances: np.ndarray,
        start: np.ndarray,
        label_names: Sequence[str] | None = None,
    ) -> None:
        pass

    def log_synthetic_optimal(self, *, method: str, pair: int, optimal: np.ndarray) -> None:
        pass

    def log_synthetic_iteration(
        self, *, method: str, pair: int, path: np.ndarray, energy: float | None
    ) -> None:
        pass

    def log_text(self, text: str, level: str = "INFO") -> None:
        pass

    def close(self) -> None:
        pass


def open_sink(
    target: RerunTarget, *, app_id: str = "dressing_sim", recording_name: str | None = None
) -> Sink:
    """A :class:`NullSink` for ``off``; otherwise a rerun sink (rerun is imported only here).

    Raises :class:`RecordingError` when the viewer binary is missing (``spawn``) or nothing
    listens at the URL (``connect``).
    """
    if target.mode == "off":
        return NullSink()
    from dressing_sim.record.rerun_sink import RerunSink

    return RerunSink(target, app_id=app_id, recording_name=recording_name)


def log_synthetic_run(
    sink: Sink,
    *,
    pair: int,
    method: str,
    paths: Sequence[np.ndarray],
    optimal: np.ndarray,
    energies: Sequence[float],
) -> None:
    """Log one synthetic optimisation under ``synthetic/<method>/pair_<pair>``.

    ``paths[i]`` goes on iteration ``i``. Energies are aligned to the last paths, so both
    :class:`OptimisationResult` conventions work: ``paths`` = W^0..W^T with T energies
    (energy ``j`` on iteration ``j + 1``), or one energy per path.
    """
    offset = len(paths) - len(energies)
    if offset not in (0, 1):
        raise ValueError(
            f"log_synthetic_run: {len(paths)} paths and {len(energies)} energies; "
            "expected as many energies as paths, or one fewer"
        )
    sink.set_time(pair=pair)
    sink.log_synthetic_optimal(method=method, pair=pair, optimal=np.asarray(optimal))
    for i, path in enumerate(paths):
        sink.set_time(iteration=i)
        energy = float(energies[i - offset]) if i >= offset else None
        sink.log_synthetic_iteration(
            method=method, pair=pair, path=np.asarray(path, dtype=float), energy=energy
        )
