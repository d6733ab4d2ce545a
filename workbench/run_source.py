"""Where the Execution panel's frames come from: a recorded run, or a live run in a thread.

:class:`ReplaySource` plays a :class:`~workbench.recording.Recording`. :class:`LiveSource` runs a
:data:`FrameProducer` in a background thread: the producer pushes each frame through
:meth:`LiveSource.emit` (with the skill's own status, if it has one) and says where one
manipulation primitive ends with :meth:`LiveSource.primitive_done`. The source keeps every
frame, so the run can be scrubbed, stepped and saved as a recording afterwards; it paces the
producer to simulated time times the playback speed, pauses it inside :meth:`~LiveSource.emit`,
and pauses it at the next primitive boundary after a Step. A producer may also publish the
layout its cell was built from, what it is doing before its first frame, and a camera image.
"""

from __future__ import annotations

import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable
from typing import Protocol

import numpy as np

from core import validate
from core.errors import SimulationError
from core.planning.layout import Layout
from workbench.recording import Frame, Recording, next_primitive, previous_primitive
from workbench.status_trace import StatusSample

#: Least wall time between two camera images of a live run, in [s] (a software-rendered
#: 640 x 480 image costs the simulator's thread about 0.2 s).
CAMERA_PERIOD_S = 1.0


class RunStopped(Exception):
    """Raised inside :meth:`LiveSource.emit` once the run was closed; ends the producer."""


class ProducerFailed(SimulationError):
    """A producer's fault as the producer described it (``Type: message``, shown as it is)."""


class RunControl(Protocol):
    """What a producer may call on the source running it (all from the producer's thread)."""

    def emit(self, frame: Frame, status: StatusSample | None = None) -> None:
        """Publish ``frame`` (blocks while paused or ahead of the pace)."""

    def primitive_done(self) -> None:
        """A manipulation primitive ended; pauses here if a Step asked for it."""

    def publish_layout(self, layout: Layout) -> None:
        """The layout the run's cell was built from (its fixtures are the ones shown)."""

    def publish_phase(self, text: str) -> None:
        """What the run is doing, for the status line (e.g. before its first frame)."""

    def publish_summary(self, text: str) -> None:
        """The run's outcome in one line (shown as a notification when it finishes)."""

    def camera_due(self) -> bool:
        """Whether the panel wants a camera image now (on, and the last one old enough)."""

    def publish_image(self, image: np.ndarray) -> None:
        """A camera image (H, W, 3) uint8 of the current frame."""


FrameProducer = Callable[[RunControl], None]


def frames_producer(make_frames: Callable[[], Iterable[Frame]]) -> FrameProducer:
    """A producer that plays an iterable of frames; a change of node ends a primitive."""

    def produce(control: RunControl) -> None:
        previous: str | None = None
        for frame in make_frames():
            control.emit(frame)
            if previous is not None and frame.node != previous:
                control.primitive_done()
            previous = frame.node

    return produce


class RunSource(ABC):
    """Frames of one run, readable from any thread."""

    #: Whether frames are still being produced while the run is shown.
    live: bool = False

    def __init__(self, name: str) -> None:
        self.name = name

    @abstractmethod
    def count(self) -> int:
        """Number of frames available so far."""

    @abstractmethod
    def frame(self, index: int) -> Frame:
        """Frame ``index`` (clamped to the frames available)."""

    @abstractmethod
    def recording(self) -> Recording | None:
        """All frames so far as a recording (None before the first frame)."""

    def status(self, index: int) -> StatusSample | None:
        """The skill's own status at frame ``index``, if the run reported one."""
        return None

    @property
    def layout(self) -> Layout | None:
        """The layout the run's cell was built from, if it is not the planned one."""
        return None

    @property
    def phase(self) -> str:
        """What the run is doing (empty when there is nothing to say)."""
        return ""

    @property
    def summary(self) -> str:
        """The outcome the run reported, if it did."""
        return ""

    @property
    def finished(self) -> bool:
        """No more frames will come."""
        return True

    @property
    def error(self) -> str | None:
        """Why the run stopped early, if it did."""
        return None

    @property
    def real_time_factor(self) -> float | None:
        """Simulated over wall time while producing (pauses excluded), if measured."""
        return None

    def image(self) -> tuple[int, np.ndarray | None]:
        """(version, latest camera image (H, W, 3) uint8); version 0 and None if there is none."""
        return 0, None

    def primitive_starts(self) -> np.ndarray:
        """Indices of the frames where a new skill node begins (the first included).  # (P,)."""
        rec = self.recording()
        return np.zeros(0, dtype=int) if rec is None else rec.primitive_starts()

    def step_primitive(self, index: int, forward: bool) -> int:
        """Index of the next (or previous) primitive's first frame from ``index``."""
        starts = self.primitive_starts()
        if not starts.size:
            return 0
        if forward:
            return next_primitive(starts, index, self.count())
        return previous_primitive(starts, index)

    def set_paused(self, paused: bool) -> None:  # noqa: B027 (optional hook)
        """Pause or resume frame production (recordings have none)."""

    def set_speed(self, speed: float) -> None:  # noqa: B027 (optional hook)
        """Pace production at ``speed`` times real time (recordings have none)."""

    def set_camera(self, on: bool) -> None:  # noqa: B027 (optional hook)
        """Ask for camera images or stop asking (recordings have none)."""

    def run_to_next_primitive(self) -> None:  # noqa: B027 (optional hook)
        """Produce frames until the current primitive ends, then pause (recordings have none)."""

    def close(self) -> None:  # noqa: B027 (optional hook)
        """Release the source's resources (asks a live run to stop)."""

    def join(self, timeout_s: float = 10.0) -> bool:
        """Wait for a live run's thread to end after :meth:`close`; True once nothing runs."""
        return True


class ReplaySource(RunSource):
    """A recorded run.

    Args:
        recording: The run's frames.
        name: Label shown in the panel.
        layout: The layout the run's cell was built from, if not the planned one.
    """

    def __init__(
        self, recording: Recording, name: str = "recording", layout: Layout | None = None
    ) -> None:
        super().__init__(name)
        self._recording = recording
        self._layout = layout

    def count(self) -> int:
        """Number of frames in the recording."""
        return len(self._recording)

    def frame(self, index: int) -> Frame:
        """Frame ``index`` of the recording."""
        return self._recording.frame(index)

    def recording(self) -> Recording:
        """The recording itself."""
        return self._recording

    @property
    def layout(self) -> Layout | None:
        """The run's own layout, if it has one."""
        return self._layout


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
        self._error: str | None = None
        self._done = False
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
        if self._step_requested:
            self._step_requested = False
            self._running.clear()
        self._wait_running()
        self._left_emit_at = time.perf_counter()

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
        if not self._running.is_set():
            self._running.wait()
            self._anchor = None  # re-anchor the pace after a pause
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

    def set_paused(self, paused: bool) -> None:
        """Pause or resume the producing thread."""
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
        self._step_requested = True
        self._running.set()

    def close(self) -> None:
        """Ask the run to stop; it ends at its next frame or primitive boundary (no wait)."""
        self._stop.set()
        self._running.set()

    def join(self, timeout_s: float = 10.0) -> bool:
        """Wait up to ``timeout_s`` for the run's thread to end; returns whether it did."""
        self._thread.join(timeout=timeout_s)
        return not self._thread.is_alive()
