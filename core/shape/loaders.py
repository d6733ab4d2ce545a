"""Read a desired shape from a file: CSV, JSON, SVG or a PNG/JPEG drawing.

Every loader returns an ``(N, 2)`` curve in [m], board frame (x right, y up), checked by
:func:`core.shape.curve.validate_curve`. Formats, chosen by the file extension:

- ``.csv``: one ``x,y`` row per point in [m]; an optional header line.
- ``.json``: ``{"points": [[x, y], ...]}`` in [m].
- ``.svg``: the first ``<path>`` or ``<polyline>``, user units times ``scale``, y flipped.
- ``.png``, ``.jpg``, ``.jpeg``: one dark stroke on a light background, ``scale`` in [m/px].
- ``.dxf``: the open polyline or spline on ``layer`` (:mod:`core.shape.dxf`), ``$INSUNITS``.

Problems raise :class:`core.errors.ShapeError` with one line naming the file.
"""

from __future__ import annotations

import io
import json
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from core.errors import ClipwrightError, ShapeError
from core.shape.curve import MAX_POINTS, validate_curve
from core.shape.dxf import load_dxf
from core.shape.svg import load_svg
from core.validate import positive

MAX_TEXT_BYTES = 128 * 1024 * 1024
"""Largest CSV, JSON or SVG file read; far above what :data:`MAX_POINTS` points need."""


def _text(data: bytes, source: str) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ShapeError(f"{source}: not UTF-8 text (byte {exc.start})") from None


def load_csv(data: bytes, source: str, scale: float) -> np.ndarray:
    """Parse ``x,y`` rows in [m], skipping blank lines and an optional header (``scale`` unused)."""
    del scale  # CSV coordinates are already metres
    lines = _text(data, source).splitlines()
    body_start = 0
    first = next((k for k, line in enumerate(lines) if line.strip()), None)
    if first is None:
        raise ShapeError(f"{source}: the file has no points")
    if not _is_numeric_row(lines[first]):
        body_start = first + 1  # a header line
    rows = len(lines) - body_start
    if rows > MAX_POINTS:  # count exactly only when it matters; parsing would take seconds
        rows = sum(1 for line in lines[body_start:] if line.strip())
        if rows > MAX_POINTS:
            raise ShapeError(f"{source}: has {rows} points; at most {MAX_POINTS} are allowed")
    if not any(line.strip() for line in lines[body_start:]):
        raise ShapeError(f"{source}: the file has a header but no points")
    try:
        points = np.loadtxt(
            io.StringIO("\n".join(lines[body_start:])), delimiter=",", ndmin=2, dtype=float
        )
    except ValueError:
        raise _csv_error(lines, body_start, source) from None
    if points.shape[1] != 2:
        raise _csv_error(lines, body_start, source)
    return points


def _is_numeric_row(line: str) -> bool:
    try:
        [float(v) for v in line.split(",")]
    except ValueError:
        return False
    return True


def _csv_error(lines: list[str], body_start: int, source: str) -> ShapeError:
    """Find the first bad row (the slow path, only on error) and describe it."""
    for number, line in enumerate(lines[body_start:], start=body_start + 1):
        if not line.strip():
            continue
        fields = [f.strip() for f in line.split(",")]
        if len(fields) != 2:
            return ShapeError(
                f"{source}: line {number}: expected 2 comma-separated values x,y, got "
                f"{len(fields)}: {line.strip()[:40]!r}"
            )
        for field in fields:
            try:
                float(field)
            except ValueError:
                return ShapeError(f"{source}: line {number}: non-numeric value {field[:40]!r}")
    return ShapeError(f"{source}: malformed CSV")


def load_json(data: bytes, source: str, scale: float) -> np.ndarray:
    """Parse ``{"points": [[x, y], ...]}`` in [m] (``scale`` unused)."""
    del scale  # JSON coordinates are already metres
    try:
        doc = json.loads(_text(data, source))
    except json.JSONDecodeError as exc:
        raise ShapeError(
            f"{source}: not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})"
        ) from None
    except RecursionError:
        raise ShapeError(f"{source}: JSON nested too deeply to be a list of points") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("points"), list):
        raise ShapeError(f'{source}: expected an object {{"points": [[x, y], ...]}}')
    raw = doc["points"]
    if len(raw) > MAX_POINTS:
        raise ShapeError(f"{source}: has {len(raw)} points; at most {MAX_POINTS} are allowed")
    try:
        points = np.asarray(raw)
    except ValueError:  # ragged nesting
        points = None
    if (
        points is None
        or points.dtype.kind not in "iuf"
        or (points.size and (points.ndim != 2 or points.shape[1] != 2))
    ):
        raise _json_error(raw, source)
    return points.astype(float).reshape(-1, 2)


def _json_error(raw: list, source: str) -> ShapeError:
    """Describe the first entry of ``points`` that is not a pair of numbers."""
    for k, item in enumerate(raw, start=1):
        if not isinstance(item, list) or len(item) != 2:
            return ShapeError(f"{source}: point {k} is not an [x, y] pair: {json.dumps(item)[:40]}")
        for value in item:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                shown = json.dumps(value)[:40]
                return ShapeError(f"{source}: point {k} has a non-numeric value {shown}")
    return ShapeError(f"{source}: points must be [x, y] pairs of numbers")


def load_raster(data: bytes, source: str, scale: float) -> np.ndarray:
    """A PNG/JPEG drawing (:func:`core.shape.raster.load_raster`; OpenCV loads only here)."""
    from core.shape import raster  # noqa: PLC0415  (keeps CSV/JSON/SVG planning light)

    return raster.load_raster(data, source, scale)


_LOADERS: dict[str, Callable[[bytes, str, float], np.ndarray]] = {
    ".csv": load_csv,
    ".json": load_json,
    ".svg": load_svg,
    ".png": load_raster,
    ".jpg": load_raster,
    ".jpeg": load_raster,
    ".dxf": load_dxf,
}
FORMATS: tuple[str, ...] = tuple(_LOADERS)
"""File extensions :func:`load_shape` understands."""


def _loader(filename: str) -> Callable[[bytes, str, float], np.ndarray]:
    ext = Path(filename).suffix.lower()
    if ext not in _LOADERS:
        shown = f"'{ext}'" if ext else "no extension"
        raise ShapeError(
            f"{filename}: unknown shape format ({shown}); valid formats: {', '.join(FORMATS)}"
        )
    return _LOADERS[ext]


def _check_size(name: str, size: int, loader: Callable) -> None:
    """Refuse text files over :data:`MAX_TEXT_BYTES` (images are limited by their pixels)."""
    if loader is not load_raster and size > MAX_TEXT_BYTES:
        raise ShapeError(
            f"{name}: is {size / 2**20:.0f} MiB; shape files are limited to "
            f"{MAX_TEXT_BYTES // 2**20} MiB"
        )


def load_shape_bytes(data: bytes, filename: str, scale: float = 0.001,
                     scale_override: bool = False, layer: str | None = None, *,
                     check: Callable[[np.ndarray, str], None] | None = None) -> np.ndarray:
    """Read a shape from the bytes of a file (an upload); the extension picks the format.

    Args:
        data: File content.
        filename: The file's name, for the format and the messages.
        scale: SVG user unit or image pixel size on the board, in [m]; unused for CSV/JSON.
        scale_override: For SVG: use ``scale`` even where absolute ``width``/``height`` units
            with the ``viewBox`` give the size of a user unit (without it, they win).
        layer: For DXF: the path's layer (default ``CABLE`` when it has one, see
            :mod:`core.shape.dxf`).
        check: The caller's bounds on the points in [m], run before the curve checks (see
            :func:`core.shape.curve.validate_curve`).

    Returns:
        The validated shape in [m], board frame, without consecutive duplicates.  # (N, 2)

    Raises:
        ShapeError: The file is empty, malformed or not a usable open curve (one line).
        ParameterError: ``scale`` is not a positive finite number.
    """
    scale = positive("scale", scale)
    loader = _loader(filename)
    if not data.strip():
        raise ShapeError(f"{filename}: the file is empty")
    _check_size(filename, len(data), loader)
    try:
        if loader is load_svg:
            points = load_svg(data, filename, scale, scale_override=scale_override)
        elif loader is load_dxf:
            points = load_dxf(data, filename, scale, layer=layer)
        else:
            points = loader(data, filename, scale)
    except ClipwrightError:
        raise
    except Exception as exc:  # noqa: BLE001  (malformed input must end in one line, exit 2)
        raise ShapeError(f"{filename}: cannot be read as a shape ({type(exc).__name__}: "
                         f"{str(exc)[:120]})") from None
    return validate_curve(points, filename, check)


def load_shape(path: str | os.PathLike, scale: float = 0.001,
               scale_override: bool = False, layer: str | None = None, *,
               check: Callable[[np.ndarray, str], None] | None = None) -> np.ndarray:
    """Read a shape file; the extension picks the format (see the module docstring).

    Args:
        path: The shape file.
        scale: SVG user unit or image pixel size on the board, in [m]; unused for CSV/JSON.
        scale_override: See :func:`load_shape_bytes`.
        layer: See :func:`load_shape_bytes`.
        check: See :func:`load_shape_bytes`.

    Returns:
        The validated shape in [m], board frame, without consecutive duplicates.  # (N, 2)

    Raises:
        ShapeError: The file is missing, unreadable, empty, malformed or not a usable open
            curve (one line naming the file).
        ParameterError: ``scale`` is not a positive finite number.
    """
    name = os.fspath(path)
    positive("scale", scale)
    loader = _loader(name)
    file = Path(name)
    try:
        size = file.stat().st_size
    except FileNotFoundError:
        raise ShapeError(f"{name}: no such file") from None
    except OSError as exc:
        raise ShapeError(f"{name}: cannot be read ({exc.strerror})") from None
    if file.is_dir():
        raise ShapeError(f"{name}: is a directory, not a shape file")
    _check_size(name, size, loader)  # before reading a huge file into memory
    try:
        data = file.read_bytes()
    except OSError as exc:
        raise ShapeError(f"{name}: cannot be read ({exc.strerror})") from None
    return load_shape_bytes(data, name, scale, scale_override, layer, check=check)
