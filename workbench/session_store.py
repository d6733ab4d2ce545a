"""Workbench sessions as data: schema ``clipwright.session/2`` JSON plus an optional npz recording.

The cable and clip settings are the simulator's own :class:`~core.sim.cable.CableParams` and
:class:`~core.sim.clip.ClipParams`, stored field by field (SI units, as named). Documents of
schema ``clipwright.session/1`` (the workbench's earlier, smaller cable and clip settings) still
load: their values are mapped onto the core parameters, the rest take the core defaults.

A session named ``NAME`` lives in a sessions folder as ``NAME.json`` and, when it carries a
recorded run, ``NAME.npz`` beside it. Both are written atomically, the recording first, so a
reader never sees a session document pointing to a missing or half-written recording.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from core.atomic import write_atomic
from core.errors import ClipwrightError, SessionError
from core.planning.layout import Layout
from core.planning.params import PlanParams
from core.sim.cable import CableParams
from core.sim.clip import ClipParams
from core.tasks.route_params import routing_clip
from workbench.recording import Recording

SCHEMA = "clipwright.session/2"
SCHEMA_V1 = "clipwright.session/1"
#: clipwright.session/1 cable and clip keys, and the core parameter each one became.
V1_CABLE_KEYS = {"length": "length_m", "radius": "radius_m", "friction": "friction"}
V1_CLIP_KEYS = {
    "depth": "depth_m",
    "entry_gap": "entry_gap_m",
    "jaw_stiffness": "jaw_stiffness_N_m",
    "platform_height": "platform_height_m",
}
NAME_PATTERN = re.compile(r"^[A-Za-z0-9_-]{1,64}$")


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
            "cable": asdict(self.cable),
            "clip": asdict(self.clip),
            "recording": recording_file,
            "run_layout": None if self.run_layout is None else self.run_layout.to_dict(),
        }

    @classmethod
    def from_dict(cls, data: dict, recording: Recording | None = None) -> Session:
        """Rebuild a session from its JSON document (/2 or /1); raises SessionError if malformed."""
        schema = data.get("schema") if isinstance(data, dict) else type(data).__name__
        if schema not in (SCHEMA, SCHEMA_V1):
            raise SessionError(
                f"not a session document: schema must be {SCHEMA!r} (or {SCHEMA_V1!r}), "
                f"got {schema!r}"
            )
        try:
            layout, run_layout = data.get("layout"), data.get("run_layout")
            params = PlanParams.from_dict(data["params"])
            cable, clip = data.get("cable", {}), data.get("clip", {})
            if schema == SCHEMA_V1:
                cable = cable_for_plan(CableParams(**_renamed(cable, V1_CABLE_KEYS)), params)
                clip = ClipParams(**_renamed(clip, V1_CLIP_KEYS))
            else:
                # A document without clip settings gets a new session's clip.
                cable, clip = CableParams(**cable), ClipParams(**clip) if clip else routing_clip()
            return cls(
                shape=np.asarray(data["shape"]["points"], dtype=float),
                shape_source=str(data["shape"].get("source", "drawn")),
                params=params,
                half_gripper=bool(data.get("half_gripper", False)),
                layout=None if layout is None else Layout.from_dict(layout),
                cable=cable,
                clip=clip,
                recording=recording,
                run_layout=None if run_layout is None else Layout.from_dict(run_layout),
            )
        except SessionError:
            raise
        except (ClipwrightError, KeyError, TypeError, ValueError, AttributeError) as exc:
            raise SessionError(f"malformed session document: {exc}") from exc


def _renamed(values: dict, keys: dict[str, str]) -> dict:
    """A /1 settings object with its keys renamed to the core parameters' names."""
    unknown = sorted(set(values) - set(keys))
    if unknown:
        raise SessionError(f"malformed session document: unknown settings {unknown}")
    return {keys[name]: value for name, value in values.items()}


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
