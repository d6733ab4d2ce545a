"""The harness board and the arms' bases as the workbench draws them: the simulator's own.

One source of truth: the board's size and the arms' placement come from
:class:`core.sim.scene.BoardParams` (board frame: origin at the board's lower-left corner seen
from above, x along the long edge, y across, z up; plane M is z = 0).
"""

from __future__ import annotations

import numpy as np

from core.sim.scene import ARM_NAMES, BoardParams

#: The board the workbench shows and the simulated cells are built on.
BOARD = BoardParams()


def board_centre() -> np.ndarray:
    """Centre of the board on plane M, in [m].  # (3,)."""
    return BOARD.center


def board_size_m() -> tuple[float, float]:
    """(length along x, width along y) of the board, in [m]."""
    return BOARD.length, BOARD.width


def arm_base_poses() -> dict[str, np.ndarray]:
    """``T_board_base`` (4, 4) of each arm by name (``leader``, ``follower``), as simulated."""
    return {arm: BOARD.base_pose(arm) for arm in ARM_NAMES}
