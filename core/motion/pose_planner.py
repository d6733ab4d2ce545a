"""A move of one arm to a TCP pose: IK goal selection, then a joint-space path to it.

The IK solutions of the target (and, for a parallel gripper, of the target turned half a turn
about the tool axis, which grasps the same) are sorted by their joint distance from the start;
the nearest collision-free ones are tried in turn as goals of
:class:`~core.motion.rrt.JointPlanner`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from core import validate
from core.errors import PlanningError
from core.motion.ik import IkResult, IkSolver
from core.motion.rrt import JointPath, JointPlanner

_HALF_TURN_Z = np.diag([-1.0, -1.0, 1.0, 1.0])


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
    """

    def __init__(
        self,
        ik: IkSolver,
        planner: JointPlanner,
        symmetric_grasp: bool = True,
        max_goals: int = 3,
        solutions_per_target: int = 4,
    ) -> None:
        self.ik = ik
        self.planner = planner
        self.symmetric_grasp = symmetric_grasp
        self.max_goals = validate.at_least("max_goals", max_goals, 1)
        self.solutions_per_target = validate.at_least(
            "solutions_per_target", solutions_per_target, 1
        )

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
        found.sort(key=lambda r: float(np.linalg.norm(r.q - q_start)))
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
