"""What the loop does with each queued :class:`~workbench.state.Request`.

Parsing an upload, reading an example, a session or a recording, and writing a session are
jobs (:mod:`workbench.jobs`, slot ``input``; a newer one supersedes an older one), and so is
rendering the board drawing (slot ``export``: seconds of DXF and PDF work): the work runs on the
worker thread and returns a function the loop then applies, so the shared state is only written
from the loop. Starting and stopping a run are quick and stay on the loop.
Every failure is reported once, to the tab that asked, by the loop (:mod:`workbench.app`).
"""

from __future__ import annotations

import dataclasses
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from core.errors import PlanningError, SessionError
from core.planning.layout import Layout
from workbench import shape_edit
from workbench.clip_run import RUN_STRATEGIES, ClipRunConfig, clip_fixing_producer
from workbench.export import export_layout
from workbench.jobs import Job
from workbench.live_source import LiveSource
from workbench.panels.shape import EXAMPLES_DIR
from workbench.process_run import ProcessProducer
from workbench.recording import Recording
from workbench.route_run import ROUTING_RUN, RouteRunConfig, routing_producer
from workbench.run_source import FrameProducer, ReplaySource, frames_producer
from workbench.session_store import Session, validate_name
from workbench.state import Request, Snapshot
from workbench.synthetic_run import synthetic_frames

if TYPE_CHECKING:
    from workbench.app import Workbench

SYNTHETIC_RUN = "synthetic clip fixing (kinematic, no physics)"
#: Request kinds done as jobs, with the title their notifications carry.
JOB_TITLES = {
    "upload": "Upload",
    "example": "Example",
    "load": "Load session",
    "save": "Save session",
    "open_recording": "Open recording",
    "export": "Export",
}


class RequestHandler:
    """Handles the workbench's requests (see the module docstring)."""

    def __init__(self, bench: Workbench) -> None:
        self._bench = bench
        self.state = bench.state

    def handle(self, request: Request) -> None:
        """Do ``request`` now, or queue its job."""
        if request.kind in JOB_TITLES:
            work = getattr(self, f"_{request.kind}")(request)
            title = JOB_TITLES[request.kind]
            slot = "export" if request.kind == "export" else "input"
            self._bench.jobs.submit(Job(slot, title, work, _call, request.client_id))
            return
        {
            "start_run": self._start_run,
            "stop_run": self._stop_run,
        }[request.kind](request)

    # --- jobs: each returns the work, which returns what the loop applies -----------------

    def _upload(self, request: Request) -> Callable[[], Callable[[], None]]:
        def work() -> Callable[[], None]:
            from core.shape.loaders import load_shape_bytes  # noqa: PLC0415 (heavy; first use)

            points = load_shape_bytes(request.content, request.name, request.scale)
            control = shape_edit.control_points_from_curve(points)
            return lambda: self._shape_loaded(request, control, f"upload:{request.name}", points)

        return work

    def _example(self, request: Request) -> Callable[[], Callable[[], None]]:
        def work() -> Callable[[], None]:
            from core.shape.loaders import load_shape  # noqa: PLC0415 (heavy; first use)

            path = EXAMPLES_DIR / Path(request.name).name
            points = load_shape(path, scale=0.001)
            control = shape_edit.control_points_from_curve(points)
            return lambda: self._shape_loaded(request, control, f"example:{path.name}", points)

        return work

    def _shape_loaded(self, request: Request, control, source: str, points) -> None:
        self.state.set_shape(control, source, client_id=request.client_id)
        self.state.notify(
            "Shape loaded", f"{request.name}: {len(points)} points", False, request.client_id
        )

    def _load(self, request: Request) -> Callable[[], Callable[[], None]]:
        name = validate_name(request.name)
        store = self._bench.store

        def work() -> Callable[[], None]:
            session = store.load(name)

            def apply() -> None:
                self._bench.apply_session(session, name, request.client_id)
                self.state.notify("Session loaded", name, False, request.client_id)

            return apply

        return work

    def _save(self, request: Request) -> Callable[[], Callable[[], None]]:
        name = validate_name(request.name)
        store = self._bench.store
        if not request.overwrite and name in store.names():
            raise NeedsConfirmation(name)
        session = self._bench.current_session()

        def work() -> Callable[[], None]:
            path = store.save(name, session)

            def apply() -> None:
                self._bench.session_panel.refresh_names(name)
                partial = " (a partial run: it was still going)" if session.partial_run else ""
                self.state.notify("Session saved", f"{path}{partial}", False, request.client_id)

            return apply

        return work

    def _open_recording(self, request: Request) -> Callable[[], Callable[[], None]]:
        def work() -> Callable[[], None]:
            recording = load_recording_bytes(request.content, request.name)

            def apply() -> None:
                self.state.set_playing(False)
                self.state.set_source(ReplaySource(recording, Path(request.name).stem))
                self.state.notify(
                    "Recording opened",
                    f"{request.name}: {len(recording)} frames, {recording.duration:.1f} s",
                    False,
                    request.client_id,
                )

            return apply

        return work

    def _export(self, request: Request) -> Callable[[], Callable[[], None]]:
        layout = self.state.layout
        if layout is None:
            raise PlanningError("nothing to export: there is no layout yet")
        stem = validate_name(request.name or "layout")
        snap = self.state.snapshot()  # the session's cable and clip, as the cell would build
        folder = self._bench.store.root / "exports"

        def work() -> Callable[[], None]:
            paths = export_layout(layout, folder, stem, cable=snap.cable, clip=snap.clip)
            # The downloads are the files just written (the export's last render is reused).
            downloads = tuple((p.name, p.read_bytes()) for p in (paths.fixtures, paths.svg,
                                                                  paths.pdf))

            def apply() -> None:
                clients = self._bench.server.get_clients()
                client = clients.get(request.client_id) if request.client_id is not None else None
                for name, content in downloads if client is not None else ():
                    client.send_file_download(name, content)
                names = ", ".join(p.name for p in paths)
                self.state.notify("Exported", names, False, request.client_id)

            return apply

        return work

    # --- quick requests, on the loop --------------------------------------------------------

    def _start_run(self, request: Request) -> None:
        producer = self._producer(request.name, self.state.snapshot())
        source = LiveSource(producer, request.name, speed=self.state.speed)
        self.state.set_source(source)
        self.state.set_playing(True)

    def _producer(self, name: str, snap: Snapshot) -> FrameProducer:
        bench = self._bench
        if name == ROUTING_RUN:
            config = bench.route_run or RouteRunConfig.for_session(snap.cable, snap.clip)
            return ProcessProducer(routing_producer, (self._layout_with_fixtures(), config))
        if name in RUN_STRATEGIES:
            config = bench.clip_run or ClipRunConfig.for_session(snap.cable, snap.clip)
            config = dataclasses.replace(config, strategy=RUN_STRATEGIES[name])
            return ProcessProducer(clip_fixing_producer, (config,))
        if name == SYNTHETIC_RUN:
            layout = self._layout_with_fixtures()
            return frames_producer(lambda: synthetic_frames(layout))
        raise PlanningError(f"unknown run {name!r}; available: {bench.run_names}")

    def _layout_with_fixtures(self) -> Layout:
        layout = self.state.layout
        if layout is None or not layout.fixtures:
            raise PlanningError("this run needs a planned layout with at least one fixture")
        return layout

    def _stop_run(self, request: Request) -> None:
        self.state.set_playing(False)
        source = self.state.source
        if source is not None:
            source.close()


class NeedsConfirmation(Exception):  # noqa: N818 (a signal to ask the user, not an error)
    """A save would overwrite session ``name``: the tab is asked first."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.name = name


def _call(apply: Callable[[], None]) -> None:
    """Apply a job's result: the function its work returned."""
    apply()


def load_recording_bytes(content: bytes, name: str) -> Recording:
    """A recording npz (``clipwright route --record``) from uploaded bytes.

    Raises:
        SessionError: Not an npz, or not a recording (the loader's message).
    """
    if not name.lower().endswith(".npz"):
        raise SessionError(f"{name}: a recording is an .npz file (clipwright route --record)")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "recording.npz"
        path.write_bytes(content)
        return Recording.load(path)


def session_for(bench: Workbench) -> Session:
    """The session the workbench's state describes now (with the shown run's frames)."""
    snap = bench.state.snapshot()
    source = snap.source  # a live run still going is saved as a partial run (read before frames)
    partial = source is not None and source.live and not source.finished
    return Session(
        shape=snap.control_points,
        shape_source=snap.shape_source,
        params=snap.params,
        half_gripper=snap.half_gripper,
        layout=bench.state.layout,
        cable=snap.cable,
        clip=snap.clip,
        recording=None if snap.source is None else snap.source.recording(),
        run_layout=None if snap.source is None else snap.source.layout,
        partial_run=partial,
    )
