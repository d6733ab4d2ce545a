"""The Cell interface: frozen snapshots, commands, step switching near clips, divergence."""

from __future__ import annotations

import numpy as np
import pytest
from test_scene import make_layout  # pytest puts tests/ on sys.path (no package)

from core.errors import ParameterError, SimulationDiverged, SimulationError
from core.sim.cable import CableParams
from core.sim.cell import Cell, CellConfig
from core.sim.cell_state import ArmCommand, CellState, ClipStatus
from core.sim.clip_seats import ClipSeats
from core.sim.scene import build_scene


@pytest.fixture(scope="module")
def clip_scene():
    layout = make_layout([[0.1, 0.05], [0.6, 0.05]], [("F1", [0.35, 0.05], [0.0, -1.0], 0.25)])
    return build_scene(layout, cable=CableParams())


@pytest.mark.slow
def test_snapshot_is_frozen_and_complete(clip_scene):
    cell = Cell(clip_scene)
    state = cell.step()
    assert state.time_s == pytest.approx(cell.config.control_dt_s)
    assert state.cable_vertices.shape == (CableParams().n_segments + 1, 3)
    assert state.clips[0].name == "F1" and state.clips[0].state == "empty"
    arm = state.arm("leader")
    assert arm.q.shape == (7,) and arm.T_board_flange.shape == (4, 4)
    assert arm.wrench_estimate.shape == arm.wrench_true.shape == (6,)
    np.testing.assert_allclose(arm.T_board_tcp[:3, 2], [0, 0, -1], atol=1e-6)  # top-down home
    with pytest.raises(ValueError):
        arm.q[0] = 1.0
    with pytest.raises(ParameterError, match="unknown arm"):
        state.arm("third")


@pytest.mark.slow
def test_snapshot_arrays_are_read_only_and_its_clips_follow_its_own_vertices(clip_scene):
    """A snapshot's arrays are its own: later ticks change none, its clips come from them."""
    cell = Cell(clip_scene)
    cell.set_command("leader", ArmCommand(twist=[0.05, 0.0, 0.0, 0.0, 0.0, 0.0]))
    state = cell.step()
    before = {f: getattr(state.leader, f).copy() for f in ("q", "dq", "tau", "T_board_tcp",
                                                          "T_board_target", "wrench_true")}
    vertices = state.cable_vertices.copy()
    for name, value in before.items():
        assert not getattr(state.leader, name).flags.writeable, name
    cell.run(0.05)  # clips not read yet: worked out from the snapshot's vertices, not the cell's
    assert state.clips == ClipSeats(clip_scene.clips).statuses(vertices)
    assert state.clips is state.clips  # worked out once
    for name, value in before.items():
        np.testing.assert_array_equal(getattr(state.leader, name), value)
    np.testing.assert_array_equal(state.cable_vertices, vertices)
    given = CellState(0.0, state.leader, state.follower, vertices, (ClipStatus("F1", "seated"),))
    assert given.seated == ("F1",)


@pytest.mark.slow
def test_fine_step_only_while_the_cable_is_near_a_clip(clip_scene):
    far = Cell(clip_scene, CellConfig(clip_zone_m=0.01))
    far.run(0.01)
    assert far.model.opt.timestep == pytest.approx(far.config.physics_dt_s)
    near = Cell(clip_scene, CellConfig(clip_zone_m=0.06))
    near.run(0.01)
    assert near.model.opt.timestep == pytest.approx(near.config.fine_dt_s)
    assert near.timings.fine_simulated_s == pytest.approx(0.01)


@pytest.mark.slow
def test_twist_command_moves_the_target_at_that_speed(clip_scene):
    cell = Cell(clip_scene)
    start = cell.state().leader.T_board_target[:3, 3].copy()
    cell.set_command("leader", ArmCommand(twist=[0.05, 0.0, 0.0, 0.0, 0.0, 0.0]))
    state = cell.run(0.2)
    np.testing.assert_allclose(state.leader.T_board_target[:3, 3] - start, [0.01, 0, 0], atol=1e-9)


@pytest.mark.slow
def test_runaway_raises_with_time_and_last_good_state(clip_scene):
    cell = Cell(clip_scene)
    cell.run(0.005)
    cell.apply_wrench("follower", [0.0, 0.0, 5e5, 0.0, 0.0, 0.0])
    with pytest.raises(SimulationDiverged, match="diverged at t = ") as info:
        cell.run(0.5)
    assert isinstance(info.value, SimulationError)
    last = info.value.last_state
    assert last.time_s < info.value.time_s
    assert np.all(np.isfinite(last.follower.q)) and np.all(np.isfinite(last.cable_vertices))


@pytest.mark.slow
def test_nan_state_raises_instead_of_returning_nan(clip_scene):
    cell = Cell(clip_scene)
    cell.data.qvel[0] = np.nan
    with pytest.raises(SimulationDiverged, match="NaN|bad acceleration"):
        cell.step()


def test_arm_command_validates_shapes():
    with pytest.raises(ParameterError, match="twist"):
        ArmCommand(twist=[0.0, 1.0])
    with pytest.raises(ParameterError, match="rotation"):
        ArmCommand(T_board_tcp=np.diag([1.0, 1.0, -1.0, 1.0]))


def test_twist_speed_has_its_own_divergence_bound():
    scene = build_scene(cable=CableParams(length_m=0.3, n_segments=12))
    twist = scene.cable.twist_dofs(scene.model)
    assert len(twist) == 12
    assert all("_twist" in scene.model.joint(scene.model.dof_jntid[d]).name for d in twist)
    relaxed = Cell(scene, CellConfig(twist_max_speed=500.0)).speed_bound
    np.testing.assert_array_equal(relaxed[twist], 500.0)
    others = np.setdiff1d(np.arange(scene.model.nv), twist)
    np.testing.assert_array_equal(relaxed[others], 50.0)
    np.testing.assert_array_equal(Cell(scene, CellConfig()).speed_bound, 50.0)


def _loop_true_wrench(cell, arm):
    """The true contact wrench as mj_contactForce gives it, contact by contact (reference)."""
    import mujoco

    m, d = cell.model, cell.data
    h = cell.scene.arms[arm]
    hand = np.isin(m.geom_bodyid, h.hand_bodies)
    origin = d.xpos[h.flange_body]
    total, local = np.zeros(6), np.zeros(6)
    for i in range(d.ncon):
        g1, g2 = d.contact[i].geom
        mine1, mine2 = g1 >= 0 and hand[g1], g2 >= 0 and hand[g2]
        if mine1 == mine2:
            continue
        mujoco.mj_contactForce(m, d, i, local)
        frame = d.contact[i].frame.reshape(3, 3).T
        sign = 1.0 if mine2 else -1.0
        f = sign * frame @ local[:3]
        total[:3] += f
        total[3:] += sign * frame @ local[3:] + np.cross(d.contact[i].pos - origin, f)
    return total


def test_contact_wrenches_are_read_as_mj_contact_force_gives_them(clip_scene):
    """Known answer: the vectorised efc_force read equals mj_contactForce for every contact."""
    import mujoco

    from core.sim.contact import contact_wrenches_local

    cell = Cell(clip_scene)
    cell.run(0.02)  # the cable settles onto the board: many flex contacts
    d = cell.data
    assert d.ncon > 10
    expected = np.zeros((d.ncon, 6))
    for i in range(d.ncon):
        mujoco.mj_contactForce(cell.model, d, i, expected[i])
    got = contact_wrenches_local(cell.model, d, np.arange(d.ncon))
    np.testing.assert_allclose(got, expected, atol=1e-12)
    assert np.abs(expected[:, 0]).max() > 0.0


@pytest.mark.slow
def test_true_wrench_of_fingers_pressing_the_board_matches_the_contact_by_contact_sum():
    cell = Cell(build_scene())
    T = cell.state().leader.T_board_tcp.copy()
    T[2, 3] = 0.0  # the fingertips press into the board
    cell.set_command("leader", ArmCommand(T_board_tcp=T, stiffness=[800.0] * 3 + [60.0] * 3))
    state = cell.run(0.8)
    assert state.leader.wrench_true[2] > 3.0
    np.testing.assert_allclose(state.leader.wrench_true, _loop_true_wrench(cell, "leader"),
                               atol=1e-9)
    np.testing.assert_allclose(state.follower.wrench_true, np.zeros(6), atol=1e-12)


def test_contact_force_on_the_flex_sums_mj_contact_force_with_the_flex_side_signed(clip_scene):
    """Known answer: the table lookup of geoms gives the contact-by-contact sum, and the board
    holds the resting cable up (+z)."""
    import mujoco

    from core.sim.contact import contact_force_on_flex

    cell = Cell(clip_scene)
    cell.run(0.05)
    m, d = cell.model, cell.data
    board = [g for g in range(m.ngeom) if m.geom_bodyid[g] == 0]  # world geoms: board, clips
    expected, local = np.zeros(3), np.zeros(6)
    for i in range(d.ncon):
        con = d.contact[i]
        for side, sign in ((0, -1.0), (1, 1.0)):  # the flex as object 1 or as object 2
            other = con.geom[1 - side]
            if con.flex[side] == 0 and other >= 0 and other in board:
                mujoco.mj_contactForce(m, d, i, local)
                expected += sign * con.frame.reshape(3, 3).T @ local[:3]
                break
    got = contact_force_on_flex(m, d, 0, np.array(board))
    np.testing.assert_allclose(got, expected, atol=1e-12)
    assert got[2] > 0.0
