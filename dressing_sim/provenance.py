"""What produced a result: package versions, the machine and the command line; peak memory."""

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


#: Instruction-set extensions that change which floating-point code paths run (FMA, AVX
#: widths) in MuJoCo, glibc's libm and OpenBLAS.
SIMD_FLAGS = ("sse4_2", "avx", "avx2", "fma", "avx512f")


def machine() -> dict[str, Any]:
    """The processor and the code paths it selects: results of a contact-rich simulation can
    differ between machines by more than between runs on one machine."""
    cpu, flags = platform.processor() or platform.machine(), set[str]()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                key, _, value = line.partition(":")
                if key.strip() == "model name":
                    cpu = value.strip()
                elif key.strip() == "flags":
                    flags = set(value.split())
                    break
    except OSError:
        pass
    out: dict[str, Any] = {"cpu": cpu, "simd": [f for f in SIMD_FLAGS if f in flags]}
    try:
        from threadpoolctl import threadpool_info

        # BLAS only: an OpenMP runtime is listed once a library that uses it (scikit-learn) has
        # loaded, which says when this was called, not what the machine is.
        out["blas"] = sorted(
            {
                f"{i['internal_api']} {i.get('architecture', '?')}"
                for i in threadpool_info()
                if i.get("user_api") == "blas"
            }
        )
    except ImportError:
        pass
    return out


def provenance() -> dict[str, Any]:
    return {
        "versions": versions(),
        "machine": machine(),
        "command": " ".join(["dressing-sim", *sys.argv[1:]]),
    }


def peak_rss_mb() -> float | None:
    """The process's peak resident memory so far (MB), or None where the OS does not say."""
    try:
        import resource
    except ImportError:  # Windows
        return None
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 1e6 if sys.platform == "darwin" else peak * 1024 / 1e6  # bytes; else KiB
