"""One error hierarchy for the whole project.

Every error a user can cause derives from :class:`DressingSimError`; the CLI turns
them into a one-line message and exit code 2.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any


def _rebuild(cls: type[DressingSimError], args: tuple[Any, ...], state: dict[str, Any]) -> Any:
    err = cls.__new__(cls)
    err.args = args
    err.__dict__.update(state)
    return err


class DressingSimError(Exception):
    """Root of every error raised on purpose by dressing_sim."""

    def __reduce__(self) -> tuple[Any, ...]:
        # Pickle without calling __init__: subclasses take other arguments than their
        # message, and an error raised in a worker process must reach the parent intact.
        return (_rebuild, (type(self), self.args, self.__dict__))


class ConfigError(DressingSimError):
    """A configuration or input field has an invalid value.

    The message always names the field and says what is valid.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")


class InvalidName(ConfigError):
    """A name (method, user, frame, ...) is not one of the known names."""

    def __init__(self, field: str, name: str, valid: Iterable[str]) -> None:
        self.name = name
        self.valid = tuple(valid)
        listing = ", ".join(self.valid) if self.valid else "(none)"
        super().__init__(field, f"unknown value {name!r}; valid values are: {listing}")


class DatasetError(DressingSimError):
    """A dataset file is missing, unreadable or malformed."""


class BaselineOnBoundary(DressingSimError):
    """A regression baseline whose nudged runs end differently (another iteration count or
    termination): it sits on a decision boundary, so any other machine would fail it.

    ``names`` lists the baselines that were not written.
    """

    def __init__(self, names: Iterable[str], message: str) -> None:
        self.names = tuple(names)
        super().__init__(message)


class ModelError(DressingSimError):
    """A MuJoCo model could not be built or does not have the expected structure."""


class RenderingUnavailable(DressingSimError):
    """No display or no OpenGL backend for the viewer or offscreen rendering."""


class ProbeAborted(DressingSimError):
    """A force probe stopped the motion for good (safety abort, instability, unreachable).

    ``reason`` becomes the optimisation's termination reason.
    """

    def __init__(self, reason: str, message: str) -> None:
        self.reason = reason
        super().__init__(f"{reason}: {message}")


class SimulationUnstable(ProbeAborted):
    """The physics diverged (NaN, Inf, huge values, buffers full)."""

    def __init__(self, message: str) -> None:
        super().__init__("unstable", message)
