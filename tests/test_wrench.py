"""External wrench estimation at the flange: momentum observer vs known and true wrenches."""

from __future__ import annotations

import numpy as np
import pytest

from core.control.wrench_estimator import EstimatorParams
from core.errors import ParameterError
from core.sim.cell import Cell, CellConfig
from core.sim.cell_state import ArmCommand
from core.sim.scene import build_scene

KNOWN = np.array([3.0, -2.0, 5.0, 0.2, -0.1, 0.05])


@pytest.fixture(scope="module")
def bare_scene():
    return build_scene()


def test_estimator_params_validate():
    with pytest.raises(ParameterError, match="observer_gain"):
        EstimatorParams(observer_gain=0.0)


@pytest.mark.slow
def test_known_hand_force_is_recovered_within_0p2_N(bare_scene):
    cell = Cell(bare_scene)
    cell.run(0.1)
    cell.apply_wrench("leader", KNOWN)
    state = cell.run(0.5)
    est = state.leader.wrench_estimate
    assert np.abs(est[:3] - KNOWN[:3]).max() < 0.2
    assert np.abs(est[3:] - KNOWN[3:]).max() < 0.02
    # The lever of the applied force was fixed at application; the hand has since turned a bit.
    np.testing.assert_allclose(state.leader.wrench_true, KNOWN, atol=2e-3)
    assert np.abs(state.follower.wrench_estimate[:3]).max() < 0.05  # the other arm feels nothing


@pytest.mark.slow
def test_noisy_torques_low_pass_filtered_stay_within_0p2_N(bare_scene):
    sensing = EstimatorParams(observer_gain=100.0, torque_noise_Nm=0.2, cutoff_hz=5.0, seed=1)
    cell = Cell(bare_scene, CellConfig(estimator=sensing))
    cell.apply_wrench("follower", KNOWN)
    cell.run(0.6)
    samples = np.array([cell.step().follower.wrench_estimate[:3] for _ in range(300)])
    assert np.abs(samples.mean(axis=0) - KNOWN[:3]).max() < 0.2
    assert samples.std(axis=0).max() > 1e-4  # the noise is really there


#: A 1 kHz control tick on a 1 ms step, and the 500 Hz default on a 2 ms step.
RATES = [CellConfig(control_dt_s=1e-3, physics_dt_s=1e-3, fine_dt_s=2.5e-4), CellConfig()]


@pytest.mark.slow
@pytest.mark.parametrize("config", RATES, ids=["1ms", "2ms"])
def test_estimate_tracks_true_contact_wrench_when_pressing_the_board(bare_scene, config):
    cell = Cell(bare_scene, config)
    T = cell.state().leader.T_board_tcp.copy()
    T[2, 3] = 0.0  # fingertips reach ~9 mm below the TCP: they press into the board
    cell.set_command("leader", ArmCommand(T_board_tcp=T, stiffness=[800.0] * 3 + [60.0] * 3))
    cell.run(1.5)
    est, true = [], []
    for _ in range(round(0.3 / config.control_dt_s)):
        s = cell.step().leader
        est.append(s.wrench_estimate[:3])
        true.append(s.wrench_true[:3])
    est, true = np.array(est), np.array(true)
    assert true[:, 2].mean() > 3.0  # the board pushes up on the fingers
    rms = np.sqrt(np.mean(np.sum((est - true) ** 2, axis=1)))
    assert rms < 0.5


@pytest.mark.slow
@pytest.mark.parametrize("config", RATES, ids=["1ms", "2ms"])
def test_estimate_stays_within_0p5_N_rms_while_the_arm_sweeps(bare_scene, config):
    """The observer's dynamic terms (M_dot qd, C^T qd) hold while the arm moves fast.

    A known force on the hand while the TCP sweeps 6 cm at 1 Hz (up to 0.38 m/s): the estimate
    must follow the true wrench within 0.5 N RMS. A controller or observer fed stale or
    mismatched dynamics terms (a tick late, another state's M) fails this.
    """
    cell = Cell(bare_scene, config)
    home = cell.state().leader.T_board_tcp.copy()
    cell.apply_wrench("leader", KNOWN)
    err = []
    for k in range(round(0.8 / config.control_dt_s)):
        t = k * cell.config.control_dt_s
        T = home.copy()
        T[0, 3] += 0.06 * np.sin(2.0 * np.pi * t)
        cell.set_command("leader", ArmCommand(T_board_tcp=T, twist=np.zeros(6)))
        s = cell.step().leader
        if t >= 0.15:
            err.append(s.wrench_estimate[:3] - s.wrench_true[:3])
    speed = np.linalg.norm(cell.state().leader.dq)
    rms = np.sqrt(np.mean(np.sum(np.array(err) ** 2, axis=1)))
    assert speed > 0.1  # the arm was moving
    assert rms < 0.5
