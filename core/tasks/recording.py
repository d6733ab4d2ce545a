"""The ``clipwright route --record`` recorder: the run sampled at a fixed rate of simulated time.

The file is a ``clipwright.recording/1`` npz (:mod:`core.recording.schema` lists every array;
read it with ``np.load(path, allow_pickle=False)`` or :meth:`RouteRecording.load`). From each
sampled :class:`CellState` the recorder takes the time, both arms' joints, estimated and true
wrenches and applied stiffness, the cable's vertices and the clips' states; the caller gives
the active skill node and the finger slides. The cell's constant geometry
(:class:`RecordingContext`, e.g. ``RecordingContext.from_scene(scene)``) and the run's events
are stored when the caller hands them over.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from core import validate
from core.errors import InputError
from core.recording.context import RecordingContext
from core.recording.run_recording import RecordedEvent, RunRecording
from core.recording.schema import CORE_FIELDS
from core.sim.cell_state import CellState

#: The arrays every recording holds (also those written before the schema).
ARRAYS: tuple[str, ...] = CORE_FIELDS
DEFAULT_RATE_HZ = 50.0
#: The recording value (the name routing and the workbench import).
RouteRecording = RunRecording
_ROWS = (*ARRAYS, "wrench_true_leader", "wrench_true_follower", "stiffness_leader",
         "stiffness_follower", "clip_seated")


class Recorder:
    """Samples cell states at a fixed rate of simulated time.

    A record of the run for replay and scoring, not a sensor: it stores the simulator's truth
    (the cable's vertices as ``cable_board``, the true wrenches, the clips' seat states), and
    nothing the router or the skills read comes from it.

    Args:
        rate_hz: Samples per simulated second (>= 30 for the workbench's replay).
        context: The cell's constant geometry, stored with the run if given.
    """

    def __init__(self, rate_hz: float = DEFAULT_RATE_HZ,
                 context: RecordingContext | None = None) -> None:
        self.rate_hz = validate.at_least("rate_hz", rate_hz, 30.0)
        self.period_s = 1.0 / self.rate_hz
        self.context = context
        self._next_s = 0.0
        self._rows: dict[str, list] = {name: [] for name in _ROWS}
        self._clip_names: tuple[str, ...] | None = None

    def __len__(self) -> int:
        return len(self._rows["t"])

    def sample(self, state: CellState, node: str, q_fingers: dict[str, np.ndarray]) -> None:
        """Record ``state`` if a sample is due at its time.

        Args:
            state: The cell's snapshot.
            node: The active skill node's name.
            q_fingers: Each arm's two finger slides (2,) in [m], by arm name.

        Raises:
            InputError: The state's clips differ from those of the first sample.
        """
        if state.time_s + 1e-9 < self._next_s:
            return
        names = tuple(c.name for c in state.clips)
        if self._clip_names is None:
            self._clip_names = names
        elif names != self._clip_names:
            raise InputError(f"recording: the clips changed from {self._clip_names} to {names}")
        self._next_s = state.time_s + self.period_s
        rows = self._rows
        rows["t"].append(state.time_s)
        for arm in ("leader", "follower"):
            a = state.arm(arm)
            rows[f"q_{arm}"].append(np.r_[a.q, q_fingers[arm]])
            rows[f"wrench_{arm}"].append(np.array(a.wrench_estimate))
            rows[f"stiffness_{arm}"].append(np.array(a.stiffness))
        rows["node"].append(node)
        self._sample_truth_for_replay_and_scoring(state)

    def _sample_truth_for_replay_and_scoring(self, state: CellState) -> None:
        """The simulator's truth of this sample: true wrenches, cable, clip states.

        Written to the file for replay and for scoring the run afterwards; nothing that steers
        the run reads these rows.
        """
        rows = self._rows
        for arm in ("leader", "follower"):
            rows[f"wrench_true_{arm}"].append(np.array(state.arm(arm).wrench_true))
        rows["cable_board"].append(np.array(state.cable_vertices))
        rows["clip_seated"].append([c.state == "seated" for c in state.clips])

    def recording(self, events: Iterable[object] | None = None) -> RunRecording:
        """Everything sampled so far.

        Args:
            events: The run's events (objects with ``time_s``, ``kind``, ``fixture``,
                ``attempt`` and ``detail``, as :class:`core.tasks.events.RouteEvent`); None
                leaves them out of the file.

        Raises:
            InputError: Nothing was sampled yet.
        """
        if not self._rows["t"]:
            raise InputError("recording: no samples taken")
        rows = self._rows
        k = len(self._clip_names or ())
        return RunRecording(
            **{name: np.array(rows[name], dtype=str) if name == "node" else np.array(rows[name])
               for name in _ROWS if name != "clip_seated"},
            clip_name=np.array(self._clip_names or (), dtype=str),
            clip_seated=np.array(rows["clip_seated"], dtype=bool).reshape(len(self), k),
            rate_hz=self.rate_hz,
            context=self.context,
            events=None if events is None else tuple(
                RecordedEvent(float(e.time_s), str(e.kind), e.fixture or "", int(e.attempt),
                              str(e.detail)) for e in events),
        )
