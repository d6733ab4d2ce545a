"""The routing cell in simulation: the assistive fixture, grasps and pull-through, retries."""

from __future__ import annotations

import numpy as np
import pytest
from route_layouts import one_fixture_layout  # tests/ is on sys.path

from core.skills.roles import ArmRoles
from core.tasks.route_params import RouteParams
from core.tasks.routing import GraspMissed, Router, fixing, fixture_loop, tracking
from core.tasks.trajectory import SpeedLimits


@pytest.fixture(scope="module")
def carried() -> Router:
    """A router whose leader grasped the head and carried it to its pose at the fixture."""
    params = RouteParams(use_perception=False, speed=SpeedLimits(0.25, 0.8))
    router = Router(one_fixture_layout(), params, record=False)
    axis = router._head_pose[:2, 0]  # the head grasp's tool x lies along the cable
    seat = router.assist.seat_world[:2]
    router.behind_before = float(np.max(-(router.cell.state().cable_vertices[:, :2] - seat) @ axis))
    router.grasp_head()
    router.held_after_grasp = router.grasp.holding(router.cell, router.roles.leader)
    router.track_leader(0)
    return router


@pytest.mark.slow
def test_leader_draws_the_cable_through_the_assistive_fixture(carried: Router) -> None:
    router = carried
    assert router.held_after_grasp
    state = router.cell.state()
    assert router.grasp.holding(router.cell, router.roles.leader)
    vertices = state.cable_vertices
    # The head is still in the fingers, at the leader's x'_1 beyond the first fixture ...
    gap = np.linalg.norm(vertices - state.arm(router.roles.leader).tcp_position, axis=1).min()
    assert gap < 0.015
    x_h = state.arm(router.roles.leader).tcp_position[:2]
    assert np.linalg.norm(x_h - router.goal(0).leader.x) < 0.005
    # ... and the cable came through A0 at the coarse step: its tail moved toward the fixture,
    # and A0 still holds it (a seated cable holds without the fine step).
    axis = router._head_pose[:2, 0]
    behind_after = float(np.max(-(vertices[:, :2] - router.assist.seat_world[:2]) @ axis))
    assert router.behind_before - behind_after > 0.05
    assert state.clips[0].state == "seated"
    assert router.cell.timings.fine_simulated_s == 0.0


@pytest.mark.slow
def test_hold_force_enters_the_true_wrench(carried: Router) -> None:
    state = carried.cell.state()
    hold = carried.grasp.hold_wrench(carried.cell.model, carried.cell.data, carried.roles.leader)
    # The held cable pulls the hand down and back toward the assistive fixture ...
    assert hold[2] < -1e-3
    # ... and that pull is part of the cell's true wrench (the fingers touch nothing).
    np.testing.assert_allclose(state.arm(carried.roles.leader).wrench_true[:3], hold[:3], atol=1e-6)


@pytest.mark.slow
def test_a_missed_grasp_is_detected_and_retried(carried: Router, monkeypatch) -> None:
    router = carried
    # A real miss: the follower closes its fingers at home, far above the cable.
    assert not router.motion.close_gripper(router.roles.follower)
    assert not router.grasp.holding(router.cell, router.roles.follower)
    attempts = []

    def attempt(router_: Router, index: int, n: int,
                unplannable: ArmRoles | None = None) -> None:
        attempts.append(n)
        if n == 1:
            raise GraspMissed("F1: injected miss")

    monkeypatch.setattr(fixture_loop, "attempt_fixture", attempt)
    monkeypatch.setattr(fixture_loop, "recover", lambda router_: None)
    fixture_loop.route_fixture(router, 0, router.layout.fixtures[0])
    assert attempts == [1, 2]
    kinds = [e.kind for e in router.events if e.fixture == "F1"]
    assert kinds == ["grasp_missed", "clipped"]


@pytest.mark.slow
def test_the_follower_reaches_its_grasp_past_the_leaders_arm(carried: Router) -> None:
    router = carried
    router.motion.open(router.roles.follower)  # the missed-grasp test left its fingers shut
    goal = router.goal(0)
    tracking.move_follower_to_grasp(router, 0, goal, 1)
    state = router.cell.state()
    # The elbow followed the planned joint path: no contact with the leader held the TCP off.
    follower = state.arm(router.roles.follower)
    assert np.linalg.norm(follower.tcp_position - follower.T_board_target[:3, 3]) < 0.003
    assert router.motion.close_gripper(router.roles.follower)


@pytest.mark.slow
def test_the_arms_stand_at_the_entry_height_before_clip_fixing(carried: Router) -> None:
    router = carried
    assert router.grasp.holding(router.cell, router.roles.follower)  # grasped in the test above
    fixing.align(router, router.goal(0))
    fixing.relax(router, router.goal(0))
    state = router.cell.state()
    # The skill's plant anchors at the TCPs: they must stand at the clip's mouth height.
    for arm in ("leader", "follower"):
        assert abs(state.arm(arm).tcp_position[2] - router.z_entry) < 0.002


@pytest.mark.slow
def test_the_follower_lets_go_before_the_physics_goes_coarse(carried: Router, monkeypatch) -> None:
    router = carried
    assert router.grasp.holding(router.cell, router.roles.follower)  # still grasped from above
    router.cell.fine_near((0,))  # as a clip fixing leaves it
    seen = []
    lift = router.motion.lift

    def recording_lift(arm: str, dz: float, to_height: float | None = None) -> None:
        seen.append((router.cell.contact_phase is not None,
                     router.grasp.holding(router.cell, router.roles.follower)))
        lift(arm, dz, to_height)

    monkeypatch.setattr(router.motion, "lift", recording_lift)
    fixing.release_tension(router, router.roles.follower)
    # Opened and lifted at the fine step; coarse again only once clear of the cable.
    assert seen == [(True, False)]
    assert router.cell.contact_phase is None
