"""The session document's typed schema: msgspec structs that check every field on load.

A session document is decoded in one pass into these structs: a value of the wrong type
(``"converged": "false"``, ``"step": "0.005"``, ``"passes": 3.0``), a point that is not an
``[x, y]`` pair, NaN or an out-of-range number, or a key the schema does not know is refused
with msgspec's message naming its JSON path (``... - at `$.params.step```). msgspec decodes
without recursing in Python and stops at the first value of the wrong type, so a document
nested 100k deep fails at once with a one-line error.

The layout and the planner parameters are the planner's own structs
(:mod:`core.planning.layout_schema`: the ranges of :data:`core.planning.params.BOUNDS`), and the
cable and clip structs are built from the simulator's dataclasses
(:class:`~core.sim.cable.CableParams`, :class:`~core.sim.clip.ClipParams`), so the schema
follows the core types field by field; cable and clip fields a document leaves out are
``UNSET`` and take the core defaults. Schema ``clipwright.session/1`` (the workbench's earlier
cable and clip keys) has its own struct; the two are told apart by the ``schema`` tag.
"""

from __future__ import annotations

import dataclasses
import typing
from typing import Annotated

import msgspec
from msgspec import UNSET, UnsetType

from core.planning.layout_schema import LayoutDoc, ParamsDoc, Points
from core.sim.cable import CableParams
from core.sim.clip import ClipParams

SCHEMA = "clipwright.session/2"
SCHEMA_V1 = "clipwright.session/1"


class Doc(msgspec.Struct, forbid_unknown_fields=True, frozen=True, kw_only=True):
    """Base of the document structs: unknown keys are refused, every field named."""


def optional_struct_of(cls: type, name: str) -> type[Doc]:
    """A struct with the fields and types of dataclass ``cls``, each optional (``UNSET``)."""
    hints = typing.get_type_hints(cls)
    fields = [
        (field.name, hints[field.name] | UnsetType, UNSET)
        for field in dataclasses.fields(cls)
        if field.init
    ]
    return msgspec.defstruct(name, fields, bases=(Doc,), module=__name__)


CableDoc = optional_struct_of(CableParams, "CableDoc")
ClipDoc = optional_struct_of(ClipParams, "ClipDoc")


def set_fields(doc: Doc) -> dict[str, object]:
    """The fields a document gave (not ``UNSET``), as constructor keyword arguments."""
    return {name: getattr(doc, name) for name in doc.__struct_fields__
            if getattr(doc, name) is not UNSET}


class ShapeDoc(Doc):
    """The desired shape's control points and where they came from."""

    points: Points
    source: Annotated[str, msgspec.Meta(max_length=1000)] = "drawn"


class SessionDocV2(Doc, tag_field="schema", tag=SCHEMA):
    """A ``clipwright.session/2`` document (see :class:`workbench.session_store.Session`)."""

    shape: ShapeDoc
    params: ParamsDoc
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
    params: ParamsDoc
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
