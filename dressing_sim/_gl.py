"""Choose a headless OpenGL backend before MuJoCo rendering or dm_control load.

With no display, dm_control would try GLFW and warn; EGL renders on a CPU with Mesa.
An explicit ``MUJOCO_GL`` always wins.
"""

from __future__ import annotations

import ctypes.util
import os

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl" if ctypes.util.find_library("EGL") else "disable"
