"""Shared validation helpers for user profiles: numbers, degree conversion, dotted field names."""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager

from dressing_sim._checks import real
from dressing_sim.errors import ConfigError, InvalidName


def number(field: str, value: object, unit: str = "") -> float:
    """``value`` as a finite float, or ConfigError naming ``field``."""
    return real(field, value, unit=unit)


def numbers_list(field: str, value: object, unit: str = "") -> tuple[float, ...]:
    """A list/tuple of finite numbers as a tuple of floats."""
    if not isinstance(value, list | tuple):
        raise ConfigError(field, f"must be a list of numbers ({unit or 'no unit'}); got {value!r}")
    return tuple(number(f"{field}[{i}]", v, unit) for i, v in enumerate(value))


def pair(field: str, value: object, unit: str = "") -> tuple[float, float]:
    """A [lo, hi] pair of finite numbers with lo <= hi."""
    values = numbers_list(field, value, unit)
    if len(values) != 2 or values[0] > values[1]:
        raise ConfigError(field, f"must be a [lo, hi] pair with lo <= hi ({unit}); got {value!r}")
    return values[0], values[1]


def deg(rad: float) -> float:
    """Radians -> degrees, choosing the shortest decimal that converts back to exactly ``rad``.

    Profiles keep radians in Python and degrees in files; this makes load(save(p)) == p exact
    for every angle that came from a degree value (files, random users, HumanBody defaults).
    """
    approx = math.degrees(rad)
    for digits in range(13):
        candidate = round(approx, digits)
        if math.radians(candidate) == rad:
            return candidate + 0.0  # no "-0.0" in files
    lo = hi = approx
    for _ in range(4):
        lo, hi = math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf)
        for candidate in (lo, hi):
            if math.radians(candidate) == rad:
                return candidate
    return approx


def fmt_deg(rad: float) -> str:
    """An angle for messages: degrees first (the file's unit), radians in brackets."""
    return f"{math.degrees(rad):.4g} deg ({rad:.4f} rad)"


def _suffixed(err: ConfigError, field: str, suffix: str) -> ConfigError:
    """A copy of ``err`` (same class) for ``field`` with ``suffix`` appended to the message."""
    message = str(err)[len(err.field) + 2 :]
    new: ConfigError
    if isinstance(err, InvalidName):
        new = InvalidName(field, err.name, err.valid)
    else:
        new = ConfigError(field, message)
    if suffix:
        new.args = (f"{new}{suffix}",)
    return new


@contextmanager
def prefixed(prefix: str) -> Iterator[None]:
    """Re-raise ConfigErrors from inside with ``prefix.`` in front of their field."""
    try:
        yield
    except ConfigError as err:
        raise _suffixed(err, f"{prefix}.{err.field}", "") from None


def with_source(err: ConfigError, source: str) -> ConfigError:
    """The same error with ``(in <source>)`` appended, for errors from a file."""
    return _suffixed(err, err.field, f" (in {source})")
