"""Camera presets of every tab: top-down board view, follow the leader, arms faded.

``board`` (the default, and the view for planning) looks almost straight down at the board's
centre, x to the right and y up the screen, as the shape is drawn. ``follow`` keeps the leader's
hand in view from behind and above while a run is shown, updated with each frame. ``faded``
takes the board view and draws the arms see-through, so the clip under them shows. A preset is
applied when it is chosen and when a tab connects; between those the user may orbit freely
(except under ``follow``, which moves the camera with the run).
"""

from __future__ import annotations

import numpy as np
import viser

from workbench.robots import ArmsDisplay
from workbench.state import Change

#: Height of the board view's camera above the board [m], and its small tilt toward -y [m]
#: (a camera exactly along the up axis has no defined orbit).
BOARD_VIEW_HEIGHT_M = 1.35
BOARD_VIEW_TILT_M = 0.05
#: Vertical field of view of every tab's camera [rad]: narrow, so the board view can stand high
#: above the arms (a camera at arm height looks through them) and still fill the page.
FOV_RAD = np.radians(35.0)
#: Where the follow camera sits relative to the leader's TCP, in the board frame [m].
FOLLOW_OFFSET_M = np.array([0.0, -0.6, 0.6])


class CameraPresets:
    """Applies the chosen preset to every tab's camera (only the loop calls :meth:`sync`)."""

    def __init__(self, server: viser.ViserServer, centre: np.ndarray) -> None:
        self._server = server
        self._centre = np.asarray(centre, dtype=float)
        position, look_at = self.board_view()
        server.initial_camera.up = (0.0, 0.0, 1.0)
        server.initial_camera.fov = float(FOV_RAD)
        server.initial_camera.look_at = tuple(look_at)
        server.initial_camera.position = tuple(position)

    def board_view(self) -> tuple[np.ndarray, np.ndarray]:
        """(camera position, look-at point) of the top-down board view, board frame [m]."""
        look_at = self._centre.copy()
        position = look_at + [0.0, -BOARD_VIEW_TILT_M, BOARD_VIEW_HEIGHT_M]
        return position, look_at

    def sync(self, preset: str, changed: Change, arms: ArmsDisplay | None, has_frame: bool) -> None:
        """Apply ``preset`` when it changed, and each frame while following the leader.

        New tabs start from the board view (the server's initial camera).
        """
        if arms is not None:
            arms.set_faded(preset == "faded")
        following = preset == "follow" and arms is not None and has_frame
        if following and changed & (Change.FRAME | Change.CAMERA):
            tcp = arms.tcp_position("leader")
            self._point(tcp + FOLLOW_OFFSET_M, tcp)
        elif changed & Change.CAMERA:
            self._point(*self.board_view())

    def _point(self, position: np.ndarray, look_at: np.ndarray) -> None:
        for client in self._server.get_clients().values():
            camera = client.camera
            if camera.update_timestamp == 0.0:
                continue  # the tab has not reported its camera yet: it shows the initial one
            camera.position = tuple(float(v) for v in position)
            camera.look_at = tuple(float(v) for v in look_at)
