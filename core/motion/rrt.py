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
``cost_ratio`` of the straight-line length (a lower bound of any path), ``improve_checks``
collision checks after its first solution, or when the plan has used ``max_checks`` collision
checks; OMPL's simplifier then shortcuts the path (a fixed number of rounds), and every segment
of the result is re-checked before it is returned.

Budgets count collision checks, not wall seconds, and OMPL's sampling is seeded
(:func:`seed_sampling`), so the same problem on the same seed gives the same path on any
machine, however loaded.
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


def seed_sampling(seed: int) -> None:
    """Seed OMPL's random numbers (every RNG made from now on) with ``seed`` >= 0.

    OMPL rejects the seed 0, so ``seed + 1`` is passed. OMPL logs an error when its generator
    has already been used, but the new seed still takes effect for the planners made after the
    call; the log is silenced for the call.
    """
    validate.at_least("seed", seed, 0)
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    try:
        ou.RNG.setSeed(seed + 1)
    finally:
        ou.setLogLevel(ou.LogLevel.LOG_WARN)


@dataclass(frozen=True)
class RrtParams:
    """Options of the joint-space planner.

    Attributes:
        algorithm: Sampling planner, ``aorrtc`` or ``rrtstar`` (see the module docstring).
        max_checks: Collision checks the whole plan may use before the planner gives up.
        improve_checks: Collision checks the planner keeps improving for after its first
            solution.
        cost_ratio: Stop once the path is at most this multiple of the straight distance.
        range_rad: Longest tree extension per step (Euclidean joint norm), in [rad].
        goal_bias: Probability of sampling the goal (``rrtstar`` only).
        step_rad: Collision-check spacing along segments while planning (Euclidean joint
            norm), in [rad].
        verify_step_rad: Finer spacing (largest joint motion) at which the straight segment and
            the final path are checked, in [rad].
        simplify_rounds: Rounds of OMPL's shortcutting and vertex reduction (0: none).
        limit_margin_rad: Distance kept from every joint limit, in [rad].
    """

    algorithm: Algorithm = "aorrtc"
    max_checks: int = 40_000
    improve_checks: int = 1_000
    cost_ratio: float = 1.5
    range_rad: float = 0.8
    goal_bias: float = 0.1
    step_rad: float = 0.02
    verify_step_rad: float = 0.005
    simplify_rounds: int = 4
    limit_margin_rad: float = math.radians(1.0)

    def __post_init__(self) -> None:
        if self.algorithm not in _PLANNERS:
            raise ParameterError(
                f"algorithm must be one of {sorted(_PLANNERS)}, got {self.algorithm!r}"
            )
        validate.at_least("max_checks", self.max_checks, 1)
        validate.at_least("improve_checks", self.improve_checks, 0)
        if validate.positive("cost_ratio", self.cost_ratio) < 1.0:
            raise ParameterError(f"cost_ratio must be >= 1, got {self.cost_ratio:g}")
        validate.positive("range_rad", self.range_rad)
        validate.in_range("goal_bias", self.goal_bias, 0.0, 1.0)
        validate.positive("step_rad", self.step_rad)
        validate.positive("verify_step_rad", self.verify_step_rad)
        validate.at_least("simplify_rounds", self.simplify_rounds, 0)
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


class _StateValidity:
    """OMPL's state validity checker: the collision checker on one state, counted.

    Kept apart from :class:`JointPlanner` on purpose. OMPL's ``SpaceInformation`` holds the
    callable it is given, and the binding does not show that reference to Python's garbage
    collector; a bound method of the planner (which holds the ``SpaceInformation``) would close
    a cycle the collector cannot see, so every planner made, with its checker's private copy of
    the cell's model (tens of MB), would live as long as the process. This object refers to the
    checker only, so a dropped planner is freed at once by reference counting.

    Args:
        checker: The planned arm's collision checker.
    """

    def __init__(self, checker: CollisionChecker) -> None:
        self.checker = checker
        #: Collision checks made so far.
        self.count = 0

    def __call__(self, state: ob.State) -> bool:
        """Whether ``state`` (a 7-D real vector) is collision free."""
        self.count += 1
        return self.checker.is_free(np.fromiter((state[j] for j in range(ARM_DOF)), float))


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
        self._validity = _StateValidity(checker)
        self.si.setStateValidityChecker(self._validity)
        # OMPL's resolution is a fraction of the space's extent (its diagonal).
        self.si.setStateValidityCheckingResolution(
            self.params.step_rad / self.space.getMaximumExtent()
        )
        self.si.setup()

    @property
    def checks(self) -> int:
        """Collision checks made by the sampling planner and the simplifier so far."""
        return self._validity.count

    def plan(self, q_start: np.ndarray, q_goal: np.ndarray) -> JointPath:
        """A collision-free path from ``q_start`` to ``q_goal`` (7,) in [rad].

        Raises:
            PlanningError: The start or goal is outside the limits or in collision, or the
                sampling planner found no path within ``max_checks`` collision checks.
        """
        t0 = time.perf_counter()
        q_start = self._check_end("start", q_start)
        q_goal = self._check_end("goal", q_goal)
        if self.checker.segment_free(q_start, q_goal, self.params.verify_step_rad):
            return JointPath(np.stack([q_start, q_goal]), "straight", time.perf_counter() - t0)
        # Planning checks states every step_rad; a path grazing an obstacle between two of them
        # fails the finer verification, and the search runs again while the budget lasts.
        budget = self.checks + self.params.max_checks
        while True:
            path = self._sample(q_start, q_goal, budget)
            raw = self._waypoints(path)
            if self.params.simplify_rounds:
                simplifier = og.PathSimplifier(self.si)
                for _ in range(self.params.simplify_rounds):
                    simplifier.reduceVertices(path)
                    simplifier.partialShortcutPath(path)
            for candidate in (self._waypoints(path), raw):
                if self._path_free(candidate):
                    return JointPath(candidate, self.params.algorithm, time.perf_counter() - t0)
            if self.checks >= budget:
                raise PlanningError(
                    f"every {self.params.algorithm} path within {self.params.max_checks} "
                    f"collision checks collided between its checked states; lower step_rad "
                    f"(now {self.params.step_rad:g} rad)"
                )

    def _sample(
        self, q_start: np.ndarray, q_goal: np.ndarray, budget: int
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
        first_solution_at: list[int] = []

        def stop() -> bool:
            if self.checks >= budget:
                return True
            if not first_solution_at and pdef.hasExactSolution():
                first_solution_at.append(self.checks)
            return bool(first_solution_at) and (
                self.checks - first_solution_at[0] >= p.improve_checks)

        planner.solve(ob.PlannerTerminationCondition(stop))
        if not pdef.hasExactSolution():
            raise PlanningError(
                f"{p.algorithm} found no collision-free joint path within {p.max_checks} "
                f"collision checks "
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

    def _state(self, q: np.ndarray) -> ob.State:
        state = self.si.allocState()
        for j in range(ARM_DOF):
            state[j] = float(q[j])
        return state

    @staticmethod
    def _waypoints(path: og.PathGeometric) -> np.ndarray:
        return np.array([[s[j] for j in range(ARM_DOF)] for s in path.getStates()])
