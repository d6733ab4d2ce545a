"""DLO status: sign conventions of tension and f_u, exact thresholds, hysteresis, C only while T."""

import math

import numpy as np
import pytest

from core.errors import ParameterError
from core.skills import (
    ClipTask,
    DloStatus,
    DloStatusEstimator,
    Measurement,
    StatusThresholds,
    opening_force_N,
    tension_N,
)

# A task whose frame is not the world's: the clip opening u points along world +x, the cable runs
# along world -y (follower at +y, leader at -y), both in the board plane z = 0.
TASK = ClipTask(
    entry_world=[0.3, 0.1, 0.02], opening_world=[2.0, 0.0, 0.0], tangent_world=[0.0, -1.0, 0.0]
)
HEAD = np.array([0.3, -0.05, 0.02])


def force(tension: float, f_u: float) -> np.ndarray:
    """The external force on the leader for a given cable tension and clip reaction."""
    return -tension * TASK.tangent_world + f_u * TASK.opening_world


def test_task_frame_is_orthonormal_and_right_handed():
    R = TASK.R_world_skill
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(TASK.opening_world, [1, 0, 0])
    np.testing.assert_allclose(TASK.normal_world, [0, 0, 1])


def test_task_projects_a_slightly_skew_tangent_and_rejects_a_parallel_one():
    task = ClipTask([0, 0, 0], [0, 1, 0], [1, 0.1, 0])
    np.testing.assert_allclose(task.tangent_world, [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(task.opening_world, [0, 1, 0])
    with pytest.raises(ParameterError, match="orthogonal"):
        ClipTask([0, 0, 0], [0, 1, 0], [0.5, 1, 0])
    with pytest.raises(ParameterError, match="non-zero"):
        ClipTask([0, 0, 0], [0, 0, 0], [1, 0, 0])
    with pytest.raises(ParameterError, match="3-vector"):
        ClipTask([0, 0], [0, 1, 0], [1, 0, 0])


def test_task_on_board_maps_board_values_to_world():
    T = np.eye(4)
    T[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]  # board rotated 90 deg about z
    T[:3, 3] = [1.0, 2.0, 0.5]
    task = ClipTask.on_board(T, [0.1, 0.2, 0.03], opening_board=[0, 1], tangent_board=[1, 0])
    np.testing.assert_allclose(task.entry_world, [0.8, 2.1, 0.53])
    np.testing.assert_allclose(task.opening_world, [-1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(task.tangent_world, [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(task.normal_world, [0, 0, 1], atol=1e-12)
    with pytest.raises(ParameterError, match="rigid transform"):
        ClipTask.on_board(2 * T, [0, 0, 0], [0, 1], [1, 0])
    with pytest.raises(ParameterError, match="board plane"):
        ClipTask.on_board(T, [0, 0, 0], [0, 1, 0], [1, 0])


def test_depth_is_positive_past_the_entry_along_minus_u():
    assert TASK.depth(TASK.entry_world - 0.02 * TASK.opening_world) == pytest.approx(0.02)
    assert TASK.depth(TASK.entry_world + 0.01 * TASK.opening_world) == pytest.approx(-0.01)
    # Motion along the cable or the normal does not change the depth.
    assert TASK.depth(TASK.entry_world + 0.3 * TASK.tangent_world) == pytest.approx(0.0)


def test_sign_conventions_tension_and_opening_force():
    # A taut cable pulls the leader back toward the follower (-x'): positive tension.
    assert tension_N(TASK, -3.0 * TASK.tangent_world) == pytest.approx(3.0)
    # Pushing along -u into the clip, the clip pushes back along +u: f_u > 0.
    assert opening_force_N(TASK, 6.0 * TASK.opening_world) == pytest.approx(6.0)
    # In world terms for this task: x' = -y, u = +x.
    assert tension_N(TASK, [0.0, 2.5, 0.0]) == pytest.approx(2.5)
    assert opening_force_N(TASK, [4.0, 1.0, 7.0]) == pytest.approx(4.0)


def test_tensity_switches_exactly_above_F_s():
    est = DloStatusEstimator(TASK, StatusThresholds(F_s_N=2.0, F_c_N=5.0))
    flags = [
        est.update(HEAD, force(t, 0.0)).tensity
        for t in (0.0, 1.999999, 2.0, math.nextafter(2.0, 3.0), 2.5, 2.0, 1.0)
    ]
    assert flags == [False, False, False, True, True, False, False]


def test_contact_switches_exactly_above_F_c_and_only_while_taut():
    est = DloStatusEstimator(TASK, StatusThresholds(F_s_N=2.0, F_c_N=5.0))
    stream = [
        (3.0, 4.9),
        (3.0, 5.0),
        (3.0, math.nextafter(5.0, 6.0)),
        (3.0, 8.0),
        (0.5, 8.0),
        (3.0, 8.0),
        (3.0, 4.0),
    ]
    states = [(s.tensity, s.contact) for s in (est.update(HEAD, force(*v)) for v in stream)]
    assert states == [
        (True, False),
        (True, False),
        (True, True),
        (True, True),
        (False, False),
        (True, True),
        (True, False),
    ]


def test_hysteresis_holds_flags_until_below_the_band():
    est = DloStatusEstimator(TASK, StatusThresholds(F_s_N=2.0, F_c_N=5.0, hysteresis_N=1.0))
    stream = [(2.5, 5.5), (1.5, 4.5), (1.1, 4.1), (0.99, 3.99), (1.5, 4.5), (2.01, 5.01)]
    states = [(s.tensity, s.contact) for s in (est.update(HEAD, force(*v)) for v in stream)]
    assert states == [
        (True, True),
        (True, True),
        (True, True),
        (False, False),
        (False, False),
        (True, True),
    ]
    est.reset()
    assert not est.update(HEAD, force(1.5, 4.5)).tensity


def test_status_carries_head_and_shape():
    est = DloStatusEstimator(TASK, StatusThresholds(2.0, 5.0))
    shape = np.array([[0.3, 0.2, 0.02], [0.3, 0.0, 0.02], [0.3, -0.05, 0.02]])
    status = est.update(HEAD, force(3.0, 0.0), shape)
    np.testing.assert_array_equal(status.head, HEAD)
    np.testing.assert_array_equal(status.shape, shape)
    assert est.update(HEAD, force(3.0, 0.0)).shape is None
    with pytest.raises(ParameterError, match=r"\(N, 3\)"):
        est.update(HEAD, force(3.0, 0.0), shape[:, :2])


def test_status_rejects_contact_without_tension():
    with pytest.raises(ParameterError, match="taut"):
        DloStatus(shape=None, head=HEAD, tensity=False, contact=True)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"F_s_N": 0.0, "F_c_N": 5.0}, "F_s_N must be > 0"),
        ({"F_s_N": 2.0, "F_c_N": -1.0}, "F_c_N must be > 0"),
        ({"F_s_N": 2.0, "F_c_N": 5.0, "hysteresis_N": 2.0}, "hysteresis_N must be below"),
        ({"F_s_N": 2.0, "F_c_N": 5.0, "hysteresis_N": -0.1}, "hysteresis_N must be >= 0"),
    ],
)
def test_thresholds_validation(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        StatusThresholds(**kwargs)


def test_measurement_copies_views_of_mutable_buffers():
    buffer = np.array([0.1, 0.2, 0.3, 1.0, 2.0, 3.0])
    view = buffer[3:]
    view.setflags(write=False)  # a read-only view, as a simulator state might hand out
    m = Measurement(0.0, buffer[:3], view)
    buffer[:] = 0.0
    np.testing.assert_array_equal(m.x_leader_world, [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(m.f_leader_ext_N, [1.0, 2.0, 3.0])
    assert not m.f_leader_ext_N.flags.writeable
    with pytest.raises(ParameterError, match="finite"):
        Measurement(0.0, [0, 0, 0], [0, np.inf, 0])
    with pytest.raises(ParameterError, match="t_s must be a number"):
        Measurement("now", [0, 0, 0], [0, 0, 0])
