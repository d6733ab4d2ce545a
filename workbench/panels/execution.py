"""The Execution panel: start/stop a run, play, pause, speed, step by primitive, live plots.

The status line says what the run is doing: ``fixture k/N`` (the fixture worked on, from the
run's events, else the first one not yet seated), the skill's current node, simulated and wall
time, the simulator's real-time factor, and whether it is live, paused, stepping, held at a
primitive boundary or stopped. The event log lists the run's events (the routing run's
``events`` as they happen). The plot shows f_u, |f|, T and C over the last
:data:`~workbench.panels.base.PLOT_WINDOW` frames on a numeric time axis in simulated seconds,
redrawn at most every :data:`PLOT_PERIOD_S`. The camera preset applies to every tab. The
overhead camera image (off by default: rendering it slows the simulation) shows the live run's
latest image, at most one a second.
"""

from __future__ import annotations

import numpy as np
import viser
from viser import uplot

from workbench.overhead_camera import SHOWN_SIZE_PX
from workbench.panels.base import Panel, Throttle, View
from workbench.state import CAMERA_PRESETS, Change, Request, WorkbenchState

#: Events shown in the log (the newest).
EVENT_LOG_LINES = 12
#: Camera preset labels, in the order of :data:`~workbench.state.CAMERA_PRESETS`.
PRESET_LABELS = ("top-down board", "follow the leader", "arms faded")

#: Least wall time between two plot redraws, in [s]: redrawing 600 samples per frame is what a
#: software-rendered browser can least afford while a run streams.
PLOT_PERIOD_S = 0.5


class ExecutionPanel(Panel):
    """Controls write the playback state; the loop streams the frame on display."""

    title = "Execution"

    def __init__(
        self, server: viser.ViserServer, state: WorkbenchState, run_names: list[str]
    ) -> None:
        self._run_names = run_names
        self._status_text = ""
        self._readout_text = ""
        self._events_shown = -1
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
        self.view = gui.add_dropdown(
            "Camera",
            PRESET_LABELS,
            initial_value=PRESET_LABELS[0],
            hint="Top-down board view, follow the leader's hand, or see-through arms",
        )
        self.status = gui.add_markdown("No run.")
        # The per-frame numbers: plain HTML, cheap for a software-rendered page to redraw at
        # every frame (the Markdown above is parsed again at each change, so it changes rarely).
        self.readout = gui.add_html("")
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
            scales={
                "x": uplot.Scale(time=False, auto=True),
                "flag": uplot.Scale(auto=False, range=(-0.1, 3.0)),
            },
            axes=(
                uplot.Axis(label="simulated time t [s]"),
                uplot.Axis(label="force [N]"),
                uplot.Axis(scale="flag", side=1, label="T, C", grid={"show": False}),
            ),
        )
        self.log = gui.add_markdown("")

        self.image = gui.add_image(
            np.zeros((SHOWN_SIZE_PX[1], SHOWN_SIZE_PX[0], 3), dtype=np.uint8),
            label="Overhead camera",
            format="jpeg",
            jpeg_quality=80,
            visible=False,
        )
        self._connect()

    def _connect(self) -> None:
        state = self.state
        # Value callbacks act on a user's change only (the loop's own updates have no client).
        on_user(
            self.view,
            lambda _: state.set_camera_preset(CAMERA_PRESETS[PRESET_LABELS.index(self.view.value)]),
        )
        on_user(self.camera, lambda _: state.set_camera(self.camera.value))
        on_user(self.speed, lambda _: state.set_speed(self.speed.value))
        self.start.on_click(
            lambda e: state.request(Request("start_run", e.client_id, self.source.value))
        )
        self.stop.on_click(lambda e: state.request(Request("stop_run", e.client_id)))
        self.play.on_click(lambda _: state.set_playing(self.play.value == "Play"))
        self.previous.on_click(lambda _: state.step_primitive(forward=False))
        self.next.on_click(lambda _: state.step_primitive(forward=True))

    def sync(self, view: View, changed: Change) -> None:
        """Status line, event log, camera image, and the plots when a new frame is shown."""
        snap = view.snapshot
        self.speed.value = snap.speed
        self.camera.value = snap.camera
        preset = PRESET_LABELS[CAMERA_PRESETS.index(snap.camera_preset)]
        if self.view.value != preset:
            self.view.value = preset
        self._show_status(*status_text(view))
        self._sync_log(view, changed)
        self._sync_image(view)
        if not self._plot.due(bool(changed & (Change.FRAME | Change.SOURCE))):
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

    def _sync_log(self, view: View, changed: Change) -> None:
        source = view.snapshot.source
        events = source.events() if source is not None else ()
        if len(events) == self._events_shown and not changed & Change.SOURCE:
            return
        self._events_shown = len(events)
        self.log.content = event_log(events)

    def _show_status(self, text: str, readout: str) -> None:
        if text != self._status_text:
            self._status_text = text
            self.status.content = text
        if readout != self._readout_text:
            self._readout_text = readout
            self.readout.content = readout

    def _sync_image(self, view: View) -> None:
        shown = view.snapshot.camera and view.image is not None
        if self.image.visible != shown:
            self.image.visible = shown
        if shown and view.image_version != self._image_version:
            self._image_version = view.image_version
            self.image.image = view.image


def on_user(handle, callback) -> None:
    """Call ``callback(event)`` on updates of ``handle`` that came from a tab."""

    def call(event: viser.GuiEvent) -> None:
        if event.client is not None:
            callback(event)

    handle.on_update(call)


def status_text(view: View) -> tuple[str, str]:
    """The status as (Markdown, HTML).

    The Markdown says the run, its state, fixture k/N, the node, the clip and the DLO status;
    the HTML the frame, times, real-time factor and forces, which change at every frame.
    """
    source = view.snapshot.source
    if source is None:
        return "No run.", ""
    if view.frame is None:
        if source.stopped:
            return f"{source.name}: **stopped** before its first frame.", ""
        return f"{source.name}: {source.phase or 'waiting for the first frame'}…", ""
    s = view.status
    lines = [
        f"{source.name} · **{run_state(view)}**",
        f"{fixture_progress(view)}node **{view.frame.node}**",
    ]
    forces = ""
    if s is not None:
        lines.append(f"clip **{s.active or 'all seated'}** · T={int(s.tensity)} C={int(s.contact)}")
        forces = f" · f_u = {s.f_u:.1f} N · |f| = {s.f_norm:.1f} N"
    readout = (
        '<div style="padding: 0 0.75em; font-size: 0.85em">'
        f"frame {view.frame_index + 1}/{view.frame_count} · t = {view.frame.t:.2f} s "
        f"simulated{_wall_and_rtf(source)}{forces}</div>"
    )
    return "\n\n".join(lines), readout


def run_state(view: View) -> str:
    """The run's state in words: stopped, stepping, held at a boundary, playing, paused."""
    source = view.snapshot.source
    if source.stopped:
        return "stopped"
    if source.live and not source.finished:
        if source.stepping:
            return "live, stepping to the next primitive boundary…"
        if source.held_at_boundary:
            return "live, paused at a primitive boundary (Step)"
        return "live, " + ("playing" if view.snapshot.playing else "paused")
    if source.error:
        return "failed"
    return "recorded, " + ("playing" if view.snapshot.playing else "paused")


def fixture_progress(view: View) -> str:
    """``fixture k/N · `` of the fixtures on display, or '' when there are none."""
    layout = view.shown_layout
    if layout is None or not layout.fixtures:
        return ""
    ids = [f.id for f in layout.fixtures]
    events = view.snapshot.source.events() if view.snapshot.source is not None else ()
    current = next((e["fixture"] for e in reversed(events) if e.get("fixture") in ids), None)
    if current is None and view.status is not None and view.status.active in ids:
        current = view.status.active
    if current is None:
        done = view.status is not None and view.status.seated and all(view.status.seated)
        return f"fixture {len(ids)}/{len(ids)} (done) · " if done else f"fixture –/{len(ids)} · "
    return f"fixture {ids.index(current) + 1}/{len(ids)} ({current}) · "


def _wall_and_rtf(source) -> str:
    wall = source.wall_time_s
    rtf = source.real_time_factor
    text = f" · {wall:.1f} s wall" if wall is not None else ""
    return text + (f" · simulator at {rtf:.2f}× real time" if rtf is not None else "")


def event_log(events: tuple[dict, ...]) -> str:
    """Markdown list of the newest :data:`EVENT_LOG_LINES` events (time, fixture, kind, detail)."""
    if not events:
        return ""
    shown = events[-EVENT_LOG_LINES:]
    rows = [
        f"- {e.get('time_s', 0.0):.1f} s · {e.get('fixture') or '—'} · {e.get('kind', '')}: "
        f"{e.get('detail', '')}"
        for e in shown
    ]
    more = len(events) - len(shown)
    head = f"**Events** ({len(events)}{f', {more} older not shown' if more else ''})"
    return "\n".join([head, "", *rows])
