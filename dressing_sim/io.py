"""Result files that are never half-written."""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from dressing_sim.errors import ConfigError


def ensure_dir(path: Path, field: str = "out") -> Path:
    """Create ``path`` (and parents) or raise a ConfigError naming ``field``."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=path, prefix=".write-test-", delete=True)
        probe.close()
    except OSError as err:
        raise ConfigError(field, f"cannot write to {str(path)!r}: {err.strerror or err}") from None
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(path: Path, text: str) -> None:
    """Write to a temporary file beside ``path``, then rename it into place."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent or Path("."), prefix=f".{path.name}.")
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp creates 0600; results are for sharing
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save_figure(fig: Any, path: str | os.PathLike[str], *, dpi: int) -> None:
    """Save a matplotlib figure as PNG beside ``path``, rename it into place, close it."""
    import matplotlib.pyplot as plt

    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent or Path("."), prefix=f".{path.name}.", suffix=".png")
    os.close(fd)
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600; plots are for sharing
        fig.savefig(tmp, format="png", dpi=dpi)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    finally:
        plt.close(fig)


def _plain(value: object) -> Any:
    """NumPy scalars (accepted by the config checks) as the Python numbers they hold."""
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"Object of type {type(value).__name__} is not JSON serializable")


def write_json_atomic(path: Path, payload: Any, *, indent: int | None = 2) -> None:
    write_text_atomic(path, json.dumps(payload, indent=indent, default=_plain) + "\n")


def finite_or_null(payload: Any) -> Any:
    """``payload`` with every NaN or infinite float as None: strict JSON (jq, browsers) has no
    NaN, which ``json.dumps`` writes by default."""
    if isinstance(payload, float):
        return payload if math.isfinite(payload) else None
    if isinstance(payload, dict):
        return {k: finite_or_null(v) for k, v in payload.items()}
    if isinstance(payload, list | tuple):
        return [finite_or_null(v) for v in payload]
    return payload


def json_plain(payload: Any) -> Any:
    """``payload`` as it reads back from JSON: tuples as lists, numpy values as Python ones."""
    return json.loads(json.dumps(payload, default=_plain))


def json_diff(was: Any, now: Any, prefix: str = "") -> dict[str, tuple[Any, Any]]:
    """Where two JSON trees differ, by dotted key: ``{key: (was, now)}``. ``was`` is as read
    from a file; ``now`` is compared as it would be written (:func:`json_plain`)."""
    if isinstance(was, dict) and isinstance(now, dict):
        out: dict[str, tuple[Any, Any]] = {}
        for key in sorted(set(was) | set(now)):
            out |= json_diff(was.get(key), now.get(key), f"{prefix}{key}.")
        return out
    now = json_plain(now)
    return {} if was == now else {prefix.rstrip("."): (was, now)}


def append_jsonl(path: Path, record: Any) -> None:
    """Append one JSON line and flush it to disk, so an interrupted run keeps it.

    A file whose last line has no newline was cut by a kill mid-write: readers skip that
    line, so it is cut off before the append (appending after it would glue the two into
    one invalid line in the middle of the file). A last line that is complete JSON and only
    lacks its newline is kept and ended.
    """
    line = (json.dumps(record, default=_plain) + "\n").encode()
    with open(path, "ab+") as fh:
        size = fh.seek(0, os.SEEK_END)
        if size:
            fh.seek(size - 1)
            if fh.read(1) != b"\n":
                fh.seek(0)
                data = fh.read()
                start = data.rfind(b"\n") + 1
                try:
                    json.loads(data[start:])
                    line = b"\n" + line
                except ValueError:
                    fh.truncate(start)
        fh.write(line)
        fh.flush()
        os.fsync(fh.fileno())
