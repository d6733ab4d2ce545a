"""SVG path data and point lists, in user units.

``d`` attributes (M L H V C S Q T A Z, absolute and relative) and ``points`` attributes.
Curves and arcs are sampled at most ``spacing`` user units apart (at least
:data:`MIN_CURVE_SAMPLES`, at most :data:`MAX_CURVE_SAMPLES` per segment).

The work is linear in the path's length and bounded: a path may have at most
:data:`MAX_PATH_SEGMENTS` commands (explicit or implicit), refused before parsing when its
command letters already exceed it and otherwise as soon as the count passes, and sample to at
most :data:`MAX_PATH_POINTS` points, refused before they are made. The reader only records
each Bezier segment's control points; all of them are sampled at the end in one vectorised
pass.
"""

from __future__ import annotations

import math
import re

import numpy as np

from core.errors import ShapeError

MAX_PATH_POINTS = 1_000_000
"""Most points the curves of one path may be sampled to (a shape's point limit)."""
MAX_PATH_SEGMENTS = 50_000
"""Most commands one path may have: each moveto, line, curve, arc or close, explicit or implicit.

Far more than a drawn cable route needs (a 5 m stroke in 0.1 mm segments); beyond it a path is
refused before it is sampled, so that reading one stays well under a second of work.
"""
MIN_CURVE_SAMPLES = 8
MAX_CURVE_SAMPLES = 4096
NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_PATH_TOKEN = re.compile(rf"\s*,?\s*([MmLlHhVvCcSsQqTtAaZz]|{NUMBER})")
_NUMBER_TOKEN = re.compile(rf"\s*,?\s*({NUMBER})")
_FLAG_TOKEN = re.compile(r"\s*,?\s*([01])")
_COMMAND_LETTERS = "MmLlHhVvCcSsQqTtAaZz"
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
    """Reads SVG path data into one list of points per subpath, in user units.

    Positions are plain float pairs while reading (a NumPy call per command would cost more
    than the parse itself); Bezier segments are only recorded, and sampled together at the end.
    """

    def __init__(self, text: str, source: str, spacing: float) -> None:
        self.text, self.source, self.spacing = text, source, spacing
        self.pos = 0
        #: Per subpath: explicit points (float pairs or arc sample rows) and recorded curves
        #: (their index into ``curve_ctrl``, an int).
        self.subpaths: list[list] = []
        self.current = (0.0, 0.0)
        self.start = (0.0, 0.0)
        self.last_ctrl: tuple[float, float] | None = None  # reflected by S and T
        self.last_cmd = ""
        self.emitted = 0
        self.segments = 0
        # Bezier segments for the final vectorised sampling: four controls each (a quadratic's
        # last one repeated; its degree in ``curve_degree``).
        self.curve_ctrl: list[tuple[float, ...]] = []
        self.curve_degree: list[int] = []
        self.arc_samples = 0

    def error(self, problem: str) -> ShapeError:
        """A ShapeError naming the position in the path data."""
        near = self.text[self.pos : self.pos + 12]
        return ShapeError(f"{self.source}: invalid path data near {near!r}: {problem}")

    def read(self) -> list[np.ndarray]:
        """Parse everything; returns the subpaths that draw something."""
        self._check_command_letters()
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
            self._count_command()
            self._command(cmd)
            if cmd in "Mm":  # further coordinate pairs after M are implicit L
                cmd = "l" if cmd == "m" else "L"
            if cmd in "Zz":
                cmd = ""
        curves = self._sampled_curves()
        return [_joined(s, curves) for s in self.subpaths if len(s) > 1]

    def _check_command_letters(self) -> None:
        """Refuse before parsing a path whose command letters (a lower bound) pass the bound."""
        letters = sum(map(self.text.count, _COMMAND_LETTERS))  # at C speed
        if letters > MAX_PATH_SEGMENTS:
            raise ShapeError(f"{self.source}: the path has {letters} commands; a shape path may "
                             f"have at most {MAX_PATH_SEGMENTS}")

    def _count_command(self) -> None:
        """Count one command (explicit or implicit); refuse as soon as the bound is passed."""
        self.segments += 1
        if self.segments > MAX_PATH_SEGMENTS:
            raise ShapeError(f"{self.source}: the path has more than {MAX_PATH_SEGMENTS} "
                             "commands; a shape path may have at most that many")

    def _curve_counts(self, ctrl: np.ndarray, degree: np.ndarray) -> np.ndarray:
        """Samples per curve from its control net's length; refused past the point limit."""
        net = np.diff(ctrl, axis=1)  # (K, 3, 2)
        length = np.sqrt((net * net).sum(axis=2))
        length = np.where(degree == 3, length.sum(axis=1), length[:, :2].sum(axis=1))
        length = np.where(np.isfinite(length), length, 0.0)
        n = np.clip(np.ceil(length / self.spacing), MIN_CURVE_SAMPLES, MAX_CURVE_SAMPLES)
        n = n.astype(np.int64)
        if self.arc_samples + int(n.sum()) > MAX_PATH_POINTS:  # before the points are made
            raise ShapeError(f"{self.source}: the path samples to more than {MAX_PATH_POINTS} "
                             "points; a shape may have at most that many")
        return n

    def _sampled_curves(self) -> list[np.ndarray]:
        """Every recorded Bezier segment sampled, in one vectorised pass: one (n, 2) each."""
        if not self.curve_ctrl:
            return []
        ctrl = np.array(self.curve_ctrl).reshape(-1, 4, 2)  # (K, 4, 2)
        degree = np.array(self.curve_degree)  # (K,)
        n = self._curve_counts(ctrl, degree)  # (K,)
        which = np.repeat(np.arange(len(n)), n)
        first = np.cumsum(n) - n
        t = ((np.arange(len(which)) - first[which] + 1) / n[which])[:, None]  # (T, 1), in (0, 1]
        u = 1.0 - t
        c = ctrl[which]  # (T, 4, 2)
        cubic = u**3 * c[:, 0] + 3 * u**2 * t * c[:, 1] + 3 * u * t**2 * c[:, 2] + t**3 * c[:, 3]
        quad = u**2 * c[:, 0] + 2 * u * t * c[:, 1] + t**2 * c[:, 2]
        points = np.where((degree[which] == 3)[:, None], cubic, quad)
        return np.split(points, first[1:])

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
        bx, by = self.current if relative else (0.0, 0.0)
        # The command's points, made absolute (H and V keep the other coordinate below).
        pts = [(bx + args[k], by + args[k + 1]) for k in range(0, len(args) - 1, 2)]
        if upper == "M":
            self.current = self.start = pts[0]
            self.subpaths.append([pts[0]])
        elif upper == "Z":
            self._line_to(self.start)
        elif upper == "L":
            self._line_to(pts[0])
        elif upper == "H":
            self._line_to((bx + args[0], self.current[1]))
        elif upper == "V":
            self._line_to((self.current[0], by + args[0]))
        elif upper in "CSQT":
            self._curve_command(upper, pts)
        else:
            end = np.array([bx + args[5], by + args[6]])
            self._arc_to(args[:3], bool(args[3]), bool(args[4]), end)
        if upper not in "CSQT":
            self.last_ctrl = None
        self.last_cmd = cmd

    def _curve_command(self, upper: str, pts: list[tuple[float, float]]) -> None:
        """C, S (cubic) or Q, T (quadratic); S and T reflect the previous control point."""
        if upper in "ST":
            pts = [self._reflected("CcSs" if upper == "S" else "QqTt"), *pts]
        self._curve_to([self.current, *pts])
        self.last_ctrl = pts[-2]

    def _reflected(self, family: str) -> tuple[float, float]:
        """The first control point of S/T: the previous one mirrored through the current point."""
        if self.last_ctrl is not None and self.last_cmd and self.last_cmd in family:
            (x, y), (lx, ly) = self.current, self.last_ctrl
            return (2.0 * x - lx, 2.0 * y - ly)
        return self.current

    def _emit(self, part: object, end: tuple[float, float]) -> None:
        """Append a point, arc samples or a curve's index to the subpath; ``end`` is next."""
        if not self.subpaths or self.last_cmd in ("Z", "z"):
            # Drawing after Z (or without M) starts a new subpath at the current point.
            self.subpaths.append([self.current])
        self.subpaths[-1].append(part)
        self.current = end

    def _line_to(self, target: tuple[float, float]) -> None:
        self._emit(target, target)

    def _curve_to(self, ctrl: list[tuple[float, float]]) -> None:
        """Record a quadratic (3 controls) or cubic (4 controls) Bezier curve for sampling."""
        self.curve_degree.append(len(ctrl) - 1)
        flat = [v for p in ctrl for v in p]
        self.curve_ctrl.append(tuple(flat) if len(ctrl) == 4 else (*flat, *ctrl[-1]))
        self._emit(len(self.curve_ctrl) - 1, ctrl[-1])

    def _arc_samples(self, length: float) -> np.ndarray:
        """Sample parameters in (0, 1] of an arc of ``length`` user units; counted."""
        length = length if math.isfinite(length) else 0.0
        n = int(min(max(math.ceil(length / self.spacing), MIN_CURVE_SAMPLES), MAX_CURVE_SAMPLES))
        self.arc_samples += n
        if self.arc_samples > MAX_PATH_POINTS:  # checked before the points are made
            raise ShapeError(f"{self.source}: the path samples to more than {MAX_PATH_POINTS} "
                             "points; a shape may have at most that many")
        return np.linspace(0.0, 1.0, n + 1)[1:]

    def _arc_to(self, ellipse: list[float], large: bool, sweep: bool, end: np.ndarray) -> None:
        """Sample an elliptical arc (SVG 1.1 implementation notes F.6.5 and F.6.6).

        Args:
            ellipse: ``[rx, ry, x-axis rotation in degrees]`` of the arc's ellipse.
            large: The large-arc flag.
            sweep: The sweep flag (positive angle direction).
            end: The arc's end point.
        """
        p0 = np.array(self.current)
        rx, ry, phi_deg = abs(ellipse[0]), abs(ellipse[1]), ellipse[2]
        if rx == 0.0 or ry == 0.0 or np.array_equal(p0, end):
            self._line_to((float(end[0]), float(end[1])))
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
        t = theta + delta * self._arc_samples(abs(delta) * max(rx, ry))
        x, y = rx * np.cos(t), ry * np.sin(t)
        pts = np.column_stack([cphi * x - sphi * y, sphi * x + cphi * y]) + centre
        pts[-1] = end
        self._emit(pts, (float(end[0]), float(end[1])))


def _joined(parts: list, curves: list[np.ndarray]) -> np.ndarray:
    """A subpath's points: its explicit points, arc samples and curves' samples, in order."""
    rows: list[np.ndarray] = []
    run: list[tuple[float, float]] = []
    for part in parts:
        if isinstance(part, tuple):
            run.append(part)
            continue
        if run:
            rows.append(np.array(run, dtype=float))
            run = []
        rows.append(curves[part] if isinstance(part, int) else part)
    if run:
        rows.append(np.array(run, dtype=float))
    return np.concatenate(rows)  # (N, 2)


def path_points(text: str, source: str, spacing: float) -> np.ndarray:
    """The vertices of a ``d`` attribute; exactly one drawing subpath is allowed."""
    subpaths = _PathReader(text, source, spacing).read()
    if not subpaths:
        raise ShapeError(f"{source}: the path draws nothing")
    if len(subpaths) > 1:
        raise ShapeError(f"{source}: the path has {len(subpaths)} subpaths; draw a single stroke")
    return subpaths[0]
