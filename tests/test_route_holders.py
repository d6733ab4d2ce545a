"""The direction-holding assistive fixture at the shape's start (``RouteFeatures.start_holder``)."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from core.commands.route import ROUTE_GRIPPER_M, route_plan_params
from core.experiments.harness_paths import harness_path
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.sim.scene import BoardParams
from core.tasks.route_features import RouteFeatures
from core.tasks.route_params import RouteParams, routing_clip
from core.tasks.route_scene import (
    ASSIST_ID,
    END_ID,
    HOLDER_LENGTH_M,
    assistive_clips,
    assistive_end_fixture,
    assistive_fixture,
    build_route_scene,
    head_grasp_distance,
    holder_clip,
)
from core.tasks.routing.paths import point_at_arc

HELD = RouteParams(features=RouteFeatures().with_("start_holder"))


def test_a_holder_is_the_clip_made_long_and_shallow_so_it_holds_direction():
    clip = routing_clip()
    holder = holder_clip(clip)
    assert holder.width_m == HOLDER_LENGTH_M > 2 * clip.width_m
    travel = holder.depth_m - holder.lip_radius_m - holder.cable_diameter_m
    # The cable's direction in the seat is free by atan(travel / length): under 3 deg.
    assert math.degrees(math.atan(travel / holder.width_m)) < 2.0
    # The lips and jaws are the clip's: it snaps in and holds as the planned clips do.
    assert holder.snap_force_N == pytest.approx(clip.snap_force_N)
    assert holder.retention_N == clip.retention_N
    # The holder replaces A0's clip (not AE's), unless it would overhang the board.
    layout = plan_fixtures(harness_path(7), PlanParams(gripper=ROUTE_GRIPPER_M))
    ends = (assistive_fixture(layout), assistive_end_fixture(layout))
    assert assistive_clips(ends, clip, RouteParams(), BoardParams()) == {}
    assert set(assistive_clips(ends, clip, HELD, BoardParams())) == {ASSIST_ID}
    at_edge = dataclasses.replace(ends[0], position=np.array([0.01, 0.2]))
    assert assistive_clips((at_edge, ends[1]), clip, HELD, BoardParams()) == {}
    # The head grasp moves out by what the holder adds to the clip's half length.
    extra = head_grasp_distance(HELD, holder, clip) - HELD.head_grasp_m
    assert extra == pytest.approx((HOLDER_LENGTH_M - clip.width_m) / 2)


@pytest.fixture(scope="module")
def held_scene():
    layout = plan_fixtures(harness_path(7), route_plan_params(
        PlanParams(gripper=ROUTE_GRIPPER_M), HELD.features))
    scene, _ = build_route_scene(layout, HELD)
    return layout, scene


def test_the_held_cell_builds_a_holder_at_the_start_and_the_other_clips_unchanged(held_scene):
    layout, scene = held_scene
    by_name = {c.name: c for c in scene.clips}
    assert by_name[ASSIST_ID].params == holder_clip(HELD.clip)
    assert by_name[END_ID].params == HELD.clip
    assert all(by_name[f.id].params == HELD.clip for f in layout.fixtures)
    # A holder is not turned toward F1 (turned_start): it holds the shape's start tangent.
    tangent = layout.points[1] - layout.points[0]
    axis = by_name[ASSIST_ID].axis_world[:2]
    assert abs(axis @ tangent) / np.linalg.norm(tangent) == pytest.approx(1.0, abs=1e-9)


def _turn_under_a_side_pull_deg(features: RouteFeatures, pull_N: float) -> float:
    """How far the cable turns in ``A0`` when its head is pulled sideways (arms floating)."""
    params = RouteParams(features=features)
    layout = plan_fixtures(harness_path(7), route_plan_params(
        PlanParams(gripper=ROUTE_GRIPPER_M), features))
    scene, _ = build_route_scene(layout, params)
    model, data = scene.model, mujoco.MjData(scene.model)
    for body in range(model.nbody):
        if model.body(body).name.startswith(("leader", "follower")):
            model.body_gravcomp[body] = 1.0
    start = scene.clips[0]
    head = model.body(scene.cable.vertex_body_names[-1]).id
    data.xfrc_applied[head, :3] = -pull_N * start.opening_world  # toward the back wall
    for _ in range(int(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    cable = scene.cable.vertex_positions(model, data)[:, :2]  # (V, 2)
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(cable, axis=0), axis=1))]
    at = arc[np.argmin(np.linalg.norm(cable - start.hold_world[:2], axis=1))]
    half = 0.02  # inside the holder's length, across the planned clip's
    a, b = (point_at_arc(cable, s)[0] for s in (at - half, at + half))
    cos = abs((b - a) @ start.axis_world[:2]) / np.linalg.norm(b - a)
    return math.degrees(math.acos(min(cos, 1.0)))


@pytest.mark.slow
def test_a_holder_keeps_the_cables_direction_where_a_planned_clip_lets_it_turn():
    held = _turn_under_a_side_pull_deg(HELD.features, 0.1)
    clip = _turn_under_a_side_pull_deg(RouteFeatures().without("turned_start"), 0.1)
    assert held < 8.0 and clip > 15.0


@pytest.mark.slow
def test_a_run_reports_start_holder_only_where_a0_is_a_holder():
    from core.tasks.routing import Router  # noqa: PLC0415  (the whole cell)

    layout = plan_fixtures(harness_path(7), route_plan_params(
        PlanParams(gripper=ROUTE_GRIPPER_M), HELD.features))
    assert "start_holder" in Router(layout, HELD, record=False)._applied_features()
    assert "start_holder" not in Router(layout, RouteParams(), record=False)._applied_features()
