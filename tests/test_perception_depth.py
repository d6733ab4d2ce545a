"""Cable height from the depth image: geometry (fast) and rendered RGB-D scenes (slow)."""

import core  # noqa: F401  (sets MUJOCO_GL=egl before mujoco is imported)

# isort: split
import dataclasses
import math

import numpy as np
import pytest

from core.errors import ParameterError
from core.perception.cable_tracker import CableTracker, TrackerParams
from core.perception.camera import PinholeCamera
from core.perception.depth import (
    centre_line_heights,
    check_depth_image,
    fill_gaps,
    reject_outliers,
    window_median_depth,
)
from core.perception.rig import (
    CableRig,
    Occluder,
    height_error,
    point_to_polyline,
    sine_layout,
    tracking_error,
)
from core.shape.curve import arc_length
from core.sim.cable import CableParams
from core.sim.scene import BoardParams

_BOARD = BoardParams()


def _looking_down(tilt_deg=0.0):
    """A 640x480 camera 0.45 m above (0.35, 0.2), tilted about the board's x axis."""
    a = math.radians(tilt_deg)
    T = np.eye(4)
    T[:3, :3] = [[1.0, 0.0, 0.0], [0.0, math.cos(a), -math.sin(a)],
                 [0.0, math.sin(a), math.cos(a)]]
    T[:3, 3] = [0.35, 0.2, 0.45]
    return PinholeCamera.from_fovy(65.0, (640, 480), T)


def test_pixels_at_depth_inverts_projection_with_z_depth():
    cam = _looking_down(tilt_deg=20.0)
    points = np.array([[0.35, 0.2, 0.0], [0.1, 0.05, 0.03], [0.6, 0.3, -0.01]])
    uv = cam.project(points)
    z_depth = (points - cam.position_board) @ cam.optical_axis_board
    np.testing.assert_allclose(cam.pixels_at_depth(uv, z_depth), points, atol=1e-12)
    # The ray distance is longer than the z-depth off the optical axis.
    ray_distance = np.linalg.norm(points - cam.position_board, axis=1)
    assert np.all(ray_distance > z_depth)
    np.testing.assert_allclose(cam.optical_axis_board,
                               [0.0, math.sin(math.radians(20.0)), -math.cos(math.radians(20.0))])
    with pytest.raises(ParameterError, match=r"depth_m must be \(3,\) finite depths > 0"):
        cam.pixels_at_depth(uv, z_depth[:2])
    with pytest.raises(ParameterError, match="finite depths > 0"):
        cam.pixels_at_depth(uv, -z_depth)


def test_pixels_to_plane_takes_one_height_per_pixel():
    cam = _looking_down()
    points = np.array([[0.1, 0.1, 0.002], [0.5, 0.3, 0.025], [0.3, 0.2, 0.04]])
    np.testing.assert_allclose(cam.pixels_to_plane(cam.project(points), points[:, 2]), points,
                               atol=1e-12)
    with pytest.raises(ParameterError, match=r"height_m must be a finite scalar or \(3,\)"):
        cam.pixels_to_plane(cam.project(points), points[:2, 2])


def test_window_median_ignores_non_cable_pixels():
    depth = np.full((6, 8), 0.45)
    mask = np.zeros((6, 8), np.uint8)
    mask[2:4, 1:7] = 255  # a 2-px-wide horizontal cable
    depth[2, 1:7] = 0.430
    depth[3, 1:7] = 0.432
    depth[3, 3] = 0.450  # a rim pixel in the mask that shows the board behind
    uv = np.array([[1.2, 2.4], [3.0, 3.0], [7.0, 5.0], [0.0, 0.0]])
    got = window_median_depth(depth, mask, uv, 1)
    # (1, 2): window cols 0-2, rows 1-3 -> cable pixels 0.430 x2, 0.432 x2; median 0.431.
    assert got[0] == pytest.approx(0.431)
    # (3, 3): 3 x 0.430, 2 x 0.432 and the rim outlier 0.450 -> median 0.431.
    assert got[1] == pytest.approx(0.431)
    # Far from the cable (and clipped at the border): no depth.
    assert np.isnan(got[2]) and np.isnan(got[3])
    # Window 0 is the pixel itself, here the rim outlier.
    assert window_median_depth(depth, mask, uv[1:2], 0)[0] == pytest.approx(0.450)


def test_outliers_against_the_running_median_are_dropped():
    s = np.arange(40) * 0.0012
    z = 0.01 + 0.2 * s  # a sloping cable, 2 cm higher over 10 cm
    z[[10, 11, 12]] = 0.07  # an occluder's rim in the mask
    z[20] = np.nan
    z[39] -= 0.001  # 1 mm below the slope's line: kept
    out = reject_outliers(z, 0.003)
    assert np.isnan(out[[10, 11, 12, 20]]).all()
    keep = np.setdiff1d(np.arange(40), [10, 11, 12, 20])
    np.testing.assert_allclose(out[keep], z[keep])
    with pytest.raises(ParameterError, match="tolerance_m must be > 0"):
        reject_outliers(z, 0.0)


def test_fill_gaps_interpolates_linearly_and_holds_the_ends():
    s = np.array([0.0, 1.0, 2.0, 3.0, 5.0, 6.0])
    z = np.array([np.nan, 1.0, np.nan, np.nan, 5.0, np.nan])
    np.testing.assert_allclose(fill_gaps(s, z), [1.0, 1.0, 2.0, 3.0, 5.0, 5.0])
    with pytest.raises(ParameterError, match="no finite value"):
        fill_gaps(s, np.full(6, np.nan))


@pytest.mark.parametrize("tilt_deg", [0.0, 30.0])
def test_centre_line_heights_step_from_the_surface_to_the_axis(tilt_deg):
    """A level cylinder across the view: the ray through its axis enters it r / sin(theta) early."""
    cam = _looking_down(tilt_deg)
    radius, z_axis = 0.002, 0.02
    e = np.array([1.0, 0.3, 0.0]) / math.hypot(1.0, 0.3)  # the cable's direction
    # About 0.21 m off the camera's nadir, seen 26 deg off vertical.
    axis = np.array([0.35, 0.42, z_axis]) + np.linspace(-0.12, 0.12, 61)[:, None] * e
    uv = cam.project(axis)
    rays = cam.rays_board(uv)
    eye = cam.position_board
    # Independent ray-cylinder intersection: |(eye + t d - c) x e| = r, nearer root.
    w = eye - axis
    w_perp = w - np.outer(w @ e, e)
    d_perp = rays - np.outer(rays @ e, e)
    a = np.einsum("nk,nk->n", d_perp, d_perp)
    b = 2.0 * np.einsum("nk,nk->n", d_perp, w_perp)
    c = np.einsum("nk,nk->n", w_perp, w_perp) - radius**2
    t_hit = (-b - np.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)
    hit = eye + t_hit[:, None] * rays
    surface_depth = (hit - eye) @ cam.optical_axis_board
    heights = centre_line_heights(cam, uv, surface_depth, axis, radius)
    np.testing.assert_allclose(heights, z_axis, atol=1e-9)
    # Seen obliquely, "the radius below the surface point" would be 0.2 mm off in z and
    # 0.9 mm sideways.
    assert np.abs(hit[:, 2] - radius - z_axis).min() > 1.5e-4
    assert point_to_polyline(hit[:, :2], axis[[0, -1], :2]).min() > 7e-4
    unknown = surface_depth.copy()
    unknown[5] = np.nan
    assert np.isnan(centre_line_heights(cam, uv, unknown, axis, radius)[5])


def test_bad_depth_images_are_rejected():
    cam = _looking_down()
    tracker = CableTracker(cam)
    rgb = np.zeros((480, 640, 3), np.uint8)
    with pytest.raises(ParameterError, match=r"depth image shape \(480, 320\) does not match "
                                             r"the camera's \(height, width\) \(480, 640\)"):
        tracker.observe(rgb, depth_m=np.ones((480, 320)))
    with pytest.raises(ParameterError, match=r"depth image shape \(480, 640, 1\)"):
        tracker.observe(rgb, depth_m=np.ones((480, 640, 1)))
    holes = np.full((480, 640), 0.45)
    holes[10, 20] = np.nan
    with pytest.raises(ParameterError, match=r"1 pixels are not, first at \(row 10, col 20\)"):
        tracker.observe(rgb, depth_m=holes)
    holes[10, 20] = 0.0
    with pytest.raises(ParameterError, match="finite depths > 0"):
        check_depth_image(holes, (480, 640))
    with pytest.raises(ParameterError, match="float depths in .m., got dtype uint16"):
        check_depth_image(np.full((480, 640), 450, np.uint16), (480, 640))
    with pytest.raises(ParameterError, match="radius_m must be > 0"):
        TrackerParams(radius_m=0.0)
    with pytest.raises(ParameterError, match="depth_window_px must be an integer >= 0"):
        TrackerParams(depth_window_px=-1)


# Rendered RGB-D images of the work cell's board and overhead camera, the simulated cable.


def _sagging(low_m, high_m, samples=400):
    """The sine layout hanging from ``high_m`` at both ends to ``low_m`` in the middle."""
    layout = sine_layout(_BOARD, 0.13, 1.5, samples=samples)
    s = np.linspace(0.0, 1.0, samples)
    layout[:, 2] = low_m + (high_m - low_m) * (2.0 * s - 1.0) ** 2
    return layout


def _observe_rgbd(rig):
    with rig:
        rgb, depth = rig.render_rgbd()
        truth = rig.vertices_board()
        tracker = rig.tracker()
    head = truth[0]
    return tracker, tracker.observe(rgb, head_hint_board=head, depth_m=depth), rgb, truth


@pytest.mark.slow
def test_rendered_depth_is_metric_z_depth():
    """The board top (z = 0) reads the camera's height everywhere, not the ray length."""
    with CableRig.board_only(sine_layout(_BOARD, 0.13, 1.5), board=_BOARD) as rig:
        rgb, depth = rig.render_rgbd()
        np.testing.assert_array_equal(rgb, rig.render())  # depth rendering is off again
        cam = rig.camera()
    assert depth.shape == (480, 640) and depth.dtype == np.float32
    height = cam.position_board[2]
    # The board's centre and near its corners, where the rays are longest.
    board = np.array([[0.35, 0.2, 0.0], [0.02, 0.02, 0.0], [0.68, 0.02, 0.0], [0.68, 0.38, 0.0]])
    ij = np.rint(cam.project(board)).astype(int)
    at = depth[ij[:, 1], ij[:, 0]]
    np.testing.assert_allclose(at, height, atol=1e-5)
    assert np.linalg.norm(board[1] - cam.position_board) > height + 0.05  # range is not depth
    # Beyond the board's far edge the table lies table_drop lower.
    beyond = np.rint(cam.project(np.array([[0.35, _BOARD.width + 0.01, 0.0]]))).astype(int)[0]
    assert depth[beyond[1], beyond[0]] == pytest.approx(height + _BOARD.table_drop, abs=1e-5)


@pytest.mark.slow
@pytest.mark.parametrize("radius_m", [0.002, 0.003])
def test_cable_on_the_board_is_its_radius_high(radius_m):
    cable = CableParams(radius_m=radius_m, n_segments=30)
    tracker, obs, _, truth = _observe_rgbd(
        CableRig.board_only(sine_layout(_BOARD, 0.13, 1.5, height_m=radius_m), cable,
                            board=_BOARD))
    assert tracker.params.radius_m == radius_m and obs.depth_measured
    dz = obs.points_board[:, 2] - radius_m
    assert np.abs(dz).mean() <= 0.0005 and np.abs(dz).max() <= 0.001, dz
    err = tracking_error(obs.points_board, truth)
    assert err.mean_m <= 0.002 and err.max_m <= 0.006, err
    assert obs.length_m == pytest.approx(cable.length_m, rel=0.03)


@pytest.mark.slow
@pytest.mark.parametrize(
    "layout",
    [sine_layout(_BOARD, 0.13, 1.5, height_m=0.022), _sagging(0.005, 0.035)],
    ids=["raised-2cm", "sagging-3cm"],
)
def test_cable_off_the_board_is_placed_in_3d(layout):
    tracker, obs, rgb, truth = _observe_rgbd(CableRig.board_only(layout, board=_BOARD))
    assert np.ptp(truth[:, 2]) < 1e-9 or np.ptp(truth[:, 2]) > 0.025  # the layouts' truth
    dz = height_error(obs.points_board, truth)
    assert dz.mean_m <= 0.0015 and dz.max_m <= 0.004, dz
    err = tracking_error(obs.points_board, truth)
    assert err.mean_m <= 0.002 and err.max_m <= 0.006, err
    # The length is the 3-D cable's, not its shadow on the board.
    assert obs.length_m == pytest.approx(CableParams().length_m, rel=0.03)
    steps = np.linalg.norm(np.diff(obs.points_board, axis=0), axis=1)
    assert steps.max() <= tracker.params.step_m + 1e-12
    # The plane mapping, which has no height, misplaces the same image by parallax: a point
    # z above the plane h, r off the camera's axis at height H, lands r (z - h) / (H - z)
    # further out; the curve's distance takes the part of that across the cable.
    flat = tracker.observe(rgb, head_hint_board=truth[0])
    assert not flat.depth_measured
    camera, h = tracker.camera.position_board, tracker.params.height_m
    r = np.linalg.norm(truth[:, :2] - camera[:2], axis=1)
    parallax = float(np.mean(r * np.abs(truth[:, 2] - h) / (camera[2] - truth[:, 2])))
    flat_m = tracking_error(flat.points_board, truth).mean_m
    assert 0.6 * parallax < flat_m < parallax and flat_m > 5.0 * err.mean_m


@pytest.mark.slow
def test_noisy_depth_with_matching_smoothing_keeps_the_height():
    """Gaussian depth noise of 1 mm per pixel, as a real RGB-D sensor adds."""
    with CableRig.board_only(_sagging(0.005, 0.035), board=_BOARD) as rig:
        rgb, depth = rig.render_rgbd()
        truth = rig.vertices_board()
        base = rig.tracker()
    noisy = depth + np.random.default_rng(7).normal(0.0, 0.001, depth.shape)
    params = dataclasses.replace(base.params, height_smoothing_m=0.0005)
    obs = CableTracker(base.camera, params).observe(rgb, head_hint_board=truth[0], depth_m=noisy)
    dz = height_error(obs.points_board, truth)
    assert dz.mean_m <= 0.001 and dz.max_m <= 0.003, dz
    assert obs.length_m == pytest.approx(CableParams().length_m, rel=0.03)


@pytest.mark.slow
def test_bridged_heights_run_linearly_between_the_seen_ends():
    """A gripper-like box over the low middle of a sagging cable: seen z measured, bridge linear."""
    rig = CableRig.board_only(
        _sagging(0.005, 0.035), occluders=(Occluder((0.35, 0.2, 0.08), (0.05, 0.2, 0.02)),),
        board=_BOARD,
    )
    _, obs, _, truth = _observe_rgbd(rig)
    assert obs.pieces == 2
    seen = obs.observed
    dz = height_error(obs.points_board[seen], truth)
    assert dz.mean_m <= 0.0015 and dz.max_m <= 0.004, dz
    xy = point_to_polyline(obs.points_board[seen, :2], truth[:, :2])
    assert xy.mean() <= 0.002 and xy.max() <= 0.006
    gap = np.flatnonzero(~seen)
    assert len(gap) > 10 and np.all(np.diff(gap) == 1)
    before, after = gap[0] - 1, gap[-1] + 1
    s = arc_length(obs.points_board[:, :2])
    z = obs.points_board[:, 2]
    chord = np.interp(s[gap], [s[before], s[after]], [z[before], z[after]])
    np.testing.assert_allclose(z[gap], chord, atol=0.0005)
    # The true cable sags below the chord by about curvature * gap^2 / 8 (0.24 / m * (0.12
    # m)^2 / 8 = 0.4 mm): linear interpolation is the documented estimate, close but high.
    bridged = height_error(obs.points_board[gap], truth)
    assert 0.0 < bridged.bias_m < 0.0015, bridged


@pytest.mark.slow
def test_work_cell_depth_with_a_panda_wrist_over_the_cable():
    """The full cell: the hand and arm are in the depth image too; the cable's z stays right."""
    rig = CableRig.work_cell(sine_layout(_BOARD, 0.13, 1.5),
                             {"leader": [0.0, 0.6, 0.0, -2.4, 0.0, 3.0, 0.8]}, board=_BOARD)
    _, obs, _, truth = _observe_rgbd(rig)
    seen = obs.observed
    dz = height_error(obs.points_board[seen], truth)
    assert dz.mean_m <= 0.0015 and dz.max_m <= 0.004, dz
    xy = point_to_polyline(obs.points_board[seen, :2], truth[:, :2])
    assert xy.mean() <= 0.002 and xy.max() <= 0.006
