"""A move of one arm to a TCP pose: IK goal selection, then a joint-space path to it.

The IK solutions of the target (and, for a parallel gripper, of the target turned half a turn
about the tool axis, which grasps the same) are sorted by their joint distance from the start
(for an arm that will carry the cable, those that leave the wrist, joint 7, room for the turns
of the carry first); the nearest collision-free ones are tried in turn as goals of
:class:`~core.motion.rrt.JointPlanner`.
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
        wrist_room_rad: For a move whose caller announces the turns after it (see
            :meth:`plan`): goals that leave the wrist (joint 7) this much room from its limits
            after them are tried first, nearest first; the others follow, roomiest first. An
            arm that grasps the cable at the goal turns its wrist with the cable's tangent as
            it carries it, and it cannot turn the grasp half a turn while holding. Joint 7's
            range (331 deg on the Panda) always leaves one of the two half turns at least
            75 deg from both limits when the arm does not turn.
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

    def plan(self, q_start: np.ndarray, T_board_tcp: np.ndarray, *,
             wrist_turns_rad: tuple[float, float] | None = None) -> PoseMove:
        """Plan from ``q_start`` (7,) [rad] to the TCP pose ``T_board_tcp`` (4, 4).

        Args:
            q_start: Start joints (7,) [rad].
            T_board_tcp: Target TCP pose (4, 4).
            wrist_turns_rad: For an arm that will hold the cable after the move: the least
                and the most its tool will turn about its own z axis after the goal, relative
                to it, in [rad]. Goals are then ordered by the wrist's room after each turn
                (joint 7 turns the flange about that axis, about one for one), see
                ``wrist_room_rad``. None: nearest first, whatever the wrist (an empty-handed
                move can turn its grasp half a turn before it takes the cable).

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
        turns = None if wrist_turns_rad is None else (min(wrist_turns_rad), 0.0,
                                                      max(wrist_turns_rad))

        def key(r: IkResult) -> tuple[float, float]:
            distance = float(np.linalg.norm(r.q - q_start))
            if turns is None:
                return 0.0, distance
            room = min(self.wrist_room(r.q, t) for t in turns)
            return -min(room, self.wrist_room_rad), distance

        found.sort(key=key)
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

    def wrist_room(self, q: np.ndarray, turn_rad: float = 0.0) -> float:
        """How far joint 7 of ``q`` (7,) [rad] is from its nearer limit, in [rad].

        ``turn_rad`` is added to joint 7 first; the room is negative past a limit.
        """
        lo, hi = self.ik.model.arm_limits[:, WRIST_JOINT]
        q7 = float(q[WRIST_JOINT]) + turn_rad
        return min(q7 - lo, hi - q7)
