"""The Execution panel: start/stop a run, play, pause, speed, step by primitive, live plots.

The status line names the skill's current node and status; the plots show f_u, |f|, T and C
over the last :data:`~workbench.panels.base.PLOT_WINDOW` frames, redrawn at most every
:data:`PLOT_PERIOD_S`. The overhead camera image (off by default: rendering it slows the
simulation) shows the live run's latest image, at most one a second.
"""

from __future__ import annotations

import numpy as np
import viser
from viser import uplot

from workbench.overhead_camera import SHOWN_SIZE_PX
from workbench.panels.base import Panel, Throttle, View
from workbench.state import Request, WorkbenchState

#: Least wall time between two plot redraws, in [s]: redrawing 600 samples per frame is what a
#: software-rendered browser can least afford while a run streams.
PLOT_PERIOD_S = 0.2


class ExecutionPanel(Panel):
    """Controls write the playback state; the loop streams the frame on display."""

    title = "Execution"

    def __init__(
        self, server: viser.ViserServer, state: WorkbenchState, run_names: list[str]
    ) -> None:
        self._run_names = run_names
        self._status_text = ""
        self._image_version = 0
        self._plot = Throttle(PLOT_PERIOD_S)
        super().__init__(server, state)

    def build(self) -> None:
        """Run source, run/stop, play/pause, speed, primitive stepping, status and plots."""
        gui, state = self.server.gui, self.state
        self.source = gui.add_dropdown("Run", self._run_names)
        self.start = gui.add_button("Start run", icon=viser.Icon.PLAYER_PLAY)
        self.stop = gui.add_button("Stop run", icon=viser.Icon.PLAYER_STOP)
        self.play = gui.add_button_group("Playback", ("Play", "Pause"))
        self.speed = gui.add_slider("Speed", min=0.1, max=4.0, step=0.1, initial_value=1.0)
        self.previous = gui.add_button("◀ Previous primitive")
        self.next = gui.add_button("Next primitive ▶")
        self.camera = gui.add_checkbox(
            "Overhead camera",
            initial_value=state.camera,
            hint="Render the cell's overhead camera (about 1 image/s; slows the simulation)",
        )
        self.status = gui.add_markdown("No run.")
        empty = np.zeros(2)
        self.plot = gui.add_uplot(
            (np.array([0.0, 1.0]), empty, empty, empty, empty),
            (
                uplot.Series(label="t [s]"),
                uplot.Series(label="f_u [N]", stroke="#d62728", width=2),
                uplot.Series(label="|f| [N]", stroke="#1f77b4", width=1),
                uplot.Series(label="T", stroke="#2ca02c", width=1, scale="flag"),
                uplot.Series(label="C (drawn at 2)", stroke="#ff7f0e", width=1, scale="flag"),
            ),
            title="Leader force and DLO status",
            aspect=1.6,
            scales={"flag": uplot.Scale(auto=False, range=(-0.1, 3.0))},
        )

        self.image = gui.add_image(
            np.zeros((SHOWN_SIZE_PX[1], SHOWN_SIZE_PX[0], 3), dtype=np.uint8),
            label="Overhead camera",
            format="jpeg",
            jpeg_quality=80,
            visible=False,
        )

        @self.camera.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                state.set_camera(self.camera.value)

        @self.start.on_click
        def _(event: viser.GuiEvent) -> None:
            state.request(Request("start_run", event.client_id, self.source.value))

        @self.stop.on_click
        def _(event: viser.GuiEvent) -> None:
            state.request(Request("stop_run", event.client_id))

        @self.play.on_click
        def _(event: viser.GuiEvent) -> None:
            state.set_playing(self.play.value == "Play")

        @self.speed.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                state.set_speed(self.speed.value)

        @self.previous.on_click
        def _(event: viser.GuiEvent) -> None:
            state.step_primitive(forward=False)

        @self.next.on_click
        def _(event: viser.GuiEvent) -> None:
            state.step_primitive(forward=True)

    def sync(self, view: View, changed: frozenset[str]) -> None:
        """Status line, camera image, and the plots when a new frame is shown."""
        snap = view.snapshot
        self.speed.value = snap.speed
        self.camera.value = snap.camera
        self._show_status(status_text(view))
        self._sync_image(view)
        if not self._plot.due("frame" in changed or "source" in changed):
            return
        trace = view.trace
        if len(trace) >= 2:
            self.plot.data = (
                np.array([x.t for x in trace]),
                np.array([x.f_u for x in trace]),
                np.array([x.f_norm for x in trace]),
                np.array([float(x.tensity) for x in trace]),
                np.array([float(x.contact) * 2.0 for x in trace]),
            )

    def _show_status(self, text: str) -> None:
        if text != self._status_text:
            self._status_text = text
            self.status.content = text

    def _sync_image(self, view: View) -> None:
        shown = view.snapshot.camera and view.image is not None
        if self.image.visible != shown:
            self.image.visible = shown
        if shown and view.image_version != self._image_version:
            self._image_version = view.image_version
            self.image.image = view.image


def status_text(view: View) -> str:
    """Markdown: run, state, time, frame, the simulator's speed, node, clip and DLO status."""
    source = view.snapshot.source
    if source is None:
        return "No run."
    if view.frame is None:
        return f"{source.name}: {source.phase or 'waiting for the first frame'}…"
    live = "live" if source.live and not source.finished else "recorded"
    state = "playing" if view.snapshot.playing else "paused"
    rtf = source.real_time_factor
    speed = f" · simulator at {rtf:.2f}× real time" if rtf is not None else ""
    s = view.status
    clip = (
        f" · clip **{s.active or 'all seated'}** · T={int(s.tensity)} C={int(s.contact)} · "
        f"f_u={s.f_u:.1f} N · |f|={s.f_norm:.1f} N"
        if s
        else ""
    )
    return (
        f"{source.name} ({live}, {state}) · t = {view.frame.t:.2f} s · "
        f"frame {view.frame_index + 1}/{view.frame_count}{speed}\n\n"
        f"node **{view.frame.node}**{clip}"
    )
