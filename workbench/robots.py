"""The two Pandas in the browser: viser's URDF display over example-robot-data's ``panda.urdf``.

One yourdfpy model (with the meshes drawn) is shared by both displays; only the main loop
touches it, so its configuration is never updated from two threads.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import viser
import viser.transforms as vtf
from viser.extras import ViserUrdf

from core import panda_asset
from core.errors import ParameterError
from workbench.board import arm_base_poses

MeshDetail = Literal["visual", "collision"]
MESH_DETAILS: tuple[str, ...] = ("visual", "collision")
ARM_COLOUR = (235, 235, 235)
URDF_DOF = 8  # yourdfpy drives 7 arm joints + finger 1 (finger 2 mimics it)
#: Joint change below which a new pose is not sent, in [rad] / [m] (0.1 mm at the TCP):
#: posing one arm costs the loop ~5 ms, and during clip fixing the arms barely move.
SHOW_TOLERANCE = 1e-4
TCP_LINK = "panda_hand_tcp"
#: Opacity of the coarse arm meshes in the "arms faded" camera preset.
FADED_OPACITY = 0.2


class ArmsDisplay:
    """Both arms as URDF meshes under ``/arms/<name>``, posed from (9,) joint vectors.

    Args:
        server: The viser server.
        detail: ``visual`` shows the URDF's visual meshes (135k triangles an arm), ``collision``
            its coarse collision meshes (2.4k), which software-rendered browsers can afford.
    """

    def __init__(self, server: viser.ViserServer, detail: MeshDetail = "visual") -> None:
        if detail not in MESH_DETAILS:
            raise ParameterError(f"mesh detail must be one of {MESH_DETAILS}, got {detail!r}")
        collision = detail == "collision"
        self._collision = collision
        # Only the graph that is drawn: yourdfpy re-poses every scene graph it has per update.
        self._urdf = panda_asset.load_yourdfpy(
            build_scene_graph=not collision,
            load_meshes=not collision,
            build_collision_scene_graph=collision,
            load_collision_meshes=collision,
        )
        self._T_board_base = arm_base_poses()
        self._displays: dict[str, ViserUrdf] = {}
        self._shown: dict[str, np.ndarray] = {}
        self._tcp_board = {name: T[:3, 3] for name, T in self._T_board_base.items()}
        self._faded = False
        for name, T in self._T_board_base.items():
            server.scene.add_frame(
                f"/arms/{name}",
                show_axes=False,
                position=T[:3, 3],
                wxyz=vtf.SO3.from_matrix(T[:3, :3]).wxyz,
            )
            self._displays[name] = ViserUrdf(
                server,
                self._urdf,
                root_node_name=f"/arms/{name}",
                load_meshes=not collision,
                load_collision_meshes=collision,
                collision_mesh_color_override=ARM_COLOUR,
            )

    def show(self, arm: str, q: np.ndarray) -> None:
        """Pose ``arm`` at joint positions ``q`` (7 arm joints in [rad], 2 fingers in [m]).

        A pose within :data:`SHOW_TOLERANCE` of the one on display is not sent again.
        """
        cfg = np.asarray(q, dtype=float)[:URDF_DOF]
        shown = self._shown.get(arm)
        if shown is not None and np.abs(cfg - shown).max() < SHOW_TOLERANCE:
            return
        self._displays[arm].update_cfg(cfg)
        self._shown[arm] = cfg
        T_base_tcp = self._urdf.get_transform(
            TCP_LINK, "panda_link0", collision_geometry=self._collision
        )
        self._tcp_board[arm] = (self._T_board_base[arm] @ T_base_tcp)[:3, 3]

    def tcp_position(self, arm: str) -> np.ndarray:
        """Board-frame position [m] of ``arm``'s TCP as last shown (its base before any pose)."""
        return self._tcp_board[arm].copy()

    def set_faded(self, faded: bool) -> None:
        """Draw the arms see-through (coarse meshes) or hide them (full meshes), or restore.

        Only the coarse meshes are simple meshes with an opacity; viser draws the full visual
        meshes as glTF, which has none, so those are hidden instead.
        """
        if faded == self._faded:
            return
        self._faded = faded
        for display in self._displays.values():
            for mesh in display._meshes:  # noqa: SLF001 (ViserUrdf exposes no per-mesh API)
                if hasattr(mesh, "opacity"):
                    mesh.opacity = FADED_OPACITY if faded else None  # None: opaque
                else:
                    mesh.visible = not faded
