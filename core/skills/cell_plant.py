"""The skill's :class:`~core.skills.runner.Plant` on the simulated work cell.

The cell's world frame is the board frame, so the skill's "world" vectors are board-frame vectors
here. Per tick the adapter reads the leader's TCP position (the grasp point x_h) and the
translational part of its estimated external wrench, and turns each arm's skill command
(:class:`core.skills.interface.ArmCommand`: velocity, feed-forward force, hold) into the cell's
impedance command (:class:`core.sim.cell_state.ArmCommand`: target pose, twist, wrench,
stiffness), then advances the cell by one control period.

Stiffness shaping: pre-contact stretching commands zero velocity, so the tension it reads is f_s
minus what the impedance spring takes when the arm moves to take up slack (K times the slack).
With a stiff spring along the cable x' the cable would never read taut, so the spring along x'
is softened to ``tangent_stiffness_N_m``. The cell's stiffness is diagonal in board axes, which
cannot express a soft axis along an arbitrary x'; instead each tick the commanded target is moved
along x' toward the TCP so that the restoring force along x' is ``tangent_stiffness_N_m`` times
the error from the adapter's own (nominal) target, while the damping, which the cell derives
from the full stiffness, stays as it is.

Position control: the paper's baseline is a position-controlled robot. With
:attr:`CellPlant.position_control` on, every command (holds too) tracks its target with the
stiff ``position_stiffness`` on all axes and without the x' softening; switching it on anchors
both nominal targets at the TCPs, so the arms take over the current pose and, with the stretching
force still fed forward, the cable's current tension without a jump.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core import validate
from core.errors import ParameterError
from core.sim.cell import Cell
from core.sim.cell_state import ArmCommand as CellArmCommand
from core.sim.cell_state import ArmState, CellState
from core.sim.scene import ARM_NAMES
from core.skills.interface import ArmCommand as SkillArmCommand
from core.skills.interface import ArmCommands, Measurement
from core.skills.roles import ArmRoles
from core.skills.task import ClipTask

_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)

#: Stiffness of a position-controlled arm ([N/m] x3, [N m/rad] x3): ten times the compliant
#: arm's, so 10 N of contact force deflects it by 1 mm (a position loop, not an impedance).
POSITION_STIFFNESS: tuple[float, ...] = (10_000.0, 10_000.0, 10_000.0, 300.0, 300.0, 300.0)


@dataclass(frozen=True)
class CellPlantConfig:
    """How the adapter shapes the arms' impedance and what noise its force reading carries.

    Attributes:
        stiffness: Cartesian stiffness of both arms ([N/m] x3, [N m/rad] x3), board axes.  # (6,)
        position_stiffness: Stiffness under position control, same units; a position-controlled
            arm tracks its target this stiffly on every axis.  # (6,)
        tangent_stiffness_N_m: Effective stiffness along the cable tangent x', in [N/m]; must
            not exceed the translational stiffness.
        force_noise_N: Standard deviation of white noise added to the leader's force reading,
            in [N] per axis (0: the estimate as it is).
        seed: Seed of that noise.
        adaptive: The compliant arms use the adaptive stiffness K_c(t) of the paper's
            impedance law (eq. 9), starting where the cell's law stands, instead of
            ``stiffness``; the x' softening then uses the stiffness applied last tick.
    """

    stiffness: tuple[float, ...] = (1000.0, 1000.0, 1000.0, 60.0, 60.0, 60.0)
    position_stiffness: tuple[float, ...] = POSITION_STIFFNESS
    tangent_stiffness_N_m: float = 150.0
    force_noise_N: float = 0.0
    seed: int = 0
    adaptive: bool = False

    def __post_init__(self) -> None:
        for name in ("stiffness", "position_stiffness"):
            value = getattr(self, name)
            k = np.asarray(value, dtype=float)
            if k.shape != (6,) or not np.all(np.isfinite(k)) or np.any(k <= 0.0):
                raise ParameterError(f"{name} must be 6 positive values, got {value}")
            object.__setattr__(self, name, tuple(float(v) for v in k))
        k = np.asarray(self.stiffness)
        validate.non_negative("tangent_stiffness_N_m", self.tangent_stiffness_N_m)
        if self.tangent_stiffness_N_m > k[:3].min():
            raise ParameterError(
                f"tangent_stiffness_N_m ({self.tangent_stiffness_N_m:g} N/m) must not exceed the "
                f"translational stiffness ({k[:3].min():g} N/m): it can only soften the x' axis"
            )
        validate.non_negative("force_noise_N", self.force_noise_N)


def skill_to_cell_command(
    command: SkillArmCommand,
    arm: ArmState,
    T_board_nominal: np.ndarray,
    tangent_board: np.ndarray,
    config: CellPlantConfig,
    *,
    position_control: bool = False,
) -> CellArmCommand:
    """One arm's skill command as the cell's impedance command, x' softened.

    Args:
        command: The skill's command (board frame; the skill calls it world).
        arm: The arm's state at this tick.
        T_board_nominal: The adapter's target pose x* for this tick, before softening.  # (4, 4)
        tangent_board: Unit cable tangent x' in board axes.  # (3,)
        config: Stiffness and softening.
        position_control: Track the nominal target with ``config.position_stiffness``, not
            softened.

    Returns:
        The cell command: a hold (the nominal target, no twist, no wrench, full stiffness) or the
        nominal target (pulled along x' toward the TCP unless under position control), twist
        (velocity, 0), wrench (force, 0).
    """
    adaptive = config.adaptive and not position_control
    stiffness = np.asarray(config.position_stiffness if position_control else config.stiffness)
    if adaptive:
        stiffness = np.asarray(arm.stiffness)
    if command.hold:
        return CellArmCommand(T_board_tcp=T_board_nominal, stiffness=stiffness,
                              adaptive=adaptive)
    T = np.array(T_board_nominal, dtype=float)
    if not position_control:
        # With the target at x* + (1 - k_t / k) ((x - x*) . x') x', the spring k pulls along x'
        # with k_t ((x - x*) . x'): the stiffness along x' is k_t, the other axes keep k.
        k = max(float(stiffness[:3].min()), config.tangent_stiffness_N_m)
        along = float((arm.tcp_position - T[:3, 3]) @ tangent_board)
        T[:3, 3] += (1.0 - config.tangent_stiffness_N_m / k) * along * tangent_board
    return CellArmCommand(
        T_board_tcp=T,
        twist=np.concatenate([command.velocity_world, _ZERO3]),
        wrench=np.concatenate([command.force_world_N, _ZERO3]),
        stiffness=stiffness,
        adaptive=adaptive,
    )


class CellPlant:
    """The skill runner's plant: one :class:`Cell` tick per :meth:`apply`.

    The adapter keeps each arm's nominal impedance target x*: entering a hold freezes it at the
    arm's current TCP (held there, full stiffness, until the hold ends), any other command
    integrates its velocity into it, once per control period (keep the period constant, as the
    runner's travel bookkeeping assumes).

    Args:
        cell: The work cell, both arms holding the cable.
        task: The clip task; its tangent x' is the axis softened.
        config: Stiffness shaping and force noise.
        roles: The arm in each of the skill's roles (default: as the arms are named).
    """

    def __init__(self, cell: Cell, task: ClipTask, config: CellPlantConfig | None = None,
                 roles: ArmRoles | None = None) -> None:
        self.cell = cell
        self.task = task
        self.config = config or CellPlantConfig()
        self.roles = roles or ArmRoles()
        self._rng = np.random.default_rng(self.config.seed)
        state = cell.state()
        self._nominal = {name: np.array(state.arm(name).T_board_tcp) for name in ARM_NAMES}
        self._holding = dict.fromkeys(ARM_NAMES, False)
        self._position_control = False
        self._noise_N = self._draw_noise()

    @property
    def position_control(self) -> bool:
        """Whether the arms are position-controlled (see the module docstring)."""
        return self._position_control

    @position_control.setter
    def position_control(self, on: bool) -> None:
        if on and not self._position_control:
            state = self.cell.state()
            for name in ARM_NAMES:
                self._nominal[name] = np.array(state.arm(name).T_board_tcp)
        self._position_control = bool(on)

    @property
    def state(self) -> CellState:
        """The cell's snapshot after the last tick."""
        return self.cell.state()

    def nominal_target(self, arm: str) -> np.ndarray:
        """The adapter's current target pose x* of ``arm`` before softening.  # (4, 4)."""
        if arm not in self._nominal:
            raise ParameterError(f"unknown arm {arm!r}; valid: {ARM_NAMES}")
        return self._nominal[arm].copy()

    def offset(self, delta_world: np.ndarray) -> None:
        """Move both arms' nominal targets by ``delta_world`` (3,) [m], board axes.

        A caller's correction of where the held cable is (the router's entry levelling), on top
        of the skill's own motion, which goes on from the moved targets.
        """
        delta = np.asarray(delta_world, dtype=float).reshape(-1)
        if delta.shape != (3,) or not np.all(np.isfinite(delta)):
            raise ParameterError(f"delta_world must be 3 finite values, got {delta_world!r}")
        for name in ARM_NAMES:
            self._nominal[name][:3, 3] += delta

    def measure(self) -> Measurement:
        """The leader's TCP and estimated external force (plus noise), and the follower's.

        Leader and follower are the roles (:attr:`roles`), not the arms' names.

        ``shape_world`` is None: the plant has no camera, and the simulator's cable is the truth
        a run is scored by, not a measurement. A caller that perceives S_t fills it in
        (``dataclasses.replace(plant.measure(), shape_world=...)``, as the router does).
        """
        state = self.cell.state()
        leader, follower = state.arm(self.roles.leader), state.arm(self.roles.follower)
        return Measurement(
            t_s=state.time_s,
            x_leader_world=leader.tcp_position,
            f_leader_ext_N=leader.wrench_estimate[:3] + self._noise_N,
            x_follower_world=follower.tcp_position,
            f_follower_ext_N=follower.wrench_estimate[:3],
        )

    def apply(self, commands: ArmCommands) -> None:
        """Command both arms for one control period and step the cell."""
        state = self.cell.state()
        dt = self.cell.config.control_dt_s
        tangent = self.task.tangent_world
        for name, command in ((self.roles.leader, commands.leader),
                              (self.roles.follower, commands.follower)):
            arm = state.arm(name)
            if command.hold and not self._holding[name]:
                self._nominal[name] = np.array(arm.T_board_tcp)
            self._holding[name] = command.hold
            cell_command = skill_to_cell_command(
                command, arm, self._nominal[name], tangent, self.config,
                position_control=self._position_control,
            )
            self.cell.set_command(name, cell_command)
            # The cell integrates the twist into the target once this tick; the nominal follows.
            self._nominal[name][:3, 3] += command.velocity_world * dt
        self.cell.step()
        self._noise_N = self._draw_noise()

    def _draw_noise(self) -> np.ndarray:
        if not self.config.force_noise_N:
            return np.zeros(3)
        return self._rng.normal(scale=self.config.force_noise_N, size=3)
