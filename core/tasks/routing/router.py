"""The router: the task planner's loop over the fixtures, on an explicit state value.

The cell (:mod:`core.tasks.route_scene`): the planned fixtures plus an assistive fixture
``A0`` at the shape's start, as in the paper's experiment. The cable's tail lies off the board
(a reserve), passes through ``A0`` and its head lies a few centimetres past it, where the
leader grasps it. Clips hold the cable across but let it slide along, so as the leader carries
the head from fixture to fixture the cable is drawn through ``A0`` and the clips already fixed.

For each fixture the status selects the skill (:mod:`core.tasks.routing.task_planner`): shape
tracking (:mod:`~core.tasks.routing.tracking`), the follower's grasp, clip fixing
(:mod:`~core.tasks.routing.fixing`), release. With ``handover`` the roles are chosen per
fixture and the cable changes hands (:mod:`~core.tasks.routing.exchange`). A missed grasp, a
skill Error or a planning failure is retried up to ``max_attempts`` times, then the next
fixture is tried; with ``reseat`` a fixture behind seen out of its seat is routed again first
(:mod:`~core.tasks.routing.maintenance`). The router reads S_t from the perceiver only; the
simulator's truth scores the run afterwards (:class:`RouteResult`).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from core.errors import ParameterError, PlanningError, SimulationDiverged
from core.motion.rrt import seed_sampling
from core.motion.tracking_poses import LEADER_EULER_RAD, SurfacePose, TrackingParams
from core.planning.layout import Layout
from core.planning.params import ROD_SPAN_MODELS
from core.planning.sag import sag_model_for
from core.recording.context import RecordingContext
from core.sim.cell_state import CellState
from core.sim.scene import ARM_NAMES
from core.skills.roles import ArmRoles
from core.tasks.events import EventKind, RouteEvent
from core.tasks.grasp import EqualityGrasp, GraspModel
from core.tasks.recording import Recorder
from core.tasks.role_assignment import RoleChoice, choose_roles
from core.tasks.route_params import RouteParams
from core.tasks.route_scene import (
    build_route_scene,
    head_grasp_distance,
    holder_clip,
    start_axis,
)
from core.tasks.routing import fixture_loop, tracking
from core.tasks.routing.arm_planning import ArmPlanner, park_position
from core.tasks.routing.goal import FixtureGoal, expected_grasp_xy, fixture_goal, grasp_distance
from core.tasks.routing.motion import ArmMotion
from core.tasks.routing.paths import Heights, along_shape, continuous_yaw
from core.tasks.routing.perceiver import Perceiver
from core.tasks.routing.result import Progress, RouteResult
from core.tasks.routing.task_planner import GraspMissed
from core.tasks.routing.tracking import APPROACH_YAWS_RAD
from core.tasks.routing_cell import RoutingCell
from core.tasks.shape_error import shape_error
from core.tasks.trajectory import PoseTrajectory


@dataclass(frozen=True)
class RouteState:
    """What the router knows between steps (replaced, never changed in place).

    Attributes:
        roles: The arm in each role now.
        fixture: The fixture being routed (None between fixtures).
        attempt: The attempt at it (0 between fixtures).
        laid_head: Where the head was last laid down (3,) [m]; None before a handover.
        laid_shape: S_t seen right after that lay down (N, 3) [m].
        believed: Ids of the fixtures the router believes clipped.
        missed_picks: Where pick ups of the head closed on nothing since it was last laid
            down, (x, y) in [m] (``skip_missed``).
        reseated: Ids of the fixtures seen out of their seats and routed again (``reseat``;
            each at most once).
    """

    roles: ArmRoles = field(default_factory=ArmRoles)
    fixture: str | None = None
    attempt: int = 0
    laid_head: np.ndarray | None = None
    laid_shape: np.ndarray | None = None
    believed: frozenset[str] = frozenset()
    missed_picks: tuple[tuple[float, float], ...] = ()
    reseated: frozenset[str] = frozenset()


class Router:
    """Routes the cable through a layout's fixtures on a simulated cell (module docstring).

    Args:
        layout: The planned fixtures (routing order = layout order).
        params: Run options.
        grasp: How the arms hold the cable (default :class:`EqualityGrasp`, a simplification).
        progress: Where to report progress, e.g. a tqdm bar.
        record: Keep a recording of the run.
    """

    def __init__(self, layout: Layout, params: RouteParams | None = None,
                 grasp: GraspModel | None = None, progress: Progress | None = None,
                 record: bool = True) -> None:
        t0 = time.perf_counter()
        if not layout.fixtures:
            raise ParameterError("the layout has no fixtures to route through")
        self.layout = layout
        self.params = params or RouteParams()
        seed_sampling(self.params.seed)
        self.grasp = grasp or EqualityGrasp()
        self.progress = progress
        self.scene, self.cable = build_route_scene(layout, self.params)
        self.grasp.prepare(self.scene)
        self.assist = self.scene.clips[0]
        #: The clips routed through in order: the planned ones, then the end fixture's.
        self.clips = self.scene.clips[1:]
        self.route_fixtures = self.scene.layout.fixtures[1:]
        self.z_entry = float(self.assist.entry_world[2])
        p = self.params
        self.tracking = TrackingParams(
            leader_distance_m=p.leader_distance_m, grasp_distance_m=p.grasp_distance_m,
            fixture_height_m=self.z_entry, free_height_m=self.z_entry + p.free_height_m,
            max_tilt_rad=p.max_tilt_rad)
        self.heights = Heights(self.z_entry, self.tracking.free_height_m, p.climb_slope)
        self.bases_xy = {a: self.scene.arms[a].T_board_base[:2, 3].copy() for a in ARM_NAMES}
        self.state = RouteState()
        first = self.choose_roles(self.goal(0), 1, gain_m=0.0, first=True)
        self.state = dataclasses.replace(self.state, roles=first.roles)
        self._head_pose = self._head_grasp_pose()
        homes = {a: park_position(self.scene, a) for a in ARM_NAMES}
        homes[first.roles.leader] = (*self._head_pose[:2, 3], self.tracking.free_height_m)
        self.cell = RoutingCell(self.scene, dataclasses.replace(p.cell, home_tcp=homes),
                                self.grasp)
        # The cell's constant geometry (bases, board, clips, S*) goes with the run, so a replay
        # or another tool can draw it without rebuilding the scene.
        self.recorder = (Recorder(p.record_rate_hz, context=RecordingContext.from_scene(self.scene))
                         if record else None)
        self.events: list[RouteEvent] = []
        #: Every clip-fixing run, in order: their transitions and traces.
        self.skill_runs: list = []
        self.motion = ArmMotion(self.cell, self.scene, self.grasp, p, z_entry_m=self.z_entry,
                                z_free_m=self.tracking.free_height_m, sample=self._sample)
        self.planner = ArmPlanner(self.motion, p)
        self.planner.set_parks(first.roles.leader)
        self.perceiver = Perceiver(self.cell, self.scene, self.z_entry, p.use_perception,
                                   p.features.kinematic_carry, sag=sag_model_for(layout.params))
        self._setup_s = time.perf_counter() - t0

    # The names the workbench and tests read.
    @property
    def roles(self) -> ArmRoles:
        """The arm in each role now."""
        return self.state.roles

    @property
    def node(self) -> str:
        """The node shown for the current tick."""
        return self.motion.node

    @property
    def models(self) -> dict:
        """Each arm's Pinocchio model."""
        return self.planner.models

    @property
    def park_q(self) -> dict:
        """Each arm's park joints (7,) [rad]."""
        return self.planner.park_q

    def run(self) -> RouteResult:
        """Route through every fixture, release, and score the result with the truth."""
        t0 = time.perf_counter() - self._setup_s
        finished = False
        self.sample(self.cell.state())
        try:
            self.grasp_head()
            for index in range(len(self.route_fixtures)):
                self.route_at(index)
                if self.progress is not None:
                    self.progress.update(1)
            fixture_loop.finish(self)
            finished = True
        except SimulationDiverged as exc:
            self.event("simulation_diverged", str(exc))
        finally:
            self.perceiver.close()
        return self._score(finished, time.perf_counter() - t0)

    def route_at(self, index: int) -> None:
        """Route fixture ``index``; first again any fixture behind it seen out of its seat.

        With ``reseat`` (:mod:`core.tasks.routing.maintenance`) a fixture seen out is routed
        again (recursively, as each is routed again at most once), then ``index`` is.
        """
        while (lost := fixture_loop.route_fixture(self, index, self.route_fixtures[index])) \
                is not None:
            self.route_at(lost)

    def _score(self, finished: bool, wall_s: float) -> RouteResult:
        """The run's result: the simulator's seat test and shape error, after the run."""
        truth = self.cell.state()
        planned = self.clips[:len(self.layout.fixtures)]
        clipped = tuple(c.state == "seated" for c in truth.clips[1:1 + len(planned)])
        believed = tuple(f.id in self.state.believed for f in self.layout.fixtures)
        return RouteResult(
            fixtures=len(self.layout.fixtures), clipped=clipped,
            success=finished and all(clipped),
            shape_error=shape_error(truth.cable_vertices[:, :2], self.layout.points),
            sim_time_s=truth.time_s, wall_time_s=wall_s, events=tuple(self.events),
            recording=(self.recorder.recording(events=self.events)
                       if self.recorder is not None else None),
            cable_xy=np.array(truth.cable_vertices[:, :2]),
            perception=self.perceiver.stats, believed_clipped=believed,
            seed=self.params.seed, features=self._applied_features())

    def _applied_features(self) -> tuple[str, ...]:
        """The additions this run had.

        ``beam_spans`` (and ``count_on_rod``, ``count_search``) only if the layout was planned
        on it, ``start_holder`` only if ``A0`` is a holder (one that would overhang the board
        is not built).
        """
        rod = self.layout.params.span_model in ROD_SPAN_MODELS
        applied = {"beam_spans": rod, "count_on_rod": rod and self.layout.params.count_on_rod,
                   "count_search": rod and self.layout.params.count_search,
                   "start_holder": self.assist.params == holder_clip(self.scene.clips[1].params)}
        return tuple(f for f in self.params.features.enabled() if applied.get(f, True))

    def grasp_head(self) -> None:
        """The leader comes down on the cable's head past the assistive fixture and grasps it."""
        self.status("setup")
        self.motion.node = "setup"
        leader = self.state.roles.leader
        here = self.cell.state().arm(leader).T_board_tcp
        above = self._head_pose.copy()
        above[2, 3] = here[2, 3]
        path = continuous_yaw(np.array([here, above, self._head_pose]))
        self.motion.move({leader: PoseTrajectory(path, self.params.speed)})
        self.motion.close_gripper(leader, support=True, cable_z_m=self.z_entry)
        self.event("setup", f"the {leader} arm leads: it holds the cable's head past the "
                            "assistive fixture")

    def track_leader(self, index: int) -> None:
        """Shape tracking of the leader alone toward fixture ``index`` (for stepping and tests)."""
        tracking.track_leader(self, self.goal(index))

    # ------------------------------------------------------------- shared pieces

    def goal(self, index: int) -> FixtureGoal:
        """The goal at fixture ``index`` of :attr:`clips`."""
        return fixture_goal(self.clips, self.assist, index, params=self.params,
                            shape=self.layout.points, cable_radius_m=self.cable.radius_m,
                            z_entry_m=self.z_entry)

    def choose_roles(self, goal: FixtureGoal, attempt: int, gain_m: float,
                     avoid: ArmRoles | None = None, first: bool = False) -> RoleChoice:
        """The roles at ``goal``: the shorter total reach to x'_1 and x'_2 (role_assignment).

        With ``avoid`` (roles whose follower found no path on the last attempt) the other
        assignment is taken whatever it costs. Without ``handover`` the roles never change
        after the ``first`` choice.
        """
        roles = self.state.roles
        if not first and not self.params.features.handover:
            return RoleChoice(roles, 0.0, 0.0, False)
        tail_side = goal.mouth[:2] - grasp_distance(goal, self.params, attempt) * goal.line_xy
        choice = choose_roles(self.bases_xy, goal.leader.x, tail_side, roles, gain_m)
        if avoid is not None and choice.roles == avoid:
            other = avoid.swapped
            choice = RoleChoice(other, choice.other_reach_m, choice.reach_m, other != roles)
        return choice

    def expected_grasp_xy(self, goal: FixtureGoal) -> np.ndarray:
        """Where the follower is expected to grasp at ``goal``, (2,) [m]."""
        return expected_grasp_xy(goal, self.params)

    def along_shape(self, T_from: np.ndarray, to_xy: np.ndarray, z_to: float,
                    tangent_to: np.ndarray, until_xy: np.ndarray | None = None) -> np.ndarray:
        """Leader poses along V* (:func:`core.tasks.routing.paths.along_shape`)."""
        return along_shape(self.layout.points, T_from, to_xy, z_to=z_to,
                           tangent_to=np.asarray(tangent_to, float), heights=self.heights,
                           until_xy=until_xy)

    def perceive(self) -> np.ndarray:
        """S_t (N, 3) [m] from the perceiver, with the head where the arms' kinematics put it."""
        return self.look()[0]

    def look(self) -> tuple[np.ndarray, str | None]:
        """:meth:`perceive`'s S_t and why the camera's look failed (None: it did not)."""
        leader = self.state.roles.leader
        holding = self.motion.holding(leader)
        head = self.cell.state().arm(leader).tcp_position if holding else self.state.laid_head
        held = [c.hold_world for c, f in zip(self.clips, self.route_fixtures, strict=True)
                if f.id in self.state.believed]
        supports = np.array([self.assist.hold_world, *held])
        shape, failure = self.perceiver.look(head, holding, supports)
        if failure is not None and (not self.events
                                    or self.events[-1].kind != "perception_carried"):
            self.event("perception_carried", f"the last S_t carried forward: {failure}")
        return shape, failure

    def grasp_target(self, index: int, attempt: int, T_board_tcp: np.ndarray) -> np.ndarray:
        """The follower's grasp pose for fixture ``index`` (a hook: tests inject misses here)."""
        del index, attempt
        return T_board_tcp

    def go_home(self, arm: str) -> None:
        """Plan ``arm`` to its park pose."""
        self.planner.go_home(arm, APPROACH_YAWS_RAD)

    def let_go_missed(self, arm: str, what: str) -> None:
        """After a missed grasp: say where S_t was, open, lift, raise GraspMissed."""
        shape = self.perceiver.shape
        detail = ""
        if shape is not None:
            offset = shape - self.cell.state().arm(arm).tcp_position
            nearest = offset[int(np.argmin(np.linalg.norm(offset, axis=1)))]
            detail = (": the nearest point of S_t lay "
                      f"{np.round(nearest * 1e3).astype(int).tolist()} mm from the TCP")
        self.motion.open(arm)
        self.motion.lift(arm, 0.04)
        raise GraspMissed(f"{self.state.fixture}: the {arm} arm's fingers closed on "
                                f"nothing at {what}{detail}")

    def sample(self, state: CellState) -> None:
        """Hand ``state`` to the recorder (if any) with the current node."""
        self._sample(state, self.motion.node)

    def _sample(self, state: CellState, node: str) -> None:
        if self.recorder is None:
            return
        data = self.cell.data
        fingers = {a: data.qpos[self.scene.arms[a].qpos_adr[7:]] for a in ARM_NAMES}
        self.recorder.sample(state, node, fingers)

    def event(self, kind: EventKind, detail: str) -> None:
        """Log an event at the cell's time, for the current fixture and attempt."""
        self.events.append(RouteEvent(self.cell.time_s, kind, self.state.fixture,
                                      self.state.attempt, detail))

    def status(self, text: str) -> None:
        """Report the current activity to the progress bar."""
        if self.progress is not None:
            where = f"{self.state.fixture} " if self.state.fixture else ""
            self.progress.set_postfix_str(f"{where}{text}, t = {self.cell.time_s:.1f} s")

    def _head_grasp_pose(self) -> np.ndarray:
        axis = start_axis(self.assist, self.layout)
        reach = head_grasp_distance(self.params, self.assist.params, self.scene.clips[1].params)
        head = self.assist.hold_world + reach * axis
        return SurfacePose(head[:2], 0.0, LEADER_EULER_RAD, axis[:2], self.z_entry).T_board_tcp


def route(layout: Layout, params: RouteParams | None = None, *, progress: Progress | None = None,
          record: bool = True, grasp: GraspModel | None = None) -> RouteResult:
    """Build the cell for ``layout`` and route the cable through it (see :class:`Router`)."""
    return Router(layout, params, grasp=grasp, progress=progress, record=record).run()


__all__ = ["PlanningError", "RouteResult", "RouteState", "Router", "route"]
