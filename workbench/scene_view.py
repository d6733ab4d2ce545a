"""The 3-D scene: board, drawn shape, fixtures as clip meshes, the arms and the cable.

Only the main loop calls these methods, inside ``server.atomic()``, so every tab receives a
tick's edits together. Nodes are created once and then updated in place where viser allows it.
"""

from __future__ import annotations

import numpy as np
import viser

from core.planning.layout import Layout
from core.sim.clip import ClipParams, entry_for_hold
from workbench import shape_edit
from workbench.board import BOARD, board_centre
from workbench.clip_mesh import clip_mesh, yaw_wxyz
from workbench.export import REASON_COLOURS
from workbench.recording import Frame

SHAPE_Z_M = 0.001  # draw the shape just above the board so it never z-fights with it
ARROW_M = 0.03
LABEL_BEYOND_TIP_M = 0.012
COLOUR_POINTS = (30, 30, 30)
COLOUR_SELECTED = (255, 140, 0)
COLOUR_PREVIEW = (60, 60, 200)
COLOUR_CABLE = (20, 20, 20)
COLOUR_SEATED = (40, 170, 60)
COLOUR_EMPTY = (200, 200, 200)
POINT_SIZE_M = 0.008
MANY_POINTS = 30


def _rgb(hex_colour: str) -> tuple[int, int, int]:
    return tuple(int(hex_colour[i : i + 2], 16) for i in (1, 3, 5))  # type: ignore[return-value]


class SceneView:
    """Scene nodes of the workbench, owned by the main loop."""

    def __init__(self, server: viser.ViserServer) -> None:
        self._server = server
        scene = server.scene
        scene.set_up_direction("+z")
        # No image-based lighting: prefiltering the environment map stalls software-rendered
        # WebGL (headless or GPU-less browsers) for seconds; the default lights suffice.
        scene.configure_environment_map(hdri=None)
        # Shadow maps cost software WebGL a second pass over every mesh, each frame.
        scene.configure_default_lights(enabled=True, cast_shadow=False)
        length, width, thickness = BOARD.length, BOARD.width, BOARD.thickness
        centre = board_centre()
        scene.add_box(
            "/board",
            dimensions=(length, width, thickness),
            position=(centre[0], centre[1], -thickness / 2),
            color=(225, 210, 180),
        )
        scene.add_grid(
            "/board/grid",
            width=length,
            height=width,
            cell_size=0.05,
            section_size=0.1,
            position=(0.0, 0.0, thickness / 2 + 1e-4),
        )
        scene.add_frame("/board_frame", axes_length=0.05, axes_radius=0.002)
        self._points: viser.PointCloudHandle | None = None
        self._preview: viser.LineSegmentsHandle | None = None
        self._selected: viser.IcosphereHandle | None = None
        self._fixture_nodes: list[viser.SceneNodeHandle] = []
        self._clips: viser.BatchedMeshHandle | None = None
        self._cable: viser.LineSegmentsHandle | None = None
        self._layout: Layout | None = None

    # --- shape -----------------------------------------------------------------------------

    def show_shape(self, points: np.ndarray, selected: int | None) -> None:
        """Control points, the selected one highlighted, and the spline preview through them."""
        scene = self._server.scene
        for handle in (self._points, self._preview, self._selected):
            if handle is not None:
                handle.remove()
        self._points = self._preview = self._selected = None
        if len(points):
            xyz = np.column_stack([points, np.full(len(points), 2 * SHAPE_Z_M)])
            # Many points (a loaded shape) are drawn small, so the spline between them shows.
            size = POINT_SIZE_M if len(points) <= MANY_POINTS else POINT_SIZE_M / 3
            self._points = scene.add_point_cloud(
                "/shape/points", xyz, colors=COLOUR_POINTS, point_size=size, point_shape="circle"
            )
        preview = shape_edit.spline_through(points)
        if len(preview) >= 2:
            self._preview = scene.add_line_segments(
                "/shape/preview",
                _segments(preview, SHAPE_Z_M),
                colors=COLOUR_PREVIEW,
                thickness=0.003,
            )
        if selected is not None and selected < len(points):
            self._selected = scene.add_icosphere(
                "/shape/selected",
                radius=0.007,
                color=COLOUR_SELECTED,
                position=(*points[selected], 2 * SHAPE_Z_M),
            )

    # --- fixtures --------------------------------------------------------------------------

    def show_layout(self, layout: Layout | None, clip: ClipParams) -> None:
        """Fixtures as clip meshes turned to their openings, with arrows and reason labels."""
        scene = self._server.scene
        for handle in self._fixture_nodes:
            handle.remove()
        self._fixture_nodes = []
        self._clips = None
        self._layout = layout
        if layout is None or not layout.fixtures:
            return
        mesh = clip_mesh(clip.depth_m, clip.seat_height_m, clip.platform_height_m)
        # The mesh's origin is the clip's mouth, which stands out from the fixture's point.
        positions = np.array(
            [[*entry_for_hold(f.position, f.opening, clip), 0.0] for f in layout.fixtures]
        )
        wxyzs = np.array([yaw_wxyz(f.opening) for f in layout.fixtures])
        colours = np.array(
            [_rgb(REASON_COLOURS[f.reason]) for f in layout.fixtures], dtype=np.uint8
        )
        self._clips = scene.add_batched_meshes_simple(
            "/fixtures/clips",
            vertices=mesh.vertices,
            faces=mesh.faces,
            batched_wxyzs=wxyzs,
            batched_positions=positions,
            batched_colors=colours,
        )
        top = clip.platform_height_m + 0.01
        starts = positions + [0.0, 0.0, top]
        ends = starts + ARROW_M * np.array([[*f.opening, 0.0] for f in layout.fixtures])
        arrows = scene.add_arrows(
            "/fixtures/openings",
            points=np.stack([starts, ends], axis=1),
            colors=colours,
            shaft_radius=0.0015,
            head_radius=0.004,
            head_length=0.008,
        )
        self._fixture_nodes = [self._clips, arrows]
        # Short ids (the reason is the clip's colour, see the Shape panel's legend) beyond the
        # arrow tips: each label stands out on its own clip's open side, away from the cable
        # and from its neighbours' labels.
        for fx, end in zip(layout.fixtures, ends, strict=True):
            self._fixture_nodes.append(
                scene.add_label(
                    f"/fixtures/labels/{fx.id}",
                    fx.id,
                    position=end + LABEL_BEYOND_TIP_M * np.array([*fx.opening, 0.0]),
                    font_screen_scale=0.8,
                )
            )

    def show_clip_states(self, seated: tuple[bool, ...]) -> None:
        """Colour each clip by its state: green when the cable is seated, grey when empty."""
        if self._clips is None or self._layout is None or len(seated) != len(self._layout.fixtures):
            return
        self._clips.batched_colors = np.array(
            [COLOUR_SEATED if s else COLOUR_EMPTY for s in seated], dtype=np.uint8
        )

    def show_reasons(self) -> None:
        """Colour the clips by why they were placed (the planning view)."""
        if self._clips is None or self._layout is None:
            return
        self._clips.batched_colors = np.array(
            [_rgb(REASON_COLOURS[f.reason]) for f in self._layout.fixtures], dtype=np.uint8
        )

    # --- runs ------------------------------------------------------------------------------

    def show_cable(self, frame: Frame | None) -> None:
        """The cable's vertices of ``frame`` as a thick polyline (hidden for None)."""
        if frame is None:
            if self._cable is not None:
                self._cable.visible = False
            return
        segments = _segments(frame.cable_board[:, :2], 0.0)
        segments[:, 0, 2] = frame.cable_board[:-1, 2]
        segments[:, 1, 2] = frame.cable_board[1:, 2]
        if self._cable is None or self._cable.points.shape != segments.shape:
            if self._cable is not None:
                self._cable.remove()
            self._cable = self._server.scene.add_line_segments(
                "/run/cable", segments, colors=COLOUR_CABLE, thickness=0.004
            )
        else:
            self._cable.points = segments.astype(np.float32)
            self._cable.visible = True


def _segments(polyline: np.ndarray, z: float) -> np.ndarray:
    """Consecutive point pairs of a 2-D polyline at height ``z``.  # (M-1, 2, 3)."""
    xyz = np.column_stack([polyline, np.full(len(polyline), z)])
    return np.stack([xyz[:-1], xyz[1:]], axis=1)
