"""The fixture layout: the planner's immutable result and its JSON form ``clipwright.layout/1``.

The JSON goes through the typed structs of :mod:`core.planning.layout_schema` both ways.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import msgspec
import numpy as np

from core.atomic import write_atomic
from core.errors import ClipwrightError, InputError
from core.planning import layout_schema as schema
from core.planning.layout_schema import REASONS, SCHEMA
from core.planning.params import PlanParams
from core.validate import frozen_array

__all__ = ["REASONS", "SCHEMA", "CurvatureProfile", "Fixture", "Layout", "clip_axis"]

Reason = Literal["curvature", "shape_error", "sag"]


def clip_axis(opening: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """The unit normal of ``opening`` (2,) in the board plane on the side of ``direction`` (2,).

    A clip's axis is orthogonal to its opening u by construction; ``direction`` (the shape's
    local direction) only picks which of the two normals points along the shape.
    """
    u = np.asarray(opening, dtype=float)
    axis = np.array([u[1], -u[0]]) / max(float(np.linalg.norm(u)), 1e-300)
    return axis if float(axis @ np.asarray(direction, dtype=float)) >= 0.0 else -axis


@dataclass(frozen=True)
class Fixture:
    """One clip fixture on the board plane M.

    Attributes:
        id: Label ``F1``, ``F2``, ... in order along the shape.
        position: Fixture position psi on the shape, board frame, in [m].  # (2,)
        arc_length: Arc length of the position along the shape, in [m].
        opening: Unit opening direction u in the board plane.  # (2,)
        reason: Why it was placed: ``curvature``, ``shape_error`` or ``sag``.
        clip: Part number of the clip chosen for it from a catalogue, or None.
    """

    id: str
    position: np.ndarray
    arc_length: float
    opening: np.ndarray
    reason: Reason
    clip: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", frozen_array(self.position))
        object.__setattr__(self, "opening", frozen_array(self.opening))
        if self.reason not in REASONS:
            raise InputError(
                f"fixture {self.id}: reason must be one of {REASONS}, got {self.reason!r}"
            )

    def to_doc(self) -> schema.FixtureDoc:
        """The fixture's typed JSON form."""
        return schema.FixtureDoc(
            id=self.id, position=(float(self.position[0]), float(self.position[1])),
            arc_length=float(self.arc_length),
            opening=(float(self.opening[0]), float(self.opening[1])), reason=self.reason,
            clip=self.clip)

    def to_dict(self) -> dict:
        """JSON form of the fixture."""
        return msgspec.to_builtins(self.to_doc())


#: Id of the assistive holder at the shape's start (the paper's assistive fixture, ``A0``).
START_HOLDER_ID = "A0"
#: Id of the assistive holder at the shape's end (``PlanParams.end_holder``, the cell's ``AE``).
END_HOLDER_ID = "AE"


def start_holder_fixture(position: np.ndarray, arc_length: float, axis: np.ndarray,
                         toward: np.ndarray | None) -> Fixture:
    """The assistive holder at the shape's start: at ``position`` [m] (2,), its axis ``axis``.

    Its opening is the axis's normal on the side away from ``toward`` (the first planned
    fixture, [m] (2,); the left normal if None): the cable is pulled toward that fixture,
    which loads the back wall; opening toward it, the leader's pull on the way to F1 would
    draw the cable out through the mouth. Its ``reason`` is ``sag``: it supports the cable.
    """
    at = np.asarray(position, dtype=float)[:2]
    t = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    left = np.array([-t[1], t[0]])
    if toward is not None and left @ (np.asarray(toward, dtype=float)[:2] - at) > 0.0:
        left = -left
    return Fixture(START_HOLDER_ID, at, float(arc_length), left, "sag")


def end_holder_fixture(position: np.ndarray, arc_length: float, axis: np.ndarray) -> Fixture:
    """The assistive holder at the shape's end: at ``position`` [m] (2,), its axis ``axis`` (2,).

    Its opening is the axis's left normal, its ``reason`` ``sag`` (it supports the cable).
    The rule of the start's holder (opening away from the next fixture) is not used: near a
    board edge it can turn the mouth toward the edge, where the follower's pose in front of it
    is out of reach.
    """
    t = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return Fixture(END_HOLDER_ID, np.asarray(position, dtype=float)[:2], float(arc_length),
                   np.array([-t[1], t[0]]), "sag")


@dataclass(frozen=True)
class CurvatureProfile:
    """Radius of curvature along the shape, before and after smoothing.

    ROC is signed (positive for left turns) and capped at ``±roc_cap`` [m] where the shape is
    straight, since the true value diverges there and JSON has no infinity.

    Attributes:
        arc_length: Arc length of every sample, in [m].  # (N,)
        raw: Signed ROC of every vertex of the resampled shape, in [m].  # (N,)
        smoothed: Signed ROC after spline fit and moving-average passes, in [m].  # (N,)
        extrema: Sample indices of the bend apexes found in the smoothed curve.
    """

    arc_length: np.ndarray
    raw: np.ndarray
    smoothed: np.ndarray
    extrema: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        for name in ("arc_length", "raw", "smoothed"):
            object.__setattr__(self, name, frozen_array(getattr(self, name)))
        object.__setattr__(self, "extrema", tuple(int(i) for i in self.extrema))


@dataclass(frozen=True)
class Layout:
    """A planned fixture layout for one desired shape.

    Attributes:
        points: The resampled desired shape S*, board frame, in [m].  # (N, 2)
        length: Arc length of the shape, in [m].
        params: The parameters it was planned with.
        curvature: ROC profile along the shape.
        fixtures: Fixtures ordered by arc length.
        shape_cost: Final shape cost J_s, in [m^2].
        converged: Whether J_s reached the cost threshold.
        max_span: Longest distance between consecutive supports (ends included), in [m].
        warnings: Human-readable warnings (binding constraints, unmet threshold).
        plan_s: Wall time the planner took, in [s].
        cost_history: J_s after the initial fixtures and after each added fixture, in [m^2].
        end_holder: The assistive holder planned at the shape's end (``PlanParams.end_holder``,
            id ``AE``), or None: a cell that has one then puts it at the shape's end.
        start_holder: The assistive holder ``A0`` planned on the rod at the shape's start
            (``PlanParams.start_on_rod``), or None: the cell puts ``A0`` at the shape's start.
    """

    points: np.ndarray
    length: float
    params: PlanParams
    curvature: CurvatureProfile
    fixtures: tuple[Fixture, ...]
    shape_cost: float
    converged: bool
    max_span: float
    warnings: tuple[str, ...] = ()
    plan_s: float = 0.0
    cost_history: tuple[float, ...] = ()
    end_holder: Fixture | None = None
    start_holder: Fixture | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", frozen_array(self.points))
        object.__setattr__(self, "fixtures", tuple(self.fixtures))
        object.__setattr__(self, "warnings", tuple(self.warnings))
        object.__setattr__(self, "cost_history", tuple(float(c) for c in self.cost_history))

    def fixture_tangent(self, fixture: Fixture) -> np.ndarray:
        """The clip's axis at ``fixture`` (2,): the unit tangent x' the cell and the skill use.

        It is the opening u turned by a right angle, oriented along increasing arc length (the
        side of the shape's direction around the fixture), so it is exactly orthogonal to u:
        the clip built in the cell (whose axis is z x u) and the skill's frame agree at any
        corner. One definition, used by the planner's opening and every consumer of a layout.
        """
        return clip_axis(fixture.opening, self._direction_at(fixture.arc_length))

    def _direction_at(self, s: float) -> np.ndarray:
        """The shape's central-difference direction at arc length ``s`` [m], (2,)."""
        arc = self.curvature.arc_length
        if arc.size != self.points.shape[0]:
            arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(self.points, axis=0),
                                                                 axis=1))])
        i = int(np.clip(np.searchsorted(arc, s), 1, self.points.shape[0] - 2))
        return self.points[i + 1] - self.points[i - 1]

    @property
    def fixture_positions(self) -> np.ndarray:
        """Fixture positions in [m], shape (F, 2)."""
        return np.array([f.position for f in self.fixtures]).reshape(-1, 2)

    def to_doc(self) -> schema.LayoutDoc:
        """The typed ``clipwright.layout/1`` document (series rounded to 1 nm)."""
        c = self.curvature
        return schema.LayoutDoc(
            shape=schema.ShapeDoc(points=[tuple(p) for p in self.points.round(9).tolist()],
                                  length=float(self.length)),
            params=schema.ParamsDoc(**self.params.to_dict()),
            curvature=schema.CurvatureDoc(
                arc_length=c.arc_length.round(9).tolist(), raw=c.raw.round(9).tolist(),
                smoothed=c.smoothed.round(9).tolist(), extrema=list(c.extrema)),
            fixtures=[f.to_doc() for f in self.fixtures],
            shape_cost=float(self.shape_cost),
            cost_history=list(self.cost_history),
            converged=bool(self.converged),
            max_span=float(self.max_span),
            warnings=list(self.warnings),
            timing=schema.TimingDoc(plan_s=float(self.plan_s)),
            end_holder=None if self.end_holder is None else self.end_holder.to_doc(),
            start_holder=None if self.start_holder is None else self.start_holder.to_doc(),
        )

    def to_dict(self) -> dict:
        """The ``clipwright.layout/1`` JSON document as Python values."""
        return msgspec.to_builtins(self.to_doc())

    def to_json(self) -> str:
        """Serialise to JSON text, checked against the schema (a NaN is refused, not nulled)."""
        data = msgspec.json.encode(self.to_doc())
        _decode(data, "layout")  # the document must load back: never write one that cannot
        return msgspec.json.format(data, indent=1).decode()

    def save(self, path: str | os.PathLike) -> Path:
        """Write the JSON atomically to ``path``."""
        return write_atomic(path, self.to_json())

    @classmethod
    def from_dict(cls, data: object) -> Layout:
        """Rebuild a layout from its JSON document; raises InputError naming the JSON path."""
        try:
            doc = msgspec.convert(data, schema.LayoutDoc)
        except msgspec.ValidationError as exc:
            raise _schema_error("layout", exc) from None
        return cls.from_doc(doc)

    @classmethod
    def from_doc(cls, doc: schema.LayoutDoc) -> Layout:
        """Rebuild a layout from its typed document, checking what types cannot say."""
        n = len(doc.shape.points)
        for name in ("arc_length", "raw", "smoothed"):
            if len(getattr(doc.curvature, name)) != n:
                raise InputError(
                    f"malformed layout document: {len(getattr(doc.curvature, name))} values, "
                    f"expected one per shape point ({n}) - at `$.curvature.{name}`")
        if n < 2:
            raise InputError(f"malformed layout document: {n} shape points, at least 2 are "
                             "needed - at `$.shape.points`")
        if any(i >= n for i in doc.curvature.extrema):
            raise InputError("malformed layout document: an extremum is not a sample index - "
                             "at `$.curvature.extrema`")
        try:
            params = PlanParams.from_dict(msgspec.to_builtins(doc.params))
            fixtures = tuple(_fixture(f, k) for k, f in enumerate(doc.fixtures))
            end_holder = None if doc.end_holder is None else _fixture(doc.end_holder, -1)
            start_holder = None if doc.start_holder is None else _fixture(doc.start_holder, -2)
        except ClipwrightError as exc:
            raise InputError(f"malformed layout document: {exc}") from None
        curv = doc.curvature
        return cls(
            points=np.array(doc.shape.points, dtype=float).reshape(-1, 2),
            length=doc.shape.length,
            params=params,
            curvature=CurvatureProfile(np.array(curv.arc_length), np.array(curv.raw),
                                       np.array(curv.smoothed), tuple(curv.extrema)),
            fixtures=fixtures,
            shape_cost=doc.shape_cost,
            converged=doc.converged,
            max_span=doc.max_span,
            warnings=tuple(doc.warnings),
            plan_s=doc.timing.plan_s,
            cost_history=tuple(doc.cost_history),
            end_holder=end_holder,
            start_holder=start_holder,
        )

    @classmethod
    def load(cls, path: str | os.PathLike) -> Layout:
        """Read a layout JSON file."""
        p = Path(path)
        try:
            data = p.read_bytes()
        except FileNotFoundError:
            raise InputError(f"{p}: no such layout file") from None
        except OSError as exc:
            raise InputError(f"{p}: cannot be read ({exc.strerror})") from None
        try:
            return cls.from_doc(_decode(data, str(p)))
        except InputError as exc:
            text = str(exc)
            raise InputError(text if text.startswith(f"{p}:") else f"{p}: {text}") from None


def _fixture(doc: schema.FixtureDoc, k: int) -> Fixture:
    """A fixture from its document (``k``: its index, -1 the end, -2 the start holder)."""
    if float(np.hypot(*doc.opening)) < 1e-9:
        where = {-1: "$.end_holder", -2: "$.start_holder"}.get(k, f"$.fixtures[{k}]")
        raise InputError(f"fixture {doc.id}: opening must be non-zero - at `{where}`")
    return Fixture(doc.id, np.array(doc.position), doc.arc_length, np.array(doc.opening),
                   doc.reason, doc.clip)


def _decode(data: bytes, where: str) -> schema.LayoutDoc:
    """The typed document of JSON bytes; InputError naming ``where`` and the JSON path."""
    try:
        return msgspec.json.decode(data, type=schema.LayoutDoc)
    except msgspec.ValidationError as exc:
        raise _schema_error(where, exc) from None
    except msgspec.DecodeError as exc:
        raise InputError(f"{where}: not valid JSON ({exc})") from None
    except RecursionError:
        raise InputError(f"{where}: JSON nested too deeply to be a layout") from None


def _schema_error(where: str, exc: msgspec.ValidationError) -> InputError:
    text = str(exc)
    if "`$.schema`" in text or "field `schema`" in text:
        return InputError(f"{where}: not a layout document: schema must be {SCHEMA!r} ({text})")
    return InputError(f"{where}: malformed layout document: {text}")
