"""What produced a result: package versions and the command line."""

from __future__ import annotations

import platform
import sys
from importlib import metadata
from typing import Any

PACKAGES = ("dressing_sim", "numpy", "mujoco", "dm-control", "mink", "scikit-learn", "rerun-sdk")


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def provenance() -> dict[str, Any]:
    return {"versions": versions(), "command": " ".join(["dressing-sim", *sys.argv[1:]])}
