"""One fixture at a time: attempts, the skill selection loop, recovery, and the final release.

Each attempt first settles the roles (a handover if the other arm is the better leader, or
if the present roles found no path on the last attempt), picks the head up if no arm holds
it, then runs the skill the status calls for (:func:`task_planner.next_skill`) until the
fixture is done. A missed grasp, a clip Error or a planning failure ends the attempt: the arms
recover and the next attempt starts from a new observation.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

from core.errors import PlanningError
from core.planning.layout import Fixture
from core.skills.roles import ArmRoles
from core.tasks.routing import exchange, fixing, maintenance, straighten, taut, tracking
from core.tasks.routing.goal import FixtureGoal
from core.tasks.routing.motion import MoveBlocked
from core.tasks.routing.task_planner import (
    ClipFailed,
    FixtureStatus,
    GraspMissed,
    SeenOutOfSeat,
    next_skill,
)
from core.tasks.trajectory import PoseTrajectory

if TYPE_CHECKING:
    from core.tasks.routing.router import Router


def route_fixture(router: Router, index: int, fixture: Fixture) -> int | None:
    """Route the cable through ``fixture`` in up to ``max_attempts`` attempts.

    Returns:
        None, or (``reseat``) the index of a fixture behind seen out of its seat, which the
        router routes again before it comes back to this one.
    """
    unplannable: ArmRoles | None = None
    lost = None
    for attempt in range(1, router.params.max_attempts + 1):
        router.state = dataclasses.replace(router.state, fixture=fixture.id, attempt=attempt)
        try:
            attempt_fixture(router, index, attempt, unplannable)
            believe_clipped(router, fixture.id, "the clip-fixing skill succeeded")
            break
        except SeenOutOfSeat as exc:
            lost = exc.index
            break
        except GraspMissed as exc:
            router.event("grasp_missed", str(exc))
        except ClipFailed as exc:
            router.event("clip_error", str(exc))
            recover(router)
            # The skill's exit (contact lost) can miss a cable that did pass the lips.
            seat_look = router.params.features.seat_look
            if seat_look and fixing.seated_in_perceived_shape(router, router.clips[index]):
                believe_clipped(router, fixture.id,
                                "S_t runs through the clip's seat after the skill's Error")
                break
            continue
        except PlanningError as exc:
            router.event("planning_failed", str(exc))
            unplannable = router.state.roles
        recover(router)
    else:
        router.event("fixture_failed",
                     f"{fixture.id}: given up after {router.params.max_attempts} attempts")
    router.state = dataclasses.replace(router.state, fixture=None, attempt=0)
    return lost


def believe_clipped(router: Router, fixture_id: str, why: str) -> None:
    """Record that the router believes ``fixture_id`` clipped, and why."""
    router.state = dataclasses.replace(router.state,
                                       believed=router.state.believed | {fixture_id})
    router.event("clipped", f"{fixture_id}: {why}")


def attempt_fixture(router: Router, index: int, attempt: int,
                    unplannable: ArmRoles | None = None) -> None:
    """One pass of the skill selection loop at fixture ``index``."""
    goal = router.goal(index)
    choice = router.choose_roles(goal, attempt, gain_m=router.params.handover_gain_m,
                                 avoid=unplannable)
    if choice.handover:
        exchange.hand_over(router, goal, choice)
    if not router.motion.holding(router.state.roles.leader):
        exchange.pick_up_head(router, goal)
    follower = router.state.roles.follower
    status = FixtureStatus()
    grasp_z = router.z_entry
    while (skill := next_skill(status)) != "done":
        router.event("skill", f"{router.state.fixture}: {skill}")
        if skill == "shape_tracking":
            tracking.track_leader(router, goal)
            maintenance.check_behind(router, index)
            grasp_z = tracking.move_follower_to_grasp(router, index, goal, attempt)
            status = dataclasses.replace(status, head_at_pose=True, follower_at_pose=True)
        elif skill == "grasp":
            if not router.motion.close_gripper(follower, cable_z_m=grasp_z):
                router.let_go_missed(follower, "the follower")
            status = dataclasses.replace(status, follower_holding=True)
        elif skill == "clip_fixing":
            fixing.align(router, goal)
            fixing.relax(router, goal)
            straighten.straighten(router, goal)
            runner = fixing.fix_clip(router, goal)
            if not runner.succeeded:
                raise ClipFailed(f"{router.state.fixture}: the clip-fixing skill ended in "
                                 f"Error{fixing.why(runner)}")
            status = dataclasses.replace(status, fixed=True)
        else:  # release
            release_follower(router, follower, goal)
            status = dataclasses.replace(status, follower_holding=False)


def release_follower(router: Router, follower: str, goal: FixtureGoal) -> None:
    """The follower lets go of the clipped cable and goes home (or waits above the clip).

    With ``unwrap`` its grasp first moves back to the seat's line (:func:`fixing.unwrap`).
    Then the leader draws the span behind the clip taut (``draw_taut``), with the follower
    out of the camera's view.
    """
    fixing.unwrap(router, goal.clip, follower)
    fixing.release_tension(router, follower)
    router.event("released", f"{router.state.fixture}: the follower let go")
    try:
        router.go_home(follower)
    except PlanningError as exc:
        # The cable is clipped: a follower that cannot get home past the leader's arm waits
        # above the clip and plans from there for the next fixture.
        router.event("planning_failed", f"follower home (stays above): {exc}")
    taut.draw_taut(router, goal)


def recover(router: Router) -> None:
    """After a failed attempt: the follower lets go and goes home, the leader goes up.

    A leader that holds nothing (a missed pick up) parks: low over the head it would hide the
    head from the camera.
    """
    router.status("recover")
    motion = router.motion
    roles = router.state.roles
    fixing.release_tension(router, roles.follower)
    try:
        router.go_home(roles.follower)
    except PlanningError as exc:
        router.event("planning_failed", f"follower home: {exc}")
    if motion.holding(roles.leader):
        motion.lift(roles.leader, 0.0, to_height=motion.z_free_m)
        return
    motion.lift(roles.leader, 0.04)
    try:
        router.go_home(roles.leader)
    except PlanningError as exc:
        router.event("planning_failed", f"leader home: {exc}")


def finish(router: Router) -> None:
    """The leader lets go of the head; the cable settles.

    With the end fixture believed clipped the head is held there and the leader only opens;
    else it lays the head at the shape's end first. With ``carry_guard`` a lay that meets a
    force it did not plan for stops, and the head is let go where it is: pressing on would
    tear the cable out of the clips it runs through.
    """
    motion = router.motion
    leader = router.state.roles.leader
    end = router.route_fixtures[-1]
    has_end = len(router.clips) > len(router.layout.fixtures)
    if not (has_end and end.id in router.state.believed):
        motion.node = "shape_tracking"
        router.status("laying the end")
        points = router.layout.points
        here = router.cell.state().arm(leader).T_board_tcp
        path = router.along_shape(here, points[-1], motion.entry_tcp_z(leader),
                                  points[-1] - points[-2])
        try:
            motion.move({leader: PoseTrajectory(path, router.params.speed)},
                        guard_N=tracking.carry_guard_N(router))
        except MoveBlocked as exc:
            router.event("planning_failed", f"laying the end: {exc}; the head is let go there")
    motion.open(leader)
    motion.lift(leader, 0.05)
    where = "past the end fixture" if has_end and end.id in router.state.believed else (
        "at the shape's end")
    router.event("released", f"the leader let go of the head {where}")
    motion.node = "done"
    motion.idle(router.params.settle_s)
