"""The cell adapter of the skills: command conversion, x' softening, measurement and noise."""

from __future__ import annotations

import numpy as np
import pytest

from core.control.gripper import GripperState
from core.errors import ParameterError
from core.sim.cell import Cell
from core.sim.cell_state import ArmState
from core.sim.scene import build_scene
from core.skills.cell_plant import CellPlant, CellPlantConfig, skill_to_cell_command
from core.skills.interface import ArmCommand, ArmCommands
from core.skills.roles import ArmRoles
from core.skills.task import ClipTask

TANGENT = np.array([0.0, -1.0, 0.0])  # x' along -y, as in the clip experiment
OPENING = np.array([1.0, 0.0])


def _arm_at(tcp: np.ndarray) -> ArmState:
    T = np.eye(4)
    T[:3, 3] = tcp
    return ArmState(
        name="leader", q=np.zeros(7), dq=np.zeros(7), tau=np.zeros(7), T_board_flange=T,
        T_board_tcp=T, T_board_target=T, wrench_estimate=np.zeros(6), wrench_true=np.zeros(6),
        stiffness=np.ones(6), gripper=GripperState(0.08, 0.08, 0.0, False),
    )


def test_softened_target_gives_the_tangent_stiffness_along_x_prime_only():
    config = CellPlantConfig(tangent_stiffness_N_m=200.0)
    nominal = np.eye(4)
    nominal[:3, 3] = [0.3, 0.2, 0.03]
    error = np.array([0.004, -0.01, 0.002])  # TCP minus nominal target, board axes
    arm = _arm_at(nominal[:3, 3] + error)
    command = ArmCommand(np.array([0.01, 0.0, 0.0]), np.array([0.0, -4.0, 0.0]))
    out = skill_to_cell_command(command, arm, nominal, TANGENT, config)
    k = np.asarray(config.stiffness)[:3]
    spring = -k * (arm.tcp_position - out.T_board_tcp[:3, 3])  # what the cell's K will pull
    assert spring @ TANGENT == pytest.approx(-200.0 * (error @ TANGENT))
    np.testing.assert_allclose(spring[[0, 2]], -1000.0 * error[[0, 2]])
    np.testing.assert_allclose(out.twist, [0.01, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(out.wrench, [0, -4.0, 0, 0, 0, 0])
    np.testing.assert_allclose(out.stiffness, config.stiffness)


def test_position_control_tracks_the_nominal_target_stiffly_on_every_axis():
    config = CellPlantConfig()
    nominal = np.eye(4)
    nominal[:3, 3] = [0.3, 0.2, 0.03]
    arm = _arm_at(nominal[:3, 3] + [0.004, -0.01, 0.002])
    command = ArmCommand(np.array([0.01, 0.0, 0.0]), np.array([0.0, -4.0, 0.0]))
    out = skill_to_cell_command(command, arm, nominal, TANGENT, config, position_control=True)
    np.testing.assert_allclose(out.T_board_tcp, nominal)  # not pulled toward the TCP along x'
    np.testing.assert_allclose(out.stiffness, config.position_stiffness)
    assert out.stiffness[1] == 10.0 * config.stiffness[1]
    np.testing.assert_allclose(out.wrench, [0, -4.0, 0, 0, 0, 0])
    held = skill_to_cell_command(ArmCommand.holding(), arm, nominal, TANGENT, config,
                                 position_control=True)
    np.testing.assert_allclose(held.stiffness, config.position_stiffness)


def test_hold_keeps_the_nominal_target_with_no_twist_or_force():
    nominal = np.eye(4)
    nominal[:3, 3] = [0.3, 0.2, 0.03]
    arm = _arm_at(nominal[:3, 3] + [0.0, 0.01, 0.0])
    out = skill_to_cell_command(ArmCommand.holding(), arm, nominal, TANGENT, CellPlantConfig())
    np.testing.assert_allclose(out.T_board_tcp, nominal)
    assert not out.twist.any() and not out.wrench.any()


def test_config_rejects_a_tangent_stiffness_above_the_translational_one():
    with pytest.raises(ParameterError, match="must not exceed"):
        CellPlantConfig(tangent_stiffness_N_m=1500.0)
    with pytest.raises(ParameterError, match="stiffness must be 6 positive"):
        CellPlantConfig(stiffness=(1.0, 2.0))
    with pytest.raises(ParameterError, match="position_stiffness must be 6 positive"):
        CellPlantConfig(position_stiffness=(1e4, 1e4, 1e4, 0.0, 300.0, 300.0))


@pytest.fixture(scope="module")
def free_cell_task():
    scene = build_scene()
    cell = Cell(scene)
    tcp = cell.state().leader.tcp_position
    task = ClipTask.on_board(np.eye(4), tcp + [0.05, 0.0, 0.0], OPENING, TANGENT[:2])
    return cell, task


@pytest.mark.slow
def test_free_arm_settles_where_the_shaped_springs_balance_the_forces(free_cell_task):
    cell, task = free_cell_task
    config = CellPlantConfig(tangent_stiffness_N_m=300.0)
    plant = CellPlant(cell, task, config)
    start = {a: plant.state.arm(a).tcp_position.copy() for a in ("leader", "follower")}
    force = np.array([3.0, -2.0, 0.0])  # 3 N along u (+x), 2 N along x' (-y)
    hold = ArmCommand.holding()
    commands = ArmCommands(ArmCommand(np.zeros(3), force), hold)
    for _ in range(2500):
        plant.apply(commands)
    moved = plant.state.leader.tcp_position - start["leader"]
    # Along u the full 1000 N/m spring, along x' the softened 300 N/m (within 5 %).
    assert moved[0] == pytest.approx(3.0 / 1000.0, rel=0.05)
    assert moved @ TANGENT == pytest.approx(2.0 / 300.0, rel=0.05)
    held = plant.state.follower.tcp_position - start["follower"]
    assert np.linalg.norm(held) < 5e-4
    m = plant.measure()
    np.testing.assert_allclose(m.f_leader_ext_N, plant.state.leader.wrench_estimate[:3])
    np.testing.assert_allclose(m.x_leader_world, plant.state.leader.tcp_position)
    assert m.t_s == pytest.approx(plant.state.time_s)
    assert m.shape_world is None  # no camera here: the simulator's cable is not a measurement


@pytest.mark.slow
def test_force_noise_has_the_configured_sigma(free_cell_task):
    cell, task = free_cell_task
    plant = CellPlant(cell, task, CellPlantConfig(force_noise_N=0.5, seed=3))
    hold = ArmCommands(ArmCommand.holding(), ArmCommand.holding())
    noise = []
    for _ in range(400):
        m = plant.measure()
        noise.append(m.f_leader_ext_N - plant.state.leader.wrench_estimate[:3])
        plant.apply(hold)
    assert np.std(noise) == pytest.approx(0.5, rel=0.1)
    assert abs(np.mean(noise)) < 0.1


@pytest.mark.slow
def test_position_control_takes_over_the_pose_and_yields_ten_times_less(free_cell_task):
    cell, task = free_cell_task
    plant = CellPlant(cell, task, CellPlantConfig())
    force = np.array([3.0, -2.0, 0.0])  # 3 N along u (+x), 2 N along x' (-y)
    commands = ArmCommands(ArmCommand(np.zeros(3), force), ArmCommand.holding())
    for _ in range(500):  # still creeping along the soft x' when the position loop takes over
        plant.apply(commands)
    compliant = plant.state.leader.tcp_position.copy()
    plant.position_control = True
    np.testing.assert_allclose(plant.nominal_target("leader")[:3, 3], compliant)
    assert plant.position_control
    for _ in range(700):
        plant.apply(commands)
    # Anchored at the compliant pose, the force now only deflects the stiff 10 kN/m spring.
    moved = plant.state.leader.tcp_position - compliant
    k = CellPlantConfig().position_stiffness[0]
    np.testing.assert_allclose(moved[:2], force[:2] / k, atol=5e-5)


@pytest.mark.slow
def test_swapped_roles_measure_and_command_the_other_arms(free_cell_task):
    cell, task = free_cell_task
    plant = CellPlant(cell, task, CellPlantConfig(), roles=ArmRoles().swapped)
    start = {a: plant.state.arm(a).tcp_position.copy() for a in ("leader", "follower")}
    # The skill's leader command (a 2 mm/s push along u) must move the arm named "follower".
    commands = ArmCommands(ArmCommand(np.array([0.002, 0.0, 0.0]), np.zeros(3)),
                           ArmCommand.holding())
    for _ in range(500):
        plant.apply(commands)
    moved = {a: plant.state.arm(a).tcp_position - start[a] for a in start}
    assert moved["follower"][0] > 5e-4
    assert np.linalg.norm(moved["leader"]) < 5e-4
    m = plant.measure()
    np.testing.assert_allclose(m.x_leader_world, plant.state.follower.tcp_position)
    np.testing.assert_allclose(m.x_follower_world, plant.state.leader.tcp_position)
    np.testing.assert_allclose(m.f_follower_ext_N, plant.state.leader.wrench_estimate[:3])


def test_offset_moves_both_nominal_targets_and_the_motion_goes_on_from_there(free_cell_task):
    cell, task = free_cell_task
    plant = CellPlant(cell, task, CellPlantConfig())
    before = {a: plant.nominal_target(a) for a in ("leader", "follower")}
    plant.offset(np.array([0.0, 0.0, 0.003]))
    for arm, T in before.items():
        np.testing.assert_allclose(plant.nominal_target(arm)[:3, 3] - T[:3, 3], [0, 0, 0.003])
        np.testing.assert_array_equal(plant.nominal_target(arm)[:3, :3], T[:3, :3])
    with pytest.raises(ParameterError, match="delta_world"):
        plant.offset(np.array([0.0, np.nan, 0.0]))
