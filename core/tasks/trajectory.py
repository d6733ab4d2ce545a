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
from scipy.spatial.transform import Rotation, Slerp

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
        rotations = Rotation.from_matrix(T[:, :3, :3])
        angles = (rotations[:-1].inv() * rotations[1:]).magnitude()
        steps = np.linalg.norm(np.diff(T[:, :3, 3], axis=0), axis=1) + self.limits.radius_m * angles
        # Slerp needs strictly increasing knots: drop poses that repeat the previous one.
        keep = np.r_[True, steps > 1e-9]
        if keep.sum() == 1:
            keep[-1] = True
        T, rotations, steps = T[keep], rotations[keep], steps[keep[1:]]
        self._p = T[:, :3, 3]
        self._s = np.concatenate([[0.0], np.cumsum(steps)])
        self._slerp = Slerp(self._s, rotations) if self._s[-1] > 0.0 else None
        self._rotations = rotations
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
        """Pose (4, 4) and board-frame twist (6,) ([m/s], [rad/s]) at time ``t_s`` [s]."""
        s, ds = self._progress(t_s)
        T = self._pose(s)
        if ds == 0.0:
            return T, np.zeros(6)
        eps = min(1e-4, self.length_m * 1e-3)
        s0, s1 = max(s - eps, 0.0), min(s + eps, self.length_m)
        dp = np.array([
            np.interp(s1, self._s, self._p[:, k]) - np.interp(s0, self._s, self._p[:, k])
            for k in range(3)
        ]) / (s1 - s0)
        w = np.zeros(3)
        if self._slerp is not None:
            R0, R1 = self._slerp([s0, s1])
            w = (R1 * R0.inv()).as_rotvec() / (s1 - s0)
        return T, np.r_[dp, w] * ds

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

    def _pose(self, s: float) -> np.ndarray:
        T = np.eye(4)
        T[:3, 3] = [np.interp(s, self._s, self._p[:, k]) for k in range(3)]
        R = self._rotations[-1] if self._slerp is None else self._slerp([s])[0]
        T[:3, :3] = R.as_matrix()
        return T
