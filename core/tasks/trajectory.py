"""Timed TCP paths for the impedance-controlled arms: poses along a polyline, smooth in time.

A path is a sequence of TCP poses. Its length counts translation plus ``radius_m`` times the
rotation angle between consecutive poses, so that pure turns take time too; the path is run
with a trapezoidal speed profile (accelerate, cruise, decelerate) over that length, positions
linearly and orientations by slerp between the poses. Each tick the arm's impedance target is
set to the pose at that time with the path's velocity as feed-forward twist.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from core import validate
from core.errors import ParameterError


@dataclass(frozen=True)
class SpeedLimits:
    """Speed profile of a TCP path.

    Attributes:
        speed_m_s: Cruise speed along the path, in [m/s].
        accel_m_s2: Acceleration at the start and deceleration at the end, in [m/s^2].
        radius_m: Length a rotation of 1 rad counts as, in [m].
    """

    speed_m_s: float = 0.08
    accel_m_s2: float = 0.3
    radius_m: float = 0.1

    def __post_init__(self) -> None:
        validate.positive("speed_m_s", self.speed_m_s)
        validate.positive("accel_m_s2", self.accel_m_s2)
        validate.positive("radius_m", self.radius_m)


class PoseTrajectory:
    """A TCP path in the board frame, timed by :class:`SpeedLimits`.

    Args:
        poses: TCP poses along the path, the first where the arm is now.  # (K, 4, 4)
        limits: Speed profile.
        duration_s: Stretch the profile (lower the cruise speed) to last at least this long,
            in [s], so that moves of two arms holding the same cable end together.
    """

    def __init__(
        self, poses: np.ndarray, limits: SpeedLimits | None = None, duration_s: float = 0.0
    ) -> None:
        T = np.asarray(poses, dtype=float)
        if T.ndim != 3 or T.shape[1:] != (4, 4) or len(T) < 1 or not np.all(np.isfinite(T)):
            raise ParameterError(f"poses must be a finite (K >= 1, 4, 4) array, got {T.shape}")
        self.limits = limits or SpeedLimits()
        if len(T) == 1:
            T = np.concatenate([T, T])
        # Drop poses that repeat the previous one (zero-length segments), keep at least two.
        moved = np.r_[True, np.any(np.abs(np.diff(T, axis=0)) > 1e-12, axis=(1, 2))]
        moved[-1] = True
        T = T[moved]
        self._source = np.flatnonzero(moved).astype(float)  # (K',) indices into ``poses``
        rotations = Rotation.from_matrix(T[:, :3, :3])
        # Each segment's turn as a board-frame rotation vector: R_{k+1} = exp(turn_k) R_k.
        self._turns = (rotations[1:] * rotations[:-1].inv()).as_rotvec()  # (K-1, 3) [rad]
        steps = np.linalg.norm(np.diff(T[:, :3, 3], axis=0), axis=1) + self.limits.radius_m * (
            np.linalg.norm(self._turns, axis=1))
        self._p = T[:, :3, 3]
        self._R = rotations.as_matrix()
        self._s = np.concatenate([[0.0], np.cumsum(steps)])
        self.length_m = float(self._s[-1])
        v, a = self.limits.speed_m_s, self.limits.accel_m_s2
        # Short paths never reach cruise speed: a triangular profile.
        self._v = min(v, math.sqrt(a * self.length_m))
        if duration_s > 0.0 and self.length_m > 0.0:
            # Cruise speed v of the profile lasting T: L = v (T - v / a).
            root = duration_s**2 - 4.0 * self.length_m / a
            if root >= 0.0:
                self._v = min(self._v, 0.5 * a * (duration_s - math.sqrt(root)))
        self._t_acc = self._v / a
        self.duration_s = 0.0 if self.length_m == 0.0 else (
            self.length_m / self._v + self._t_acc
        )

    @property
    def end_pose(self) -> np.ndarray:
        """The last pose (4, 4)."""
        return self._pose(self.length_m)

    def at(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Pose (4, 4) and board-frame twist (6,) ([m/s], [rad/s]) at time ``t_s`` [s].

        Within a segment the position moves linearly and the orientation turns at a constant
        rate about the segment's fixed axis (a slerp), so the twist is the segment's
        translation and rotation per unit arc length times the arc-length rate.
        """
        s, ds = self._progress(t_s)
        T = self._pose(s)
        if ds == 0.0:
            return T, np.zeros(6)
        k, _ = self._segment(s)
        length = self._s[k + 1] - self._s[k]
        dp = (self._p[k + 1] - self._p[k]) / length
        return T, np.r_[dp, self._turns[k] / length] * ds

    def index_at(self, t_s: float) -> float:
        """Where along the given ``poses`` the path is at time ``t_s`` [s], as a fractional index.

        Lets a caller move something that was sampled with the poses (e.g. the joint states
        they came from) in step with the path.
        """
        k, f = self._segment(self._progress(t_s)[0])
        return float(self._source[k] + f * (self._source[k + 1] - self._source[k]))

    def _progress(self, t_s: float) -> tuple[float, float]:
        """Arc length and its rate at time ``t_s`` of the trapezoidal profile."""
        if self.length_m == 0.0 or t_s >= self.duration_s:
            return self.length_m, 0.0
        t = max(t_s, 0.0)
        a, v, ta, total = self.limits.accel_m_s2, self._v, self._t_acc, self.duration_s
        if t < ta:
            return 0.5 * a * t * t, a * t
        if t > total - ta:
            r = total - t
            return self.length_m - 0.5 * a * r * r, a * r
        return 0.5 * a * ta * ta + v * (t - ta), v

    def _segment(self, s: float) -> tuple[int, float]:
        """Index of the segment holding arc length ``s`` and the fraction of it covered."""
        k = int(np.clip(np.searchsorted(self._s, s, side="right") - 1, 0, len(self._s) - 2))
        length = self._s[k + 1] - self._s[k]
        return k, float(np.clip((s - self._s[k]) / length, 0.0, 1.0)) if length > 0.0 else 0.0

    def _pose(self, s: float) -> np.ndarray:
        T = np.eye(4)
        k, f = self._segment(s)
        T[:3, 3] = self._p[k] + f * (self._p[k + 1] - self._p[k])
        T[:3, :3] = _rodrigues(f * self._turns[k]) @ self._R[k]
        return T


def _rodrigues(rotvec: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of a rotation vector [rad] (scipy's Rotation costs ~0.5 ms)."""
    angle = math.sqrt(float(rotvec @ rotvec))
    if angle < 1e-12:
        return np.eye(3)
    x, y, z = rotvec / angle
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)
