"""Clip fixing on the routing cell: align the grasped segment, relax, the contact-aware skill.

Both arms hold the cable either side of the clip. The segment between them is turned parallel
to the clip in front of its mouth (``align_over``: carried over the clip when it lies behind
the mouth's line), the arms relax onto the entry height (``relax``), then the clip-fixing skill
(stretch, establish contact, push in; paper, "Clip Fixing Skill") runs on the cell through
:class:`core.skills.cell_plant.CellPlant`, on the estimated wrench and, with ``seat_look``, on
S_t seen in the clip's seat; with ``entry_level`` looks during contact establishment level the
cable with the mouth (:mod:`core.tasks.routing.leveling`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from core.motion.tracking_poses import LEADER_EULER_RAD, SurfacePose
from core.sim.clip import ClipHandle, ClipParams
from core.sim.scene import ARM_NAMES
from core.skills.cell_plant import CellPlant
from core.skills.clip_fixing import ClipFixingParams, start_clip_fixing
from core.skills.runner import SkillRunner
from core.skills.task import ClipTask
from core.skills.triggers import ShapeInSeat
from core.tasks.route_params import STALL_S, TAKE_UP_MAX_M, TAKE_UP_SPEED_M_S, RouteParams
from core.tasks.routing.goal import FixtureGoal
from core.tasks.routing.leveling import EntryLeveller
from core.tasks.routing.paths import continuous_yaw, unit

if TYPE_CHECKING:
    from core.tasks.routing.router import Router

#: How far the arms rise to carry the grasped segment over a clip, in [m]: the clip stands
#: 4 mm above its entry; the rest is the cable's radius and sag.
ALIGN_OVER_M = 0.03
#: Rounds and duration of each relax before clip fixing, in [-] and [s].
RELAX_ROUNDS = 5
RELAX_S = 0.15
#: Least depth behind a clip's lip line at which S_t counts as seated, in [m]: the camera's
#: accuracy bound.
SEEN_SEATED_MARGIN_M = 0.002
#: How often S_t is perceived while the skill pushes in, for its seen-seat exit, in [s] of
#: simulated time.
SEAT_LOOK_S = 0.5


def align(router: Router, goal: FixtureGoal) -> None:
    """Turn the grasped segment parallel to the clip, in front of its mouth.

    The distance between the grasps (the cable between them) is kept, split as it is now. A
    grasp behind the mouth's line (the cable came in from behind the clip, at a bend) with
    ``align_over`` crosses it over the clip: both arms rise ``ALIGN_OVER_M``, move, and come
    down in front, as shape tracking moves at M_free and descends at a fixture; moved across at
    the entry height, the taut segment sweeps into the clip and wraps behind it.
    """
    motion = router.motion
    motion.node = "align"
    router.status("align")
    state = router.cell.state()
    roles = router.state.roles
    reaches = {a: float(np.linalg.norm(state.arm(a).tcp_position[:2] - goal.mouth[:2]))
               for a in ARM_NAMES}
    separation = float(np.linalg.norm(state.arm(roles.leader).tcp_position[:2]
                                      - state.arm(roles.follower).tcp_position[:2]))
    scale = separation / sum(reaches.values())
    moves = {}
    for arm, sign in ((roles.leader, 1.0), (roles.follower, -1.0)):
        T = state.arm(arm).T_board_tcp
        x = goal.mouth[:2] + sign * reaches[arm] * scale * goal.axis_xy
        w = LEADER_EULER_RAD
        if arm == roles.follower:
            # Keep the follower's tilt about its finger axis.
            tilt = math.asin(float(np.clip(-T[:3, 2] @ np.r_[unit(T[:2, 0]), 0.0], -1, 1)))
            w = (math.pi, tilt, 0.0)
        pose = SurfacePose(x, motion.entry_tcp_z(arm) - router.z_entry, w, goal.axis_xy,
                           router.z_entry).T_board_tcp
        moves[arm] = continuous_yaw(np.array([T, pose]))
    u = goal.clip.opening_world[:2]
    crosses = any(float((state.arm(a).tcp_position[:2] - goal.mouth[:2]) @ u) < 0.0
                  for a in ARM_NAMES)
    if not (crosses and router.params.features.align_over):
        motion.move_together(moves)
        return
    over = {}
    for arm, (start, end) in moves.items():
        up, above = start.copy(), end.copy()
        up[2, 3] = above[2, 3] = max(start[2, 3], end[2, 3]) + ALIGN_OVER_M
        over[arm] = (up, above)
    motion.move_together({a: np.array([moves[a][0], over[a][0]]) for a in moves})
    motion.move_together({a: np.array(over[a]) for a in moves})
    motion.move_together({a: np.array([over[a][1], moves[a][1]]) for a in moves})


def relax(router: Router, goal: FixtureGoal) -> None:
    """Let the grasped segment's pull take the arms along the board, back at the entry height.

    The cable between the grasps pulls the arms, which the impedance spring yields to in z as
    well; the skill's plant anchors its targets at the TCPs, so that sag would stay and the
    cable would meet the clip below its mouth. The targets follow the TCPs in x, y (easing the
    pull) and hold the held cable at the entry height, but never follow a TCP behind the
    mouth's line along the opening, where the cable would lie against the back wall.
    """
    if not router.params.features.relax:
        return
    u = goal.clip.opening_world[:2]
    for _ in range(RELAX_ROUNDS):
        state = router.cell.state()
        for arm in ARM_NAMES:
            T = state.arm(arm).T_board_target.copy()
            xy = state.arm(arm).tcp_position[:2]
            behind = max(float((goal.mouth[:2] - xy) @ u), 0.0)
            T[:2, 3] = xy + behind * u
            T[2, 3] = router.motion.entry_tcp_z(arm)
            router.motion.command(arm, T)
        router.motion.idle(RELAX_S)


def skill_params(router: Router, clip: ClipHandle) -> ClipFixingParams:
    """The skill's parameters at ``clip``, as the push, stretch, stall and seat switches set them.

    With ``seat_look`` push in also ends on S_t in the seat, by the test of
    :func:`seated_in_perceived_shape`, but the crossing must lie behind where a snugly seated
    cable rests (the lip's and the cable's radius behind the lip line) by the camera's
    accuracy, on two looks in a row: a cable still between the lips may slip out later.
    """
    features, skill = router.params.features, router.params.skill
    p = clip.params
    if features.snug_push:
        skill = skill.replace(seat_margin_m=p.lip_clear_m + p.snug_depth_m)
    if features.firm_push:
        skill = skill.replace(f_p_N=max(skill.f_p_N,
                                        firm_push_N(router.params, p, skill.seat_margin_m)))
    if features.slack_take_up:
        skill = skill.replace(take_up_speed_m_s=TAKE_UP_SPEED_M_S, take_up_max_m=TAKE_UP_MAX_M)
    if features.stall_exit:
        skill = skill.replace(stall_s=STALL_S)
    if not features.seat_look:
        return skill
    seen = ShapeInSeat(p.snug_depth_m + SEEN_SEATED_MARGIN_M, p.depth_m, p.slot_half_height_m)
    return skill.replace(seen_seat=seen, seen_seat_s=1.5 * SEAT_LOOK_S)


def firm_push_N(params: RouteParams, clip: ClipParams, seat_margin_m: float) -> float:
    """Push in's force per arm by ``firm_push``, in [N].

    The clip's passage share of one arm (half :attr:`ClipParams.snap_force_N`) plus what the
    arm's impedance spring takes back at its translational stiffness ceiling (the adaptive
    law's ``k_max``, or the fixed stiffness) once the TCP is ``seat_margin_m`` past the
    standing target.
    """
    cell = params.cell
    stiffness = cell.adaptive.k_max if params.adaptive_stiffness else cell.stiffness
    return clip.snap_force_N / 2.0 + float(np.max(stiffness[:3])) * seat_margin_m


def fix_clip(router: Router, goal: FixtureGoal) -> SkillRunner:
    """The contact-aware clip-fixing skill on the cell, to its end; the finished runner.

    The push needs the fine physics step at this clip; the stretch and push also pull on the
    cable where it is seated in the assistive fixture and the clips already fixed. The fine step
    stays on until the follower has let go (:func:`release_tension`).
    """
    router.status("clip fixing")
    task = ClipTask.on_board(np.eye(4), goal.clip.entry_world, goal.clip.opening_world[:2],
                             goal.axis_xy)
    runner = start_clip_fixing(task, skill_params(router, goal.clip))
    router.skill_runs.append(runner)
    plant_config = dataclasses.replace(router.params.plant,
                                       adaptive=router.params.adaptive_stiffness)
    plant = CellPlant(router.cell, task, plant_config, roles=router.state.roles)
    shape = router.perceive()
    router.cell.fine_near(loaded_clips(router, goal.clip))
    looked_s = router.cell.time_s
    features = router.params.features
    look = features.seat_look
    leveller = (EntryLeveller(goal.clip, plant, seen_only=features.seen_level)
                if features.entry_level else None)
    try:
        while not runner.done:
            router.motion.node = runner.node
            t_s = router.cell.time_s
            if leveller is not None and runner.node == "establish_contact" and leveller.due(t_s):
                shape = level_look(router, leveller, t_s)
            if look and runner.node == "push_in" and t_s - looked_s >= SEAT_LOOK_S:
                shape = router.perceive()
                looked_s = t_s
            measurement = dataclasses.replace(plant.measure(), shape_world=shape)
            plant.apply(runner.step(measurement))
            router.sample(router.cell.state())
    except BaseException:
        router.cell.fine_near(None)
        raise
    router.motion.node = runner.node
    return runner


def loaded_clips(router: Router, clip: ClipHandle) -> tuple[int, ...]:
    """The scene indices of ``A0`` and the clips up to ``clip``: those a pull on it loads."""
    return tuple(range(2 + router.clips.index(clip)))


def level_look(router: Router, leveller: EntryLeveller, t_s: float) -> np.ndarray:
    """One look of the entry levelling at ``t_s`` [s]; S_t (N, 3) [m] as perceived or carried."""
    shape, failure = router.look()
    step_m = leveller.level(t_s, None if failure is not None else shape,
                            router.perceiver.observed)
    if step_m is not None:
        router.event("levelled", f"{router.state.fixture}: S_t crossed the clip's plane "
                                 f"{leveller.last_error_m * 1e3:+.1f} mm from the entry "
                                 f"height; both arms moved {step_m * 1e3:+.1f} mm")
    return shape


def unwrap(router: Router, clip: ClipHandle, arm: str) -> None:
    """``arm``'s grasp back along u to the seat's middle line before it lets go (``unwrap``).

    The contact force of the push builds only as the held segment wraps around the clip, so a
    fixing ends with both grasps tens of millimetres past the lip line and the segment bent
    around the clip. Opened there, the follower lets its side of the bend spring back, and it
    can pull the cable out between the lips. Moved back first to :attr:`ClipHandle.hold_world`'s
    line along u (never in front of it; a grasp already there, or a hand that holds nothing,
    stays), the follower's side runs straight out of the seat and opening it releases no bend.
    The leader stays where it is: its side's bend keeps the cable it took up, which would
    otherwise come back as slack in the spans.
    """
    if not router.params.features.unwrap or not router.motion.holding(arm):
        return
    u = np.r_[unit(clip.opening_world[:2]), 0.0]
    seat_line = float(clip.hold_world[:2] @ u[:2])
    T = router.cell.state().arm(arm).T_board_tcp
    back_m = seat_line - float(T[:3, 3] @ u)
    if back_m <= 0.0:
        return
    to = T.copy()
    to[:3, 3] += back_m * u
    router.motion.node = "unwrap"
    router.motion.move_together({arm: np.array([T, to])})


def release_tension(router: Router, follower: str) -> None:
    """The follower opens and lifts clear of the cable, then the physics goes coarse again.

    At the coarse step a seated cable leaves a routing clip at a lower pull than at the fine
    step, and right after a clip fixing the stretched cable still loads the clips behind it, so
    the switch waits until the follower has let go. With ``fine_hold`` it never comes: the
    fine step stays on near the clips the fixing loaded, through the carries that follow,
    until the next fixing sets its own.
    """
    motion = router.motion
    if router.cell.state().arm(follower).gripper.width_m < (
            motion.grasp.params.open_width_m - 0.005):
        motion.open(follower)
    motion.lift(follower, 0.05)
    if not router.params.features.fine_hold:
        router.cell.fine_near(None)


def seated_in_perceived_shape(router: Router, clip: ClipHandle) -> bool:
    """Whether the perceived S_t runs through ``clip``'s seat.

    The seat's geometry (:meth:`ClipHandle.centreline_in_seat`, no simulation state) on S_t:
    the perceived centre line crosses the clip's middle plane behind the lips and inside the
    slot, which the camera's depth tells from a cable lying on the clip or in front of its
    mouth; the crossing must lie ``SEEN_SEATED_MARGIN_M`` behind the lip line, the camera's
    accuracy.
    """
    return clip.centreline_in_seat(router.perceive(), behind_m=SEEN_SEATED_MARGIN_M)


def why(runner: SkillRunner) -> str:
    """The skill's path and the edge into its last node, for an event line."""
    transitions = runner.transitions
    if not transitions:
        return ""
    path = " -> ".join([transitions[0].source, *(t.target for t in transitions)])
    last = transitions[-1]
    values = ", ".join(f"{k} {v:.3g}" for k, v in last.values.items())
    return f": {path}; last edge at {last.t_s:.2f} s on {last.trigger} ({values})"
