"""The Execution panel: start/stop a run, play, pause, speed, step by primitive, live plots."""

from __future__ import annotations

import numpy as np
import viser
from viser import uplot

from workbench.panels.base import Panel, View
from workbench.state import Request, WorkbenchState

PLOT_WINDOW = 600  # samples shown in the live plots (20 s at 30 Hz)


class ExecutionPanel(Panel):
    """Controls write the playback state; the loop streams the frame on display."""

    title = "Execution"

    def __init__(
        self, server: viser.ViserServer, state: WorkbenchState, run_names: list[str]
    ) -> None:
        self._run_names = run_names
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
        """Status line every new frame; the plots when the trace grew."""
        snap = view.snapshot
        self.speed.value = snap.speed
        if "frame" not in changed and "source" not in changed:
            return
        if view.frame is None or snap.source is None:
            self.status.content = "No run."
            return
        s = view.status
        live = "live" if snap.source.live and not snap.source.finished else "recorded"
        state = "playing" if snap.playing else "paused"
        clip = (
            f" · clip **{s.active}** · T={int(s.tensity)} C={int(s.contact)} · f_u={s.f_u:.1f} N"
            if s
            else ""
        )
        self.status.content = (
            f"{snap.source.name} ({live}, {state}) · t = {view.frame.t:.2f} s · "
            f"frame {view.frame_index + 1}/{view.frame_count}\n\n"
            f"node **{view.frame.node}**{clip}"
        )
        trace = view.trace[max(0, view.frame_index + 1 - PLOT_WINDOW) : view.frame_index + 1]
        if len(trace) >= 2:
            self.plot.data = (
                np.array([x.t for x in trace]),
                np.array([x.f_u for x in trace]),
                np.array([x.f_norm for x in trace]),
                np.array([float(x.tensity) for x in trace]),
                np.array([float(x.contact) * 2.0 for x in trace]),
            )
