"""The routing cell: the cable long enough for a layout, the assistive fixtures, the scene.

The cell is the planned fixtures plus an assistive fixture ``A0`` at the shape's start, as in
the paper's experiment, and, where there is room, ``AE`` at its end
(:attr:`RouteParams.end_fixture`). With ``RouteFeatures.start_holder`` ``A0`` is a direction
holder (:func:`holder_clip`), which holds the cable along the shape's start tangent. The
cable's tail lies on the table behind the start (a reserve), the cable passes through ``A0``,
and its head lies a few centimetres past it, where the leader grasps it first.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from core.clips.choice import layout_clip
from core.planning.layout import (
    END_HOLDER_ID,
    START_HOLDER_ID,
    Fixture,
    Layout,
    end_holder_fixture,
    start_holder_fixture,
)
from core.shape.curve import arc_length, rotated
from core.sim.cable import CableParams
from core.sim.clip import ClipHandle, ClipParams
from core.sim.layout_check import clip_footprint
from core.sim.reach import check_layout_reachable
from core.sim.scene import BoardParams, Scene, build_scene
from core.tasks.handover import HEAD_MARGIN_M
from core.tasks.route_params import RouteParams

#: Id of the assistive fixture at the shape's start.
ASSIST_ID = START_HOLDER_ID
#: Id of the assistive fixture at the shape's end (see RouteParams.end_fixture).
END_ID = END_HOLDER_ID
#: The largest bend of the taut cable at ``A0``: between its axis and the chord to F1, [rad].
MAX_ASSIST_BEND_RAD = math.radians(30.0)
#: Length along the cable of the direction-holding ``A0`` (``start_holder``), in [m].
#: With its seat ``HOLDER_PLAY_M`` deeper than the cable, the cable's direction in it is held
#: within atan(play / length), under 2 deg; two of the cell's 25 mm cable elements long, so
#: one element always lies wholly in it (a discrete rod bends only at its vertices).
HOLDER_LENGTH_M = 0.05
#: How far a cable can move across a holder's seat, lips to back wall, in [m].
HOLDER_PLAY_M = 0.0015
#: Damping of the cable's twist joints in the routing cell, in [N m s/rad] (see _damp_twist).
TWIST_DAMPING = 1e-4


def cable_for(layout: Layout, params: RouteParams) -> CableParams:
    """The cable long enough to route ``layout``: head, shape, reserve; 25 mm elements.

    With the end fixture the leader holds the head ``leader_distance_m`` past the end.
    """
    past_end = params.leader_distance_m if wants_end_fixture(layout, params) else 0.0
    assist = holder_clip(params.clip) if params.features.start_holder else params.clip
    length = (head_grasp_distance(params, assist, params.clip) + HEAD_MARGIN_M + layout.length
              + params.reserve_m + past_end)
    segment = params.cable.segment_length_m
    n = max(4, math.ceil(length / segment))
    return params.cable.replace(length_m=n * segment, n_segments=n)


def assistive_fixture(layout: Layout, turned: bool = True) -> Fixture:
    """The fixture at the shape's start that holds the cable on M_fixture (paper's experiment).

    The layout's planned ``start_holder`` where it has one (``RouteFeatures.start_on_rod``).
    Else it stands at the shape's start, its axis the start's tangent, turned toward the first
    planned fixture as far as needed for the taut cable to bend at most
    ``MAX_ASSIST_BEND_RAD`` there (``turned``, the ``RouteFeatures.turned_start`` switch):
    stretched for F1's clip fixing, the cable runs straight from ``A0`` to F1, and a sharp bend
    at the clip's edge lets a cable element longer than the clip lever out through the lips.
    Its opening faces away from the first planned fixture (:func:`start_holder_fixture`).
    """
    if layout.start_holder is not None:
        return layout.start_holder
    p = layout.points
    if not layout.fixtures:
        return start_holder_fixture(p[0], 0.0, p[1] - p[0], None)
    toward = layout.fixtures[0].position
    axis = p[1] - p[0]
    if turned:  # RouteFeatures.turned_start
        axis = turned_toward(axis, toward - p[0], MAX_ASSIST_BEND_RAD)
    return start_holder_fixture(p[0], 0.0, axis, toward)


def turned_toward(direction: np.ndarray, target: np.ndarray, max_angle_rad: float) -> np.ndarray:
    """``direction`` (2,) turned toward ``target`` (2,) until at most ``max_angle_rad`` apart.

    Returns:
        A unit vector (2,): ``direction`` itself if it is already within the angle.
    """
    d = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    t = np.asarray(target, dtype=float)
    angle = math.atan2(d[0] * t[1] - d[1] * t[0], d @ t)  # signed, from d to t
    return rotated(d, math.copysign(max(abs(angle) - max_angle_rad, 0.0), angle))


def assistive_end_fixture(layout: Layout) -> Fixture:
    """The fixture at the shape's end that holds the head after release (``end_fixture``).

    The layout's planned ``end_holder`` where it has one (``RouteFeatures.end_on_rod``), else
    a holder at the shape's end along its end tangent (:func:`end_holder_fixture`).
    """
    if layout.end_holder is not None:
        return layout.end_holder
    p = layout.points
    return end_holder_fixture(p[-1], layout.length, p[-1] - p[-2])


def holder_clip(clip: ClipParams) -> ClipParams:
    """The direction holder made of ``clip``: ``HOLDER_LENGTH_M`` long, ``HOLDER_PLAY_M`` play.

    The lips, the jaws and the contact are ``clip``'s; only its extent along the cable and
    its seat's depth change, so it snaps in and holds as the planned clips do.
    """
    depth = clip.lip_radius_m + clip.cable_diameter_m + HOLDER_PLAY_M
    return dataclasses.replace(clip, width_m=HOLDER_LENGTH_M, depth_m=depth)


def assistive_clips(fixtures: Sequence[Fixture], clip: ClipParams, params: RouteParams,
                    board: BoardParams) -> dict[str, ClipParams]:
    """The clip of ``A0`` where it is not ``clip``: a holder with ``start_holder``.

    A holder that would overhang ``board`` is left out: ``A0`` then keeps ``clip``.
    """
    if not params.features.start_holder:
        return {}
    holder = holder_clip(clip)
    return {f.id: holder for f in fixtures
            if f.id == ASSIST_ID and board.overhang(clip_footprint(f, holder)) == 0.0}


def head_grasp_distance(params: RouteParams, assist: ClipParams, planned: ClipParams) -> float:
    """How far past ``A0``'s point the leader grasps the head first, in [m].

    ``head_grasp_m`` past a planned clip's outer edge: a holder at ``A0``, longer along the
    cable than the ``planned`` fixtures' clip, moves the grasp out by as much as it is longer,
    so the fingers keep their room.
    """
    return params.head_grasp_m + assist.outer_half_width_m - planned.outer_half_width_m


def wants_end_fixture(layout: Layout, params: RouteParams) -> bool:
    """Whether ``AE`` goes in: asked for, and a gripper size l_g from the last fixture."""
    last = layout.fixtures[-1].position if layout.fixtures else layout.points[0]
    return params.end_fixture and bool(
        np.linalg.norm(assistive_end_fixture(layout).position - last) >= layout.params.gripper)


def initial_cable_points(layout: Layout, cable: CableParams, clip: ClipHandle,
                         params: RouteParams, board: BoardParams, *,
                         planned: ClipParams) -> np.ndarray:
    """The cable's start: tail on the table behind the start, through A0, head just past it.

    From the head the cable runs back through the assistive fixture, down onto the board, along
    the start's tangent off the board's edge and down onto the table, where the rest of it lies
    straight. ``clip`` is ``A0``'s, ``planned`` the planned fixtures' clip.

    Returns:
        A polyline (K, 3) from the tail to the head, at least the cable's length, in [m].
    """
    entry = clip.hold_world
    axis = start_axis(clip, layout)
    back = -axis[:2]
    head = entry + (head_grasp_distance(params, clip.params, planned) + HEAD_MARGIN_M) * axis
    r = cable.radius_m
    # Level through the clip (its slot is only a little taller than the cable) to 5 mm past
    # its outer edge, at least 2 cm, then down.
    level = np.r_[entry[:2] + max(0.02, clip.params.outer_half_width_m + 0.005) * back,
                  entry[2]]
    drop = np.r_[entry[:2] + 0.08 * back, r]
    # Distance along ``back`` from the drop point to the board's edge.
    limits = np.array([board.length, board.width])
    with np.errstate(divide="ignore"):
        t = np.where(back > 0, (limits - drop[:2]) / back, -drop[:2] / back)
    to_edge = float(np.min(t[np.isfinite(t) & (t >= 0.0)], initial=0.0))
    edge = np.r_[drop[:2] + to_edge * back, r]
    table = np.r_[edge[:2] + 0.03 * back, r - board.table_drop]
    if to_edge == 0.0:  # the start is within 8 cm of the edge: straight down to the table
        table = np.r_[drop[:2], r - board.table_drop]
    points = [head, entry, level, drop, edge, table] if to_edge > 0.0 else [
        head, entry, level, table]
    used = float(arc_length(np.array(points))[-1])
    tail = table + (max(cable.length_m - used, 0.0) + 0.01) * np.r_[back, 0.0]
    return np.array([tail, *points[::-1]])


def start_axis(clip: ClipHandle, layout: Layout) -> np.ndarray:
    """The assistive clip's axis (3,), oriented along the shape."""
    axis = clip.axis_world
    p = layout.points
    return axis if axis[:2] @ (p[1] - p[0]) >= 0.0 else -axis


def build_route_scene(layout: Layout, params: RouteParams) -> tuple[Scene, CableParams]:
    """The work cell for ``layout``: its fixtures, the assistive fixture and a long cable.

    The reach of the planned fixtures is checked; the assistive fixture needs no arm.
    """
    cable = cable_for(layout, params)
    board = BoardParams()  # build_scene's default board, without compiling a cell for it
    check_layout_reachable(board, layout)
    end = (assistive_end_fixture(layout),) if wants_end_fixture(layout, params) else ()
    features = params.features
    start = assistive_fixture(layout, features.turned_start and not features.start_holder)
    with_assist = dataclasses.replace(layout, fixtures=(start, *layout.fixtures, *end))
    clip = layout_clip(layout.fixtures, params.clip)  # the layout's clip part, if it records one
    assist = assistive_clips(with_assist.fixtures, clip, params, board)
    probe = build_scene(with_assist, board=board, cable=None, clip=clip, clip_by_id=assist,
                        check_reach=False)
    points = initial_cable_points(layout, cable, probe.clips[0], params, probe.board,
                                  planned=clip)
    scene = build_scene(with_assist, board=board, cable=cable, clip=clip, clip_by_id=assist,
                        cable_points=points, timestep_s=params.cell.physics_dt_s,
                        check_reach=False, grasp_equalities=True)
    _damp_twist(scene)
    return scene, cable


def _damp_twist(scene: Scene) -> None:
    """Give the cable's twist joints ``TWIST_DAMPING`` (they have none and ~1e-9 kg m^2).

    The discrete rod's twist couples to its bending; pinching fingers would hold the twist at
    the grasps, the equality grasp (a point) does not, and during a push the undamped twist
    of the elements at the clip spun past the cell's divergence speed. The damping keeps the
    twist quasi-static; it is far below what would resist the cable's bending. With 1e-5 the
    twist next to the held head still spun at 55-76 rad/s in two demo runs (measured), i.e.
    moments near 7e-4 N m; ten times the damping slows that spin tenfold.
    """
    scene.model.dof_damping[scene.cable.twist_dofs(scene.model)] = TWIST_DAMPING
