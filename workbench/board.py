"""The harness board and where the two arms stand, in the board frame.

Board frame: origin at the board's lower-left corner seen from above, x along the long edge,
y across, z up; plane M is z = 0. The arms' bases sit on the two long sides, facing each other
across the board's centre, with their mounting plane level with the board top.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

BOARD_SIZE_M: tuple[float, float] = (0.7, 0.4)  # (length along x, width along y), in [m]
BOARD_THICKNESS_M = 0.02
ARM_BASE_DISTANCE_M = 0.96  # between the two bases, across the board


class ArmMount(NamedTuple):
    """Base pose of one arm in the board frame.

    Attributes:
        name: ``leader`` or ``follower``.
        position: Base origin, in [m].  # (3,)
        yaw: Rotation of the base about +z, in [rad]; the arm's +x faces the board centre.
    """

    name: str
    position: tuple[float, float, float]
    yaw: float


def board_centre() -> np.ndarray:
    """Centre of the board on plane M, in [m].  # (3,)."""
    return np.array([BOARD_SIZE_M[0] / 2, BOARD_SIZE_M[1] / 2, 0.0])


def arm_mounts() -> tuple[ArmMount, ArmMount]:
    """The leader below the board (y < 0) facing +y, the follower above it facing -y."""
    cx, cy, _ = board_centre()
    half = ARM_BASE_DISTANCE_M / 2
    return (
        ArmMount("leader", (cx, cy - half, 0.0), np.pi / 2),
        ArmMount("follower", (cx, cy + half, 0.0), -np.pi / 2),
    )
