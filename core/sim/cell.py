"""The headless work cell: two impedance-controlled Pandas, cable and clips, one tick per step.

:meth:`Cell.step` is one control tick (default 500 Hz): sense (joint state, Pinocchio terms,
wrench observer), control (impedance law, stiffness, gripper), then physics substeps. Each arm's
control and sensing are one compiled call each on flat buffers (:mod:`core.sim.cell_arm`). The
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
from core.control.jit import check_arguments, entry_point
from core.control.robot_model import ARM_DOF, RobotModel
from core.errors import ParameterError, SimulationDiverged
from core.sim.cell_arm import CellArm
from core.sim.cell_config import CellConfig
from core.sim.cell_state import ArmCommand, CellState
from core.sim.clip_seats import ClipSeats
from core.sim.contact import ContactPhase
from core.sim.divergence import STATE_NAN, STATE_TOO_FAST, state_check
from core.sim.hand_wrench import HandWrenches, cross
from core.sim.held_views import HeldViews
from core.sim.reach import ReachParams, solve_top_down
from core.sim.scene import ARM_NAMES, ArmHandle, Scene

# The divergence test's arguments are views and arrays the cell holds (checked once).
_STATE_CHECK = entry_point(state_check)
_RESET_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)



@dataclass
class Timings:
    """Wall time spent per phase since the cell was made, in [s]."""

    physics_s: float = 0.0
    control_s: float = 0.0
    sensing_s: float = 0.0
    simulated_s: float = 0.0
    fine_simulated_s: float = 0.0


class Cell(HeldViews):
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
        # A subclass that reports hold forces (RoutingCell) adds them every tick; the base
        # cell's are zero, and adding zeros to every true wrench costs an array per arm.
        self._holds = type(self).hold_wrench is not Cell.hold_wrench
        self._bind_views()
        check_arguments(state_check, self._qpos, self._qvel, self._speed_bound)
        homes = self.config.home_tcp or _home_positions(scene)
        self._arms: dict[str, CellArm] = {}
        for name in ARM_NAMES:
            handle = scene.arms[name]
            model = RobotModel(T_board_base=handle.T_board_base)
            sol = solve_top_down(model, np.asarray(homes[name], dtype=float), ReachParams())
            if not sol.ok:
                raise ParameterError(f"home TCP {homes[name]} of the {name} is out of reach")
            arm = CellArm(handle, self.config, sol.q, self.data)
            self.data.qpos[handle.qpos_adr[:ARM_DOF]] = sol.q
            self.data.qpos[handle.qpos_adr[ARM_DOF:]] = arm.gripper.command.width_m / 2
            arm.target = model.tcp_pose(np.r_[sol.q, 0.0, 0.0])
            self._arms[name] = arm
        mujoco.mj_forward(self.model, self.data)
        if scene.cable is not None:
            scene.cable.place(self.model, self.data)
        for arm in self._arms.values():
            arm.start()
        self._sense()
        self._state = self._snapshot()

    def _bind_views(self) -> None:
        """Take the views of MjData and MjModel that a tick reads (made again for a copy).

        Each attribute read of MuJoCo's bindings makes a new Python object; these live as
        long as the data and model.
        """
        d = self.data
        self._qpos, self._qvel = d.qpos, d.qvel
        self._opt = self.model.opt  # live: the contact phase changes its timestep
        self._warning_counts = d.warning.number
        self._vertices = d.flexvert_xpos[self._vertex_rows]  # copied into each snapshot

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
            arm.control(dt)
        t1 = time.perf_counter()
        fine = self._phase is not None and self._phase.update(self.model, self.data)
        # The physics substeps of one tick in one call (the torques are held over the tick).
        mujoco.mj_step(self.model, self.data, nstep=round(dt / self._opt.timestep))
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

    def _arm(self, name: str) -> CellArm:
        try:
            return self._arms[name]
        except KeyError:
            raise ParameterError(f"unknown arm {name!r}; valid: {ARM_NAMES}") from None

    def _sense(self) -> None:
        """Every arm's model terms and wrench observer, then the tick's true wrenches."""
        d = self.data
        for arm in self._arms.values():
            arm.sense()
        contact = self._hand_wrenches.compute(self.model, d)  # in ARM_NAMES order, or None
        for k, arm in enumerate(self._arms.values()):
            wrench = None if contact is None else contact[k]
            if self._holds:
                hold = self.hold_wrench(arm.handle)
                wrench = hold if wrench is None else wrench + hold
            arm.wrench_true = wrench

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
        bad = sum(self._warning_counts[self._reset_warnings].tolist())
        reason = None
        status = _STATE_CHECK(self._qpos, self._qvel, self._speed_bound)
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
        arms = self._arms
        leader, follower = arms["leader"], arms["follower"]
        return CellState._own(
            float(self.data.time), leader.freeze(), follower.freeze(),
            self._vertices.copy(), self._seats.statuses,
        )


def _home_positions(scene: Scene) -> dict[str, tuple[float, float, float]]:
    """Home TCPs: 0.2 m above the board, a quarter of its width in from each arm's edge."""
    b = scene.board
    return {
        "leader": (b.length / 2, b.width * 0.3, 0.2),
        "follower": (b.length / 2, b.width * 0.7, 0.2),
    }

