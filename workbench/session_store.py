"""Workbench sessions as data: schema ``clipwright.session/2`` JSON plus an optional npz recording.

The cable and clip settings are the simulator's own :class:`~core.sim.cable.CableParams` and
:class:`~core.sim.clip.ClipParams`, stored field by field (SI units, as named). Documents of
schema ``clipwright.session/1`` (the workbench's earlier, smaller cable and clip settings) still
load: their values are mapped onto the core parameters, the rest take the core defaults. Every
document is checked against the typed schema of :mod:`workbench.session_schema` first.

A session named ``NAME`` lives in a sessions folder as ``NAME.json`` and, when it carries a
recorded run, a recording beside it that the document names (``NAME.<random>.npz``). A save
never loses data: everything is encoded and checked first, then the new recording is written
under a new name, then the document naming it (each fsynced and renamed, the folder fsynced),
and only then are the session's older recordings removed. A crash at any point leaves the old
session or the new one, complete. Files are read only through :mod:`workbench.session_file`.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import threading
from dataclasses import asdict, dataclass, field
from pathlib import Path

import msgspec
import numpy as np

from core.atomic import TEMP_MARK, write_atomic
from core.errors import ClipwrightError, SessionError
from core.planning.layout import Layout
from core.planning.layout_schema import LayoutDoc
from core.planning.params import PlanParams
from core.sim.cable import CableParams
from core.sim.clip import ClipParams
from workbench import session_schema as schema
from workbench.recording import Recording
from workbench.session_file import checked_path, read_regular_file

SCHEMA = schema.SCHEMA
SCHEMA_V1 = schema.SCHEMA_V1
#: clipwright.session/1 cable and clip keys, and the core parameter each one became.
V1_CABLE_KEYS = {"length": "length_m", "radius": "radius_m", "friction": "friction"}
V1_CLIP_KEYS = {
    "depth": "depth_m",
    "entry_gap": "entry_gap_m",
    "jaw_stiffness": "jaw_stiffness_N_m",
    "platform_height": "platform_height_m",
}
NAME_PATTERN = re.compile(r"^[A-Za-z0-9_-]{1,64}$")
#: A recording a document may name: its session's name, a random part, ``.npz``; no path.
RECORDING_PATTERN = re.compile(r"^[A-Za-z0-9_-]{1,64}(\.[0-9a-f]{8,64})?\.npz$")


def routing_clip() -> ClipParams:
    """The routing clip, a new session's clip (imported late: the routing package is heavy)."""
    from core.tasks.route_params import routing_clip as clip  # noqa: PLC0415

    return clip()


def validate_name(name: str) -> str:
    """Return ``name`` if it is a valid session name, else raise SessionError."""
    if not isinstance(name, str) or NAME_PATTERN.fullmatch(name) is None:
        raise SessionError(f"invalid session name {name!r}: use 1-64 letters, digits, '_' or '-'")
    return name


def cable_for_plan(cable: CableParams, params: PlanParams) -> CableParams:
    """``cable`` with the planner's linear density and bending stiffness EI (one material).

    The Fixtures panel's density and stiffness sliders set the planner's values; the simulated
    cable must be the cable that was planned for.
    """
    return cable.replace(
        linear_density_kg_m=params.linear_density,
        young_Pa=params.bending_stiffness / cable.second_moment_m4,
    )


@dataclass(frozen=True)
class Session:
    """Everything the workbench needs to restore a piece of work.

    Attributes:
        shape: The desired shape's control points, board frame, in [m].  # (K, 2)
        shape_source: Where the shape came from (``drawn``, ``example:<name>``, ``upload:<file>``).
        params: Planner parameters as the planner received them.
        half_gripper: Whether the paper's 0.5 l_g option was on (params.gripper already halved).
        layout: The planned layout, if any.
        cable: The simulated cable (its density and EI follow ``params``, see
            :func:`cable_for_plan`).
        clip: The clips placed at the fixtures; by default the routing clip
            (:func:`core.tasks.route_params.routing_clip`), as the workbench's own state.
        recording: A recorded run, if any.
        run_layout: The layout the recorded run's cell was built from when it is not
            ``layout`` (the clip-fixing run's one-clip cell), else None.
        partial_run: The recording is the part of a run still going when it was saved.
    """

    shape: np.ndarray
    shape_source: str = "drawn"
    params: PlanParams = field(default_factory=PlanParams)
    half_gripper: bool = False
    layout: Layout | None = None
    cable: CableParams = field(default_factory=CableParams)
    clip: ClipParams = field(default_factory=routing_clip)
    recording: Recording | None = None
    run_layout: Layout | None = None
    partial_run: bool = False

    def __post_init__(self) -> None:
        shape = np.array(self.shape, dtype=float)
        if shape.size == 0:
            shape = shape.reshape(0, 2)
        if shape.ndim != 2 or shape.shape[1] != 2:
            raise SessionError(f"session shape must be (K, 2) points, got shape {shape.shape}")
        if not np.all(np.isfinite(shape)):
            raise SessionError("session shape holds NaN or infinite values")
        shape.setflags(write=False)
        object.__setattr__(self, "shape", shape)

    def to_dict(self, recording_file: str | None = None) -> dict:
        """The JSON document; ``recording_file`` names the npz stored beside it."""
        return {
            "schema": SCHEMA,
            "shape": {"points": self.shape.round(9).tolist(), "source": self.shape_source},
            "params": self.params.to_dict(),
            "half_gripper": bool(self.half_gripper),
            "layout": None if self.layout is None else self.layout.to_dict(),
            "cable": asdict(self.cable),
            "clip": asdict(self.clip),
            "recording": recording_file,
            "run_layout": None if self.run_layout is None else self.run_layout.to_dict(),
            "partial_run": bool(self.partial_run and self.recording is not None),
        }

    def to_json(self, recording_file: str | None = None) -> bytes:
        """The document as UTF-8 JSON, checked to load back; raises SessionError if it cannot."""
        try:
            text = json.dumps(self.to_dict(recording_file), indent=1, allow_nan=False)
        except ValueError as exc:
            raise SessionError(f"session cannot be saved: {exc} (NaN or infinity)") from None
        data = text.encode("utf-8")
        Session.from_json(data, "the document to save")
        return data

    @classmethod
    def from_dict(cls, data: object, recording: Recording | None = None) -> Session:
        """Rebuild a session from its JSON document (/2 or /1); raises SessionError if invalid."""
        try:
            encoded = msgspec.json.encode(data)
        except (TypeError, ValueError, OverflowError) as exc:
            raise SessionError(f"invalid session document: {exc}") from None
        return cls.from_json(encoded, "session document", recording)

    @classmethod
    def from_json(
        cls, data: bytes, where: str = "session document", recording: Recording | None = None
    ) -> Session:
        """Decode and check a session document's bytes; raises SessionError naming the path."""
        return cls.from_doc(decode_document(data, where), where, recording)

    @classmethod
    def from_doc(
        cls,
        doc: schema.SessionDocV2 | schema.SessionDocV1,
        where: str = "session document",
        recording: Recording | None = None,
    ) -> Session:
        """The session of a decoded document; the core types' own checks raise SessionError."""
        try:
            return cls._from_doc(doc, recording)
        except ClipwrightError as exc:
            raise SessionError(f"{where}: invalid session document: {exc}") from None

    @classmethod
    def _from_doc(
        cls, doc: schema.SessionDocV2 | schema.SessionDocV1, recording: Recording | None
    ) -> Session:
        params = PlanParams.from_dict(msgspec.to_builtins(doc.params))
        if isinstance(doc, schema.SessionDocV1):
            cable = cable_for_plan(CableParams(**_renamed(doc.cable, V1_CABLE_KEYS)), params)
            clip = ClipParams(**_renamed(doc.clip, V1_CLIP_KEYS))
            run_layout, partial = None, False
        else:
            cable = CableParams(**_given(doc.cable))
            # A document without clip settings gets a new session's clip.
            clip = routing_clip() if not _given(doc.clip) else ClipParams(**_given(doc.clip))
            run_layout, partial = _layout(doc.run_layout, "run_layout"), doc.partial_run
            if partial and doc.recording is None:
                raise SessionError("a partial run needs its recording - at `$.partial_run`")
        return cls(
            shape=np.array(doc.shape.points, dtype=float).reshape(-1, 2),
            shape_source=doc.shape.source,
            params=params,
            half_gripper=doc.half_gripper,
            layout=_layout(doc.layout, "layout"),
            cable=cable,
            clip=clip,
            recording=recording,
            run_layout=run_layout,
            partial_run=partial,
        )


def decode_document(data: bytes, where: str) -> schema.SessionDocV2 | schema.SessionDocV1:
    """The typed struct of a session document's bytes; raises SessionError naming the path."""
    try:
        return schema.decode_session(data)
    except msgspec.ValidationError as exc:
        text = str(exc)
        if text.endswith("at `$.schema`") or text.endswith("field `schema`"):
            raise SessionError(
                f"{where}: not a session document: schema must be {SCHEMA!r} (or "
                f"{SCHEMA_V1!r}); {text}"
            ) from None
        raise SessionError(f"{where}: invalid session document: {text}") from None
    except msgspec.DecodeError as exc:
        raise SessionError(f"{where}: not valid JSON ({exc})") from None
    except RecursionError:
        raise SessionError(f"{where}: invalid session document: nested too deeply") from None


def _given(doc: schema.Doc | msgspec.UnsetType) -> dict[str, object]:
    """The fields a settings object gave; none when the object is absent."""
    return {} if doc is msgspec.UNSET else schema.set_fields(doc)


def _renamed(doc: schema.Doc, keys: dict[str, str]) -> dict[str, object]:
    """A /1 settings object's given fields, renamed to the core parameters' names."""
    return {keys[name]: value for name, value in schema.set_fields(doc).items()}


def _layout(doc: LayoutDoc | None, where: str) -> Layout | None:
    """The layout of a typed layout struct (the planner's own checks of what types cannot say)."""
    if doc is None:
        return None
    try:
        return Layout.from_doc(doc)
    except ClipwrightError as exc:
        text = str(exc).replace("at `$.", f"at `$.{where}.")
        raise SessionError(text if f"`$.{where}" in text else f"{text} - at `$.{where}`") from None


class SessionStore:
    """Named sessions in one folder (``sessions/`` by default)."""

    def __init__(self, root: str | os.PathLike = "sessions") -> None:
        self.root = Path(root)
        self._lock = threading.Lock()

    def json_path(self, name: str) -> Path:
        """Where session ``name``'s document lives."""
        return self.root / f"{validate_name(name)}.json"

    def recordings_of(self, name: str) -> list[Path]:
        """Every recording file of session ``name`` in the folder (current, old, orphaned)."""
        validate_name(name)
        if not self.root.is_dir():
            return []
        found = [*self.root.glob(f"{name}.npz"), *self.root.glob(f"{name}.*.npz")]
        return sorted(p for p in found if RECORDING_PATTERN.fullmatch(p.name))

    def names(self) -> list[str]:
        """Saved session names, sorted; files that are not safe to read are left out."""
        if not self.root.is_dir():
            return []
        out = []
        for path in self.root.glob("*.json"):
            if NAME_PATTERN.fullmatch(path.stem) is None:
                continue
            try:
                checked_path(path, self.root)
            except SessionError:
                continue
            out.append(path.stem)
        return sorted(out)

    def save(self, name: str, session: Session) -> Path:
        """Write session ``name`` without ever losing the previous one; returns the JSON path.

        Order: encode and check the document; remove what an earlier, killed save of ``name``
        left; write the recording under a new name; write the document that names it; remove
        the session's other recordings.
        """
        target = self.json_path(name)
        recording_file = None
        if session.recording is not None:
            recording_file = f"{name}.{secrets.token_hex(8)}.npz"
        document = session.to_json(recording_file)
        with self._lock:
            self._remove_leftovers(name)
            if recording_file is not None:
                session.recording.save(self.root / recording_file)
            try:
                write_atomic(target, document)
            except BaseException:
                if recording_file is not None:
                    (self.root / recording_file).unlink(missing_ok=True)
                raise
            for old in self.recordings_of(name):
                if old.name != recording_file:
                    old.unlink(missing_ok=True)
        return target

    def _remove_leftovers(self, name: str) -> None:
        """Remove temporary files of ``name`` that a killed save left (never listed or read)."""
        if self.root.is_dir():
            for leftover in self.root.glob(f".{name}.*{TEMP_MARK}.*"):
                leftover.unlink(missing_ok=True)

    def load(self, name: str) -> Session:
        """Read session ``name`` from this store."""
        return load_session_file(self.json_path(name), self.root)


def load_session_file(
    path: str | os.PathLike, folder: str | os.PathLike | None = None
) -> Session:
    """Read a session document and its recording, both only from ``folder``.

    Args:
        path: The document.
        folder: The sessions folder (default: the document's own folder). Neither the document
            nor its recording is read through a link out of it, or unless a regular file.

    Raises:
        SessionError: Anything wrong with either file, in one line naming it.
    """
    p = Path(path)
    root = Path(folder) if folder is not None else p.parent
    doc = decode_document(read_regular_file(p, root, "session file"), str(p))
    recording = None
    if doc.recording is not None:
        if RECORDING_PATTERN.fullmatch(doc.recording) is None:
            raise SessionError(
                f"{p}: recording {doc.recording!r} is not a recording file name "
                "(NAME[.hex].npz in the same folder)"
            )
        recording = Recording.load(checked_path(root / doc.recording, root, "recording"))
    return Session.from_doc(doc, str(p), recording)
