"""Which clips hold the cable, for all of a scene's clips in one vectorised pass per tick.

:meth:`core.sim.clip.ClipHandle.state` answers for one clip: seated if the cable's centre line
crosses the clip's middle plane inside the seat. Every :class:`core.sim.cell_state.CellState`
the cell makes can answer for every clip (on the first read of its ``clips``); clip by clip that
is a dozen small numpy calls each, which at 1 kHz costs more than a physics step of the whole
cell. :class:`ClipSeats` applies the same rule to every clip
at once (one transform of the vertices into all clip frames, one crossing search) and gives the
same answers (``tests/test_clip.py`` compares them).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from core.sim.cell_state import ClipStatus
from core.sim.clip import ClipHandle, ClipState


class ClipSeats:
    """The seated/empty rule of :meth:`ClipHandle.state` for several clips at once.

    Args:
        clips: The clips, in the order the states are returned.
    """

    def __init__(self, clips: Sequence[ClipHandle]) -> None:
        self.clips = tuple(clips)
        n = len(self.clips)
        T = np.array([c.T_world_clip for c in self.clips]).reshape(n, 4, 4)
        self._R = T[:, :3, :3]  # (C, 3, 3)
        self._offset = (T[:, None, :3, 3] @ self._R)[:, 0]  # p @ R per clip, (C, 3)
        self._depth = np.array([c.params.depth_m for c in self.clips])  # (C,) [m]
        self._slot = np.array([c.params.slot_half_height_m for c in self.clips])  # (C,) [m]

    def states(self, vertices_world: np.ndarray, behind_m: float = 0.0) -> tuple[ClipState, ...]:
        """Each clip's state for the cable centre line ``vertices_world`` (V, 3) [m].

        Args:
            vertices_world: Cable centre line in the world frame.  # (V, 3)
            behind_m: How far behind the lip line the crossing must lie, in [m] (see
                :meth:`ClipHandle.state`).
        """
        if not self.clips:
            return ()
        v = np.asarray(vertices_world, dtype=float)
        local = v @ self._R - self._offset[:, None, :]  # (C, V, 3)
        level = local[:, :, 1]
        below = level <= 0.0
        c, i = np.nonzero(below[:, :-1] != below[:, 1:])  # segment i of clip c crosses y = 0
        seated = np.zeros(len(self.clips), dtype=bool)
        if c.size:
            a, b = local[c, i], local[c, i + 1]  # (K, 3)
            w = (a[:, 1] / (a[:, 1] - b[:, 1]))[:, None]
            x, z = (a + w * (b - a))[:, [0, 2]].T
            hit = (x > -self._depth[c]) & (x < -behind_m) & (np.abs(z) < self._slot[c])
            seated[c[hit]] = True
        return tuple("seated" if s else "empty" for s in seated)

    def statuses(self, vertices_world: np.ndarray) -> tuple[ClipStatus, ...]:
        """Each clip's name and state for the centre line ``vertices_world`` (V, 3) [m].

        The cell's snapshots apply it to their vertices (:class:`CellState`'s ``clip_rule``);
        without a cable (no vertices) every clip is empty.
        """
        v = np.asarray(vertices_world, dtype=float)
        states = self.states(v) if len(v) else ("empty",) * len(self.clips)
        return tuple(ClipStatus(c.name, st) for c, st in zip(self.clips, states, strict=True))
