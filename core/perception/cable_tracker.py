"""Cable shape S_t from one overhead RGB(-D) image: mask -> ordered path V_t -> board spline.

The paper tracks the cable with FASTDLO plus a single-cable assumption that carries the path
through the arms' occlusions. FASTDLO's learned weights cannot be fetched here, and
non-learning pipelines do this task well (mBEST, Choi et al. 2023; DLOFTBs, Kicki et al.
2023), so the pipeline is classical:

1. :func:`core.perception.segment.segment_cable`: HSV threshold and morphology;
2. :func:`core.shape.skeleton.trace_stroke` with bridging: skeletonise each visible piece,
   keep its longest path (spurs fall away), move it to the centre line and chain the pieces by
   continuity of position and direction (one cable in view, so every piece belongs to it);
3. :meth:`core.perception.camera.PinholeCamera.pixels_to_plane`: each path pixel's ray meets
   the plane of the cable's centre line, its radius above the board (the silhouette's
   mid-line is the image of the axis, whatever the viewing angle);
   with a depth image (an RGB-D camera, ``observe(..., depth_m=...)``) the ray meets the
   cable's axis at its measured height instead (:mod:`core.perception.depth`: window median
   of the mask's depths, back-projection onto the surface, the step to the axis along the
   ray), so a cable hanging off the board is placed correctly in x, y and z; bridged pixels
   take the height interpolated linearly between the seen ends;
4. a smoothing spline through the board points, resampled at a fixed arc-length step (with
   depth, a second smoothing spline fits z along the arc length and the resampling is along
   the 3-D curve);
5. the direction, which one image cannot tell, from a hint: the known head position (forward
   kinematics of the arm holding it) or the previous observation.

Each resampled point records whether the camera saw it or it lies on a bridge across a gap.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import cv2
import mujoco
import numpy as np
from scipy import interpolate

from core.errors import ParameterError, PerceptionError
from core.perception.cable_observation import CableObservation
from core.perception.camera import PinholeCamera
from core.perception.depth import (
    centre_line_heights,
    check_depth_image,
    fill_gaps,
    reject_outliers,
    window_median_depth,
)
from core.perception.segment import SegmentParams, segment_cable
from core.shape.curve import arc_length, resample
from core.shape.skeleton import StrokeTrace, TraceParams, trace_stroke
from core.sim.cable import CableHandle
from core.validate import at_least, in_range, non_negative, positive

# The spline is evaluated this many times more densely than the output step, then resampled.
_DENSE_FACTOR = 4


@dataclass(frozen=True)
class TrackerParams:
    """Options of the cable tracker; lengths in [m] on the board unless marked [px].

    Attributes:
        segment: Colour window and morphology of the segmentation.
        height_m: Height above the board of the plane the path is mapped to without a depth
            image: the cable's centre line, i.e. its radius when it lies on the board.
        radius_m: The cable's radius: with a depth image, which sees the cable's surface, the
            centre line lies this far behind it (see :mod:`core.perception.depth`).
        depth_window_px: Half width of the window whose cable-mask depths are median-filtered
            for each path pixel, in [px].
        height_outlier_m: A measured height further than this from the running median along
            the path is dropped and interpolated (occluder edges in the mask).
        height_smoothing_m: RMS distance the height spline z(s) may keep from the measured
            heights. The default suits noise-free renders (pixel steps, about 0.2 mm); for a
            real sensor raise it towards the depth noise left after the window median (with
            1 mm of Gaussian noise per pixel, 0.5 mm keeps z within 1 mm, see the tests).
        step_m: Arc-length spacing of the returned points.
        smoothing_m: RMS distance the spline may keep from the traced points (pixel noise).
        max_gap_m: Longest occlusion gap bridged between two visible pieces.
        max_turn_deg: Largest angle between a piece's end direction and the gap it bridges.
            Loose, since every visible piece belongs to the one cable: a gripper over a bend
            hides a turn, so the ends on either side of the gap point well away from it.
        min_area_px: Smallest mask component that counts as a piece of cable, in [px].
        min_length_m: A traced path shorter than this is not a cable (PerceptionError).
        confidence_decay_m: Along a bridge, confidence decays as exp(-d / this) with the arc
            distance d to the nearest seen point.
    """

    segment: SegmentParams = field(default_factory=SegmentParams)
    height_m: float = 0.002
    radius_m: float = 0.002
    depth_window_px: int = 1
    height_outlier_m: float = 0.003
    height_smoothing_m: float = 0.0002
    step_m: float = 0.005
    smoothing_m: float = 0.0003
    max_gap_m: float = 0.35
    max_turn_deg: float = 150.0
    min_area_px: int = 30
    min_length_m: float = 0.03
    confidence_decay_m: float = 0.02

    def __post_init__(self) -> None:
        non_negative("height_m", self.height_m)
        positive("radius_m", self.radius_m)
        at_least("depth_window_px", self.depth_window_px, 0)
        positive("height_outlier_m", self.height_outlier_m)
        non_negative("height_smoothing_m", self.height_smoothing_m)
        positive("step_m", self.step_m)
        non_negative("smoothing_m", self.smoothing_m)
        positive("max_gap_m", self.max_gap_m)
        in_range("max_turn_deg", self.max_turn_deg, 0.0, 180.0)
        at_least("min_area_px", self.min_area_px, 1)
        positive("min_length_m", self.min_length_m)
        positive("confidence_decay_m", self.confidence_decay_m)


class CableTracker:
    """Observe the single cable on the board in images of one calibrated camera.

    Args:
        camera: The camera's pinhole model (intrinsics and pose in the board frame).
        params: Tracking options; defaults if None.
    """

    def __init__(self, camera: PinholeCamera, params: TrackerParams | None = None) -> None:
        self.camera = camera
        self.params = params or TrackerParams()
        m_per_px = camera.metres_per_pixel(self.params.height_m)
        self.trace_params = TraceParams(
            min_area_px=self.params.min_area_px,
            bridge=True,
            max_gap_px=self.params.max_gap_m / m_per_px,
            max_turn_deg=self.params.max_turn_deg,
        )

    @classmethod
    def for_cable(
        cls,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        camera: str,
        cable: CableHandle,
        params: TrackerParams | None = None,
        *,
        size_px: tuple[int, int] | None = None,
    ) -> CableTracker:
        """A tracker for a simulated cable seen by a named camera of the scene.

        The hue window is centred on the cable flex's colour, the mapping plane set at its
        radius above the board and ``radius_m`` to its radius; the other options come from
        ``params``.

        Args:
            model: Compiled model (world frame = board frame).
            data: Its data after ``mj_forward``.
            camera: Name of the camera (the work cell's is ``overhead``).
            cable: The cable's handle.
            params: Base options; defaults if None.
            size_px: Image size (width, height) the camera renders at, in [px]; None: the
                camera's own resolution. A smaller image of the same field of view is a
                cheaper look.
        """
        params = params or TrackerParams()
        rgba = tuple(float(c) for c in model.flex_rgba[cable.flex_id(model)])
        hue = SegmentParams.for_color(rgba).hue_deg
        segment = dataclasses.replace(params.segment, hue_deg=hue)
        radius = cable.params.radius_m
        params = dataclasses.replace(params, segment=segment, height_m=radius, radius_m=radius)
        return cls(PinholeCamera.from_mujoco(model, data, camera, size_px=size_px), params)

    def segment(self, rgb: np.ndarray) -> np.ndarray:
        """The cable mask of an image, (H, W) uint8, 255 = cable (see :func:`segment_cable`)."""
        rgb = np.asarray(rgb)
        expected = (self.camera.height_px, self.camera.width_px, 3)
        if rgb.shape != expected:
            raise ParameterError(f"image shape {rgb.shape} does not match the camera's {expected}")
        return segment_cable(rgb, self.params.segment)

    def observe(
        self,
        rgb: np.ndarray,
        *,
        head_hint_board: np.ndarray | None = None,
        previous: CableObservation | None = None,
        region_board: np.ndarray | None = None,
        depth_m: np.ndarray | None = None,
    ) -> CableObservation:
        """Observe the cable's shape in one image, optionally with its registered depth image.

        Args:
            rgb: The camera's RGB image.  # (H, W, 3) uint8
            head_hint_board: A point near the cable's head in the board frame, (2,) or (3,) in
                [m] (e.g. the leader's grasp point from forward kinematics): the path is
                oriented to start at the end nearer to it.
            previous: The last observation; without a head hint the path is oriented so its
                ends match the previous head and tail best.
            region_board: A convex polygon (K, 2) in the board plane, in [m]: cable-coloured
                pixels outside its image (at ``height_m``) are ignored, e.g. cable lying on
                the table beyond the board, which no plane mapping would place correctly.
            depth_m: The camera's depth image, pixel for pixel with ``rgb``: z-depth along
                the optical axis in [m], finite and > 0. With it, ``points_board`` carries the
                measured centre-line height and x, y where the rays meet it; without it, the
                path is mapped to the plane z = ``height_m``.  # (H, W)

        Returns:
            The observation.

        Raises:
            PerceptionError: No cable-coloured component in view, or the traced path is
                shorter than ``min_length_m``.
            ParameterError: The image or depth image does not match the camera, a depth is
                not finite and > 0, or the hint is malformed.
        """
        hint = _orientation_hint(head_hint_board, previous)
        if depth_m is not None:
            depth_m = check_depth_image(depth_m, (self.camera.height_px, self.camera.width_px))
        mask = self.segment(rgb)
        if region_board is not None:
            mask &= self.region_mask(region_board)
        trace, traced_board = self._trace_board(mask, depth_m)
        path_px = trace.points
        points = self._fit(traced_board, fit_height=depth_m is not None)
        oriented = hint is not None
        if oriented and _should_reverse(points, hint):
            points, path_px = points[::-1].copy(), path_px[::-1].copy()
        return self._observation(points, path_px, mask, trace, oriented=oriented,
                                 depth_measured=depth_m is not None)

    def _observation(self, points: np.ndarray, path_px: np.ndarray, mask: np.ndarray,
                     trace: StrokeTrace, *, oriented: bool,
                     depth_measured: bool) -> CableObservation:
        """The observation of fitted ``points`` (N, 3) [m]: which were seen, and how surely."""
        observed = self._seen(points, mask)
        s = arc_length(points)
        return CableObservation(
            points_board=points,
            observed=observed,
            confidence=_confidence(s, observed, self.params.confidence_decay_m),
            coverage=_coverage(s, observed),
            length_m=float(s[-1]),
            path_px=path_px,
            pieces=trace.pieces,
            dropped_pieces=trace.components - trace.pieces,
            oriented=oriented,
            depth_measured=depth_measured,
        )

    def _trace_board(self, mask: np.ndarray,
                     depth_m: np.ndarray | None) -> tuple[StrokeTrace, np.ndarray]:
        """The mask's traced stroke and its points on the board (K, 3) [m].

        Raises:
            PerceptionError: No component of ``min_area_px``, or a path under ``min_length_m``.
        """
        trace = trace_stroke(mask, self.trace_params)
        if len(trace.points) < 2:
            pixels = int(np.count_nonzero(mask))
            raise PerceptionError(
                f"no cable in view: {pixels} cable-coloured pixels and no component of at "
                f"least {self.params.min_area_px} px (hue {self.params.segment.hue_deg:g} "
                f"+- {self.params.segment.hue_tol_deg:g} deg)"
            )
        traced_board = self.camera.pixels_to_plane(trace.points, self.params.height_m)
        if depth_m is not None:
            traced_board = self._at_measured_height(trace.points, traced_board, depth_m, mask)
        traced_length = float(arc_length(traced_board)[-1])
        if traced_length < self.params.min_length_m:
            raise PerceptionError(
                f"no cable in view: the longest cable-coloured path is {traced_length:.4f} m, "
                f"shorter than min_length_m = {self.params.min_length_m:g} m"
            )
        return trace, traced_board

    def region_mask(self, region_board: np.ndarray) -> np.ndarray:
        """The image (H, W) uint8 of a board-plane polygon (K, 2) [m], 255 inside.

        Raises:
            ParameterError: The polygon is not a finite (K >= 3, 2) array.
        """
        polygon = np.asarray(region_board, dtype=float)
        if polygon.ndim != 2 or polygon.shape[1] != 2 or len(polygon) < 3 or not np.all(
                np.isfinite(polygon)):
            raise ParameterError(f"region_board must be a finite (K >= 3, 2) polygon, got "
                                 f"{polygon.shape}")
        corners = np.column_stack([polygon, np.full(len(polygon), self.params.height_m)])
        uv = np.rint(self.camera.project(corners)).astype(np.int32)
        region = np.zeros((self.camera.height_px, self.camera.width_px), np.uint8)
        cv2.fillConvexPoly(region, uv, 255)
        return region

    def _at_measured_height(
        self, path_px: np.ndarray, plane_board: np.ndarray, depth_m: np.ndarray, mask: np.ndarray
    ) -> np.ndarray:
        """The path's rays met at the cable axis' measured height (K, 3) [m].

        Heights come from the depth image where the path pixel's window holds cable pixels,
        outliers dropped, and are interpolated in arc length across the rest (the bridges),
        see :mod:`core.perception.depth`.
        """
        surface = window_median_depth(depth_m, mask, path_px, self.params.depth_window_px)
        if not np.isfinite(surface).any():
            raise PerceptionError("no depth under the traced cable path: no path pixel's "
                                  "window holds a cable-mask pixel")
        heights = centre_line_heights(self.camera, path_px, surface, plane_board,
                                      self.params.radius_m)
        heights = reject_outliers(heights, self.params.height_outlier_m)
        if not np.isfinite(heights).any():
            raise PerceptionError(
                "no consistent depth under the traced cable path: every height strays more "
                f"than height_outlier_m = {self.params.height_outlier_m:g} m from its "
                "neighbours' median")
        heights = fill_gaps(arc_length(plane_board), heights)
        return self.camera.pixels_to_plane(path_px, heights)

    def _fit(self, traced_board: np.ndarray, *, fit_height: bool = False) -> np.ndarray:
        """Smoothing cubic spline through the traced board points, resampled at ``step_m``.

        Without ``fit_height`` the spline is planar, at the first point's height. With it a
        second smoothing spline fits z against the same (x, y) arc length and the points are
        resampled along the 3-D curve.
        """
        height = traced_board[0, 2]
        xy = traced_board[:, :2]
        s = arc_length(xy)
        keep = np.concatenate([[True], np.diff(s) > 1e-9])  # splprep needs increasing u
        xy, s = xy[keep], s[keep]
        smoothing = len(xy) * self.params.smoothing_m**2
        degree = min(3, len(xy) - 1)  # a cubic needs 4 points; a far-off short path has fewer
        tck, _ = interpolate.splprep(xy.T, u=s / s[-1], k=degree, s=smoothing)
        dense_count = max(8, math.ceil(_DENSE_FACTOR * s[-1] / self.params.step_m) + 1)
        u_dense = np.linspace(0.0, 1.0, dense_count)
        dense = np.column_stack(interpolate.splev(u_dense, tck))
        if not fit_height:
            out = resample(dense, self.params.step_m)
            return np.column_stack([out, np.full(len(out), height)])
        z = traced_board[keep, 2]
        z_spline = interpolate.UnivariateSpline(
            s, z, k=degree, s=len(z) * self.params.height_smoothing_m**2
        )
        return resample(np.column_stack([dense, z_spline(u_dense * s[-1])]), self.params.step_m)

    def _seen(self, points_board: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """Whether each point's pixel (or a neighbour) is in the cable mask, (N,) bool."""
        near = cv2.dilate(mask, np.ones((3, 3), np.uint8))
        uv = np.rint(self.camera.project(points_board)).astype(int)
        h, w = mask.shape
        inside = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
        seen = np.zeros(len(uv), dtype=bool)
        seen[inside] = near[uv[inside, 1], uv[inside, 0]] > 0
        return seen


def _orientation_hint(
    head_hint_board: np.ndarray | None, previous: CableObservation | None
) -> tuple[np.ndarray, np.ndarray | None] | None:
    """The (head, tail or None) xy positions the path's ends should match, or None."""
    if head_hint_board is not None:
        hint = np.asarray(head_hint_board, dtype=float).ravel()
        if hint.shape not in ((2,), (3,)) or not np.isfinite(hint).all():
            raise ParameterError(
                f"head_hint_board must be a finite (2,) or (3,) point, got {hint.shape}"
            )
        return hint[:2], None
    if previous is not None:
        return previous.points_board[0, :2], previous.points_board[-1, :2]
    return None


def _should_reverse(points: np.ndarray, hint: tuple[np.ndarray, np.ndarray | None]) -> bool:
    """True if the path's last point matches the hinted head better than its first."""
    head, tail = hint
    first, last = points[0, :2], points[-1, :2]
    keep = np.linalg.norm(first - head)
    flip = np.linalg.norm(last - head)
    if tail is not None:
        keep += np.linalg.norm(last - tail)
        flip += np.linalg.norm(first - tail)
    return bool(flip < keep)


def _confidence(s: np.ndarray, observed: np.ndarray, decay_m: float) -> np.ndarray:
    """1 where observed, exp(-d / decay) elsewhere, d the arc distance to a seen point."""
    if not observed.any():
        return np.zeros(len(s))
    seen_s = s[observed]
    k = np.searchsorted(seen_s, s)
    last = len(seen_s) - 1
    before = seen_s[np.clip(k - 1, 0, last)]
    after = seen_s[np.clip(k, 0, last)]
    d = np.minimum(np.abs(s - before), np.abs(after - s))
    return np.where(observed, 1.0, np.exp(-d / decay_m))


def _coverage(s: np.ndarray, observed: np.ndarray) -> float:
    """Fraction of the arc length whose segments have both ends observed."""
    seg = np.diff(s)
    both = observed[1:] & observed[:-1]
    return float(seg[both].sum() / s[-1])
