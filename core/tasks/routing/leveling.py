"""Entry levelling: the taut segment brought to the clip's entry height by looks, on its way in.

The arms hold the cable at the entry height at their grasps (:meth:`Motion.entry_tcp_z`), but
where the segment crosses the clip it can lie millimetres off: it sits a little lower or
higher in the fingers than the grasp's look said, it sags, and the impedance springs yield to
its pull. The mouth's gap is narrower than the cable, so a cable that meets the lips more than
about a lip radius off their middle is pushed along the lower or upper jaw's round instead of
between the lips, and slides under or over the clip. The stretch changes the height (a taut
segment sags less), so the height is measured after it: while the skill establishes contact,
the camera looks at S_t's crossing of the clip's middle plane in front of the mouth, and the
skill's plant moves both arms' targets up or down by its height error, a bounded step per
look, until the perceived crossing is within the camera's accuracy or the looks are spent.
Only a successful look moves the arms; a carried estimate says nothing new about the height.
"""

from __future__ import annotations

import numpy as np

from core.shape.curve import plane_crossing_segments, plane_crossings
from core.sim.clip import ClipHandle
from core.skills.cell_plant import CellPlant

#: Looks per clip fixing, in [-].
LEVEL_LOOKS = 4
#: Simulated time between looks, in [s]: a move settles, and at the approach speed of 10 mm/s
#: the cable comes about 15 mm closer to the mouth over the looks.
LEVEL_PERIOD_S = 0.3
#: Height error within which the cable counts as level, in [m]: the camera's depth accuracy.
LEVEL_TOLERANCE_M = 0.001
#: Largest move per look, in [m]: a look that is badly off moves the arms only so far.
LEVEL_STEP_MAX_M = 0.003
#: Where in front of the lip line the crossing is taken, in [m]: from a cable's radius (nearer,
#: the lips hide it or it already touches them) to the held segment's start in front of the
#: mouth.
LEVEL_FRONT_M = (0.002, 0.05)


def entry_height_error(clip: ClipHandle, centreline: np.ndarray,
                       observed: np.ndarray | None = None) -> float | None:
    """Height [m] of ``centreline``'s crossing of ``clip``'s middle plane above its entry.

    The crossing nearest the lip line among those :data:`LEVEL_FRONT_M` in front of it; None
    if the centre line does not cross there. With ``observed`` (V,) only crossings on
    segments whose both ends the camera saw count. Pure geometry of the clip's planned pose
    and the given centre line (V, 3) [m].
    """
    local = clip.to_clip(centreline)
    crossings = plane_crossings(local, axis=1)  # (K, 3): depth x, 0, z
    if observed is not None:
        starts = plane_crossing_segments(local, axis=1)
        seen = np.asarray(observed, dtype=bool)
        crossings = crossings[seen[starts] & seen[starts + 1]]
    near, far = LEVEL_FRONT_M
    front = crossings[(crossings[:, 0] > near) & (crossings[:, 0] < far)]
    if not len(front):
        return None
    return float(front[int(np.argmin(front[:, 0])), 2])


class EntryLeveller:
    """Looks and height moves while the skill establishes contact (see the module).

    Args:
        clip: The clip being fixed.
        plant: The skill's plant, whose targets the moves shift.
        seen_only: Use only the crossings the camera saw (``seen_level``): a tracker's bridge
            across the arms' occlusion runs straight and at one height, and can cross the
            clip's plane far from where the cable does. A look without a seen crossing then
            says nothing and the levelling goes on; without it such a look ends it.
    """

    def __init__(self, clip: ClipHandle, plant: CellPlant, *, seen_only: bool = False) -> None:
        self.clip = clip
        self.plant = plant
        self.seen_only = seen_only
        self.looks = 0
        self.done = False
        self.last_error_m: float | None = None
        self._last_s: float | None = None

    def due(self, t_s: float) -> bool:
        """Whether a look is due at simulated time ``t_s`` [s]."""
        if self.done or self.looks >= LEVEL_LOOKS:
            return False
        return self._last_s is None or t_s - self._last_s >= LEVEL_PERIOD_S - 1e-9

    def level(self, t_s: float, shape: np.ndarray | None,
              observed: np.ndarray | None = None) -> float | None:
        """Take the look made at ``t_s`` (None: it failed); the move made [m], or None.

        The look's height error is kept in :attr:`last_error_m`. Ends the levelling when the
        crossing is within :data:`LEVEL_TOLERANCE_M` or gone (with ``seen_only``, gone from
        the points ``observed`` (V,) marks as seen: the levelling goes on).
        """
        self.looks += 1
        self._last_s = t_s
        if shape is None:
            return None
        error_m = self.last_error_m = entry_height_error(
            self.clip, shape, observed if self.seen_only else None)
        if error_m is None and self.seen_only:
            return None  # the crossing was not seen: the next look may see it
        if error_m is None or abs(error_m) <= LEVEL_TOLERANCE_M:
            self.done = True
            return None
        step_m = float(np.clip(-error_m, -LEVEL_STEP_MAX_M, LEVEL_STEP_MAX_M))
        self.plant.offset(np.array([0.0, 0.0, step_m]))
        return step_m
