"""Playback of the run on display: which frame to show each tick, and its DLO status.

The loop owns one :class:`Playback`. Each tick it moves the frame index on (following a live
run's newest frame, playing at the chosen speed in simulated time, or jumping where a seek
or a Step put it), extends the status trace of the frames that came in (the run's own status,
else one estimated from the frame by :class:`~workbench.status_trace.StatusTracker`), and says
once when the run finished, failed or was stopped.
"""

from __future__ import annotations

import time

import numpy as np

from core.errors import ClipwrightError
from core.planning.layout import Layout
from core.sim.clip import ClipParams
from workbench.recording import Frame
from workbench.run_source import RunSource
from workbench.state import Snapshot, WorkbenchState
from workbench.status_trace import StatusSample, StatusTracker


class Playback:
    """The frame on display and the status trace of the run (see the module docstring)."""

    def __init__(self, state: WorkbenchState) -> None:
        self._state = state
        self.index = -1
        self.count = 0
        self.trace: list[StatusSample] = []
        self._tracker: StatusTracker | None = None
        self._last_tick = time.perf_counter()
        self._outcome_reported_for: RunSource | None = None
        self._seek_seen = -1
        #: The playhead in simulated time [s] while playing (frames snap to it, it runs on).
        self._play_t: float | None = None

    def reset(self, layout: Layout | None, clip: ClipParams) -> None:
        """A new run, or new fixtures on display: start the status trace again."""
        self.trace = []
        self._tracker = None
        if layout is None or not layout.fixtures:
            return
        try:
            self._tracker = StatusTracker(layout, clip=clip)
        except ClipwrightError as exc:  # the run still plays; only its estimated status is lost
            self._state.notify("No status estimate for this layout", str(exc))

    def rewind(self) -> None:
        """Another run is on display: nothing shown of it yet."""
        self.index, self.count = -1, 0
        self._play_t = None

    def advance(self, snap: Snapshot) -> tuple[Frame | None, StatusSample | None, bool]:
        """Move playback on; returns (frame to show, its status, whether the frame moved)."""
        now = time.perf_counter()
        elapsed, self._last_tick = now - self._last_tick, now
        source = snap.source
        seeked = snap.seek_version != self._seek_seen
        self._seek_seen = snap.seek_version
        if source is None:
            return None, None, False
        self._report_outcome(source)
        count = source.count()
        if count == 0:
            return None, None, False
        self._extend_trace(source, count)
        index = self._next_index(snap, source, count, seeked, elapsed)
        moved = index != self.index or count != self.count
        self.index, self.count = index, count
        self._state.advance(index)
        status = self.trace[index] if index < len(self.trace) else None
        return source.frame(index), status, moved

    def _next_index(
        self, snap: Snapshot, source: RunSource, count: int, seeked: bool, elapsed: float
    ) -> int:
        if seeked:
            index = snap.play_index
        elif snap.follow and source.live:
            index = count - 1  # the newest frame of the live run
            if snap.playing and source.finished:
                self._state.set_playing(False)
        elif snap.playing:
            if self._play_t is None:
                self._play_t = source.frame(max(self.index, 0)).t
            self._play_t += elapsed * snap.speed
            recording = source.recording()
            index = recording.index_at(self._play_t) if recording is not None else self.index
            if index >= count - 1:
                self._state.set_playing(False)
            return int(np.clip(index, 0, count - 1))
        else:
            index = self.index
        self._play_t = None  # not playing: the playhead restarts from the frame shown
        return int(np.clip(index, 0, count - 1))

    def _report_outcome(self, source: RunSource) -> None:
        if not source.finished or source is self._outcome_reported_for:
            return
        if source.stopped:
            self._outcome_reported_for = source
            self._state.notify(f"{source.name} stopped", "stopped on request", error=False)
        elif source.error:
            self._outcome_reported_for = source
            self._state.notify("Run stopped", source.error)
        elif source.summary:
            self._outcome_reported_for = source
            self._state.notify(f"{source.name} finished", source.summary, error=False)

    def _extend_trace(self, source: RunSource, count: int) -> None:
        """Each new frame's status: the run's own, else estimated from the frame."""
        for i in range(len(self.trace), count):
            status = source.status(i)
            if status is None and self._tracker is not None:
                status = self._tracker.update(source.frame(i))
            if status is None:
                return
            self.trace.append(status)

