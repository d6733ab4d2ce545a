"""Collision checks of one arm's configuration against the work cell, in MuJoCo.

The checker owns a private copy of the cell's compiled model whose contact filter is rewritten
so that ``mj_collision`` only produces the pairs planning cares about:

- the planned arm against every other collidable geom (board, table, fixtures and their clips,
  the other arm), and
- the planned arm against itself (non-adjacent links; the hand and fingers are one rigid
  gripper and are not tested against each other).

Everything else is switched off: the cable (its flex, and any body the caller names), pairs of
obstacles among themselves, and visual geoms. Obstacles are wherever the last :meth:`sync` put
them (the other arm's current joints, the clip jaws), so a check costs one ``mj_kinematics`` and
one ``mj_collision`` (about 10-20 us). A configuration is in collision when any enabled pair is
closer than ``clearance_m`` (MuJoCo reports such pairs through the planned arm's geom margin).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterable
from dataclasses import dataclass

import mujoco
import numpy as np

from core import validate
from core.control.robot_model import ARM_DOF
from core.errors import ParameterError
from core.sim.scene import ArmHandle

# contype / conaffinity of the private model's geom groups; a pair collides when
# (contype1 & conaffinity2) | (contype2 & conaffinity1) != 0. Bit 1: "is an obstacle",
# bit 2: "is a moving link", bit 4: "is the arm's fixed base". MuJoCo's parent-child filter does
# not apply to children of world-welded bodies, so link 1 must skip the base by these bits.
_OBSTACLE = (0, 1)  # hit by every moving part of the planned arm, never by each other
_BASE = (0, 4)  # the planned arm's world-welded base: hit by links beyond link 1 and the gripper
_FIRST_LINK = (1 | 2, 2)  # the link on the base: hits obstacles and further links
_LINK = (1 | 2 | 4, 2)  # further links: hit obstacles, the base and each other
_GRIPPER = (1 | 2 | 4, 0)  # hand and fingers: like links, but not each other (one rigid part)
_OFF = (0, 0)


@dataclass(frozen=True)
class Contact:
    """One colliding pair found by :meth:`CollisionChecker.contacts`.

    Attributes:
        arm_geom: Name of the planned arm's geom (or its body's name if the geom is unnamed).
        other_geom: Name of the obstacle geom (or its body's name if the geom is unnamed).
        distance_m: Signed distance of the pair, negative when penetrating, in [m].
    """

    arm_geom: str
    other_geom: str
    distance_m: float


class CollisionChecker:
    """Checks 7-dof configurations of one arm against the work cell, ignoring the cable.

    Args:
        model: The cell's compiled model (not modified; the checker works on a copy).
        arm: Handle of the arm whose configurations are checked.
        clearance_m: Pairs closer than this count as colliding, in [m].
        ignore_bodies: Names of further bodies whose geoms are not obstacles (cable parts).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        arm: ArmHandle,
        clearance_m: float = 0.0,
        ignore_bodies: Iterable[str] = (),
    ) -> None:
        self.clearance_m = validate.non_negative("clearance_m", clearance_m)
        self.arm = arm
        self.model = copy.copy(model)
        m = self.model
        group, on_arm = _body_groups(m, arm, ignore_bodies)
        collidable = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
        bits = np.where(collidable[:, None], group[m.geom_bodyid], _OFF)
        self._arm_geom = collidable & on_arm[m.geom_bodyid]
        m.geom_contype[:] = bits[:, 0]
        m.geom_conaffinity[:] = bits[:, 1]
        m.flex_contype[:] = 0
        m.flex_conaffinity[:] = 0
        m.geom_margin[self._arm_geom] = self.clearance_m
        m.geom_gap[self._arm_geom] = 0.0
        self.data = mujoco.MjData(m)
        self._qadr = np.asarray(arm.qpos_adr[:ARM_DOF])
        self.checks = 0

    def sync(self, qpos: np.ndarray) -> None:
        """Place every obstacle (and the arm's fingers) as in a full ``qpos`` (nq,) of the cell."""
        qpos = np.asarray(qpos, dtype=float).reshape(-1)
        if qpos.size != self.model.nq:
            raise ParameterError(
                f"qpos must have the model's {self.model.nq} values, got {qpos.size}"
            )
        self.data.qpos[:] = qpos

    def set_joints(self, arm: ArmHandle, q: np.ndarray) -> None:
        """Place another arm's 7 joints (and leave its fingers) at ``q`` (7,) in [rad]."""
        self.data.qpos[np.asarray(arm.qpos_adr[:ARM_DOF])] = _joints(q)

    def set_fingers(self, arm: ArmHandle, opening_m: float) -> None:
        """Set both finger slides of ``arm`` to ``opening_m`` each (0 closed, 0.04 open) in [m]."""
        self.data.qpos[np.asarray(arm.qpos_adr[ARM_DOF:])] = validate.in_range(
            "finger opening", opening_m, 0.0, 0.04
        )

    def is_free(self, q: np.ndarray) -> bool:
        """Whether the planned arm at ``q`` (7,) [rad] keeps ``clearance_m`` from everything."""
        self._collide(q)
        return self.data.ncon == 0

    def contacts(self, q: np.ndarray) -> tuple[Contact, ...]:
        """The colliding pairs of the planned arm at ``q`` (7,) [rad] (for diagnostics)."""
        self._collide(q)
        out = []
        for c in self.data.contact[: self.data.ncon]:
            g_arm, g_other = (c.geom1, c.geom2) if self._arm_geom[c.geom1] else (c.geom2, c.geom1)
            out.append(Contact(self._name(g_arm), self._name(g_other), float(c.dist)))
        return tuple(out)

    def segment_free(self, q_a: np.ndarray, q_b: np.ndarray, step_rad: float) -> bool:
        """Whether every state on the straight joint segment from ``q_a`` to ``q_b`` is free.

        States are checked every ``step_rad`` of the largest joint motion, both ends included,
        in an order that visits the middle early (a colliding segment usually fails fast).
        """
        validate.positive("step_rad", step_rad)
        q_a, q_b = _joints(q_a), _joints(q_b)
        n = max(1, math.ceil(float(np.max(np.abs(q_b - q_a))) / step_rad))
        return all(self.is_free(q_a + (q_b - q_a) * (k / n)) for k in _bisection_order(n))

    def _collide(self, q: np.ndarray) -> None:
        self.data.qpos[self._qadr] = q
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_collision(self.model, self.data)
        self.checks += 1

    def _name(self, geom: int) -> str:
        name = self.model.geom(geom).name
        return name or self.model.body(self.model.geom_bodyid[geom]).name


def _body_groups(
    m: mujoco.MjModel, arm: ArmHandle, ignore_bodies: Iterable[str]
) -> tuple[np.ndarray, np.ndarray]:
    """Contact bits (nbody, 2) of every body's geoms, and which bodies are the arm's (nbody,)."""
    group = np.tile(np.array(_OBSTACLE), (m.nbody, 1))
    for name in ignore_bodies:
        group[m.body(name).id] = _OFF
    on_arm = m.body_rootid == m.body_rootid[arm.flange_body]
    base = on_arm & (m.body_weldid == 0)
    first = on_arm & ~base & base[m.body_parentid]
    group[on_arm] = _LINK
    group[base] = _BASE
    group[first] = _FIRST_LINK
    group[list(arm.hand_bodies)] = _GRIPPER
    return group, on_arm


def _bisection_order(n: int) -> list[int]:
    """Indices 0..n, ends first, then midpoints of ever finer halvings."""
    order, seen = [0, n], {0, n}
    queue = [(0, n)]
    while queue:
        lo, hi = queue.pop(0)
        if hi - lo < 2:
            continue
        mid = (lo + hi) // 2
        if mid not in seen:
            seen.add(mid)
            order.append(mid)
        queue += [(lo, mid), (mid, hi)]
    return order


def _joints(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=float).reshape(-1)
    if q.size != ARM_DOF or not np.all(np.isfinite(q)):
        raise ParameterError(f"q must be {ARM_DOF} finite joint angles, got {q!r}")
    return q
