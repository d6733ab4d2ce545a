"""A move of one arm to a TCP pose: IK goal selection, then a joint-space path to it.

The IK solutions of the target (and, for a parallel gripper, of the target turned half a turn
about the tool axis, which grasps the same) are sorted by their joint distance from the start,
those that leave the wrist (joint 7) room to turn first; the nearest collision-free ones are
tried in turn as goals of :class:`~core.motion.rrt.JointPlanner`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from core import validate
from core.errors import PlanningError
from core.motion.ik import IkResult, IkSolver
from core.motion.rrt import JointPath, JointPlanner

_HALF_TURN_Z = np.diag([-1.0, -1.0, 1.0, 1.0])
WRIST_JOINT = 6  # joint 7, the flange's turn about the tool axis


@dataclass(frozen=True)
class PoseMove:
    """A planned move to a TCP pose.

    Attributes:
        ik: The goal configuration's IK result.
        path: The joint path from the start to ``ik.q``.
        candidates: Collision-free IK goals that were available.
        ik_time_s: Wall time of the IK and goal checks, in [s].
        total_time_s: Wall time of the whole move (IK, planning, simplification), in [s].
    """

    ik: IkResult
    path: JointPath
    candidates: int
    ik_time_s: float
    total_time_s: float


class PosePlanner:
    """Plans one arm's moves to TCP poses.

    Args:
        ik: IK solver of the arm.
        planner: Joint-space planner of the same arm (its checker holds the obstacles).
        symmetric_grasp: Also accept the target turned by pi about the tool z axis.
        max_goals: How many collision-free IK goals to try before giving up.
        solutions_per_target: Distinct IK solutions sought per target orientation.
        wrist_room_rad: Goals whose wrist (joint 7) is nearer than this to either of its
            limits are tried after all others. An arm that grasps the cable at the goal turns
            its wrist with the cable's tangent as it carries it, and it cannot turn the grasp
            half a turn while holding. Joint 7's range (331 deg on the Panda) always leaves
            one of the two half turns at least 75 deg from both limits.
    """

    def __init__(
        self,
        ik: IkSolver,
        planner: JointPlanner,
        *,
        symmetric_grasp: bool = True,
        max_goals: int = 3,
        solutions_per_target: int = 4,
        wrist_room_rad: float = math.radians(70.0),
    ) -> None:
        self.ik = ik
        self.planner = planner
        self.symmetric_grasp = symmetric_grasp
        self.max_goals = validate.at_least("max_goals", max_goals, 1)
        self.solutions_per_target = validate.at_least(
            "solutions_per_target", solutions_per_target, 1
        )
        self.wrist_room_rad = validate.non_negative("wrist_room_rad", wrist_room_rad)

    def plan(self, q_start: np.ndarray, T_board_tcp: np.ndarray) -> PoseMove:
        """Plan from ``q_start`` (7,) [rad] to the TCP pose ``T_board_tcp`` (4, 4).

        Raises:
            PlanningError: No collision-free IK solution, or no path to any tried goal.
        """
        t0 = time.perf_counter()
        q_start = np.asarray(q_start, dtype=float)
        targets = [np.asarray(T_board_tcp, dtype=float)]
        if self.symmetric_grasp:
            targets.append(targets[0] @ _HALF_TURN_Z)
        found = [
            r for T in targets
            for r in self.ik.solutions(T, q_ref=q_start, max_solutions=self.solutions_per_target)
        ]
        found.sort(key=lambda r: (self.wrist_room(r.q) < self.wrist_room_rad,
                                  float(np.linalg.norm(r.q - q_start))))
        checker = self.planner.checker
        goals = [r for r in found if checker.is_free(r.q)]
        ik_time = time.perf_counter() - t0
        if not goals:
            why = "no IK solution"
            if found:
                pairs = sorted({f"{c.arm_geom} / {c.other_geom}"
                                for r in found for c in checker.contacts(r.q)})
                why = f"all {len(found)} IK solutions collide ({', '.join(pairs[:4])})"
            raise PlanningError(
                f"cannot reach the TCP pose at {np.round(targets[0][:3, 3], 3).tolist()} m: {why}"
            )
        errors = []
        for goal in goals[: self.max_goals]:
            try:
                path = self.planner.plan(q_start, goal.q)
            except PlanningError as exc:
                errors.append(str(exc))
                continue
            return PoseMove(goal, path, len(goals), ik_time, time.perf_counter() - t0)
        raise PlanningError(
            f"no joint path to any of {len(errors)} IK goals: " + "; ".join(errors)
        )

    def wrist_room(self, q: np.ndarray) -> float:
        """How far joint 7 of ``q`` (7,) [rad] is from its nearer limit, in [rad]."""
        lo, hi = self.ik.model.arm_limits[:, WRIST_JOINT]
        return float(min(q[WRIST_JOINT] - lo, hi - q[WRIST_JOINT]))
