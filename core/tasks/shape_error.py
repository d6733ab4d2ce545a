"""How far the routed cable lies from the desired shape, in the board plane.

The cable usually extends past the shape at both ends (the tail through the assistive fixture,
the free end beyond the leader's last grasp), so only its part between the points nearest to the
shape's two ends is compared. Both directions count: the mean is taken over the desired shape's
samples (distance to the cable), the maximum over both the shape's samples and that cable part's
vertices (distance to the other curve), so a bulge of the cable shows even where the shape is
covered.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.errors import ParameterError
from core.shape.curve import arc_length, point_to_polyline, resample


@dataclass(frozen=True)
class ShapeErrorResult:
    """Distances between the routed cable and the desired shape, in [m].

    Attributes:
        mean_m: Mean distance from the desired shape's samples to the cable.
        max_m: Largest distance either way (shape to cable, compared cable part to shape).
    """

    mean_m: float
    max_m: float

    def to_dict(self) -> dict:
        """``{"mean": m, "max": m}``."""
        return {"mean": float(self.mean_m), "max": float(self.max_m)}


def shape_error(
    cable_xy: np.ndarray, desired_xy: np.ndarray, step_m: float = 0.005
) -> ShapeErrorResult:
    """Compare the cable's centre line with the desired shape (see the module docstring).

    Args:
        cable_xy: Cable vertices in the board plane, tail to head or reversed, in [m].  # (V, 2)
        desired_xy: Desired shape S*, in [m].  # (N, 2)
        step_m: Arc-length step both curves are resampled at before comparing, in [m].

    Returns:
        Mean and max distance.

    Raises:
        ParameterError: A curve is not a finite (>= 2, 2) polyline.
    """
    cable = _curve("cable_xy", cable_xy)
    desired = _curve("desired_xy", desired_xy)
    cable = resample(cable, min(step_m, float(arc_length(cable)[-1]) / 2))
    desired = resample(desired, min(step_m, float(arc_length(desired)[-1]) / 2))
    i, j = sorted(int(np.argmin(np.linalg.norm(cable - end, axis=1))) for end in desired[[0, -1]])
    part = cable[i : j + 1] if j > i else cable
    to_cable = point_to_polyline(desired, cable)
    to_shape = point_to_polyline(part, desired)
    return ShapeErrorResult(float(to_cable.mean()), float(max(to_cable.max(), to_shape.max())))


def _curve(name: str, value: np.ndarray) -> np.ndarray:
    p = np.asarray(value, dtype=float)
    if p.ndim != 2 or p.shape[1] < 2 or len(p) < 2 or not np.all(np.isfinite(p)):
        raise ParameterError(f"{name} must be a finite (N >= 2, 2) polyline, got {p.shape}")
    return p[:, :2]
