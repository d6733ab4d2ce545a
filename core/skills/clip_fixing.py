"""The paper's contact-aware clip-fixing skill (Fig. "fix skill") and its parameters."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from core import validate
from core.errors import ParameterError
from core.skills.graph import Edge, SkillGraph, guard_edges
from core.skills.primitives import Error, EstablishContact, Hold, PushIn, Stretch, Success
from core.skills.runner import SkillRunner
from core.skills.status import StatusThresholds
from core.skills.task import ClipTask
from core.skills.triggers import (
    AllOf,
    Always,
    ContactIs,
    ElapsedAbove,
    ForceNormAbove,
    PastMark,
    ShapeInSeat,
    Stalled,
    TensityIs,
    Trigger,
)

CONTACT_AWARE = "contact_aware"


@dataclass(frozen=True)
class ClipFixingParams:
    """Parameters of the clip-fixing skill and its baseline, in SI units.

    The paper gives F_c = 5 N and, for the baseline, the 4 cm move; every other value is chosen
    here for a 2 cm clip and a ~1 m USB cable, as noted per attribute.

    Attributes:
        F_s_N: Tension threshold F_s for T = 1, in [N] (chosen: half of ``f_s_N``).
        F_c_N: Contact threshold F_c on f_u, in [N] (paper: 5 N).
        f_s_N: Stretching force f_s along x', on for the whole skill, in [N] (chosen).
        f_p_N: Push force f_p along -u, in [N] (chosen: twice F_c, above a clip's snap force).
        F_max_N: Error when |f_ext| exceeds this, in [N] (chosen).
        t_max_s: Error when the skill runs longer, in [s] (chosen).
        approach_speed_m_s: Speed along -u in contact establishment and the baseline's move,
            in [m/s] (chosen).
        hysteresis_N: Release band of T and C below F_s and F_c, in [N] (chosen: 2 sigma of the
            0.5 N force noise of the robustness trials; 0 gives the paper's plain thresholds).
        debounce_s: How long a T, C or seating trigger must hold before its edge fires, in [s]
            (chosen: 10 ms, which with the 1 N band keeps sigma = 0.5 N noise from faking
            contact or its loss near F_c; 0 fires on the first tick, as in the paper). In
            seconds, so that it means the same at any control rate. Safety edges never wait.
        seat_margin_m: Least travel of the leader past the contact point x_c along -u before
            push in may succeed, in [m] (0: the paper's plain test, any travel). The paper's exit
            can hold with the cable still between the lips: their resistance falls below F_c
            before the lips' ridge on a low-friction clip. A margin of the lips' passage (lip
            radius plus cable radius) rules that out; the clip experiment uses it.
        seat_check_s: How long push in's exit condition must hold, while the push goes on,
            before Success, in [s] (None: ``debounce_s``). A cable hovering at the ridge
            reads f_u about at the release level and either reads above it again within the
            check or is pushed over the ridge, where the lips pull it in.
        seen_seat: A second way out of push in to Success: S_t, the status's shape, runs
            through the seat (None: the paper's graph, contact loss only). On a clip whose
            lips give less than F_c along u the cable passes them unnoticed, contact is found
            at the back wall, and it is never lost (the routing clip: f_u peaked at 1.3 N at
            the lips, then 7.4 N at the wall for 7 s until t_max; measured). Like the status,
            S_t is only as fresh as the caller's last perception.
        seen_seat_s: How long the seen-seat exit must hold, in [s] (None: ``debounce_s``).
            Longer than the caller's perception period, it needs two
            perceptions in a row to agree.
        take_up_speed_m_s: Stretch's slack take-up speed per arm along x' while T = 0, in
            [m/s] (0: the paper's stretch, which does not move; see
            :class:`core.skills.primitives.Stretch`).
        take_up_max_m: Farthest each arm moves in the take-up, in [m].
        stall_s: Push in ends in Error once contact has held with the leader stalled along -u
            for this long, in [s] (None: the paper's graph, which waits for t_max). The push
            f_p exceeds a clip's snap force, so a cable it does not move any more is against
            the back wall or blocked: the skill cannot tell which by force, and its caller
            can look (the router's seat look after an Error) at once instead of after t_max.
        stall_speed_m_s: Speed along -u below which the leader counts as stalled, in [m/s]
            (chosen: a fifth of the approach speed).
    """

    F_s_N: float = 2.0
    F_c_N: float = 5.0
    f_s_N: float = 4.0
    f_p_N: float = 10.0
    F_max_N: float = 30.0
    t_max_s: float = 15.0
    approach_speed_m_s: float = 0.01
    hysteresis_N: float = 1.0
    debounce_s: float = 0.010
    seat_margin_m: float = 0.0
    seat_check_s: float | None = None
    seen_seat: ShapeInSeat | None = None
    seen_seat_s: float | None = None
    take_up_speed_m_s: float = 0.0
    take_up_max_m: float = 0.0
    stall_s: float | None = None
    stall_speed_m_s: float = 0.002

    def __post_init__(self) -> None:
        for name in (
            "F_s_N",
            "F_c_N",
            "f_s_N",
            "f_p_N",
            "F_max_N",
            "t_max_s",
            "approach_speed_m_s",
        ):
            validate.positive(name, getattr(self, name))
        validate.non_negative("debounce_s", self.debounce_s)
        validate.non_negative("seat_margin_m", self.seat_margin_m)
        validate.non_negative("take_up_speed_m_s", self.take_up_speed_m_s)
        validate.non_negative("take_up_max_m", self.take_up_max_m)
        if self.seat_check_s is not None:
            validate.non_negative("seat_check_s", self.seat_check_s)
        if self.seen_seat_s is not None:
            validate.non_negative("seen_seat_s", self.seen_seat_s)
        if self.stall_s is not None:
            validate.positive("stall_s", self.stall_s)
        validate.positive("stall_speed_m_s", self.stall_speed_m_s)
        if self.seen_seat is not None and not isinstance(self.seen_seat, ShapeInSeat):
            raise ParameterError(f"seen_seat must be a ShapeInSeat or None, got {self.seen_seat!r}")
        if self.F_s_N >= self.f_s_N:
            raise ParameterError(
                f"F_s_N ({self.F_s_N:g} N) must be below the stretching force f_s_N "
                f"({self.f_s_N:g} N), else the cable never reads taut"
            )
        if self.F_c_N >= self.f_p_N:
            raise ParameterError(
                f"F_c_N ({self.F_c_N:g} N) must be below the push force f_p_N ({self.f_p_N:g} N), "
                "else pushing cannot hold contact and seating is declared at once"
            )
        if self.F_max_N <= math.hypot(self.f_s_N, self.f_p_N):
            raise ParameterError(
                f"F_max_N ({self.F_max_N:g} N) must exceed the skill's own force "
                f"|f_s + f_p| = {math.hypot(self.f_s_N, self.f_p_N):.3g} N"
            )
        # The thresholds' own checks bound the hysteresis by F_s and F_c.
        StatusThresholds(self.F_s_N, self.F_c_N, self.hysteresis_N)

    @property
    def thresholds(self) -> StatusThresholds:
        """The status estimator's thresholds."""
        return StatusThresholds(self.F_s_N, self.F_c_N, self.hysteresis_N)

    @property
    def safety_triggers(self) -> tuple[Trigger, ...]:
        """The conditions that send any node to Error: |f_ext| > F_max, t > t_max."""
        return (ForceNormAbove(self.F_max_N), ElapsedAbove(self.t_max_s))

    def replace(self, **changes: object) -> ClipFixingParams:
        """Return a copy with ``changes`` applied (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """Every parameter as JSON-ready values."""
        return dataclasses.asdict(self)


def clip_fixing_graph(params: ClipFixingParams | None = None) -> SkillGraph:
    """The paper's graph: Init -> stretch -> establish contact -> push in -> Success, + Error.

    Stretch leaves when T = 1; contact establishment leaves when C = 1 and remembers the contact
    point ``x_c``; push in leaves when the leader is past ``x_c`` along -u and contact is lost
    (eq. lose_contact) while the cable is still taut, since C is only trusted while T = 1. Lost
    contact is C = 0, i.e. f_u <= F_c, the complement of the contact test f_u > F_c (the paper
    writes f_u < F_c; they differ only at equality), or f_u < F_c - hysteresis with a band; with
    ``seat_margin_m`` and ``seat_check_s`` (see :class:`ClipFixingParams`) that exit needs
    more travel past ``x_c`` and must hold longer; with ``seen_seat`` push in also succeeds
    when S_t runs through the seat, and with ``stall_s`` it ends in Error early when the push
    stalls in contact. Any non-terminal node goes to Error on |f_ext| > F_max or t > t_max.
    """
    p = params or ClipFixingParams()
    n = p.debounce_s
    nodes = (
        Hold("init"),
        Stretch(p.f_s_N, p.take_up_speed_m_s, p.take_up_max_m),
        EstablishContact(p.f_s_N, p.approach_speed_m_s),
        PushIn(p.f_s_N, p.f_p_N),
        Success(),
        Error(),
    )
    seated = AllOf((PastMark("x_c", p.seat_margin_m), ContactIs(False), TensityIs(True)))
    seat_s = n if p.seat_check_s is None else p.seat_check_s
    edges = guard_edges(nodes, "error", p.safety_triggers) + (
        Edge("init", "stretch", Always()),
        Edge("stretch", "establish_contact", TensityIs(True), n),
        Edge("establish_contact", "push_in", ContactIs(True), n, mark="x_c"),
        Edge("push_in", "success", seated, seat_s),
    )
    if p.seen_seat is not None:
        seen_s = n if p.seen_seat_s is None else p.seen_seat_s
        edges += (Edge("push_in", "success", p.seen_seat, seen_s),)
    if p.stall_s is not None:
        stalled = AllOf((ContactIs(True), Stalled(p.stall_speed_m_s)))
        edges += (Edge("push_in", "error", stalled, p.stall_s),)
    return SkillGraph(CONTACT_AWARE, nodes, edges, initial="init")


def start_clip_fixing(task: ClipTask, params: ClipFixingParams | None = None) -> SkillRunner:
    """A runner of the contact-aware skill on ``task``, before its first tick."""
    p = params or ClipFixingParams()
    return SkillRunner(clip_fixing_graph(p), task, p.thresholds)
