"""Cable tracker: synthetic drawings (fast) and rendered work-cell images (slow)."""

import core  # noqa: F401  (sets MUJOCO_GL=egl before mujoco is imported)

# isort: split
import cv2
import numpy as np
import pytest

from core.errors import ParameterError, PerceptionError
from core.perception import cable_tracker
from core.perception.cable_tracker import CableTracker, TrackerParams
from core.perception.camera import PinholeCamera
from core.perception.rig import CableRig, Occluder, point_to_polyline, sine_layout, tracking_error
from core.shape.curve import arc_length
from core.sim.cable import CableParams
from core.sim.scene import BoardParams

BOARD_RGB = (140, 115, 90)
CABLE_RGB = (204, 26, 26)
RADIUS_M = 0.002
_SHIFT = 4  # cv2 drawing with 1/16 px precision


def _overhead():
    T = np.eye(4)
    T[:3, 3] = [0.35, 0.2, 0.45]
    return PinholeCamera.from_fovy(65.0, (640, 480), T)


def _arc(n=300):
    """A 0.55 m board curve: a quarter-wave bump, at the cable's centre height."""
    s = np.linspace(0.0, 1.0, n)
    return np.column_stack([0.1 + 0.45 * s, 0.12 + 0.15 * np.sin(np.pi * s), np.full(n, RADIUS_M)])


def _draw(cam, curve_board, occlude_px=None):
    """An image of the curve drawn as a 4 mm wide cable, optionally a grey box over it."""
    img = np.empty((cam.height_px, cam.width_px, 3), np.uint8)
    img[:] = BOARD_RGB
    uv = np.rint(cam.project(curve_board) * (1 << _SHIFT)).astype(np.int32)
    width = round(2 * RADIUS_M / cam.metres_per_pixel(RADIUS_M))
    cv2.polylines(img, [uv], False, CABLE_RGB, width, cv2.LINE_8, _SHIFT)
    if occlude_px is not None:
        (c0, r0), (c1, r1) = occlude_px
        img[r0:r1, c0:c1] = (217, 217, 222)
    return img


def test_traces_a_drawn_cable_to_sub_millimetre_accuracy():
    cam = _overhead()
    curve = _arc()
    obs = CableTracker(cam).observe(_draw(cam, curve))
    err = tracking_error(obs.points_board, curve)
    assert err.mean_m < 0.001 and err.max_m < 0.003
    assert obs.length_m == pytest.approx(arc_length(curve)[-1], abs=0.005)
    assert obs.observed.all() and obs.coverage == pytest.approx(1.0)
    np.testing.assert_allclose(obs.confidence, 1.0)
    assert (obs.pieces, obs.dropped_pieces, obs.oriented) == (1, 0, False)
    np.testing.assert_allclose(obs.points_board[:, 2], RADIUS_M)
    with pytest.raises(ValueError, match="read-only"):
        obs.points_board[0, 0] = 0.0
    steps = np.linalg.norm(np.diff(obs.points_board, axis=0), axis=1)
    assert steps.max() <= TrackerParams().step_m + 1e-12
    np.testing.assert_allclose(steps, steps.mean(), rtol=0.01)
    # Unhinted, the path runs from the image's left end.
    assert obs.path_px[0, 0] < obs.path_px[-1, 0]
    assert obs.points_board[0, 0] < obs.points_board[-1, 0]


def test_head_hint_and_previous_observation_orient_the_path():
    cam = _overhead()
    curve = _arc()[::-1]  # head at the right
    tracker = CableTracker(cam)
    img = _draw(cam, curve)
    hinted = tracker.observe(img, head_hint_board=curve[0, :2] + [0.01, 0.0])
    assert hinted.oriented
    assert np.linalg.norm(hinted.head_board - curve[0]) < 0.003
    assert np.linalg.norm(hinted.tail_board - curve[-1]) < 0.003
    assert hinted.path_px[0, 0] > hinted.path_px[-1, 0]
    following = tracker.observe(img, previous=hinted)
    np.testing.assert_allclose(following.points_board, hinted.points_board)
    # A hint overrides the previous observation.
    flipped = tracker.observe(img, head_hint_board=curve[-1], previous=hinted)
    np.testing.assert_allclose(flipped.points_board, hinted.points_board[::-1])


def test_bridges_an_occlusion_and_marks_the_bridge():
    cam = _overhead()
    curve = _arc()
    uv = cam.project(curve)
    k0, k1 = 120, 180  # hide 20% of the curve's samples
    box = ((int(uv[k0:k1, 0].min()), 0), (int(uv[k0:k1, 0].max()) + 1, cam.height_px))
    obs = CableTracker(cam).observe(_draw(cam, curve, box), head_hint_board=curve[0])
    err = tracking_error(obs.points_board, curve)
    assert err.head_m < 0.003 and err.tail_m < 0.003
    assert obs.pieces == 2
    hidden = ~obs.observed
    assert 0.15 < hidden.mean() < 0.25
    assert obs.coverage == pytest.approx(obs.observed.mean(), abs=0.02)
    # One bridge in the middle; confidence falls towards its centre and is 1 where seen.
    gap = np.flatnonzero(hidden)
    assert np.all(np.diff(gap) == 1)
    mid = gap[len(gap) // 2]
    s = arc_length(obs.points_board)
    to_seen = min(s[mid] - s[gap[0] - 1], s[gap[-1] + 1] - s[mid])
    decay = TrackerParams().confidence_decay_m
    assert obs.confidence[mid] == pytest.approx(np.exp(-to_seen / decay))
    assert obs.confidence[mid] < 0.2
    assert np.all(np.diff(obs.confidence[gap[0] : mid + 1]) <= 0.0)
    np.testing.assert_allclose(obs.confidence[obs.observed], 1.0)


def test_no_cable_in_view_is_an_error():
    cam = _overhead()
    tracker = CableTracker(cam)
    blank = _draw(cam, _arc())
    blank[:] = BOARD_RGB
    with pytest.raises(PerceptionError, match="no cable in view: 0 cable-coloured pixels"):
        tracker.observe(blank)
    speck = blank.copy()
    speck[100:104, 100:104] = CABLE_RGB
    with pytest.raises(PerceptionError, match="16 cable-coloured pixels"):
        tracker.observe(speck)
    stub = _draw(cam, _arc()[:10])  # a 2 cm piece
    with pytest.raises(PerceptionError, match="shorter than min_length_m"):
        tracker.observe(stub)


def test_a_path_with_no_consistent_depth_is_a_failed_look(monkeypatch):
    """Every height dropped as an outlier is a PerceptionError (the router carries S_t on).

    On a routed shape the six-pixel trace of a cable piece at the board's edge rose 25 mm
    along its length; with every height rejected the gap filling had nothing to interpolate
    from and raised a ParameterError, which ended the run instead of failing the look.
    """
    cam = _overhead()
    curve = _arc()
    depth = np.full((cam.height_px, cam.width_px), cam.T_board_camera[2, 3] - RADIUS_M)
    obs = CableTracker(cam).observe(_draw(cam, curve), depth_m=depth)
    assert np.isfinite(obs.points_board).all()
    monkeypatch.setattr(cable_tracker, "reject_outliers",
                        lambda heights, tolerance: np.full_like(heights, np.nan))
    with pytest.raises(PerceptionError, match="no consistent depth under the traced cable"):
        CableTracker(cam).observe(_draw(cam, curve), depth_m=depth)


def test_bad_inputs_are_rejected():
    tracker = CableTracker(_overhead())
    with pytest.raises(ParameterError, match=r"does not match the camera's \(480, 640, 3\)"):
        tracker.observe(np.zeros((240, 320, 3), np.uint8))
    img = _draw(_overhead(), _arc())
    with pytest.raises(ParameterError, match="head_hint_board"):
        tracker.observe(img, head_hint_board=np.zeros(4))
    with pytest.raises(ParameterError, match="step_m must be > 0"):
        TrackerParams(step_m=0.0)
    with pytest.raises(ParameterError, match="max_turn_deg must be in"):
        TrackerParams(max_turn_deg=200.0)


def test_polyline_distance_known_answers():
    line = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    pts = np.array([[0.5, 0.2], [2.0, 0.5], [-1.0, 0.0], [1.0, 1.0]])
    np.testing.assert_allclose(point_to_polyline(pts, line), [0.2, 1.0, 1.0, 0.0])


# Rendered work-cell images: the cell's board and overhead camera, the simulated cable.

_BOARD = BoardParams()


def _render_observe(rig):
    with rig:
        rgb = rig.render()
        truth = rig.vertices_board()
        hidden = rig.hidden_fraction()
        tracker = rig.tracker()
    return tracker.observe(rgb, head_hint_board=truth[0]), truth, hidden


@pytest.mark.slow
@pytest.mark.parametrize(
    ("layout", "cable"),
    [
        (sine_layout(_BOARD, 0.13, 1.5), CableParams()),
        (sine_layout(_BOARD, 0.08, 2.5), CableParams()),
        # Corner to corner: the image's edges, where the camera looks most obliquely.
        (np.column_stack([np.linspace(0.02, 0.68, 200), np.linspace(0.02, 0.38, 200),
                          np.full(200, RADIUS_M)]), CableParams(length_m=0.75, n_segments=30)),
    ],
    ids=["sine", "tight-sine", "diagonal"],
)
def test_rendered_cable_matches_the_simulator_vertices(layout, cable):
    obs, truth, hidden = _render_observe(CableRig.board_only(layout, cable, board=_BOARD))
    assert hidden == 0.0
    err = tracking_error(obs.points_board, truth)
    assert err.mean_m <= 0.002, err
    assert err.max_m <= 0.006, err
    assert obs.coverage == pytest.approx(1.0)
    assert obs.length_m == pytest.approx(cable.length_m, rel=0.03)


@pytest.mark.slow
@pytest.mark.parametrize(
    "occluders",
    [
        (Occluder((0.35, 0.13, 0.06), (0.075, 0.07, 0.03)),),
        (Occluder((0.215, 0.245, 0.06), (0.055, 0.06, 0.03)),
         Occluder((0.485, 0.155, 0.06), (0.055, 0.06, 0.03))),
    ],
    ids=["one-gripper-over-a-bend", "two-grippers-over-peaks"],
)
def test_occluded_cable_still_spans_end_to_end(occluders):
    rig = CableRig.board_only(sine_layout(_BOARD, 0.13, 1.5), occluders=occluders, board=_BOARD)
    obs, truth, hidden = _render_observe(rig)
    assert 0.2 <= hidden <= 0.31
    err = tracking_error(obs.points_board, truth)
    assert err.head_m < 0.01 and err.tail_m < 0.01, err
    assert obs.pieces == len(occluders) + 1 and obs.dropped_pieces == 0
    # The bridges cut corners, so compare seen lengths rather than fractions.
    seen_length = obs.coverage * obs.length_m
    assert seen_length == pytest.approx((1.0 - hidden) * CableParams().length_m, abs=0.03)
    # What the camera saw is as accurate as without occlusion.
    seen = point_to_polyline(obs.points_board[obs.observed, :2], truth[:, :2])
    assert seen.mean() <= 0.002 and seen.max() <= 0.006


@pytest.mark.slow
def test_work_cell_with_a_panda_wrist_over_the_cable():
    """The full cell: the leader's hand hides over 30% of the cable, arm and shadow in view."""
    rig = CableRig.work_cell(sine_layout(_BOARD, 0.13, 1.5),
                             {"leader": [0.0, 0.6, 0.0, -2.4, 0.0, 3.0, 0.8]}, board=_BOARD)
    obs, truth, hidden = _render_observe(rig)
    assert 0.3 <= hidden <= 0.4
    err = tracking_error(obs.points_board, truth)
    assert err.head_m < 0.01 and err.tail_m < 0.01, err
    assert obs.pieces >= 2 and obs.dropped_pieces == 0  # the hand and fingers cut the cable
    seen = point_to_polyline(obs.points_board[obs.observed, :2], truth[:, :2])
    assert seen.mean() <= 0.002 and seen.max() <= 0.006


@pytest.mark.slow
def test_tracker_for_a_simulated_cable_takes_its_colour_and_radius():
    cable = CableParams(radius_m=0.003, n_segments=30)
    with CableRig.board_only(sine_layout(_BOARD, 0.13, 1.5), cable, board=_BOARD) as rig:
        rig.model.flex_rgba[rig.cable.flex_id(rig.model)] = (0.1, 0.2, 0.8, 1.0)  # blue
        rgb = rig.render()
        truth = rig.vertices_board()
        tracker = rig.tracker()
        with pytest.raises(PerceptionError, match="no cable in view"):
            CableTracker(rig.camera()).observe(rgb)  # the default window looks for red
    assert tracker.params.height_m == 0.003
    assert tracker.params.segment.hue_deg == pytest.approx(231.43, abs=0.01)
    obs = tracker.observe(rgb, head_hint_board=truth[0])
    err = tracking_error(obs.points_board, truth)
    assert err.mean_m <= 0.002 and err.max_m <= 0.006, err
    np.testing.assert_allclose(obs.points_board[:, 2], 0.003)
