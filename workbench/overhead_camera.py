"""The cell's overhead camera as the Execution panel shows it: rendered, then downscaled.

MuJoCo renders offscreen through EGL (``import core`` sets ``MUJOCO_GL=egl`` before mujoco
loads). An EGL context belongs to the thread that made it, so a camera is made, used and closed
in the run's own thread, which also owns the MjData it renders.
"""

from __future__ import annotations

import core  # noqa: F401 (sets MUJOCO_GL=egl before mujoco is imported)

# isort: split
import cv2
import mujoco
import numpy as np

from core.sim.scene import CAMERA, CAMERA_SIZE_PX

#: Size of the image sent to the browser, (width, height) in [px]: half the camera's.
SHOWN_SIZE_PX: tuple[int, int] = (CAMERA_SIZE_PX[0] // 2, CAMERA_SIZE_PX[1] // 2)


class OverheadCamera:
    """Renders camera ``overhead`` of a cell model at 640 x 480, shown at 320 x 240.

    Args:
        model: The compiled cell model (it has the camera and a large enough offscreen buffer).
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        width, height = CAMERA_SIZE_PX
        self._renderer = mujoco.Renderer(model, height=height, width=width)

    def capture(self, data: mujoco.MjData) -> np.ndarray:
        """The current view, downscaled (area averaging).  # (240, 320, 3) uint8."""
        self._renderer.update_scene(data, camera=CAMERA)
        image = self._renderer.render()
        return cv2.resize(image, SHOWN_SIZE_PX, interpolation=cv2.INTER_AREA)

    def close(self) -> None:
        """Free the renderer's GL context (call from the thread that made the camera)."""
        self._renderer.close()
