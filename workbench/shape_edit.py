"""Editing a drawn shape: control points on plane M and the interpolating spline through them.

Pure functions on ``(K, 2)`` arrays in the board frame [m]; the workbench state calls them under
its lock, and tests call them without a server.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import make_interp_spline

from core.errors import ShapeError
from core.shape.curve import arc_length, resample

PREVIEW_STEP_M = 0.002  # spacing of the spline preview, well below the planner's 5 mm step
PICK_RADIUS_M = 0.02  # a click this close to a control point picks it
MAX_CONTROL_POINTS = 400
_RAY_EPS = 1e-9


def intersect_plane_m(
    ray_origin: tuple[float, float, float], ray_direction: tuple[float, float, float]
) -> np.ndarray | None:
    """Where a click ray meets plane M (z = 0), as board (x, y) in [m]; None if it misses.

    Args:
        ray_origin: Camera-space ray origin in the board frame, in [m].
        ray_direction: Ray direction in the board frame (any length).
    """
    origin = np.asarray(ray_origin, dtype=float)
    direction = np.asarray(ray_direction, dtype=float)
    if abs(direction[2]) < _RAY_EPS:
        return None
    s = -origin[2] / direction[2]
    if s <= 0.0:
        return None
    return (origin + s * direction)[:2]


def nearest_point(points: np.ndarray, xy: np.ndarray, radius: float = PICK_RADIUS_M) -> int | None:
    """Index of the control point nearest ``xy`` if within ``radius`` [m], else None."""
    if len(points) == 0:
        return None
    distances = np.linalg.norm(points - np.asarray(xy, dtype=float), axis=1)
    i = int(np.argmin(distances))
    return i if distances[i] <= radius else None


def add_point(points: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Append ``xy`` to the end of the shape; raises ShapeError beyond MAX_CONTROL_POINTS."""
    if len(points) >= MAX_CONTROL_POINTS:
        raise ShapeError(f"a drawn shape holds at most {MAX_CONTROL_POINTS} control points")
    return np.vstack([points.reshape(-1, 2), np.asarray(xy, dtype=float).reshape(1, 2)])


def insert_point(points: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Insert ``xy`` into the segment of the control polygon nearest to it.

    With fewer than two points, or when ``xy`` lies beyond an end (its nearest point on the
    polygon is an end point and it is not between the ends), the point extends the shape at that
    end, so a click past the start prepends. Raises ShapeError beyond MAX_CONTROL_POINTS.
    """
    pts = points.reshape(-1, 2)
    if len(pts) >= MAX_CONTROL_POINTS:
        raise ShapeError(f"a drawn shape holds at most {MAX_CONTROL_POINTS} control points")
    p = np.asarray(xy, dtype=float).reshape(2)
    if len(pts) < 2:
        return np.vstack([pts, p[None]])
    a, b = pts[:-1], pts[1:]
    ab = b - a
    denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
    s = np.einsum("ij,ij->i", p - a, ab) / denom
    nearest = a + np.clip(s, 0.0, 1.0)[:, None] * ab
    k = int(np.argmin(np.linalg.norm(nearest - p, axis=1)))
    if k == 0 and s[0] < 0.0:
        return np.vstack([p[None], pts])
    if k == len(ab) - 1 and s[-1] > 1.0:
        return np.vstack([pts, p[None]])
    return np.insert(pts, k + 1, p, axis=0)


def outside_board(points: np.ndarray, size_m: tuple[float, float], margin_m: float = 0.0) -> int:
    """How many of ``points`` (N, 2) [m] lie outside the board [0, L] x [0, W] grown by margin."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    length, width = size_m
    inside = (
        (pts[:, 0] >= -margin_m)
        & (pts[:, 0] <= length + margin_m)
        & (pts[:, 1] >= -margin_m)
        & (pts[:, 1] <= width + margin_m)
    )
    return int(np.count_nonzero(~inside))


def move_point(points: np.ndarray, index: int, xy: np.ndarray) -> np.ndarray:
    """Return a copy with control point ``index`` moved to ``xy``."""
    _check_index(points, index)
    out = points.copy()
    out[index] = np.asarray(xy, dtype=float)
    return out


def delete_point(points: np.ndarray, index: int) -> np.ndarray:
    """Return a copy without control point ``index``."""
    _check_index(points, index)
    return np.delete(points, index, axis=0)


def _check_index(points: np.ndarray, index: int) -> None:
    if not 0 <= index < len(points):
        raise ShapeError(f"control point {index} does not exist (the shape has {len(points)})")


def control_points_from_curve(curve: np.ndarray, spacing: float = 0.01) -> np.ndarray:
    """Control points every ~``spacing`` [m] along a loaded curve (ends kept).

    Sampled uniformly by arc length, not picked among the file's vertices, so a sparse polyline's
    corners are followed closely by the spline through them.
    """
    curve = np.asarray(curve, dtype=float).reshape(-1, 2)
    length = float(arc_length(curve)[-1])
    if length <= 0.0:
        raise ShapeError("the shape has zero length")
    return resample(curve, max(spacing, length / (MAX_CONTROL_POINTS - 1)))


def spline_through(points: np.ndarray, step: float = PREVIEW_STEP_M) -> np.ndarray:
    """The interpolating spline through the control points, sampled every ~``step`` [m].

    Cubic with chord-length parameters from 4 points on (quadratic for 3, straight for 2), so
    the curve passes through every point the user placed. Fewer than 2 distinct points give the
    points themselves.  # (M, 2)
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) > 1:
        keep = np.concatenate(([True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-6))
        pts = pts[keep]
    if len(pts) < 2:
        return pts
    chord = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))))
    spline = make_interp_spline(chord, pts, k=min(3, len(pts) - 1))
    samples = max(2, int(np.ceil(chord[-1] / step)) + 1)
    return spline(np.linspace(0.0, chord[-1], samples))
