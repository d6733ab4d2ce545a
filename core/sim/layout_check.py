"""Checks of a layout against the board before a cell is built: overhangs, overlaps, length."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from core.errors import SceneError
from core.planning.layout import Fixture, Layout
from core.sim.cable import CableParams
from core.sim.clip import CLIP_WALL_M, ClipParams, entry_for_hold

if TYPE_CHECKING:
    from core.sim.scene import BoardParams


def check_layout(
    layout: Layout, board: BoardParams, clip: ClipParams, cable: CableParams | None,
    clip_by_id: Mapping[str, ClipParams] | None = None,
) -> None:
    """Raise SceneError on an overhanging shape or clip, overlapping clips or a short cable.

    ``clip_by_id`` gives, by fixture id, the clip of each fixture whose clip is not ``clip``.
    """
    over = board.overhang(layout.points)
    if over > 0.0:
        raise SceneError(
            f"the shape overhangs the {board.length:g} m x {board.width:g} m board by "
            f"{over * 1000:.1f} mm"
        )
    clips = clip_by_id or {}
    footprints = [clip_footprint(f, clips.get(f.id, clip)) for f in layout.fixtures]
    for fixture, corners in zip(layout.fixtures, footprints, strict=True):
        over = board.overhang(corners)
        if over > 0.0:
            raise SceneError(
                f"fixture {fixture.id}'s clip overhangs the board by {over * 1000:.1f} mm"
            )
    for i, a in enumerate(layout.fixtures):
        for j in range(i + 1, len(layout.fixtures)):
            if _rectangles_overlap(footprints[i], footprints[j]):
                b = layout.fixtures[j]
                gap = float(np.linalg.norm(a.position - b.position))
                ca, cb = clips.get(a.id, clip), clips.get(b.id, clip)
                raise SceneError(
                    f"fixtures {a.id} and {b.id} overlap: their clips stand {gap * 1000:.1f} mm "
                    f"apart, closer than their {ca.depth_m * 1000:.0f} x "
                    f"{ca.width_m * 1000:.0f} and {cb.depth_m * 1000:.0f} x "
                    f"{cb.width_m * 1000:.0f} mm footprints allow"
                )
    if cable is not None and cable.length_m < layout.length:
        beyond = [f.id for f in layout.fixtures if f.arc_length > cable.length_m]
        where = f"; it cannot reach fixture {', '.join(beyond)}" if beyond else ""
        raise SceneError(
            f"the cable ({cable.length_m:g} m) is shorter than the shape "
            f"({layout.length:.3f} m){where}"
        )


def clip_footprint(fixture: Fixture, clip: ClipParams) -> np.ndarray:
    """Board-plane corners (4, 2) of a fixture's platform, in [m] (from its mouth along -u)."""
    u = np.asarray(fixture.opening, dtype=float)
    u = u / np.linalg.norm(u)
    v = np.array([-u[1], u[0]])
    half_v = clip.outer_half_width_m
    back = clip.depth_m + 2 * CLIP_WALL_M
    p = entry_for_hold(fixture.position, u, clip)
    return np.array([
        p + CLIP_WALL_M * u + half_v * v, p + CLIP_WALL_M * u - half_v * v,
        p - back * u - half_v * v, p - back * u + half_v * v,
    ])


def _rectangles_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Separating-axis test of two convex quadrilaterals (4, 2)."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        for edge in edges:
            axis = np.array([-edge[1], edge[0]])
            pa, pb = a @ axis, b @ axis
            if pa.max() < pb.min() or pb.max() < pa.min():
                return False
    return True
