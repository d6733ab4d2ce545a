"""The task planner: route a cable through every planned fixture (paper, "Skill-based planning").

One concept per module: the fixture goal (:mod:`.goal`), paths along V* (:mod:`.paths`), the
perceiver (:mod:`.perceiver`), arm motion and planning (:mod:`.motion`, :mod:`.arm_planning`),
the skill selection (:mod:`.task_planner`), the skills on the cell (:mod:`.tracking`,
:mod:`.fixing`, :mod:`.exchange`), the additions around clip fixing (:mod:`.leveling`,
:mod:`.straighten`, :mod:`.taut`), the fixture loop (:mod:`.fixture_loop`) and the router over
its state (:mod:`.router`).
"""

from core.tasks.routing.goal import MAX_CORNER_ANGLE_RAD, FixtureGoal, corner_clearance
from core.tasks.routing.perceiver import PerceptionStats
from core.tasks.routing.result import Progress, RouteResult
from core.tasks.routing.router import Router, RouteState, route
from core.tasks.routing.task_planner import ClipFailed, GraspMissed, Skill, select_skill

__all__ = [
    "MAX_CORNER_ANGLE_RAD",
    "ClipFailed",
    "FixtureGoal",
    "GraspMissed",
    "PerceptionStats",
    "Progress",
    "RouteResult",
    "RouteState",
    "Router",
    "Skill",
    "corner_clearance",
    "route",
    "select_skill",
]
