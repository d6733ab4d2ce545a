"""Planned arm moves: IK goals, OMPL joint paths around the other arm, park poses.

A planned move solves IK for the target (turned about the tool z by each allowed yaw, and by
the half turn: a parallel gripper grasps the same either way), plans a collision-free joint
path to a free goal with OMPL (:class:`core.motion.rrt.JointPlanner`), and runs it as TCP
poses with the elbow pulled along the joint path.
"""

from __future__ import annotations

import math

import numpy as np

from core.control.robot_model import RobotModel
from core.errors import PlanningError
from core.motion.collision import CollisionChecker
from core.motion.ik import IkSolver
from core.motion.pose_planner import PosePlanner
from core.motion.rrt import JointPlanner
from core.sim.scene import ARM_NAMES, Scene
from core.tasks.route_params import RouteParams
from core.tasks.routing.motion import ArmMotion
from core.tasks.routing.paths import turn_z
from core.tasks.trajectory import PoseTrajectory

#: The board's geom: the only obstacle a grasp's fingertips may come down near.
BOARD_GEOM = "board"
#: Where an arm parks: TCP distance in front of its base toward the board and height, in [m].
PARK_REACH_M = 0.3
PARK_HEIGHT_M = 0.3
#: Where an idle arm gives way to the other's pick up (``give_way``): TCP distance in front of
#: its base and height, in [m]; behind the board's edge on its own side, above the other's wrist.
GIVE_WAY_REACH_M = 0.15
GIVE_WAY_HEIGHT_M = 0.45
#: Spacing of the joint path's states run as TCP poses, in [rad].
PATH_STEP_RAD = 0.05


def park_position(scene: Scene, arm: str, reach_m: float = PARK_REACH_M,
                  height_m: float = PARK_HEIGHT_M) -> tuple[float, float, float]:
    """Where ``arm`` waits, TCP in [m]: high, just in front of its base, out of the other's way.

    ``reach_m`` from the base toward the board's middle and ``height_m`` up: by default over
    the board's edge on the arm's own side, where the other arm's reaches mostly do not come;
    with ``GIVE_WAY_REACH_M`` and ``GIVE_WAY_HEIGHT_M`` behind that edge and higher.
    """
    b = scene.board
    base = scene.arms[arm].T_board_base[:2, 3]
    toward = np.array([b.length / 2, b.width / 2]) - base
    x, y = base + reach_m * toward / np.linalg.norm(toward)
    return (float(x), float(y), height_m)


def nearest_free(checker: CollisionChecker, q: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                 seed: int = 0) -> np.ndarray:
    """The free configuration (7,) nearest ``q`` among random ones in growing balls, [rad].

    Raises:
        PlanningError: None is free within 0.4 rad.
    """
    rng = np.random.default_rng(seed)
    for radius in (0.05, 0.1, 0.2, 0.4):
        candidates = np.clip(q + rng.uniform(-radius, radius, size=(64, len(q))), lo, hi)
        free = [c for c in candidates if checker.is_free(c)]
        if free:
            return min(free, key=lambda c: float(np.linalg.norm(c - q)))
    hits = ", ".join(sorted({f"{c.arm_geom} / {c.other_geom}" for c in checker.contacts(q)}))
    raise PlanningError(f"the arm is in collision ({hits}) and no free configuration is near")


class ArmPlanner:
    """Plans and runs collision-free moves of either arm (module docstring).

    Args:
        motion: Runs the moves on the cell.
        params: Run options (clearance, planner budgets, features, seed).
    """

    def __init__(self, motion: ArmMotion, params: RouteParams) -> None:
        self.motion = motion
        self.params = params
        scene = motion.scene
        self.models = {a: RobotModel(scene.arms[a].T_board_base) for a in ARM_NAMES}
        self.ik = {a: IkSolver(self.models[a]) for a in ARM_NAMES}
        self.park_q: dict[str, np.ndarray] = {}
        self._checkers: dict[str, CollisionChecker] = {}

    def checker(self, arm: str) -> CollisionChecker:
        """The collision checker of ``arm``, synced with the cell as it is now.

        One checker per arm is built on first use and kept: building one copies the cell's
        whole compiled model (tens of MB, most of a plan's fixed cost), and a fresh one would
        see nothing a kept one does not. What a check reads is the copy's geometry and
        contact filter, which the route never changes after the cell is made (it rewrites only
        the grasp equalities, the clips' contact stiffness and the time step, none of which
        decides what collides or how far apart), and the private data's ``qpos``
        (the cell has no mocap bodies), which :meth:`CollisionChecker.sync` overwrites in full
        here: the other arm, both arms' fingers, the clips' jaws, the cable. The checker is
        valid until the next call for the same arm (a caller may move the obstacles with
        ``sync`` meanwhile, as the leader's posture choice does).
        """
        checker = self._checkers.get(arm)
        if checker is None:
            checker = CollisionChecker(self.motion.cell.model, self.motion.scene.arms[arm],
                                       clearance_m=self.params.clearance_m)
            self._checkers[arm] = checker
        checker.sync(self.motion.cell.data.qpos)
        return checker

    def set_parks(self, leader: str) -> None:
        """The park joints of both arms: the non-leader's present ones, the leader's solved."""
        for arm in ARM_NAMES:
            state = self.motion.cell.state().arm(arm)
            if arm != leader:
                self.park_q[arm] = state.q.copy()
                continue
            T = state.T_board_tcp.copy()
            T[:3, 3] = park_position(self.motion.scene, arm)
            result = self.ik[arm].solve(T, q_ref=state.q)
            if not result.converged:
                raise PlanningError(f"the {arm} arm cannot reach its park pose at "
                                    f"{np.round(T[:3, 3], 3).tolist()} m")
            self.park_q[arm] = result.q.copy()

    def plan_and_move(self, arm: str, T_target: np.ndarray,
                      yaws_rad: tuple[float, ...] = (0.0,),
                      descend_to: np.ndarray | None = None,
                      wrist_turns_rad: tuple[float, float] | None = None) -> np.ndarray:
        """A collision-free joint path (IK + RRT around the other arm), run as TCP poses.

        The target turned about its tool z by each of ``yaws_rad`` is tried in turn; with
        ``descend_to`` a turn counts only if the arm can also reach that position below the
        target with the same orientation, and (with ``clear_descent``) its fingers there touch
        nothing but the board. ``wrist_turns_rad`` are the turns about the tool z an arm that
        will hold the cable makes after the move (:meth:`PosePlanner.plan`). An empty-handed
        arm moves at ``free_speed``.

        Returns:
            The TCP pose (4, 4) the move ends at (the turn that was planned).

        Raises:
            PlanningError: No turn gave a collision-free IK goal with a path to it.
        """
        checker = self.checker(arm)
        planner = PosePlanner(self.ik[arm], JointPlanner(checker, self.models[arm].arm_limits,
                                                         self.params.rrt))
        state = self.motion.cell.state().arm(arm)
        lo, hi = planner.planner.limits
        # The impedance-controlled arm may sit a hair outside the planner's joint box, or
        # within the clearance of the other arm after clip fixing: step out to the nearest
        # free configuration first, then plan from there.
        q0 = np.clip(state.q, lo + 1e-6, hi - 1e-6)
        q_from = q0 if checker.is_free(q0) else nearest_free(checker, q0, lo, hi,
                                                             self.params.seed)
        errors: list[str] = []
        for yaw in yaws_rad:
            move = self._try_turn(planner, checker, arm, q_from=q_from, T_target=T_target,
                                  yaw=yaw, descend_to=descend_to,
                                  wrist_turns_rad=wrist_turns_rad, errors=errors)
            if move is not None:
                break
        else:
            raise PlanningError(f"the {arm} found no move: " + "; ".join(errors))
        joints = move.path.interpolate(PATH_STEP_RAD)
        if q_from is not q0:
            joints = np.vstack([q0, joints])
        model = self.models[arm]
        poses = np.array([state.T_board_tcp, *[model.tcp_pose(np.r_[q, 0.0, 0.0])
                                               for q in joints[1:]]])
        speed = self.params.speed if self.motion.holding(arm) else self.params.free_speed
        self.motion.move({arm: PoseTrajectory(poses, speed)}, postures={arm: joints})
        return model.tcp_pose(np.r_[move.ik.q, 0.0, 0.0])

    def _try_turn(self, planner: PosePlanner, checker: CollisionChecker, arm: str, *,
                  q_from: np.ndarray, T_target: np.ndarray, yaw: float,
                  descend_to: np.ndarray | None, wrist_turns_rad: tuple[float, float] | None,
                  errors: list[str]):
        """The planned move at turn ``yaw``, or None (the reason appended to ``errors``)."""
        label = f"turn {math.degrees(yaw):+.0f} deg"
        # The later poses are fixed: turned by yaw here, the arm turns that much less.
        turns = None
        if wrist_turns_rad is not None and self.params.features.wrist_room:
            turns = (wrist_turns_rad[0] - yaw, wrist_turns_rad[1] - yaw)
        try:
            move = planner.plan(q_from, T_target @ turn_z(yaw), wrist_turns_rad=turns)
        except PlanningError as exc:
            errors.append(f"{label}: {exc}")
            return None
        if descend_to is None:
            return move
        down = self.models[arm].tcp_pose(np.r_[move.ik.q, 0.0, 0.0])
        down[:3, 3] = descend_to[:3, 3]
        below = self.ik[arm].solve(down, q_ref=move.ik.q)
        if not below.converged:
            errors.append(f"{label}: no IK below the goal")
            return None
        if self.params.features.clear_descent:
            blocked = sorted({c.other_geom for c in checker.contacts(below.q)
                              if c.other_geom != BOARD_GEOM})
            if blocked:
                errors.append(f"{label}: the fingers would come down on {', '.join(blocked)}")
                return None
        return move

    def give_way(self, arm: str, yaws_rad: tuple[float, ...]) -> None:
        """Move the empty-handed ``arm`` behind the board's edge on its side, high up.

        Parked over the board's edge, an arm can still stand where the other's wrist passes
        when that one reaches across the whole board (a head laid near the far edge); the
        give-way pose (:func:`park_position` at ``GIVE_WAY_REACH_M``, ``GIVE_WAY_HEIGHT_M``)
        leaves it the board.

        Raises:
            PlanningError: No collision-free IK goal there, or no path to it.
        """
        state = self.motion.cell.state().arm(arm)
        T = state.T_board_tcp.copy()
        T[:3, 3] = park_position(self.motion.scene, arm, GIVE_WAY_REACH_M, GIVE_WAY_HEIGHT_M)
        self.plan_and_move(arm, T, yaws_rad)

    def check_reach(self, arm: str, poses: np.ndarray) -> None:
        """Raise PlanningError if ``arm`` has no IK solution along ``poses`` (K, 4, 4)."""
        q = self.motion.cell.state().arm(arm).q
        for T in [*poses[:: max(1, len(poses) // 8)], poses[-1]]:
            result = self.ik[arm].solve(np.asarray(T), q_ref=q)
            if not result.converged:
                xyz = np.round(np.asarray(T)[:3, 3], 3).tolist()
                raise PlanningError(f"the {arm} cannot reach the TCP pose at {xyz} m")
            q = result.q

    def go_home(self, arm: str, yaws_rad: tuple[float, ...]) -> None:
        """Plan ``arm`` to its park pose, high over its own side of the board."""
        home = self.models[arm].tcp_pose(np.r_[self.park_q[arm], 0.0, 0.0])
        self.plan_and_move(arm, home, yaws_rad)
