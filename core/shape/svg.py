"""SVG shape input: the first ``<path>`` or ``<polyline>`` of a drawing as a board curve.

Path commands M L H V C S Q T A Z are read in absolute and relative form; curves and arcs are
sampled at most :data:`SAMPLE_SPACING_M` apart on the board. ``transform`` attributes of the
element and its ancestors are applied. User units are multiplied by ``scale`` and y is flipped
(SVG y points down): with a ``viewBox`` (or numeric ``width``/``height``) the canvas's
bottom-left corner becomes the board origin, otherwise ``(x, y) -> (x * scale, -y * scale)``.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET

import numpy as np

from core.errors import ShapeError

SAMPLE_SPACING_M = 0.0005
"""Largest spacing of samples along SVG curves and arcs on the board, in [m]."""

MAX_DEPTH = 100
"""Deepest element nesting read (drawing programs nest a few groups)."""

_MIN_CURVE_SAMPLES = 8
_MAX_CURVE_SAMPLES = 4096
# Subtrees that define reusable content rather than drawing it.
_NON_RENDERED = frozenset({"defs", "clipPath", "mask", "marker", "pattern", "symbol", "metadata"})
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_PATH_TOKEN = re.compile(rf"\s*,?\s*([MmLlHhVvCcSsQqTtAaZz]|{_NUMBER})")
_NUMBER_TOKEN = re.compile(rf"\s*,?\s*({_NUMBER})")
_FLAG_TOKEN = re.compile(r"\s*,?\s*([01])")
_TRANSFORM = re.compile(r"\s*,?\s*(matrix|translate|scale|rotate|skewX|skewY)\s*\(([^)]*)\)")
_LENGTH = re.compile(rf"\s*({_NUMBER})\s*(mm|cm|in|pt|pc|px)\s*")
_UNIT_M = {"mm": 1e-3, "cm": 1e-2, "in": 0.0254, "pt": 0.0254 / 72, "pc": 0.0254 / 6,
           "px": 0.0254 / 96}
_ARITY = {"M": 2, "L": 2, "H": 1, "V": 1, "C": 6, "S": 4, "Q": 4, "T": 2, "A": 7, "Z": 0}


def _local(tag: str) -> str:
    """Tag name without its XML namespace."""
    return tag.rsplit("}", 1)[-1]


def load_svg(data: bytes, source: str, scale: float, *, scale_override: bool = True
             ) -> np.ndarray:
    """Read the first path or polyline of an SVG document.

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
        ShapeError: Malformed XML or path data, no path or polyline, several subpaths.
    """
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise ShapeError(f"{source}: not valid SVG ({exc})") from None
    if _local(root.tag) != "svg":
        raise ShapeError(f"{source}: the root element is <{_local(root.tag)}>, not <svg>")
    found = _first_shape(root, np.eye(3), source)
    if found is None:
        raise ShapeError(f"{source}: no <path> or <polyline> element found")
    element, transform = found
    magnification = math.sqrt(abs(np.linalg.det(transform[:2, :2]))) or 1.0
    spacing = SAMPLE_SPACING_M / (scale * magnification)  # in user units
    if _local(element.tag) == "polyline":
        points = _polyline_points(element.get("points", ""), source)
    else:
        points = _path_points(element.get("d", ""), source, spacing)
    points = points @ transform[:2, :2].T + transform[:2, 2]
    canvas = _canvas(root)
    if not scale_override:
        scale = _unit_size_m(root, canvas) or scale
    if canvas is None:
        return np.column_stack([points[:, 0] * scale, -points[:, 1] * scale])
    min_x, min_y, _, height = canvas
    x = (points[:, 0] - min_x) * scale
    return np.column_stack([x, (min_y + height - points[:, 1]) * scale])


def _first_shape(
    node: ET.Element, transform: np.ndarray, source: str, depth: int = 1
) -> tuple[ET.Element, np.ndarray] | None:
    """Depth-first search, in document order, for the first path or polyline and its transform."""
    if depth > MAX_DEPTH:
        raise ShapeError(f"{source}: elements nested more than {MAX_DEPTH} deep; at most "
                         f"{MAX_DEPTH} levels are read")
    for child in node:
        tag = _local(child.tag) if isinstance(child.tag, str) else ""
        if tag in _NON_RENDERED:
            continue
        local = transform @ _parse_transform(child.get("transform", ""), source)
        if tag in ("path", "polyline"):
            return child, local
        found = _first_shape(child, local, source, depth + 1)
        if found is not None:
            return found
    return None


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


def _polyline_points(text: str, source: str) -> np.ndarray:
    """The vertices of a ``points`` attribute."""
    values = _numbers(text, source, "polyline points")
    if len(values) % 2:
        raise ShapeError(f"{source}: polyline points has an odd number of coordinates")
    return np.asarray(values, dtype=float).reshape(-1, 2)


def _numbers(text: str, source: str, what: str) -> list[float]:
    """All numbers of a comma/space-separated list, rejecting anything else."""
    values, pos = [], 0
    while pos < len(text):
        match = _NUMBER_TOKEN.match(text, pos)
        if match is None:
            if text[pos:].strip(" \t\r\n,") == "":
                break
            raise ShapeError(f"{source}: invalid {what} near {text[pos : pos + 12]!r}")
        values.append(float(match.group(1)))
        pos = match.end()
    return values


class _PathReader:
    """Reads SVG path data into one list of points per subpath, in user units."""

    def __init__(self, text: str, source: str, spacing: float) -> None:
        self.text, self.source, self.spacing = text, source, spacing
        self.pos = 0
        self.subpaths: list[list[np.ndarray]] = []
        self.current = np.zeros(2)
        self.start = np.zeros(2)
        self.last_ctrl: np.ndarray | None = None  # reflected by S (cubic) and T (quadratic)
        self.last_cmd = ""

    def error(self, problem: str) -> ShapeError:
        """A ShapeError naming the position in the path data."""
        near = self.text[self.pos : self.pos + 12]
        return ShapeError(f"{self.source}: invalid path data near {near!r}: {problem}")

    def read(self) -> list[np.ndarray]:
        """Parse everything; returns the subpaths that draw something."""
        cmd = ""
        while True:
            match = _PATH_TOKEN.match(self.text, self.pos)
            if match is None:
                if self.text[self.pos :].strip(" \t\r\n,") == "":
                    break
                raise self.error("unexpected character")
            token = match.group(1)
            if token.isalpha():
                if not self.subpaths and token not in "Mm":
                    raise self.error("path data must start with a moveto (M)")
                cmd = token
                self.pos = match.end()
            elif not cmd:
                raise self.error("a number where a command was expected")
            elif cmd in "Zz":
                raise self.error("numbers after Z")
            self._command(cmd)
            if cmd in "Mm":  # further coordinate pairs after M are implicit L
                cmd = "l" if cmd == "m" else "L"
            if cmd in "Zz":
                cmd = ""
        return [np.array(s) for s in self.subpaths if len(s) > 1]

    def _args(self, cmd: str) -> list[float]:
        upper = cmd.upper()
        values = []
        for k in range(_ARITY[upper]):
            pattern = _FLAG_TOKEN if upper == "A" and k in (3, 4) else _NUMBER_TOKEN
            match = pattern.match(self.text, self.pos)
            if match is None:
                raise self.error(f"command {cmd!r} needs {_ARITY[upper]} numbers")
            values.append(float(match.group(1)))
            self.pos = match.end()
        return values

    def _command(self, cmd: str) -> None:
        upper, relative = cmd.upper(), cmd.islower()
        args = self._args(cmd)
        base = self.current if relative else np.zeros(2)
        if upper == "M":
            self.current = base + args
            self.start = self.current.copy()
            self.subpaths.append([self.current.copy()])
        elif upper == "Z":
            self._line_to(self.start)
        elif upper in "LHV":
            if upper == "L":
                target = base + args
            elif upper == "H":
                target = np.array([base[0] + args[0], self.current[1]])
            else:
                target = np.array([self.current[0], base[1] + args[0]])
            self._line_to(target)
        elif upper in "CS":
            if upper == "C":
                c1, c2, end = base + args[0:2], base + args[2:4], base + args[4:6]
            else:
                c1 = self._reflected("CcSs")
                c2, end = base + args[0:2], base + args[2:4]
            self._curve_to(np.array([self.current, c1, c2, end]))
            self.last_ctrl = c2
        elif upper in "QT":
            if upper == "Q":
                c1, end = base + args[0:2], base + args[2:4]
            else:
                c1 = self._reflected("QqTt")
                end = base + args[0:2]
            self._curve_to(np.array([self.current, c1, end]))
            self.last_ctrl = c1
        else:
            self._arc_to(args[:3], bool(args[3]), bool(args[4]), base + args[5:7])
        if upper not in "CSQT":
            self.last_ctrl = None
        self.last_cmd = cmd

    def _reflected(self, family: str) -> np.ndarray:
        """The first control point of S/T: the previous one mirrored through the current point."""
        if self.last_ctrl is not None and self.last_cmd and self.last_cmd in family:
            return 2.0 * self.current - self.last_ctrl
        return self.current.copy()

    def _emit(self, points: np.ndarray) -> None:
        if not self.subpaths or self.last_cmd in ("Z", "z"):
            # Drawing after Z (or without M) starts a new subpath at the current point.
            self.subpaths.append([self.current.copy()])
        self.subpaths[-1].extend(points)
        self.current = np.array(points[-1], dtype=float)

    def _line_to(self, target: np.ndarray) -> None:
        self._emit([np.asarray(target, dtype=float)])

    def _samples(self, length: float) -> np.ndarray:
        n = int(np.clip(math.ceil(length / self.spacing), _MIN_CURVE_SAMPLES, _MAX_CURVE_SAMPLES))
        return np.linspace(0.0, 1.0, n + 1)[1:, None]

    def _curve_to(self, ctrl: np.ndarray) -> None:
        """Sample a quadratic (3 controls) or cubic (4 controls) Bezier curve."""
        t = self._samples(float(np.linalg.norm(np.diff(ctrl, axis=0), axis=1).sum()))
        degree = len(ctrl) - 1
        coeff = [math.comb(degree, k) * t**k * (1.0 - t) ** (degree - k) for k in range(degree + 1)]
        self._emit(list(sum(c * p for c, p in zip(coeff, ctrl, strict=True))))

    def _arc_to(self, ellipse: list[float], large: bool, sweep: bool, end: np.ndarray) -> None:
        """Sample an elliptical arc (SVG 1.1 implementation notes F.6.5 and F.6.6).

        Args:
            ellipse: ``[rx, ry, x-axis rotation in degrees]`` of the arc's ellipse.
            large: The large-arc flag.
            sweep: The sweep flag (positive angle direction).
            end: The arc's end point.
        """
        p0 = self.current
        rx, ry, phi_deg = abs(ellipse[0]), abs(ellipse[1]), ellipse[2]
        if rx == 0.0 or ry == 0.0 or np.array_equal(p0, end):
            self._line_to(end)
            return
        phi = math.radians(phi_deg % 360.0)
        cphi, sphi = math.cos(phi), math.sin(phi)
        dx, dy = (p0 - end) / 2.0
        x1, y1 = cphi * dx + sphi * dy, -sphi * dx + cphi * dy
        grow = x1**2 / rx**2 + y1**2 / ry**2
        if grow > 1.0:  # radii too small to reach: scale them up just enough
            rx, ry = rx * math.sqrt(grow), ry * math.sqrt(grow)
        num = rx**2 * ry**2 - rx**2 * y1**2 - ry**2 * x1**2
        den = rx**2 * y1**2 + ry**2 * x1**2
        k = math.sqrt(max(num, 0.0) / den) * (-1.0 if large == sweep else 1.0)
        cx1, cy1 = k * rx * y1 / ry, -k * ry * x1 / rx
        centre = np.array([cphi * cx1 - sphi * cy1, sphi * cx1 + cphi * cy1]) + (p0 + end) / 2.0
        theta = math.atan2((y1 - cy1) / ry, (x1 - cx1) / rx)
        delta = math.atan2((-y1 - cy1) / ry, (-x1 - cx1) / rx) - theta
        if sweep and delta < 0.0:
            delta += 2.0 * math.pi
        elif not sweep and delta > 0.0:
            delta -= 2.0 * math.pi
        t = theta + delta * self._samples(abs(delta) * max(rx, ry))[:, 0]
        x, y = rx * np.cos(t), ry * np.sin(t)
        pts = np.column_stack([cphi * x - sphi * y, sphi * x + cphi * y]) + centre
        pts[-1] = end
        self._emit(list(pts))


def _path_points(text: str, source: str, spacing: float) -> np.ndarray:
    """The vertices of a ``d`` attribute; exactly one drawing subpath is allowed."""
    subpaths = _PathReader(text, source, spacing).read()
    if not subpaths:
        raise ShapeError(f"{source}: the path draws nothing")
    if len(subpaths) > 1:
        raise ShapeError(f"{source}: the path has {len(subpaths)} subpaths; draw a single stroke")
    return subpaths[0]
