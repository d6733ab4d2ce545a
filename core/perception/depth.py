"""The cable's centre-line height from a depth image registered with the colour image.

The paper's overhead camera is RGB-D (Kinect-like): besides colour it reports, per pixel, the
z-depth in [m], the distance along the optical axis (``mujoco.Renderer`` with depth rendering
enabled gives the same). Along the traced path V_t this gives the cable's height, which the
board-plane mapping cannot: a cable hanging between clips or grippers lies centimetres off any
one plane. For each path pixel:

1. :func:`window_median_depth`: the median depth over the cable-mask pixels in a small window
   around it. Silhouette pixels mix the cable's colour with the background, so the mask's rim
   carries depths of the board (or table) behind the cable; the median discards them. The
   window also sees the tube's flanks, which lie deeper than its top: at the work cell's
   1.2 mm/px the median reads about 0.2 mm deeper than the top (measured on renders; left
   uncorrected, well inside the tracker's targets).
2. :meth:`core.perception.camera.PinholeCamera.pixels_at_depth`: the pixel's ray at that depth
   meets the cable's surface.
3. :func:`centre_line_heights`: the ray through the silhouette's mid-line passes through the
   cable's axis (the plane through the eye and the axis bisects the silhouette's two tangent
   planes), and it enters the tube ``r / sin(theta)`` before the axis, ``theta`` the angle
   between the ray and the cable. Seen straight down on a level cable this is the radius below
   the top surface; off the image centre the step is along the slanted ray, which also moves
   the point sideways onto the axis.
4. :func:`reject_outliers`: where a visible piece ends against an occluder (a gripper's
   edge), the mask's last pixels mix the cable's colour with the occluder's and carry its
   depth, centimetres above the cable. Heights further than a tolerance from the running
   median along the path are dropped.
5. :func:`fill_gaps`: path pixels without a depth (bridges across occlusions, where the camera
   sees no cable, and dropped outliers) get their height linearly interpolated in arc length
   between the measured points on either side, constant beyond the first and last.
"""

from __future__ import annotations

import numpy as np

from core.errors import ParameterError
from core.perception.camera import PinholeCamera
from core.validate import at_least, positive

# Half span, in path samples (about 1 px apart), of the chord taken as the cable's direction.
_TANGENT_SPAN = 3
# Half span, in path samples, of the running median the outliers are judged against: about
# 1 cm at the work cell's 1.2 mm/px, over twice as long as an occluder's contaminated rim.
_MEDIAN_SPAN = 8


def check_depth_image(depth_m: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """A depth image as a float array, checked against the camera's image size.

    Args:
        depth_m: Z-depth per pixel in [m].  # (H, W)
        shape: The camera's (height, width) in [px].

    Returns:
        The depths as float64.  # (H, W)

    Raises:
        ParameterError: Wrong shape, not floating point, or a depth that is not finite and > 0.
    """
    depth = np.asarray(depth_m)
    if depth.shape != tuple(shape):
        raise ParameterError(
            f"depth image shape {depth.shape} does not match the camera's (height, width) "
            f"{tuple(shape)}"
        )
    if not np.issubdtype(depth.dtype, np.floating):
        # Sensors often deliver uint16 millimetres; taking those as metres would be silent.
        raise ParameterError(
            f"depth image must hold float depths in [m], got dtype {depth.dtype} (convert "
            "integer sensor units, e.g. uint16 millimetres, first)"
        )
    depth = depth.astype(float)
    bad = ~np.isfinite(depth) | (depth <= 0.0)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise ParameterError(
            f"depth image must be finite depths > 0 in [m]; {int(bad.sum())} pixels are not, "
            f"first at (row {row}, col {col}): {depth[row, col]!r}"
        )
    return depth


def window_median_depth(
    depth_m: np.ndarray, mask: np.ndarray, uv_px: np.ndarray, window_px: int
) -> np.ndarray:
    """Median depth of the mask pixels in a square window around each pixel position.

    Args:
        depth_m: Z-depth image in [m].  # (H, W)
        mask: Cable mask, nonzero = cable.  # (H, W)
        uv_px: Pixel positions (col, row); each window is centred on the nearest pixel.  # (K, 2)
        window_px: Half width of the window in [px]: (2 w + 1)^2 pixels, clipped at the image
            border.

    Returns:
        Median depth in [m], NaN where the window holds no mask pixel.  # (K,)
    """
    w = at_least("window_px", window_px, 0)
    h_px, w_px = depth_m.shape
    col, row = np.rint(np.asarray(uv_px, dtype=float)).astype(int).T
    offsets = np.arange(-w, w + 1)
    rows = np.clip(row[:, None, None] + offsets[None, :, None], 0, h_px - 1)
    cols = np.clip(col[:, None, None] + offsets[None, None, :], 0, w_px - 1)
    rows, cols = np.broadcast_arrays(rows, cols)
    rows, cols = rows.reshape(len(row), -1), cols.reshape(len(col), -1)
    samples = np.where(mask[rows, cols] > 0, depth_m[rows, cols], np.nan)
    out = np.full(len(row), np.nan)
    some = ~np.all(np.isnan(samples), axis=1)
    out[some] = np.nanmedian(samples[some], axis=1)
    return out


def centre_line_heights(
    camera: PinholeCamera,
    uv_px: np.ndarray,
    surface_depth_m: np.ndarray,
    path_board: np.ndarray,
    radius_m: float,
) -> np.ndarray:
    """Height of the cable's axis behind path pixels whose surface depth is known.

    Args:
        camera: The depth camera's pinhole model.
        uv_px: Path pixels on the silhouette's mid-line (col, row), in path order.  # (K, 2)
        surface_depth_m: Z-depth of the cable's surface at each pixel in [m], NaN where
            unknown.  # (K,)
        path_board: The path's points in the board frame, in order, from which the cable's
            direction is taken (taken horizontal: any plane mapping of the path will do; the
            slope of a hanging cable changes ``sin(theta)`` by a few percent at most).  # (K, 3)
        radius_m: Cable radius in [m].

    Returns:
        Board-frame z of the axis point on each pixel's ray in [m], NaN where the depth is
        unknown.  # (K,)
    """
    radius = positive("radius_m", radius_m)
    depth = np.asarray(surface_depth_m, dtype=float)
    heights = np.full(len(depth), np.nan)
    known = np.isfinite(depth)
    if not known.any():
        return heights
    uv = np.asarray(uv_px, dtype=float)[known]
    surface = camera.pixels_at_depth(uv, depth[known])
    rays = camera.rays_board(uv)
    tangent = _horizontal_tangents(np.asarray(path_board, dtype=float)[:, :2])[known]
    # For a horizontal tangent sin(theta) >= cos(ray's angle from vertical): no blow-up.
    sin_theta = np.linalg.norm(np.cross(rays, tangent), axis=1)
    axis = surface + (radius / sin_theta)[:, None] * rays
    heights[known] = axis[:, 2]
    return heights


def reject_outliers(heights_m: np.ndarray, tolerance_m: float) -> np.ndarray:
    """Drop heights that stray from the running median along the path.

    Args:
        heights_m: Heights along the path in path order, NaN where unknown, in [m].  # (K,)
        tolerance_m: Largest accepted distance from the median of the known heights within
            a few path samples either side, in [m].

    Returns:
        The heights with the outliers set to NaN.  # (K,)
    """
    tolerance = positive("tolerance_m", tolerance_m)
    heights = np.asarray(heights_m, dtype=float)
    padded = np.pad(heights, _MEDIAN_SPAN, constant_values=np.nan)
    windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * _MEDIAN_SPAN + 1)
    known = np.isfinite(heights)  # each known height's window holds at least itself
    median = np.full(len(heights), np.nan)
    median[known] = np.nanmedian(windows[known], axis=1)
    return np.where(np.abs(heights - median) <= tolerance, heights, np.nan)


def fill_gaps(s: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Fill NaNs by linear interpolation in ``s`` between the finite values around them.

    Args:
        s: Increasing positions along the path (e.g. arc length).  # (K,)
        values: Values with NaN where unknown, at least one finite.  # (K,)

    Returns:
        The values, NaNs replaced; beyond the first and last finite value they are held
        constant.  # (K,)

    Raises:
        ParameterError: No value is finite.
    """
    values = np.asarray(values, dtype=float)
    known = np.isfinite(values)
    if not known.any():
        raise ParameterError("no finite value to interpolate from")
    return np.where(known, values, np.interp(s, s[known], values[known]))


def _horizontal_tangents(path_xy: np.ndarray) -> np.ndarray:
    """Unit horizontal directions (K, 3) of a path from chords over a few samples each side."""
    k = np.arange(len(path_xy))
    ahead = path_xy[np.minimum(k + _TANGENT_SPAN, len(k) - 1)]
    behind = path_xy[np.maximum(k - _TANGENT_SPAN, 0)]
    chord = ahead - behind
    chord /= np.maximum(np.linalg.norm(chord, axis=1, keepdims=True), 1e-12)
    return np.column_stack([chord, np.zeros(len(k))])
