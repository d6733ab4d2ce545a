"""The true wrench on each hand: its contacts plus the applied forces, at the flange, board axes.

Ground truth for scoring, recording and tests (the controller never reads it), yet the cell
reports it every tick. Most ticks no contact touches a hand (the cable lies on the board, the
fingers are in the air), so :class:`HandWrenches` first tests, in one compiled pass over the
tick's contacts and the applied forces (``xfrc_applied``), whether any contact touches a hand
and any force is applied, and makes no arrays at all when neither; only then are the contacts
sorted by hand (one table lookup for both arms) and a hand's forces summed. The sums a hand in
contact gets are the ones it got before this pre-test.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
from numba import types

from core.control.jit import IN2, kernel
from core.sim.contact import contact_wrenches_local
from core.sim.scene import ArmHandle

_GEOM_PAIRS = types.Array(types.int32, 2, "A", readonly=True)
_OWNERS = types.Array(types.int8, 1, "A", readonly=True)
#: What :func:`hand_test` found: some contact touches a hand; some body has an applied force.
TOUCHING, APPLIED = 1, 2


@kernel(_GEOM_PAIRS, _OWNERS, IN2)
def hand_test(geom_pairs: np.ndarray, owner: np.ndarray, xfrc_applied: np.ndarray) -> int:
    """:data:`TOUCHING` plus :data:`APPLIED`, or 0, for the tick's contacts and forces.

    ``geom_pairs`` (ncon, 2) are the contacts' geoms (-1 for a flex side), ``owner`` the
    table of :class:`HandWrenches`. One compiled pass instead of a lookup array, two counts
    and a view in Python, on the tick's every step.
    """
    out = 0
    for k in range(geom_pairs.shape[0]):
        if owner[geom_pairs[k, 0]] != 0 or owner[geom_pairs[k, 1]] != 0:
            out = TOUCHING
            break
    for i in range(xfrc_applied.shape[0]):
        for j in range(xfrc_applied.shape[1]):
            if xfrc_applied[i, j] != 0.0:  # NaN too, as a count of non-zeros
                return out + APPLIED
    return out


class HandWrenches:
    """Contact plus applied wrench on the hand and fingers of each arm.

    Args:
        model: The compiled cell model.
        arms: The arms, in the order :meth:`compute` returns their wrenches.
    """

    def __init__(self, model: mujoco.MjModel, arms: Sequence[ArmHandle]) -> None:
        self.arms = tuple(arms)
        # Per geom, 1 + the index of the arm whose hand or fingers it belongs to, else 0; the
        # last entry serves index -1 (the flex side of a contact).
        self._owner = np.zeros(model.ngeom + 1, dtype=np.int8)
        for k, h in enumerate(self.arms):
            self._owner[:-1][np.isin(model.geom_bodyid, h.hand_bodies)] = k + 1
        self._hand_bodies = [np.asarray(h.hand_bodies) for h in self.arms]

    def compute(self, model: mujoco.MjModel, data: mujoco.MjData) -> list[np.ndarray] | None:
        """Each arm's wrench (6,) [N, N m] on its hand for the current contacts and forces.

        None when every wrench is zero: no contact touches a hand and no force is applied to
        any body (most ticks), so the caller makes no arrays for them.
        """
        found = hand_test(data.contact.geom, self._owner, data.xfrc_applied)
        if not found:
            return None
        totals = [np.zeros(6) for _ in self.arms]
        owner = self._owner[data.contact.geom] if found & TOUCHING else None  # (ncon, 2)
        for k, h in enumerate(self.arms):
            if owner is not None:
                self._add_contacts(model, data, h, owner == k + 1, totals[k])
            if found & APPLIED:
                self._add_applied(data, h, self._hand_bodies[k], totals[k])
        return totals

    @staticmethod
    def _add_contacts(model: mujoco.MjModel, data: mujoco.MjData, h: ArmHandle,
                      mine: np.ndarray, total: np.ndarray) -> None:
        """Add to ``total`` the contacts whose sides ``mine`` (ncon, 2) marks as ``h``'s hand."""
        # Skip contacts not touching this hand, and the fingers touching each other.
        hits = np.flatnonzero(mine[:, 0] != mine[:, 1])
        if not hits.size:
            return
        origin = data.xpos[h.flange_body]
        local = contact_wrenches_local(model, data, hits)  # (K, 6)
        frames = data.contact.frame[hits].reshape(-1, 3, 3)  # rows: contact axes, world
        # The contact force acts on object 2 along +normal; object 1 the opposite.
        sign = np.where(mine[hits, 1], 1.0, -1.0)[:, None]
        f = sign * np.einsum("kij,ki->kj", frames, local[:, :3])  # (K, 3)
        tq = sign * np.einsum("kij,ki->kj", frames, local[:, 3:])
        lever = data.contact.pos[hits] - origin
        total[:3] = f.sum(axis=0)
        total[3:] = tq.sum(axis=0) + cross_rows(lever, f).sum(axis=0)

    @staticmethod
    def _add_applied(data: mujoco.MjData, h: ArmHandle, bodies: np.ndarray,
                     total: np.ndarray) -> None:
        """Add to ``total`` the forces applied to ``h``'s hand bodies, moved to the flange."""
        if not data.xfrc_applied[bodies].any():
            return
        origin = data.xpos[h.flange_body]
        for body in h.hand_bodies:
            f, tq = data.xfrc_applied[body, :3], data.xfrc_applied[body, 3:]
            total[:3] += f
            total[3:] += tq + cross(data.xipos[body] - origin, f)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (np.cross costs ~20 us per call)."""
    return np.array([
        a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]
    ])


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross products of two (K, 3) arrays (np.cross's axis handling costs more)."""
    return np.column_stack([
        a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
        a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
        a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0],
    ])
