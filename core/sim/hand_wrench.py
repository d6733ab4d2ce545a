"""The true wrench on each hand: its contacts plus the applied forces, at the flange, board axes.

Ground truth for scoring, recording and tests (the controller never reads it), yet the cell
reports it every tick. Most ticks no contact touches a hand (the cable lies on the board, the
fingers are in the air), so :class:`HandWrenches` first sorts the tick's contacts by the hand
they touch in one table lookup for both arms, and works out a hand's contact forces only when
some contact touches it; the applied forces (``xfrc_applied``) are tested for all bodies at
once the same way. The sums a hand in contact gets are the ones it got before this pre-test.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from core.sim.contact import contact_wrenches_local
from core.sim.scene import ArmHandle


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
        touching = False
        if data.ncon:
            owner = self._owner[data.contact.geom[: data.ncon]]  # (ncon, 2)
            touching = np.count_nonzero(owner) > 0  # any(), without a ufunc reduction
        applied = np.count_nonzero(data.xfrc_applied) > 0
        if not (touching or applied):
            return None
        totals = [np.zeros(6) for _ in self.arms]
        for k, h in enumerate(self.arms):
            if touching:
                self._add_contacts(model, data, h, owner == k + 1, totals[k])
            if applied:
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
