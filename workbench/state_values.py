"""The values the workbench state hands out: requests, notices, change flags and snapshots.

All are immutable; :class:`Snapshot` is the consistent copy of the state one loop tick works
from (its arrays are read-only).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Literal

import numpy as np

from core.planning.params import PlanParams
from core.sim.cable import CableParams
from core.sim.clip import ClipParams
from workbench.run_source import RunSource

EditMode = Literal["add", "insert", "move", "delete"]
#: What a click on the board does: append at the end, insert into the nearest segment, pick and
#: put down (or drag) a point, delete the nearest point.
EDIT_MODES: tuple[str, ...] = ("add", "insert", "move", "delete")
RequestKind = Literal[
    "upload",
    "example",
    "save",
    "load",
    "export",
    "start_run",
    "stop_run",
    "open_recording",
]
CameraPreset = Literal["board", "follow", "faded"]
#: Camera presets: top-down board view, follow the leader's hand, arms faded to see the clip.
CAMERA_PRESETS: tuple[str, ...] = ("board", "follow", "faded")


class Change(enum.Flag):
    """What moved since the loop's last tick (a panel redraws only what changed)."""

    NONE = 0
    SHAPE = enum.auto()  # control points, selection or edit mode
    PARAMS = enum.auto()  # planner parameters or settings
    LAYOUT = enum.auto()  # a new planning result (or its error)
    SOURCE = enum.auto()  # another run on display
    FIXTURES = enum.auto()  # the fixtures on display (the plan's or the run's own)
    FRAME = enum.auto()  # the frame on display, or the frames available
    CAMERA = enum.auto()  # the camera preset


@dataclass(frozen=True)
class Request:
    """Work a callback asks the loop to do.

    Attributes:
        kind: What to do.
        client_id: The tab that asked (its notifications go there), or None.
        name: File, example, session or run-source name the request is about.
        content: Uploaded bytes, if any.
        scale: Metres per unit of an uploaded image or SVG.
        overwrite: A save may replace an existing session of that name (the user confirmed).
    """

    kind: RequestKind
    client_id: int | None = None
    name: str = ""
    content: bytes = b""
    scale: float = 0.001
    overwrite: bool = False


@dataclass(frozen=True)
class Notice:
    """A notification for one tab (``client_id``) or all of them (None)."""

    title: str
    body: str
    error: bool = True
    client_id: int | None = None


@dataclass(frozen=True)
class Snapshot:
    """A consistent copy of what the loop needs for one tick (arrays are read-only)."""

    control_points: np.ndarray
    shape_source: str
    shape_version: int
    edit_mode: str
    selected: int | None
    params: PlanParams
    half_gripper: bool
    params_version: int
    cable: CableParams
    clip: ClipParams
    source: RunSource | None
    source_version: int
    playing: bool
    follow: bool
    speed: float
    play_index: int
    seek_version: int
    camera: bool
    shape_client: int | None = None
    params_client: int | None = None
    can_undo: bool = False
    can_redo: bool = False
    camera_preset: str = "board"
    camera_version: int = 0

    @property
    def planner_params(self) -> PlanParams:
        """Parameters the planner gets: the gripper halved under the paper's 0.5 l_g option."""
        if not self.half_gripper:
            return self.params
        return self.params.replace(gripper=0.5 * self.params.gripper)
