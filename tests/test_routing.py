"""Task planner pieces without a full run: skill selection, shape error, recording, paths."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from core.errors import InputError, ParameterError, PlanningError
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.shape.loaders import load_shape
from core.sim.clip_build import add_clip
from core.tasks.events import RouteEvent
from core.tasks.recording import Recorder, RouteRecording
from core.tasks.route_params import RouteFeatures, RouteParams, routing_clip
from core.tasks.route_scene import (
    END_ID,
    assistive_end_fixture,
    assistive_fixture,
    cable_for,
    turned_toward,
)
from core.tasks.routing import MAX_CORNER_ANGLE_RAD, corner_clearance, select_skill
from core.tasks.routing.arm_planning import nearest_free
from core.tasks.shape_error import shape_error
from core.tasks.trajectory import PoseTrajectory, SpeedLimits
from workbench.recording import Recording

DEMO = "assets/shapes/route_demo.csv"


@pytest.mark.parametrize(
    ("status", "skill"),
    [
        ((False, False, False, False), "shape_tracking"),
        ((True, False, False, False), "shape_tracking"),
        ((True, True, False, False), "grasp"),
        ((True, True, True, False), "clip_fixing"),
        ((True, True, True, True), "release"),
        ((True, True, False, True), "done"),
    ],
)
def test_select_skill_follows_the_paper(status: tuple[bool, ...], skill: str) -> None:
    assert select_skill(*status) == skill


def test_shape_error_of_a_parallel_offset_is_the_offset() -> None:
    x = np.linspace(0.0, 0.5, 51)
    desired = np.c_[x, np.zeros_like(x)]
    # The cable extends past both ends (tail and free end): only the routed part counts.
    cable = np.c_[np.linspace(-0.2, 0.6, 33), np.full(33, 0.004)]
    error = shape_error(cable, desired)
    assert error.mean_m == pytest.approx(0.004, abs=1e-9)
    assert error.max_m == pytest.approx(0.004, abs=1e-9)


def test_shape_error_max_sees_a_bulge_the_mean_dilutes() -> None:
    x = np.linspace(0.0, 0.4, 81)
    desired = np.c_[x, np.zeros_like(x)]
    bulge = 0.03 * np.exp(-(((x - 0.2) / 0.02) ** 2))
    error = shape_error(np.c_[x, bulge], desired)
    assert error.max_m == pytest.approx(0.03, abs=1e-3)  # 5 mm resampling near the apex
    assert error.mean_m < 0.005


def test_shape_error_rejects_a_bad_curve() -> None:
    with pytest.raises(ParameterError, match="cable_xy"):
        shape_error(np.zeros((1, 2)), np.zeros((3, 2)))


def _state_stream(n: int):
    """Minimal CellState-like snapshots at 1 kHz."""
    from core.control.gripper import GripperState
    from core.sim.cell_state import ArmState, CellState

    def arm(name: str, k: int) -> ArmState:
        eye = np.eye(4)
        return ArmState(name, np.full(7, 0.01 * k), np.zeros(7), np.zeros(7), eye, eye, eye,
                        np.full(6, 0.5), np.zeros(6), np.ones(6),
                        GripperState(0.04, 0.04, 0.0, False))

    for k in range(n):
        yield CellState(k * 1e-3, arm("leader", k), arm("follower", k),
                        np.full((5, 3), 0.001 * k))


def test_recorder_samples_at_its_rate_and_round_trips_through_the_workbench(tmp_path) -> None:
    recorder = Recorder(rate_hz=50.0)
    fingers = {"leader": np.array([0.02, 0.02]), "follower": np.array([0.03, 0.03])}
    for k, state in enumerate(_state_stream(1000)):
        recorder.sample(state, "stretch" if k < 500 else "push_in", fingers)
    recording = recorder.recording()
    assert len(recording) == 50
    assert np.allclose(np.diff(recording.t), 0.02)
    path = recording.save(tmp_path / "run.npz")
    with np.load(path, allow_pickle=False) as data:
        assert data["node"].dtype.kind == "U"
        assert data["q_leader"].shape == (50, 9)
        assert data["cable_board"].shape == (50, 5, 3)
    again = RouteRecording.load(path)
    assert np.array_equal(again.node, recording.node)
    assert np.allclose(again.q_follower[:, 7:], 0.03)
    replay = Recording.load(path)
    assert list(replay.primitive_starts()) == [0, 25]


def test_recording_rejects_a_low_rate_and_a_bad_file(tmp_path) -> None:
    with pytest.raises(ParameterError):
        Recorder(rate_hz=10.0)
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(InputError, match="not a readable"):
        RouteRecording.load(bad)


def test_pose_trajectory_timing_and_stretch() -> None:
    start, end = np.eye(4), np.eye(4)
    end[:3, 3] = [0.2, 0.0, 0.0]
    limits = SpeedLimits(speed_m_s=0.1, accel_m_s2=0.5)
    path = PoseTrajectory(np.stack([start, start, end]), limits)
    # 0.2 m at 0.1 m/s plus the 0.2 s lost to accelerating and braking.
    assert path.duration_s == pytest.approx(2.2)
    T, twist = path.at(1.1)
    assert T[0, 3] == pytest.approx(0.1)
    assert twist[0] == pytest.approx(0.1, rel=1e-3)
    assert np.allclose(path.at(5.0)[0], end)
    slow = PoseTrajectory(np.stack([start, end]), limits, duration_s=4.0)
    assert slow.duration_s == pytest.approx(4.0)


def test_pose_trajectory_index_follows_the_given_poses() -> None:
    poses = np.stack([np.eye(4)] * 4)
    for k, x in enumerate([0.0, 0.0, 0.1, 0.2]):  # pose 1 repeats pose 0 and is dropped
        poses[k, 0, 3] = x
    path = PoseTrajectory(poses, SpeedLimits(speed_m_s=0.1, accel_m_s2=0.5))
    assert path.index_at(0.0) == pytest.approx(0.0)
    # Halfway in time is halfway along (a symmetric profile): the pose at x = 0.1 m.
    assert path.index_at(path.duration_s / 2) == pytest.approx(2.0)
    assert path.index_at(path.duration_s + 1.0) == pytest.approx(3.0)


class _BallChecker:
    """Collision-free outside a ball of radius 0.08 rad around the origin."""

    def is_free(self, q: np.ndarray) -> bool:
        return float(np.linalg.norm(q)) > 0.08

    def contacts(self, q: np.ndarray) -> tuple:
        return ()


def test_nearest_free_steps_out_of_a_collision_and_stays_near() -> None:
    lo, hi = -np.ones(7), np.ones(7)
    q = nearest_free(_BallChecker(), np.zeros(7), lo, hi)
    assert 0.08 < np.linalg.norm(q) < 0.4
    assert np.all(np.abs(q) <= 0.2)  # found in the 0.2 rad ball, not farther out
    with pytest.raises(PlanningError, match="no free configuration"):
        nearest_free(_BallChecker(), np.zeros(7), -0.01 * np.ones(7), 0.01 * np.ones(7))


def test_event_validates_its_kind() -> None:
    assert RouteEvent(1.0, "clipped", "F1", 1, "ok").to_dict()["kind"] == "clipped"
    with pytest.raises(ParameterError):
        RouteEvent(1.0, "exploded", None, 0, "no")  # type: ignore[arg-type]


def test_route_demo_plans_four_fixtures_and_the_cable_covers_it() -> None:
    layout = plan_fixtures(load_shape(DEMO, scale=1.0), PlanParams(gripper=0.13))
    assert len(layout.fixtures) == 4
    cable = cable_for(layout, RouteParams())
    assert cable.length_m > layout.length + RouteParams().head_grasp_m
    assert cable.segment_length_m == pytest.approx(RouteParams().cable.segment_length_m)


def test_end_fixture_sits_at_the_shape_end_opening_left_and_lengthens_the_cable() -> None:
    layout = plan_fixtures(load_shape(DEMO, scale=1.0), PlanParams(gripper=0.13))
    end = assistive_end_fixture(layout)
    assert end.id == END_ID and end.reason == "sag"
    np.testing.assert_allclose(end.position, layout.points[-1])
    tangent = layout.points[-1] - layout.points[-2]
    assert end.opening @ tangent == pytest.approx(0.0, abs=1e-12)
    assert tangent[0] * end.opening[1] - tangent[1] * end.opening[0] > 0.0  # the left normal
    with_end = cable_for(layout, RouteParams()).length_m
    without = cable_for(layout, RouteParams(features=RouteFeatures(end_fixture=False))).length_m
    assert with_end - without == pytest.approx(RouteParams().leader_distance_m, abs=0.026)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_start_fixture_opens_away_from_the_first_fixture(side: float) -> None:
    x = np.linspace(0.05, 0.6, 111)
    points = np.c_[x, 0.2 + side * 0.1 * np.clip((x - 0.15) / 0.2, 0.0, 1.0) ** 2]
    layout = plan_fixtures(points, PlanParams(gripper=0.13))
    start = assistive_fixture(layout)
    np.testing.assert_allclose(start.position, points[0])
    # The shape bends up (side 1) or down (-1) to its first fixture: A0 opens the other way.
    assert np.sign(start.opening[1]) == -side
    assert start.opening @ (layout.fixtures[0].position - start.position) < 0.0


def test_no_end_fixture_within_a_gripper_of_the_last_fixture() -> None:
    layout = plan_fixtures(load_shape(DEMO, scale=1.0), PlanParams(gripper=0.13))
    last = layout.fixtures[-1]
    # Cut the shape 5 cm past its last fixture: no room for AE's clip and both wrists.
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(layout.points, axis=0), axis=1))]
    near = dataclasses.replace(layout, points=layout.points[arc <= last.arc_length + 0.05])
    assert cable_for(near, RouteParams()).length_m == cable_for(
        near, RouteParams(features=RouteFeatures(end_fixture=False))).length_m


def test_tracker_region_drops_cable_beyond_the_board() -> None:
    import cv2

    from core.perception.cable_tracker import CableTracker
    from core.perception.camera import PinholeCamera

    T = np.eye(4)
    T[:3, 3] = [0.35, 0.2, 0.45]
    camera = PinholeCamera.from_fovy(65.0, (640, 480), T)
    # One straight cable from the table beyond the board (x < 0) to x = 0.3 on it.
    line = np.c_[np.linspace(-0.15, 0.3, 200), np.full(200, 0.2), np.full(200, 0.002)]
    image = np.empty((480, 640, 3), np.uint8)
    image[:] = (140, 115, 90)
    uv = np.rint(camera.project(line)).astype(np.int32)
    cv2.polylines(image, [uv], False, (204, 26, 26), 4)
    tracker = CableTracker(camera)
    whole = tracker.observe(image, head_hint_board=[0.3, 0.2])
    board = np.array([[0.0, 0.0], [0.7, 0.0], [0.7, 0.4], [0.0, 0.4]])
    cut = tracker.observe(image, head_hint_board=[0.3, 0.2], region_board=board)
    assert whole.points_board[-1, 0] < -0.02  # out to the image edge
    assert cut.points_board[-1, 0] == pytest.approx(0.0, abs=0.005)
    assert cut.points_board[0, 0] == pytest.approx(0.3, abs=0.005)
    with pytest.raises(ParameterError, match="region_board"):
        tracker.observe(image, region_board=board[:2])


def test_turned_toward_keeps_a_direction_within_the_angle_and_turns_one_beyond_it() -> None:
    bound = math.radians(30.0)
    np.testing.assert_allclose(turned_toward(np.array([2.0, 0.0]), np.array([1.0, 0.5]), bound),
                               [1.0, 0.0])
    # 60 degrees to the left of +x: turned by 30 to 30 degrees; mirrored for the right.
    for side in (1.0, -1.0):
        target = np.array([math.cos(math.radians(60.0)), side * math.sin(math.radians(60.0))])
        turned = turned_toward(np.array([1.0, 0.0]), 5.0 * target, bound)
        np.testing.assert_allclose(turned, [math.cos(bound), side * math.sin(bound)], atol=1e-12)


def test_start_fixture_bends_the_cable_to_its_first_fixture_at_most_thirty_degrees() -> None:
    x = np.linspace(0.05, 0.6, 111)
    # The shape leaves its start downhill at ~31 degrees and turns up to a crest (sine_two).
    points = np.c_[x, 0.2 + 0.08 * np.sin(2 * np.pi * 1.5 * (x - 0.1) / 0.54)
                   * np.clip((x - 0.05) / 0.1, 0.0, 1.0)]
    layout = plan_fixtures(points, PlanParams(gripper=0.13))
    start = assistive_fixture(layout)
    axis = np.array([start.opening[1], -start.opening[0]])  # either sign: the bend is unsigned
    chord = layout.fixtures[0].position - start.position
    bend = math.degrees(math.acos(abs(axis @ chord) / np.linalg.norm(chord)))
    assert bend == pytest.approx(30.0, abs=1e-6)
    assert start.opening @ chord < 0.0  # and still opens away from F1


@pytest.mark.parametrize(("previous_xy", "expected_tan"), [
    ((-0.2, 0.0), 0.0),  # along the clip's axis
    ((-0.1, -0.1), 1.0),  # 45 degrees, from behind the lip line
    ((-0.1, 0.1), 0.0),  # 45 degrees, from in front: clear of the corner
    ((-0.01, -0.2), math.tan(MAX_CORNER_ANGLE_RAD)),  # nearly square to the axis: capped
])
def test_corner_clearance_moves_the_mouth_out_by_the_near_corner(previous_xy, expected_tan):
    spec = mujoco.MjSpec()
    clip = add_clip(spec, "c", np.zeros(2), np.array([0.0, 1.0]), routing_clip())  # u = +y
    assert clip.axis_world[:2] @ np.array([-1.0, 0.0]) == pytest.approx(1.0)
    expected = clip.params.outer_half_width_m * expected_tan
    assert corner_clearance(clip, np.array(previous_xy)) == pytest.approx(expected)
