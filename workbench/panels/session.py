"""The Session panel: save and load named sessions, open a recording, replay, export the layout.

Saving over an existing session asks the tab first. "Open recording" takes an npz made by
``clipwright route --record`` (or a session's own) and replays it with the timeline.
"""

from __future__ import annotations

import viser

from workbench.panels.base import Panel, Throttle, View
from workbench.panels.shape import MAX_UPLOAD_BYTES, confirm
from workbench.session_store import SessionStore
from workbench.state import Change, Request, WorkbenchState

#: Least wall time between two timeline updates while a run streams, in [s].
TIMELINE_PERIOD_S = 0.5


class SessionPanel(Panel):
    """Names, save/load buttons, the replay timeline and the engineers' export."""

    title = "Session"

    def __init__(
        self, server: viser.ViserServer, state: WorkbenchState, store: SessionStore
    ) -> None:
        self._store = store
        self._timeline = Throttle(TIMELINE_PERIOD_S)
        super().__init__(server, state)

    def build(self) -> None:
        """Name field, save, saved-session picker, load, timeline, export."""
        gui, state = self.server.gui, self.state
        self.name = gui.add_text("Name", "session", hint="1-64 letters, digits, '_' or '-'")
        self.save = gui.add_button("Save session")
        names = self._store.names()
        self.saved = gui.add_dropdown("Saved sessions", names or ["(none)"])
        self.load = gui.add_button("Load session", disabled=not names)
        self.open_recording = gui.add_upload_button(
            "Open recording (.npz)",
            hint="a run recorded by `clipwright route --record run.npz`, or a session's npz",
        )
        self.timeline = gui.add_slider(
            "Timeline [frame]", min=0, max=1, step=1, initial_value=0, disabled=True
        )
        # The line engineer's export (workbench.export -> core.export): a 1:1 DXF, the PDF tiled
        # 1:1 on A4, a 1:1 SVG sheet, the BOM and the fixture table, in sessions/exports/.
        self.export = gui.add_button("Export DXF + PDF + BOM", hint="1:1 board drawing, bill of "
                                     "materials and fixture table in sessions/exports/")
        self.export_replay = gui.add_button(
            "Export replay HTML", hint="the run on display as one page that plays in any "
            "browser, no server needed, in sessions/exports/")
        self.info = gui.add_markdown(f"Sessions folder: `{self._store.root}`")

        @self.save.on_click
        def _(event: viser.GuiEvent) -> None:
            state.request(Request("save", event.client_id, self.name.value.strip()))

        @self.load.on_click
        def _(event: viser.GuiEvent) -> None:
            state.request(Request("load", event.client_id, self.saved.value))

        @self.open_recording.on_upload
        def _(event: viser.GuiEvent) -> None:
            file = self.open_recording.value
            if len(file.content) > MAX_UPLOAD_BYTES:
                state.notify(
                    "Open recording refused",
                    f"{file.name} is {len(file.content) / 2**20:.1f} MB; the limit is "
                    f"{MAX_UPLOAD_BYTES // 2**20} MB (serve --replay FILE has none)",
                    client_id=event.client_id,
                )
                return
            state.request(Request("open_recording", event.client_id, file.name, file.content))

        @self.timeline.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                state.seek(int(self.timeline.value))

        @self.export.on_click
        def _(event: viser.GuiEvent) -> None:
            state.request(Request("export", event.client_id, self.name.value.strip()))

        @self.export_replay.on_click
        def _(event: viser.GuiEvent) -> None:
            from workbench.replay_html import export_from_workbench  # noqa: PLC0415

            export_from_workbench(state, self._store.root / "exports", self.name.value.strip(),
                                  event.client_id)

    def refresh_names(self, selected: str | None = None) -> None:
        """Re-read the saved sessions (after a save)."""
        names = self._store.names()
        self.saved.options = names or ["(none)"]
        if selected in names:
            self.saved.value = selected
        self.load.disabled = not names

    def confirm_overwrite(self, request: Request, name: str) -> None:
        """Ask the tab that asked to save whether session ``name`` may be replaced."""
        client = self.server.get_clients().get(request.client_id)
        if client is None:
            return
        confirm(
            client,
            f"Overwrite session {name}?",
            "Overwrite",
            lambda: self.state.request(Request("save", request.client_id, name, overwrite=True)),
            f"A session named `{name}` is already saved in `{self._store.root}`.",
        )

    def sync(self, view: View, changed: Change) -> None:
        """Timeline range and position follow the run on display (at most 5 times a second)."""
        if not self._timeline.due(bool(changed & (Change.FRAME | Change.SOURCE))):
            return
        count = view.frame_count
        self.timeline.disabled = count < 2
        if count >= 2:
            self.timeline.max = count - 1
        self.timeline.value = min(view.frame_index, max(count - 1, 1))
