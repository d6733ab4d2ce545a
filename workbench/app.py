"""The workbench server: a viser server, the shared state, the four panels and the main loop.

GUI callbacks run in viser's thread pool and only write :class:`~workbench.state.WorkbenchState`.
The loop (:meth:`Workbench.tick`, ~60 Hz or at once when woken) applies finished jobs, handles
queued requests, submits a replan when the shape or a parameter changed, moves playback on, and
edits the scene and the panels inside one ``server.atomic()`` block per tick. Planning and the
heavy requests run on :class:`~workbench.jobs.Jobs`' worker thread, so the loop keeps
answering. Each tick marks what it saw as handled *before* doing any work, so an error (of any
type) is reported once, to the tab that caused it, and never again on the next tick.
"""

from __future__ import annotations

import os
import sys
import threading
import time
import traceback
from collections import deque

from core.errors import ClipwrightError
from core.planning.layout import Layout
from workbench import security, shape_edit
from workbench.board import board_centre
from workbench.camera_presets import CameraPresets
from workbench.clip_run import CLIP_FIXING_RUN, MOTION_ONLY_RUN, ClipRunConfig
from workbench.jobs import Finished, Job, Jobs
from workbench.notices import readable, show
from workbench.panels.base import PLOT_WINDOW, View
from workbench.panels.execution import ExecutionPanel
from workbench.panels.fixtures import FixturesPanel
from workbench.panels.session import SessionPanel
from workbench.panels.shape import MAX_UPLOAD_BYTES, ShapePanel
from workbench.playback import Playback
from workbench.recording import Recording
from workbench.request_handler import (
    SYNTHETIC_RUN,
    NeedsConfirmation,
    RequestHandler,
    session_for,
)
from workbench.robots import ArmsDisplay, MeshDetail
from workbench.route_run import ROUTING_RUN, RouteRunConfig
from workbench.run_source import ReplaySource
from workbench.scene_view import SceneView
from workbench.session_store import Session, SessionStore, load_session_file
from workbench.state import Change, Notice, Request, Snapshot, WorkbenchState
from workbench.upload_limit import limit_uploads

__all__ = ["SYNTHETIC_RUN", "Workbench"]

TICK_S = 1.0 / 60.0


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
        replay: A recording npz (``clipwright route --record``) to show from the start.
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
        replay: str | os.PathLike | None = None,
    ) -> None:
        # Read first: a bad recording is an error before any server is started.
        recording = None if replay is None else Recording.load(replay)
        # Only the page's own origin connects (off loopback, with self.access.token).
        self.server, self.access = security.guarded_server(host, port, label="Clipwright")
        self.state = WorkbenchState()
        limit_uploads(self.server, MAX_UPLOAD_BYTES,
                      lambda client, text: self.state.notify("Upload refused", text, True, client))
        self.store = SessionStore(sessions_dir)
        self.jobs = Jobs(self.state.wake)
        self.scene = SceneView(self.server)
        self.arms = None if arm_detail is None else ArmsDisplay(self.server, arm_detail)
        self.cameras = CameraPresets(self.server, board_centre())
        self.clip_run = clip_run
        self.route_run = route_run
        self.run_names = [ROUTING_RUN, CLIP_FIXING_RUN, MOTION_ONLY_RUN, SYNTHETIC_RUN]
        self._build_panels()
        self.requests = RequestHandler(self)
        self.playback = Playback(self.state)
        self._seen: dict[str, int] = dict.fromkeys(("shape", "params", "layout", "source",
                                                    "camera"), -1)
        self._shown_layout: Layout | None = None
        self._plan_shown_over_run = False
        self._last_internal_error = ""
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        #: perf_counter() when a new layout, shape, frame had last reached the scene (benches).
        self.layout_shown_at = 0.0
        self.shape_shown_at = 0.0
        self.frames_shown = 0
        #: The latest notifications shown (for logs and tests).
        self.notice_log: deque[Notice] = deque(maxlen=100)
        if session is not None:
            self.apply_session(load_session_file(session))
        if recording is not None:
            self.state.set_source(ReplaySource(recording, os.path.basename(replay)))

    def _build_panels(self) -> None:
        """The four panels, top to bottom: shape, fixtures, execution, session."""
        self.shape_panel = ShapePanel(self.server, self.state)
        self.fixtures_panel = FixturesPanel(self.server, self.state)
        self.execution_panel = ExecutionPanel(self.server, self.state, self.run_names)
        self.session_panel = SessionPanel(self.server, self.state, self.store)
        self._panels = (self.shape_panel, self.fixtures_panel, self.execution_panel,
                        self.session_panel)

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
        return f"http://{shown}:{self.port}{self.access.url_suffix}"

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

    def settle(self, timeout_s: float = 30.0) -> None:
        """Tick (or, with the loop running, wait) until no job and no request is left (tests).

        Raises:
            TimeoutError: Still busy after ``timeout_s``.
        """
        deadline = time.monotonic() + timeout_s
        while True:
            if self._thread is None:
                self.tick()
            else:
                time.sleep(0.01)
            snap = self.state.snapshot()
            seen = (
                snap.shape_version == self._seen["shape"]
                and snap.params_version == self._seen["params"]
            )
            if seen and self.jobs.idle() and not self.state.has_requests():
                if self._thread is None:
                    self.tick()  # show what the last job produced
                return
            if time.monotonic() > deadline:
                raise TimeoutError(f"the workbench was still busy after {timeout_s:g} s")
            if self._thread is None:
                time.sleep(0.002)

    def stop(self) -> None:
        """Stop the loop, the worker, any live run and the server."""
        self._stop.set()
        self.state.wake.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        self.jobs.close()
        source = self.state.source
        if source is not None:
            source.close()
            source.join()
        self.server.stop()

    # --- the loop --------------------------------------------------------------------------

    def tick(self) -> None:
        """One loop iteration; never raises (errors become notifications, once)."""
        try:
            for done in self.jobs.finished():
                self._apply(done)
            for request in self.state.take_requests():
                self._guarded(request, self.requests.handle)
            slow = self.jobs.overdue()
            if slow is not None:
                self.state.notify(
                    f"{slow.title} is slow",
                    f"still working after {self.jobs.budget_s:g} s; a newer change replaces it",
                    client_id=slow.client_id,
                )
            self._update()
            self._last_internal_error = ""
        except Exception as exc:  # noqa: BLE001 (the loop must survive anything)
            self._report_internal(exc)
        self._flush_notices()

    def _update(self) -> None:
        snap = self.state.snapshot()
        changed = self._mark_seen(snap)
        if changed & (Change.SHAPE | Change.PARAMS) and snap.shape_version >= 0:
            self._submit_plan(snap, changed)
        changed |= self._choose_fixtures(snap, changed)
        if changed & (Change.SOURCE | Change.FIXTURES):
            self.playback.reset(self._shown_layout, snap.clip)
        frame, status, moved = self.playback.advance(snap)
        if frame is not None and (moved or changed & (Change.SOURCE | Change.FIXTURES)):
            changed |= Change.FRAME
        view = self._view(snap, frame, status)
        with self.server.atomic():
            self._draw(view, changed)
            for panel in self._panels:
                panel.sync(view, changed)
        if changed & Change.SHAPE:
            self.shape_shown_at = time.perf_counter()
        if changed & Change.LAYOUT:
            self.layout_shown_at = time.perf_counter()
        if changed & Change.FRAME:
            self.frames_shown += 1

    def _choose_fixtures(self, snap: Snapshot, changed: Change) -> Change:
        """Which layout's fixtures to show; Change.FIXTURES if that changed."""
        if changed & Change.SOURCE:
            self.playback.rewind()
            self._plan_shown_over_run = False
        elif changed & Change.LAYOUT:
            # A run on its own cell (the clip-fixing run) shows that cell's fixtures, until the
            # planned layout changes: then the plan is what the user is looking at.
            self._plan_shown_over_run = True
        run_layout = snap.source.layout if snap.source is not None else None
        if self._plan_shown_over_run:
            run_layout = None
        shown = run_layout if run_layout is not None else self.state.layout
        if shown is not self._shown_layout or changed & Change.LAYOUT:
            self._shown_layout = shown
            return Change.FIXTURES
        return Change.NONE

    def _mark_seen(self, snap: Snapshot) -> Change:
        """What changed since the last tick; recorded as seen at once, before any work."""
        versions = {
            "shape": (snap.shape_version, Change.SHAPE),
            "params": (snap.params_version, Change.PARAMS),
            "layout": (self.state.layout_version, Change.LAYOUT),
            "source": (snap.source_version, Change.SOURCE),
            "camera": (snap.camera_version, Change.CAMERA),
        }
        changed = Change.NONE
        for key, (version, flag) in versions.items():
            if version != self._seen[key]:
                self._seen[key] = version
                changed |= flag
        return changed

    def _view(self, snap: Snapshot, frame, status) -> View:
        end = max(self.playback.index, 0) + 1
        image_version, image = snap.source.image() if snap.source is not None else (0, None)
        return View(
            snapshot=snap,
            layout=self.state.layout,
            plan_error=self.state.plan_error,
            frame=frame,
            frame_index=max(self.playback.index, 0),
            frame_count=self.playback.count,
            status=status,
            trace=tuple(self.playback.trace[max(0, end - PLOT_WINDOW) : end]),
            image=image,
            image_version=image_version,
            shown_layout=self._shown_layout,
        )

    def _submit_plan(self, snap: Snapshot, changed: Change) -> None:
        """Replan on the worker; the newest shape and parameters supersede any older plan."""
        client = snap.shape_client if changed & Change.SHAPE else snap.params_client

        def work() -> Layout | None:
            from core.planning.planner import plan_fixtures  # noqa: PLC0415 (heavy; first use)

            curve = shape_edit.spline_through(snap.control_points)
            if len(curve) < 3:
                return None
            # Inside the job: an invalid combination (0.5 l_g of the least gripper) is a
            # planning error for the tab, not a fault of the loop.
            return plan_fixtures(curve, snap.planner_params)

        self.jobs.submit(Job("plan", "Planning", work, self.state.set_layout, client))

    def _apply(self, done: Finished) -> None:
        """A finished job: its result applied, or its error reported once to its tab."""
        job = done.job
        if done.error is None:
            self._guarded_call(job.title, job.client_id, job.apply, done.result)
            return
        if job.slot == "plan":
            message = readable(done.error)
            previous = self.state.plan_error
            self.state.set_layout(None, message)
            if message != previous:  # the same failure again (another slider step) is known
                self._notify_error("Planning failed", done.error, job.client_id)
            return
        self._notify_error(f"{job.title} failed", done.error, job.client_id)

    def _draw(self, view: View, changed: Change) -> None:
        snap = view.snapshot
        if changed & Change.SHAPE:
            self.scene.show_shape(snap.control_points, snap.selected)
        if changed & Change.FIXTURES:
            self.scene.show_layout(self._shown_layout, snap.clip)
        if changed & Change.FRAME and view.frame is not None:
            if self.arms is not None:
                self.arms.show("leader", view.frame.q_leader)
                self.arms.show("follower", view.frame.q_follower)
            self.scene.show_cable(view.frame)
            if view.status is not None:
                self.scene.show_clip_states(view.status.seated)
        if changed & (Change.SOURCE | Change.FIXTURES) and view.frame is None:
            self.scene.show_cable(None)
            self.scene.show_reasons()
        self.cameras.sync(snap.camera_preset, changed, self.arms, view.frame is not None)

    # --- sessions ----------------------------------------------------------------------------

    def current_session(self) -> Session:
        """The session the state describes now (with the shown run's frames, if any)."""
        return session_for(self)

    def apply_session(
        self, session: Session, name: str = "session", client_id: int | None = None
    ) -> None:
        """Restore a session: shape, parameters, settings and its recorded run."""
        self.state.load_settings(session.params, session.half_gripper, session.cable, session.clip)
        self.state.set_shape(session.shape, session.shape_source, client_id=client_id)
        self.state.set_playing(False)
        self.state.set_source(
            None
            if session.recording is None
            else ReplaySource(session.recording, name, session.run_layout)
        )

    # --- errors and notifications ----------------------------------------------------------

    def _guarded(self, request: Request, handle) -> None:
        title = request.kind.replace("_", " ").capitalize()
        try:
            handle(request)
        except NeedsConfirmation as ask:
            self.session_panel.confirm_overwrite(request, ask.name)
        except Exception as exc:  # noqa: BLE001 (a bug in one request must not stop the server)
            self._notify_error(f"{title} failed", exc, request.client_id)

    def _guarded_call(self, title: str, client_id: int | None, fn, *args) -> None:
        try:
            fn(*args)
        except Exception as exc:  # noqa: BLE001 (reported once to the tab that asked)
            self._notify_error(f"{title} failed", exc, client_id)

    def _notify_error(self, title: str, exc: BaseException, client_id: int | None) -> None:
        if not isinstance(exc, ClipwrightError):
            traceback.print_exception(exc, file=sys.stderr)
        self.state.notify(title, readable(exc), client_id=client_id)

    def _report_internal(self, exc: BaseException) -> None:
        """A fault of the loop itself: printed and shown once, not again while it repeats."""
        message = f"{type(exc).__name__}: {exc}"
        if message == self._last_internal_error:
            return
        self._last_internal_error = message
        traceback.print_exception(exc, file=sys.stderr)
        self.state.notify("Workbench fault (the server keeps running)", message)

    def _flush_notices(self) -> None:
        for notice in self.state.take_notices():
            self.notice_log.append(notice)
            show(self.server, notice)
