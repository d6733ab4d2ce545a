"""A simple snap-fit clip mesh for display: a platform with a U-shaped channel opening along +x.

Local frame: x is the opening direction u (the cable enters moving along -x), y runs along the
cable, z is up from plane M. Placing it at a fixture is a yaw of atan2(u_y, u_x).
"""

from __future__ import annotations

from functools import cache

import numpy as np
import trimesh

CLIP_WIDTH_M = 0.012  # extent along the cable
WALL_M = 0.003  # jaw and back-wall thickness


@cache
def clip_mesh(
    depth: float = 0.02, gap: float = 0.004, platform_height: float = 0.01
) -> trimesh.Trimesh:
    """The clip as one mesh: platform, lower and upper jaw, back wall; units [m].

    Args:
        depth: Entry to back wall along -x, in [m].
        gap: Slot height between the jaws, in [m].
        platform_height: Height of the platform under the clip, in [m].
    """
    length = depth + WALL_M
    centre_x = -length / 2
    jaw_z = platform_height + WALL_M / 2
    parts = [
        _box((length, CLIP_WIDTH_M * 1.6, platform_height), (centre_x, 0.0, platform_height / 2)),
        _box((length, CLIP_WIDTH_M, WALL_M), (centre_x, 0.0, jaw_z)),
        _box((length, CLIP_WIDTH_M, WALL_M), (centre_x, 0.0, jaw_z + WALL_M + gap)),
        _box(
            (WALL_M, CLIP_WIDTH_M, 2 * WALL_M + gap),
            (-length + WALL_M / 2, 0.0, platform_height + WALL_M + gap / 2),
        ),
    ]
    return trimesh.util.concatenate(parts)


def _box(
    extents: tuple[float, float, float], centre: tuple[float, float, float]
) -> trimesh.Trimesh:
    box = trimesh.creation.box(extents=extents)
    box.apply_translation(centre)
    return box


def yaw_wxyz(opening: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) turning the clip's +x onto the opening ``u`` in the board plane."""
    yaw = float(np.arctan2(opening[1], opening[0]))
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
