"""The router on the simulated cell: the handover (the leader lays the head down, the other
arm picks it up), where it lays the head down, and the seat seen in S_t."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.shape.curve import arc_length
from core.shape.loaders import load_shape
from core.tasks.grasp import fingertip_depth_m
from core.tasks.role_assignment import RoleChoice
from core.tasks.route_params import RouteParams
from core.tasks.routing import Router, exchange, fixing
from core.tasks.trajectory import SpeedLimits


def _held_vertex(router: Router, arm: str) -> int:
    """Index of the cable vertex nearest ``arm``'s TCP."""
    state = router.cell.state()
    return int(np.argmin(np.linalg.norm(state.cable_vertices - state.arm(arm).tcp_position,
                                        axis=1)))


@pytest.fixture(scope="module")
def handed_over() -> Router:
    """A router whose leader grasped the head, then handed it over before the first fixture."""
    layout = plan_fixtures(load_shape("assets/shapes/route_demo.csv", scale=1.0),
                           PlanParams(gripper=0.13))
    arc = arc_length(layout.points)
    keep = arc <= layout.fixtures[0].arc_length + 0.1
    layout = dataclasses.replace(layout, points=layout.points[keep],
                                 length=float(arc[keep][-1]), fixtures=layout.fixtures[:1])
    params = RouteParams(speed=SpeedLimits(0.25, 0.8))
    router = Router(layout, params, record=False)
    router.first = router.roles  # the arm nearer the first fixture's head side leads
    router.grasp_head()
    router.held_before = _held_vertex(router, router.first.leader)
    goal = router.goal(0)
    exchange.hand_over(router, goal, RoleChoice(router.first.swapped, 1.0, 1.1, handover=True))
    router.laid = router.cell.state().cable_vertices.copy()
    exchange.pick_up_head(router, goal)
    state = router.cell.state().arm(router.first.follower)
    router.carry_turns = exchange.carry_turns(router, goal, state.T_board_tcp)
    router.q_pick_up = state.q.copy()
    return router


@pytest.mark.slow
def test_the_other_arm_holds_the_head_after_a_handover(handed_over: Router) -> None:
    router = handed_over
    giver, taker = router.first.leader, router.first.follower
    assert router.roles == router.first.swapped
    assert router.grasp.holding(router.cell, taker)
    assert not router.grasp.holding(router.cell, giver)
    # The new leader took the cable where the old one held it (within one 25 mm element) ...
    assert abs(_held_vertex(router, taker) - router.held_before) <= 1
    kinds = [e.kind for e in router.events]
    assert "handover" in kinds
    assert "perception_carried" not in kinds  # the laid head was found by the camera


@pytest.mark.slow
def test_the_pick_up_leaves_the_wrist_room_for_the_carry(handed_over: Router) -> None:
    router = handed_over
    lo, hi = router.models[router.first.follower].arm_limits[:, 6]
    turns = np.array(router.carry_turns)
    q7_after = router.q_pick_up[6] + turns
    # Held, the grasp cannot turn half a turn: joint 7 must stay inside its range all the way.
    assert np.all(q7_after > lo + 0.2) and np.all(q7_after < hi - 0.2)


@pytest.mark.slow
def test_the_head_stays_where_it_was_laid_and_the_giver_parked(handed_over: Router) -> None:
    router = handed_over
    # The held point stayed where it was let go (laid straight out of the assistive fixture,
    # the stiff cable does not spring away; it may spring up: a short span is a cantilever) ...
    laid = router.laid[router.held_before]
    assert np.linalg.norm(laid[:2] - router.state.laid_head[:2]) < 0.02
    # ... and the giving arm is back at its park pose, high over its own side of the board.
    state = router.cell.state()
    giver = router.first.leader
    park = router.models[giver].tcp_pose(np.r_[router.park_q[giver], 0.0, 0.0])
    assert np.linalg.norm(state.arm(giver).tcp_position - park[:3, 3]) < 0.01
    assert state.arm(giver).tcp_position[2] > 0.2


@pytest.mark.slow
def test_fingertips_reach_below_the_tcp(handed_over: Router) -> None:
    # example-robot-data's panda_hand_tcp lies between the pads; the finger boxes end 9.5 mm
    # lower, which is why a TCP can come no lower than that above the board.
    depths = [fingertip_depth_m(handed_over.scene, arm) for arm in ("leader", "follower")]
    assert depths == pytest.approx([0.0095, 0.0095], abs=5e-4)
    assert handed_over.motion.on_board_z() == pytest.approx(0.0095 + 0.001, abs=5e-4)


@pytest.fixture(scope="module")
def demo_router() -> Router:
    """A router over the whole demo layout, nothing moved yet."""
    layout = plan_fixtures(load_shape("assets/shapes/route_demo.csv", scale=1.0),
                           PlanParams(gripper=0.13))
    return Router(layout, RouteParams(use_perception=False), record=False)


@pytest.mark.slow
def test_the_head_is_laid_straight_out_of_each_support_clear_of_other_clips(
    demo_router: Router,
) -> None:
    router = demo_router
    board, straight = router.scene.board, 0
    for index in range(len(router.clips)):
        goal = router.goal(index)
        point, along = exchange.lay_down_target(router, goal)
        previous = router.assist if index == 0 else router.clips[index - 1]
        axis = previous.axis_world[:2] / np.linalg.norm(previous.axis_world[:2])
        if abs(along @ axis) < 1.0 - 1e-9:  # no straight-out point fits: midway to psi_i
            np.testing.assert_allclose(point, 0.5 * (goal.previous_xy + goal.mouth[:2]))
            continue
        straight += 1
        # On the board, clear of every other clip, ahead of the support along its axis.
        assert 0.03 <= point[0] <= board.length - 0.03
        assert 0.03 <= point[1] <= board.width - 0.03
        others = [c for c in router.scene.clips if c is not previous]
        assert min(np.linalg.norm(c.entry_world[:2] - point) for c in others) >= 0.07
        assert (point - goal.previous_xy) @ (goal.mouth[:2] - goal.previous_xy) > 0.0
    # Every support of the demo's planned fixtures has room straight ahead; F4, next to the
    # board's corner, may have none for the head laid toward the end fixture.
    assert straight >= len(router.layout.fixtures)



@pytest.mark.slow
def test_the_seat_is_seen_in_s_t_only_behind_the_lips_at_the_entry_height(
    demo_router: Router, monkeypatch: pytest.MonkeyPatch
) -> None:
    router = demo_router
    clip = router.clips[1]
    along = clip.axis_world
    s = np.arange(-0.1, 0.1001, 0.005)[:, None]

    def sees(point: np.ndarray) -> bool:
        shape = point + s * along  # a straight S_t across the clip's middle plane
        monkeypatch.setattr(router, "perceive", lambda: shape)
        return fixing.seated_in_perceived_shape(router, clip)

    assert sees(clip.hold_world)  # in the seat, at the fixture point
    assert sees(clip.seat_world)  # snug behind the lips, 3.5 mm behind their line
    # 1 mm behind the lip line is the seat for the simulator's vertices, within the camera's
    # error of it for S_t.
    assert not sees(clip.entry_world - 0.001 * clip.opening_world)
    assert not sees(clip.entry_world + 0.004 * clip.opening_world)  # in front of the lips
    assert not sees(clip.hold_world + np.array([0.0, 0.0, 0.008]))  # lying on the clip


@pytest.mark.slow
def test_the_leader_walks_v_star_only_to_the_follower_grasp(demo_router: Router) -> None:
    router = demo_router
    goal = router.goal(1)
    until = router.expected_grasp_xy(goal)
    shape = router.layout.points
    arc = arc_length(shape)

    def walked(path: np.ndarray) -> float:  # farthest arc length of the walk along V*
        return max(arc[int(np.argmin(np.linalg.norm(shape - T[:2, 3], axis=1)))]
                   for T in path[1:-2])

    start = router._head_grasp_pose()
    s_until = arc[int(np.argmin(np.linalg.norm(shape - until, axis=1)))]
    bounded = router.along_shape(start, goal.leader.x, router.z_entry, goal.leader.tangent,
                                 until_xy=until)
    free = router.along_shape(start, goal.leader.x, router.z_entry, goal.leader.tangent)
    assert walked(bounded) <= s_until + 1e-9 < walked(free)
    # Then straight to above x'_1 and down onto it.
    np.testing.assert_allclose(bounded[-1][:2, 3], goal.leader.x)
    np.testing.assert_allclose(bounded[-2][:2, 3], goal.leader.x)
