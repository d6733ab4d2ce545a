"""A recorded run as one immutable value, and its ``clipwright.recording/1`` npz file.

The arrays and their meaning are listed in :mod:`core.recording.schema`. The ``core`` arrays
are always there; the ``state`` arrays, the ``context`` and the events are None where the
writer did not have them (recordings from before the schema have none of them). Files are read
through :mod:`core.recording.npz_reader`, so size bounds hold before anything is inflated.
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass, fields
from pathlib import Path
from typing import NamedTuple, Self

import numpy as np

from core.atomic import write_atomic
from core.errors import RecordingError
from core.recording.context import RecordingContext
from core.recording.npz_reader import load_arrays
from core.recording.schema import (
    CORE_FIELDS,
    KNOWN_SCHEMAS,
    SCHEMA,
    RecordingBounds,
    group_fields,
)

_STATE_FLOAT = ("wrench_true_leader", "wrench_true_follower", "stiffness_leader",
                "stiffness_follower")


class RecordedEvent(NamedTuple):
    """One event of the run (see :class:`core.tasks.events.RouteEvent`)."""

    time_s: float
    kind: str
    fixture: str
    attempt: int
    detail: str


@dataclass(frozen=True)
class RunRecording:
    """A sampled run; see :mod:`core.recording.schema` for every array's shape and unit.

    Attributes:
        t, q_leader, q_follower, wrench_leader, wrench_follower, cable_board, node: The core.
        rate_hz: Sampling rate, in [Hz]; None if unknown.
        wrench_true_leader, wrench_true_follower: True wrenches (T, 6), or None.
        stiffness_leader, stiffness_follower: Applied stiffness diagonals (T, 6), or None.
        clip_name: Clip names (K,), or None.
        clip_seated: Seat test per frame and clip (T, K), or None.
        context: The cell's constant geometry, or None.
        events: The run's events, or None.
    """

    t: np.ndarray
    q_leader: np.ndarray
    q_follower: np.ndarray
    wrench_leader: np.ndarray
    wrench_follower: np.ndarray
    cable_board: np.ndarray
    node: np.ndarray
    rate_hz: float | None = None
    wrench_true_leader: np.ndarray | None = None
    wrench_true_follower: np.ndarray | None = None
    stiffness_leader: np.ndarray | None = None
    stiffness_follower: np.ndarray | None = None
    clip_name: np.ndarray | None = None
    clip_seated: np.ndarray | None = None
    context: RecordingContext | None = None
    events: tuple[RecordedEvent, ...] | None = None

    def __post_init__(self) -> None:
        n = len(np.atleast_1d(self.t))
        expect = {"t": (n,), "q_leader": (n, 9), "q_follower": (n, 9), "wrench_leader": (n, 6),
                  "wrench_follower": (n, 6), "node": (n,)}
        expect.update({name: (n, 6) for name in _STATE_FLOAT})
        for name, shape in expect.items():
            value = getattr(self, name)
            if value is not None and np.shape(value) != shape:
                raise RecordingError(f"recording: {name} must have shape {shape}, "
                                     f"got {np.shape(value)}")
        cable = np.shape(self.cable_board)
        if len(cable) != 3 or cable[0] != n or cable[2] != 3:
            raise RecordingError(f"recording: cable_board must be ({n}, N, 3), got {cable}")
        self._check_clips(n)
        for name in (*CORE_FIELDS, *_STATE_FLOAT, "clip_name", "clip_seated"):
            value = getattr(self, name)
            if value is None:
                continue
            dtype = str if name in ("node", "clip_name") else (
                bool if name == "clip_seated" else float)
            value = np.array(value, dtype=dtype)
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        if self.events is not None:
            object.__setattr__(self, "events", tuple(RecordedEvent(*e) for e in self.events))

    def _check_clips(self, n: int) -> None:
        if (self.clip_name is None) != (self.clip_seated is None):
            raise RecordingError("recording: clip_name and clip_seated come together")
        k = None if self.clip_name is None else len(self.clip_name)
        if k is not None and np.shape(self.clip_seated) != (n, k):
            raise RecordingError(f"recording: clip_seated must have shape {(n, k)}, "
                                 f"got {np.shape(self.clip_seated)}")
        if k is not None and self.context is not None and self.context.n_clips != k:
            raise RecordingError(f"recording: {k} clip names but {self.context.n_clips} clip "
                                 "poses in the context")

    def __len__(self) -> int:
        return len(self.t)

    @property
    def has_schema(self) -> bool:
        """Whether more than the pre-schema core is present."""
        return any(getattr(self, f.name) is not None for f in fields(self)
                   if f.name not in CORE_FIELDS)

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Every npz member of this recording, the ``schema`` entry first."""
        out: dict[str, np.ndarray] = {"schema": np.array(SCHEMA)}
        if self.rate_hz is not None:
            out["rate_hz"] = np.array(float(self.rate_hz))
        for name in (*CORE_FIELDS, *_STATE_FLOAT, "clip_name", "clip_seated"):
            value = getattr(self, name)
            if value is not None:
                out[name] = value
        if self.context is not None:
            out.update(self.context.to_arrays())
        if self.events is not None:
            out.update(_event_arrays(self.events))
        return out

    def save(self, path: str | os.PathLike) -> Path:
        """Write the compressed npz atomically to ``path``; returns the path."""
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **self.to_arrays())
        return write_atomic(path, buffer.getvalue())

    @classmethod
    def load(cls, path: str | os.PathLike, bounds: RecordingBounds | None = None) -> Self:
        """Read a recording of this schema or of the pre-schema format (``allow_pickle=False``).

        Args:
            path: The npz file.
            bounds: Size bounds, checked from the headers before inflating (default
                :class:`RecordingBounds`).

        Raises:
            RecordingError: The file is missing, not an npz, of an unknown schema, over a bound,
                or lacks or misshapes an array.
        """
        data = load_arrays(path, bounds)
        try:
            return cls(**arrays_to_fields(data))
        except RecordingError as exc:
            raise RecordingError(f"{path}: {exc}") from None


def arrays_to_fields(data: dict[str, np.ndarray]) -> dict[str, object]:
    """The constructor arguments of :class:`RunRecording` from npz members.

    Raises:
        RecordingError: Unknown schema tag, or a group only partly present.
    """
    if "schema" in data:
        tag = str(data["schema"])
        if tag not in KNOWN_SCHEMAS:
            raise RecordingError(f"schema {tag!r} is not readable here; valid: {KNOWN_SCHEMAS}")
    missing = [name for name in CORE_FIELDS if name not in data]
    if missing:
        raise RecordingError(f"recording lacks arrays {missing}")
    out: dict[str, object] = {name: data[name] for name in CORE_FIELDS}
    if "rate_hz" in data:
        out["rate_hz"] = float(data["rate_hz"])
    for name in (*_STATE_FLOAT, "clip_name", "clip_seated"):
        out[name] = data.get(name)
    context = _group(data, "context")
    if context is not None:
        out["context"] = RecordingContext(**context)
    events = _group(data, "events")
    if events is not None:
        out["events"] = tuple(
            RecordedEvent(float(t), str(k), str(f), int(a), str(d)) for t, k, f, a, d in zip(
                events["event_t"], events["event_kind"], events["event_fixture"],
                events["event_attempt"], events["event_detail"], strict=True))
    return out


def _group(data: dict[str, np.ndarray], group: str) -> dict[str, np.ndarray] | None:
    names = group_fields(group)
    present = [name for name in names if name in data]
    if not present:
        return None
    if len(present) != len(names):
        raise RecordingError(f"recording has {present} but not all of the {group} group "
                             f"{list(names)}")
    lengths = {len(np.atleast_1d(data[name])) for name in names} if group == "events" else {0}
    if len(lengths) != 1:
        raise RecordingError("recording: the event arrays differ in length")
    return {name: data[name] for name in names}


def _event_arrays(events: tuple[RecordedEvent, ...]) -> dict[str, np.ndarray]:
    return {
        "event_t": np.array([e.time_s for e in events], dtype=float),
        "event_kind": np.array([e.kind for e in events], dtype=str),
        "event_fixture": np.array([e.fixture for e in events], dtype=str),
        "event_attempt": np.array([e.attempt for e in events], dtype=np.int64),
        "event_detail": np.array([e.detail for e in events], dtype=str),
    }
