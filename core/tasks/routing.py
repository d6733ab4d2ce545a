"""The task planner: route a cable through every planned fixture (paper, "Skill-based planning").

The cell (:mod:`core.tasks.route_scene`): the planned fixtures plus an *assistive fixture*
``A0`` at the shape's start, as in the paper's experiment. The cable comes from off the board
(its tail lies on the table behind the start, a reserve of cable), passes through ``A0``,
which holds it on M_fixture, and its head lies a few centimetres past it, where the leader
grasps it at the start. Clips hold the cable across but let it slide along (a seated cable
sits in a slot, as in real cable clips), so as the leader carries the head from fixture to
fixture the cable is drawn through ``A0`` and the clips already fixed, and lies in taut chords
between them: the planner's model of the routed shape.

Roles: at each fixture the arms take the leader's and the follower's role by the least total
reach to the two grasps (:func:`core.tasks.role_assignment.choose_roles`, which never lets the
arms' paths over the board cross). When the roles change, the cable changes hands: the leader
lays the head down on the board past the previous support and parks, and the new leader picks
it up where it was held (:meth:`Router._hand_over`, :meth:`Router._pick_up_head`). A follower
that finds no path retries with the other roles.

For each fixture psi_i in order, the status (x_h, T, C, S_t) selects the skill
(:func:`select_skill`):

1. ``shape_tracking``: the leader carries the head along V* at d(M_free, M) and comes down at
   ``x'_1``, beyond psi_i on the line from the previous support through the point in front of
   the clip's mouth (so the taut cable passes the mouth on its open side); the follower plans a
   joint path (IK, RRT) to its pose at ``l_p`` from psi_i on the perceived cable V_t, tilted by
   eq. collision_plane, first above, then down at the cable;
2. ``grasp``: the follower closes on the cable; a miss is retried from a new observation;
3. ``clip_fixing``: both arms turn the grasped segment parallel to the clip in front of its
   mouth, then the contact-aware skill (stretch, establish contact, push in) runs on the cell
   through :class:`core.skills.cell_plant.CellPlant`;
4. ``release``: the follower opens and goes home.

A missed grasp, a skill Error or a planning failure is retried up to ``max_attempts`` times per
fixture, then reported and the next fixture is tried. After the planned fixtures the head is
routed through the assistive end fixture ``AE`` at the shape's end (``RouteParams.end_fixture``;
without it, the leader lays the head at the shape's end); then both arms are open.

S_t comes from the overhead RGB-D camera through
:class:`core.perception.cable_tracker.CableTracker`, heights measured from the depth image (the
grasps go to the perceived height); only if it raises PerceptionError are the simulator's
vertices used, and the fallback is logged.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Literal, Protocol

import mujoco
import numpy as np

from core.control.robot_model import ARM_DOF, RobotModel
from core.errors import (
    ParameterError,
    PerceptionError,
    PlanningError,
    SimulationDiverged,
)
from core.motion.collision import CollisionChecker
from core.motion.ik import IkSolver
from core.motion.pose_planner import PosePlanner
from core.motion.rrt import JointPlanner
from core.motion.tracking_poses import (
    LEADER_EULER_RAD,
    SurfacePose,
    TrackingParams,
    tracking_poses,
)
from core.perception.cable_tracker import CableTracker, TrackerParams
from core.perception.rgbd import render_rgbd
from core.planning.layout import Fixture, Layout
from core.shape.curve import arc_length
from core.sim.cell_state import ArmCommand, CellState
from core.sim.clip import ClipHandle
from core.sim.scene import ARM_NAMES, CAMERA, CAMERA_SIZE_PX, Scene
from core.skills.cell_plant import CellPlant
from core.skills.clip_fixing import ClipFixingParams, start_clip_fixing
from core.skills.interface import ArmCommands, Measurement
from core.skills.roles import ArmRoles, Role
from core.skills.runner import SkillRunner
from core.skills.task import ClipTask
from core.skills.triggers import ShapeInSeat
from core.tasks.events import EventKind, RouteEvent
from core.tasks.grasp import EqualityGrasp, GraspModel, fingertip_depth_m
from core.tasks.handover import head_grasp_indices, lay_down_point
from core.tasks.recording import Recorder, RouteRecording
from core.tasks.role_assignment import RoleChoice, choose_roles
from core.tasks.route_params import RouteParams
from core.tasks.route_scene import build_route_scene, start_axis
from core.tasks.routing_cell import RoutingCell
from core.tasks.shape_error import ShapeErrorResult, shape_error
from core.tasks.trajectory import PoseTrajectory

Skill = Literal["shape_tracking", "grasp", "clip_fixing", "release", "done"]
#: The leader's ``x'_1`` never comes closer to the mouth than this, in [m].
MIN_LEADER_DISTANCE_M = 0.035
#: Least distance of the follower's grasp from the previous support, in [m].
PREVIOUS_CLEARANCE_M = 0.045
#: Least height of the fingertips above the board, in [m].
ON_BOARD_CLEARANCE_M = 0.001
#: Farthest S_t's head end may lie from where the head was laid down and still be believed,
#: in [m]: a released cable springs back a little (41 mm measured at the demo's F2).
LAID_HEAD_TOLERANCE_M = 0.06
#: Least depth behind a clip's lip line at which S_t counts as seated, in [m]: the camera's
#: accuracy bound (mean <= 2 mm; 0.24 mm measured with depth, bench/perception_bench.py).
SEEN_SEATED_MARGIN_M = 0.002
#: How often S_t is perceived while the skill pushes in, for its seen-seat exit, in [s] of
#: simulated time (a render and a tracking, about 25 ms of wall time each).
SEAT_LOOK_S = 0.5
#: The board's geom: the only obstacle a grasp's fingertips may come down near.
BOARD_GEOM = "board"
#: IK solutions of the leader's pose at a fixture scored for the follower's room.
LEADER_POSTURES = 8
#: Where an arm parks: TCP distance in front of its base toward the board and height, in [m].
PARK_REACH_M = 0.3
PARK_HEIGHT_M = 0.3
#: Margin inside the board's edges within which the camera's S_t is taken, in [m].
BOARD_INSET_M = 0.012
#: Largest approach angle to a clip's axis that :func:`corner_clearance` allows for, [rad].
MAX_CORNER_ANGLE_RAD = math.radians(60.0)
#: How far the arms rise to carry the grasped segment over a clip in :meth:`Router._align`,
#: in [m]: the clip stands 4 mm above its entry; the rest is the cable's radius and sag.
ALIGN_OVER_M = 0.03
#: Rounds and duration of each of :meth:`Router._relax` before clip fixing, in [-] and [s].
#: After an align over the clip the grasps pulled with 21 N; three rounds left the leader's TCP
#: 2.9 mm under the entry height, five 1.1 mm (the one-fixture demo cell, measured).
RELAX_ROUNDS = 5
RELAX_S = 0.15
#: Turns of the follower's approach about its tool z tried in order, in [rad] (each also with
#: the half turn): a parallel gripper takes the cable a little askew as well as square.
APPROACH_YAWS_RAD = (0.0, math.radians(20.0), math.radians(-20.0), math.radians(40.0),
                     math.radians(-40.0))


@dataclass(frozen=True)
class RouteResult:
    """The outcome of :meth:`Router.run`.

    Attributes:
        fixtures: Number of planned fixtures.
        clipped: Per planned fixture, whether the cable is seated in it at the end.
        success: Every fixture clipped and the run finished.
        shape_error: Final cable (after release) against the desired shape.
        sim_time_s: Simulated time of the run, in [s].
        wall_time_s: Wall time of the run, setup included, in [s].
        events: What happened, in order.
        recording: The sampled run, if one was kept.
        cable_xy: The cable's vertices at the end, board plane, in [m].  # (V, 2)
    """

    fixtures: int
    clipped: tuple[bool, ...]
    success: bool
    shape_error: ShapeErrorResult
    sim_time_s: float
    wall_time_s: float
    events: tuple[RouteEvent, ...]
    recording: RouteRecording | None = None
    cable_xy: np.ndarray | None = None

    @property
    def real_time_factor(self) -> float:
        """Simulated over wall time."""
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0.0 else math.nan

    def to_dict(self) -> dict:
        """The ``clipwright route`` JSON document."""
        return {
            "fixtures": self.fixtures,
            "clipped": list(self.clipped),
            "success": self.success,
            "shape_error": self.shape_error.to_dict(),
            "sim_time": round(self.sim_time_s, 4),
            "wall_time": round(self.wall_time_s, 3),
            "events": [e.to_dict() for e in self.events],
        }


class Progress(Protocol):
    """Where a run reports progress (a tqdm bar fits)."""

    def update(self, n: int = 1) -> object:
        """``n`` more fixtures done."""

    def set_postfix_str(self, s: str) -> object:
        """The current activity."""


def select_skill(head_at_pose: bool, follower_at_pose: bool, follower_holding: bool,
                 fixed: bool) -> Skill:
    """The skill the status calls for at the current fixture (paper, "Skill-based planning").

    Shape tracking until both robots are at their poses near psi_i, then the follower grasps,
    then clip fixing (which itself runs on T and C), then the follower releases.

    Args:
        head_at_pose: x_h is at the leader's pose near psi_i.
        follower_at_pose: The follower is at its grasp pose on S_t.
        follower_holding: The follower's gripper holds the cable.
        fixed: The clip-fixing skill ended in Success at this fixture.
    """
    if fixed:
        return "release" if follower_holding else "done"
    if follower_holding:
        return "clip_fixing"
    if head_at_pose and follower_at_pose:
        return "grasp"
    return "shape_tracking"


class GraspMissed(Exception):
    """Internal: the follower's fingers closed on nothing (handled by a retry)."""


class _ClipFailed(Exception):
    """Internal: the clip-fixing skill ended in Error (handled by a retry)."""


class Router:
    """Routes the cable through a layout's fixtures on a simulated cell (module docstring).

    Args:
        layout: The planned fixtures (routing order = layout order).
        params: Run options.
        grasp: How the arms hold the cable (default :class:`EqualityGrasp`, a simplification;
            :class:`FingerGrasp` is real finger contact).
        progress: Where to report progress, e.g. a tqdm bar.
        record: Keep a recording of the run.
    """

    def __init__(
        self,
        layout: Layout,
        params: RouteParams | None = None,
        grasp: GraspModel | None = None,
        progress: Progress | None = None,
        record: bool = True,
    ) -> None:
        t0 = time.perf_counter()
        self.layout = layout
        self.params = params or RouteParams()
        self.grasp = grasp or EqualityGrasp()
        self.progress = progress
        if not layout.fixtures:
            raise ParameterError("the layout has no fixtures to route through")
        self.scene, self.cable = build_route_scene(layout, self.params)
        self.grasp.prepare(self.scene)
        #: How far the fingers reach below the TCP, in [m].
        self.fingertip_m = max(fingertip_depth_m(self.scene, a) for a in ARM_NAMES)
        self.assist = self.scene.clips[0]
        #: The clips routed through in order: the planned ones, then the end fixture's.
        self.clips = self.scene.clips[1:]
        #: The fixtures of ``clips``.
        self.route_fixtures = self.scene.layout.fixtures[1:]
        self.z_entry = float(self.assist.entry_world[2])
        self.tracking = TrackingParams(
            leader_distance_m=self.params.leader_distance_m,
            grasp_distance_m=self.params.grasp_distance_m,
            fixture_height_m=self.z_entry,
            free_height_m=self.z_entry + self.params.free_height_m,
            max_tilt_rad=self.params.max_tilt_rad,
        )
        self.bases_xy = {a: self.scene.arms[a].T_board_base[:2, 3].copy() for a in ARM_NAMES}
        #: The arm in each role now; a handover swaps them (see _hand_over).
        self.roles = ArmRoles()
        # The arm with the shorter reach to the first fixture's head side leads from the start.
        self.roles = self._choose_roles(self._goal(0), 1, gain_m=0.0).roles
        head = self._head_grasp_pose()
        # The leader starts above the head (its home yaw is the cell's), then comes down on it;
        # the other arm waits at its park pose.
        homes = {a: _park_position(self.scene, a) for a in ARM_NAMES}
        homes[self.roles.leader] = (*head[:2, 3], self.tracking.free_height_m)
        self._head_pose = head
        self.cell = RoutingCell(self.scene, dataclasses.replace(self.params.cell, home_tcp=homes),
                                self.grasp)
        self.models = {a: RobotModel(self.scene.arms[a].T_board_base) for a in ARM_NAMES}
        self.ik = {a: IkSolver(self.models[a]) for a in ARM_NAMES}
        self.park_q = {a: self._park_joints(a) for a in ARM_NAMES}
        self.recorder = Recorder(self.params.record_rate_hz) if record else None
        self.events: list[RouteEvent] = []
        #: Every clip-fixing run, in order: their transitions and traces.
        self.skill_runs: list[SkillRunner] = []
        self.node = "setup"
        self._fixture: str | None = None
        self._attempt = 0
        self._renderer: mujoco.Renderer | None = None
        self._tracker: CableTracker | None = None
        self._shape: np.ndarray | None = None
        #: Where the head was last laid down (3,) [m]; None before the first handover.
        self._laid_head: np.ndarray | None = None
        #: Height of the held cable above each arm's TCP, as perceived at the grasp, in [m].
        self._held_dz = dict.fromkeys(ARM_NAMES, 0.0)
        self._grasp_cable_z = self.z_entry
        self._setup_s = time.perf_counter() - t0

    # ---------------------------------------------------------------- the run

    def run(self) -> RouteResult:
        """Route through every fixture, release, and measure the result."""
        t0 = time.perf_counter() - self._setup_s
        finished = False
        self._sample(self.cell.state())
        try:
            self.grasp_head()
            for index, fixture in enumerate(self.route_fixtures):
                self._route_fixture(index, fixture)
                if self.progress is not None:
                    self.progress.update(1)
            self._finish()
            finished = True
        except SimulationDiverged as exc:
            self._event("simulation_diverged", str(exc))
        finally:
            if self._renderer is not None:
                self._renderer.close()
        state = self.cell.state()
        clipped = tuple(c.state == "seated" for c in state.clips[1:1 + len(self.layout.fixtures)])
        error = shape_error(state.cable_vertices[:, :2], self.layout.points)
        return RouteResult(
            fixtures=len(self.layout.fixtures),
            clipped=clipped,
            success=finished and all(clipped),
            shape_error=error,
            sim_time_s=state.time_s,
            wall_time_s=time.perf_counter() - t0,
            events=tuple(self.events),
            recording=self.recorder.recording() if self.recorder is not None else None,
            cable_xy=np.array(state.cable_vertices[:, :2]),
        )

    def grasp_head(self) -> None:
        """The leader comes down on the cable's head past the assistive fixture and grasps it."""
        self._status("setup")
        self.node = "setup"
        leader = self.roles.leader
        here = self.cell.state().arm(leader).T_board_tcp
        above = self._head_pose.copy()
        above[2, 3] = here[2, 3]
        self._move({leader: PoseTrajectory(_continuous_yaw(np.array([here, above,
                                                                     self._head_pose])),
                                           self.params.speed)})
        self._close_gripper(leader, support=True, cable_z_m=self.z_entry)
        self._event("setup", f"the {leader} arm leads: it holds the cable's head past the "
                             "assistive fixture")

    def _route_fixture(self, index: int, fixture: Fixture) -> None:
        self._fixture = fixture.id
        p = self.params
        # Roles whose follower found no path here: the next attempt tries the other ones.
        unplannable: ArmRoles | None = None
        for attempt in range(1, p.max_attempts + 1):
            self._attempt = attempt
            try:
                self._attempt_fixture(index, attempt, unplannable)
                self._event("clipped", f"{fixture.id}: the clip-fixing skill succeeded")
                break
            except GraspMissed as exc:
                self._event("grasp_missed", str(exc))
            except _ClipFailed as exc:
                self._event("clip_error", str(exc))
                self._recover()
                # The skill's exit (contact lost) can miss a cable that did pass the lips.
                if self._sees_seated(self.clips[index]):
                    self._event("clipped", f"{fixture.id}: S_t runs through the clip's seat "
                                           "after the skill's Error")
                    break
                continue
            except PlanningError as exc:
                self._event("planning_failed", str(exc))
                unplannable = self.roles
            self._recover()
        else:
            self._event("fixture_failed", f"{fixture.id}: given up after {p.max_attempts} attempts")
        self._fixture, self._attempt = None, 0

    def _attempt_fixture(self, index: int, attempt: int,
                         unplannable: ArmRoles | None = None) -> None:
        """One pass of the skill selection loop at fixture ``index``.

        First the roles: if the other arm is the better leader here (or the present roles
        found no path on the last attempt), the cable is handed over.
        """
        goal = self._goal(index)
        choice = self._choose_roles(goal, attempt, gain_m=self.params.handover_gain_m,
                                    avoid=unplannable)
        if choice.handover:
            self._hand_over(goal, choice)
        if not self.grasp.holding(self.cell, self.roles.leader):
            self._pick_up_head(goal)
        follower = self.roles.follower
        head_at = follower_at = holding = fixed = False
        while True:
            skill = select_skill(head_at, follower_at, holding, fixed)
            self._event("skill", f"{self._fixture}: {skill}")
            if skill == "shape_tracking":
                self._track_leader(goal)
                head_at = True
                self._move_follower_to_grasp(index, goal, attempt)
                follower_at = True
            elif skill == "grasp":
                if not self._close_gripper(follower, cable_z_m=self._grasp_cable_z):
                    self._let_go_missed(follower, "the follower")
                holding = True
            elif skill == "clip_fixing":
                self._align(goal)
                self._relax(goal)
                fixed = self._fix_clip(goal)
                if not fixed:
                    raise _ClipFailed(f"{self._fixture}: the clip-fixing skill ended in Error"
                                      f"{_why(self.skill_runs[-1])}")
            elif skill == "release":
                self._release_tension(follower)
                holding = False
                self._event("released", f"{self._fixture}: the follower let go")
                try:
                    self._go_home(follower)
                except PlanningError as exc:
                    # The cable is clipped: a follower that cannot get home past the leader's
                    # arm waits above the clip and plans from there for the next fixture.
                    self._event("planning_failed", f"follower home (stays above): {exc}")
            else:
                return

    def _recover(self) -> None:
        """After a failed attempt: the follower lets go and goes home, the leader goes up.

        A leader that holds nothing (a missed pick up) goes home too.
        """
        self._status("recover")
        follower = self.roles.follower
        self._release_tension(follower)
        try:
            self._go_home(follower)
        except PlanningError as exc:
            self._event("planning_failed", f"follower home: {exc}")
        leader = self.roles.leader
        if self.grasp.holding(self.cell, leader):
            self._lift(leader, 0.0, to_height=self.tracking.free_height_m)
            return
        # An empty-handed leader (its pick up missed) parks: low over the head it hides the
        # head from the camera (measured: no cable pixel in view).
        self._lift(leader, 0.04)
        try:
            self._go_home(leader)
        except PlanningError as exc:
            self._event("planning_failed", f"leader home: {exc}")

    def _sees_seated(self, clip: ClipHandle) -> bool:
        """Whether S_t (the camera's, or the fallback's) runs through ``clip``'s seat.

        The seat test of :meth:`ClipHandle.state`, on S_t: the cable's centre line crosses the
        clip's middle plane behind the lips and inside the slot, which the camera's depth
        tells from a cable lying on the clip or in front of its mouth. The crossing must lie
        ``SEEN_SEATED_MARGIN_M`` behind the lip line, the camera's accuracy (a seated cable
        rests 3.5 mm or more behind it; one pressed on the lips lies 3.5 mm in front).
        """
        return clip.state(self.cell.model, self.cell.data, self.perceive(),
                          behind_m=SEEN_SEATED_MARGIN_M) == "seated"

    def _finish(self) -> None:
        """The leader lets go of the head; the cable settles.

        With the end fixture seated the head is held there and the leader only opens; else it
        lays the head at the shape's end first.
        """
        leader = self.roles.leader
        has_end = len(self.clips) > len(self.layout.fixtures)
        if has_end and self.cell.state().clips[-1].state == "seated":
            self._open(leader)
            self._lift(leader, 0.05)
            self._event("released", "the leader let go of the head past the end fixture")
            self.node = "done"
            self._idle(self.params.settle_s)
            return
        self.node = "shape_tracking"
        self._status("laying the end")
        end = self.layout.points[-1]
        tangent = self.layout.points[-1] - self.layout.points[-2]
        here = self.cell.state().arm(leader).T_board_tcp
        path = self._along_shape(here, end, self._entry_tcp_z(leader), np.asarray(tangent, float))
        self._move({leader: PoseTrajectory(path, self.params.speed)})
        self._open(leader)
        self._lift(leader, 0.05)
        self._event("released", "the leader let go of the head at the shape's end")
        self.node = "done"
        self._idle(self.params.settle_s)

    # --------------------------------------------------------------- geometry

    @dataclass(frozen=True)
    class _Goal:
        """Where the arms go for one fixture (board frame, [m])."""

        clip: ClipHandle
        previous_xy: np.ndarray  # (2,) the previous support
        mouth: np.ndarray  # (3,) in front of the clip's entry along u
        axis_xy: np.ndarray  # (2,) the clip's axis, oriented tail to head
        line_xy: np.ndarray  # (2,) unit direction from the previous support through the mouth
        reach_m: float  # distance of the leader's x'_1 from the mouth
        leader: SurfacePose

    def _goal(self, index: int) -> Router._Goal:
        clip = self.clips[index]
        previous = self.assist if index == 0 else self.clips[index - 1]
        previous_xy = previous.hold_world[:2]
        gap = (clip.params.lip_radius_m + self.cable.radius_m + self.params.standoff_m
               + corner_clearance(clip, previous_xy))
        mouth = clip.entry_world + gap * clip.opening_world
        line = mouth[:2] - previous_xy
        line /= np.linalg.norm(line)
        axis = clip.axis_world[:2]
        if axis @ line < 0.0:
            axis = -axis
        # The leader stays short of the next fixture, whose clip its fingers would hit.
        reach = self.params.leader_distance_m
        if index + 1 < len(self.clips):
            spacing = float(np.linalg.norm(self.clips[index + 1].entry_world[:2] - mouth[:2]))
            reach = max(min(reach, 0.45 * spacing), MIN_LEADER_DISTANCE_M)
        x1 = mouth[:2] + reach * line
        leader = SurfacePose(x1, 0.0, LEADER_EULER_RAD, line, self.z_entry)
        return Router._Goal(clip, previous_xy, mouth, axis, line, reach, leader)

    def _grasp_distance(self, goal: Router._Goal, attempt: int) -> float:
        """The follower's l_p from psi_i at ``attempt``, in [m].

        Later attempts grasp a little farther from the clip (a new pose to plan for), but never
        onto the previous support's clip.
        """
        l_p = self.params.grasp_distance_m + 0.02 * (attempt - 1)
        room = float(np.linalg.norm(goal.mouth[:2] - goal.previous_xy)) - PREVIOUS_CLEARANCE_M
        return max(min(l_p, room), MIN_LEADER_DISTANCE_M)

    def _expected_grasp_xy(self, goal: Router._Goal) -> np.ndarray:
        """Where the follower is expected to grasp, l_p before the mouth on its line, (2,) [m]."""
        return goal.mouth[:2] - self._grasp_distance(goal, 1) * goal.line_xy

    def _choose_roles(self, goal: Router._Goal, attempt: int, gain_m: float,
                      avoid: ArmRoles | None = None) -> RoleChoice:
        """The roles at ``goal``: the shorter total reach to x'_1 and x'_2 (role_assignment).

        With ``avoid`` (roles whose follower found no path on the last attempt) the other
        assignment is taken whatever it costs.
        """
        tail_side = goal.mouth[:2] - self._grasp_distance(goal, attempt) * goal.line_xy
        choice = choose_roles(self.bases_xy, goal.leader.x, tail_side, self.roles, gain_m)
        if avoid is not None and choice.roles == avoid:
            other = avoid.swapped
            choice = RoleChoice(other, choice.other_reach_m, choice.reach_m, other != self.roles)
        return choice

    def _head_grasp_pose(self) -> np.ndarray:
        axis = start_axis(self.assist, self.layout)
        head = self.assist.hold_world + self.params.head_grasp_m * axis
        return SurfacePose(head[:2], 0.0, LEADER_EULER_RAD, axis[:2], self.z_entry).T_board_tcp

    def _along_shape(self, T_from: np.ndarray, to_xy: np.ndarray, z_to: float,
                     tangent_to: np.ndarray, until_xy: np.ndarray | None = None) -> np.ndarray:
        """Leader poses along V* at M_free to above ``to_xy``, then down to ``z_to``.

        The climb to M_free is a ramp of slope ``climb_slope`` along the shape, not a lift on
        the spot: lifting the head steeply next to a clip would drag the cable through the
        clip's slot around a sharp kink. With ``until_xy`` the walk along V* ends at the
        shape's point nearest it, and the head goes straight from there to above ``to_xy``.
        """
        shape = self.layout.points
        arc = arc_length(shape)

        def arc_nearest(xy: np.ndarray) -> float:
            return float(arc[int(np.argmin(np.linalg.norm(shape - xy, axis=1)))])

        s_from = arc_nearest(T_from[:2, 3])
        s_to = arc_nearest(to_xy)
        if until_xy is not None:
            s_to = min(s_to, arc_nearest(until_xy))
        z_free = self.tracking.free_height_m
        z0 = float(T_from[2, 3])
        slope = self.params.climb_slope
        poses = [T_from]
        travelled = 0.0
        last = T_from[:2, 3]
        if s_to > s_from:
            tangents = np.gradient(shape, axis=0)
            for s in np.arange(s_from, s_to, 0.01)[1:]:
                k = int(np.searchsorted(arc, s))
                travelled += float(np.linalg.norm(shape[k] - last))
                last = shape[k]
                z = min(z_free, z0 + slope * travelled)
                poses.append(SurfacePose(shape[k], z - self.z_entry, LEADER_EULER_RAD,
                                         _unit(tangents[k]), self.z_entry).T_board_tcp)
        travelled += float(np.linalg.norm(np.asarray(to_xy) - last))
        z_above = max(min(z_free, z0 + slope * travelled), z_to)
        above = SurfacePose(to_xy, z_above - self.z_entry, LEADER_EULER_RAD, _unit(tangent_to),
                            self.z_entry)
        poses.append(above.T_board_tcp)
        down = dataclasses.replace(above, z_d=z_to - self.z_entry)
        poses.append(down.T_board_tcp)
        return _continuous_yaw(np.array(poses))

    # ------------------------------------------------------------------ skills

    def track_leader(self, index: int) -> None:
        """Shape tracking of the leader alone toward fixture ``index`` (for stepping and tests)."""
        self._track_leader(self._goal(index))

    def _track_leader(self, goal: Router._Goal) -> None:
        """Shape tracking, leader: carry the head along V* and come down beyond psi_i.

        The head follows V* only until the follower's grasp point (l_p before the mouth), then
        goes straight over the mouth to x'_1, so the cable from the previous support comes down
        on the line through the mouth. Carried along V* over psi_i, at a trough after a crest,
        the cable came down on top of the clip and slid off behind it (sine_two's F2,
        measured). It still came down across the clip with this (it leaves the previous clip
        along that clip's axis and bows inside the chord); :meth:`_align` carries it over.
        """
        self.node = "shape_tracking"
        self._status("shape tracking: leader")
        leader = self.roles.leader
        state = self.cell.state().arm(leader)
        grasp_xy = self._expected_grasp_xy(goal)
        path = self._along_shape(state.T_board_tcp, goal.leader.x, self._entry_tcp_z(leader),
                                 goal.line_xy, until_xy=grasp_xy)
        self._check_reach(leader, path)
        q_end = self._leader_posture(goal, path[-1])
        postures = None
        if q_end is not None:
            # The elbow swings to the chosen posture in step with the path.
            blend = np.linspace(0.0, 1.0, len(path))[:, None]
            postures = {leader: (1.0 - blend) * state.q + blend * q_end}
        self._move({leader: PoseTrajectory(path, self.params.speed)}, postures=postures)

    def _leader_posture(self, goal: Router._Goal, T_end: np.ndarray) -> np.ndarray | None:
        """The leader's joints (7,) [rad] at ``T_end`` that leave the follower the most room.

        The Cartesian impedance leaves the leader's elbow to its posture term. At the demo's
        F4 the posture nearest home put the leader's forearm where the follower's wrist must
        come down (0 of 35 follower IK goals free), while other postures of the same TCP pose
        left all 35 free (measured). Each of the leader's IK solutions at ``T_end`` is scored
        by the follower's collision-free IK goals above its expected grasp (``l_p`` before the
        mouth); the best, nearest the present joints among equals, is taken. None if the
        leader has no IK solution there (its move then keeps the home posture).
        """
        leader, follower = self.roles.leader, self.roles.follower
        q_now = self.cell.state().arm(leader).q
        candidates = self.ik[leader].solutions(T_end, q_ref=q_now,
                                               max_solutions=LEADER_POSTURES)
        if not candidates:
            return None
        x2 = self._expected_grasp_xy(goal)
        above = SurfacePose(x2, self.params.free_height_m, LEADER_EULER_RAD, goal.line_xy,
                            self.z_entry).T_board_tcp
        goals = [r.q for yaw in APPROACH_YAWS_RAD[:3] for turn in (0.0, math.pi)
                 for r in self.ik[follower].solutions(above @ _turn_z(yaw + turn),
                                                      q_ref=self.park_q[follower],
                                                      max_solutions=2)]
        checker = CollisionChecker(self.cell.model, self.scene.arms[follower],
                                   clearance_m=self.params.clearance_m)
        qpos = self.cell.data.qpos.copy()
        adr = self.scene.arms[leader].qpos_adr[:ARM_DOF]
        best, best_key = None, None
        for candidate in candidates:
            qpos[adr] = candidate.q
            checker.sync(qpos)
            free = sum(checker.is_free(q) for q in goals)
            key = (-free, float(np.linalg.norm(candidate.q - q_now)))
            if best_key is None or key < best_key:
                best, best_key = candidate.q, key
        return np.array(best)

    def _move_follower_to_grasp(self, index: int, goal: Router._Goal, attempt: int) -> None:
        """Shape tracking, follower: plan to its pose on S_t at l_p from psi_i, then descend."""
        self._status("shape tracking: follower")
        observed = self.perceive()
        desired = np.array([goal.previous_xy, goal.mouth[:2],
                            goal.mouth[:2] + 2.0 * goal.reach_m * goal.line_xy])
        l_p = self._grasp_distance(goal, attempt)
        tracking = dataclasses.replace(self.tracking, grasp_distance_m=l_p,
                                       leader_distance_m=goal.reach_m)
        supports = np.array([goal.previous_xy, goal.mouth[:2]])
        above = tracking_poses(desired, observed[:, :2], supports, 1, params=tracking,
                               phase="moving")
        at = tracking_poses(desired, observed[:, :2], supports, 1, params=tracking,
                            phase="at_fixture")
        grasp = at.follower.T_board_tcp
        nearest = int(np.argmin(np.linalg.norm(observed[:, :2] - grasp[:2, 3], axis=1)))
        self._grasp_cable_z = float(observed[nearest, 2])
        grasp[2, 3] = self._grasp_z(self._grasp_cable_z)
        target = self.grasp_target(index, attempt, grasp)
        approach = above.follower.T_board_tcp
        approach[:2, 3] = target[:2, 3]
        self._come_down("follower", approach, target)

    def _come_down(self, role: Role, approach: np.ndarray, target: np.ndarray,
                   wrist_turns_rad: tuple[float, float] | None = None) -> None:
        """Plan the arm in ``role`` to ``approach`` (turned as it must be), then descend.

        ``wrist_turns_rad``: the turns the arm makes after it grasps (:meth:`_plan_and_move`).
        """
        arm = self.roles.arm(role)
        reached = self._plan_and_move(arm, approach, APPROACH_YAWS_RAD, descend_to=target,
                                      wrist_turns_rad=wrist_turns_rad)
        # Down at the cable with the approach's turn (the planner may have chosen another).
        down = reached.copy()
        down[:3, 3] = target[:3, 3]
        self._check_reach(arm, np.array([down]))
        self._move({arm: PoseTrajectory(
            np.array([self.cell.state().arm(arm).T_board_tcp, down]), self.params.speed)})

    def grasp_target(self, index: int, attempt: int, T_board_tcp: np.ndarray) -> np.ndarray:
        """The follower's grasp pose for fixture ``index`` (a hook: tests inject misses here)."""
        del index, attempt
        return T_board_tcp

    def _hand_over(self, goal: Router._Goal, choice: RoleChoice) -> None:
        """The leader lays the head down on the board past the previous support and parks.

        Then the arms swap roles, and the new leader picks the head up
        (:meth:`_pick_up_head`). One arm at a time works at the cable: a handover from hand
        to hand would bring both hands within a few centimetres on the short chord past the
        support, and the arm that takes there reaches across the other (measured at the
        demo's F2: every IK goal of the taking arm collided with the giving one).
        """
        self.node = "handover"
        self._status("handover: lay down")
        giver = self.roles.leader
        if not self.grasp.holding(self.cell, giver):
            # The head already lies on the board (a pick up missed): only the roles change.
            self.roles = choice.roles
            self._event("handover", f"{self._fixture}: the {self.roles.leader} arm leads (the "
                                    "head lies on the board)")
            return
        down_at, along = self._lay_down_point(goal)
        here = self.cell.state().arm(giver).T_board_tcp
        path = self._along_shape(here, down_at, self._on_board_z(), along)
        self._check_reach(giver, path)
        self._move({giver: PoseTrajectory(path, self.params.speed)})
        self._open(giver)
        self._laid_head = self.cell.state().arm(giver).tcp_position.copy()
        self._lift(giver, 0.0, to_height=self.tracking.free_height_m)
        self.roles = choice.roles
        laid_mm = np.round(self._laid_head[:2] * 1e3).astype(int).tolist()
        self._event("handover", f"{self._fixture}: the {giver} arm laid the head down at "
                                f"{laid_mm} mm; the {self.roles.leader} arm leads (total reach "
                                f"{choice.reach_m:.2f} m against {choice.other_reach_m:.2f} m)")
        try:
            self._go_home(giver)
        except PlanningError as exc:
            self._event("planning_failed", f"{giver} home after the handover (stays above): "
                                           f"{exc}")

    def _lay_down_point(self, goal: Router._Goal) -> tuple[np.ndarray, np.ndarray]:
        """Where the head is laid down and its direction (:func:`handover.lay_down_point`)."""
        index = self.clips.index(goal.clip)
        previous = self.assist if index == 0 else self.clips[index - 1]
        others = np.array([c.entry_world[:2] for c in self.scene.clips if c is not previous])
        return lay_down_point(goal.previous_xy, previous.axis_world[:2], goal.mouth[:2], others,
                              board=self.scene.board, reach_m=self.params.handover_reach_m)

    def _pick_up_head(self, goal: Router._Goal) -> None:
        """The leader, empty-handed, picks the head up where S_t ends, as it was held.

        The grasp point is S_t's point ``HEAD_MARGIN_M`` from its head end, where every leader
        holds the cable, or further in if the head sprang off the board
        (:func:`handover.head_grasp_index`; where the arm cannot come down there, the
        points further in of :func:`handover.head_grasp_indices`). A head end farther than
        ``LAID_HEAD_TOLERANCE_M`` from where the head was laid down is not believed (an arm
        hides the head): the simulator's vertices are used and the fallback is logged. The
        grasp height is the perceived one. Of the two half turns of the grasp, the one whose
        wrist has room for the turns of the carry to ``goal`` (:meth:`_carry_turns`) is
        preferred: holding, it cannot turn half a turn (drawn_wave's F2 leader took the head
        with joint 7 58 deg from its stop and jammed there, measured).

        Raises:
            PlanningError: No path to above the head.
            GraspMissed: The fingers closed on nothing.
        """
        self.node = "grasp"
        self._status("pick up the head")
        leader = self.roles.leader
        observed = self.perceive()
        laid = self._laid_head
        if laid is None:  # never laid down by the router: the head is the end of S_t
            laid = observed[-1]
        gap = float(np.linalg.norm(observed[-1, :2] - laid[:2]))
        if gap > LAID_HEAD_TOLERANCE_M:
            self._event("perception_fallback", f"simulator vertices used: S_t's head end lies "
                                               f"{gap * 1e3:.0f} mm from the laid head")
            observed = np.array(self.cell.state().cable_vertices)
        errors = []
        for k in head_grasp_indices(observed, self.scene.board):
            tangent = observed[k + 1, :2] - observed[k - 1, :2]
            z = self._grasp_z(observed[k, 2])
            target = SurfacePose(observed[k, :2], z - self.z_entry, LEADER_EULER_RAD,
                                 _unit(tangent), self.z_entry).T_board_tcp
            approach = target.copy()
            approach[2, 3] = self.tracking.free_height_m
            try:
                self._come_down("leader", approach, target, self._carry_turns(goal, target))
                break
            except PlanningError as exc:
                errors.append(str(exc))
        else:
            raise PlanningError(f"no pick up of the head at {len(errors)} points: "
                                + " | ".join(errors))
        if not self._close_gripper(leader, cable_z_m=float(observed[k, 2])):
            self._let_go_missed(leader, "the head")
        self._event("setup", f"{self._fixture}: the {leader} arm holds the head again")

    def _carry_turns(self, goal: Router._Goal, T_grasp: np.ndarray) -> tuple[float, float]:
        """The least and most the leader turns about its tool z from ``T_grasp`` to ``goal``.

        The carry of :meth:`_track_leader` and the turn of :meth:`_align` to the clip's axis,
        relative to the grasp pose (4, 4), in [rad].
        """
        carry = self._along_shape(T_grasp, goal.leader.x, self.z_entry, goal.line_xy,
                                  until_xy=self._expected_grasp_xy(goal))
        aligned = SurfacePose(goal.leader.x, 0.0, LEADER_EULER_RAD, goal.axis_xy,
                              self.z_entry).T_board_tcp
        poses = _continuous_yaw(np.vstack([carry, aligned[None]]))
        steps = [_tool_turn(a, b) for a, b in zip(poses[:-1], poses[1:])]
        turns = np.cumsum([0.0, *steps])
        return float(turns.min()), float(turns.max())

    def _on_board_z(self) -> float:
        """The lowest TCP height: the fingertips ``ON_BOARD_CLEARANCE_M`` above the board, [m]."""
        return self.fingertip_m + ON_BOARD_CLEARANCE_M

    def _grasp_z(self, z_cable: float) -> float:
        """The TCP height to grasp a cable whose centre line is at ``z_cable``, in [m].

        The TCP goes to the cable's perceived height (with depth; the entry plane without),
        never so low that the fingertips, which reach below it, touch the board (a cable
        lying on the board is then still between the fingers).
        """
        return float(np.clip(z_cable, self._on_board_z(), self.tracking.free_height_m))

    def _align(self, goal: Router._Goal) -> None:
        """Turn the grasped segment parallel to the clip, in front of its mouth.

        A grasp behind the mouth's line (the cable came in from behind the clip, at a bend)
        crosses it over the clip: both arms rise ``ALIGN_OVER_M``, move, and come down in
        front, as shape tracking moves at M_free and descends at a fixture. Moved across at
        the entry height, the taut segment swept into the clip and wrapped behind it
        (sine_two's F2: the follower came 83 mm forward, and the cable between the grasps ended
        13 mm behind the lip line, measured), where the skill's push never met it.
        """
        self.node = "align"
        self._status("align")
        state = self.cell.state()
        moves = {}
        # Keep the distance between the grasps (the cable between them), split as it is now.
        reaches = {a: float(np.linalg.norm(state.arm(a).tcp_position[:2] - goal.mouth[:2]))
                   for a in ARM_NAMES}
        leader, follower = self.roles.leader, self.roles.follower
        separation = float(np.linalg.norm(state.arm(leader).tcp_position[:2]
                                          - state.arm(follower).tcp_position[:2]))
        scale = separation / sum(reaches.values())
        for arm, sign in ((leader, 1.0), (follower, -1.0)):
            T = state.arm(arm).T_board_tcp
            reach = reaches[arm] * scale
            x = goal.mouth[:2] + sign * reach * goal.axis_xy
            w = LEADER_EULER_RAD
            if arm == follower:
                # Keep the follower's tilt about its finger axis.
                tilt = math.asin(float(np.clip(-T[:3, 2] @ np.r_[_unit(T[:2, 0]), 0.0], -1, 1)))
                w = (math.pi, tilt, 0.0)
            pose = SurfacePose(x, self._entry_tcp_z(arm) - self.z_entry, w, goal.axis_xy,
                               self.z_entry).T_board_tcp
            moves[arm] = _continuous_yaw(np.array([T, pose]))
        u = goal.clip.opening_world[:2]
        crosses = any(float((state.arm(a).tcp_position[:2] - goal.mouth[:2]) @ u) < 0.0
                      for a in ARM_NAMES)
        if not crosses:
            self._move_together(moves)
            return
        over = {}
        for arm, (start, end) in moves.items():
            up, above = start.copy(), end.copy()
            up[2, 3] = above[2, 3] = max(start[2, 3], end[2, 3]) + ALIGN_OVER_M
            over[arm] = (up, above)
        self._move_together({a: np.array([moves[a][0], over[a][0]]) for a in moves})
        self._move_together({a: np.array(over[a]) for a in moves})
        self._move_together({a: np.array([over[a][1], moves[a][1]]) for a in moves})

    def _move_together(self, paths: dict[str, np.ndarray]) -> None:
        """Move the arms along their pose paths (arm -> (K, 4, 4)) in the same time."""
        duration = max(PoseTrajectory(m, self.params.speed).duration_s for m in paths.values())
        self._move({a: PoseTrajectory(m, self.params.speed, duration) for a, m in paths.items()})

    def _relax(self, goal: Router._Goal) -> None:
        """Let the grasped segment's pull take the arms along the board, back at z_entry.

        The align move keeps the grasps' distance, and the cable between them can pull the
        leader with ~16 N, which the impedance spring yields to by 4 mm in z as well (measured).
        The skill's plant anchors its targets at the TCPs, so that sag would stay: the cable
        then met the clip 4-6 mm below its mouth and slid under it. The targets follow the
        TCPs in x, y (easing the pull) and hold the held cable at the entry height
        (:meth:`_entry_tcp_z`).

        They never follow a TCP behind the mouth's line along the clip's axis. Where the
        previous support lies behind that line (a trough after a crest), the cable from it
        pulled the follower back 26 mm (sine_two's F2, measured), the cable between the grasps
        then lay against the clip's back wall, and the skill's push toward the clip never met
        it (establish contact timed out in sine_two and drawn_wave).
        """
        u = goal.clip.opening_world[:2]
        for _ in range(RELAX_ROUNDS):
            state = self.cell.state()
            for arm in ARM_NAMES:
                T = state.arm(arm).T_board_target.copy()
                xy = state.arm(arm).tcp_position[:2]
                behind = max(float((goal.mouth[:2] - xy) @ u), 0.0)
                T[:2, 3] = xy + behind * u
                T[2, 3] = self._entry_tcp_z(arm)
                self.cell.set_command(arm, ArmCommand(T_board_tcp=T))
            self._idle(RELAX_S)

    def _fix_clip(self, goal: Router._Goal) -> bool:
        """The contact-aware clip-fixing skill on the cell; True on Success."""
        self._status("clip fixing")
        entry = goal.clip.entry_world
        task = ClipTask.on_board(np.eye(4), entry, goal.clip.opening_world[:2], goal.axis_xy)
        runner = start_clip_fixing(task, self._skill_params(goal.clip))
        self.skill_runs.append(runner)
        plant = CellPlant(self.cell, task, self.params.plant, roles=self.roles)
        self.perceive()
        # The push needs the fine step at this clip; the stretch and push also pull on the
        # cable where it is seated in the assistive fixture and the clips already fixed. The
        # fine step stays on until the follower has let go (see _release_tension).
        self.cell.fine_near(tuple(range(2 + self.clips.index(goal.clip))))
        looked_s = self.cell.time_s
        try:
            while not runner.done:
                self.node = runner.node
                if runner.node == "push_in" and self.cell.time_s - looked_s >= SEAT_LOOK_S:
                    self.perceive()
                    looked_s = self.cell.time_s
                commands = runner.step(self._measure(plant))
                self._apply(plant, commands)
        except BaseException:
            self.cell.fine_near(None)
            raise
        self.node = runner.node
        return runner.succeeded

    def _skill_params(self, clip: ClipHandle) -> ClipFixingParams:
        """The skill's parameters at ``clip``: push in may also end on S_t seen in its seat.

        The seat test is :meth:`_sees_seated`'s (in front of the back wall, within the slot's
        height), but the crossing must lie behind where a snugly seated cable rests (the lip's
        and the cable's radius behind the lip line) by the camera's accuracy, and two looks in
        a row must agree. At the lip line's 2 mm margin the skill stopped on a cable 2.2 mm
        behind the lip line, still between the lips, which later slipped out (the demo's F2,
        measured); a cable pushed past the lips goes on to the back wall.
        """
        p = clip.params
        seen = ShapeInSeat(p.snug_depth_m + SEEN_SEATED_MARGIN_M, p.depth_m, p.slot_half_height_m)
        looks = 1.5 * SEAT_LOOK_S / self.params.cell.control_dt_s
        return self.params.skill.replace(seen_seat=seen, seen_seat_ticks=math.ceil(looks))

    def _release_tension(self, follower: str) -> None:
        """The follower opens and lifts clear of the cable, then the physics goes coarse again.

        At the coarse step a seated cable leaves a routing clip at about half the pull it takes
        at the fine step (bare clip, measured: out through the lips 5.3 N against 9.3 N, into
        the back wall 4.9 N against 16 N). Right after a clip fixing the stretched cable still
        loads the clips behind it, and switching to the coarse step there let it out of one
        (corners_z: F3 empty 0.1 s after AE's Error), so the switch waits for the follower.
        """
        if self.cell.state().arm(follower).gripper.width_m < (
                self.grasp.params.open_width_m - 0.005):
            self._open(follower)
        self._lift(follower, 0.05)
        self.cell.fine_near(None)

    # ------------------------------------------------------------------- status

    def perceive(self) -> np.ndarray:
        """S_t from the overhead camera, tail to head, board frame (N, 3) [m].

        The camera is RGB-D: the heights are measured (the cable hangs between the supports
        and the hands). Falls back to the simulator's vertices (and logs it) when perception
        fails. The leader's arm hides much of the cable it carries from the overhead camera;
        with the single-cable assumption the visible path is carried on to the head in the
        leader's fingers (its position known from the arm's kinematics) along the chord the
        taut cable spans. A head laid down on the board is in view; the point where it was
        laid orients the path.
        """
        state = self.cell.state()
        if not self.params.use_perception:
            self._shape = np.array(state.cable_vertices)
            return self._shape
        leader = self.roles.leader
        holding = self.grasp.holding(self.cell, leader)
        head = state.arm(leader).tcp_position if holding else self._laid_head
        if self._renderer is None:
            width, height = CAMERA_SIZE_PX
            self._renderer = mujoco.Renderer(self.cell.model, height, width)
            base = CableTracker.for_cable(self.cell.model, self.cell.data, CAMERA,
                                          self.scene.cable)
            params = dataclasses.replace(base.params, height_m=self.z_entry)
            self._tracker = CableTracker(base.camera, TrackerParams(**{
                f.name: getattr(params, f.name) for f in dataclasses.fields(TrackerParams)
            }))
        try:
            frame = render_rgbd(self._renderer, self.cell.data, CAMERA)
            observation = self._tracker.observe(
                frame.rgb, head_hint_board=None if head is None else head[:2],
                region_board=self._board_region(), depth_m=frame.depth_m,
            )
            self._shape = observation.points_board[::-1]
            if holding:
                self._shape = _bridge_to(self._shape, head, self._tracker.params.step_m)
        except PerceptionError as exc:
            # A run of fallbacks (the looks while pushing in) is logged once, at its first.
            if not self.events or self.events[-1].kind != "perception_fallback":
                self._event("perception_fallback", f"simulator vertices used: {exc}")
            self._shape = np.array(state.cable_vertices)
        return self._shape

    def _board_region(self) -> np.ndarray:
        """The board's top, inset by ``BOARD_INSET_M``: where S_t is looked for (4, 2) [m].

        The cable's reserve lies on the table beyond the board's edge; mapped to the clips'
        entry plane it would land far from where it is, and chained to the piece on the board
        it would pull the path's ordering off. The inset keeps the table just outside the
        board, which appears inside the board's outline at the entry plane's height, out.
        """
        b, m = self.scene.board, BOARD_INSET_M
        return np.array([[m, m], [b.length - m, m], [b.length - m, b.width - m],
                         [m, b.width - m]])

    def _measure(self, plant: CellPlant) -> Measurement:
        m = plant.measure()
        return dataclasses.replace(m, shape_world=self._shape)

    # ----------------------------------------------------------------- motions

    def _plan_and_move(self, arm: str, T_target: np.ndarray,
                       yaws_rad: tuple[float, ...] = (0.0,),
                       descend_to: np.ndarray | None = None,
                       wrist_turns_rad: tuple[float, float] | None = None) -> np.ndarray:
        """A collision-free joint path (IK + RRT around the other arm), run as TCP poses.

        The checker holds the other arm's present body. The target turned about its tool z by
        each of ``yaws_rad`` (and each of those by the half turn) is tried in turn; with
        ``descend_to`` a turn counts only if the arm can also reach that position below the
        target with the same orientation. ``wrist_turns_rad`` are the turns about the tool z
        an arm that will hold the cable makes after the move, relative to ``T_target``
        (:meth:`PosePlanner.plan`; None for any other move).
        An empty-handed follower moves at ``free_speed``.

        Returns:
            The TCP pose (4, 4) the move ends at (the turn that was planned).

        Raises:
            PlanningError: No turn gave a collision-free IK goal with a path to it.
        """
        checker = CollisionChecker(self.cell.model, self.scene.arms[arm],
                                   clearance_m=self.params.clearance_m)
        checker.sync(self.cell.data.qpos)
        planner = PosePlanner(self.ik[arm], JointPlanner(checker, self.models[arm].arm_limits,
                                                         self.params.rrt))
        state = self.cell.state().arm(arm)
        # The impedance-controlled arm may sit a hair outside the planner's joint box.
        lo, hi = planner.planner.limits
        q0 = np.clip(state.q, lo + 1e-6, hi - 1e-6)
        # After clip fixing the arms may stand within the clearance of each other (the
        # follower's forearm at the leader's wrist, measured): step out to the nearest free
        # configuration first, then plan from there.
        q_from = q0 if checker.is_free(q0) else _nearest_free(checker, q0, lo, hi)
        model = self.models[arm]
        errors = []
        for yaw in yaws_rad:
            try:
                # The later poses are fixed: turned by yaw here, the arm turns that much less.
                turns = None if wrist_turns_rad is None else (wrist_turns_rad[0] - yaw,
                                                              wrist_turns_rad[1] - yaw)
                move = planner.plan(q_from, T_target @ _turn_z(yaw), wrist_turns_rad=turns)
            except PlanningError as exc:
                errors.append(f"turn {math.degrees(yaw):+.0f} deg: {exc}")
                continue
            reached = model.tcp_pose(np.r_[move.ik.q, 0.0, 0.0])
            if descend_to is not None:
                down = reached.copy()
                down[:3, 3] = descend_to[:3, 3]
                below = self.ik[arm].solve(down, q_ref=move.ik.q)
                if not below.converged:
                    errors.append(f"turn {math.degrees(yaw):+.0f} deg: no IK below the goal")
                    continue
                # The fingertips end just above the board; anything else there blocks them
                # (drawn_wave's F4 pick up: the open fingers came down on a clip's top).
                blocked = sorted({c.other_geom for c in checker.contacts(below.q)
                                  if c.other_geom != BOARD_GEOM})
                if blocked:
                    errors.append(f"turn {math.degrees(yaw):+.0f} deg: the fingers would come "
                                  f"down on {', '.join(blocked)}")
                    continue
            break
        else:
            raise PlanningError(f"the {arm} found no move: " + "; ".join(errors))
        joints = move.path.interpolate(0.05)
        if q_from is not q0:
            joints = np.vstack([q0, joints])
        poses = np.array([state.T_board_tcp, *[model.tcp_pose(np.r_[q, 0.0, 0.0])
                                               for q in joints[1:]]])
        empty = not self.grasp.holding(self.cell, arm)
        speed = self.params.free_speed if empty else self.params.speed
        self._move({arm: PoseTrajectory(poses, speed)}, postures={arm: joints})
        return reached

    def _park_joints(self, arm: str) -> np.ndarray:
        """The joints (7,) [rad] of ``arm``'s park pose (:func:`_park_position`).

        The arm that does not lead starts there; the leader's is solved from its start.
        """
        state = self.cell.state().arm(arm)
        if arm != self.roles.leader:
            return state.q.copy()
        T = state.T_board_tcp.copy()
        T[:3, 3] = _park_position(self.scene, arm)
        result = self.ik[arm].solve(T, q_ref=state.q)
        if not result.converged:
            raise PlanningError(f"the {arm} arm cannot reach its park pose at "
                                f"{np.round(T[:3, 3], 3).tolist()} m")
        return result.q.copy()

    def _go_home(self, arm: str) -> None:
        """Plan ``arm`` to its park pose, high over its own side of the board."""
        home = self.models[arm].tcp_pose(np.r_[self.park_q[arm], 0.0, 0.0])
        self._plan_and_move(arm, home, APPROACH_YAWS_RAD)

    def _lift(self, arm: str, dz: float, to_height: float | None = None) -> None:
        T = self.cell.state().arm(arm).T_board_tcp
        up = T.copy()
        up[2, 3] = to_height if to_height is not None else T[2, 3] + dz
        if up[2, 3] > T[2, 3] + 1e-4:
            self._move({arm: PoseTrajectory(np.array([T, up]), self.params.speed)})

    def _check_reach(self, arm: str, poses: np.ndarray) -> None:
        q = self.cell.state().arm(arm).q
        for T in poses[:: max(1, len(poses) // 8)].tolist() + [poses[-1]]:
            result = self.ik[arm].solve(np.asarray(T), q_ref=q)
            if not result.converged:
                xyz = np.round(np.asarray(T)[:3, 3], 3).tolist()
                raise PlanningError(f"the {arm} cannot reach the TCP pose at {xyz} m")
            q = result.q

    def _move(self, trajectories: dict[str, PoseTrajectory],
              postures: dict[str, np.ndarray] | None = None) -> None:
        """Run the arms' TCP paths to their ends, then hold there.

        ``postures`` gives an arm's joint states (K, 7) [rad], one per pose of its path: its
        elbow is pulled along them in step with the path (a planned joint path).
        """
        postures = postures or {}
        start = self.cell.time_s
        duration = max(t.duration_s for t in trajectories.values())
        ticks = math.ceil(duration / self.params.cell.control_dt_s) + 1
        for _ in range(ticks):
            t = self.cell.time_s - start
            for arm, trajectory in trajectories.items():
                T, twist = trajectory.at(t)
                self.cell.set_command(arm, ArmCommand(T_board_tcp=T, twist=twist))
                if arm in postures:
                    self.cell.set_posture(arm, _sample_rows(postures[arm],
                                                            trajectory.index_at(t)))
            self._step()

    def _close_gripper(self, arm: str, support: bool = False,
                       cable_z_m: float | None = None) -> bool:
        """Close ``arm``'s fingers on the cable; True if the gripper reports a grasp.

        With ``support`` the cable's weight is carried while the fingers close (an operator
        holding it for the very first grasp). ``cable_z_m`` is the height the router believed
        the cable at (perceived): its offset from the TCP is where in the fingers the cable is
        held (:meth:`_entry_tcp_z`).
        """
        self.node = "grasp"
        self._status(f"grasp: {arm}")
        bodies = np.array([self.cell.model.body(n).id for n in self.scene.cable.vertex_body_names])
        data = self.cell.data
        if support:
            data.xfrc_applied[bodies, 2] = -self.cell.model.body_mass[bodies] * (
                self.cell.model.opt.gravity[2])
        self.grasp.close(self.cell, arm)
        outcome = None
        for _ in range(round(self.grasp.params.timeout_s / self.params.cell.control_dt_s)):
            self._step()
            outcome = self.grasp.outcome(self.cell, arm)
            if outcome is not None:
                break
        if support:
            data.xfrc_applied[bodies, 2] = 0.0
        self._idle(self.params.grasp_settle_s)
        held = bool(outcome) and self.grasp.holding(self.cell, arm)
        if held:
            z_tcp = float(self.cell.state().arm(arm).tcp_position[2])
            self._held_dz[arm] = 0.0 if cable_z_m is None else cable_z_m - z_tcp
        return held

    def _entry_tcp_z(self, arm: str) -> float:
        """The TCP height that puts the cable ``arm`` holds at the clips' entry height, [m].

        A cable taken from the board lies below the TCP, between the fingertips (which reach
        below it): held there, it would meet a clip under its mouth.
        """
        return max(self.z_entry - self._held_dz[arm], self._on_board_z())

    def _let_go_missed(self, arm: str, what: str) -> None:
        """After a missed grasp: say where the cable was, open, lift, raise GraspMissed."""
        state = self.cell.state()
        offset = state.cable_vertices - state.arm(arm).tcp_position
        nearest = offset[int(np.argmin(np.linalg.norm(offset, axis=1)))]
        self._open(arm)
        self._lift(arm, 0.04)
        raise GraspMissed(
            f"{self._fixture}: the {arm} arm's fingers closed on nothing at {what}: the nearest "
            f"cable vertex lay {np.round(nearest * 1e3).astype(int).tolist()} mm from the TCP")

    def _open(self, arm: str) -> None:
        self.node = "release"
        self.grasp.open(self.cell, arm)
        width = self.grasp.params.open_width_m
        for _ in range(round(1.0 / self.params.cell.control_dt_s)):
            if self._step().arm(arm).gripper.width_m > width - 0.005:
                break

    def _idle(self, duration_s: float) -> None:
        for _ in range(round(duration_s / self.params.cell.control_dt_s)):
            self._step()

    def _apply(self, plant: CellPlant, commands: ArmCommands) -> None:
        plant.apply(commands)
        self._sample(self.cell.state())

    def _step(self) -> CellState:
        state = self.cell.step()
        self._sample(state)
        return state

    def _sample(self, state: CellState) -> None:
        if self.recorder is None:
            return
        fingers = {a: self.cell.data.qpos[self.scene.arms[a].qpos_adr[ARM_DOF:]] for a in ARM_NAMES}
        self.recorder.sample(state, self.node, fingers)

    def _event(self, kind: EventKind, detail: str) -> None:
        self.events.append(RouteEvent(self.cell.time_s, kind, self._fixture, self._attempt, detail))

    def _status(self, text: str) -> None:
        if self.progress is not None:
            where = f"{self._fixture} " if self._fixture else ""
            self.progress.set_postfix_str(f"{where}{text}, t = {self.cell.time_s:.1f} s")


def route(layout: Layout, params: RouteParams | None = None, *, progress: Progress | None = None,
          record: bool = True, grasp: GraspModel | None = None) -> RouteResult:
    """Build the cell for ``layout`` and route the cable through it (see :class:`Router`)."""
    return Router(layout, params, grasp=grasp, progress=progress, record=record).run()


def _park_position(scene: Scene, arm: str) -> tuple[float, float, float]:
    """Where ``arm`` waits, TCP in [m]: high, just in front of its base, out of the other's way.

    ``PARK_REACH_M`` from the base toward the board's middle and ``PARK_HEIGHT_M`` up: over
    the board's edge on the arm's own side, where the other arm's far reaches (to the far
    edge, measured: the demo's pick up at y = 0.38 m) do not come.
    """
    b = scene.board
    base = scene.arms[arm].T_board_base[:2, 3]
    toward = np.array([b.length / 2, b.width / 2]) - base
    x, y = base + PARK_REACH_M * toward / np.linalg.norm(toward)
    return (float(x), float(y), PARK_HEIGHT_M)


def _bridge_to(path: np.ndarray, head: np.ndarray, step_m: float) -> np.ndarray:
    """``path`` (N, 3), tail to head, carried on in a straight line to ``head`` (3,), [m].

    The bridge's points lie ``step_m`` apart at the path's height; a path already ending
    within one step of the head is returned unchanged. A path that passes within two steps of
    the head before its end (the free end past a handover grasp, hanging from the hand) is cut
    at its point nearest the head first.
    """
    path = np.asarray(path, dtype=float)
    gaps = np.linalg.norm(path[:, :2] - np.asarray(head)[:2], axis=1)
    nearest = int(np.argmin(gaps))
    if gaps[nearest] <= 2.0 * step_m:
        path = path[: nearest + 1]
    end = np.r_[head[:2], path[-1, 2]]
    gap = float(np.linalg.norm(end - path[-1]))
    if gap <= step_m:
        return path.copy()
    t = np.linspace(0.0, 1.0, math.ceil(gap / step_m) + 1)[1:]
    return np.vstack([path, path[-1] + t[:, None] * (end - path[-1])])


def corner_clearance(clip: ClipHandle, previous_xy: np.ndarray) -> float:
    """How much farther out the mouth goes for a cable drawn in from behind the clip, [m].

    The leader draws the cable from the previous support straight through the mouth. From a
    support behind the lip line at angle theta to the clip's axis, that line passes the clip's
    near corner ``outer_half_width * tan(theta)`` closer than the mouth (theta capped at
    ``MAX_CORNER_ANGLE_RAD``). At sine_two's and drawn_wave's F2 (45 and 49 degrees) the cable
    between the grasps ended at the clip's back wall and the skill's push never met it; this
    clearance went in with the align over the clip, and its share was not measured alone.
    """
    u = clip.opening_world[:2]
    chord = clip.entry_world[:2] - previous_xy
    along_u = float(chord @ u)
    if along_u <= 0.0:  # the support lies in front: the cable comes in clear of the corners
        return 0.0
    across = abs(float(chord @ clip.axis_world[:2]))
    tan = min(along_u / max(across, 1e-9), math.tan(MAX_CORNER_ANGLE_RAD))
    return clip.params.outer_half_width_m * tan


def _why(runner: SkillRunner) -> str:
    """The skill's path and the edge into its last node, for an event line."""
    transitions = runner.transitions
    if not transitions:
        return ""
    path = " -> ".join([transitions[0].source, *(t.target for t in transitions)])
    last = transitions[-1]
    values = ", ".join(f"{k} {v:.3g}" for k, v in last.values.items())
    return f": {path}; last edge at {last.t_s:.2f} s on {last.trigger} ({values})"


def _unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)[:2]
    return v / np.linalg.norm(v)


def _nearest_free(checker: CollisionChecker, q: np.ndarray, lo: np.ndarray,
                  hi: np.ndarray) -> np.ndarray:
    """The free configuration (7,) nearest ``q`` among random ones in growing balls, [rad].

    Raises:
        PlanningError: None is free within 0.4 rad.
    """
    rng = np.random.default_rng(0)
    for radius in (0.05, 0.1, 0.2, 0.4):
        candidates = np.clip(q + rng.uniform(-radius, radius, size=(64, len(q))), lo, hi)
        free = [c for c in candidates if checker.is_free(c)]
        if free:
            return min(free, key=lambda c: float(np.linalg.norm(c - q)))
    hits = ", ".join(sorted({f"{c.arm_geom} / {c.other_geom}" for c in checker.contacts(q)}))
    raise PlanningError(f"the arm is in collision ({hits}) and no free configuration is near")


def _sample_rows(rows: np.ndarray, index: float) -> np.ndarray:
    """``rows`` (K, n) linearly interpolated at the fractional row ``index``."""
    k = min(int(index), len(rows) - 2)
    f = index - k
    return (1.0 - f) * rows[k] + f * rows[k + 1]


def _turn_z(angle_rad: float) -> np.ndarray:
    """The homogeneous rotation (4, 4) by ``angle_rad`` about z (a turn about the tool axis)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def _tool_turn(T_from: np.ndarray, T_to: np.ndarray) -> float:
    """The turn about ``T_from``'s tool z that takes its x axis to ``T_to``'s, in [rad]."""
    R = T_from[:3, :3].T @ T_to[:3, :3]
    return math.atan2(R[1, 0], R[0, 0])


def _continuous_yaw(poses: np.ndarray) -> np.ndarray:
    """Turn each top-down pose by pi about its tool z where that is nearer the previous one.

    A parallel gripper grasps the same either way; this keeps the wrist from spinning half a
    turn between two poses whose tangents point opposite ways.
    """
    out = np.array(poses, dtype=float)
    flip = np.diag([-1.0, -1.0, 1.0, 1.0])
    for k in range(1, len(out)):
        if out[k - 1][:3, 0] @ out[k][:3, 0] < 0.0:
            out[k] = out[k] @ flip
    return out

