"""Which arm leads at a fixture: the non-crossing assignment of the arms to the two grasps.

At each fixture one arm holds the cable on the head side of the clip (the leader, at x'_1) and
the other grasps it on the tail side (the follower, at x'_2). The two Pandas stand on the
board's long sides facing each other, so with the roles fixed for the whole route an arm
sometimes reaches across the board past the other's hand: in the demo route the leader's
forearm stood where the follower had to come down (0 of 46 follower IK goals free, measured).

Assigning the arms to the two grasps by the least total reach, base to grasp in the board
plane, avoids that: a minimum-length matching of two points to two points never has crossing
segments (if base a -> p and base b -> q crossed at X, then |a q| + |b p| <= |a X| + |X q| +
|b X| + |X p|, strictly shorter unless the four are collinear). The arms' shadows on the board
then do not cross. A swap costs a handover (:class:`core.tasks.routing.Router`), so it is made
only when it shortens the total reach by more than a margin.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from core import validate
from core.errors import ParameterError
from core.sim.scene import ARM_NAMES
from core.skills.roles import ArmRoles


class RoleChoice(NamedTuple):
    """The roles chosen for one fixture and what they were chosen by.

    Attributes:
        roles: The arm in each role.
        reach_m: Total base-to-grasp distance in the board plane of ``roles``, in [m].
        other_reach_m: The same for the other assignment, in [m].
        handover: The roles differ from the arms' present ones: the cable changes hands.
    """

    roles: ArmRoles
    reach_m: float
    other_reach_m: float
    handover: bool


def choose_roles(bases_xy: Mapping[str, np.ndarray], head_side_xy: np.ndarray,
                 tail_side_xy: np.ndarray, current: ArmRoles,
                 min_gain_m: float = 0.05) -> RoleChoice:
    """The roles for a fixture: the shorter total reach, unless it saves under ``min_gain_m``.

    Args:
        bases_xy: Each arm's base position (2,) in the board plane, by arm name, in [m].
        head_side_xy: The leader's grasp x'_1 beyond the clip (2,), in [m].
        tail_side_xy: The follower's grasp x'_2 before the clip (2,), in [m].
        current: The roles the arms play now.
        min_gain_m: Least saving in total reach that is worth a handover, in [m].

    Returns:
        The chosen roles (``current`` unless the other assignment is shorter by more than
        ``min_gain_m``) with both assignments' reaches.

    Raises:
        ParameterError: A base is missing or a point is not a finite 2-vector.
    """
    validate.non_negative("min_gain_m", min_gain_m)
    missing = [a for a in ARM_NAMES if a not in bases_xy]
    if missing:
        raise ParameterError(f"choose_roles needs the base of every arm {ARM_NAMES}; "
                             f"missing {missing}")
    points = {name: _xy(name, value) for name, value in
              (("head_side_xy", head_side_xy), ("tail_side_xy", tail_side_xy))}
    bases = {a: _xy(f"bases_xy[{a!r}]", bases_xy[a]) for a in ARM_NAMES}

    def reach(roles: ArmRoles) -> float:
        return float(np.linalg.norm(bases[roles.leader] - points["head_side_xy"])
                     + np.linalg.norm(bases[roles.follower] - points["tail_side_xy"]))

    other = current.swapped
    keep, swap = reach(current), reach(other)
    chosen = other if swap < keep - min_gain_m else current
    return RoleChoice(chosen, reach(chosen), reach(chosen.swapped), chosen != current)


def _xy(name: str, value: np.ndarray) -> np.ndarray:
    v = np.asarray(value, dtype=float).reshape(-1)[:2]
    if v.shape != (2,) or not np.all(np.isfinite(v)):
        raise ParameterError(f"{name} must be a finite point in the board plane, got {value!r}")
    return v
