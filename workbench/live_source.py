"""A run produced in a background thread while it is shown (the Execution panel's live runs).

The producer (a :data:`~workbench.run_source.FrameProducer`) pushes each frame through
:meth:`LiveSource.emit` (with the skill's own status, if it has one) and says where one
manipulation primitive ends with :meth:`LiveSource.primitive_done`. The source keeps every
frame, so the run can be scrubbed, stepped and saved as a recording afterwards; it paces the
producer to simulated time times the playback speed, pauses it inside :meth:`~LiveSource.emit`,
and pauses it at the next primitive boundary after a Step (:attr:`LiveSource.stepping` says a
Step is under way, :attr:`LiveSource.held_at_boundary` that it arrived). A producer may also
publish the layout its cell was built from, what it is doing before its first frame, the run's
events as they happen, and a camera image. :meth:`LiveSource.close` stops it for good: the run
then reads as stopped, and no later pause can hold the producer's thread.
"""

from __future__ import annotations

import threading
import time

import numpy as np

from core import validate
from core.errors import SimulationError
from core.planning.layout import Layout
from workbench.recording import Frame, Recording
from workbench.run_source import (
    CAMERA_PERIOD_S,
    FrameProducer,
    ProducerFailed,
    RunSource,
    RunStopped,
)
from workbench.status_trace import StatusSample

#: Events of a run kept for the event log.
MAX_EVENTS = 500


class LiveSource(RunSource):
    """A run produced in a background thread while it is shown (see the module docstring).

    Args:
        producer: Called once, in the run's thread, with this source as its :class:`RunControl`.
        name: Label shown in the panel.
        speed: Initial pace, simulated seconds per wall second.
        paced: Sleep to keep simulated time at ``speed`` times wall time (False: run flat out).
        start_paused: Wait after the first frame until resumed (e.g. to step from the start).
        camera: Ask for camera images from the start.
    """

    live = True

    def __init__(
        self,
        producer: FrameProducer,
        name: str,
        *,
        speed: float = 1.0,
        paced: bool = True,
        start_paused: bool = False,
        camera: bool = False,
    ) -> None:
        super().__init__(name)
        self._producer = producer
        self._frames: list[Frame] = []
        self._statuses: list[StatusSample | None] = []
        self._starts: list[int] = []  # indices where a new node begins
        self._recording: Recording | None = None  # the stacked frames, once finished
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._running = threading.Event()
        if not start_paused:
            self._running.set()
        self._step_requested = False
        self._speed = validate.positive("speed", speed)
        self._paced = paced
        self._camera = camera
        self._camera_at = -np.inf
        self._image: np.ndarray | None = None
        self._image_version = 0
        self._layout: Layout | None = None
        self._phase = "starting"
        self._summary = ""
        self._events: list[dict] = []
        self._error: str | None = None
        self._done = False
        self._stopped = False
        self._held = False
        self._started_at = time.perf_counter()
        self._ended_at: float | None = None
        # Pace anchor (wall, sim) and the producer's own speed: sim time over busy wall time.
        self._anchor: tuple[float, float] | None = None
        self._busy_wall_s = 0.0
        self._busy_sim_s = 0.0
        self._left_emit_at: float | None = None
        self._thread = threading.Thread(target=self._run, name=f"run-{name}", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            self._producer(self)
        except RunStopped:
            pass
        except ProducerFailed as exc:
            self._error = str(exc)
        except Exception as exc:  # noqa: BLE001 (any fault ends the run, never the server)
            self._error = f"{type(exc).__name__}: {exc}"
        finally:
            self._done = True
            self._phase = ""
            self._ended_at = time.perf_counter()

    # --- the producer's side (RunControl) --------------------------------------------------

    def emit(self, frame: Frame, status: StatusSample | None = None) -> None:
        """Store ``frame``, then wait while paused or ahead of the pace.

        Raises:
            RunStopped: The source was closed; the producer should let it propagate.
            SimulationError: ``frame`` is not later than the previous one (a recording's
                times must increase).
        """
        now = time.perf_counter()
        with self._lock:
            previous = self._frames[-1] if self._frames else None
            if previous is not None and frame.t <= previous.t:
                raise SimulationError(
                    f"frame at t = {frame.t:.6f} s does not come after the previous one "
                    f"at t = {previous.t:.6f} s"
                )
            if previous is None or frame.node != previous.node:
                self._starts.append(len(self._frames))
            self._frames.append(frame)
            self._statuses.append(status)
        if previous is not None and self._left_emit_at is not None:
            self._busy_wall_s += now - self._left_emit_at
            self._busy_sim_s += frame.t - previous.t
        self._phase = ""
        self._wait_running()
        if self._paced:
            if self._anchor is None:
                self._anchor = (time.perf_counter(), frame.t)
            wall0, sim0 = self._anchor
            ahead = (frame.t - sim0) / self._speed - (time.perf_counter() - wall0)
            if ahead > 0:
                self._stop.wait(ahead)
        self._check_stopped()
        self._left_emit_at = time.perf_counter()

    def primitive_done(self) -> None:
        """Pause here if a Step asked to run to the end of this primitive."""
        if self._step_requested and not self._stop.is_set():
            self._step_requested = False
            self._held = True
            self._running.clear()
        self._wait_running()
        self._left_emit_at = time.perf_counter()

    def publish_event(self, event: dict) -> None:
        """Append one of the run's events to its log (the oldest go beyond MAX_EVENTS)."""
        with self._lock:
            self._events.append(dict(event))
            del self._events[:-MAX_EVENTS]

    def should_stop(self) -> bool:
        """Whether :meth:`close` was called."""
        return self._stop.is_set()

    def publish_layout(self, layout: Layout) -> None:
        """Show ``layout``'s fixtures while this run is on display."""
        self._layout = layout

    def publish_phase(self, text: str) -> None:
        """What the run is doing now."""
        self._phase = str(text)

    def publish_summary(self, text: str) -> None:
        """The outcome of the run."""
        self._summary = str(text)

    def camera_due(self) -> bool:
        """Camera on, and the last image at least :data:`CAMERA_PERIOD_S` old."""
        return self._camera and time.perf_counter() - self._camera_at >= CAMERA_PERIOD_S

    def publish_image(self, image: np.ndarray) -> None:
        """Keep ``image`` (H, W, 3) uint8 as the latest camera image."""
        picture = np.ascontiguousarray(image, dtype=np.uint8)
        with self._lock:
            self._image = picture
            self._image_version += 1
        self._camera_at = time.perf_counter()

    def _wait_running(self) -> None:
        while not self._running.is_set() and not self._stop.is_set():
            self._running.wait(0.1)
            self._anchor = None  # re-anchor the pace after a pause
        self._held = False
        self._check_stopped()

    def _check_stopped(self) -> None:
        if self._stop.is_set():
            raise RunStopped

    # --- the reader's side -----------------------------------------------------------------

    def count(self) -> int:
        """Frames produced so far."""
        with self._lock:
            return len(self._frames)

    def frame(self, index: int) -> Frame:
        """Frame ``index`` (clamped); raises IndexError before the first frame."""
        with self._lock:
            if not self._frames:
                raise IndexError("the run has produced no frame yet")
            return self._frames[int(np.clip(index, 0, len(self._frames) - 1))]

    def primitive_starts(self) -> np.ndarray:
        """Where a new node began, kept as the frames came (no stacking).  # (P,)."""
        with self._lock:
            return np.array(self._starts, dtype=int)

    def status(self, index: int) -> StatusSample | None:
        """The status the producer reported with frame ``index`` (clamped), if any."""
        with self._lock:
            if not self._statuses:
                return None
            return self._statuses[int(np.clip(index, 0, len(self._statuses) - 1))]

    def recording(self) -> Recording | None:
        """Every frame so far, stacked (stacked once only when the run has finished)."""
        done = self._done
        with self._lock:
            if self._recording is not None:
                return self._recording
            frames = list(self._frames)
        recording = Recording.from_frames(frames) if frames else None
        if done:
            with self._lock:
                self._recording = recording
        return recording

    def image(self) -> tuple[int, np.ndarray | None]:
        """The latest camera image and its version (0 before the first)."""
        with self._lock:
            return self._image_version, self._image

    @property
    def layout(self) -> Layout | None:
        """The layout the producer published, if any."""
        return self._layout

    @property
    def phase(self) -> str:
        """What the producer last said it was doing (cleared by each frame)."""
        return self._phase

    @property
    def summary(self) -> str:
        """The outcome the producer reported (empty until it does)."""
        return self._summary

    @property
    def finished(self) -> bool:
        """The producer is exhausted, failed or was stopped."""
        return self._done

    @property
    def error(self) -> str | None:
        """The exception that ended the run, as text."""
        return self._error

    @property
    def paused(self) -> bool:
        """Whether the producer is held (paused, or stopped at a primitive's end)."""
        return not self._running.is_set()

    @property
    def real_time_factor(self) -> float | None:
        """Simulated time over the wall time the producer spent between frames."""
        if self._busy_wall_s <= 0.0:
            return None
        return self._busy_sim_s / self._busy_wall_s

    def events(self) -> tuple[dict, ...]:
        """The events the producer published, oldest first."""
        with self._lock:
            return tuple(self._events)

    @property
    def stopped(self) -> bool:
        """:meth:`close` ended the run before the producer did."""
        return self._stopped

    @property
    def stepping(self) -> bool:
        """A Step asked to run to the next primitive boundary and it has not arrived yet."""
        return self._step_requested and not self._done

    @property
    def held_at_boundary(self) -> bool:
        """The producer waits at a primitive boundary after a Step."""
        return self._held and not self._done

    @property
    def wall_time_s(self) -> float:
        """Wall time from the start to now, or to the run's end."""
        end = self._ended_at if self._ended_at is not None else time.perf_counter()
        return end - self._started_at

    def set_paused(self, paused: bool) -> None:
        """Pause or resume the producing thread (no effect once the run was closed)."""
        if self._stop.is_set():
            return
        if paused:
            self._running.clear()
        else:
            self._step_requested = False
            self._running.set()

    def set_speed(self, speed: float) -> None:
        """Simulated seconds per wall second."""
        self._speed = max(float(speed), 1e-3)
        self._anchor = None

    def set_camera(self, on: bool) -> None:
        """Ask the producer for camera images (throttled) or stop asking."""
        self._camera = bool(on)

    def run_to_next_primitive(self) -> None:
        """Resume until the producer reports the end of the current primitive, then pause."""
        if self._stop.is_set():
            return
        self._held = False
        self._step_requested = True
        self._running.set()

    def close(self) -> None:
        """Ask the run to stop; it ends at its next frame or primitive boundary (no wait)."""
        if not self._done:
            self._stopped = True
        self._stop.set()
        self._running.set()

    def join(self, timeout_s: float = 10.0) -> bool:
        """Wait up to ``timeout_s`` for the run's thread to end; returns whether it did."""
        self._thread.join(timeout=timeout_s)
        return not self._thread.is_alive()
