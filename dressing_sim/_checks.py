"""Checks of numeric configuration fields, with one message shape for all of them.

Every check raises :class:`~dressing_sim.errors.ConfigError` naming the field, the valid range
with its unit, and the value given: ``must be a finite number in [0, 0.2] m; got 0.5``.
Bools are rejected where a number is expected (``True`` is an ``int`` in Python and in TOML
files), and NumPy scalars are accepted like Python numbers.
"""

from __future__ import annotations

import math
import numbers

from dressing_sim.errors import ConfigError


def is_real(value: object) -> bool:
    """A real number that is not a bool (NumPy floats and ints count)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _num(x: float) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"  # integer bounds in full


def _bounds(lo: float, hi: float, lo_open: bool, hi_open: bool, unit: str) -> str:
    if math.isinf(lo) and math.isinf(hi):
        text = ""
    elif math.isinf(hi):
        text = f" {'>' if lo_open else '>='} {_num(lo)}"
    elif math.isinf(lo):
        text = f" {'<' if hi_open else '<='} {_num(hi)}"
    else:
        text = f" in {'(' if lo_open else '['}{_num(lo)}, {_num(hi)}{')' if hi_open else ']'}"
    if not unit:
        return text
    return f"{text} {unit}" if text else f" ({unit})"


def real(
    field: str,
    value: object,
    lo: float = -math.inf,
    hi: float = math.inf,
    unit: str = "",
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> float:
    """``value`` as a float if it is a finite number within the bounds, else ConfigError."""
    # isinstance rather than is_real(), so that the type checker narrows value.
    number = math.nan
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        try:
            number = float(value)
        except OverflowError:  # an integer beyond float range (TOML integers have no bound)
            pass
    ok = math.isfinite(number)
    ok = ok and (number > lo if lo_open else number >= lo)
    ok = ok and (number < hi if hi_open else number <= hi)
    if not ok:
        bounds = _bounds(lo, hi, lo_open, hi_open, unit)
        raise ConfigError(field, f"must be a finite number{bounds}; got {value!r}")
    return number


def integer(
    field: str, value: object, lo: int, hi: int | None = None, unit: str = "", note: str = ""
) -> int:
    """``value`` as an int if it is an integer in ``[lo, hi]`` (no upper bound: ``hi=None``).

    ``note`` follows the range in the message, e.g. ``"(0: one per core)"``.
    """
    top = math.inf if hi is None else hi
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Integral)
        or not lo <= int(value) <= top
    ):
        bounds = _bounds(lo, top, False, False, unit)
        extra = f" {note}" if note else ""
        raise ConfigError(field, f"must be an integer{bounds}{extra}; got {value!r}")
    return int(value)


def boolean(field: str, value: object) -> bool:
    """``value`` if it is a bool, else ConfigError (``0``, ``1`` and ``"no"`` are not bools)."""
    if not isinstance(value, bool):
        raise ConfigError(field, f"must be true or false; got {value!r}")
    return value
