"""The cell's overhead camera as the Execution panel shows it: rendered, then downscaled.

:class:`CameraFeed` is what a run's producer holds: it renders only when the source asks
(the panel's camera is on, and the last image is old enough).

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
from workbench.run_source import RunControl

#: Size of the image sent to the browser, (width, height) in [px]: half the camera's.
SHOWN_SIZE_PX: tuple[int, int] = (CAMERA_SIZE_PX[0] // 2, CAMERA_SIZE_PX[1] // 2)


class CameraFeed:
    """Serves a run's source camera images when it asks: made on first use, in the run's thread.

    Args:
        model: The run's cell model.
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self._model = model
        self._camera: OverheadCamera | None = None

    def serve(self, control: RunControl, data: mujoco.MjData) -> None:
        """Render and publish an image of ``data`` if ``control`` wants one now."""
        if not control.camera_due():
            return
        if self._camera is None:
            self._camera = OverheadCamera(self._model)
        control.publish_image(self._camera.capture(data))

    def close(self) -> None:
        """Free the camera, if one was made."""
        if self._camera is not None:
            self._camera.close()
            self._camera = None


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
