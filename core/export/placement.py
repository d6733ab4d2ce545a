"""Where each clip and holder goes on the board: hold point, mount point, angle, part.

A layout's fixture position is where the clip holds the cable. The installer needs where the
clip is mounted: its mount point (the middle of its mouth, see :mod:`core.clips.catalogue`)
stands the clip type's hold depth out along the opening direction u,
``mount = hold + hold_depth * u``, exactly where the simulator puts the clip
(:func:`core.sim.clip.entry_for_hold`). The board frame's origin is the board's lower-left
corner (:class:`core.sim.scene.BoardParams`), so these are also the distances from that corner.

The holders are the routing cell's assistive fixtures: ``A0`` at the shape's start and, where
the cell has one, ``AE`` at its end (:mod:`core.tasks.route_scene`). The cell builds them as
clips of the same type as the fixtures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core.clips.catalogue import ClipType
from core.planning.layout import Fixture, Layout
from core.tasks.route_scene import assistive_end_fixture, assistive_fixture
from core.validate import frozen_array

#: ``reason`` of a holder row (a planned fixture's is ``curvature``, ``shape_error`` or ``sag``).
HOLDER_REASON = "holder"


@dataclass(frozen=True)
class Placement:
    """One clip or holder on the board.

    Attributes:
        id: Fixture id (``F1``...) or holder id (``A0``, ``AE``).
        clip: The clip type mounted there.
        hold_xy_m: Where the clip holds the cable, board frame, in [m].  # (2,)
        mount_xy_m: Where the clip's mount point goes, board frame, in [m].  # (2,)
        opening: Unit opening direction u.  # (2,)
        reason: The planner's reason, or ``holder``.
    """

    id: str
    clip: ClipType
    hold_xy_m: np.ndarray
    mount_xy_m: np.ndarray
    opening: np.ndarray
    reason: str

    def __post_init__(self) -> None:
        for name in ("hold_xy_m", "mount_xy_m", "opening"):
            object.__setattr__(self, name, frozen_array(getattr(self, name)))

    @property
    def angle_deg(self) -> float:
        """Angle of u from the board's +x axis, in [deg] in (-180, 180]."""
        return math.degrees(math.atan2(self.opening[1], self.opening[0]))

    @property
    def is_holder(self) -> bool:
        """Whether this is an assistive holder rather than a planned fixture."""
        return self.reason == HOLDER_REASON


def place(fixture: Fixture, clip: ClipType, reason: str | None = None) -> Placement:
    """The placement of ``clip`` holding the cable at ``fixture``."""
    u = np.asarray(fixture.opening, dtype=float)
    u = u / np.linalg.norm(u)
    hold = np.asarray(fixture.position, dtype=float)
    return Placement(fixture.id, clip, hold, hold + clip.hold_depth_m * u, u,
                     reason or fixture.reason)


def board_placements(layout: Layout, clips: dict[str, ClipType], holder_clip: ClipType,
                     with_end: bool, turned_start: bool = True) -> tuple[Placement, ...]:
    """Every placement in the order of the shape: ``A0``, the fixtures, then ``AE``.

    Args:
        layout: The planned layout.
        clips: The clip type of each fixture, by id.
        holder_clip: The clip type of the holders.
        with_end: Whether the cell has the end holder ``AE``.
        turned_start: Whether ``A0``'s axis is turned toward F1, as the cell's
            (``RouteFeatures.turned_start``).
    """
    start = place(assistive_fixture(layout, turned_start), holder_clip, HOLDER_REASON)
    middle = tuple(place(f, clips[f.id]) for f in layout.fixtures)
    end = (place(assistive_end_fixture(layout), holder_clip, HOLDER_REASON),) if with_end else ()
    return (start, *middle, *end)
