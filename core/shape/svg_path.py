"""SVG path data and point lists, in user units.

``d`` attributes (M L H V C S Q T A Z, absolute and relative) and ``points`` attributes.
Curves and arcs are sampled at most ``spacing`` user units apart (at least
:data:`MIN_CURVE_SAMPLES`, at most :data:`MAX_CURVE_SAMPLES` per segment).
"""

from __future__ import annotations

import math
import re

import numpy as np

from core.errors import ShapeError

MAX_PATH_POINTS = 1_000_000
"""Most points the curves of one path may be sampled to (a shape's point limit)."""
MIN_CURVE_SAMPLES = 8
MAX_CURVE_SAMPLES = 4096
NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_PATH_TOKEN = re.compile(rf"\s*,?\s*([MmLlHhVvCcSsQqTtAaZz]|{NUMBER})")
_NUMBER_TOKEN = re.compile(rf"\s*,?\s*({NUMBER})")
_FLAG_TOKEN = re.compile(r"\s*,?\s*([01])")
_ARITY = {"M": 2, "L": 2, "H": 1, "V": 1, "C": 6, "S": 4, "Q": 4, "T": 2, "A": 7, "Z": 0}


def polyline_points(text: str, source: str) -> np.ndarray:
    """The vertices of a ``points`` attribute."""
    values = numbers(text, source, "polyline points")
    if len(values) % 2:
        raise ShapeError(f"{source}: polyline points has an odd number of coordinates")
    return np.asarray(values, dtype=float).reshape(-1, 2)


def numbers(text: str, source: str, what: str) -> list[float]:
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
        self.emitted = 0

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
            self._line_command(upper, base, args)
        elif upper in "CSQT":
            self._curve_command(upper, base, args)
        else:
            self._arc_to(args[:3], bool(args[3]), bool(args[4]), base + args[5:7])
        if upper not in "CSQT":
            self.last_ctrl = None
        self.last_cmd = cmd

    def _line_command(self, upper: str, base: np.ndarray, args: list[float]) -> None:
        """L, H or V."""
        if upper == "L":
            target = base + args
        elif upper == "H":
            target = np.array([base[0] + args[0], self.current[1]])
        else:
            target = np.array([self.current[0], base[1] + args[0]])
        self._line_to(target)

    def _curve_command(self, upper: str, base: np.ndarray, args: list[float]) -> None:
        """C, S (cubic) or Q, T (quadratic); S and T reflect the previous control point."""
        if upper == "C":
            ctrl = [base + args[0:2], base + args[2:4], base + args[4:6]]
        elif upper == "S":
            ctrl = [self._reflected("CcSs"), base + args[0:2], base + args[2:4]]
        elif upper == "Q":
            ctrl = [base + args[0:2], base + args[2:4]]
        else:
            ctrl = [self._reflected("QqTt"), base + args[0:2]]
        self._curve_to(np.array([self.current, *ctrl]))
        self.last_ctrl = ctrl[-2]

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
        n = int(np.clip(math.ceil(length / self.spacing), MIN_CURVE_SAMPLES, MAX_CURVE_SAMPLES))
        self.emitted += n
        if self.emitted > MAX_PATH_POINTS:  # checked before the points are made
            raise ShapeError(f"{self.source}: the path samples to more than {MAX_PATH_POINTS} "
                             "points; a shape may have at most that many")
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


def path_points(text: str, source: str, spacing: float) -> np.ndarray:
    """The vertices of a ``d`` attribute; exactly one drawing subpath is allowed."""
    subpaths = _PathReader(text, source, spacing).read()
    if not subpaths:
        raise ShapeError(f"{source}: the path draws nothing")
    if len(subpaths) > 1:
        raise ShapeError(f"{source}: the path has {len(subpaths)} subpaths; draw a single stroke")
    return subpaths[0]
