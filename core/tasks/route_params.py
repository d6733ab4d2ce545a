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
from core.tasks.route_features import MAX_ATTEMPTS, RouteFeatures
from core.tasks.trajectory import SpeedLimits

#: Seat depth of the routing cell's clips, in [m]. In the clip experiment's deeper seat a
#: cable can rest anywhere between the lips and the back wall and cross the narrow clip at a
#: steep angle: the clip would hold neither the cable's place nor its direction.
ROUTING_SEAT_DEPTH_M = 0.012
#: Divergence bound of the cable's twist joints in the routing cell, in [rad/s].
TWIST_MAX_SPEED_RAD_S = 500.0
#: Estimated external force on an arm that stops a carry (``carry_guard``), in [N]: above
#: what unobstructed carries read (the clip-fixing skill keeps its own limit, F_max);
#: docs/results/route.md has the measurements.
CARRY_GUARD_N = 25.0
#: Estimated external force on an arm that stops a carry with ``jam_guard``, in [N]: above the
#: 26-67 N at which ``carry_guard`` stopped held-out carries, below the 148-227 N that 4 of 15
#: development recordings read in a carry (two of them as a fixture came out).
JAM_GUARD_N = 100.0
#: Speed of the leader's slack take-up in the stretch (``slack_take_up``), in [m/s].
TAKE_UP_SPEED_M_S = 0.01
#: Farthest the leader draws out slack so, in [m]: with f_s = 4 N on the arms' x' softening of
#: 150 N/m the compliance alone takes up about 2.7 cm per arm.
TAKE_UP_MAX_M = 0.04
#: How long push in may stall in contact before it ends in Error (``stall_exit``), in [s]: an
#: arm pushing into a seated cable settles within a few tenths of a second.
STALL_S = 1.0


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
        reserve_m: Extra cable behind the assistive fixture beyond the laid length. Routing
            draws more than that through ``A0``: every stretch, a retried fixture and a
            pick up further in along the cable pull more in, and a tail drawn out of ``A0``
            loses the whole shape.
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
    reserve_m: float = 0.30
    speed: SpeedLimits = field(default_factory=lambda: SpeedLimits(speed_m_s=0.1))
    free_speed: SpeedLimits = field(default_factory=lambda: SpeedLimits(speed_m_s=0.25))
    grasp_settle_s: float = 0.1
    settle_s: float = 1.0
    max_attempts: int = MAX_ATTEMPTS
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
