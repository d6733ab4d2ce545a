"""What an export reads: a layout document or a saved workbench session, type-checked.

``clipwright export`` takes either a ``clipwright.layout/1`` document or a saved
``clipwright.session/2`` (or ``/1``) document that holds one. The layout is decoded by
:meth:`core.planning.layout.Layout.load` / ``from_dict`` (strict msgspec structs) and the
session's cable and clip through msgspec, so a value of the wrong type is refused with one line
that names the file and the field (``$.fixtures[2].position[0]``, ``$.layout.shape_cost``).

The cable is the session's; a bare layout gets the simulator's default cable with the
planner's density and stiffness (the cable it was planned for).
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import msgspec

from core.errors import InputError
from core.planning.layout import SCHEMA as LAYOUT_SCHEMA
from core.planning.layout import Layout
from core.sim.cable import CableParams
from core.sim.clip import ClipParams

SESSION_SCHEMAS: tuple[str, ...] = ("clipwright.session/2", "clipwright.session/1")


class _Session(msgspec.Struct, frozen=True):
    schema: str
    layout: dict[str, Any] | None = None
    cable: dict[str, Any] = {}
    clip: dict[str, Any] = {}


@dataclass(frozen=True)
class ExportSource:
    """A layout to export and what the drawing says about where it came from.

    Attributes:
        layout: The planned layout.
        cable: The cable to be routed (its diameter and cut length go on the drawing).
        name: The session's or file's name, for the title block.
        session_clip: The session's clip, if the document is a session that names one.
    """

    layout: Layout
    cable: CableParams
    name: str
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
        head = msgspec.json.decode(data, type=dict[str, Any])
        if head.get("schema") in SESSION_SCHEMAS:
            return _from_session(msgspec.json.decode(data, type=_Session), p)
    except msgspec.DecodeError as exc:
        raise InputError(f"{p}: {exc}") from None
    except RecursionError:
        raise InputError(f"{p}: JSON nested too deeply to be a layout or session") from None
    if head.get("schema") != LAYOUT_SCHEMA:
        raise InputError(f"{p}: `$.schema` must be {LAYOUT_SCHEMA!r} or a session schema "
                         f"{SESSION_SCHEMAS}, got {head.get('schema')!r}")
    layout = Layout.load(p)  # strict: wrong types are refused naming the JSON path
    return ExportSource(layout, _planned_cable(CableParams(), layout), p.stem)


def _from_session(doc: _Session, p: Path) -> ExportSource:
    if doc.layout is None:
        raise InputError(f"{p}: `$.layout` is null: the session has no planned layout to export")
    try:
        layout = Layout.from_dict(doc.layout)
    except InputError as exc:
        text = str(exc).removeprefix("layout: ").replace("`$", "`$.layout")
        raise InputError(f"{p}: {text}") from None
    if doc.schema == SESSION_SCHEMAS[0] and doc.cable:
        cable = _convert(doc.cable, CableParams, p, "$.cable")
    else:  # /1 kept only the radius of today's cable fields
        radius = doc.cable.get("radius", CableParams().radius_m)
        cable = _planned_cable(_convert({"radius_m": radius}, CableParams, p, "$.cable"), layout)
    clip = None
    if doc.schema == SESSION_SCHEMAS[0] and doc.clip:
        clip = _convert(doc.clip, ClipParams, p, "$.clip")
    return ExportSource(layout, cable, p.stem, clip)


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
    return ExportSource(layout, cable, name, clip)
