"""Workbench sessions as data: schema ``clipwright.session/1`` JSON plus an optional npz recording.

A session named ``NAME`` lives in a sessions folder as ``NAME.json`` and, when it carries a
recorded run, ``NAME.npz`` beside it. Both are written atomically, the recording first, so a
reader never sees a session document pointing to a missing or half-written recording.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core import validate
from core.atomic import write_atomic
from core.errors import ClipwrightError, SessionError
from core.planning.layout import Layout
from core.planning.params import PlanParams
from workbench.recording import Recording

SCHEMA = "clipwright.session/1"
NAME_PATTERN = re.compile(r"^[A-Za-z0-9_-]{1,64}$")


def validate_name(name: str) -> str:
    """Return ``name`` if it is a valid session name, else raise SessionError."""
    if not isinstance(name, str) or NAME_PATTERN.fullmatch(name) is None:
        raise SessionError(f"invalid session name {name!r}: use 1-64 letters, digits, '_' or '-'")
    return name


@dataclass(frozen=True)
class CableSettings:
    """The cable the cell is built with (density and EI are the planner's, in PlanParams).

    Attributes:
        length: Cable length, in [m].
        radius: Cable radius, in [m].
        friction: Sliding friction coefficient against clips and fingers.
    """

    length: float = 1.0
    radius: float = 0.002
    friction: float = 0.3

    def __post_init__(self) -> None:
        validate.positive("cable length", self.length)
        validate.positive("cable radius", self.radius)
        validate.non_negative("cable friction", self.friction)


@dataclass(frozen=True)
class ClipSettings:
    """The snap-fit clips placed at the fixtures.

    Attributes:
        depth: Distance from the entry to the back wall along -u, in [m].
        entry_gap: Rest gap between the jaws, in [m].
        jaw_stiffness: Stiffness of each spring-loaded jaw, in [N/m].
        platform_height: Height z_f of the clip's platform above plane M, in [m].
    """

    depth: float = 0.02
    entry_gap: float = 0.003
    jaw_stiffness: float = 25e3
    platform_height: float = 0.01

    def __post_init__(self) -> None:
        validate.positive("clip depth", self.depth)
        validate.positive("clip entry_gap", self.entry_gap)
        validate.positive("clip jaw_stiffness", self.jaw_stiffness)
        validate.non_negative("clip platform_height", self.platform_height)


@dataclass(frozen=True)
class Session:
    """Everything the workbench needs to restore a piece of work.

    Attributes:
        shape: The desired shape's control points, board frame, in [m].  # (K, 2)
        shape_source: Where the shape came from (``drawn``, ``example:<name>``, ``upload:<file>``).
        params: Planner parameters as the planner received them.
        half_gripper: Whether the paper's 0.5 l_g option was on (params.gripper already halved).
        layout: The planned layout, if any.
        cable: Cable settings.
        clip: Clip settings.
        recording: A recorded run, if any.
    """

    shape: np.ndarray
    shape_source: str = "drawn"
    params: PlanParams = field(default_factory=PlanParams)
    half_gripper: bool = False
    layout: Layout | None = None
    cable: CableSettings = field(default_factory=CableSettings)
    clip: ClipSettings = field(default_factory=ClipSettings)
    recording: Recording | None = None

    def __post_init__(self) -> None:
        shape = np.array(self.shape, dtype=float).reshape(-1, 2)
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
            "cable": _settings_dict(self.cable),
            "clip": _settings_dict(self.clip),
            "recording": recording_file,
        }

    @classmethod
    def from_dict(cls, data: dict, recording: Recording | None = None) -> Session:
        """Rebuild a session from its JSON document; raises SessionError when malformed."""
        if not isinstance(data, dict) or data.get("schema") != SCHEMA:
            got = data.get("schema") if isinstance(data, dict) else type(data).__name__
            raise SessionError(f"not a session document: schema must be {SCHEMA!r}, got {got!r}")
        try:
            layout = data.get("layout")
            return cls(
                shape=np.asarray(data["shape"]["points"], dtype=float),
                shape_source=str(data["shape"].get("source", "drawn")),
                params=PlanParams.from_dict(data["params"]),
                half_gripper=bool(data.get("half_gripper", False)),
                layout=None if layout is None else Layout.from_dict(layout),
                cable=CableSettings(**data.get("cable", {})),
                clip=ClipSettings(**data.get("clip", {})),
                recording=recording,
            )
        except SessionError:
            raise
        except (ClipwrightError, KeyError, TypeError, ValueError) as exc:
            raise SessionError(f"malformed session document: {exc}") from exc


def _settings_dict(settings: CableSettings | ClipSettings) -> dict:
    return {name: float(getattr(settings, name)) for name in settings.__dataclass_fields__}


class SessionStore:
    """Named sessions in one folder (``sessions/`` by default)."""

    def __init__(self, root: str | os.PathLike = "sessions") -> None:
        self.root = Path(root)

    def json_path(self, name: str) -> Path:
        """Where session ``name``'s document lives."""
        return self.root / f"{validate_name(name)}.json"

    def npz_path(self, name: str) -> Path:
        """Where session ``name``'s recording lives."""
        return self.root / f"{validate_name(name)}.npz"

    def names(self) -> list[str]:
        """Saved session names, sorted."""
        if not self.root.is_dir():
            return []
        return sorted(p.stem for p in self.root.glob("*.json") if NAME_PATTERN.fullmatch(p.stem))

    def save(self, name: str, session: Session) -> Path:
        """Write session ``name`` (recording first, then the document); returns the JSON path."""
        target = self.json_path(name)
        npz = self.npz_path(name)
        recording_file = None
        if session.recording is not None:
            session.recording.save(npz)
            recording_file = npz.name
        write_atomic(target, json.dumps(session.to_dict(recording_file), indent=1, allow_nan=False))
        if recording_file is None:
            npz.unlink(missing_ok=True)
        return target

    def load(self, name: str) -> Session:
        """Read session ``name`` from this store."""
        return load_session_file(self.json_path(name))


def load_session_file(path: str | os.PathLike) -> Session:
    """Read a session document (and its recording, named relative to it) from ``path``."""
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except FileNotFoundError:
        raise SessionError(f"{p}: no such session file") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise SessionError(f"{p}: not valid JSON ({exc})") from None
    recording = None
    if isinstance(data, dict) and data.get("recording"):
        name = Path(str(data["recording"])).name  # never follow a path out of the folder
        recording = Recording.load(p.parent / name)
    return Session.from_dict(data, recording=recording)
