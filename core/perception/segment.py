"""Cable segmentation: an HSV colour threshold followed by morphology.

The cable has a saturated jacket colour (the simulator's is red) on a board of low saturation,
so a hue window plus minimum saturation and value separates it without learned weights; the
grey arms and black surroundings have near-zero saturation and drop out. A closing then fills
the one-pixel notches that anti-aliasing leaves along a 3-4 px wide cable, and an optional
opening removes isolated speckle.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass

import cv2
import numpy as np

from core.errors import ParameterError
from core.validate import at_least, in_range

# OpenCV stores 8-bit hue as degrees / 2, so the circle is [0, 180).
_CV_HUE_PER_DEG = 0.5
_CV_HUE_MAX = 180


@dataclass(frozen=True)
class SegmentParams:
    """Colour window and morphology of the cable segmentation.

    Attributes:
        hue_deg: Centre of the cable's hue window in [deg], in [0, 360) (0 = red).
        hue_tol_deg: Half width of the hue window in [deg]; it wraps around 0/360.
        sat_min: Smallest saturation counted as cable, in [0, 1].
        val_min: Smallest value (brightness) counted as cable, in [0, 1]; low enough to keep the
            cable in the shade of an arm.
        close_px: Diameter in [px] of the elliptic closing kernel; 0 disables the closing.
        open_px: Diameter in [px] of the elliptic opening kernel, 0 disables it; it must stay
            below the cable's image width or it erases the cable.
    """

    hue_deg: float = 0.0
    hue_tol_deg: float = 20.0
    sat_min: float = 0.5
    val_min: float = 0.12
    close_px: int = 3
    open_px: int = 0

    def __post_init__(self) -> None:
        in_range("hue_deg", self.hue_deg, 0.0, 360.0)
        in_range("hue_tol_deg", self.hue_tol_deg, 0.0, 180.0)
        in_range("sat_min", self.sat_min, 0.0, 1.0)
        in_range("val_min", self.val_min, 0.0, 1.0)
        at_least("close_px", self.close_px, 0)
        at_least("open_px", self.open_px, 0)

    @classmethod
    def for_color(cls, rgb: tuple[float, ...], **overrides: float) -> SegmentParams:
        """A window centred on a known jacket colour.

        Args:
            rgb: The cable's colour as (r, g, b) or (r, g, b, a) in [0, 1] (e.g. a geom's rgba).
            **overrides: Any other field of :class:`SegmentParams`.

        Returns:
            Parameters with ``hue_deg`` set to the colour's hue.
        """
        if len(rgb) not in (3, 4) or not all(0.0 <= float(c) <= 1.0 for c in rgb):
            raise ParameterError(f"rgb must be 3 or 4 values in [0, 1], got {tuple(rgb)!r}")
        hue, sat, _ = colorsys.rgb_to_hsv(*(float(c) for c in rgb[:3]))
        if sat == 0.0:
            raise ParameterError(f"colour {tuple(rgb)!r} is grey; a hue window cannot find it")
        return cls(hue_deg=360.0 * hue % 360.0, **overrides)


def segment_cable(rgb: np.ndarray, params: SegmentParams | None = None) -> np.ndarray:
    """Mask of the pixels that show the cable.

    Args:
        rgb: 8-bit RGB image (as ``mujoco.Renderer.render`` returns it).  # (H, W, 3) uint8
        params: Colour window and morphology; defaults (red cable) if None.

    Returns:
        Binary mask, 255 = cable, 0 = background.  # (H, W) uint8
    """
    params = params or SegmentParams()
    image = np.asarray(rgb)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ParameterError(
            f"expected an (H, W, 3) uint8 RGB image, got shape {image.shape} {image.dtype}"
        )
    hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)
    s_lo, v_lo = round(255 * params.sat_min), round(255 * params.val_min)
    mask = np.zeros(image.shape[:2], dtype=np.uint8)
    for h_lo, h_hi in _hue_intervals(params.hue_deg, params.hue_tol_deg):
        band = cv2.inRange(hsv, (h_lo, s_lo, v_lo), (h_hi, 255, 255))
        mask = cv2.bitwise_or(mask, band)
    if params.close_px:
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, _disk(params.close_px))
    if params.open_px:
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, _disk(params.open_px))
    return mask


def _hue_intervals(hue_deg: float, tol_deg: float) -> list[tuple[int, int]]:
    """Closed OpenCV hue intervals covering ``hue_deg +- tol_deg``, split where it wraps."""
    if tol_deg >= 180.0:
        return [(0, _CV_HUE_MAX - 1)]
    lo = round((hue_deg - tol_deg) * _CV_HUE_PER_DEG)
    hi = round((hue_deg + tol_deg) * _CV_HUE_PER_DEG)
    if lo < 0:
        return [(0, hi), (lo + _CV_HUE_MAX, _CV_HUE_MAX - 1)]
    if hi >= _CV_HUE_MAX:
        return [(lo, _CV_HUE_MAX - 1), (0, hi - _CV_HUE_MAX)]
    return [(lo, hi)]


def _disk(diameter_px: int) -> np.ndarray:
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (diameter_px, diameter_px))
