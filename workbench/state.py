"""The workbench's shared state: GUI callbacks write it, the main loop reads it and does the work.

viser runs callbacks in a thread pool, so every field is guarded by one lock, and callbacks only
record what the user asked for: an edited shape or parameter bumps a version counter, anything
heavier (parsing an upload, saving, loading, exporting, starting a run) is queued as a
:class:`Request`. The loop (:mod:`workbench.app`) wakes on :attr:`WorkbenchState.wake`, takes a
consistent :class:`Snapshot`, plans, edits the scene and shows notifications.
"""

from __future__ import annotations

import threading
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from core.errors import ClipwrightError, ParameterError, ShapeError
from core.planning.layout import Layout
from core.planning.params import PlanParams
from core.sim.cable import CableParams
from core.sim.clip import ClipParams
from core.tasks.route_params import routing_clip
from workbench import shape_edit
from workbench.run_source import RunSource
from workbench.session_store import cable_for_plan
from workbench.shape_history import ShapeHistory
from workbench.state_values import (
    CAMERA_PRESETS,
    EDIT_MODES,
    Change,
    Notice,
    Request,
    Snapshot,
)

__all__ = [
    "CAMERA_PRESETS",
    "EDIT_MODES",
    "Change",
    "Notice",
    "Request",
    "Snapshot",
    "WorkbenchState",
]


@dataclass
class WorkbenchState:
    """Everything the panels share; mutate only through the methods (they take the lock)."""

    control_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    shape_source: str = "drawn"
    shape_version: int = 0
    edit_mode: str = "add"
    selected: int | None = None
    params: PlanParams = field(default_factory=PlanParams)
    half_gripper: bool = False
    params_version: int = 0
    cable: CableParams = field(default_factory=CableParams)
    clip: ClipParams = field(default_factory=routing_clip)
    source: RunSource | None = None
    source_version: int = 0
    playing: bool = False
    #: The display follows a live run's newest frame (playing it, or running a Step).
    follow: bool = False
    speed: float = 1.0
    play_index: int = 0
    seek_version: int = 0
    #: Whether the Execution panel shows the overhead camera image of a live run.
    camera: bool = False
    #: The tab whose edit made the shape, and the parameters, what they are (errors go there).
    shape_client: int | None = None
    params_client: int | None = None
    camera_preset: str = "board"
    camera_version: int = 0
    # Written by the loop only; read by tests and the bench.
    layout: Layout | None = None
    layout_version: int = 0
    plan_error: str | None = None

    def __post_init__(self) -> None:
        self.lock = threading.RLock()
        self.wake = threading.Event()
        self._requests: deque[Request] = deque()
        self._notices: deque[Notice] = deque()
        self._history = ShapeHistory()
        self._drag_pushed = False

    # --- shape -----------------------------------------------------------------------------

    def click(self, xy: np.ndarray, client_id: int | None = None) -> None:
        """Apply a click on plane M at board ``xy`` [m] according to the edit mode."""
        with self.lock:
            try:
                self._click(np.asarray(xy, dtype=float), client_id)
            except ShapeError as exc:
                self.notify("Shape", str(exc), client_id=client_id)
        self.wake.set()

    def _click(self, xy: np.ndarray, client_id: int | None) -> None:
        pts = self.control_points
        mode = self.edit_mode
        if mode == "add":
            self._edit(shape_edit.add_point(pts, xy), client_id)
        elif mode == "insert":
            self._edit(shape_edit.insert_point(pts, xy), client_id)
        elif mode == "delete":
            hit = shape_edit.nearest_point(pts, xy)
            if hit is not None:
                self._edit(shape_edit.delete_point(pts, hit), client_id)
        elif self.selected is None:
            self.selected = shape_edit.nearest_point(pts, xy)
            self._drag_pushed = False
            self.shape_version += 1
        else:
            index, self.selected = self.selected, None
            self._edit(shape_edit.move_point(pts, index, xy), client_id, push=not self._drag_pushed)

    def move_selected(self, xy: np.ndarray, client_id: int | None = None) -> None:
        """Drag the selected control point to board ``xy`` [m] (transform-gizmo updates).

        The first move of a drag is one undo step; the others replace the points in place.
        """
        with self.lock:
            if self.selected is not None and self.selected < len(self.control_points):
                moved = shape_edit.move_point(self.control_points, self.selected, xy)
                self._edit(moved, client_id, push=not self._drag_pushed)
                self._drag_pushed = True
        self.wake.set()

    def set_shape(
        self, points: np.ndarray, source: str, client_id: int | None = None, undoable: bool = True
    ) -> None:
        """Replace the whole shape's control points (an upload, an example, a session, Clear)."""
        with self.lock:
            self.selected = None
            if undoable:
                self._history.push(self.control_points, self.shape_source)
            self._set_points(np.asarray(points, dtype=float).reshape(-1, 2))
            self.shape_source = source
            self.shape_client = client_id
        self.wake.set()

    def undo(self, client_id: int | None = None) -> bool:
        """Go back one shape edit; False if there is none."""
        return self._travel(self._history.undo, client_id)

    def redo(self, client_id: int | None = None) -> bool:
        """Redo the edit the last undo took back; False if there is none."""
        return self._travel(self._history.redo, client_id)

    def _travel(self, step, client_id: int | None) -> bool:
        with self.lock:
            restored = step(self.control_points, self.shape_source)
            if restored is None:
                return False
            self.selected = None
            self._set_points(restored[0])
            self.shape_source = restored[1]
            self.shape_client = client_id
        self.wake.set()
        return True

    def _edit(self, points: np.ndarray, client_id: int | None, push: bool = True) -> None:
        if push:
            self._history.push(self.control_points, self.shape_source)
        self._set_points(points)
        self.shape_client = client_id
        if self.shape_source != "drawn" and not self.shape_source.endswith(" (edited)"):
            self.shape_source += " (edited)"

    def set_edit_mode(self, mode: str) -> None:
        """Choose what a click does: ``add``, ``move`` or ``delete``."""
        if mode not in EDIT_MODES:
            raise ShapeError(f"edit mode must be one of {EDIT_MODES}, got {mode!r}")
        with self.lock:
            self.edit_mode = mode
            self.selected = None
            self.shape_version += 1
        self.wake.set()

    def _set_points(self, points: np.ndarray) -> None:
        points = np.array(points, dtype=float)
        points.setflags(write=False)
        self.control_points = points
        self.shape_version += 1

    # --- parameters ------------------------------------------------------------------------

    def set_params(self, client_id: int | None = None, **changes: object) -> None:
        """Change planner parameters; an invalid value is reported and leaves them as they were."""
        with self.lock:
            try:
                params = self.params.replace(**changes)
                self.cable = cable_for_plan(self.cable, params)
            except ClipwrightError as exc:
                self.notify("Fixtures", str(exc), client_id=client_id)
                return
            self.params = params
            self.params_version += 1
            self.params_client = client_id
        self.wake.set()

    def set_half_gripper(self, on: bool, client_id: int | None = None) -> None:
        """Switch the paper's 0.5 l_g option."""
        with self.lock:
            self.half_gripper = bool(on)
            self.params_version += 1
            self.params_client = client_id
        self.wake.set()

    def load_settings(
        self, params: PlanParams, half_gripper: bool, cable: CableParams, clip: ClipParams
    ) -> None:
        """Replace every planner parameter and setting at once (a loaded session)."""
        with self.lock:
            self.params, self.half_gripper = params, bool(half_gripper)
            self.cable, self.clip = cable, clip
            self.params_version += 1
        self.wake.set()

    def set_settings(
        self, cable: CableParams | None = None, clip: ClipParams | None = None
    ) -> None:
        """Replace the cable (its density and EI stay the planner's) and/or clip settings."""
        with self.lock:
            self.cable = cable_for_plan(cable or self.cable, self.params)
            self.clip = clip or self.clip
            self.params_version += 1
        self.wake.set()

    # --- runs and playback -----------------------------------------------------------------

    def set_source(self, source: RunSource | None) -> None:
        """Show ``source`` in the Execution panel (closing the previous one), from its start."""
        with self.lock:
            previous, self.source = self.source, source
            self.source_version += 1
            self.play_index = 0
            self.seek_version += 1
            self.follow = False
            if source is not None:
                source.set_camera(self.camera)
        if previous is not None and previous is not source:
            previous.close()
        self.wake.set()

    def set_playing(self, playing: bool) -> None:
        """Play or pause the run shown (a live run pauses its simulation too)."""
        with self.lock:
            self.playing = bool(playing)
            source = self.source
            if source is not None:
                source.set_paused(not playing)
                if playing and source.live and not source.finished:
                    self.follow = True
        self.wake.set()

    def set_speed(self, speed: float) -> None:
        """Playback speed relative to simulated time (> 0)."""
        with self.lock:
            self.speed = max(float(speed), 1e-3)
            if self.source is not None:
                self.source.set_speed(self.speed)
        self.wake.set()

    def set_camera(self, on: bool) -> None:
        """Show the overhead camera image of a live run, or stop (rendering it costs time)."""
        with self.lock:
            self.camera = bool(on)
            if self.source is not None:
                self.source.set_camera(self.camera)
        self.wake.set()

    def set_camera_preset(self, preset: str) -> None:
        """Choose the camera preset every tab shows (see :data:`CAMERA_PRESETS`)."""
        if preset not in CAMERA_PRESETS:
            raise ParameterError(f"camera preset must be one of {CAMERA_PRESETS}, got {preset!r}")
        with self.lock:
            self.camera_preset = preset
            self.camera_version += 1
        self.wake.set()

    def seek(self, index: int) -> None:
        """Show frame ``index`` of the run (the timeline slider)."""
        with self.lock:
            self.play_index = max(int(index), 0)
            self.seek_version += 1
            self.follow = False
        self.wake.set()

    def step_primitive(self, forward: bool = True) -> None:
        """Go to the next (or previous) manipulation primitive of the run, then pause.

        On a live run, stepping forward from its newest frame runs the simulation to the end of
        the current primitive (the display follows it); anywhere else it jumps between the
        primitives already recorded.
        """
        with self.lock:
            self.playing = False
            source = self.source
            if source is None:
                return
            at_newest = self.follow or self.play_index >= source.count() - 1
            if forward and source.live and not source.finished and at_newest:
                self.follow = True
                source.run_to_next_primitive()
            else:
                source.set_paused(True)
                self.play_index = source.step_primitive(self.play_index, forward)
                self.seek_version += 1
                self.follow = False
        self.wake.set()

    def advance(self, index: int) -> None:
        """The loop moved playback on to ``index`` (no seek: other tabs just follow)."""
        with self.lock:
            self.play_index = index

    # --- requests and notices --------------------------------------------------------------

    def request(self, request: Request) -> None:
        """Queue work for the loop."""
        with self.lock:
            self._requests.append(request)
        self.wake.set()

    def has_requests(self) -> bool:
        """Whether requests wait for the loop."""
        with self.lock:
            return bool(self._requests)

    def take_requests(self) -> list[Request]:
        """Remove and return every queued request, oldest first."""
        with self.lock:
            out = list(self._requests)
            self._requests.clear()
        return out

    def notify(
        self, title: str, body: str, error: bool = True, client_id: int | None = None
    ) -> None:
        """Queue a notification for one tab or all."""
        with self.lock:
            self._notices.append(Notice(title, body, error, client_id))
        self.wake.set()

    def take_notices(self) -> list[Notice]:
        """Remove and return every queued notification, oldest first."""
        with self.lock:
            out = list(self._notices)
            self._notices.clear()
        return out

    def set_layout(self, layout: Layout | None, error: str | None = None) -> None:
        """The loop's planning result (or the error that prevented one)."""
        with self.lock:
            self.layout = layout
            self.plan_error = error
            self.layout_version += 1

    def snapshot(self) -> Snapshot:
        """A consistent copy of the inputs of one loop tick."""
        with self.lock:
            return Snapshot(
                control_points=self.control_points,
                shape_source=self.shape_source,
                shape_version=self.shape_version,
                edit_mode=self.edit_mode,
                selected=self.selected,
                params=self.params,
                half_gripper=self.half_gripper,
                params_version=self.params_version,
                cable=self.cable,
                clip=self.clip,
                source=self.source,
                source_version=self.source_version,
                playing=self.playing,
                follow=self.follow,
                speed=self.speed,
                play_index=self.play_index,
                seek_version=self.seek_version,
                camera=self.camera,
                shape_client=self.shape_client,
                params_client=self.params_client,
                can_undo=self._history.can_undo,
                can_redo=self._history.can_redo,
                camera_preset=self.camera_preset,
                camera_version=self.camera_version,
            )
