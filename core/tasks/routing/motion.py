"""Arm motion on the routing cell: TCP paths run tick by tick, grippers, holds.

Every move sends the arms' impedance targets along a TCP path (:class:`PoseTrajectory`); with
``RouteParams.adaptive_stiffness`` the cell applies the adaptive stiffness K_c(t) of the paper's
impedance law (eq. 9) instead of a fixed one, so an arm that lags its target stiffens and one
that tracks relaxes toward the floor. Each tick is handed to a sampler (the recording).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from core.errors import PlanningError
from core.sim.cell import Cell
from core.sim.cell_state import ArmCommand, CellState
from core.sim.scene import ARM_NAMES, Scene
from core.tasks.grasp import GraspModel, fingertip_depth_m
from core.tasks.route_params import RouteParams
from core.tasks.trajectory import PoseTrajectory

#: Least height of the fingertips above the board, in [m].
ON_BOARD_CLEARANCE_M = 0.001
#: Longest wait for the fingers to open, in [s].
OPEN_TIMEOUT_S = 1.0
#: How long a guarded move's force must stay above its guard to stop it, in [s].
GUARD_S = 0.1
#: Hold after a guarded move stopped (targets at the TCPs), in [s].
GUARD_SETTLE_S = 0.3


class MoveBlocked(PlanningError):
    """A guarded move stopped: an arm met a force its path did not plan for."""


def sample_rows(rows: np.ndarray, index: float) -> np.ndarray:
    """``rows`` (K, n) linearly interpolated at the fractional row ``index``."""
    k = min(int(index), len(rows) - 2)
    f = index - k
    return (1.0 - f) * rows[k] + f * rows[k + 1]


class ArmMotion:
    """Runs the arms' moves and grippers on the cell and hands every tick to ``sample``.

    Args:
        cell: The routing cell.
        scene: Its scene.
        grasp: How the arms hold the cable.
        params: Run options (speeds, rates, adaptive stiffness).
        z_entry_m: Height of the clips' entry plane, in [m].
        z_free_m: Height of the travel plane M_free, in [m].
        sample: Called with the cell's state after every tick, and the current node.
    """

    def __init__(self, cell: Cell, scene: Scene, grasp: GraspModel, params: RouteParams, *,
                 z_entry_m: float, z_free_m: float,
                 sample: Callable[[CellState, str], None]) -> None:
        self.cell = cell
        self.scene = scene
        self.grasp = grasp
        self.params = params
        self.z_entry_m = z_entry_m
        self.z_free_m = z_free_m
        self._sample = sample
        #: The node shown for each tick (the task planner's skill or the skill's node).
        self.node = "setup"
        #: How far the fingers reach below the TCP, in [m].
        self.fingertip_m = max(fingertip_depth_m(scene, a) for a in ARM_NAMES)
        #: Height of the held cable above each arm's TCP, as perceived at the grasp, in [m].
        self.held_dz = dict.fromkeys(ARM_NAMES, 0.0)

    @property
    def dt_s(self) -> float:
        """The control period, in [s]."""
        return self.params.cell.control_dt_s

    def command(self, arm: str, T_board_tcp: np.ndarray,
                twist: np.ndarray | None = None) -> None:
        """Set ``arm``'s impedance target (and its velocity), with the run's stiffness law."""
        self.cell.set_command(arm, ArmCommand(
            T_board_tcp=T_board_tcp, twist=np.zeros(6) if twist is None else twist,
            adaptive=self.params.adaptive_stiffness))

    def step(self) -> CellState:
        """One control period."""
        state = self.cell.step()
        self._sample(state, self.node)
        return state

    def idle(self, duration_s: float) -> None:
        """Hold the present commands for ``duration_s``."""
        for _ in range(round(duration_s / self.dt_s)):
            self.step()

    def move(self, trajectories: dict[str, PoseTrajectory],
             postures: dict[str, np.ndarray] | None = None, *,
             guard_N: float | None = None) -> None:
        """Run the arms' TCP paths to their ends, then hold there.

        ``postures`` gives an arm's joint states (K, 7) [rad], one per pose of its path: its
        elbow is pulled along them in step with the path (a planned joint path).

        With ``guard_N`` (``carry_guard``) the move stops once an arm's estimated external
        force (the joint-torque observer's, no simulator truth) has stayed above it for
        ``GUARD_S``: the arms hold where they are and :class:`MoveBlocked` is raised. A Cartesian
        carry is checked for reach, not for collisions, and pressing on through the other
        arm or a caught cable tears the cable out of the clips already fixed.
        """
        postures = postures or {}
        start = self.cell.time_s
        duration = max(t.duration_s for t in trajectories.values())
        over_s = 0.0
        for _ in range(math.ceil(duration / self.dt_s) + 1):
            t = self.cell.time_s - start
            for arm, trajectory in trajectories.items():
                T, twist = trajectory.at(t)
                self.command(arm, T, twist)
                if arm in postures:
                    self.cell.set_posture(arm, sample_rows(postures[arm],
                                                           trajectory.index_at(t)))
            state = self.step()
            if guard_N is None:
                continue
            force_N = max(float(np.linalg.norm(state.arm(a).wrench_estimate[:3]))
                          for a in trajectories)
            over_s = over_s + self.dt_s if force_N > guard_N else 0.0
            if over_s >= GUARD_S:
                for arm in trajectories:
                    self.command(arm, state.arm(arm).T_board_tcp)
                self.idle(GUARD_SETTLE_S)
                raise MoveBlocked(f"the move was blocked: an arm's estimated external force "
                                  f"stayed above {guard_N:g} N for {GUARD_S:g} s "
                                  f"({force_N:.0f} N)")

    def move_together(self, paths: dict[str, np.ndarray]) -> None:
        """Move the arms along their pose paths (arm -> (K, 4, 4)) in the same time."""
        speed = self.params.speed
        duration = max(PoseTrajectory(m, speed).duration_s for m in paths.values())
        self.move({a: PoseTrajectory(m, speed, duration) for a, m in paths.items()})

    def lift(self, arm: str, dz: float, to_height: float | None = None) -> None:
        """Raise ``arm``'s TCP by ``dz`` or to ``to_height`` (never lower it), in [m]."""
        T = self.cell.state().arm(arm).T_board_tcp
        up = T.copy()
        up[2, 3] = to_height if to_height is not None else T[2, 3] + dz
        if up[2, 3] > T[2, 3] + 1e-4:
            self.move({arm: PoseTrajectory(np.array([T, up]), self.params.speed)})

    def open(self, arm: str) -> None:
        """Open ``arm``'s fingers and wait until they are open."""
        self.node = "release"
        self.grasp.open(self.cell, arm)
        width = self.grasp.params.open_width_m
        for _ in range(round(OPEN_TIMEOUT_S / self.dt_s)):
            if self.step().arm(arm).gripper.width_m > width - 0.005:
                break

    def close_gripper(self, arm: str, support: bool = False,
                      cable_z_m: float | None = None) -> bool:
        """Close ``arm``'s fingers on the cable; True if the gripper reports a grasp.

        With ``support`` the cable's weight is carried while the fingers close (an operator
        holding it for the very first grasp). ``cable_z_m`` is the height the router believed
        the cable at (perceived): its offset from the TCP is where in the fingers the cable is
        held (:meth:`entry_tcp_z`).
        """
        self.node = "grasp"
        model, data = self.cell.model, self.cell.data
        bodies = np.array([model.body(n).id for n in self.scene.cable.vertex_body_names])
        if support:
            data.xfrc_applied[bodies, 2] = -model.body_mass[bodies] * model.opt.gravity[2]
        self.grasp.close(self.cell, arm)
        outcome = None
        for _ in range(round(self.grasp.params.timeout_s / self.dt_s)):
            self.step()
            outcome = self.grasp.outcome(self.cell, arm)
            if outcome is not None:
                break
        if support:
            data.xfrc_applied[bodies, 2] = 0.0
        self.idle(self.params.grasp_settle_s)
        held = bool(outcome) and self.grasp.holding(self.cell, arm)
        if held:
            z_tcp = float(self.cell.state().arm(arm).tcp_position[2])
            self.held_dz[arm] = 0.0 if cable_z_m is None else cable_z_m - z_tcp
        return held

    def holding(self, arm: str) -> bool:
        """Whether ``arm``'s gripper reports that it holds the cable."""
        return self.grasp.holding(self.cell, arm)

    def on_board_z(self) -> float:
        """The lowest TCP height: the fingertips ``ON_BOARD_CLEARANCE_M`` above the board, [m]."""
        return self.fingertip_m + ON_BOARD_CLEARANCE_M

    def grasp_z(self, z_cable: float) -> float:
        """The TCP height to grasp a cable whose centre line is at ``z_cable``, in [m].

        The TCP goes to the cable's perceived height, never so low that the fingertips, which
        reach below it, touch the board (a cable lying on the board is then still between the
        fingers).
        """
        return float(np.clip(z_cable, self.on_board_z(), self.z_free_m))

    def entry_tcp_z(self, arm: str) -> float:
        """The TCP height that puts the cable ``arm`` holds at the clips' entry height, [m].

        A cable taken from the board lies below the TCP, between the fingertips (which reach
        below it): held there, it would meet a clip under its mouth.
        """
        return max(self.z_entry_m - self.held_dz[arm], self.on_board_z())
