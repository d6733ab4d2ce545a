"""Pose selection of the shape-tracking skill (paper, "Shape Tracking Skill").

Every end-effector pose is the paper's ``p' = ((x', z'_d), w')``: a point ``x'`` on the board
plane M, a height ``z'_d`` above the fixture tops M_fixture (``z = z_f + z'_d`` in the board
frame), and Euler angles ``w' = (w_x', w_y', w_z')`` of the TCP in a DLO frame (x' along the
cable, tail to head; z' the normal of M, up; y' = z' x x'), extrinsic x-y-z:
``R_dlo_tcp = Rz(w_z') Ry(w_y') Rx(w_x')``.

For fixture psi_i, with both polylines ordered from the cable's tail (the routed part) to its
head (the leader's end):

- Leader: ``x'_1`` is where the desired shape V* leaves the circle of radius
  ``leader_distance_m`` around psi_i, beyond psi_i. ``z'_d`` is ``d(M_free, M_fixture)`` while
  moving and 0 at the fixture. The DLO frame is V*'s tangent frame at ``x'_1`` (the leader
  "maintains its heading to S*") and ``w'_1 = (pi, 0, 0)``: the flange normal to M, the
  gripper's x axis along the shape (fingers closing across it).
- Follower: ``x'_2`` is where the observed cable V_t leaves the circle of radius ``l_p``
  around psi_i on the other (tail) side. Its angles are taken in the *leader's* DLO frame, so
  the follow constraint ``w_x'2 = w_x'1``, ``w_z'2 = w_z'1`` makes the two grippers parallel
  (on a curved cable the follower's fingers close across the stretched segment rather than the
  local tangent, which is what clip fixing pulls straight anyway). The free angle ``w_y'2``
  tilts the gripper about the finger axis y'.
- ``w_y'2`` solves the paper's eq. collision_plane: maximise ``sum_k b_k . n_k / |n_k|`` over
  the obstacles k in {leader, psi_i, psi_(i-1)}. With the follow constraint every obstacle's
  Y'-Z' plane is parallel to the follower's (normal x'), which is the paper's step from
  eq. collision to eq. collision_plane. b_k points from the follower's end effector to plane k;
  the end effector that moves with the tilt is taken at the flange, ``wrist_offset_m`` up the
  tool axis from the TCP, and each n_k is oriented from the grasp point toward its obstacle,
  so every term is the flange's clearance on the follower's side of that plane. The sum is
  ``C - L sin(w_y'2) (x' . sum_k n_k)``: monotonic in the tilt, so the optimum is
  ``-sign(x' . sum_k n_k) * max_tilt_rad`` (0 when the planes balance out), i.e. the flange
  leans away from the side with more obstacles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.spatial.transform import Rotation

from core import validate
from core.errors import ParameterError, PlanningError
from core.shape.curve import arc_length

Phase = Literal["moving", "at_fixture"]
PHASES: tuple[str, ...] = ("moving", "at_fixture")

#: Leader's Euler angles in its DLO frame: flange normal to M, gripper x along the shape.
LEADER_EULER_RAD = (math.pi, 0.0, 0.0)
#: Distance from ``panda_hand_tcp`` back to the flange ``panda_link8`` along the tool axis [m].
PANDA_TCP_TO_FLANGE_M = 0.1034
_BALANCE_EPS = 1e-9


@dataclass(frozen=True)
class TrackingParams:
    """Distances and heights of the shape-tracking poses.

    Attributes:
        leader_distance_m: Distance of the leader's target ``x'_1`` from psi_i, in [m].
        grasp_distance_m: The paper's ``l_p``: distance of the follower's grasp point ``x'_2``
            from psi_i, in [m].
        fixture_height_m: ``z_f = d(M_fixture, M)``, the height of the fixture tops, in [m].
        free_height_m: ``d(M_free, M)``, the collision-free travel height above M, in [m].
        max_tilt_rad: Largest follower tilt ``|w_y'2|`` the optimisation may choose, in [rad].
        wrist_offset_m: Distance from the TCP up the tool axis to the end-effector point whose
            plane distances are maximised (default: the flange), in [m].
    """

    leader_distance_m: float = 0.12
    grasp_distance_m: float = 0.08
    fixture_height_m: float = 0.03
    free_height_m: float = 0.12
    max_tilt_rad: float = math.radians(45.0)
    wrist_offset_m: float = PANDA_TCP_TO_FLANGE_M

    def __post_init__(self) -> None:
        validate.positive("leader_distance_m", self.leader_distance_m)
        validate.positive("grasp_distance_m", self.grasp_distance_m)
        validate.non_negative("fixture_height_m", self.fixture_height_m)
        validate.positive("free_height_m", self.free_height_m)
        if self.free_height_m <= self.fixture_height_m:
            raise ParameterError(
                f"free_height_m ({self.free_height_m:g} m) must exceed fixture_height_m "
                f"({self.fixture_height_m:g} m): d(M_free, M) > d(M_fixture, M)"
            )
        validate.in_range("max_tilt_rad", self.max_tilt_rad, 0.0, math.pi / 3)
        validate.positive("wrist_offset_m", self.wrist_offset_m)

    def clearance_height(self, phase: Phase) -> float:
        """The paper's ``z'_d`` for ``phase``: ``d(M_free, M_fixture)`` moving, 0 at a fixture."""
        if phase not in PHASES:
            raise ParameterError(f"phase must be one of {PHASES}, got {phase!r}")
        return self.free_height_m - self.fixture_height_m if phase == "moving" else 0.0


@dataclass(frozen=True)
class SurfacePose:
    """An end-effector pose ``p' = ((x', z'_d), w')`` in the DLO frame at ``x'``.

    Attributes:
        x: Position ``x'`` on M, board frame, in [m].  # (2,)
        z_d: Height ``z'_d`` above M_fixture, in [m].
        w: Euler angles ``(w_x', w_y', w_z')`` of the TCP in the DLO frame, in [rad].  # (3,)
        tangent: Unit x' axis (tail to head) of the DLO frame ``w`` is expressed in, board
            frame; for the follower, the leader's.  # (2,)
        fixture_height_m: Height ``z_f`` of M_fixture above M, in [m].
    """

    x: np.ndarray
    z_d: float
    w: np.ndarray
    tangent: np.ndarray
    fixture_height_m: float

    def __post_init__(self) -> None:
        for name in ("x", "w", "tangent"):
            value = np.array(getattr(self, name), dtype=float)
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def R_board_dlo(self) -> np.ndarray:
        """Rotation (3, 3) of the DLO frame at ``x'``: columns x', y' = z' x x', z' = up."""
        tx, ty = self.tangent
        return np.array([[tx, -ty, 0.0], [ty, tx, 0.0], [0.0, 0.0, 1.0]])

    @property
    def R_board_tcp(self) -> np.ndarray:
        """TCP orientation (3, 3) in the board frame: ``R_board_dlo Rz(w_z) Ry(w_y) Rx(w_x)``."""
        return self.R_board_dlo @ Rotation.from_euler("xyz", self.w).as_matrix()

    @property
    def position_m(self) -> np.ndarray:
        """TCP position (3,) in the board frame, ``(x', z_f + z'_d)``, in [m]."""
        return np.r_[self.x, self.fixture_height_m + self.z_d]

    @property
    def T_board_tcp(self) -> np.ndarray:
        """TCP pose (4, 4) in the board frame, the IK target."""
        T = np.eye(4)
        T[:3, :3] = self.R_board_tcp
        T[:3, 3] = self.position_m
        return T


@dataclass(frozen=True)
class ObstaclePlane:
    """The Y'-Z' plane of one obstacle of the follower (the leader or a fixture).

    Attributes:
        name: ``leader`` or the fixture's index as ``psi_<i>``.
        point: A point of the plane (the obstacle's position), board frame, in [m].  # (3,)
        normal: Unit horizontal normal, the common x' axis oriented from the follower's grasp
            point toward the obstacle.  # (3,)
    """

    name: str
    point: np.ndarray
    normal: np.ndarray

    def __post_init__(self) -> None:
        for attr in ("point", "normal"):
            value = np.array(getattr(self, attr), dtype=float)
            value.setflags(write=False)
            object.__setattr__(self, attr, value)

    def clearance(self, point_m: np.ndarray) -> float:
        """``b . n / |n|`` for ``b`` from ``point_m`` (3,) to the plane, in [m]."""
        return float((self.point - np.asarray(point_m, dtype=float)) @ self.normal)


@dataclass(frozen=True)
class TrackingPoses:
    """The leader's and follower's poses for one fixture.

    Attributes:
        fixture_index: Index i of psi_i in the fixture sequence.
        phase: ``moving`` (at ``d(M_free, M_fixture)`` above M_fixture) or ``at_fixture``.
        leader: Leader pose ``p'_1``.
        follower: Follower pose ``p'_2``.
        leader_arc_m: Arc length of ``x'_1`` along V*, in [m].
        grasp_arc_m: Arc length of ``x'_2`` along V_t, in [m].
        obstacles: The planes the follower's tilt keeps away from.
        tilt_objective_m: Value of eq. collision_plane at the chosen tilt, in [m].
    """

    fixture_index: int
    phase: Phase
    leader: SurfacePose
    follower: SurfacePose
    leader_arc_m: float
    grasp_arc_m: float
    obstacles: tuple[ObstaclePlane, ...]
    tilt_objective_m: float


def tracking_poses(
    desired_xy: np.ndarray,
    observed_xy: np.ndarray,
    fixtures_xy: np.ndarray,
    index: int,
    *,
    params: TrackingParams | None = None,
    phase: Phase = "moving",
) -> TrackingPoses:
    """Both arms' poses for fixture ``index`` (the paper's ``(p^i_1, p^i_2)``).

    Args:
        desired_xy: Desired shape V*, board frame, tail to head, in [m].  # (N, 2)
        observed_xy: Observed cable V_t, board frame, tail to head, in [m].  # (M, 2)
        fixtures_xy: Fixture positions psi in routing order, board frame, in [m].  # (F, 2)
        index: Index i of the current fixture psi_i.
        params: Distances and heights.
        phase: ``moving`` or ``at_fixture`` (sets ``z'_d``).

    Returns:
        The poses, with the follower's tilt from eq. collision_plane.

    Raises:
        PlanningError: V* ends inside the leader's circle, or V_t does not come within ``l_p``
            of psi_i or has no point at ``l_p`` on its tail side.
    """
    params = params or TrackingParams()
    z_d = params.clearance_height(phase)
    desired = _polyline("desired_xy", desired_xy)
    observed = _polyline("observed_xy", observed_xy)
    fixtures = np.asarray(fixtures_xy, dtype=float).reshape(-1, 2)
    if not 0 <= index < len(fixtures):
        raise ParameterError(f"index must be in [0, {len(fixtures) - 1}], got {index}")
    psi = fixtures[index]

    x1, arc1, t1 = circle_exit(desired, psi, params.leader_distance_m, forward=True)
    leader = SurfacePose(x1, z_d, LEADER_EULER_RAD, t1, params.fixture_height_m)
    x2, arc2, _ = circle_exit(observed, psi, params.grasp_distance_m, forward=False)

    planes = [_plane("leader", leader.position_m, t1, x2)]
    for k in (index, index - 1):
        if k >= 0:
            point = np.r_[fixtures[k], params.fixture_height_m]
            planes.append(_plane(f"psi_{k}", point, t1, x2))
    w_y = best_tilt(planes, t1, params.max_tilt_rad)
    wx, _, wz = leader.w
    follower = SurfacePose(x2, z_d, (wx, w_y, wz), t1, params.fixture_height_m)
    objective = plane_objective(planes, follower, params.wrist_offset_m)
    return TrackingPoses(
        fixture_index=index, phase=phase, leader=leader, follower=follower, leader_arc_m=arc1,
        grasp_arc_m=arc2, obstacles=tuple(planes), tilt_objective_m=objective,
    )


def best_tilt(planes: list[ObstaclePlane], tangent: np.ndarray, max_tilt_rad: float) -> float:
    """The ``w_y'`` in [-max_tilt, max_tilt] maximising eq. collision_plane (see module doc).

    Args:
        planes: The obstacles' Y'-Z' planes, normals oriented toward each obstacle.
        tangent: The x' axis (2,) of the frame the tilt is taken in (the leader's).
        max_tilt_rad: Bound of the tilt, in [rad].
    """
    # The flange moves by L sin(w) along x', so the sum falls with slope L (x' . sum n_k).
    slope = float(np.r_[tangent, 0.0] @ np.sum([p.normal for p in planes], axis=0))
    if abs(slope) < _BALANCE_EPS:
        return 0.0
    return -math.copysign(max_tilt_rad, slope)


def plane_objective(planes: list[ObstaclePlane], pose: SurfacePose, wrist_offset_m: float) -> float:
    """Eq. collision_plane: summed clearances of the pose's flange point to the planes, in [m]."""
    tool_z = pose.R_board_tcp[:, 2]
    flange = pose.position_m - wrist_offset_m * tool_z
    return float(sum(p.clearance(flange) for p in planes))


def circle_exit(
    points: np.ndarray, center: np.ndarray, radius: float, *, forward: bool
) -> tuple[np.ndarray, float, np.ndarray]:
    """Where a polyline leaves the circle around ``center``, walking from its closest point.

    Args:
        points: Polyline (N, 2), in [m].
        center: Circle centre (2,), in [m].
        radius: Circle radius, in [m].
        forward: Walk toward the polyline's end (True) or its start (False).

    Returns:
        The exit point (2,), its arc length in [m], and the unit tangent (2,) there (pointing
        toward the polyline's end).

    Raises:
        PlanningError: The closest point is not inside the circle, or the polyline ends inside.
    """
    radius = validate.positive("radius", radius)
    arc = arc_length(points)
    seg, u, closest = _closest(points, center)
    gap = float(np.linalg.norm(closest - center))
    if gap >= radius:
        raise PlanningError(
            f"the polyline passes {gap * 1000:.1f} mm from ({center[0]:.3f}, {center[1]:.3f}) m, "
            f"not inside the {radius * 1000:.1f} mm circle a pose is chosen on"
        )
    # Walk segment by segment from the closest point; the first one ending outside the circle
    # holds the exit, found by solving |a + t (b - a) - c| = r for t in its remaining part.
    order = range(seg, len(points) - 1) if forward else range(seg, -1, -1)
    for i in order:
        a, b = points[i], points[i + 1]
        start = closest if i == seg else (a if forward else b)
        end = b if forward else a
        if np.linalg.norm(end - center) < radius:
            continue
        t = _exit_fraction(start, end, center, radius)
        point = start + t * (end - start)
        direction = b - a
        s = arc[i] + float(np.linalg.norm(point - a))
        return point, s, direction / np.linalg.norm(direction)
    side = "end" if forward else "start"
    raise PlanningError(
        f"the polyline's {side} lies within {radius * 1000:.1f} mm of "
        f"({center[0]:.3f}, {center[1]:.3f}) m: no pose at that distance on that side"
    )


def _closest(points: np.ndarray, p: np.ndarray) -> tuple[int, float, np.ndarray]:
    """Segment index, fraction along it and the polyline's point closest to ``p``."""
    a, d = points[:-1], np.diff(points, axis=0)
    t = np.clip(np.einsum("ij,ij->i", p - a, d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
    foot = a + t[:, None] * d
    i = int(np.argmin(np.linalg.norm(foot - p, axis=1)))
    return i, float(t[i]), foot[i]


def _exit_fraction(a: np.ndarray, b: np.ndarray, c: np.ndarray, r: float) -> float:
    """Largest t in [0, 1] with |a + t (b - a) - c| = r, for a inside and b on/outside."""
    d, f = b - a, a - c
    qa, qb, qc = d @ d, 2.0 * f @ d, f @ f - r * r
    return float(np.clip((-qb + math.sqrt(max(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa), 0.0, 1.0))


def _plane(
    name: str, point: np.ndarray, tangent: np.ndarray, grasp_xy: np.ndarray
) -> ObstaclePlane:
    normal = np.r_[tangent, 0.0]
    if (point[:2] - grasp_xy) @ tangent < 0.0:
        normal = -normal
    return ObstaclePlane(name, point, normal)


def _polyline(name: str, points: np.ndarray) -> np.ndarray:
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2 or not np.all(np.isfinite(p)):
        raise ParameterError(f"{name} must be a finite (N >= 2, 2) polyline, got shape {p.shape}")
    keep = np.r_[True, np.any(np.diff(p, axis=0) != 0.0, axis=1)]
    if keep.sum() < 2:
        raise ParameterError(f"{name} has fewer than 2 distinct points")
    return p[keep]

