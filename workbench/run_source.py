"""Where the Execution panel's frames come from: the run-source family and its producers.

:class:`RunSource` is what the loop reads; :class:`ReplaySource` plays a
:class:`~workbench.recording.Recording`, :class:`workbench.live_source.LiveSource` runs a
:data:`FrameProducer` in a background thread. A producer talks to its source through
:class:`RunControl`: frames, primitive boundaries, the layout its cell was built from, what it
is doing, the run's events as they happen, its outcome and camera images.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable
from typing import Protocol

import numpy as np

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

    def publish_event(self, event: dict) -> None:
        """One event of the run as it happens (a routing event's JSON: time_s, kind, ...)."""

    def should_stop(self) -> bool:
        """Whether the run was asked to stop (a producer waiting on something else checks)."""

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

    @property
    def stopped(self) -> bool:
        """The user stopped the run before it finished."""
        return False

    @property
    def stepping(self) -> bool:
        """A Step is running the simulation to the next primitive boundary."""
        return False

    @property
    def held_at_boundary(self) -> bool:
        """A Step arrived: the run waits at a primitive boundary."""
        return False

    @property
    def wall_time_s(self) -> float | None:
        """Wall time since the run started, if it is produced live."""
        return None

    def events(self) -> tuple[dict, ...]:
        """The run's events so far (routing events' JSON), oldest first."""
        return ()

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
