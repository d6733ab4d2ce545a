"""The Shape panel: draw on the board, edit points, undo/redo, upload a file, pick an example.

It also holds the short help text and the colour legend of the scene, and warns when the shape
leaves the board.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import viser

from core.shape.curve import arc_length
from workbench import shape_edit
from workbench.board import board_size_m
from workbench.export import REASON_COLOURS
from workbench.panels.base import Panel, View
from workbench.state import EDIT_MODES, Change, Request, WorkbenchState

EXAMPLES_DIR = Path(__file__).resolve().parents[2] / "assets" / "shapes"
SHAPE_SUFFIXES = (".csv", ".json", ".svg", ".png", ".jpg", ".jpeg")
MAX_UPLOAD_BYTES = 10 * 1024 * 1024
HELP_MD = (
    "**Draw** by clicking on the board (*Click does*: add at the end, insert into the nearest "
    "segment, move — click a point, then where it goes, or drag its handle — or delete). "
    "**Ctrl+Z / Ctrl+Y** undo and redo. The planner re-runs on every change; **Fixtures** "
    "shows its result, **Execution** runs it, **Session** saves it. Lengths are in mm."
)


#: Arrow keys on a focused slider must move the slider only. viser 1.1's camera listens for
#: arrow keys on ``document`` and skips only form fields, and a slider's thumb is a
#: ``role="slider"`` div, so both moved. viser offers no setting for this; a listener on
#: ``<body>`` (reached after React's own on its root, before the camera's on ``document``) stops
#: the key there. It is installed by the one way viser 1.1 runs page code, an image's onerror.
SLIDER_KEYS_GUARD = (
    '<img src="data:," alt="" style="display:none" onerror="'
    "if(!window.clipwrightSliderKeys){window.clipwrightSliderKeys=true;"
    "document.body.addEventListener('keydown',function(e){var t=e.target;"
    "if(e.key&&e.key.indexOf('Arrow')===0&&t&&t.getAttribute&&"
    "t.getAttribute('role')==='slider'){e.stopPropagation();}});}"
    '">'
)


def legend_md() -> str:
    """The scene's colours: the shape, the clips by reason and by state, the cable."""
    swatch = '<span style="color:{}">■</span> {}'
    items = [
        swatch.format("#3c3cc8", "shape (spline)"),
        *(swatch.format(REASON_COLOURS[r], f"clip: {r.replace('_', ' ')}") for r in REASON_COLOURS),
        swatch.format("#28aa3c", "clip seated (runs)"),
        swatch.format("#c8c8c8", "clip empty (runs)"),
        swatch.format("#141414", "cable"),
    ]
    return " · ".join(items)


def example_names(folder: Path = EXAMPLES_DIR) -> list[str]:
    """Bundled example shape files, by file name."""
    if not folder.is_dir():
        return []
    return sorted(p.name for p in folder.iterdir() if p.suffix.lower() in SHAPE_SUFFIXES)


class ShapePanel(Panel):
    """Clicks on plane M edit the control points; their spline is the shape."""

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

        for label, hotkey, step in (("Undo", "Z", state.undo), ("Redo", "Y", state.redo)):
            command = server.gui.add_command(
                f"{label} shape edit", hotkey=hotkey, modifier="cmd/ctrl"
            )
            command.on_trigger(lambda event, step=step: step(event.client_id))

    def build(self) -> None:
        """Help, edit mode, point buttons, upload with its scale, examples, summary, legend."""
        gui = self.server.gui
        gui.add_markdown(HELP_MD)
        self.mode = gui.add_dropdown("Click does", EDIT_MODES, initial_value="add")
        self.undo, self.redo = gui.add_button("Undo (Ctrl+Z)"), gui.add_button("Redo (Ctrl+Y)")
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
        gui.add_markdown(legend_md())
        gui.add_html(SLIDER_KEYS_GUARD)
        self._connect()

    def _connect(self) -> None:
        state = self.state

        @self.mode.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                state.set_edit_mode(self.mode.value)

        self.undo.on_click(lambda event: state.undo(event.client_id))
        self.redo.on_click(lambda event: state.redo(event.client_id))

        @self.remove_last.on_click
        def _(event: viser.GuiEvent) -> None:
            with state.lock:
                pts, source = state.control_points, state.shape_source
            if len(pts):
                state.set_shape(pts[:-1], source, client_id=event.client_id)

        @self.clear.on_click
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                confirm(
                    event.client,
                    "Clear the shape?",
                    "Clear",
                    lambda: state.set_shape(np.zeros((0, 2)), "drawn", client_id=event.client_id),
                    "Undo (Ctrl+Z) brings it back.",
                )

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

    def sync(self, view: View, changed: Change) -> None:
        """Summary text, the edit mode of other tabs, and the drag gizmo on a selected point."""
        snap = view.snapshot
        if not changed & Change.SHAPE:
            return
        self.mode.value = snap.edit_mode
        self.undo.disabled, self.redo.disabled = not snap.can_undo, not snap.can_redo
        self.summary.content = shape_summary(snap.control_points, snap.shape_source)
        self._sync_gizmo(snap.selected, snap.control_points)

    def _sync_gizmo(self, selected: int | None, pts: np.ndarray) -> None:
        if self._gizmo is not None and selected == self._gizmo_index:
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
            self.state.move_selected(np.asarray(gizmo.position[:2]), event.client_id)

        self._gizmo, self._gizmo_index = gizmo, selected


def shape_summary(points: np.ndarray, source: str) -> str:
    """Markdown: point count, length in mm, source, and a warning if the shape leaves the board."""
    if not len(points):
        return "No shape yet: click on the board."
    curve = shape_edit.spline_through(points)
    length_mm = float(arc_length(curve)[-1]) * 1e3 if len(curve) else 0.0
    text = f"{len(points)} points, length {length_mm:.0f} mm, source: {source}"
    off = shape_edit.outside_board(curve, board_size_m())
    if off:
        length, width = board_size_m()
        text += (
            f"\n\n⚠ **the shape leaves the board** ({length * 1e3:.0f} × {width * 1e3:.0f} mm) "
            f"at {off} of its {len(curve)} spline samples"
        )
    return text


def confirm(client, title: str, action: str, on_confirm, detail: str = "") -> None:
    """Ask ``client`` in a modal dialog; ``on_confirm()`` runs only if they press ``action``."""
    with client.gui.add_modal(title) as modal:
        if detail:
            client.gui.add_markdown(detail)
        yes = client.gui.add_button(action, color="red")
        no = client.gui.add_button("Cancel")

    @yes.on_click
    def _(_: viser.GuiEvent) -> None:
        modal.close()
        on_confirm()

    no.on_click(lambda _: modal.close())
