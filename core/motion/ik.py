"""Inverse kinematics of one Panda's TCP: Levenberg-Marquardt over Pinocchio's kinematics.

The task is the full 6-D TCP pose (``panda_hand_tcp``) in the board frame. Each iteration takes
a damped least-squares step ``dq = J^T (J J^T + lambda I)^-1 e`` on the pose error ``e``
(position, then the rotation vector ``log3(R_target R^T)``, both in board axes like the
LOCAL_WORLD_ALIGNED Jacobian), with Sugihara's damping ``lambda = lambda_0 + |e|^2 / 2``: nearly
Gauss-Newton close to a solution, gradient-like far from it or near singularities. After every
step the joints are clamped into their limits shrunk by a margin, so a solution never touches a
limit. Several seeds (the caller's reference configuration first, then fixed elbow-up postures
turned toward the target, then seeded random ones) cover the redundant arm's solution branches.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from core import validate
from core.control.robot_model import ARM_DOF, RobotModel
from core.errors import ParameterError

# Elbow-up postures in the arm's base frame (joint 1 is turned toward the target at run time):
# Franka's "ready" pose, a reaching and a tucked variant.
_POSTURES = (
    (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4),
    (0.0, 0.3, 0.0, -1.8, 0.0, 2.1, math.pi / 4),
    (0.0, -0.6, 0.0, -2.6, 0.0, 2.0, math.pi / 4),
)


@dataclass(frozen=True)
class IkParams:
    """Options of the IK solver.

    Attributes:
        max_iterations: Iteration cap per seed.
        tolerance_m: Position error below which a pose counts as reached, in [m].
        tolerance_rad: Rotation error below which a pose counts as reached, in [rad].
        limit_margin_rad: Distance every joint keeps from its limits, in [rad].
        random_seeds: Number of random seeds tried after the fixed ones.
        damping: Constant part lambda_0 of the Levenberg-Marquardt damping, in [m^2].
        max_step_rad: Largest joint step per iteration (Euclidean norm), in [rad].
        rng_seed: Seed of the random seeds (the solver is deterministic per call).
    """

    max_iterations: int = 100
    tolerance_m: float = 1e-4
    tolerance_rad: float = 1e-3
    limit_margin_rad: float = math.radians(2.0)
    random_seeds: int = 8
    damping: float = 1e-6
    max_step_rad: float = 0.5
    rng_seed: int = 0

    def __post_init__(self) -> None:
        validate.at_least("max_iterations", self.max_iterations, 1)
        validate.positive("tolerance_m", self.tolerance_m)
        validate.positive("tolerance_rad", self.tolerance_rad)
        validate.in_range("limit_margin_rad", self.limit_margin_rad, 0.0, 0.3)
        validate.at_least("random_seeds", self.random_seeds, 0)
        validate.positive("damping", self.damping)
        validate.positive("max_step_rad", self.max_step_rad)
        validate.at_least("rng_seed", self.rng_seed, 0)


@dataclass(frozen=True)
class IkResult:
    """One IK descent.

    Attributes:
        q: Arm joint positions reached, inside the limits with margin, in [rad].  # (7,)
        converged: Whether both tolerances were met.
        position_error_m: Remaining TCP position error, in [m].
        rotation_error_rad: Remaining TCP rotation error (angle of the error rotation), in [rad].
        iterations: Iterations this descent took.
        seed_index: Index of the seed it started from (0 is the reference configuration when
            one was given).
    """

    q: np.ndarray
    converged: bool
    position_error_m: float
    rotation_error_rad: float
    iterations: int
    seed_index: int

    def __post_init__(self) -> None:
        q = np.array(self.q, dtype=float)
        q.setflags(write=False)
        object.__setattr__(self, "q", q)


def top_down_pose(position_m: np.ndarray, yaw_rad: float = 0.0) -> np.ndarray:
    """``T_board_tcp`` (4, 4) with the tool z axis along -z of the board (flange normal to M).

    Args:
        position_m: TCP position (3,) in the board frame, in [m].
        yaw_rad: Angle of the tool x axis from the board x axis about board z, in [rad].
    """
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    T = np.eye(4)
    # Columns: tool x = (c, s, 0), tool y = z_tool x x_tool, tool z = -board z.
    T[:3, :3] = np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])
    T[:3, 3] = _vector3("position_m", position_m)
    return T


def pose_error(T_target: np.ndarray, T: np.ndarray) -> tuple[float, float]:
    """Position error in [m] and rotation error angle in [rad] between two poses (4, 4)."""
    dp = float(np.linalg.norm(T_target[:3, 3] - T[:3, 3]))
    dR = float(np.linalg.norm(pin.log3(T_target[:3, :3] @ T[:3, :3].T)))
    return dp, dR


class IkSolver:
    """Levenberg-Marquardt IK of the TCP of one Panda (board frame).

    Args:
        model: The arm's Pinocchio model, mounted at its ``T_board_base``.
        params: Solver options.
    """

    def __init__(self, model: RobotModel, params: IkParams | None = None) -> None:
        self.model = model
        self.params = params or IkParams()
        margin = self.params.limit_margin_rad
        self.limits = model.arm_limits + np.array([[margin], [-margin]])  # (2, 7) in [rad]

    def solve(
        self,
        T_board_tcp: np.ndarray,
        q_ref: np.ndarray | None = None,
        seeds: Sequence[np.ndarray] | None = None,
    ) -> IkResult:
        """The descent from ``q_ref`` if it converges, else the converged solution nearest to it.

        The reference's own descent stays on its solution branch (the continuation of a motion),
        so when it converges no other seed is tried: one descent instead of every seed's.

        Args:
            T_board_tcp: Target TCP pose (4, 4) in the board frame.
            q_ref: Reference configuration (7,) in [rad]; tried first, and, when its own descent
                fails, the tie-break among the other seeds' solutions (nearest in joint space).
                None: the first converged seed wins.
            seeds: Seeds (7,) to use instead of the fixed and random ones (after ``q_ref``).

        Returns:
            A converged :class:`IkResult` when any seed converged, else the descent with the
            smallest remaining error (``converged`` False).
        """
        limit = 1 if q_ref is None else None
        found, best_failure = self._run(T_board_tcp, q_ref, seeds, limit, stop_at_reference=True)
        return found[0] if found else best_failure

    def solutions(
        self,
        T_board_tcp: np.ndarray,
        q_ref: np.ndarray | None = None,
        seeds: Sequence[np.ndarray] | None = None,
        *,
        max_solutions: int | None = None,
        distinct_rad: float = 1e-2,
    ) -> tuple[IkResult, ...]:
        """All distinct converged solutions from every seed, nearest to ``q_ref`` first.

        Args:
            T_board_tcp: Target TCP pose (4, 4) in the board frame.
            q_ref: Reference configuration (7,) in [rad], tried first and used for sorting.
            seeds: Seeds (7,) to use instead of the fixed and random ones (after ``q_ref``).
            max_solutions: Stop after this many distinct solutions (None: try every seed).
            distinct_rad: Solutions closer than this (max-norm) to a kept one are dropped.

        Returns:
            The converged results, possibly empty.
        """
        if max_solutions is not None:
            validate.at_least("max_solutions", max_solutions, 1)
        return self._run(T_board_tcp, q_ref, seeds, max_solutions, distinct_rad)[0]

    def _run(
        self,
        T_board_tcp: np.ndarray,
        q_ref: np.ndarray | None,
        seeds: Sequence[np.ndarray] | None,
        max_solutions: int | None,
        distinct_rad: float = 1e-2,
        *,
        stop_at_reference: bool = False,
    ) -> tuple[tuple[IkResult, ...], IkResult | None]:
        """Converged solutions (sorted) and the best failed descent (None if none failed).

        With ``stop_at_reference``, a converged descent from ``q_ref`` (seed 0) ends the search.
        """
        T_target = np.asarray(T_board_tcp, dtype=float)
        if T_target.shape != (4, 4) or not np.all(np.isfinite(T_target)):
            raise ParameterError(f"T_board_tcp must be a finite 4x4 pose, got {T_target!r}")
        ref = None if q_ref is None else self._joints("q_ref", q_ref)
        found: list[IkResult] = []
        best_failure: IkResult | None = None
        for index, seed in enumerate(self._seeds(T_target, ref, seeds)):
            result = self._descend(T_target, seed, index)
            if not result.converged:
                if best_failure is None or _residual(result) < _residual(best_failure):
                    best_failure = result
                continue
            if all(np.max(np.abs(result.q - r.q)) > distinct_rad for r in found):
                found.append(result)
            if stop_at_reference and ref is not None and index == 0:
                break
            if max_solutions is not None and len(found) >= max_solutions:
                break
        if ref is not None:
            found.sort(key=lambda r: float(np.linalg.norm(r.q - ref)))
        return tuple(found), best_failure

    def _seeds(
        self, T_target: np.ndarray, ref: np.ndarray | None, seeds: Sequence[np.ndarray] | None
    ) -> list[np.ndarray]:
        out = [] if ref is None else [ref]
        if seeds is not None:
            return out + [self._joints("seed", s) for s in seeds]
        p_base = np.linalg.solve(self.model.T_board_base, np.r_[T_target[:3, 3], 1.0])[:3]
        heading = math.atan2(p_base[1], p_base[0])
        for posture in _POSTURES:
            q = np.array(posture)
            q[0] = heading
            out.append(np.clip(q, *self.limits))
        rng = np.random.default_rng(self.params.rng_seed)
        out.extend(rng.uniform(*self.limits, size=(self.params.random_seeds, ARM_DOF)))
        return out

    def _descend(self, T_target: np.ndarray, q0: np.ndarray, seed_index: int) -> IkResult:
        p = self.params
        q = np.clip(q0, *self.limits)
        p_target, R_target = T_target[:3, 3], T_target[:3, :3]
        eye = np.eye(6)
        for it in range(1, p.max_iterations + 1):
            T, J = self.model.tcp_pose_and_jacobian(q)
            e = np.r_[p_target - T[:3, 3], pin.log3(R_target @ T[:3, :3].T)]
            err_p, err_r = float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))
            if err_p < p.tolerance_m and err_r < p.tolerance_rad:
                return IkResult(q, True, err_p, err_r, it - 1, seed_index)
            lam = p.damping + 0.5 * float(e @ e)
            dq = J.T @ np.linalg.solve(J @ J.T + lam * eye, e)
            norm = float(np.linalg.norm(dq))
            if norm > p.max_step_rad:
                dq *= p.max_step_rad / norm
            q = np.clip(q + dq, *self.limits)
        err_p, err_r = pose_error(T_target, self.model.tcp_pose(q))
        converged = err_p < p.tolerance_m and err_r < p.tolerance_rad
        return IkResult(q, converged, err_p, err_r, p.max_iterations, seed_index)

    def _joints(self, name: str, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.size != ARM_DOF or not np.all(np.isfinite(q)):
            raise ParameterError(f"{name} must be {ARM_DOF} finite joint angles, got {q!r}")
        return q


def _residual(result: IkResult) -> float:
    # Metres and radians on one scale: 1 mm counts like 1 mrad.
    return result.position_error_m + result.rotation_error_rad


def _vector3(name: str, value: np.ndarray) -> np.ndarray:
    v = np.asarray(value, dtype=float).reshape(-1)
    if v.size != 3 or not np.all(np.isfinite(v)):
        raise ParameterError(f"{name} must be 3 finite values, got {value!r}")
    return v
