"""The routing cell in simulation: the assistive fixture, the leader's head grasp, pull-through."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.shape.curve import arc_length
from core.shape.loaders import load_shape
from core.tasks.routing import RouteParams, Router
from core.tasks.trajectory import SpeedLimits


def _one_fixture_layout():
    layout = plan_fixtures(load_shape("assets/shapes/route_demo.csv", scale=1.0),
                           PlanParams(gripper=0.13))
    arc = arc_length(layout.points)
    keep = arc <= layout.fixtures[0].arc_length + 0.1
    return dataclasses.replace(layout, points=layout.points[keep], length=float(arc[keep][-1]),
                               fixtures=layout.fixtures[:1])


@pytest.mark.slow
def test_leader_draws_the_cable_through_the_assistive_fixture() -> None:
    params = RouteParams(use_perception=False, speed=SpeedLimits(0.2, 0.6))
    router = Router(_one_fixture_layout(), params, record=False)
    assist = router.assist
    axis = router._head_pose[:2, 0]  # the head grasp's tool x lies along the cable
    behind_before = float(np.max(-(router.cell.state().cable_vertices[:, :2]
                                   - assist.seat_world[:2]) @ axis))
    router.grasp_head()
    assert router.cell.state().leader.gripper.grasped
    router.track_leader(0)
    state = router.cell.state()
    assert state.leader.gripper.grasped
    vertices = state.cable_vertices
    # The head is still in the fingers, at the leader's x'_1 beyond the first fixture ...
    gap = np.linalg.norm(vertices - state.leader.tcp_position, axis=1).min()
    assert gap < 0.015
    assert np.linalg.norm(state.leader.tcp_position[:2] - router._goal(0).leader.x) < 0.005
    # ... and the cable came through A0: its tail moved toward the fixture, A0 still holds it.
    behind_after = float(np.max(-(vertices[:, :2] - assist.seat_world[:2]) @ axis))
    assert behind_before - behind_after > 0.05
    assert state.clips[0].state == "seated"
