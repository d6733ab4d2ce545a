"""Sub-pixel centre line of a stroke: a skeleton path moved onto the middle of the mask.

The skeleton of a thinned mask wanders within the stroke and leaves ragged ends. The path is
smoothed along its index; each point then moves along its normal to the centroid of the
stroke's cross-section, and the ends are re-extended along their tangents to the centres of the
stroke's rounded caps. Coordinates are pixels as (col, row) floats, pixel centres at integers.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from scipy.ndimage import convolve1d

from core.shape.curve import resample


def smooth_path(points: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian-smooth a path along its index, padding by point reflection at the ends.

    Point reflection (``2 p0 - p_k``) keeps straight paths and their end points exactly.
    """
    if sigma <= 0.0 or len(points) < 3:
        return points.copy()
    radius = int(min(math.ceil(3.0 * sigma), len(points) - 1))
    k = np.arange(-radius, radius + 1)
    kernel = np.exp(-0.5 * (k / sigma) ** 2)
    kernel /= kernel.sum()
    head = 2.0 * points[0] - points[radius:0:-1]
    tail = 2.0 * points[-1] - points[-2 : -radius - 2 : -1]
    padded = np.concatenate([head, points, tail])
    return convolve1d(padded, kernel, axis=0, mode="nearest")[radius:-radius]


def path_normals(points: np.ndarray) -> np.ndarray:
    """Return unit normals (K, 2) of a path from its central-difference tangents."""
    t = np.gradient(points, axis=0)
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
    return np.column_stack([-t[:, 1], t[:, 0]])


def sample_mask(mask: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Bilinear samples of a float mask at (col, row) points of any leading shape, 0 outside."""
    flat = xy.reshape(-1, 2).astype(np.float32)
    n = len(flat)
    # cv2.remap wants maps shaped like an image, each side below 32767.
    cols = 1024
    rows = -(-n // cols)
    maps = np.zeros((rows * cols, 2), dtype=np.float32)
    maps[:n] = flat
    maps = maps.reshape(rows, cols, 2)
    values = cv2.remap(
        mask,
        maps[..., 0],
        maps[..., 1],
        interpolation=cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=0.0,
    )
    return values.reshape(-1)[:n].reshape(xy.shape[:-1])


def refine_centreline(
    path_xy: np.ndarray, crop: np.ndarray, width: float, sigma: float
) -> np.ndarray:
    """Move an ordered skeleton path onto the stroke's centre line.

    The path is resampled to 1 px and smoothed; each point then moves along its normal to the
    centroid of the stroke's cross-section (the run of mask pixels through it), the offsets
    smoothed again. Thinning leaves the ends ragged, so half a width is trimmed from each end
    and the path re-extended along its tangent to the centre of the stroke's rounded cap.
    """
    if len(path_xy) < 2:
        return path_xy.astype(float)
    pts = smooth_path(resample(path_xy, 1.0), sigma)
    maskf = crop.astype(np.float32)
    normal = path_normals(pts)
    # Half a width to either side, plus room for the skeleton's own offset from the centre.
    reach = math.ceil(0.5 * width + 2.0)
    u = np.arange(-reach, reach + 0.25, 0.5)
    centre = len(u) // 2
    inside = sample_mask(maskf, pts[:, None, :] + u[None, :, None] * normal[:, None, :]) >= 0.5
    # Keep only the run of inside samples that contains the path point.
    outside = ~inside
    left_edge = np.where(
        outside[:, :centre].any(axis=1), centre - np.argmax(outside[:, centre - 1 :: -1], axis=1), 0
    )
    right_edge = np.where(
        outside[:, centre + 1 :].any(axis=1),
        centre + 1 + np.argmax(outside[:, centre + 1 :], axis=1),
        len(u),
    )
    idx = np.arange(len(u))[None, :]
    run = inside & (idx >= left_edge[:, None]) & (idx < right_edge[:, None])
    run &= inside[:, centre : centre + 1]
    count = run.sum(axis=1)
    offset = np.where(count > 0, (run * u[None, :]).sum(axis=1) / np.maximum(count, 1), 0.0)
    offset = np.clip(smooth_path(offset[:, None], sigma)[:, 0], -0.5 * width, 0.5 * width)
    pts = pts + offset[:, None] * normal
    section = 0.5 * count  # cross-section width at each point, in [px]
    trim = min(math.ceil(0.5 * width), (len(pts) - 3) // 4)
    if trim > 0:
        pts, section = pts[trim:-trim], section[trim:-trim]
    head = cap_end(pts[::-1], section[::-1], maskf)
    tail = cap_end(pts, section, maskf)
    return np.concatenate([head[::-1], tail[len(pts) :]]) if len(head) and len(tail) else pts


def cap_end(pts: np.ndarray, section: np.ndarray, maskf: np.ndarray) -> np.ndarray:
    """Move the last end of ``pts`` along its tangent to the centre of the stroke's cap.

    The cap centre is taken half the local stroke width short of where the mask ends along the
    tangent (a round cap); the path is extended to it at 1 px steps, or cut back to it.

    Returns:
        ``pts`` with its last end adjusted (earlier points unchanged when extended).  # (K', 2)
    """
    look = min(len(pts) - 1, 4)
    end = pts[-1]
    direction = end - pts[-1 - look]
    norm = float(np.linalg.norm(direction))
    if norm == 0.0:
        return pts
    direction /= norm
    half = 0.5 * float(np.median(section[-max(1, 3 * look) :]))
    reach = 4.0 * half + 4.0
    t = np.arange(0.0, reach, 0.25)
    outside = sample_mask(maskf, end[None, :] + t[:, None] * direction[None, :]) < 0.5
    edge = float(t[np.argmax(outside)]) if outside.any() else reach
    extra = edge - half
    if extra >= 0.0:
        steps = np.arange(1.0, extra + 1e-9, 1.0)
        if extra > 0.0 and (len(steps) == 0 or steps[-1] < extra - 1e-9):
            steps = np.append(steps, extra)
        return np.concatenate([pts, end + steps[:, None] * direction])
    # The path overshoots the cap centre: drop what lies beyond it, end exactly on it.
    target = end + extra * direction
    along = (pts - target) @ direction
    keep = np.flatnonzero(along < 0.0)
    cut = keep[-1] + 1 if len(keep) >= 2 else 2
    return np.concatenate([pts[:cut], target[None, :]])
