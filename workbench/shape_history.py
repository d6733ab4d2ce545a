"""Undo and redo of shape edits: the control points before each edit, newest last.

The state pushes the points it is about to replace; :meth:`ShapeHistory.undo` hands back the
previous points and remembers the current ones for :meth:`ShapeHistory.redo`. A new edit clears
the redo side, as editors do. A drag pushes once, when it starts, so one Ctrl+Z undoes it.
"""

from __future__ import annotations

from collections import deque

import numpy as np

#: Edits kept for undo.
DEPTH = 100


class ShapeHistory:
    """Bounded undo/redo stacks of ``(K, 2)`` control-point arrays (read-only copies)."""

    def __init__(self, depth: int = DEPTH) -> None:
        self._undo: deque[tuple[np.ndarray, str]] = deque(maxlen=depth)
        self._redo: deque[tuple[np.ndarray, str]] = deque(maxlen=depth)

    def push(self, points: np.ndarray, source: str) -> None:
        """Remember ``points`` (about to be replaced by an edit); clears redo."""
        self._undo.append((_frozen(points), source))
        self._redo.clear()

    def undo(self, current: np.ndarray, source: str) -> tuple[np.ndarray, str] | None:
        """The points before the last edit (None if there is none); ``current`` goes to redo."""
        if not self._undo:
            return None
        self._redo.append((_frozen(current), source))
        return self._undo.pop()

    def redo(self, current: np.ndarray, source: str) -> tuple[np.ndarray, str] | None:
        """The points the last undo replaced (None if there is none); ``current`` goes to undo."""
        if not self._redo:
            return None
        self._undo.append((_frozen(current), source))
        return self._redo.pop()

    @property
    def can_undo(self) -> bool:
        """Whether there is an edit to undo."""
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        """Whether there is an undone edit to redo."""
        return bool(self._redo)


def _frozen(points: np.ndarray) -> np.ndarray:
    out = np.array(points, dtype=float).reshape(-1, 2)
    out.setflags(write=False)
    return out
