"""The Shape panel: draw on the board, edit points, upload a shape file, pick a bundled example."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import viser

from core.shape.curve import arc_length
from workbench import shape_edit
from workbench.panels.base import Panel, View
from workbench.state import EDIT_MODES, Request, WorkbenchState

EXAMPLES_DIR = Path(__file__).resolve().parents[2] / "assets" / "shapes"
SHAPE_SUFFIXES = (".csv", ".json", ".svg", ".png", ".jpg", ".jpeg")
MAX_UPLOAD_BYTES = 10 * 1024 * 1024


def example_names(folder: Path = EXAMPLES_DIR) -> list[str]:
    """Bundled example shape files, by file name."""
    if not folder.is_dir():
        return []
    return sorted(p.name for p in folder.iterdir() if p.suffix.lower() in SHAPE_SUFFIXES)


class ShapePanel(Panel):
    """Clicks on plane M add, move or delete control points; their spline is the shape."""

    title = "Shape"

    def __init__(self, server: viser.ViserServer, state: WorkbenchState) -> None:
        self._gizmo: viser.TransformControlsHandle | None = None
        self._gizmo_index: int | None = None
        super().__init__(server, state)

        @server.scene.on_click()
        def _(event: viser.SceneClickEvent) -> None:
            xy = shape_edit.intersect_plane_m(event.ray_origin, event.ray_direction)
            if xy is not None:
                state.click(xy, client_id=event.client_id)

    def build(self) -> None:
        """Edit mode, point buttons, upload with its scale, example picker, summary."""
        gui, state = self.server.gui, self.state
        self.mode = gui.add_dropdown("Click does", EDIT_MODES, initial_value="add")
        self.remove_last = gui.add_button("Remove last point")
        self.clear = gui.add_button("Clear shape")
        self.scale = gui.add_number("Upload scale [m/unit]", 0.001, min=1e-6, max=1.0, step=1e-4)
        self.upload = gui.add_upload_button(
            "Upload CSV/JSON/SVG/image", hint=f"at most {MAX_UPLOAD_BYTES // 2**20} MB"
        )
        names = example_names()
        self.example = gui.add_dropdown("Example", names or ["(none bundled)"])
        self.load_example = gui.add_button("Load example", disabled=not names)
        self.summary = gui.add_markdown("No shape yet: click on the board.")

        @self.mode.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                state.set_edit_mode(self.mode.value)

        @self.remove_last.on_click
        def _(event: viser.GuiEvent) -> None:
            with state.lock:
                pts = state.control_points
            if len(pts):
                state.set_shape(pts[:-1], state.shape_source)

        @self.clear.on_click
        def _(event: viser.GuiEvent) -> None:
            state.set_shape(np.zeros((0, 2)), "drawn")

        @self.upload.on_upload
        def _(event: viser.GuiEvent) -> None:
            file = self.upload.value
            if len(file.content) > MAX_UPLOAD_BYTES:
                state.notify(
                    "Upload refused",
                    f"{file.name} is {len(file.content) / 2**20:.1f} MB; the limit is "
                    f"{MAX_UPLOAD_BYTES // 2**20} MB",
                    client_id=event.client_id,
                )
                return
            state.request(
                Request("upload", event.client_id, file.name, file.content, float(self.scale.value))
            )

        @self.load_example.on_click
        def _(event: viser.GuiEvent) -> None:
            state.request(Request("example", event.client_id, self.example.value))

    def sync(self, view: View, changed: frozenset[str]) -> None:
        """Summary text, the edit mode of other tabs, and the drag gizmo on a selected point."""
        snap = view.snapshot
        if "shape" not in changed:
            return
        self.mode.value = snap.edit_mode
        pts = snap.control_points
        curve = shape_edit.spline_through(pts)
        length = float(arc_length(curve)[-1]) if len(curve) else 0.0
        self.summary.content = (
            f"{len(pts)} points, length {length:.3f} m, source: {snap.shape_source}"
            if len(pts)
            else "No shape yet: click on the board."
        )
        self._sync_gizmo(snap.selected, pts)

    def _sync_gizmo(self, selected: int | None, pts: np.ndarray) -> None:
        if selected == self._gizmo_index and self._gizmo is not None:
            return
        if self._gizmo is not None:
            self._gizmo.remove()
            self._gizmo, self._gizmo_index = None, None
        if selected is None or selected >= len(pts):
            return
        gizmo = self.server.scene.add_transform_controls(
            "/shape/drag",
            scale=0.08,
            active_axes=(True, True, False),
            disable_rotations=True,
            position=(*pts[selected], 0.002),
        )

        @gizmo.on_update
        def _(event: viser.TransformControlsEvent) -> None:
            self.state.move_selected(np.asarray(gizmo.position[:2]))

        self._gizmo, self._gizmo_index = gizmo, selected
