"""The cell a run happened in, as a recording stores it: arm bases, board, clips, desired shape.

These are constant over a run, so they are stored once (the ``context`` group of
:mod:`core.recording.schema`). A viewer needs them to draw the run without Clipwright's scene
builder.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.errors import RecordingError
from core.sim.scene import Scene
from core.validate import frozen_array


@dataclass(frozen=True)
class RecordingContext:
    """Constant geometry of a recorded cell, board frame, [m].

    Attributes:
        T_board_base_leader: Leader base pose.  # (4, 4)
        T_board_base_follower: Follower base pose.  # (4, 4)
        board_size_m: Board length (x), width (y), thickness below plane M.  # (3,)
        T_board_clip: Each clip's frame (origin mid-mouth, x = opening u).  # (K, 4, 4)
        clip_size_m: Each clip's seat depth, seat height, platform height.  # (K, 3)
        shape_board: The desired shape S*; (0, 2) if unknown.  # (M, 2)
    """

    T_board_base_leader: np.ndarray
    T_board_base_follower: np.ndarray
    board_size_m: np.ndarray
    T_board_clip: np.ndarray
    clip_size_m: np.ndarray
    shape_board: np.ndarray

    def __post_init__(self) -> None:
        try:
            for name in ("T_board_base_leader", "T_board_base_follower"):
                object.__setattr__(self, name, frozen_array(
                    getattr(self, name), name=name, shape=(4, 4), require_finite=True))
            object.__setattr__(self, "board_size_m", frozen_array(
                self.board_size_m, name="board_size_m", shape=(3,), require_finite=True))
            clips = np.array(self.T_board_clip, dtype=float).reshape(-1, 4, 4)
            k = len(clips)
            object.__setattr__(self, "T_board_clip", frozen_array(
                clips, name="T_board_clip", shape=(k, 4, 4), require_finite=True))
            object.__setattr__(self, "clip_size_m", frozen_array(
                np.reshape(self.clip_size_m, (-1, 3)), name="clip_size_m", shape=(k, 3),
                require_finite=True))
            object.__setattr__(self, "shape_board", frozen_array(
                np.reshape(self.shape_board, (-1, 2)), name="shape_board", require_finite=True))
        except (ValueError, TypeError) as exc:
            raise RecordingError(f"recording context: {exc}") from None

    @property
    def n_clips(self) -> int:
        """Number of clips K."""
        return len(self.T_board_clip)

    def T_board_base(self, arm: str) -> np.ndarray:
        """The base pose (4, 4) of ``arm`` (``leader`` or ``follower``)."""
        if arm not in ("leader", "follower"):
            raise RecordingError(f"unknown arm {arm!r}; valid: ('leader', 'follower')")
        return getattr(self, f"T_board_base_{arm}")

    @classmethod
    def from_scene(cls, scene: Scene) -> RecordingContext:
        """The context of a compiled scene (world frame = board frame)."""
        board = scene.board
        return cls(
            T_board_base_leader=scene.arms["leader"].T_board_base,
            T_board_base_follower=scene.arms["follower"].T_board_base,
            board_size_m=np.array([board.length, board.width, board.thickness]),
            T_board_clip=np.array([c.T_world_clip for c in scene.clips]).reshape(-1, 4, 4),
            clip_size_m=np.array([[c.params.depth_m, c.params.seat_height_m,
                                   c.params.platform_height_m] for c in scene.clips]),
            shape_board=(np.zeros((0, 2)) if scene.layout is None
                         else np.asarray(scene.layout.points)),
        )

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The npz members of the ``context`` group."""
        return {name: getattr(self, name) for name in (
            "T_board_base_leader", "T_board_base_follower", "board_size_m", "T_board_clip",
            "clip_size_m", "shape_board")}
