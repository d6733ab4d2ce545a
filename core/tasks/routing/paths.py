"""Paths of the leader along the desired shape V*, and the pose helpers they use (pure).

The leader carries the head along V* at d(M_free, M_fixture) and comes down at a fixture
(the paper's shape tracking, eq. 5). Poses are top-down TCP poses (4, 4) in the board frame.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from core.motion.tracking_poses import LEADER_EULER_RAD, SurfacePose
from core.shape.curve import arc_length, nearest_arc

#: Spacing of the leader's poses along V*, in [m].
PATH_STEP_M = 0.01


@dataclasses.dataclass(frozen=True)
class Heights:
    """The heights a leader path moves between, TCP in [m].

    Attributes:
        entry_m: The clips' entry plane M_fixture.
        free_m: The travel plane M_free.
        climb_slope: Rise per horizontal travel on the way up to M_free.
    """

    entry_m: float
    free_m: float
    climb_slope: float


def unit(v: np.ndarray) -> np.ndarray:
    """The unit vector (2,) along the first two components of ``v``."""
    v = np.asarray(v, dtype=float)[:2]
    return v / np.linalg.norm(v)


def turn_z(angle_rad: float) -> np.ndarray:
    """The homogeneous rotation (4, 4) by ``angle_rad`` about z (a turn about the tool axis)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def tool_turn(T_from: np.ndarray, T_to: np.ndarray) -> float:
    """The turn about ``T_from``'s tool z that takes its x axis to ``T_to``'s, in [rad]."""
    R = T_from[:3, :3].T @ T_to[:3, :3]
    return math.atan2(R[1, 0], R[0, 0])


def continuous_yaw(poses: np.ndarray) -> np.ndarray:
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


def point_at_arc(shape: np.ndarray, s_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The vertex of ``shape`` (N, 2) at arc length ``s_m`` (clamped) and its unit tangent."""
    arc = arc_length(shape)
    k = int(np.clip(np.searchsorted(arc, s_m), 0, len(shape) - 1))
    tangents = np.gradient(shape, axis=0)
    return np.array(shape[k]), unit(tangents[k])


def along_shape(shape: np.ndarray, T_from: np.ndarray, to_xy: np.ndarray, *, z_to: float,
                tangent_to: np.ndarray, heights: Heights,
                until_xy: np.ndarray | None = None) -> np.ndarray:
    """Leader poses (K, 4, 4) along V* at M_free to above ``to_xy``, then down to ``z_to``.

    The climb to M_free is a ramp of slope ``climb_slope`` along the shape, not a lift on the
    spot: lifting the head steeply next to a clip would drag the cable through the clip's slot
    around a sharp kink. With ``until_xy`` the walk along V* ends at the shape's point nearest
    it, and the head goes straight from there to above ``to_xy``.
    """
    arc = arc_length(shape)
    s_from = nearest_arc(shape, T_from[:2, 3])
    s_to = nearest_arc(shape, to_xy)
    if until_xy is not None:
        s_to = min(s_to, nearest_arc(shape, until_xy))
    z0 = float(T_from[2, 3])
    poses = [T_from]
    travelled = 0.0
    last = T_from[:2, 3]
    if s_to > s_from:
        tangents = np.gradient(shape, axis=0)
        for s in np.arange(s_from, s_to, PATH_STEP_M)[1:]:
            k = int(np.searchsorted(arc, s))
            travelled += float(np.linalg.norm(shape[k] - last))
            last = shape[k]
            z = min(heights.free_m, z0 + heights.climb_slope * travelled)
            poses.append(SurfacePose(shape[k], z - heights.entry_m, LEADER_EULER_RAD,
                                     unit(tangents[k]), heights.entry_m).T_board_tcp)
    travelled += float(np.linalg.norm(np.asarray(to_xy) - last))
    z_above = max(min(heights.free_m, z0 + heights.climb_slope * travelled), z_to)
    above = SurfacePose(to_xy, z_above - heights.entry_m, LEADER_EULER_RAD, unit(tangent_to),
                        heights.entry_m)
    poses.append(above.T_board_tcp)
    down = dataclasses.replace(above, z_d=z_to - heights.entry_m)
    poses.append(down.T_board_tcp)
    return continuous_yaw(np.array(poses))


def bridge_to(path: np.ndarray, head: np.ndarray, step_m: float) -> np.ndarray:
    """``path`` (N, 3), tail to head, carried on in a straight line to ``head`` (3,), [m].

    The overhead camera cannot see the cable inside the leader's fingers; with the single-cable
    assumption the visible path is carried on to the head (known from the arm's kinematics)
    along the chord the taut cable spans. The bridge's points lie ``step_m`` apart at the
    path's height; a path already ending within one step of the head is returned unchanged. A
    path that passes within two steps of the head before its end (the free end past a grasp,
    hanging from the hand) is cut at its point nearest the head first.
    """
    path = np.asarray(path, dtype=float)
    path = path[:bridge_kept(path, head, step_m)]
    end = np.r_[head[:2], path[-1, 2]]
    gap = float(np.linalg.norm(end - path[-1]))
    if gap <= step_m:
        return path.copy()
    t = np.linspace(0.0, 1.0, math.ceil(gap / step_m) + 1)[1:]
    return np.vstack([path, path[-1] + t[:, None] * (end - path[-1])])


def bridge_kept(path: np.ndarray, head: np.ndarray, step_m: float) -> int:
    """How many of ``path``'s (N, 3) first points :func:`bridge_to` keeps before its bridge.

    All of them, or (a path passing within two steps of ``head`` (3,) before its end) those up
    to its point nearest the head.
    """
    path = np.asarray(path, dtype=float)
    gaps = np.linalg.norm(path[:, :2] - np.asarray(head)[:2], axis=1)
    nearest = int(np.argmin(gaps))
    return nearest + 1 if gaps[nearest] <= 2.0 * step_m else len(path)


def carry_with_grasp(path: np.ndarray, support: np.ndarray, head_from: np.ndarray,
                     head_to: np.ndarray) -> np.ndarray:
    """``path`` (N, 3) [m] with its free span moved as the grasp moved the head.

    A cable held at ``support`` (3,) and at the head keeps, to first order, the shape of its
    free span while the hand carries the head from ``head_from`` to ``head_to`` (3,): the span
    turns and stretches about the support. The points past the one nearest the support are
    mapped by the plane similarity about the support that takes ``head_from`` to ``head_to``
    (heights kept); the points up to the support, held by it, stay. This is the estimate a
    failed look carries forward: the last S_t moved with the grasp's kinematics, not left where
    the cable lay before the carry. A head that was within 1 cm of the support (no lever to
    turn about) leaves the path unchanged.
    """
    path = np.array(path, dtype=float)
    s = np.asarray(support, dtype=float)[:2]
    a = np.asarray(head_from, dtype=float)[:2] - s
    b = np.asarray(head_to, dtype=float)[:2] - s
    if float(np.hypot(*a)) < 0.01:
        return path
    # The complex ratio b / a: a turn and a scale in the board plane.
    ratio = complex(*b) / complex(*a)
    k = int(np.argmin(np.linalg.norm(path[:, :2] - s, axis=1)))
    free = (path[k + 1:, 0] - s[0]) + 1j * (path[k + 1:, 1] - s[1])
    moved = free * ratio
    path[k + 1:, 0] = s[0] + moved.real
    path[k + 1:, 1] = s[1] + moved.imag
    return path


def wrist_turns(poses: np.ndarray) -> tuple[float, float]:
    """The least and most the tool turns about its z along ``poses`` (K, 4, 4), in [rad].

    Relative to the first pose, after :func:`continuous_yaw`: a grasp that holds the cable
    cannot turn half a turn, so the wrist must have room for these turns when it grasps.
    """
    poses = continuous_yaw(poses)
    steps = [tool_turn(a, b) for a, b in zip(poses[:-1], poses[1:], strict=True)]
    turns = np.cumsum([0.0, *steps])
    return float(turns.min()), float(turns.max())
