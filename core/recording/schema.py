"""The ``clipwright.recording/1`` npz schema: every array's name, shape, type, unit and bounds.

A recording is a plain ``.npz`` (numpy's zip of ``.npy`` members) that loads with
``numpy.load(path, allow_pickle=False)`` in any numpy program. Shapes use these symbols:

- ``T`` frames (samples of simulated time), ``N`` cable vertices, ``K`` clips, ``E`` events,
  ``M`` samples of the desired shape.

Frames: everything is in the board frame (origin at the board's lower-left corner seen from
above, x along the long edge, y across, z up; plane M is z = 0), SI units.

Groups of arrays:

- ``core``: the arrays of every recording, also of those written before the schema existed
  (which have no ``schema`` entry and none of the other groups; they keep loading).
- ``state``: what each sampled cell state holds besides the core (true wrenches, the applied
  stiffness, the clips' states).
- ``context``: the cell the run happened in (arm bases, board, clip poses and sizes, desired
  shape), the same for every frame; a writer that has no scene omits the whole group.
- ``events``: the run's events (possibly none).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from core import validate

#: The schema tag stored in the ``schema`` entry.
SCHEMA = "clipwright.recording/1"
#: Schemas this reader understands (recordings without a tag are the pre-schema format).
KNOWN_SCHEMAS: tuple[str, ...] = (SCHEMA,)


class FieldSpec(NamedTuple):
    """One array of the npz.

    Attributes:
        name: Member name in the npz (without ``.npy``).
        dims: Shape, as symbols (``T``, ``N``, ``K``, ``E``, ``M``) or fixed sizes.
        kind: ``f`` float64, ``i`` int64, ``b`` bool or ``U`` unicode text.
        group: ``core``, ``meta``, ``state``, ``context`` or ``events`` (module docstring).
        doc: Meaning and unit.
    """

    name: str
    dims: tuple[str | int, ...]
    kind: str
    group: str
    doc: str


FIELDS: tuple[FieldSpec, ...] = (
    FieldSpec("schema", (), "U", "meta", "the schema tag, clipwright.recording/1"),
    FieldSpec("rate_hz", (), "f", "meta", "sampling rate of the time base, [Hz]"),
    FieldSpec("t", ("T",), "f", "core", "time base: simulated time of each frame, [s]"),
    FieldSpec("q_leader", ("T", 9), "f", "core",
              "leader arm joints [rad] x7, then its two finger slides [m]"),
    FieldSpec("q_follower", ("T", 9), "f", "core", "follower joints, as q_leader"),
    FieldSpec("wrench_leader", ("T", 6), "f", "core",
              "estimated external wrench on the leader's flange, board axes, [N] x3, [N m] x3"),
    FieldSpec("wrench_follower", ("T", 6), "f", "core", "the follower's, as wrench_leader"),
    FieldSpec("cable_board", ("T", "N", 3), "f", "core", "cable centre-line vertices, [m]"),
    FieldSpec("node", ("T",), "U", "core", "the active skill node (manipulation primitive)"),
    FieldSpec("wrench_true_leader", ("T", 6), "f", "state",
              "simulator's true contact wrench on the leader's hand at the flange (scoring only)"),
    FieldSpec("wrench_true_follower", ("T", 6), "f", "state", "the follower's, as above"),
    FieldSpec("stiffness_leader", ("T", 6), "f", "state",
              "diagonal of the applied Cartesian stiffness K_c(t), [N/m] x3, [N m/rad] x3"),
    FieldSpec("stiffness_follower", ("T", 6), "f", "state", "the follower's, as above"),
    FieldSpec("clip_name", ("K",), "U", "state", "each clip's name (its fixture id)"),
    FieldSpec("clip_seated", ("T", "K"), "b", "state",
              "whether the simulator's seat test holds the cable in each clip"),
    FieldSpec("T_board_base_leader", (4, 4), "f", "context", "leader base pose, [m]"),
    FieldSpec("T_board_base_follower", (4, 4), "f", "context", "follower base pose, [m]"),
    FieldSpec("board_size_m", (3,), "f", "context",
              "board length (x), width (y) and thickness below plane M, [m]"),
    FieldSpec("T_board_clip", ("K", 4, 4), "f", "context",
              "each clip's frame: origin mid-mouth, x the opening u, y the cable axis, [m]"),
    FieldSpec("clip_size_m", ("K", 3), "f", "context",
              "each clip's seat depth, seat height and platform height, [m]"),
    FieldSpec("shape_board", ("M", 2), "f", "context", "the desired shape S*, [m]"),
    FieldSpec("event_t", ("E",), "f", "events", "simulated time of each event, [s]"),
    FieldSpec("event_kind", ("E",), "U", "events", "what happened (core.tasks.events kinds)"),
    FieldSpec("event_fixture", ("E",), "U", "events", "fixture id worked on, '' outside one"),
    FieldSpec("event_attempt", ("E",), "i", "events", "attempt at that fixture (0 outside)"),
    FieldSpec("event_detail", ("E",), "U", "events", "one human-readable line"),
)
FIELD_BY_NAME: dict[str, FieldSpec] = {f.name: f for f in FIELDS}
#: The arrays every recording holds, old or new.
CORE_FIELDS: tuple[str, ...] = tuple(f.name for f in FIELDS if f.group == "core")


def group_fields(group: str) -> tuple[str, ...]:
    """Names of the arrays of ``group``."""
    return tuple(f.name for f in FIELDS if f.group == group)


@dataclass(frozen=True)
class RecordingBounds:
    """The largest recording a reader accepts; checked from the npz headers before inflating.

    Attributes:
        max_frames: Frames T (100k: over half an hour of simulated time at 50 Hz).
        max_cable_vertices: Cable vertices N.
        max_clips: Clips K.
        max_events: Events E.
        max_shape_points: Samples M of the desired shape.
        max_text_chars: Characters of one text entry (node names, event details).
        max_bytes: Inflated size of all arrays read, in bytes.
        max_members: Members of the npz zip.
    """

    max_frames: int = 100_000
    max_cable_vertices: int = 4096
    max_clips: int = 256
    max_events: int = 100_000
    max_shape_points: int = 1_000_000
    max_text_chars: int = 1024
    max_bytes: int = 512 * 2**20
    max_members: int = 64

    def __post_init__(self) -> None:
        for name in ("max_frames", "max_cable_vertices", "max_clips", "max_events",
                     "max_shape_points", "max_text_chars", "max_bytes", "max_members"):
            validate.at_least(name, getattr(self, name), 1)

    def dim_bound(self, symbol: str) -> tuple[str, int]:
        """The (description, bound) of shape symbol ``symbol``."""
        return {
            "T": ("frames", self.max_frames),
            "N": ("cable vertices", self.max_cable_vertices),
            "K": ("clips", self.max_clips),
            "E": ("events", self.max_events),
            "M": ("shape samples", self.max_shape_points),
        }[symbol]
