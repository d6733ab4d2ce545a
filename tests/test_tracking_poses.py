"""Shape-tracking pose selection: distance constraints, heights, follow constraint, tilt."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from core.errors import ParameterError, PlanningError
from core.motion.tracking_poses import (
    TrackingParams,
    plane_objective,
    tracking_poses,
)

PARAMS = TrackingParams(
    leader_distance_m=0.1, grasp_distance_m=0.07, fixture_height_m=0.03, free_height_m=0.12,
    max_tilt_rad=math.radians(25.0),
)


def _wave(n: int = 600) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n)
    return np.c_[0.05 + 0.6 * t, 0.2 + 0.08 * np.sin(2 * np.pi * 1.25 * t)]


def _fixtures(points: np.ndarray) -> np.ndarray:
    return points[[120, 250, 380, 480]]


def _arc_of(points: np.ndarray, p: np.ndarray) -> float:
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)]
    return float(s[np.argmin(np.linalg.norm(points - p, axis=1))])


def test_straight_cable_known_answer():
    """On a straight cable along x the targets sit exactly r_1 ahead and l_p behind psi."""
    desired = np.c_[np.linspace(0.05, 0.65, 7), np.full(7, 0.2)]
    observed = desired + [0.0, 0.004]  # the cable lies 4 mm beside the desired line
    fixtures = np.array([[0.2, 0.2], [0.4, 0.2]])
    poses = tracking_poses(desired, observed, fixtures, 1, params=PARAMS)
    np.testing.assert_allclose(poses.leader.x, [0.5, 0.2], atol=1e-12)
    dx = math.sqrt(0.07**2 - 0.004**2)
    np.testing.assert_allclose(poses.follower.x, [0.4 - dx, 0.204], atol=1e-12)
    np.testing.assert_allclose(poses.leader.tangent, [1.0, 0.0])
    # Leader, psi_1 ahead, psi_0 behind: the flange leans back, away from the leader.
    assert poses.follower.w[1] == pytest.approx(-PARAMS.max_tilt_rad)
    assert poses.leader_arc_m == pytest.approx(0.45)


def test_distance_constraints_on_a_curved_cable():
    desired = _wave()
    rng = np.random.default_rng(2)
    observed = desired + rng.normal(0.0, 0.001, desired.shape)
    fixtures = _fixtures(desired)
    for i, psi in enumerate(fixtures):
        poses = tracking_poses(desired, observed, fixtures, i, params=PARAMS)
        assert np.linalg.norm(poses.leader.x - psi) == pytest.approx(0.1, abs=1e-9)
        assert np.linalg.norm(poses.follower.x - psi) == pytest.approx(0.07, abs=1e-9)
        # Leader beyond psi_i along V*, follower on the other (tail) side along V_t.
        assert poses.leader_arc_m > _arc_of(desired, psi)
        assert poses.grasp_arc_m < _arc_of(observed, psi)
        # Both targets lie on their polylines.
        assert np.min(np.linalg.norm(desired - poses.leader.x, axis=1)) < 0.002
        assert np.min(np.linalg.norm(observed - poses.follower.x, axis=1)) < 0.002


def test_heights_follow_the_phase():
    desired = _wave()
    fixtures = _fixtures(desired)
    moving = tracking_poses(desired, desired, fixtures, 1, params=PARAMS, phase="moving")
    at = tracking_poses(desired, desired, fixtures, 1, params=PARAMS, phase="at_fixture")
    assert moving.leader.z_d == pytest.approx(0.12 - 0.03)
    assert moving.leader.position_m[2] == pytest.approx(0.12)
    assert at.leader.z_d == 0.0 and at.follower.z_d == 0.0
    assert at.leader.position_m[2] == pytest.approx(0.03)
    with pytest.raises(ParameterError, match="phase"):
        tracking_poses(desired, desired, fixtures, 1, params=PARAMS, phase="hovering")


def test_leader_flange_normal_to_board_and_follower_aligned():
    desired = _wave()
    fixtures = _fixtures(desired)
    for i in range(len(fixtures)):
        poses = tracking_poses(desired, desired, fixtures, i, params=PARAMS)
        R1, R2 = poses.leader.R_board_tcp, poses.follower.R_board_tcp
        np.testing.assert_allclose(R1[:, 2], [0.0, 0.0, -1.0], atol=1e-12)
        # Gripper x along the desired shape's tangent at x'_1.
        np.testing.assert_allclose(R1[:2, 0], poses.leader.tangent, atol=1e-12)
        # Follow constraint: same w_x', w_z' in the same frame; the tilt turns about y' only.
        assert poses.follower.w[0] == poses.leader.w[0]
        assert poses.follower.w[2] == poses.leader.w[2]
        np.testing.assert_allclose(R2[:, 1], R1[:, 1], atol=1e-12)
        tilt = math.acos(np.clip(-R2[2, 2], -1.0, 1.0))
        assert tilt == pytest.approx(abs(poses.follower.w[1]), abs=1e-9)


def _independent_objective(poses, w_y: float, fixtures: np.ndarray, index: int) -> float:
    """Eq. collision_plane evaluated from scratch: flange point and parallel Y'-Z' planes."""
    follower = dataclasses.replace(poses.follower, w=(math.pi, w_y, 0.0))
    flange = follower.T_board_tcp[:3, 3] - PARAMS.wrist_offset_m * follower.T_board_tcp[:3, 2]
    t = np.r_[poses.leader.tangent, 0.0]
    grasp = np.r_[poses.follower.x, 0.0]
    obstacles = [poses.leader.position_m] + [
        np.r_[fixtures[k], PARAMS.fixture_height_m] for k in (index, index - 1) if k >= 0
    ]
    total = 0.0
    for q in obstacles:
        n = t if (q - grasp) @ t >= 0.0 else -t
        total += (q - flange) @ n / np.linalg.norm(n)
    return float(total)


def test_tilt_maximises_summed_plane_distances_against_a_grid():
    desired = _wave()
    fixtures = _fixtures(desired)
    grid = np.linspace(-PARAMS.max_tilt_rad, PARAMS.max_tilt_rad, 201)
    for i in range(len(fixtures)):
        poses = tracking_poses(desired, desired, fixtures, i, params=PARAMS)
        values = [_independent_objective(poses, w, fixtures, i) for w in grid]
        best = _independent_objective(poses, poses.follower.w[1], fixtures, i)
        assert best >= max(values) - 1e-12
        assert poses.follower.w[1] == pytest.approx(grid[int(np.argmax(values))], abs=1e-12)
        assert poses.tilt_objective_m == pytest.approx(best, abs=1e-12)
        assert plane_objective(list(poses.obstacles), poses.follower, PARAMS.wrist_offset_m) == (
            pytest.approx(best, abs=1e-12)
        )


def test_first_fixture_has_no_previous_plane():
    desired = _wave()
    poses = tracking_poses(desired, desired, _fixtures(desired), 0, params=PARAMS)
    assert [p.name for p in poses.obstacles] == ["leader", "psi_0"]


def test_unusable_inputs_raise():
    desired = _wave()
    fixtures = _fixtures(desired)
    with pytest.raises(PlanningError, match="end"):
        tracking_poses(desired, desired, desired[[590]], 0, params=PARAMS)
    with pytest.raises(PlanningError, match="passes"):
        tracking_poses(desired, desired + [0.0, 0.2], fixtures, 1, params=PARAMS)
    with pytest.raises(ParameterError, match="index"):
        tracking_poses(desired, desired, fixtures, 4, params=PARAMS)
    with pytest.raises(ParameterError, match="free_height_m"):
        TrackingParams(fixture_height_m=0.05, free_height_m=0.04)
