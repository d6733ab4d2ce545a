"""The switches of the router's additions beyond the paper (:class:`RouteFeatures`).

A module of its own, free of the simulator and the planners, so that a command line can list
the switches and their defaults (``clipwright route --help``) without importing the cell.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from core.errors import ParameterError

#: Attempts per fixture before it is reported failed (the default of
#: :attr:`core.tasks.route_params.RouteParams.max_attempts`).
MAX_ATTEMPTS = 3


@dataclass(frozen=True)
class RouteFeatures:
    """Switches of the mechanisms this project adds to the paper's (on by default but fourteen).

    Each is a general mechanism; turning one off gives the ablation without it, and
    :meth:`paper` turns them all off (the paper's configuration). ``slack_take_up``,
    ``draw_taut``, ``carry_guard``, ``start_holder``, ``skip_missed``, ``lay_at_length``,
    ``grasp_search``, ``end_on_rod``, ``start_on_rod``, ``reseat``, ``fine_hold``,
    ``snug_push``, ``firm_push`` and ``jam_guard`` are off by default: on the development shapes
    the first lost fixtures it was not needed for (its stretch drew the cable through the
    fixtures behind), the second changed no outcome (the bow it draws at stays: the spans are no
    longer than the rod through the clips, which bends between them), the third stopped carries
    that would have succeeded (see its attribute), the next five did not succeed clearly more
    often than the default, the next lost shapes at once, the next lost fixtures where it acted
    (routing a fixture again meant carrying the head back, often through a handover, which drew
    other clips out), the next, a simulation setting, clipped more fixtures but did not succeed
    clearly more often, the next two did not succeed clearly more often (the results document),
    and the last ended attempts whose carries would have gone on to succeed; :meth:`with_` turns
    them on.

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
        draw_taut: Once the follower has let go of a fixed clip, the leader draws the cable
            out along the clip's axis until the estimated wrench reads a light pull, so the
            span behind the clip keeps no more cable than its chord
            (:mod:`core.tasks.routing.taut`; off by default: the span keeps what the push in
            left).
        beam_spans: ``clipwright route`` and the route suite plan the layout with the beam
            span model (:mod:`core.planning.beam_spans`: the supports moved along the shape
            for an elastic rod through pin supports) instead of the paper's taut chords. It
            acts where the layout is planned; a layout handed to the router is routed as it
            was planned (its ``params.span_model`` says how).
        straighten: Before clip fixing the leader moves out along the clip's axis by the
            length S_t shows between the grasps beyond their chord
            (:mod:`core.tasks.routing.straighten`; off: the stretch takes up only what the
            arms' compliance gives).
        start_holder: The assistive fixture ``A0`` is a direction holder: a clip
            ``HOLDER_LENGTH_M`` long along the cable with a seat barely deeper than it, so the
            cable leaves it along the shape's start tangent, and the layout is planned on the
            rod held there (span model ``beam_held``). A planned clip holds the cable's place
            but not its direction, so the free first span bows (off: ``A0`` is the planned
            fixtures' clip, and ``turned_start`` turns it, which it does not do to a holder).
            ``A0`` holds the cable from the start, so nothing has to be pushed into it; a
            holder at ``AE`` was tried and dropped: the skill's push in stalled on its 50 mm
            lips at all nine attempts on two development shapes (with the clip's jaws and
            with jaws five times softer).
        skip_missed: A pick up of the head that closed on nothing is not tried again at that
            point: the next attempt takes the next point further in along S_t
            (:func:`core.tasks.routing.exchange.untried`; off: the same S_t gives the same
            point, and the fingers close on nothing there again).
        lay_at_length: In a handover the head is laid straight out of the previous support by
            the length of cable the leader holds from it on S_t, less a slack
            (:func:`core.tasks.handover.held_reach`), the laid line clear of the other clips
            (off: at ``handover_reach_m``, where a longer held cable buckles into a loop that
            springs out when the hand opens and carries the head off).
        grasp_search: A follower grasp whose goal the planner cannot reach is tried again up to
            three times 2 cm farther back along the cable within the attempt (off: the
            attempt ends as a planning failure, and the next one hands over or grasps 2 cm
            farther).
        end_on_rod: With ``beam_spans`` and ``end_fixture``, ``AE`` is a support planned on
            the rod (``PlanParams.end_holder``): placed up to
            :data:`core.planning.params.HOLDER_RANGE_M` before the shape's end where the
            rod, run on straight past it, lies closest to the shape, its axis along the rod's
            tangent there, the other fixtures moved with it (off: ``AE`` pins the rod at the
            shape's end, along the shape's end tangent, and the last span bows from the bend
            at the last fixture to an end free of moment).
        start_on_rod: With ``beam_spans``, ``A0`` is a support planned on the rod as
            ``end_on_rod`` plans ``AE`` (``PlanParams.start_on_rod``): up to
            :data:`core.planning.params.HOLDER_RANGE_M` past the shape's start, the
            cable's lead-in from the reserve running straight through it along the rod's
            tangent (off: ``A0`` at the shape's start). Not with ``start_holder``, which holds
            the start where it is. Off by default: moved in, ``A0`` shortens the first span to
            the descent's least, where the arms' goals at F1 collided on development shapes.
        count_on_rod: With ``beam_spans``, the shape-error fixtures are counted on the rod
            (``PlanParams.count_on_rod``): while the rod's J_s after the supports were moved
            stays above J_s*, the layout is placed again on the chords at half the threshold
            (at most four times), and the layout of least rod J_s is kept (off: J_s* is met on
            the chords, whose taut segments underrate the rod's bow past a bend).
        count_search: With ``beam_spans``, where the rod still misses J_s* after
            ``count_on_rod``, every fixture count from the placement's up is compared on the
            rod (``PlanParams.count_search``, :mod:`core.planning.count_search`): the chords'
            least-J_s supports of that count and evenly spaced ones, each moved on the rod;
            the fewest fixtures that meet J_s* is kept, and where none does the layout stays
            (off: the count is the one the chord thresholds gave). The chords' optimum of a
            count holds a bend at its apex, where the rod is best held on both flanks of it.
        reseat: Once the leader has carried the head to a fixture, a successful look checks
            the fixtures believed clipped behind it, and one whose clip S_t does not run
            through is routed again (each at most once) before the router goes on
            (:mod:`core.tasks.routing.maintenance`; off: a cable drawn out of a clip after its
            fixing stays out). Off by default: on the development shapes where it acted the
            fixture routed again was lost again or cost others.
        fine_hold: After a clip fixing the fine physics step stays on near the clips it
            loaded (``A0`` and the clips up to it) once the follower has let go, through the
            carries that follow (off: the coarse step, at which a seated cable leaves a clip at
            a lower pull). A simulation setting, not a robot mechanism; it costs wall time,
            the fine step being a quarter of the coarse one (the results document).
        give_way: When the pick up of the head finds no move at its first point, the other
            arm, empty-handed, moves behind the board's edge on its own side and high up, and
            the points are tried again from the first (off: the points further in are tried
            with the other arm where it parked, over the board's edge, where the leader's
            wrist can meet it on a reach across the board; the points further in lie nearer
            the previous support, whose clip the closing fingers can meet).
        snug_push: Push in's seat check demands the travel from first contact to the snug
            seat: ``lip_clear_m + snug_depth_m`` past ``x_c`` along -u (off: ``snug_depth_m``,
            :attr:`RouteParams.skill`). ``x_c`` is recorded as the cable first presses on
            the lips, its axis ``lip_clear_m`` in front of the lip line, so the shorter
            margin ends the push with the axis short of where the cable clears the resting
            lips, the jaws still on it, and a jolt (the follower's release, the next carry)
            can draw it back out.
        firm_push: Push in's force f_p is sized from the clip and the arms' stiffness:
            ``snap_force_N / 2 + k_max * seat_margin_m`` per arm, never below ``f_p_N`` of
            :attr:`RouteParams.skill` (off: that ``f_p_N``). The target stands still while
            the arms push, so each arm's impedance spring takes back K d of the push as its
            TCP advances d, and K_c(t) rises with that very error; at the ceiling ``k_max``
            this push still carries the cable the seat margin past ``x_c`` with its share of
            the passage force of both lips to spare.
        seen_level: The entry levelling uses only the crossings of S_t the camera saw (off:
            every point of S_t, the tracker's bridges across an occlusion and the chord to the
            head included); a look without a seen crossing in front of the mouth says nothing
            and the levelling looks again. On a first attempt the arms hide the cable by the
            clip, and the bridge drawn straight between the visible pieces crossed the clip's
            plane behind its lip line, which ended the levelling with the cable millimetres
            below the mouth's middle.
        unwrap: Before the follower lets go of a fixed clip, its grasp moves back along u to
            the seat's middle line (:func:`core.tasks.routing.fixing.unwrap`; off: it opens
            where the push left it). The push's contact force builds only as the held segment
            wraps around the clip, so the grasps end tens of millimetres past the lip line with
            the segment bent around the clip; opened there, the follower lets its side of the
            bend spring back, which can pull the cable out between the lips. The leader stays:
            its side's bend holds cable the push drew in, which would come back into the spans
            as slack if it moved back too.
        jam_guard: The leader's carries (as ``carry_guard``'s) stop once its estimated
            external force stays above ``JAM_GUARD_N`` (100 N) for 0.1 s, and the attempt ends
            as a planning failure (off, the default). A carry is checked for reach, not for
            collisions; on 4 of 15 development recordings a carry read 148-227 N (on the other
            11 at most 56 N), and on two of them a fixture came out at that moment: the new
            leader's hand jammed on a clip right after a pick up, and ``A0`` torn out during
            the first carry after a handover. Off: on development shapes it stopped carries at
            116-122 N on shapes the default routes through such carries, and ending the
            attempt lost two shapes and gained none.
        carry_guard: The leader's carries (shape tracking, the lay down of a handover, the
            lay of the end) stop once its estimated external force exceeds ``CARRY_GUARD_N``,
            and the attempt ends as a planning failure (off, the default: a carry presses on).
            Off by default: at 25 N it also stopped carries right after the head was picked
            up again, on shapes that succeed when the carry presses on.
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
    draw_taut: bool = False
    beam_spans: bool = True
    straighten: bool = True
    carry_guard: bool = False
    start_holder: bool = False
    skip_missed: bool = False
    lay_at_length: bool = False
    grasp_search: bool = False
    end_on_rod: bool = False
    start_on_rod: bool = False
    count_on_rod: bool = True
    reseat: bool = False
    fine_hold: bool = False
    give_way: bool = True
    snug_push: bool = False
    firm_push: bool = False
    seen_level: bool = True
    unwrap: bool = True
    count_search: bool = True
    jam_guard: bool = False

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
