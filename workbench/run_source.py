"""Where the Execution panel's frames come from: a recorded run, or a live run in a thread.

:class:`ReplaySource` plays a :class:`~workbench.recording.Recording`. :class:`LiveSource` pulls
frames from a producer (an iterator of :class:`~workbench.recording.Frame`, e.g. a simulated
routing run) in a background thread, paced to simulated time times the playback speed, and
keeps every frame so the run can be scrubbed, stepped and saved as a recording afterwards.
"""

from __future__ import annotations

import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator

import numpy as np

from workbench.recording import Frame, Recording

FrameProducer = Callable[[], Iterator[Frame]]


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

    @property
    def finished(self) -> bool:
        """No more frames will come."""
        return True

    @property
    def error(self) -> str | None:
        """Why the run stopped early, if it did."""
        return None

    def step_primitive(self, index: int, forward: bool) -> int:
        """Index of the next (or previous) primitive's first frame from ``index``."""
        rec = self.recording()
        if rec is None:
            return 0
        return rec.next_primitive(index) if forward else rec.previous_primitive(index)

    def set_paused(self, paused: bool) -> None:  # noqa: B027 (optional hook)
        """Pause or resume frame production (recordings have none)."""

    def set_speed(self, speed: float) -> None:  # noqa: B027 (optional hook)
        """Pace production at ``speed`` times real time (recordings have none)."""

    def run_to_next_primitive(self) -> None:  # noqa: B027 (optional hook)
        """Produce frames until the skill node changes, then pause (recordings have none)."""

    def close(self) -> None:  # noqa: B027 (optional hook)
        """Release the source's resources (stops a live run)."""


class ReplaySource(RunSource):
    """A recorded run."""

    def __init__(self, recording: Recording, name: str = "recording") -> None:
        super().__init__(name)
        self._recording = recording

    def count(self) -> int:
        """Number of frames in the recording."""
        return len(self._recording)

    def frame(self, index: int) -> Frame:
        """Frame ``index`` of the recording."""
        return self._recording.frame(index)

    def recording(self) -> Recording:
        """The recording itself."""
        return self._recording


class LiveSource(RunSource):
    """A run produced in a background thread while it is shown.

    Args:
        producer: Returns the frame iterator; called once, in the run's thread.
        name: Label shown in the panel.
        speed: Initial pace, simulated seconds per wall second.
        paced: Sleep to keep simulated time at ``speed`` times wall time (False: run flat out).
        start_paused: Wait after the first frame until resumed (e.g. to step from the start).
    """

    live = True

    def __init__(
        self,
        producer: FrameProducer,
        name: str,
        speed: float = 1.0,
        paced: bool = True,
        start_paused: bool = False,
    ) -> None:
        super().__init__(name)
        self._producer = producer
        self._frames: list[Frame] = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._running = threading.Event()
        if not start_paused:
            self._running.set()
        self._stop_at_node_change = False
        self._speed = speed
        self._paced = paced
        self._error: str | None = None
        self._done = False
        self._thread = threading.Thread(target=self._run, name=f"run-{name}", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            wall0: float | None = None
            sim0 = 0.0
            for frame in self._producer():
                if self._stop.is_set():
                    break
                with self._lock:
                    previous = self._frames[-1] if self._frames else None
                    self._frames.append(frame)
                    if (
                        previous is not None
                        and self._stop_at_node_change
                        and frame.node != previous.node
                    ):
                        self._stop_at_node_change = False
                        self._running.clear()
                if not self._running.is_set():
                    self._running.wait()
                    wall0 = None  # re-anchor the pace after a pause
                if self._paced:
                    if wall0 is None:
                        wall0, sim0 = time.perf_counter(), frame.t
                    ahead = (frame.t - sim0) / self._speed - (time.perf_counter() - wall0)
                    if ahead > 0:
                        self._stop.wait(ahead)
        except Exception as exc:  # noqa: BLE001 (any fault ends the run, never the server)
            self._error = f"{type(exc).__name__}: {exc}"
        finally:
            self._done = True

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

    def recording(self) -> Recording | None:
        """Every frame so far, stacked."""
        with self._lock:
            frames = list(self._frames)
        return Recording.from_frames(frames) if frames else None

    @property
    def finished(self) -> bool:
        """The producer is exhausted, failed or was stopped."""
        return self._done

    @property
    def error(self) -> str | None:
        """The exception that ended the run, as text."""
        return self._error

    def set_paused(self, paused: bool) -> None:
        """Pause or resume the producing thread."""
        if paused:
            self._running.clear()
        else:
            self._stop_at_node_change = False
            self._running.set()

    def set_speed(self, speed: float) -> None:
        """Simulated seconds per wall second."""
        self._speed = max(float(speed), 1e-3)

    def run_to_next_primitive(self) -> None:
        """Resume until the skill node changes, then pause."""
        self._stop_at_node_change = True
        self._running.set()

    def close(self) -> None:
        """Stop the run and wait for its thread."""
        self._stop.set()
        self._running.set()
        self._thread.join(timeout=5.0)
