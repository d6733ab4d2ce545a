"""What every panel shares: it builds its folder once; the loop pushes each tick's view to it."""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
import viser

from core.planning.layout import Layout
from workbench.recording import Frame
from workbench.state import Change, Snapshot, WorkbenchState
from workbench.status_trace import StatusSample

#: Frames of status history the live plots show (6 s at 100 Hz).
PLOT_WINDOW = 600


@dataclass(frozen=True)
class View:
    """What the loop shows in one tick.

    Attributes:
        snapshot: The state's inputs of this tick.
        layout: The current layout, if planning succeeded.
        plan_error: Why planning failed, if it did.
        frame: The run's frame on display, if a run is shown.
        frame_index: Its index in the run.
        frame_count: Frames available in the run.
        status: The status of the frame on display.
        trace: The status of the last :data:`PLOT_WINDOW` frames up to the one on display.
        image: The run's latest overhead camera image, if any.  # (H, W, 3) uint8
        image_version: Counts the run's camera images (0: none yet).
        shown_layout: The fixtures on display: the plan's, or the shown run's own cell's.
    """

    snapshot: Snapshot
    layout: Layout | None
    plan_error: str | None
    frame: Frame | None = None
    frame_index: int = 0
    frame_count: int = 0
    status: StatusSample | None = None
    trace: tuple[StatusSample, ...] = ()
    image: np.ndarray | None = None
    image_version: int = 0
    shown_layout: Layout | None = None


class Throttle:
    """Lets a redraw through at most once per ``period_s`` of wall time, none lost.

    A change that arrives too soon is remembered and let through by a later :meth:`due` once
    the period has passed, so the last state is always drawn.
    """

    def __init__(self, period_s: float) -> None:
        self._period_s = period_s
        self._pending = False
        self._at = -np.inf

    def due(self, changed: bool) -> bool:
        """Record whether something changed; True if the redraw should happen now."""
        self._pending |= changed
        now = time.perf_counter()
        if not self._pending or now - self._at < self._period_s:
            return False
        self._pending, self._at = False, now
        return True


class Panel(ABC):
    """One GUI folder; callbacks write ``state`` only, :meth:`sync` runs in the loop."""

    #: The folder title (a contract: Shape, Fixtures, Execution, Session).
    title: str = ""

    def __init__(self, server: viser.ViserServer, state: WorkbenchState) -> None:
        self.server = server
        self.state = state
        with server.gui.add_folder(self.title):
            self.build()

    @abstractmethod
    def build(self) -> None:
        """Add the folder's controls (called inside the folder's context)."""

    @abstractmethod
    def sync(self, view: View, changed: Change) -> None:
        """Show ``view`` in the panel.

        Args:
            view: What the loop shows this tick.
            changed: What moved since the last tick (see :class:`~workbench.state.Change`).
        """
