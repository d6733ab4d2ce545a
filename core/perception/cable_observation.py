"""One observation of the cable's shape S_t, as the cable tracker returns it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class CableObservation:
    """One observation of the cable's shape S_t, ordered from head to tail when oriented.

    Attributes:
        points_board: Points along the cable's centre line at equal arc-length steps, board
            frame, in [m]; z is the measured centre-line height with a depth image, else the
            tracker's plane height.  # (N, 3)
        observed: True where the camera saw the cable, False on bridges across occlusions.
            # (N,)
        confidence: 1 where seen, decaying along bridges with the distance to the nearest seen
            point, in [0, 1].  # (N,)
        coverage: Fraction of the path's length that was seen, in [0, 1].
        length_m: Arc length of ``points_board`` in [m].
        path_px: The ordered image path V_t, (col, row) in [px], same direction as
            ``points_board``.  # (K, 2)
        pieces: Number of visible pieces chained into the path.
        dropped_pieces: Cable-coloured components left out of the path (too far from it, or
            joining it only by doubling back); nonzero means something besides the cable
            matched the colour or a gap was too long to bridge.
        oriented: True if a hint decided the direction; False: the path runs from the image's
            left end (smaller column) to the other, an arbitrary choice.
        depth_measured: True if z came from a depth image (measured where seen, interpolated
            along bridges); False: z is the plane height.
    """

    points_board: np.ndarray
    observed: np.ndarray
    confidence: np.ndarray
    coverage: float
    length_m: float
    path_px: np.ndarray
    pieces: int
    dropped_pieces: int
    oriented: bool
    depth_measured: bool = False

    def __post_init__(self) -> None:
        for name in ("points_board", "observed", "confidence", "path_px"):
            getattr(self, name).setflags(write=False)

    @property
    def head_board(self) -> np.ndarray:
        """First point (the head when oriented), (3,) in the board frame, in [m]."""
        return self.points_board[0].copy()

    @property
    def tail_board(self) -> np.ndarray:
        """Last point, (3,) in the board frame, in [m]."""
        return self.points_board[-1].copy()
