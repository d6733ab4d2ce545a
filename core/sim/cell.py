"""The headless work cell: two impedance-controlled Pandas, cable and clips, one tick per step.

:meth:`Cell.step` is one control tick (default 500 Hz): sense (joint state, Pinocchio terms,
wrench observer), control (impedance law, stiffness, gripper), then physics substeps. The
physics step is coarse (2 ms) in free motion and fine (0.5 ms) while the cable is near a clip,
where the cable-clip contacts need it: :class:`core.sim.contact.ContactPhase` switches the step
and the clips' contact time constant together. The rates were 1 kHz, 1 ms and 0.25 ms before;
docs/performance.md gives what the coarser ones cost in fidelity (the clip trials, the wrench
estimate, the sag) and buy in speed.

A tick that produces NaN, a MuJoCo reset warning (bad qpos, qvel or qacc) or runaway speeds raises
:class:`core.errors.SimulationDiverged` carrying the time and the last good :class:`CellState`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import mujoco
import numpy as np

from core import validate
from core.control.adaptive_stiffness import AdaptiveStiffness
from core.control.gripper import GripperController
from core.control.impedance import CartesianImpedance, ImpedanceTarget
from core.control.robot_model import ARM_DOF, RobotModel
from core.control.wrench_estimator import WrenchEstimator
from core.errors import ParameterError, SimulationDiverged
from core.sim.cell_config import CellConfig
from core.sim.cell_state import ArmCommand, ArmState, CellState
from core.sim.clip_seats import ClipSeats
from core.sim.contact import ContactPhase
from core.sim.divergence import STATE_NAN, STATE_TOO_FAST, state_check
from core.sim.hand_wrench import HandWrenches, cross
from core.sim.reach import ReachParams, solve_top_down
from core.sim.scene import ARM_NAMES, ArmHandle, Scene

_DOWN_TCP = np.diag([1.0, -1.0, -1.0])  # tool z along -z of the board
_RESET_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)


_NO_ACCEL = np.zeros(6)
_NO_ACCEL.setflags(write=False)


@dataclass
class Timings:
    """Wall time spent per phase since the cell was made, in [s]."""

    physics_s: float = 0.0
    control_s: float = 0.0
    sensing_s: float = 0.0
    simulated_s: float = 0.0
    fine_simulated_s: float = 0.0


class _Arm:
    """Controller state of one arm (private to the cell)."""

    def __init__(self, handle: ArmHandle, config: CellConfig, q_home: np.ndarray) -> None:
        self.handle = handle
        self.model = RobotModel(T_board_base=handle.T_board_base)
        self.impedance = CartesianImpedance(config.gains, q_home)
        self.adaptive = AdaptiveStiffness(config.adaptive)
        self.estimator = WrenchEstimator(config.estimator, config.control_dt_s)
        self.gripper = GripperController()
        self.command = ArmCommand()
        self.target = _DOWN_TCP
        self.stiffness = np.array(config.stiffness, dtype=float)
        self.tau = np.zeros(ARM_DOF)
        self.wrench_true = np.zeros(6)
        self.dyn = None
        # Addresses as slices where they are contiguous (as MuJoCo lays out one arm's joints):
        # a slice reads a view, an index array a copy, and both are read every tick.
        self.qpos = _slice(handle.qpos_adr)
        self.dof = _slice(handle.dof_adr)
        self.qpos_arm = _slice(handle.qpos_adr[:ARM_DOF])
        self.dof_arm = _slice(handle.dof_adr[:ARM_DOF])
        self.qpos_fingers = _slice(handle.qpos_adr[ARM_DOF:])
        self.dof_fingers = _slice(handle.dof_adr[ARM_DOF:])


class Cell:
    """Two impedance-controlled Pandas, the cable and the clips of a :class:`Scene`.

    Args:
        scene: The compiled scene (see :func:`core.sim.scene.build_scene`).
        config: Rates, gains and sensing options.
    """

    def __init__(self, scene: Scene, config: CellConfig | None = None) -> None:
        self.scene = scene
        self.config = config or CellConfig()
        self.model = scene.model
        self.data = mujoco.MjData(self.model)
        self.timings = Timings()
        self._phase = None
        if scene.cable is not None and scene.clips:
            self._phase = ContactPhase(
                scene.cable, scene.clips, fine_step_s=self.config.fine_dt_s,
                coarse_step_s=self.config.physics_dt_s, enter_m=self.config.clip_zone_m,
                exit_m=self.config.clip_zone_m + 0.01,
            )
        self.model.opt.timestep = self.config.physics_dt_s
        self._bad_qacc = 0
        self._seats = ClipSeats(scene.clips)
        # The cable's vertices in flexvert_xpos, looked up once (a name lookup per tick costs).
        self._vertex_rows = slice(0, 0)
        if scene.cable is not None:
            fid = scene.cable.flex_id(self.model)
            start = int(self.model.flex_vertadr[fid])
            self._vertex_rows = slice(start, start + int(self.model.flex_vertnum[fid]))
        self._reset_warnings = np.array([int(w) for w in _RESET_WARNINGS])
        #: Divergence bound per dof, in [rad/s] or [m/s].
        self._speed_bound = np.full(self.model.nv, self.config.max_speed)
        if scene.cable is not None and self.config.twist_max_speed is not None:
            self._speed_bound[scene.cable.twist_dofs(self.model)] = self.config.twist_max_speed
        self._hand_wrenches = HandWrenches(self.model, [scene.arms[n] for n in ARM_NAMES])
        homes = self.config.home_tcp or _home_positions(scene)
        self._arms: dict[str, _Arm] = {}
        for name in ARM_NAMES:
            handle = scene.arms[name]
            model = RobotModel(T_board_base=handle.T_board_base)
            sol = solve_top_down(model, np.asarray(homes[name], dtype=float), ReachParams())
            if not sol.ok:
                raise ParameterError(f"home TCP {homes[name]} of the {name} is out of reach")
            arm = _Arm(handle, self.config, sol.q)
            self.data.qpos[handle.qpos_adr[:ARM_DOF]] = sol.q
            self.data.qpos[handle.qpos_adr[ARM_DOF:]] = arm.gripper.command.width_m / 2
            arm.target = model.tcp_pose(np.r_[sol.q, 0.0, 0.0])
            self._arms[name] = arm
        mujoco.mj_forward(self.model, self.data)
        if scene.cable is not None:
            scene.cable.place(self.model, self.data)
        self._sense()
        self._state = self._snapshot()

    @property
    def time_s(self) -> float:
        """Simulated time, in [s]."""
        return float(self.data.time)

    def set_command(self, arm: str, command: ArmCommand) -> None:
        """Give ``arm`` a new command; its target pose is replaced only if the command has one."""
        a = self._arm(arm)
        a.command = command
        if command.T_board_tcp is not None:
            a.target = np.array(command.T_board_tcp)
        if command.gripper is not None:
            a.gripper.set_command(command.gripper)

    def state(self) -> CellState:
        """The snapshot after the last tick."""
        return self._state

    def step(self) -> CellState:
        """One control tick: controller, physics substeps, sensing; returns the new snapshot."""
        dt = self.config.control_dt_s
        t0 = time.perf_counter()
        for arm in self._arms.values():
            self._control(arm, dt)
        t1 = time.perf_counter()
        fine = self._phase is not None and self._phase.update(self.model, self.data)
        # The physics substeps of one tick in one call (the torques are held over the tick).
        mujoco.mj_step(self.model, self.data, nstep=round(dt / self.model.opt.timestep))
        t2 = time.perf_counter()
        self._check_divergence()
        self._sense()
        self._state = self._snapshot()
        t3 = time.perf_counter()
        tm = self.timings
        tm.control_s += t1 - t0
        tm.physics_s += t2 - t1
        tm.sensing_s += t3 - t2
        tm.simulated_s += dt
        tm.fine_simulated_s += dt if fine else 0.0
        return self._state

    def run(self, duration_s: float) -> CellState:
        """Step for ``duration_s`` [s] of simulated time; returns the last snapshot."""
        ticks = round(validate.non_negative("duration_s", duration_s) / self.config.control_dt_s)
        for _ in range(ticks):
            self.step()
        return self._state

    def apply_wrench(self, arm: str, wrench: np.ndarray) -> None:
        """Apply an external wrench (6,) [N, N m] to ``arm``'s hand at its flange origin.

        A test and disturbance input (MuJoCo's xfrc_applied, kept until changed).
        """
        handle = self._arm(arm).handle
        w = np.asarray(wrench, dtype=float)
        body = handle.hand_bodies[0]
        # xfrc_applied acts at the body's centre of mass; move the torque there.
        lever = self.data.xipos[body] - self.data.xpos[handle.flange_body]
        self.data.xfrc_applied[body, :3] = w[:3]
        self.data.xfrc_applied[body, 3:] = w[3:] - cross(lever, w[:3])

    def _arm(self, name: str) -> _Arm:
        try:
            return self._arms[name]
        except KeyError:
            raise ParameterError(f"unknown arm {name!r}; valid: {ARM_NAMES}") from None

    def _control(self, arm: _Arm, dt: float) -> None:
        cmd = arm.command
        h = arm.handle
        d = self.data
        q = d.qpos[arm.qpos_arm]
        dq = d.qvel[arm.dof_arm]
        twist = cmd.twist
        if np.count_nonzero(twist):  # any(), without a ufunc reduction
            arm.target = _integrate(arm.target, twist, dt)
        target = ImpedanceTarget(arm.target, twist, _NO_ACCEL, cmd.wrench)
        if cmd.adaptive:
            out = arm.impedance.torque(arm.dyn, q, dq, target, arm.adaptive.stiffness)
            arm.stiffness = arm.adaptive.update(out.error, out.error_rate, dt)
        else:
            arm.stiffness = self.config.stiffness if cmd.stiffness is None else cmd.stiffness
            out = arm.impedance.torque(arm.dyn, q, dq, target, arm.stiffness)
        d.ctrl[h.arm_actuators] = out.tau
        fingers = d.qpos[arm.qpos_fingers]
        rates = d.qvel[arm.dof_fingers]
        force = arm.gripper.update(float(fingers[0] + fingers[1]), float(rates[0] + rates[1]), dt)
        # One motor drives the mimic-coupled pair: it carries both fingers' force.
        d.ctrl[h.finger_actuator] = 2.0 * force

    def _sense(self) -> None:
        d = self.data
        contact = self._hand_wrenches.compute(self.model, d)  # in ARM_NAMES order
        for arm, wrench in zip(self._arms.values(), contact, strict=True):
            h = arm.handle
            dq_full = d.qvel[arm.dof]
            arm.dyn = arm.model.compute(d.qpos[arm.qpos], dq_full)
            arm.tau = d.actuator_force[h.arm_actuators]
            arm.estimator.update(arm.dyn, dq_full, arm.tau)
            arm.wrench_true = wrench + self.hold_wrench(h)

    def hold_wrench(self, h: ArmHandle) -> np.ndarray:
        """A wrench (6,) on ``h``'s hand that no contact carries, at the flange, board axes.

        Zero here. A cell whose hands hold the cable through constraints rather than finger
        contacts (:class:`core.tasks.routing_cell.RoutingCell`) reports their force, so the
        true wrench stays honest.
        """
        del h
        return np.zeros(6)

    @property
    def contact_phase(self) -> ContactPhase | None:
        """The policy that switches the physics to the fine step (None: the coarse step)."""
        return self._phase

    def set_contact_phase(self, phase: ContactPhase | None) -> None:
        """Which clips switch the physics to the fine step (None: the coarse step always)."""
        self._phase = phase

    @property
    def speed_bound(self) -> np.ndarray:
        """The divergence bound of each dof (nv,), in [rad/s] or [m/s] (a copy)."""
        return self._speed_bound.copy()

    def _check_divergence(self) -> None:
        d = self.data
        # MuJoCo resets the state by itself on a bad qpos/qvel/qacc: its warning counters tell.
        bad = sum(d.warning.number[self._reset_warnings].tolist())
        reason = None
        status = state_check(d.qpos, d.qvel, self._speed_bound)
        if status == STATE_NAN:
            reason = "NaN in the state"
        elif bad > self._bad_qacc:
            reason = "MuJoCo found NaN or a bad acceleration and reset the state"
        elif status == STATE_TOO_FAST:
            dof = int(np.argmax(np.abs(d.qvel) / self._speed_bound))
            reason = (
                f"speed {abs(d.qvel[dof]):.3g} of dof {dof} exceeds {self._speed_bound[dof]:g}"
            )
        self._bad_qacc = bad
        if reason is not None:
            last = self._state
            raise SimulationDiverged(
                f"simulation diverged at t = {d.time:.4f} s: {reason}; last good state at "
                f"t = {last.time_s:.4f} s",
                time_s=float(d.time),
                last_state=last,
            )

    def _snapshot(self) -> CellState:
        d = self.data
        arms = {}
        for name, arm in self._arms.items():
            dyn = arm.dyn
            # Fresh arrays of this tick only (ArmState._own freezes them in place).
            arms[name] = ArmState._own(
                name, arm.gripper.state,
                q=d.qpos[arm.qpos_arm].copy(),
                dq=d.qvel[arm.dof_arm].copy(),
                tau=arm.tau,
                T_board_flange=dyn.T_board_flange,
                T_board_tcp=dyn.T_board_tcp,
                T_board_target=arm.target,
                wrench_estimate=arm.estimator.wrench,
                wrench_true=arm.wrench_true,
                stiffness=np.array(arm.stiffness, dtype=float),
            )
        return CellState(
            time_s=float(d.time), leader=arms["leader"], follower=arms["follower"],
            cable_vertices=d.flexvert_xpos[self._vertex_rows],  # a view: CellState copies it
            clip_rule=self._seats.statuses,
        )


def _home_positions(scene: Scene) -> dict[str, tuple[float, float, float]]:
    """Home TCPs: 0.2 m above the board, a quarter of its width in from each arm's edge."""
    b = scene.board
    return {
        "leader": (b.length / 2, b.width * 0.3, 0.2),
        "follower": (b.length / 2, b.width * 0.7, 0.2),
    }


def _slice(addresses: np.ndarray) -> slice | np.ndarray:
    """``addresses`` as a slice when they run contiguously, else the index array itself."""
    a = np.asarray(addresses, dtype=int)
    if a.size and np.all(np.diff(a) == 1):
        return slice(int(a[0]), int(a[-1]) + 1)
    return a


def _integrate(T: np.ndarray, twist: np.ndarray, dt: float) -> np.ndarray:
    """Move pose ``T`` by board-frame twist (v, w) over ``dt`` [s]."""
    out = T.copy()
    out[:3, 3] += twist[:3] * dt
    w = twist[3:] * dt
    angle = float(np.linalg.norm(w))
    if angle > 0.0:
        R = np.empty(9)
        quat = np.empty(4)
        mujoco.mju_axisAngle2Quat(quat, w / angle, angle)
        mujoco.mju_quat2Mat(R, quat)
        out[:3, :3] = R.reshape(3, 3) @ T[:3, :3]
    return out
