"""The ``clipwright route --record`` npz: the run sampled at a fixed rate for replay.

Arrays (read with ``np.load(path, allow_pickle=False)``; the workbench's
``workbench.recording.Recording`` reads the same file):

- ``t`` (T,): simulated time, in [s];
- ``q_leader``, ``q_follower`` (T, 9): 7 arm joints [rad] and 2 finger slides [m];
- ``wrench_leader``, ``wrench_follower`` (T, 6): estimated external wrench at the flange,
  board axes, [N] and [N m];
- ``cable_board`` (T, N, 3): cable vertices in the board frame (x, y in the shape's
  coordinates, z the height above M), in [m];
- ``node`` (T,): the active skill node, fixed-width unicode.
"""

from __future__ import annotations

import io
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core import validate
from core.atomic import write_atomic
from core.errors import InputError
from core.sim.cell_state import CellState

ARRAYS: tuple[str, ...] = (
    "t", "q_leader", "q_follower", "wrench_leader", "wrench_follower", "cable_board", "node",
)
DEFAULT_RATE_HZ = 50.0


@dataclass(frozen=True)
class RouteRecording:
    """A sampled run (see the module docstring for the arrays' shapes and frames)."""

    t: np.ndarray
    q_leader: np.ndarray
    q_follower: np.ndarray
    wrench_leader: np.ndarray
    wrench_follower: np.ndarray
    cable_board: np.ndarray
    node: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.t)
        shapes = {
            "q_leader": (n, 9), "q_follower": (n, 9), "wrench_leader": (n, 6),
            "wrench_follower": (n, 6), "node": (n,),
        }
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise InputError(f"recording: {name} must have shape {shape}, "
                                 f"got {np.shape(getattr(self, name))}")
        cable = np.shape(self.cable_board)
        if len(cable) != 3 or cable[0] != n or cable[2] != 3:
            raise InputError(f"recording: cable_board must be ({n}, N, 3), got {cable}")
        for name in ARRAYS:
            value = np.array(getattr(self, name), dtype=str if name == "node" else float)
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    def __len__(self) -> int:
        return len(self.t)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the compressed npz atomically to ``path``."""
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **{name: getattr(self, name) for name in ARRAYS})
        return write_atomic(path, buffer.getvalue())

    @classmethod
    def load(cls, path: str | os.PathLike) -> RouteRecording:
        """Read a recording written by :meth:`save` (``allow_pickle=False``).

        Raises:
            InputError: The file is missing, not an npz, or lacks or misshapes an array.
        """
        p = Path(path)
        try:
            with np.load(p, allow_pickle=False) as data:
                missing = [name for name in ARRAYS if name not in data.files]
                if missing:
                    raise InputError(f"{p}: recording lacks arrays {missing}")
                return cls(**{name: data[name] for name in ARRAYS})
        except FileNotFoundError:
            raise InputError(f"{p}: no such recording") from None
        except (OSError, ValueError, zipfile.BadZipFile) as exc:
            raise InputError(f"{p}: not a readable npz recording ({exc})") from None


class Recorder:
    """Samples cell states at a fixed rate of simulated time.

    Args:
        rate_hz: Samples per simulated second (>= 30 for the workbench's replay).
    """

    def __init__(self, rate_hz: float = DEFAULT_RATE_HZ) -> None:
        self.period_s = 1.0 / validate.at_least("rate_hz", rate_hz, 30.0)
        self._next_s = 0.0
        self._rows: dict[str, list] = {name: [] for name in ARRAYS}

    def __len__(self) -> int:
        return len(self._rows["t"])

    def sample(self, state: CellState, node: str, q_fingers: dict[str, np.ndarray]) -> None:
        """Record ``state`` if a sample is due at its time.

        Args:
            state: The cell's snapshot.
            node: The active skill node's name.
            q_fingers: Each arm's two finger slides (2,) in [m], by arm name.
        """
        if state.time_s + 1e-9 < self._next_s:
            return
        self._next_s = state.time_s + self.period_s
        rows = self._rows
        rows["t"].append(state.time_s)
        for arm in ("leader", "follower"):
            a = state.arm(arm)
            rows[f"q_{arm}"].append(np.r_[a.q, q_fingers[arm]])
            rows[f"wrench_{arm}"].append(np.array(a.wrench_estimate))
        rows["cable_board"].append(np.array(state.cable_vertices))
        rows["node"].append(node)

    def recording(self) -> RouteRecording:
        """Everything sampled so far.

        Raises:
            InputError: Nothing was sampled yet.
        """
        if not self._rows["t"]:
            raise InputError("recording: no samples taken")
        return RouteRecording(**{
            name: np.array(rows, dtype=str) if name == "node" else np.array(rows)
            for name, rows in self._rows.items()
        })
