"""The workbench server: a viser server, the shared state, the four panels and the main loop.

GUI callbacks run in viser's thread pool and only write :class:`~workbench.state.WorkbenchState`.
The loop (:meth:`Workbench.tick`, ~60 Hz or at once when woken) does the work: it handles queued
requests, replans when the shape or a parameter changed, moves playback on, and edits the scene
and the panels inside one ``server.atomic()`` block per tick. An error in any of it becomes a
notification in the page; the server keeps running.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import threading
import time
import traceback
from collections import deque
from pathlib import Path

import numpy as np
import viser

from core.errors import ClipwrightError, PlanningError
from core.planning.layout import Layout
from core.sim.clip import ClipParams
from workbench import shape_edit
from workbench.board import board_centre
from workbench.clip_run import (
    CLIP_FIXING_RUN,
    MOTION_ONLY_RUN,
    RUN_STRATEGIES,
    ClipRunConfig,
    clip_fixing_producer,
)
from workbench.export import drawing_bytes, export_layout, fixture_table_csv
from workbench.panels.base import PLOT_WINDOW, View
from workbench.panels.execution import ExecutionPanel
from workbench.panels.fixtures import FixturesPanel
from workbench.panels.session import SessionPanel
from workbench.panels.shape import EXAMPLES_DIR, ShapePanel
from workbench.process_run import ProcessProducer
from workbench.recording import Frame
from workbench.robots import ArmsDisplay, MeshDetail
from workbench.route_run import ROUTING_RUN, RouteRunConfig, routing_producer
from workbench.run_source import (
    FrameProducer,
    LiveSource,
    ReplaySource,
    RunSource,
    frames_producer,
)
from workbench.scene_view import SceneView
from workbench.session_store import Session, SessionStore, load_session_file, validate_name
from workbench.state import Notice, Request, Snapshot, WorkbenchState
from workbench.status_trace import StatusSample, StatusTracker
from workbench.synthetic_run import synthetic_frames

TICK_S = 1.0 / 60.0
SYNTHETIC_RUN = "synthetic clip fixing (kinematic, no physics)"


class Workbench:
    """The browser workbench of one process.

    Args:
        host: Interface to bind (loopback by default).
        port: Port to ask for; viser moves to a free one if it is taken (see :attr:`port`).
        sessions_dir: Folder of saved sessions and exports.
        session: A session file to start with.
        arm_detail: How to draw the two Pandas: ``visual`` meshes, coarse ``collision`` meshes
            (for software-rendered browsers), or None for no arms.
        clip_run: A fixed configuration of the simulated clip-fixing runs (tests, benches; its
            strategy is the one the run's name says); None builds it from the session's cable
            and clip settings at each start.
        route_run: The same for the routing run.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 8080,
        sessions_dir: str | os.PathLike = "sessions",
        session: str | os.PathLike | None = None,
        *,
        arm_detail: MeshDetail | None = "visual",
        clip_run: ClipRunConfig | None = None,
        route_run: RouteRunConfig | None = None,
    ) -> None:
        self.server = viser.ViserServer(host=host, port=port, label="Clipwright", verbose=False)
        self.state = WorkbenchState()
        self.store = SessionStore(sessions_dir)
        self.scene = SceneView(self.server)
        self.arms = None if arm_detail is None else ArmsDisplay(self.server, arm_detail)
        self.clip_run = clip_run
        self.route_run = route_run
        self.run_names = [ROUTING_RUN, CLIP_FIXING_RUN, MOTION_ONLY_RUN, SYNTHETIC_RUN]
        self.shape_panel = ShapePanel(self.server, self.state)
        self.fixtures_panel = FixturesPanel(self.server, self.state)
        self.execution_panel = ExecutionPanel(self.server, self.state, self.run_names)
        self.session_panel = SessionPanel(self.server, self.state, self.store)
        self._panels = (
            self.shape_panel,
            self.fixtures_panel,
            self.execution_panel,
            self.session_panel,
        )
        centre = board_centre()
        self.server.initial_camera.up = (0.0, 0.0, 1.0)
        self.server.initial_camera.look_at = tuple(centre)
        self.server.initial_camera.position = (centre[0], centre[1] - 0.9, 1.1)

        self._seen: dict[str, int] = {"shape": -1, "params": -1, "source": -1, "seek": -1}
        self._frame_index = -1
        self._frame_count = 0
        self._last_tick = time.perf_counter()
        self._tracker: StatusTracker | None = None
        self._trace: list[StatusSample] = []
        self._shown_layout: Layout | None = None
        self._plan_shown_over_run = False
        self._outcome_reported_for: RunSource | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        #: perf_counter() when a new layout, a new frame, had last reached the scene (benches).
        self.layout_shown_at = 0.0
        self.frames_shown = 0
        #: The latest notifications shown (for logs and tests).
        self.notice_log: deque[Notice] = deque(maxlen=100)
        if session is not None:
            self.apply_session(load_session_file(session))

    # --- lifecycle -------------------------------------------------------------------------

    @property
    def port(self) -> int:
        """The port viser actually listens on."""
        return self.server.get_port()

    @property
    def shown_layout(self) -> Layout | None:
        """The layout whose fixtures the scene shows: the plan, or the shown run's own cell."""
        return self._shown_layout

    @property
    def url(self) -> str:
        """Where to open the workbench."""
        host = self.server.get_host()
        shown = "localhost" if host in ("127.0.0.1", "::1", "localhost") else host
        return f"http://{shown}:{self.port}"

    def serve_forever(self) -> None:
        """Run the loop in this thread until :meth:`stop`."""
        while not self._stop.is_set():
            self.state.wake.wait(TICK_S)
            self.state.wake.clear()
            self.tick()

    def start(self) -> Workbench:
        """Run the loop in a background thread (tests, benches); returns self."""
        self._thread = threading.Thread(
            target=self.serve_forever, name="workbench-loop", daemon=True
        )
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop the loop, any live run and the server."""
        self._stop.set()
        self.state.wake.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        source = self.state.source
        if source is not None:
            source.close()
            source.join()
        self.server.stop()

    # --- the loop --------------------------------------------------------------------------

    def tick(self) -> None:
        """One loop iteration; never raises (errors become notifications)."""
        try:
            for request in self.state.take_requests():
                self._guarded(request.client_id, request.kind, self._handle, request)
            self._update()
        except Exception as exc:  # noqa: BLE001 (the loop must survive anything)
            self._report(None, "Internal error", exc)
        self._flush_notices()

    def _update(self) -> None:
        snap = self.state.snapshot()
        changed: set[str] = set()
        if snap.shape_version != self._seen["shape"]:
            changed.add("shape")
        if snap.params_version != self._seen["params"]:
            changed.add("params")
        if changed:
            self._replan(snap)
            changed.add("layout")
        if snap.source_version != self._seen["source"]:
            changed.add("source")
            self._frame_index, self._frame_count = -1, 0
        # A run on its own cell (the clip-fixing run) shows that cell's fixtures, until the
        # planned layout changes: then the plan is what the user is looking at.
        if "source" in changed:
            self._plan_shown_over_run = False
        elif "layout" in changed:
            self._plan_shown_over_run = True
        run_layout = snap.source.layout if snap.source is not None else None
        if self._plan_shown_over_run:
            run_layout = None
        shown = run_layout if run_layout is not None else self.state.layout
        if shown is not self._shown_layout or "layout" in changed:
            self._shown_layout = shown
            changed.add("fixtures")
        if "source" in changed or "fixtures" in changed:
            self._reset_trace(snap.clip)
        frame, status = self._advance(snap, changed)
        self._seen.update(
            shape=snap.shape_version,
            params=snap.params_version,
            source=snap.source_version,
            seek=snap.seek_version,
        )
        image_version, image = snap.source.image() if snap.source is not None else (0, None)
        end = max(self._frame_index, 0) + 1
        view = View(
            snapshot=snap,
            layout=self.state.layout,
            plan_error=self.state.plan_error,
            frame=frame,
            frame_index=max(self._frame_index, 0),
            frame_count=self._frame_count,
            status=status,
            trace=tuple(self._trace[max(0, end - PLOT_WINDOW) : end]),
            image=image,
            image_version=image_version,
        )
        frozen = frozenset(changed)
        with self.server.atomic():
            self._draw(view, frozen)
            for panel in self._panels:
                panel.sync(view, frozen)
        if "layout" in changed:
            self.layout_shown_at = time.perf_counter()
        if "frame" in changed:
            self.frames_shown += 1

    def _replan(self, snap: Snapshot) -> None:
        from core.planning.planner import plan_fixtures  # noqa: PLC0415 (heavy; first use only)

        curve = shape_edit.spline_through(snap.control_points)
        if len(curve) < 3:
            self.state.set_layout(None, None)
            return
        try:
            layout = plan_fixtures(curve, snap.planner_params)
        except ClipwrightError as exc:
            previous = self.state.plan_error
            self.state.set_layout(None, str(exc))
            if str(exc) != previous:
                self.state.notify("Planning failed", str(exc))
            return
        self.state.set_layout(layout)

    def _reset_trace(self, clip: ClipParams) -> None:
        layout = self._shown_layout
        has_fixtures = layout is not None and bool(layout.fixtures)
        self._tracker = StatusTracker(layout, clip=clip) if has_fixtures else None
        self._trace = []

    def _advance(
        self, snap: Snapshot, changed: set[str]
    ) -> tuple[Frame | None, StatusSample | None]:
        """Move playback on and return the frame to show and its status."""
        now = time.perf_counter()
        elapsed, self._last_tick = now - self._last_tick, now
        source = snap.source
        if source is None:
            return None, None
        if source.finished and source is not self._outcome_reported_for:
            if source.error:
                self._outcome_reported_for = source
                self.state.notify("Run stopped", source.error)
            elif source.summary:
                self._outcome_reported_for = source
                self.state.notify(f"{source.name} finished", source.summary, error=False)
        count = source.count()
        if count == 0:
            return None, None
        self._extend_trace(source, count)
        if snap.seek_version != self._seen["seek"]:
            index = snap.play_index
        elif snap.follow and source.live:
            index = count - 1  # the newest frame of the live run
            if snap.playing and source.finished:
                self.state.set_playing(False)
        elif snap.playing:
            index = self._index_after(source, self._frame_index, elapsed * snap.speed)
            if index >= count - 1:
                self.state.set_playing(False)
        else:
            index = self._frame_index
        index = int(np.clip(index, 0, count - 1))
        if index != self._frame_index or count != self._frame_count or changed:
            changed.add("frame")
        self._frame_index, self._frame_count = index, count
        self.state.advance(index)
        frame = source.frame(index)
        status = self._trace[index] if index < len(self._trace) else None
        return frame, status

    @staticmethod
    def _index_after(source: RunSource, index: int, dt_sim: float) -> int:
        frame = source.frame(max(index, 0))
        recording = source.recording()
        return recording.index_at(frame.t + dt_sim) if recording is not None else index

    def _extend_trace(self, source: RunSource, count: int) -> None:
        """Each new frame's status: the run's own, else estimated from the frame."""
        for i in range(len(self._trace), count):
            status = source.status(i)
            if status is None and self._tracker is not None:
                status = self._tracker.update(source.frame(i))
            if status is None:
                return
            self._trace.append(status)

    def _draw(self, view: View, changed: frozenset[str]) -> None:
        snap = view.snapshot
        if "shape" in changed:
            self.scene.show_shape(snap.control_points, snap.selected)
        if "fixtures" in changed:
            self.scene.show_layout(self._shown_layout, snap.clip)
        if "frame" in changed and view.frame is not None:
            if self.arms is not None:
                self.arms.show("leader", view.frame.q_leader)
                self.arms.show("follower", view.frame.q_follower)
            self.scene.show_cable(view.frame)
            if view.status is not None:
                self.scene.show_clip_states(view.status.seated)
        if ("source" in changed or "fixtures" in changed) and view.frame is None:
            self.scene.show_cable(None)
            self.scene.show_reasons()

    # --- requests --------------------------------------------------------------------------

    def _handle(self, request: Request) -> None:
        handlers = {
            "upload": self._upload,
            "example": self._example,
            "save": self._save,
            "load": self._load,
            "export": self._export,
            "start_run": self._start_run,
            "stop_run": self._stop_run,
        }
        handlers[request.kind](request)

    def _upload(self, request: Request) -> None:
        from core.shape.loaders import load_shape_bytes  # noqa: PLC0415

        points = load_shape_bytes(request.content, request.name, request.scale)
        self.state.set_shape(shape_edit.control_points_from_curve(points), f"upload:{request.name}")
        self.state.notify(
            "Shape loaded", f"{request.name}: {len(points)} points", False, request.client_id
        )

    def _example(self, request: Request) -> None:
        from core.shape.loaders import load_shape  # noqa: PLC0415

        path = EXAMPLES_DIR / Path(request.name).name
        points = load_shape(path, scale=0.001)
        self.state.set_shape(shape_edit.control_points_from_curve(points), f"example:{path.name}")

    def current_session(self) -> Session:
        """The session the state describes now (with the shown run's frames, if any)."""
        snap = self.state.snapshot()
        return Session(
            shape=snap.control_points,
            shape_source=snap.shape_source,
            params=snap.params,
            half_gripper=snap.half_gripper,
            layout=self.state.layout,
            cable=snap.cable,
            clip=snap.clip,
            recording=None if snap.source is None else snap.source.recording(),
            run_layout=None if snap.source is None else snap.source.layout,
        )

    def apply_session(self, session: Session, name: str = "session") -> None:
        """Restore a session: shape, parameters, settings and its recorded run."""
        self.state.load_settings(session.params, session.half_gripper, session.cable, session.clip)
        self.state.set_shape(session.shape, session.shape_source)
        self.state.set_playing(False)
        self.state.set_source(
            None
            if session.recording is None
            else ReplaySource(session.recording, name, session.run_layout)
        )

    def _save(self, request: Request) -> None:
        name = validate_name(request.name)
        path = self.store.save(name, self.current_session())
        self.session_panel.refresh_names(name)
        self.state.notify("Session saved", str(path), False, request.client_id)

    def _load(self, request: Request) -> None:
        name = validate_name(request.name)
        self.apply_session(self.store.load(name), name)
        self.state.notify("Session loaded", name, False, request.client_id)

    def _export(self, request: Request) -> None:
        layout = self.state.layout
        if layout is None:
            raise PlanningError("nothing to export: there is no layout yet")
        stem = validate_name(request.name or "layout")
        paths = export_layout(layout, self.store.root / "exports", stem)
        client = (
            self.server.get_clients().get(request.client_id)
            if request.client_id is not None
            else None
        )
        if client is not None:
            client.send_file_download(f"{stem}.csv", fixture_table_csv(layout).encode())
            client.send_file_download(f"{stem}.svg", drawing_bytes(layout, "svg"))
            client.send_file_download(f"{stem}.pdf", drawing_bytes(layout, "pdf"))
        self.state.notify("Exported", ", ".join(p.name for p in paths), False, request.client_id)

    def _start_run(self, request: Request) -> None:
        producer = self._producer(request.name, self.state.snapshot())
        source = LiveSource(producer, request.name, speed=self.state.speed)
        self.state.set_source(source)
        self.state.set_playing(True)

    def _producer(self, name: str, snap: Snapshot) -> FrameProducer:
        if name == ROUTING_RUN:
            config = self.route_run or RouteRunConfig.for_session(snap.cable, snap.clip)
            return ProcessProducer(routing_producer, (self._layout_with_fixtures(), config))
        if name in RUN_STRATEGIES:
            config = self.clip_run or ClipRunConfig.for_session(snap.cable, snap.clip)
            config = dataclasses.replace(config, strategy=RUN_STRATEGIES[name])
            return ProcessProducer(clip_fixing_producer, (config,))
        if name == SYNTHETIC_RUN:
            layout = self._layout_with_fixtures()
            return frames_producer(lambda: synthetic_frames(layout))
        raise PlanningError(f"unknown run {name!r}; available: {self.run_names}")

    def _layout_with_fixtures(self) -> Layout:
        layout = self.state.layout
        if layout is None or not layout.fixtures:
            raise PlanningError("this run needs a planned layout with at least one fixture")
        return layout

    def _stop_run(self, request: Request) -> None:
        source = self.state.source
        if source is not None:
            source.close()
        self.state.set_playing(False)

    # --- errors and notifications ----------------------------------------------------------

    def _guarded(self, client_id: int | None, what: str, fn, *args) -> None:
        try:
            fn(*args)
        except ClipwrightError as exc:
            self.state.notify(
                what.replace("_", " ").capitalize() + " failed", str(exc), client_id=client_id
            )
        except Exception as exc:  # noqa: BLE001 (a bug in one request must not stop the server)
            self._report(client_id, f"{what} failed", exc)

    def _report(self, client_id: int | None, title: str, exc: BaseException) -> None:
        traceback.print_exception(exc, file=sys.stderr)
        self.state.notify(title, f"{type(exc).__name__}: {exc}", client_id=client_id)

    def _flush_notices(self) -> None:
        clients = self.server.get_clients()
        for notice in self.state.take_notices():
            self.notice_log.append(notice)
            targets = (
                clients.values() if notice.client_id is None else [clients.get(notice.client_id)]
            )
            for client in targets:
                if client is None:
                    continue
                client.add_notification(
                    notice.title,
                    notice.body,
                    color="red" if notice.error else "green",
                    auto_close_seconds=None if notice.error else 4.0,
                )
