"""The typed form of a ``clipwright.layout/1`` document (msgspec structs), and its JSON Schema.

Loading decodes through these structs, so a wrong type, an extra dimension, a non-finite
number or an unknown key is refused with a message naming its JSON path (``$.fixtures[0]
.position``); :class:`core.planning.layout.Layout` then checks what types cannot say (equal
series lengths, parameters within :data:`core.planning.params.BOUNDS`). The field names are the
contract of README "Layout JSON". ``docs/schema/layout.schema.json`` is generated from them:
``python -m core.planning.layout_schema > docs/schema/layout.schema.json``.
"""

from __future__ import annotations

import json
import sys
from typing import Annotated, Literal

import msgspec

from core.planning.params import BOUNDS, MAX_SAMPLES

SCHEMA = "clipwright.layout/1"
REASONS: tuple[str, ...] = ("curvature", "shape_error", "sag")

#: A finite number (NaN and infinity are refused; JSON has neither).
Finite = Annotated[float, msgspec.Meta(ge=-1e300, le=1e300)]
#: A board coordinate in [m], within the planner's bounds.
Coordinate = Annotated[float, msgspec.Meta(ge=BOUNDS["coordinate"].lo, le=BOUNDS["coordinate"].hi)]
Point = tuple[Coordinate, Coordinate]
Points = Annotated[list[Point], msgspec.Meta(max_length=MAX_SAMPLES)]
Series = Annotated[list[Finite], msgspec.Meta(max_length=MAX_SAMPLES)]
NonNegative = Annotated[float, msgspec.Meta(ge=0.0, le=1e300)]


def _bounded(name: str, kind: type) -> object:
    bound = BOUNDS[name]
    return Annotated[kind, msgspec.Meta(ge=kind(bound.lo), le=kind(bound.hi))]


class Doc(msgspec.Struct, forbid_unknown_fields=True, frozen=True, kw_only=True):
    """Base of the layout structs: unknown keys are refused."""


class ParamsDoc(Doc):
    """The planner parameters (:class:`core.planning.params.PlanParams`).

    ``method`` defaults to ``greedy``, ``span_model`` to ``chord`` and the holder options and
    ``count_on_rod`` and ``count_search`` to false for documents written before they existed.
    """

    step: _bounded("step", float)  # type: ignore[valid-type]
    window: _bounded("window", int)  # type: ignore[valid-type]
    passes: _bounded("passes", int)  # type: ignore[valid-type]
    gripper: _bounded("gripper", float)  # type: ignore[valid-type]
    sag_limit: _bounded("sag_limit", float)  # type: ignore[valid-type]
    linear_density: _bounded("linear_density", float)  # type: ignore[valid-type]
    bending_stiffness: _bounded("bending_stiffness", float)  # type: ignore[valid-type]
    cost_threshold: _bounded("cost_threshold", float)  # type: ignore[valid-type]
    sag_table: Annotated[list[tuple[Finite, Finite]], msgspec.Meta(max_length=1000)] | None = None
    scale: _bounded("scale", float) = 0.001  # type: ignore[valid-type]
    method: Literal["optimal", "greedy"] = "greedy"
    span_model: Literal["chord", "beam", "beam_held"] = "chord"
    end_holder: bool = False
    start_on_rod: bool = False
    count_on_rod: bool = False
    count_search: bool = False


class FixtureDoc(Doc, omit_defaults=True):
    """One fixture; ``clip`` is the clip part number chosen from a catalogue (omitted if none)."""

    id: str
    position: Point
    arc_length: NonNegative
    opening: tuple[Finite, Finite]
    reason: Literal["curvature", "shape_error", "sag"]
    clip: str | None = None


class ShapeDoc(Doc):
    """The resampled desired shape, in [m]."""

    points: Points
    length: NonNegative


class CurvatureDoc(Doc):
    """Signed radius of curvature along the shape, raw and smoothed, in [m]."""

    arc_length: Series
    raw: Series
    smoothed: Series
    extrema: Annotated[list[Annotated[int, msgspec.Meta(ge=0)]],
                       msgspec.Meta(max_length=MAX_SAMPLES)] = []


class TimingDoc(Doc):
    """How long planning took, in [s]."""

    plan_s: NonNegative = 0.0


class LayoutDoc(Doc, tag_field="schema", tag=SCHEMA, kw_only=True):
    """A ``clipwright.layout/1`` document.

    ``end_holder`` and ``start_holder`` are the assistive holders the planner placed (null when
    it was not asked to, as in documents written before they existed).
    """

    shape: ShapeDoc
    params: ParamsDoc
    curvature: CurvatureDoc
    fixtures: Annotated[list[FixtureDoc], msgspec.Meta(max_length=MAX_SAMPLES)]
    shape_cost: NonNegative
    cost_history: Annotated[list[NonNegative], msgspec.Meta(max_length=MAX_SAMPLES)] = []
    converged: bool
    max_span: NonNegative
    warnings: Annotated[list[str], msgspec.Meta(max_length=10_000)] = []
    timing: TimingDoc = TimingDoc()
    end_holder: FixtureDoc | None = None
    start_holder: FixtureDoc | None = None


def json_schema() -> dict:
    """The JSON Schema of a layout document, generated from the structs."""
    return msgspec.json.schema(LayoutDoc)


def json_schema_text() -> str:
    """The schema as the text committed in ``docs/schema/layout.schema.json``."""
    return json.dumps(json_schema(), indent=1, sort_keys=True) + "\n"


if __name__ == "__main__":
    sys.stdout.write(json_schema_text())
