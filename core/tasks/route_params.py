"""Options of a routing run (:class:`RouteParams`), its switches and the routing cell's clip."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from core import validate
from core.control.adaptive_stiffness import AdaptiveStiffnessParams
from core.errors import ParameterError
from core.motion.rrt import RrtParams
from core.sim.cable import CableParams
from core.sim.cell import CellConfig
from core.sim.clip import ClipParams
from core.skills.cell_plant import CellPlantConfig
from core.skills.clip_fixing import ClipFixingParams
from core.tasks.recording import DEFAULT_RATE_HZ
from core.tasks.trajectory import SpeedLimits

#: Seat depth of the routing cell's clips, in [m]. In the clip experiment's deeper seat a
#: cable can rest anywhere between the lips and the back wall and cross the narrow clip at a
#: steep angle: the clip would hold neither the cable's place nor its direction.
ROUTING_SEAT_DEPTH_M = 0.012
#: Divergence bound of the cable's twist joints in the routing cell, in [rad/s].
TWIST_MAX_SPEED_RAD_S = 500.0
#: Speed of the leader's slack take-up in the stretch (``slack_take_up``), in [m/s].
TAKE_UP_SPEED_M_S = 0.01
#: Farthest the leader draws out slack so, in [m]: with f_s = 4 N on the arms' x' softening of
#: 150 N/m the compliance alone takes up about 2.7 cm per arm.
TAKE_UP_MAX_M = 0.04
#: How long push in may stall in contact before it ends in Error (``stall_exit``), in [s]: an
#: arm pushing into a seated cable settles within a few tenths of a second.
STALL_S = 1.0


@dataclass(frozen=True)
class RouteFeatures:
    """Switches of the mechanisms this project adds to the paper's (on by default but one).

    Each is a general mechanism; turning one off gives the ablation without it, and
    :meth:`paper` turns them all off (the paper's configuration). ``slack_take_up`` is off by
    default: on the development shapes it lost fixtures it was not needed for (its stretch
    drew the cable through the fixtures behind), and :meth:`with_` turns it on.

    Attributes:
        handover: Roles per fixture by the least total reach, the cable handed over by laying
            the head down (off: the first leader leads throughout).
        end_fixture: Route the head through an assistive fixture ``AE`` at the shape's end,
            which holds it after release (off: the head is laid at the shape's end).
        turned_start: ``A0``'s axis turned toward the first fixture so the taut cable bends
            little there (off: the shape's start tangent).
        chord_approach: The mouth stands out by the near-corner clearance for a cable drawn
            in from behind the clip, and the leader walks V* only to the follower's grasp,
            then straight to ``x'_1`` (off: along V* all the way).
        align_over: A grasped segment lying behind the mouth's line is carried over the clip
            (off: moved across at the entry height).
        relax: Relax rounds before clip fixing: the targets follow the TCPs in x, y and hold
            the cable at the entry height.
        seat_look: Push in also ends on S_t seen in the clip's seat, and after a clip Error a
            cable S_t shows seated counts as clipped.
        wrist_room: The leader's pick up leaves its wrist room for the turns of its carry.
        clear_descent: A grasp's descent counts only if the fingers touch nothing but the
            board; the pick up tries points further in along S_t.
        leader_posture: The leader's elbow posture at a fixture is the IK solution that leaves
            the follower the most collision-free goals.
        slack_take_up: The skill's stretch also draws the leader out along x' while the cable
            reads slack, the follower holding (:class:`core.skills.primitives.Stretch`), up to
            ``TAKE_UP_MAX_M`` (off: the paper's stretch, which takes up only what the arms'
            compliance gives).
        kinematic_carry: A failed look carries the last S_t forward moved with the grasp: its
            free span past the last support turned and stretched as the leader moved the head
            since that look (off: the last S_t as it lay, bridged to the head).
        entry_level: While the skill establishes contact, looks measure the height at which
            S_t crosses the clip's middle plane in front of the mouth, and both arms' targets
            move up or down by its error (:mod:`core.tasks.routing.leveling`; off: the grasps'
            entry height only).
        stall_exit: Push in ends in Error as soon as it has stalled in contact for
            ``STALL_S`` (:attr:`core.skills.clip_fixing.ClipFixingParams.stall_s`), so the
            seat look after an Error comes at once (off: the skill waits for its t_max).
    """

    handover: bool = True
    end_fixture: bool = True
    turned_start: bool = True
    chord_approach: bool = True
    align_over: bool = True
    relax: bool = True
    seat_look: bool = True
    wrist_room: bool = True
    clear_descent: bool = True
    leader_posture: bool = True
    slack_take_up: bool = False
    kinematic_carry: bool = True
    entry_level: bool = True
    stall_exit: bool = True

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The switches' names, in order."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def paper(cls) -> RouteFeatures:
        """Every addition off: the paper's configuration."""
        return cls(**dict.fromkeys(cls.names(), False))

    def without(self, *names: str) -> RouteFeatures:
        """A copy with the switches ``names`` off (see :meth:`switched`)."""
        return self.switched(names, False)

    def with_(self, *names: str) -> RouteFeatures:
        """A copy with the switches ``names`` on (see :meth:`switched`)."""
        return self.switched(names, True)

    def switched(self, names: tuple[str, ...], on: bool) -> RouteFeatures:
        """A copy with the switches ``names`` set to ``on``.

        Raises:
            ParameterError: A name is not a switch.
        """
        unknown = sorted(set(names) - set(self.names()))
        if unknown:
            raise ParameterError(f"unknown feature(s) {unknown}; valid: {list(self.names())}")
        return dataclasses.replace(self, **dict.fromkeys(names, on))

    def enabled(self) -> tuple[str, ...]:
        """The names of the switches that are on."""
        return tuple(n for n in self.names() if getattr(self, n))


#: Bounds of the routing cell's adaptive stiffness K_c(t) ([N/m] x3, [N m/rad] x3): the floor
#: is the cell's fixed stiffness (the arms track the router's paths at least as stiffly as
#: without adaptation), the ceiling three times it.
ROUTING_K_MIN = (1000.0, 1000.0, 1000.0, 60.0, 60.0, 60.0)
ROUTING_K_MAX = (3000.0, 3000.0, 3000.0, 180.0, 180.0, 180.0)


def routing_stiffness() -> AdaptiveStiffnessParams:
    """The adaptive stiffness law of the routing cell (Yang's law, :mod:`adaptive_stiffness`)."""
    return AdaptiveStiffnessParams(k_min=ROUTING_K_MIN, k_max=ROUTING_K_MAX)


def routing_clip() -> ClipParams:
    """The clip of the routing cell's fixtures: the default clip with the routing seat depth."""
    return ClipParams(depth_m=ROUTING_SEAT_DEPTH_M)


@dataclass(frozen=True)
class RouteParams:
    """Options of a routing run, in SI units.

    Attributes:
        cable: Physical cable (its length is set by :func:`cable_for`).
        clip: Clip of every fixture, the assistive ones included (:func:`routing_clip`).
        skill: Clip-fixing skill parameters.
        plant: Impedance shaping of the skill's plant.
        leader_distance_m: Distance of the leader's ``x'_1`` beyond the point in front of psi_i.
        grasp_distance_m: The paper's ``l_p``: the follower's grasp distance from psi_i.
        standoff_m: Gap between the cable's surface and the clip's lips before insertion.
        free_height_m: d(M_free, M_fixture): travel height above the clips' entries.
        climb_slope: Rise per horizontal travel of the leader on its way up to M_free.
        max_tilt_rad: Largest follower tilt of eq. collision_plane (the orientation
            optimisation of eqs. 7-8; 0 turns it off).
        head_grasp_m: Distance of the leader's first grasp past the assistive fixture.
        handover_reach_m: Where the giving arm lays the head down in a handover: its distance
            past the previous support, straight out along the support's axis.
        handover_gain_m: Least saving in total reach worth a handover (see
            :func:`core.tasks.role_assignment.choose_roles`).
        reserve_m: Extra cable behind the assistive fixture beyond what routing draws.
        speed: Speed profile of the arms' moves.
        free_speed: Speed profile of the follower's planned moves while it holds nothing.
        grasp_settle_s: Time the fingers hold still after a grasp is reported, in [s].
        settle_s: Time the cable settles after the final release, in [s].
        max_attempts: Attempts per fixture (grasp misses, skill errors, planning failures).
        record_rate_hz: Sampling rate of the recording (>= 30).
        clearance_m: Collision clearance of the follower's planned moves.
        rrt: Joint planner options.
        cell: Control and physics rates of the cell.
        use_perception: S_t from the camera (True) or from the simulator's vertices.
        adaptive_stiffness: The arms' Cartesian stiffness is the adaptive K_c(t) of the
            paper's impedance law (eq. 9) during shape tracking and clip fixing; off: fixed.
        features: The additions beyond the paper (:class:`RouteFeatures`).
        seed: Seed of every random choice of the run (OMPL's sampling included).
    """

    cable: CableParams = field(default_factory=CableParams)
    clip: ClipParams = field(default_factory=routing_clip)
    # The skill's forces (f_s 4 N, F_s 2 N): with the clip experiment's 10 N / 5 N stretch
    # the cable's twist at the clip still diverged under the equality grasp (measured). The
    # experiment's seat check: push in succeeds only past the lips' passage, held 30 ms.
    skill: ClipFixingParams = field(default_factory=lambda: ClipFixingParams(
        seat_margin_m=routing_clip().snug_depth_m,
        seat_check_s=0.030))
    plant: CellPlantConfig = field(default_factory=CellPlantConfig)
    leader_distance_m: float = 0.07
    grasp_distance_m: float = 0.11
    standoff_m: float = 0.008
    free_height_m: float = 0.035
    climb_slope: float = 0.35
    max_tilt_rad: float = math.radians(15.0)
    head_grasp_m: float = 0.04
    handover_reach_m: float = 0.14
    handover_gain_m: float = 0.05
    reserve_m: float = 0.08
    speed: SpeedLimits = field(default_factory=lambda: SpeedLimits(speed_m_s=0.1))
    free_speed: SpeedLimits = field(default_factory=lambda: SpeedLimits(speed_m_s=0.25))
    grasp_settle_s: float = 0.1
    settle_s: float = 1.0
    max_attempts: int = 3
    record_rate_hz: float = DEFAULT_RATE_HZ
    clearance_m: float = 0.004
    rrt: RrtParams = field(default_factory=RrtParams)
    # The twist next to a held head spun at 52-76 rad/s in three runs (damped 1e-5 and 1e-4),
    # past the cell's 50 rad/s bound, with every vertex slow: 0.5 I w^2 ~ 1e-6 J, no blow-up.
    cell: CellConfig = field(default_factory=lambda: CellConfig(
        twist_max_speed=TWIST_MAX_SPEED_RAD_S, adaptive=routing_stiffness()))
    use_perception: bool = True
    adaptive_stiffness: bool = True
    features: RouteFeatures = field(default_factory=RouteFeatures)
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("leader_distance_m", "grasp_distance_m", "standoff_m", "free_height_m",
                     "head_grasp_m", "settle_s", "climb_slope", "handover_reach_m"):
            validate.positive(name, getattr(self, name))
        validate.non_negative("reserve_m", self.reserve_m)
        validate.non_negative("handover_gain_m", self.handover_gain_m)
        validate.non_negative("grasp_settle_s", self.grasp_settle_s)
        validate.in_range("max_tilt_rad", self.max_tilt_rad, 0.0, math.pi / 3)
        validate.at_least("max_attempts", self.max_attempts, 1)
        validate.at_least("record_rate_hz", self.record_rate_hz, 30.0)
        validate.non_negative("clearance_m", self.clearance_m)
        validate.at_least("seed", self.seed, 0)
        if not isinstance(self.features, RouteFeatures):
            raise ParameterError(f"features must be a RouteFeatures, got {self.features!r}")

    @property
    def end_fixture(self) -> bool:
        """Whether the head is routed through the assistive end fixture ``AE``."""
        return self.features.end_fixture

    def replace(self, **changes: object) -> RouteParams:
        """Return a copy with ``changes`` applied (validated again)."""
        return dataclasses.replace(self, **changes)
