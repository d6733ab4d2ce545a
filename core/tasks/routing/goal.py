"""The fixture goal: where the arms go for one fixture, a frozen value of pure functions.

For fixture psi_i the leader comes down at ``x'_1``, selected from V* at ``reach`` past psi_i
along the shape (the paper's shape tracking, eq. 5), holding its heading along S*; the
follower grasps ``l_p`` before the point in front of the clip's mouth, on the line from the
previous support through that point (where the taut cable from the previous support runs).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core.motion.tracking_poses import LEADER_EULER_RAD, SurfacePose
from core.shape.curve import arc_length, nearest_arc
from core.sim.clip import ClipHandle
from core.tasks.route_params import RouteParams
from core.tasks.routing.paths import point_at_arc, unit

#: The leader's ``x'_1`` never comes closer to the mouth than this, in [m].
MIN_LEADER_DISTANCE_M = 0.035
#: Least distance of the follower's grasp from the previous support, in [m].
PREVIOUS_CLEARANCE_M = 0.045
#: Largest approach angle to a clip's axis that :func:`corner_clearance` allows for, [rad].
MAX_CORNER_ANGLE_RAD = math.radians(60.0)
#: Fraction of the distance to the next clip the leader's ``x'_1`` may reach: its fingers
#: stay short of the next clip.
NEXT_CLIP_SHARE = 0.45


@dataclass(frozen=True)
class FixtureGoal:
    """Where the arms go for one fixture (board frame, [m]).

    Attributes:
        clip: The clip of the fixture.
        previous_xy: The previous support.  # (2,)
        mouth: In front of the clip's entry along u.  # (3,)
        axis_xy: The clip's axis, oriented tail to head.  # (2,)
        line_xy: Unit direction from the previous support through the mouth.  # (2,)
        reach_m: Distance of the leader's ``x'_1`` from the mouth.
        leader: The leader's pose at ``x'_1`` on V*.
    """

    clip: ClipHandle
    previous_xy: np.ndarray
    mouth: np.ndarray
    axis_xy: np.ndarray
    line_xy: np.ndarray
    reach_m: float
    leader: SurfacePose


def corner_clearance(clip: ClipHandle, previous_xy: np.ndarray) -> float:
    """How much farther out the mouth goes for a cable drawn in from behind the clip, [m].

    The leader draws the cable from the previous support straight through the mouth. From a
    support behind the lip line at angle theta to the clip's axis, that line passes the clip's
    near corner ``outer_half_width * tan(theta)`` closer than the mouth (theta capped at
    ``MAX_CORNER_ANGLE_RAD``); the mouth stands out by that much so the line clears the corner.
    """
    u = clip.opening_world[:2]
    chord = clip.entry_world[:2] - previous_xy
    along_u = float(chord @ u)
    if along_u <= 0.0:  # the support lies in front: the cable comes in clear of the corners
        return 0.0
    across = abs(float(chord @ clip.axis_world[:2]))
    tan = min(along_u / max(across, 1e-9), math.tan(MAX_CORNER_ANGLE_RAD))
    return clip.params.outer_half_width_m * tan


def leader_on_shape(shape: np.ndarray, at_xy: np.ndarray,
                    reach_m: float) -> tuple[np.ndarray, np.ndarray]:
    """``x'_1`` (2,) on V* (N, 2), ``reach_m`` of arc past its point nearest ``at_xy``.

    Returns the point and V*'s unit tangent there; past V*'s end, straight on along its last
    tangent, in [m].
    """
    total = float(arc_length(shape)[-1])
    s = nearest_arc(shape, at_xy) + reach_m
    if s <= total:
        return point_at_arc(shape, s)
    tangent = unit(shape[-1] - shape[-2])
    return shape[-1] + (s - total) * tangent, tangent


def fixture_goal(clips: tuple[ClipHandle, ...], assist: ClipHandle, index: int, *,
                 params: RouteParams, shape: np.ndarray, cable_radius_m: float,
                 z_entry_m: float) -> FixtureGoal:
    """The goal at ``clips[index]``, the previous support being ``assist`` or the clip before.

    ``shape`` is V* (N, 2). With ``features.chord_approach`` the mouth stands out by
    :func:`corner_clearance` (an addition beyond the paper).
    """
    clip = clips[index]
    previous = assist if index == 0 else clips[index - 1]
    previous_xy = np.array(previous.hold_world[:2])
    gap = clip.params.lip_radius_m + cable_radius_m + params.standoff_m
    if params.features.chord_approach:
        gap += corner_clearance(clip, previous_xy)
    mouth = clip.entry_world + gap * clip.opening_world
    line = mouth[:2] - previous_xy
    line = line / np.linalg.norm(line)
    axis = np.array(clip.axis_world[:2])
    if axis @ line < 0.0:
        axis = -axis
    reach = params.leader_distance_m
    if index + 1 < len(clips):
        spacing = float(np.linalg.norm(clips[index + 1].entry_world[:2] - mouth[:2]))
        reach = max(min(reach, NEXT_CLIP_SHARE * spacing), MIN_LEADER_DISTANCE_M)
    x1, tangent = leader_on_shape(shape, clip.hold_world[:2], reach)
    leader = SurfacePose(x1, 0.0, LEADER_EULER_RAD, tangent, z_entry_m)
    return FixtureGoal(clip, previous_xy, mouth, axis, line, reach, leader)


def grasp_distance(goal: FixtureGoal, params: RouteParams, attempt: int,
                   extra_m: float = 0.0) -> float:
    """The follower's l_p from psi_i at ``attempt``, ``extra_m`` farther, in [m].

    Later attempts grasp a little farther from the clip (a new pose to plan for), but never
    onto the previous support's clip.
    """
    l_p = params.grasp_distance_m + 0.02 * (attempt - 1) + extra_m
    room = float(np.linalg.norm(goal.mouth[:2] - goal.previous_xy)) - PREVIOUS_CLEARANCE_M
    return max(min(l_p, room), MIN_LEADER_DISTANCE_M)


def expected_grasp_xy(goal: FixtureGoal, params: RouteParams, attempt: int = 1) -> np.ndarray:
    """Where the follower is expected to grasp, l_p before the mouth on its line, (2,) [m]."""
    return goal.mouth[:2] - grasp_distance(goal, params, attempt) * goal.line_xy
