"""Scene builder: board frame, arm placement, camera, layout faults and the reach probe."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from core.errors import SceneError
from core.planning.layout import CurvatureProfile, Fixture, Layout
from core.planning.params import PlanParams
from core.sim.cable import CableParams
from core.sim.clip import ClipParams
from core.sim.reach import ReachParams, reach_map
from core.sim.scene import CAMERA, CAMERA_SIZE_PX, BoardParams, build_scene


def make_layout(points, fixtures) -> Layout:
    """A layout with the given shape (N, 2) and (id, position, opening, arc) fixtures."""
    points = np.asarray(points, dtype=float)
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))]
    zeros = np.zeros(len(points))
    return Layout(
        points=points, length=float(arc[-1]), params=PlanParams(),
        curvature=CurvatureProfile(arc, zeros, zeros),
        fixtures=tuple(
            Fixture(fid, np.asarray(p), s, np.asarray(u), "curvature") for fid, p, u, s in fixtures
        ),
        shape_cost=0.0, converged=True, max_span=0.2,
    )


STRAIGHT = [[0.1, 0.2], [0.6, 0.2]]


def test_arm_bases_face_each_other_across_the_long_sides():
    board = BoardParams()
    lead, follow = board.base_pose("leader"), board.base_pose("follower")
    assert np.linalg.norm(lead[:3, 3] - follow[:3, 3]) == pytest.approx(0.96)
    assert lead[1, 3] < 0.0 < board.width < follow[1, 3]
    assert abs(lead[2, 3]) <= 0.02 and abs(follow[2, 3]) <= 0.02  # level with the board top
    toward = follow[:3, 3] - lead[:3, 3]
    assert lead[:3, 0] @ toward > 0.99 * np.linalg.norm(toward)  # x axes face each other
    assert follow[:3, 0] @ -toward > 0.99 * np.linalg.norm(toward)


def test_overhead_camera_sees_the_whole_board():
    scene = build_scene()
    model = scene.model
    cam = model.camera(CAMERA)
    assert tuple(model.cam_resolution[cam.id]) == CAMERA_SIZE_PX
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    R = data.cam_xmat[cam.id].reshape(3, 3)
    w, h = CAMERA_SIZE_PX
    f = h / 2 / math.tan(math.radians(model.cam_fovy[cam.id]) / 2)
    for corner in ([0, 0, 0], [0.7, 0, 0], [0, 0.4, 0], [0.7, 0.4, 0]):
        p = R.T @ (np.array(corner) - data.cam_xpos[cam.id])  # camera looks along -z
        u, v = w / 2 + f * p[0] / -p[2], h / 2 - f * p[1] / -p[2]
        assert 0 < u < w and 0 < v < h


def test_physics_options_suit_the_flex_cable():
    model = build_scene(cable=CableParams()).model
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE
    assert model.opt.solver == mujoco.mjtSolver.mjSOL_NEWTON
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert model.opt.impratio == pytest.approx(10.0)


def test_shape_overhanging_the_board_says_by_how_much():
    layout = make_layout([[0.1, 0.2], [0.75, 0.2]], [])
    with pytest.raises(SceneError, match=r"overhangs .* by 50\.0 mm"):
        build_scene(layout, check_reach=False)


def test_overlapping_fixtures_are_named():
    layout = make_layout(STRAIGHT, [
        ("F1", [0.30, 0.2], [0.0, 1.0], 0.2), ("F2", [0.305, 0.2], [0.0, 1.0], 0.205),
    ])
    with pytest.raises(SceneError, match="F1 and F2 overlap"):
        build_scene(layout, check_reach=False)


def test_cable_shorter_than_the_shape_names_the_fixture_beyond_it():
    fixtures = [("F1", [0.2, 0.2], [0, 1], 0.1), ("F2", [0.5, 0.2], [0, 1], 0.4)]
    layout = make_layout(STRAIGHT, fixtures)
    with pytest.raises(SceneError, match="shorter than the shape.*fixture F2"):
        build_scene(layout, cable=CableParams(length_m=0.3, n_segments=10), check_reach=False)


def test_fixture_out_of_reach_is_named():
    board = BoardParams(length=0.9, width=0.6)
    layout = make_layout([[0.03, 0.3], [0.03, 0.57]], [("F7", [0.03, 0.57], [-1.0, 0.0], 0.27)])
    with pytest.raises(SceneError, match="fixture F7 .* out of the leader's top-down reach"):
        build_scene(layout, board=board)


@pytest.mark.slow
def test_scene_with_four_clips_and_cable_compiles():
    fixtures = [(f"F{i + 1}", [0.15 + 0.13 * i, 0.2], [0.0, 1.0], 0.05 + 0.13 * i)
                for i in range(4)]
    scene = build_scene(make_layout(STRAIGHT, fixtures), cable=CableParams())
    assert [c.name for c in scene.clips] == ["F1", "F2", "F3", "F4"]
    assert scene.cable is not None and set(scene.arms) == {"leader", "follower"}


def test_board_inside_keeps_the_margin_from_every_edge():
    points = [[0.35, 0.2], [0.02, 0.2], [0.35, 0.38], [0.68, 0.03], [0.03, 0.37]]
    assert BoardParams().inside(points, 0.03).tolist() == [True, False, False, False, True]
    assert BoardParams().inside(points).all()


def test_clips_hold_the_cable_at_the_fixture_points_with_their_mouths_out_along_u():
    clip = ClipParams()
    fixtures = [("F1", [0.25, 0.2], [0.0, 1.0], 0.15), ("F2", [0.45, 0.2], [0.6, -0.8], 0.35)]
    scene = build_scene(make_layout(STRAIGHT, fixtures), cable=CableParams())
    for handle, (_, position, opening, _) in zip(scene.clips, fixtures, strict=True):
        assert np.allclose(handle.hold_world[:2], position, atol=1e-12)
        u = np.asarray(opening) / np.linalg.norm(opening)
        assert np.allclose(handle.entry_world[:2], np.asarray(position) + clip.hold_depth_m * u)
        # The hold point lies in the seat, between the lips' passage and the back wall.
        depth = float((handle.entry_world - handle.hold_world) @ handle.opening_world)
        behind_lips = float((handle.entry_world - handle.seat_world) @ handle.opening_world)
        assert behind_lips < depth < clip.depth_m - clip.cable_radius_m


@pytest.mark.slow
def test_reach_probe_default_board_fully_reachable_larger_board_not():
    full = reach_map(BoardParams(), ReachParams(grid_step_m=0.05))
    assert full.fraction("leader") == full.fraction("follower") == full.fraction_both == 1.0
    large = reach_map(BoardParams(length=0.9, width=0.6), ReachParams(grid_step_m=0.075))
    assert 0.8 < large.fraction_both < 0.95
