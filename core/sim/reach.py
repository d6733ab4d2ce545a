"""Reach probe: which board points both arms can serve with a top-down gripper.

A board point counts as reachable by an arm when a top-down TCP pose (gripper z axis along
-z of the board, yaw free) is solvable above it at every probed height (by default 0.01,
0.065 and 0.12 m above the board) with every joint at least 5 degrees inside its limits. The
inverse kinematics is damped least squares on the 5-D task (position, tool axis) with joint
limits clamped after each step, from a few seeds that face the point, then (for points close
to the base, which need the elbow turned sideways) from fixed pseudo-random seeds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from core import validate
from core.control.robot_model import ARM_DOF, RobotModel
from core.errors import SceneError
from core.planning.layout import Layout

if TYPE_CHECKING:
    from core.sim.scene import BoardParams

_DOWN = np.array([0.0, 0.0, -1.0])
# Seeds: ready-pose-like elbows (shoulder, elbow, wrist), reached, mid and tucked.
_SEEDS = (
    (-0.2, 0.0, -2.4, 0.0, 2.2, math.pi / 4),
    (0.3, 0.0, -2.0, 0.0, 2.3, math.pi / 4),
    (0.7, 0.0, -1.2, 0.0, 1.9, math.pi / 4),
)


@dataclass(frozen=True)
class ReachParams:
    """Options of the reach probe.

    Attributes:
        heights_m: TCP heights above the board every point must be reachable at, in [m].
        margin_deg: Minimum distance of every joint from its limits, in [deg].
        grid_step_m: Spacing of the probed board grid, in [m].
        iterations: IK iterations per seed.
        random_seeds: Pseudo-random seeds tried after the facing ones (fixed, reproducible).
        tolerance_m: Position tolerance of a solved pose, in [m].
        tolerance_rad: Tool-axis tolerance of a solved pose, in [rad].
    """

    heights_m: tuple[float, ...] = (0.01, 0.065, 0.12)
    margin_deg: float = 5.0
    grid_step_m: float = 0.025
    iterations: int = 150
    random_seeds: int = 24
    tolerance_m: float = 1e-4
    tolerance_rad: float = 1e-3

    def __post_init__(self) -> None:
        if not self.heights_m:
            raise validate.ParameterError("heights_m needs at least one height")
        for h in self.heights_m:
            validate.non_negative("reach height", h)
        validate.in_range("margin_deg", self.margin_deg, 0.0, 30.0)
        validate.positive("grid_step_m", self.grid_step_m)
        validate.at_least("iterations", self.iterations, 1)
        validate.at_least("random_seeds", self.random_seeds, 0)


@dataclass(frozen=True)
class IkSolution:
    """Result of one top-down IK.

    Attributes:
        q: Arm joints, in [rad].  # (7,)
        ok: Whether the pose was reached within tolerance and joint margins.
        position_error_m: Remaining TCP position error, in [m].
    """

    q: np.ndarray
    ok: bool
    position_error_m: float


@dataclass(frozen=True)
class ReachMap:
    """Reachability of a board grid.

    Attributes:
        points: Probed board points, in [m].  # (N, 2)
        reachable: Per arm name, which points that arm reaches.  # (N,) bool each
    """

    points: np.ndarray
    reachable: dict[str, np.ndarray]

    def fraction(self, arm: str) -> float:
        """Share of the grid ``arm`` reaches, in [0, 1]."""
        return float(np.mean(self.reachable[arm]))

    @property
    def fraction_both(self) -> float:
        """Share of the grid both arms reach, in [0, 1]."""
        both = np.logical_and.reduce(list(self.reachable.values()))
        return float(np.mean(both))


def top_down_ik(
    model: RobotModel,
    position: np.ndarray,
    q_seed: np.ndarray,
    *,
    margin_rad: float = math.radians(5.0),
    iterations: int = 150,
    tolerance_m: float = 1e-4,
    tolerance_rad: float = 1e-3,
) -> IkSolution:
    """Solve a top-down TCP pose at board ``position`` (3,), yaw free, joints kept in margins.

    Args:
        model: The arm's model (its base placement defines the board frame).
        position: TCP position in the board frame, in [m].  # (3,)
        q_seed: Initial arm joints, in [rad].  # (7,)
        margin_rad: Required distance of every joint from its limits, in [rad].
        iterations: Damped least-squares iterations.
        tolerance_m: Position tolerance, in [m].
        tolerance_rad: Tool-axis tolerance, in [rad].

    Returns:
        The last iterate and whether it solved the pose.
    """
    lo = model.arm_limits[0] + margin_rad
    hi = model.arm_limits[1] - margin_rad
    q = np.clip(np.asarray(q_seed, dtype=float), lo, hi)
    target = np.asarray(position, dtype=float)
    damping = 1e-4
    err_p = err_r = math.inf
    for _ in range(iterations):
        T, J = model.tcp_pose_and_jacobian(q)
        e_p = target - T[:3, 3]
        e_r = np.cross(T[:3, 2], _DOWN)[:2]  # yaw about board z is free
        err_p, err_r = float(np.linalg.norm(e_p)), float(np.linalg.norm(e_r))
        if err_p < tolerance_m and err_r < tolerance_rad:
            break
        A = np.vstack([J[:3], J[3:5]])
        e = np.r_[e_p, e_r]
        dq = A.T @ np.linalg.solve(A @ A.T + damping * np.eye(5), e)
        q = np.clip(q + np.clip(dq, -0.3, 0.3), lo, hi)
    ok = err_p < tolerance_m and err_r < tolerance_rad
    return IkSolution(q=q, ok=ok, position_error_m=err_p)


def seeds_toward(model: RobotModel, position: np.ndarray) -> list[np.ndarray]:
    """Initial joint guesses (7,) whose shoulder faces board ``position``."""
    p_base = np.linalg.solve(model.T_board_base, np.r_[position, 1.0])[:3]
    yaw = math.atan2(p_base[1], p_base[0])
    return [np.array([yaw, *s]) for s in _SEEDS]


def solve_top_down(model: RobotModel, position: np.ndarray, params: ReachParams) -> IkSolution:
    """Best top-down IK at ``position`` (3,) over the seeds facing it."""
    best: IkSolution | None = None
    margin = math.radians(params.margin_deg)
    rng = np.random.default_rng(0)
    lo, hi = model.arm_limits[0] + margin, model.arm_limits[1] - margin
    extra = [rng.uniform(lo, hi) for _ in range(params.random_seeds)]
    for seed in [*seeds_toward(model, position), *extra]:
        sol = top_down_ik(
            model, position, seed, margin_rad=margin, iterations=params.iterations,
            tolerance_m=params.tolerance_m, tolerance_rad=params.tolerance_rad,
        )
        if sol.ok:
            return sol
        if best is None or sol.position_error_m < best.position_error_m:
            best = sol
    return best


def point_reachable(model: RobotModel, xy: np.ndarray, params: ReachParams) -> bool:
    """Whether board point ``xy`` (2,) is reachable at every probed height."""
    return all(
        solve_top_down(model, np.r_[xy, h], params).ok for h in params.heights_m
    )


def reach_map(board: BoardParams, params: ReachParams | None = None) -> ReachMap:
    """Probe a grid over the board (cell centres) for both arms."""
    params = params or ReachParams()
    nx = max(1, round(board.length / params.grid_step_m))
    ny = max(1, round(board.width / params.grid_step_m))
    xs = (np.arange(nx) + 0.5) * board.length / nx
    ys = (np.arange(ny) + 0.5) * board.width / ny
    points = np.array([(x, y) for x in xs for y in ys])
    reachable = {}
    for arm, T_board_base in board.base_poses().items():
        model = RobotModel(T_board_base=T_board_base)
        reachable[arm] = np.array([point_reachable(model, p, params) for p in points])
    return ReachMap(points=points, reachable=reachable)


def check_layout_reachable(
    board: BoardParams, layout: Layout, params: ReachParams | None = None
) -> None:
    """Raise SceneError naming the first fixture either arm cannot serve top-down."""
    params = params or ReachParams()
    models = {arm: RobotModel(T_board_base=T) for arm, T in board.base_poses().items()}
    for fixture in layout.fixtures:
        for arm, model in models.items():
            if not point_reachable(model, fixture.position, params):
                raise SceneError(
                    f"fixture {fixture.id} at ({fixture.position[0]:.3f}, "
                    f"{fixture.position[1]:.3f}) m is out of the {arm}'s top-down reach "
                    f"(TCP {min(params.heights_m):g}-{max(params.heights_m):g} m above the "
                    f"board, {params.margin_deg:g} deg joint margins)"
                )


__all__ = [
    "ARM_DOF",
    "IkSolution",
    "ReachMap",
    "ReachParams",
    "check_layout_reachable",
    "point_reachable",
    "reach_map",
    "solve_top_down",
    "top_down_ik",
]
