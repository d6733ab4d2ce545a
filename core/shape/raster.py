"""Raster shape input: a dark stroke drawn on a light background (PNG or JPEG).

The image is size-checked from its header before anything is decoded, thresholded (Otsu, then a
small closing to heal pen gaps), and the single stroke traced to its centre line
(:mod:`core.shape.skeleton`). Pixel (col, row) maps to board ``(col * scale, (H - 1 - row) *
scale)`` in [m]: x right, y up, the image's bottom-left pixel at the origin.
"""

from __future__ import annotations

import struct

import cv2
import numpy as np

from core.errors import ShapeError
from core.shape.skeleton import StrokeTrace, TraceParams, trace_stroke

MAX_IMAGE_PIXELS = 50_000_000
"""Largest image (width x height) accepted, checked before decoding."""

MIN_CONTRAST = 40.0
"""Smallest gap between the mean grey levels of Otsu's dark and light classes for a stroke."""

MAX_DARK_FRACTION = 0.5
"""A stroke covers less of the image than this; more means an inverted or unsuitable image."""

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
# JPEG start-of-frame markers carry the image size; C4 (DHT), C8 (JPG) and CC (DAC) do not.
_JPEG_SOF = frozenset(range(0xC0, 0xD0)) - {0xC4, 0xC8, 0xCC}


def image_size(data: bytes, source: str) -> tuple[int, int]:
    """Read ``(width, height)`` in [px] from a PNG or JPEG header without decoding the image.

    Raises:
        ShapeError: The data is neither PNG nor JPEG, or its header is truncated.
    """
    if data.startswith(_PNG_SIGNATURE):
        if len(data) < 24 or data[12:16] != b"IHDR":
            raise ShapeError(f"{source}: truncated PNG header")
        width, height = struct.unpack(">II", data[16:24])
        return int(width), int(height)
    if data.startswith(b"\xff\xd8"):
        return _jpeg_size(data, source)
    raise ShapeError(f"{source}: not a PNG or JPEG image")


def _jpeg_size(data: bytes, source: str) -> tuple[int, int]:
    """Walk the JPEG marker segments up to the first start-of-frame and read its size."""
    pos = 2
    while pos + 4 <= len(data):
        if data[pos] != 0xFF:
            raise ShapeError(f"{source}: corrupt JPEG (no marker at byte {pos})")
        marker = data[pos + 1]
        if marker == 0xFF:  # fill byte before a marker
            pos += 1
            continue
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7:  # markers without a length
            pos += 2
            continue
        if marker in (0xD9, 0xDA):  # end of image or start of scan before any frame header
            break
        (length,) = struct.unpack(">H", data[pos + 2 : pos + 4])
        if marker in _JPEG_SOF:
            if pos + 9 > len(data):
                break
            height, width = struct.unpack(">HH", data[pos + 5 : pos + 9])
            if height == 0:
                raise ShapeError(f"{source}: JPEG without a height in its frame header")
            return int(width), int(height)
        pos += 2 + length
    raise ShapeError(f"{source}: truncated JPEG header (no frame size found)")


def decode_gray(data: bytes, source: str) -> np.ndarray:
    """Check the image size, then decode it to 8-bit grey; transparency is composited on white.

    Returns:
        The grey image, 0 = black.  # (H, W) uint8
    """
    width, height = image_size(data, source)
    if width * height > MAX_IMAGE_PIXELS:
        raise ShapeError(
            f"{source}: image is {width} x {height} = {width * height / 1e6:.1f} megapixels; "
            f"at most {MAX_IMAGE_PIXELS / 1e6:.0f} are allowed"
        )
    if width == 0 or height == 0:
        raise ShapeError(f"{source}: image has no pixels ({width} x {height})")
    # JPEG has no alpha, and IMREAD_GRAYSCALE applies its EXIF orientation (phone photos);
    # PNG is read unchanged to keep transparency and 16-bit depth.
    flags = cv2.IMREAD_UNCHANGED if data.startswith(_PNG_SIGNATURE) else cv2.IMREAD_GRAYSCALE
    image = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), flags)
    if image is None:
        raise ShapeError(f"{source}: the image data is corrupt and could not be decoded")
    if image.dtype != np.uint8:  # 16-bit PNG
        image = (image / 257.0).round().astype(np.uint8)
    if image.ndim == 2:
        return image
    colour, alpha = image[..., :3], None
    if image.shape[2] == 4:
        colour, alpha = image[..., :3], image[..., 3:].astype(np.float32) / 255.0
    gray = cv2.cvtColor(np.ascontiguousarray(colour), cv2.COLOR_BGR2GRAY)
    if alpha is not None:
        gray = (gray * alpha[..., 0] + 255.0 * (1.0 - alpha[..., 0])).round().astype(np.uint8)
    return gray


def dark_stroke_mask(gray: np.ndarray, close_px: int = 3) -> tuple[np.ndarray, float]:
    """Threshold a grey image into the mask of its dark pixels (Otsu), healing small pen gaps.

    Args:
        gray: Grey image, 0 = black.  # (H, W) uint8
        close_px: Diameter of the elliptic closing element, in [px]; 0 or 1 disables it.

    Returns:
        ``(mask, contrast)``: the stroke mask (H, W) bool and the difference of the mean grey
        levels of the dark and light classes (0 for a uniform image).
    """
    threshold, binary = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY_INV | cv2.THRESH_OTSU)
    dark = binary > 0
    if not dark.any() or dark.all():
        return dark, 0.0
    # Class means from the histogram: cheaper than boolean indexing of the whole image.
    hist = np.bincount(gray.ravel(), minlength=256).astype(float)
    levels = np.arange(256.0)
    cut = int(threshold) + 1
    light_mean = (hist[cut:] @ levels[cut:]) / hist[cut:].sum()
    dark_mean = (hist[:cut] @ levels[:cut]) / hist[:cut].sum()
    contrast = float(light_mean - dark_mean)
    if close_px > 1:
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (close_px, close_px))
        binary = cv2.morphologyEx(binary, cv2.MORPH_CLOSE, kernel)
    return binary > 0, contrast


def load_raster(data: bytes, source: str, scale: float) -> np.ndarray:
    """Read a single dark stroke from PNG/JPEG bytes as a board curve.

    Args:
        data: The encoded image.
        source: Name used in messages.
        scale: Pixel size, in [m/px].

    Returns:
        The stroke's ordered centre line in [m], board frame (not yet validated).  # (K, 2)

    Raises:
        ShapeError: Not an image, too large, no stroke, several strokes, or a stroke that forks
            or crosses itself.
    """
    gray = decode_gray(data, source)
    height = gray.shape[0]
    mask, contrast = dark_stroke_mask(gray)
    if contrast < MIN_CONTRAST:
        raise ShapeError(
            f"{source}: no stroke found (the image is nearly uniform); draw a dark stroke on a "
            "light background"
        )
    dark = float(mask.mean())
    if dark > MAX_DARK_FRACTION:
        raise ShapeError(
            f"{source}: dark pixels cover {dark:.0%} of the image; expected a dark stroke on a "
            "light background"
        )
    trace = trace_stroke(mask, TraceParams(bridge=False))
    _check_single_stroke(trace, source, height, scale)
    return to_board(trace.points, height, scale)


def to_board(points_px: np.ndarray, height: int, scale: float) -> np.ndarray:
    """Map pixel (col, row) points to the board frame in [m] (y up, bottom row at y = 0)."""
    points_px = np.asarray(points_px, dtype=float).reshape(-1, 2)
    return np.column_stack([points_px[:, 0] * scale, (height - 1 - points_px[:, 1]) * scale])


def _check_single_stroke(trace: StrokeTrace, source: str, height: int, scale: float) -> None:
    """Reject traces that are not exactly one simple stroke, saying where the problem is."""
    if trace.components == 0 or len(trace.points) < 2:
        raise ShapeError(f"{source}: no stroke found; draw a dark stroke on a light background")
    if trace.components > 1:
        raise ShapeError(f"{source}: found {trace.components} strokes; draw a single stroke")
    if len(trace.loops):
        x, y = to_board(trace.loops[:1], height, scale)[0]
        raise ShapeError(
            f"{source}: the stroke crosses itself (closes a loop) near ({x:.4g}, {y:.4g}) m"
        )
    if len(trace.branches):
        x, y = to_board(trace.branches[:1], height, scale)[0]
        raise ShapeError(
            f"{source}: the stroke forks or crosses itself near ({x:.4g}, {y:.4g}) m; draw a "
            "single stroke without branches"
        )
