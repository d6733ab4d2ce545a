"""Joint-space motion planning of one arm: a straight segment if it is free, else OMPL's RRT*.

The paper plans the follower "in joint space with RRT* algorithm to avoid possible collision
between two robot arms" (through MoveIt). Here an OMPL planner of the RRT* family runs on the
7-D box of the arm's joint limits (shrunk by a margin) with
:class:`~core.motion.collision.CollisionChecker` as the state validity checker:

- ``aorrtc`` (default): OMPL 2's asymptotically optimal RRT-Connect, which keeps RRT*'s
  optimality guarantee but grows trees from both ends. It solves the two-arm moves over the
  board in about 0.1 s, where
- ``rrtstar``: the paper's single-tree RRT*, mostly finds no path within 1 s once the leader's
  arm is in the way (see ``bench/motion_bench.py --algorithm rrtstar``).

Most moves are free in a straight line, so that segment is checked first and the sampling
planner only runs when it collides. The planner stops once its best path is within
``cost_ratio`` of the straight-line length (a lower bound of any path), ``improve_time_s`` after
its first solution, or at the time budget; OMPL's simplifier then shortcuts the path, and every
segment of the result is re-checked before it is returned.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Literal

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from core import validate
from core.control.robot_model import ARM_DOF
from core.errors import ParameterError, PlanningError
from core.motion.collision import CollisionChecker

PlanMethod = Literal["straight", "aorrtc", "rrtstar"]
Algorithm = Literal["aorrtc", "rrtstar"]
_PLANNERS = {"aorrtc": og.AORRTC, "rrtstar": og.RRTstar}

ou.setLogLevel(ou.LogLevel.LOG_WARN)


@dataclass(frozen=True)
class RrtParams:
    """Options of the joint-space planner.

    Attributes:
        algorithm: Sampling planner, ``aorrtc`` or ``rrtstar`` (see the module docstring).
        time_budget_s: Longest time the whole plan may take before the planner gives up, in [s].
        improve_time_s: How long the planner keeps improving after its first solution, in [s].
        cost_ratio: Stop once the path is at most this multiple of the straight distance.
        range_rad: Longest tree extension per step (Euclidean joint norm), in [rad].
        goal_bias: Probability of sampling the goal (``rrtstar`` only).
        step_rad: Collision-check spacing along segments while planning (Euclidean joint
            norm), in [rad].
        verify_step_rad: Finer spacing (largest joint motion) at which the straight segment and
            the final path are checked, in [rad].
        simplify_time_s: Time the path simplifier may take, in [s].
        limit_margin_rad: Distance kept from every joint limit, in [rad].
    """

    algorithm: Algorithm = "aorrtc"
    time_budget_s: float = 1.0
    improve_time_s: float = 0.02
    cost_ratio: float = 1.5
    range_rad: float = 0.8
    goal_bias: float = 0.1
    step_rad: float = 0.02
    verify_step_rad: float = 0.005
    simplify_time_s: float = 0.05
    limit_margin_rad: float = math.radians(1.0)

    def __post_init__(self) -> None:
        if self.algorithm not in _PLANNERS:
            raise ParameterError(
                f"algorithm must be one of {sorted(_PLANNERS)}, got {self.algorithm!r}"
            )
        validate.positive("time_budget_s", self.time_budget_s)
        validate.non_negative("improve_time_s", self.improve_time_s)
        if validate.positive("cost_ratio", self.cost_ratio) < 1.0:
            raise ParameterError(f"cost_ratio must be >= 1, got {self.cost_ratio:g}")
        validate.positive("range_rad", self.range_rad)
        validate.in_range("goal_bias", self.goal_bias, 0.0, 1.0)
        validate.positive("step_rad", self.step_rad)
        validate.positive("verify_step_rad", self.verify_step_rad)
        validate.non_negative("simplify_time_s", self.simplify_time_s)
        validate.in_range("limit_margin_rad", self.limit_margin_rad, 0.0, 0.3)


@dataclass(frozen=True)
class JointPath:
    """A collision-free joint path of one arm, piecewise linear between waypoints.

    Attributes:
        waypoints: Joint positions from start to goal, in [rad].  # (K, 7), K >= 2
        method: ``straight`` (the direct segment was free) or the sampling planner's name.
        planning_time_s: Wall time the planner took, in [s].
    """

    waypoints: np.ndarray
    method: PlanMethod
    planning_time_s: float

    def __post_init__(self) -> None:
        w = np.array(self.waypoints, dtype=float)
        if w.ndim != 2 or w.shape[1] != ARM_DOF or w.shape[0] < 2:
            raise ParameterError(f"waypoints must be (K >= 2, {ARM_DOF}), got {w.shape}")
        w.setflags(write=False)
        object.__setattr__(self, "waypoints", w)

    @property
    def length_rad(self) -> float:
        """Sum of the segments' Euclidean joint-space lengths, in [rad]."""
        return float(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1).sum())

    def interpolate(self, step_rad: float) -> np.ndarray:
        """States (M, 7) along the path, no joint moving more than ``step_rad`` between two."""
        validate.positive("step_rad", step_rad)
        out = [self.waypoints[:1]]
        for a, b in zip(self.waypoints[:-1], self.waypoints[1:], strict=True):
            n = max(1, math.ceil(float(np.max(np.abs(b - a))) / step_rad))
            out.append(a + (b - a) * (np.arange(1, n + 1)[:, None] / n))
        return np.concatenate(out)


class JointPlanner:
    """Plans collision-free joint paths of the checker's arm.

    Args:
        checker: Collision checker of the planned arm, synced with the current obstacles.
        limits: Lower and upper joint limits (2, 7) in [rad] (e.g. ``RobotModel.arm_limits``).
        params: Planner options.
    """

    def __init__(
        self, checker: CollisionChecker, limits: np.ndarray, params: RrtParams | None = None
    ) -> None:
        self.checker = checker
        self.params = params or RrtParams()
        limits = np.asarray(limits, dtype=float)
        if limits.shape != (2, ARM_DOF) or np.any(limits[0] >= limits[1]):
            raise ParameterError(f"limits must be (2, {ARM_DOF}) with lower < upper, got {limits}")
        margin = self.params.limit_margin_rad
        self.limits = limits + np.array([[margin], [-margin]])
        self.space = ob.RealVectorStateSpace(ARM_DOF)
        bounds = ob.RealVectorBounds(ARM_DOF)
        for j in range(ARM_DOF):
            bounds.setLow(j, float(self.limits[0, j]))
            bounds.setHigh(j, float(self.limits[1, j]))
        self.space.setBounds(bounds)
        self.si = ob.SpaceInformation(self.space)
        self.si.setStateValidityChecker(self._valid)
        # OMPL's resolution is a fraction of the space's extent (its diagonal).
        self.si.setStateValidityCheckingResolution(
            self.params.step_rad / self.space.getMaximumExtent()
        )
        self.si.setup()

    def plan(self, q_start: np.ndarray, q_goal: np.ndarray) -> JointPath:
        """A collision-free path from ``q_start`` to ``q_goal`` (7,) in [rad].

        Raises:
            PlanningError: The start or goal is outside the limits or in collision, or the
                sampling planner found no path within the time budget.
        """
        t0 = time.perf_counter()
        q_start = self._check_end("start", q_start)
        q_goal = self._check_end("goal", q_goal)
        if self.checker.segment_free(q_start, q_goal, self.params.verify_step_rad):
            return JointPath(np.stack([q_start, q_goal]), "straight", time.perf_counter() - t0)
        # Planning checks states every step_rad; a path grazing an obstacle between two of them
        # fails the finer verification, and the search runs again while the budget lasts.
        deadline = t0 + self.params.time_budget_s
        while True:
            path = self._sample(q_start, q_goal, deadline)
            raw = self._waypoints(path)
            if self.params.simplify_time_s > 0.0:
                og.PathSimplifier(self.si).simplify(path, self.params.simplify_time_s)
            for candidate in (self._waypoints(path), raw):
                if self._path_free(candidate):
                    return JointPath(candidate, self.params.algorithm, time.perf_counter() - t0)
            if time.perf_counter() >= deadline:
                raise PlanningError(
                    f"every {self.params.algorithm} path within {self.params.time_budget_s:g} s "
                    f"collided between its checked states; lower step_rad "
                    f"(now {self.params.step_rad:g} rad)"
                )

    def _sample(
        self, q_start: np.ndarray, q_goal: np.ndarray, deadline: float
    ) -> og.PathGeometric:
        p = self.params
        pdef = ob.ProblemDefinition(self.si)
        pdef.setStartAndGoalStates(self._state(q_start), self._state(q_goal))
        objective = ob.PathLengthOptimizationObjective(self.si)
        objective.setCostThreshold(ob.Cost(p.cost_ratio * float(np.linalg.norm(q_goal - q_start))))
        pdef.setOptimizationObjective(objective)
        planner = _PLANNERS[p.algorithm](self.si)
        planner.setRange(p.range_rad)
        if p.algorithm == "rrtstar":
            planner.setGoalBias(p.goal_bias)
        planner.setProblemDefinition(pdef)
        planner.setup()
        first_solution_s: list[float] = []

        def stop() -> bool:
            now = time.perf_counter()
            if now >= deadline:
                return True
            if not first_solution_s and pdef.hasExactSolution():
                first_solution_s.append(now)
            return bool(first_solution_s) and now - first_solution_s[0] >= p.improve_time_s

        planner.solve(ob.PlannerTerminationCondition(stop))
        if not pdef.hasExactSolution():
            raise PlanningError(
                f"{p.algorithm} found no collision-free joint path within {p.time_budget_s:g} s "
                f"from {np.round(q_start, 3).tolist()} to {np.round(q_goal, 3).tolist()}"
            )
        return pdef.getSolutionPath()

    def _path_free(self, waypoints: np.ndarray) -> bool:
        step = self.params.verify_step_rad
        return all(
            self.checker.segment_free(a, b, step)
            for a, b in zip(waypoints[:-1], waypoints[1:], strict=True)
        )

    def _check_end(self, name: str, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.size != ARM_DOF or not np.all(np.isfinite(q)):
            raise ParameterError(f"q_{name} must be {ARM_DOF} finite joint angles, got {q!r}")
        lo, hi = self.limits
        if np.any(q < lo) or np.any(q > hi):
            bad = [int(j) + 1 for j in np.flatnonzero((q < lo) | (q > hi))]
            raise PlanningError(
                f"the {name} configuration is outside the planner's joint limits "
                f"(joints {bad}; margin {self.params.limit_margin_rad:g} rad)"
            )
        if not self.checker.is_free(q):
            pairs = {f"{c.arm_geom} / {c.other_geom}" for c in self.checker.contacts(q)}
            hits = ", ".join(sorted(pairs))
            raise PlanningError(f"the {name} configuration is in collision ({hits})")
        return q

    def _valid(self, state: ob.State) -> bool:
        return self.checker.is_free(np.fromiter((state[j] for j in range(ARM_DOF)), float))

    def _state(self, q: np.ndarray) -> ob.State:
        state = self.si.allocState()
        for j in range(ARM_DOF):
            state[j] = float(q[j])
        return state

    @staticmethod
    def _waypoints(path: og.PathGeometric) -> np.ndarray:
        return np.array([[s[j] for j in range(ARM_DOF)] for s in path.getStates()])
