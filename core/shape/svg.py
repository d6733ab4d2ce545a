"""SVG shape input: the first visible ``<path>``, ``<polyline>`` or ``<line>`` as a board curve.

Drawings are read as drawing programs write them:

- ``<use>`` referencing one of those elements (``href`` or ``xlink:href``) draws it at the
  ``use``'s place (its ``x``/``y`` and ``transform``);
- elements with ``display="none"`` (hiding their whole subtree) or ``visibility="hidden"``
  (inherited, unless a descendant sets it ``visible``), as attributes or in ``style``, are
  skipped, and so is reusable content (``<defs>``, ``<symbol>``, ...) except through ``<use>``;
- ``transform`` attributes of the element and its ancestors are applied;
- units: where the root's ``width`` and ``height`` carry absolute units (mm, cm, in, pt, pc, px
  at 96 per inch) they give the metres per user unit, with the ``viewBox``; otherwise user units
  are multiplied by ``scale``. An explicit ``scale`` (``--scale``) overrides the units.

y is flipped (SVG y points down): with a ``viewBox`` (or numeric ``width``/``height``) the
canvas's bottom-left corner becomes the board origin, otherwise ``(x, y) -> (x s, -y s)``.
Path data is parsed by :mod:`core.shape.svg_path`.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from typing import NamedTuple

import numpy as np

from core.errors import ShapeError
from core.shape.svg_path import (
    MAX_CURVE_SAMPLES,
    NUMBER,
    numbers,
    path_points,
    polyline_points,
)

SAMPLE_SPACING_M = 0.0005
"""Largest spacing of samples along SVG curves and arcs on the board, in [m]."""

MAX_DEPTH = 100
"""Deepest element nesting read (drawing programs nest a few groups)."""

MAX_ELEMENTS = 100_000
"""Most elements a drawing may have."""

_DRAWN = frozenset({"path", "polyline", "line"})
# Subtrees that define reusable content rather than drawing it.
_NON_RENDERED = frozenset({"defs", "clipPath", "mask", "marker", "pattern", "symbol", "metadata"})
_NUMBER = NUMBER
_TRANSFORM = re.compile(r"\s*,?\s*(matrix|translate|scale|rotate|skewX|skewY)\s*\(([^)]*)\)")
_LENGTH = re.compile(rf"\s*({_NUMBER})\s*(mm|cm|in|pt|pc|px)\s*")
_UNIT_M = {"mm": 1e-3, "cm": 1e-2, "in": 0.0254, "pt": 0.0254 / 72, "pc": 0.0254 / 6,
           "px": 0.0254 / 96}
_HREFS = ("href", "{http://www.w3.org/1999/xlink}href")


class _Found(NamedTuple):
    """A drawn element and the transform from its user space to the root's."""

    element: ET.Element
    transform: np.ndarray  # (3, 3)


def _local(tag: object) -> str:
    """Tag name without its XML namespace ("" for comments and processing instructions)."""
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else ""


def load_svg(data: bytes, source: str, scale: float, *, scale_override: bool = True
             ) -> np.ndarray:
    """Read the first visible path, polyline or line of an SVG document.

    Args:
        data: The SVG document.
        source: Name used in messages.
        scale: Size of one SVG user unit on the board, in [m], where the document does not
            give one (or always, with ``scale_override``).
        scale_override: Use ``scale`` even where the root's ``width``/``height`` carry
            absolute units (see :func:`_unit_size_m`).

    Returns:
        The curve in [m], board frame (not yet validated).  # (N, 2)

    Raises:
        ShapeError: Malformed XML or path data, no drawn element, several subpaths, too many
            or too deeply nested elements.
    """
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise ShapeError(f"{source}: not valid SVG ({exc})") from None
    if _local(root.tag) != "svg":
        raise ShapeError(f"{source}: the root element is <{_local(root.tag)}>, not <svg>")
    count = sum(1 for _ in root.iter())
    if count > MAX_ELEMENTS:
        raise ShapeError(f"{source}: has {count} elements; at most {MAX_ELEMENTS} are read")
    ids = {e.get("id"): e for e in root.iter() if e.get("id")}
    found = _first_shape(root, np.eye(3), _Walk(source, ids, hidden=False))
    if found is None:
        raise ShapeError(f"{source}: no visible <path>, <polyline> or <line> element found")
    canvas = _canvas(root)
    if not scale_override:
        scale = _unit_size_m(root, canvas) or scale
    points = _element_points(found, source, scale)
    if canvas is None:
        return np.column_stack([points[:, 0] * scale, -points[:, 1] * scale])
    min_x, min_y, _, height = canvas
    x = (points[:, 0] - min_x) * scale
    return np.column_stack([x, (min_y + height - points[:, 1]) * scale])


def _element_points(found: _Found, source: str, scale: float) -> np.ndarray:
    """The element's vertices in the root's user units."""
    element, transform = found
    magnification = math.sqrt(abs(np.linalg.det(transform[:2, :2]))) or 1.0
    spacing = SAMPLE_SPACING_M / (scale * magnification)  # in user units
    tag = _local(element.tag)
    if tag == "polyline":
        points = polyline_points(element.get("points", ""), source)
    elif tag == "line":
        values = [element.get(k, "0") for k in ("x1", "y1", "x2", "y2")]
        ends = np.array(numbers(" ".join(values), source, "line coordinates")).reshape(2, 2)
        # Sampled like a curve: a straight run is a shape too, and needs 3 distinct points.
        count = max(2, min(MAX_CURVE_SAMPLES, math.ceil(np.linalg.norm(ends[1] - ends[0])
                                                         / spacing)))
        points = ends[0] + np.linspace(0.0, 1.0, count + 1)[:, None] * (ends[1] - ends[0])
    else:
        points = path_points(element.get("d", ""), source, spacing)
    return points @ transform[:2, :2].T + transform[:2, 2]


class _Walk(NamedTuple):
    """What the search carries down the tree."""

    source: str
    ids: dict[str, ET.Element]
    hidden: bool  # visibility inherited from the ancestors
    depth: int = 1
    uses: int = 0  # <use> indirections followed on this branch


def _presentation(element: ET.Element, name: str) -> str | None:
    """A presentation attribute, from ``style`` (which wins) or the attribute itself."""
    for item in element.get("style", "").split(";"):
        key, _, value = item.partition(":")
        if key.strip() == name:
            return value.strip()
    value = element.get(name)
    return value.strip() if value is not None else None


def _first_shape(node: ET.Element, transform: np.ndarray, walk: _Walk) -> _Found | None:
    """Depth-first search, in document order, for the first visible drawn element."""
    if walk.depth > MAX_DEPTH:
        raise ShapeError(f"{walk.source}: elements nested more than {MAX_DEPTH} deep; at most "
                         f"{MAX_DEPTH} levels are read")
    for child in node:
        found = _visit(child, transform, walk)
        if found is not None:
            return found
    return None


def _visit(child: ET.Element, transform: np.ndarray, walk: _Walk) -> _Found | None:
    """The first visible drawn element at or under ``child``."""
    tag = _local(child.tag)
    if tag in _NON_RENDERED or _presentation(child, "display") == "none":
        return None
    visibility = _presentation(child, "visibility")
    hidden = walk.hidden if visibility in (None, "inherit") else visibility != "visible"
    local = transform @ _parse_transform(child.get("transform", ""), walk.source)
    if tag in _DRAWN:
        return None if hidden else _Found(child, local)
    inner = walk._replace(hidden=hidden, depth=walk.depth + 1)
    if tag == "use":
        return _visit_use(child, local, inner)
    return _first_shape(child, local, inner)


def _visit_use(use: ET.Element, transform: np.ndarray, walk: _Walk) -> _Found | None:
    """What a ``<use>`` draws: its referenced element, moved by the use's x and y."""
    href = next((use.get(k) for k in _HREFS if use.get(k)), "")
    target = walk.ids.get(href[1:]) if href.startswith("#") else None
    if target is None or walk.uses >= MAX_DEPTH:
        return None
    shift = np.eye(3)
    shift[:2, 2] = numbers(f"{use.get('x', '0')} {use.get('y', '0')}", walk.source, "use x/y")
    if _local(target.tag) in _NON_RENDERED:  # <use> of a <symbol>: its content
        return _first_shape(target, transform @ shift, walk._replace(uses=walk.uses + 1))
    holder = ET.Element("g")
    holder.append(target)
    return _first_shape(holder, transform @ shift, walk._replace(uses=walk.uses + 1))


def _canvas(root: ET.Element) -> tuple[float, float, float, float] | None:
    """``(min_x, min_y, width, height)`` of the drawing in user units, if it is declared."""
    view_box = root.get("viewBox")
    if view_box:
        values = [float(v) for v in re.findall(_NUMBER, view_box)]
        if len(values) == 4 and values[2] > 0 and values[3] > 0:
            return values[0], values[1], values[2], values[3]
    width, height = root.get("width", ""), root.get("height", "")
    unitless = re.compile(rf"\s*({_NUMBER})\s*(px)?\s*")
    w, h = unitless.fullmatch(width), unitless.fullmatch(height)
    if w and h and float(w.group(1)) > 0 and float(h.group(1)) > 0:
        return 0.0, 0.0, float(w.group(1)), float(h.group(1))
    return None


def _length_m(text: str) -> float | None:
    """A CSS length with an absolute unit (mm cm in pt pc px) in [m]; None if unitless or bad."""
    match = _LENGTH.fullmatch(text or "")
    if match is None or float(match.group(1)) <= 0.0:
        return None
    return float(match.group(1)) * _UNIT_M[match.group(2)]


def _unit_size_m(root: ET.Element, canvas: tuple[float, float, float, float] | None
                 ) -> float | None:
    """Metres per user unit from the root's absolute ``width``/``height``, if both have units.

    With a ``viewBox`` the canvas maps onto width x height (preserveAspectRatio's default
    "meet": the smaller of the two ratios); without one a user unit is a CSS px (1/96 in).
    Unitless sizes (user units) say nothing physical: the caller's scale applies.
    """
    width, height = _length_m(root.get("width", "")), _length_m(root.get("height", ""))
    if width is None or height is None:
        return None
    if canvas is None or root.get("viewBox") is None:
        return _UNIT_M["px"]
    return min(width / canvas[2], height / canvas[3])


def _parse_transform(text: str, source: str) -> np.ndarray:
    """The 3x3 affine matrix of an SVG ``transform`` attribute (identity when empty)."""
    out = np.eye(3)
    pos = 0
    text = text.strip()
    while pos < len(text):
        match = _TRANSFORM.match(text, pos)
        if match is None:
            raise ShapeError(f"{source}: unsupported transform {text!r}")
        name, args = match.group(1), [float(v) for v in re.findall(_NUMBER, match.group(2))]
        out = out @ _transform_matrix(name, args, f"{source}: malformed transform {text!r}")
        pos = match.end()
        while pos < len(text) and text[pos] in " \t\r\n,":
            pos += 1
    return out


def _transform_matrix(name: str, args: list[float], error: str) -> np.ndarray:
    """One SVG transform function as a 3x3 matrix."""
    m = np.eye(3)
    if name == "matrix" and len(args) == 6:
        m[:2, :] = np.array(args).reshape(3, 2).T
    elif name == "translate" and len(args) in (1, 2):
        m[:2, 2] = [args[0], args[1] if len(args) == 2 else 0.0]
    elif name == "scale" and len(args) in (1, 2):
        m[0, 0], m[1, 1] = args[0], args[1] if len(args) == 2 else args[0]
    elif name == "rotate" and len(args) in (1, 3):
        a = math.radians(args[0])
        c, s = math.cos(a), math.sin(a)
        m[:2, :2] = [[c, -s], [s, c]]
        if len(args) == 3:
            cx, cy = args[1], args[2]
            m[:2, 2] = [cx - c * cx + s * cy, cy - s * cx - c * cy]
    elif name == "skewX" and len(args) == 1:
        m[0, 1] = math.tan(math.radians(args[0]))
    elif name == "skewY" and len(args) == 1:
        m[1, 0] = math.tan(math.radians(args[0]))
    else:
        raise ShapeError(error)
    return m
