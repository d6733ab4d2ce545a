"""The Franka Hand: move to a width, or grasp with a force limit, closing gradually.

Like libfranka's ``move(width, speed)`` and ``grasp(width, speed, force)``: the set-point width
ramps at ``speed`` toward the goal, and a PD law on the finger opening, clipped to the force
limit, drives the (mimic-coupled) fingers. A grasp aims a little past the goal width, by the
opening at which the PD force reaches the limit, so fingers blocked by an object press with the
requested force instead of a PD-dependent one.
"""

from __future__ import annotations

from dataclasses import dataclass

from core import validate

MAX_WIDTH_M = 0.08
MAX_SPEED_M_S = 0.2
MAX_FORCE_N = 70.0  # Franka Hand continuous grasp force
MOVE_FORCE_N = 20.0  # force limit of a plain move
_STALL_SPEED_M_S = 1e-3
_MIN_OBJECT_M = 5e-4


@dataclass(frozen=True)
class GripperCommand:
    """A gripper goal.

    Attributes:
        width_m: Goal opening between the fingers, in [m], within [0, 0.08].
        speed_m_s: Speed of the set-point ramp, in [m/s].
        force_N: Grasp force each finger may press with, in [N]; ``None`` for a plain move.
    """

    width_m: float
    speed_m_s: float = 0.1
    force_N: float | None = None

    def __post_init__(self) -> None:
        validate.in_range("gripper width_m", self.width_m, 0.0, MAX_WIDTH_M)
        validate.in_range("gripper speed_m_s", self.speed_m_s, 1e-4, MAX_SPEED_M_S)
        if self.force_N is not None:
            validate.in_range("gripper force_N", self.force_N, 0.0, MAX_FORCE_N)

    @classmethod
    def open(cls, speed_m_s: float = 0.1) -> GripperCommand:
        """Open fully."""
        return cls(MAX_WIDTH_M, speed_m_s)

    @classmethod
    def grasp(
        cls, force_N: float = 20.0, width_m: float = 0.0, speed_m_s: float = 0.1
    ) -> GripperCommand:
        """Close toward ``width_m`` and hold whatever is between the fingers with ``force_N``."""
        return cls(width_m, speed_m_s, force_N)


@dataclass(frozen=True)
class GripperState:
    """The gripper after a tick.

    Attributes:
        width_m: Measured opening, in [m].
        setpoint_m: Current ramped set-point, in [m].
        force_N: Force each finger presses with (positive closing), in [N].
        grasped: A grasp is holding an object: fingers stalled, open wider than
            0.5 mm, pressing at the force limit.
    """

    width_m: float
    setpoint_m: float
    force_N: float
    grasped: bool

    @classmethod
    def _of(cls, width_m: float, setpoint_m: float, force_N: float, grasped: bool) -> GripperState:
        """An instance without the frozen dataclass's per-field setattr (one per arm and tick)."""
        out = object.__new__(cls)
        out.__dict__.update(width_m=width_m, setpoint_m=setpoint_m, force_N=force_N,
                            grasped=grasped)
        return out


class GripperController:
    """Force-limited PD control of the finger opening.

    Args:
        stiffness_N_m: PD stiffness on the opening, in [N/m].
        damping_N_s_m: PD damping on the opening rate, in [N s/m].
        initial_width_m: Opening at start, in [m].
    """

    def __init__(
        self,
        stiffness_N_m: float = 3000.0,
        damping_N_s_m: float = 4.0,
        initial_width_m: float = MAX_WIDTH_M,
    ) -> None:
        self.kp = validate.positive("gripper stiffness_N_m", stiffness_N_m)
        self.kd = validate.non_negative("gripper damping_N_s_m", damping_N_s_m)
        self.command = GripperCommand(validate.in_range("initial_width_m", initial_width_m,
                                                        0.0, MAX_WIDTH_M))
        self._setpoint = self.command.width_m
        self.state = GripperState(self._setpoint, self._setpoint, 0.0, False)

    def set_command(self, command: GripperCommand) -> None:
        """Start a move or grasp; the set-point ramps from where it is."""
        self.command = command

    def update(self, width_m: float, width_rate_m_s: float, dt_s: float) -> float:
        """One tick: advance the ramp, return the per-finger closing force in [N].

        Args:
            width_m: Measured opening, in [m].
            width_rate_m_s: Its rate, in [m/s].
            dt_s: Control period, in [s].

        Returns:
            Force each finger applies, positive opening (the finger joints' direction).
        """
        cmd = self.command
        limit = MOVE_FORCE_N if cmd.force_N is None else cmd.force_N
        goal = cmd.width_m if cmd.force_N is None else cmd.width_m - limit / self.kp
        step = cmd.speed_m_s * dt_s
        self._setpoint += min(step, max(-step, goal - self._setpoint))
        # By virtual work, the generalized force on the opening is each finger's force.
        force = self.kp * (self._setpoint - width_m) - self.kd * width_rate_m_s
        force = min(limit, max(-limit, float(force)))
        grasped = (
            cmd.force_N is not None
            and abs(width_rate_m_s) < _STALL_SPEED_M_S
            and width_m > _MIN_OBJECT_M
            and -force >= 0.95 * limit > 0.0
        )
        self.state = GripperState._of(width_m, max(self._setpoint, 0.0), -force, grasped)
        return force
