"""The session document's typed schema: msgspec structs that check every field on load.

A session document is decoded in one pass into these structs: a value of the wrong type
(``"converged": "false"``, ``"step": "0.005"``, ``"passes": 3.0``), a point that is not an
``[x, y]`` pair, NaN or an out-of-range number, or a key the schema does not know is refused
with msgspec's message naming its JSON path (``... - at `$.params.step```). msgspec decodes
without recursing in Python and stops at the first value of the wrong type, so a document
nested 100k deep fails at once with a one-line error.

The planner parameters carry the planner's own ranges (:data:`core.planning.params.BOUNDS`),
and the cable and clip structs are built from the simulator's dataclasses
(:class:`~core.sim.cable.CableParams`, :class:`~core.sim.clip.ClipParams`), so the schema
follows the core types field by field. Fields a document leaves out are ``UNSET`` and take the
core defaults. Schema ``clipwright.session/1`` (the workbench's earlier cable and clip keys)
has its own struct; the two are told apart by the ``schema`` tag.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from typing import Annotated, Literal

import msgspec
from msgspec import UNSET, UnsetType

from core.planning.layout import REASONS
from core.planning.layout import SCHEMA as LAYOUT_SCHEMA
from core.planning.params import BOUNDS, MAX_SAMPLES, PlanParams
from core.sim.cable import CableParams
from core.sim.clip import ClipParams

SCHEMA = "clipwright.session/2"
SCHEMA_V1 = "clipwright.session/1"

_COORD = BOUNDS["coordinate"]
#: A board coordinate in [m], within the planner's range.
Coordinate = Annotated[float, msgspec.Meta(ge=_COORD.lo, le=_COORD.hi)]
#: A point on the board plane, [x, y] in [m].
Point = tuple[Coordinate, Coordinate]
#: A polyline of at most the planner's sample count.
Points = Annotated[list[Point], msgspec.Meta(max_length=MAX_SAMPLES)]
#: A per-sample series of a layout (arc length, radius of curvature).
Series = Annotated[list[float], msgspec.Meta(max_length=MAX_SAMPLES)]


class Doc(msgspec.Struct, forbid_unknown_fields=True, frozen=True, kw_only=True):
    """Base of the document structs: unknown keys are refused, every field named."""


def _bounded(name: str, kind: object) -> object:
    """``kind`` constrained to the planner's range for ``name``, when it has one."""
    bound = BOUNDS.get(name)
    if bound is None or kind not in (int, float):
        return kind
    return Annotated[kind, msgspec.Meta(ge=kind(bound.lo), le=kind(bound.hi))]


def optional_struct_of(cls: type, name: str, bounded: bool = False) -> type[Doc]:
    """A struct with the fields and types of dataclass ``cls``, each optional (``UNSET``).

    Args:
        cls: The core dataclass whose constructor takes the fields.
        name: The struct's name (shown in nothing but reprs).
        bounded: Constrain fields named in the planner's BOUNDS to their range.
    """
    hints = typing.get_type_hints(cls)
    fields = []
    for field in dataclasses.fields(cls):
        if field.init:
            kind = _bounded(field.name, hints[field.name]) if bounded else hints[field.name]
            fields.append((field.name, kind | UnsetType, UNSET))
    return msgspec.defstruct(name, fields, bases=(Doc,), module=__name__)


ParamsDoc = optional_struct_of(PlanParams, "ParamsDoc", bounded=True)
CableDoc = optional_struct_of(CableParams, "CableDoc")
ClipDoc = optional_struct_of(ClipParams, "ClipDoc")


def set_fields(doc: Doc) -> dict[str, object]:
    """The fields a document gave (not ``UNSET``), as constructor keyword arguments."""
    out = {}
    for name in doc.__struct_fields__:
        value = getattr(doc, name)
        if value is not UNSET:
            out[name] = tuple(tuple(r) for r in value) if name == "sag_table" and value else value
    return out


class FixtureDoc(Doc):
    """One fixture of a layout (see :class:`core.planning.layout.Fixture`)."""

    id: str
    position: Point
    arc_length: float
    opening: tuple[float, float]
    reason: Literal[REASONS]  # type: ignore[valid-type]


class LayoutShapeDoc(Doc):
    """A layout's resampled shape and its length in [m]."""

    points: Points
    length: float


class CurvatureDoc(Doc):
    """A layout's radius-of-curvature profile."""

    arc_length: Series
    raw: Series
    smoothed: Series
    extrema: list[int] = []


class TimingDoc(Doc):
    """How long planning took, in [s]."""

    plan_s: float = math.nan


class LayoutDoc(Doc, tag_field="schema", tag=LAYOUT_SCHEMA):
    """A ``clipwright.layout/1`` document inside a session."""

    shape: LayoutShapeDoc
    params: ParamsDoc  # type: ignore[valid-type]
    curvature: CurvatureDoc
    fixtures: list[FixtureDoc]
    shape_cost: float
    converged: bool
    max_span: float
    cost_history: list[float] = []
    warnings: list[str] = []
    timing: TimingDoc = TimingDoc()


class ShapeDoc(Doc):
    """The desired shape's control points and where they came from."""

    points: Points
    source: str = "drawn"


class SessionDocV2(Doc, tag_field="schema", tag=SCHEMA):
    """A ``clipwright.session/2`` document (see :class:`workbench.session_store.Session`)."""

    shape: ShapeDoc
    params: ParamsDoc  # type: ignore[valid-type]
    half_gripper: bool = False
    layout: LayoutDoc | None = None
    cable: CableDoc | UnsetType = UNSET  # type: ignore[valid-type]
    clip: ClipDoc | UnsetType = UNSET  # type: ignore[valid-type]
    recording: str | None = None
    run_layout: LayoutDoc | None = None
    partial_run: bool = False


class CableDocV1(Doc):
    """The cable keys of ``clipwright.session/1``."""

    length: float | UnsetType = UNSET
    radius: float | UnsetType = UNSET
    friction: float | UnsetType = UNSET


class ClipDocV1(Doc):
    """The clip keys of ``clipwright.session/1``."""

    depth: float | UnsetType = UNSET
    entry_gap: float | UnsetType = UNSET
    jaw_stiffness: float | UnsetType = UNSET
    platform_height: float | UnsetType = UNSET


class SessionDocV1(Doc, tag_field="schema", tag=SCHEMA_V1):
    """A ``clipwright.session/1`` document (still loaded)."""

    shape: ShapeDoc
    params: ParamsDoc  # type: ignore[valid-type]
    half_gripper: bool = False
    layout: LayoutDoc | None = None
    cable: CableDocV1 = CableDocV1()
    clip: ClipDocV1 = ClipDocV1()
    recording: str | None = None


SessionDoc = SessionDocV2 | SessionDocV1
_DECODER = msgspec.json.Decoder(SessionDoc)


def decode_session(data: bytes) -> SessionDocV2 | SessionDocV1:
    """Decode a session document's bytes into its struct.

    Raises:
        msgspec.DecodeError: Not JSON (``msgspec.ValidationError``, its subclass: a value of
            the wrong type or range, an unknown key, a missing field; the message names the
            JSON path).
    """
    return _DECODER.decode(data)
