"""What an export reads: a layout document or a saved workbench session, type-checked.

``clipwright export`` takes either a ``clipwright.layout/1`` document or a saved
``clipwright.session/2`` (or ``/1``) document that holds one. Both are decoded through msgspec
structs first, so a value of the wrong type is refused with one line that names the field
(``$.fixtures[2].position[0]``); the layout is then rebuilt by
:meth:`core.planning.layout.Layout.from_dict`.

The cable is the session's; a bare layout gets the simulator's default cable with the
planner's density and stiffness (the cable it was planned for).
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import msgspec

from core.errors import InputError
from core.planning.layout import SCHEMA as LAYOUT_SCHEMA
from core.planning.layout import Layout
from core.sim.cable import CableParams
from core.sim.clip import ClipParams

SESSION_SCHEMAS: tuple[str, ...] = ("clipwright.session/2", "clipwright.session/1")


class _Shape(msgspec.Struct, frozen=True):
    points: list[tuple[float, float]]
    length: float


class _Fixture(msgspec.Struct, frozen=True):
    id: str
    position: tuple[float, float]
    arc_length: float
    opening: tuple[float, float]
    reason: Literal["curvature", "shape_error", "sag"]
    clip: str | None = None


class _Curvature(msgspec.Struct, frozen=True):
    arc_length: list[float]
    raw: list[float]
    smoothed: list[float]
    extrema: list[int] = []


class _Layout(msgspec.Struct, frozen=True):
    schema: str
    shape: _Shape
    params: dict[str, Any]
    curvature: _Curvature
    fixtures: list[_Fixture]
    shape_cost: float
    converged: bool
    max_span: float
    warnings: list[str] = []
    cost_history: list[float] = []


class _SessionShape(msgspec.Struct, frozen=True):
    source: str = "drawn"


class _Session(msgspec.Struct, frozen=True):
    schema: str
    layout: _Layout | None = None
    cable: dict[str, Any] = {}
    clip: dict[str, Any] = {}
    shape: _SessionShape = _SessionShape()


@dataclass(frozen=True)
class ExportSource:
    """A layout to export and what the drawing says about where it came from.

    Attributes:
        layout: The planned layout.
        cable: The cable to be routed (its diameter and cut length go on the drawing).
        name: The session's or file's name, for the title block.
        clip_parts: The clip part recorded for each fixture, by fixture id (None: not recorded).
        session_clip: The session's clip, if the document is a session that names one.
    """

    layout: Layout
    cable: CableParams
    name: str
    clip_parts: dict[str, str | None]
    session_clip: ClipParams | None = None


def read_export_source(path: str | os.PathLike) -> ExportSource:
    """Read a layout or session document; errors are one line naming the file and field."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{p}: no such layout or session file") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot be read ({exc.strerror})") from None
    try:
        schema = msgspec.json.decode(data, type=dict[str, Any]).get("schema")
        if schema in SESSION_SCHEMAS:
            return _from_session(msgspec.json.decode(data, type=_Session), p)
        if schema != LAYOUT_SCHEMA:
            raise InputError(f"{p}: `$.schema` must be {LAYOUT_SCHEMA!r} or a session schema "
                             f"{SESSION_SCHEMAS}, got {schema!r}")
        doc = msgspec.json.decode(data, type=_Layout)
    except msgspec.DecodeError as exc:
        raise InputError(f"{p}: {exc}") from None
    layout = _layout(doc, data, p, "$")
    cable = _planned_cable(CableParams(), layout)
    return ExportSource(layout, cable, p.stem, {f.id: f.clip for f in doc.fixtures})


def _from_session(doc: _Session, p: Path) -> ExportSource:
    if doc.layout is None:
        raise InputError(f"{p}: `$.layout` is null: the session has no planned layout to export")
    raw = msgspec.json.decode(p.read_bytes(), type=dict[str, Any])["layout"]
    layout = _layout(doc.layout, msgspec.json.encode(raw), p, "$.layout")
    if doc.schema == SESSION_SCHEMAS[0] and doc.cable:
        cable = _convert(doc.cable, CableParams, p, "$.cable")
    else:  # /1 kept only the radius of today's cable fields
        radius = doc.cable.get("radius", CableParams().radius_m)
        cable = _planned_cable(_convert({"radius_m": radius}, CableParams, p, "$.cable"), layout)
    clip = None
    if doc.schema == SESSION_SCHEMAS[0] and doc.clip:
        clip = _convert(doc.clip, ClipParams, p, "$.clip")
    return ExportSource(layout, cable, p.stem,
                        {f.id: f.clip for f in doc.layout.fixtures}, clip)


def _layout(doc: _Layout, data: bytes, p: Path, where: str) -> Layout:
    if doc.schema != LAYOUT_SCHEMA:
        raise InputError(f"{p}: `{where}.schema` must be {LAYOUT_SCHEMA!r}, got {doc.schema!r}")
    raw = msgspec.json.decode(data, type=dict[str, Any])
    try:
        return Layout.from_dict(raw)
    except InputError as exc:
        raise InputError(f"{p}: `{where}`: {exc}") from None


def _convert(values: dict[str, Any], kind: type, p: Path, where: str):
    names = {f.name for f in dataclasses.fields(kind)}
    unknown = sorted(set(values) - names)
    if unknown:
        raise InputError(f"{p}: `{where}` has unknown fields {unknown}; valid: {sorted(names)}")
    try:
        return msgspec.convert(values, kind)
    except msgspec.ValidationError as exc:
        shown = str(exc).replace("`$", f"`{where}")
        raise InputError(f"{p}: {shown}") from None


def _planned_cable(cable: CableParams, layout: Layout) -> CableParams:
    """``cable`` with the planner's linear density and bending stiffness (one material)."""
    params = layout.params
    return cable.replace(linear_density_kg_m=params.linear_density,
                         young_Pa=params.bending_stiffness / cable.second_moment_m4)


def source_from_layout(layout: Layout, name: str, cable: CableParams | None = None,
                       clip: ClipParams | None = None) -> ExportSource:
    """The export of a layout in memory (the workbench's), with its session's cable and clip.

    Without ``cable``, the simulator's default cable with the planner's density and stiffness.
    """
    cable = cable if cable is not None else _planned_cable(CableParams(), layout)
    parts = {f.id: getattr(f, "clip", None) for f in layout.fixtures}
    return ExportSource(layout, cable, name, parts, clip)
