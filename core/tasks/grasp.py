"""How an arm takes hold of the cable and lets it go: the grasp model behind the task planner.

:class:`GraspModel` is the switchable interface; :class:`FingerGrasp` is real finger contact:
the Franka Hand closes with a force limit, and the hold is the fingers' friction on the flex
cable (elliptic cone, impratio 10, the finger contacts and their mimic coupling made near-hard
as in :func:`core.experiments.clip_setup.harden_grippers`). A grasp counts as made when the
gripper reports it (fingers stalled at the force limit, open wider than 0.5 mm): what a robot
can sense, no simulator ground truth. Closing on nothing ends with the fingers shut, a miss.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

from core import validate
from core.control.gripper import GripperCommand
from core.experiments.clip_setup import harden_grippers
from core.sim.cell import Cell
from core.sim.cell_state import ArmCommand, CellState
from core.sim.scene import Scene

#: Finger opening below which a closing gripper holds nothing, in [m].
EMPTY_WIDTH_M = 5e-4


@dataclass(frozen=True)
class GraspParams:
    """Finger commands of a grasp.

    Attributes:
        force_N: Force each finger presses with, in [N].
        close_speed_m_s: Closing speed of the fingers, in [m/s].
        open_speed_m_s: Opening speed on release, in [m/s].
        open_width_m: Opening a release goes to, in [m].
        timeout_s: Time a grasp may take before it counts as missed, in [s].
    """

    force_N: float = 20.0
    close_speed_m_s: float = 0.1
    open_speed_m_s: float = 0.1
    open_width_m: float = 0.06
    timeout_s: float = 1.2

    def __post_init__(self) -> None:
        validate.positive("force_N", self.force_N)
        validate.positive("close_speed_m_s", self.close_speed_m_s)
        validate.positive("open_speed_m_s", self.open_speed_m_s)
        validate.in_range("open_width_m", self.open_width_m, 0.01, 0.08)
        validate.positive("timeout_s", self.timeout_s)


class GraspModel(ABC):
    """Closes and opens one arm's hold on the cable; the cell is stepped by the caller."""

    def __init__(self, params: GraspParams | None = None) -> None:
        self.params = params or GraspParams()

    @abstractmethod
    def prepare(self, scene: Scene) -> None:
        """Adjust the compiled scene once, before the cell is made (contact parameters)."""

    @abstractmethod
    def close(self, cell: Cell, arm: str) -> None:
        """Start closing ``arm``'s gripper on the cable."""

    @abstractmethod
    def open(self, cell: Cell, arm: str) -> None:
        """Start releasing the cable."""

    @abstractmethod
    def outcome(self, state: CellState, arm: str) -> bool | None:
        """After :meth:`close`: True held, False missed, None still closing."""


class FingerGrasp(GraspModel):
    """Real finger contact (see the module docstring)."""

    def prepare(self, scene: Scene) -> None:
        """Make the finger contacts and the finger mimic coupling near-hard."""
        harden_grippers(scene)

    def close(self, cell: Cell, arm: str) -> None:
        """Close with the grasp force limit."""
        p = self.params
        command = GripperCommand.grasp(force_N=p.force_N, speed_m_s=p.close_speed_m_s)
        cell.set_command(arm, ArmCommand(T_board_tcp=cell.state().arm(arm).T_board_target,
                                         gripper=command))

    def open(self, cell: Cell, arm: str) -> None:
        """Open to the release width."""
        p = self.params
        command = GripperCommand(p.open_width_m, p.open_speed_m_s)
        cell.set_command(arm, ArmCommand(T_board_tcp=cell.state().arm(arm).T_board_target,
                                         gripper=command))

    def outcome(self, state: CellState, arm: str) -> bool | None:
        """The gripper's own report: grasped, or shut on nothing."""
        gripper = state.arm(arm).gripper
        if gripper.grasped:
            return True
        if gripper.width_m < EMPTY_WIDTH_M:
            return False
        return None
