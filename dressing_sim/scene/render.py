"""Seeing the scene: a headless snapshot and the interactive viewer."""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np

from dressing_sim.errors import ConfigError, RenderingUnavailable
from dressing_sim.scene.compose import DressingScene

EGL_HINT = (
    "offscreen rendering needs EGL with Mesa: on Debian/Ubuntu `apt-get install libegl1 "
    "libgl1-mesa-dri` (or run `make render-deps`), or set MUJOCO_GL=osmesa with libosmesa6"
)


def _overview_camera(scene: DressingScene) -> mujoco.MjvCamera:
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [0.5 * scene.body.x, scene.body.y, 0.95]
    cam.distance = 2.9
    cam.azimuth = 215.0
    cam.elevation = -18.0
    return cam


def render_image(
    scene: DressingScene, *, width: int = 960, height: int = 720, camera: str | None = None
) -> np.ndarray:
    """An RGB image of the scene (from the overview camera unless ``camera`` is named)."""
    if os.environ.get("MUJOCO_GL") == "disable":
        raise RenderingUnavailable(f"no OpenGL backend found; {EGL_HINT}")
    try:
        renderer = mujoco.Renderer(scene.model, height, width)
    except Exception as err:  # the GL stack reports failures as assorted exception types
        raise RenderingUnavailable(
            f"could not create an OpenGL context ({err}); {EGL_HINT}"
        ) from None
    try:
        renderer.update_scene(scene.data, camera=camera or _overview_camera(scene))
        return renderer.render().copy()
    finally:
        renderer.close()


def snapshot(scene: DressingScene, out: Path, *, width: int = 960, height: int = 720) -> Path:
    """Render the scene to a PNG file."""
    import matplotlib.pyplot as plt

    out = Path(out)
    if not out.parent.exists():
        raise ConfigError("out", f"folder {str(out.parent)!r} does not exist")
    image = render_image(scene, width=width, height=height)
    plt.imsave(out, image)
    return out


def view(scene: DressingScene) -> None:
    """Open MuJoCo's interactive viewer on the scene (blocks until the window closes)."""
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise RenderingUnavailable(
            "the interactive viewer needs a display (DISPLAY is not set); "
            "use `dressing-sim snapshot --out scene.png` for a headless image"
        )
    import mujoco.viewer

    mujoco.viewer.launch(scene.model, scene.data)
