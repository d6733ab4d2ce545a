"""``unwrap``: the follower's grasp back to the seat's line before it lets go."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from core.sim.clip import ClipHandle, ClipParams
from core.tasks.route_features import RouteFeatures
from core.tasks.routing import fixing

Z_M = 0.024


def _clip() -> ClipHandle:
    """A clip at (0.3, 0.2) opening along -y, its seat's axis along +x."""
    u, z = np.array([0.0, -1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = u, np.cross(z, u), z, (0.3, 0.2, Z_M)
    return ClipHandle("F1", ClipParams(), T, (), ("a", "b"))


CLIP = _clip()


def _pose(x_m: float, depth_m: float) -> np.ndarray:
    """A TCP ``depth_m`` behind the clip's lip line (y = 0.2, behind is +y), 1 mm up."""
    T = np.eye(4)
    T[:3, 3] = (x_m, 0.2 + depth_m, Z_M + 0.001)
    return T


class _Motion:
    def __init__(self, holding: dict[str, bool]) -> None:
        self.moves: list[dict] = []
        self.node = "push_in"
        self._holding = holding

    def holding(self, arm: str) -> bool:
        return self._holding[arm]

    def move_together(self, paths: dict) -> None:
        self.moves.append(paths)


def _unwrap(poses: dict[str, np.ndarray], *, on: bool = True, holding: bool = True,
            arm: str = "follower") -> list[dict]:
    arms = {a: SimpleNamespace(T_board_tcp=T) for a, T in poses.items()}
    motion = _Motion(dict.fromkeys(poses, holding))
    router = SimpleNamespace(
        params=SimpleNamespace(features=RouteFeatures(unwrap=on)), motion=motion,
        cell=SimpleNamespace(state=lambda: SimpleNamespace(arm=lambda a: arms[a])))
    fixing.unwrap(router, CLIP, arm)
    return motion.moves


POSES = {"leader": _pose(0.22, 0.077), "follower": _pose(0.38, 0.035)}


def test_a_grasp_past_the_seat_comes_back_to_its_middle_line_along_u_only():
    """Known answer: the seat's middle lies hold_depth_m behind the lip line."""
    hold = CLIP.params.hold_depth_m
    (paths,) = _unwrap(POSES)
    assert set(paths) == {"follower"}  # the leader keeps its side's bend
    start, end = paths["follower"]
    assert np.allclose(start, POSES["follower"])
    assert end[:3, 3] == pytest.approx([0.38, 0.2 + hold, Z_M + 0.001])
    assert np.allclose(end[:3, :3], start[:3, :3])  # the grasp's orientation is kept


@pytest.mark.parametrize(("depth_m", "holding", "on"), [
    (-0.01, True, True),   # in front of the lip line already: never pushed toward the mouth
    (0.005, True, True),   # between the lips and the seat's middle
    (0.05, False, True),   # holds nothing: nothing to unbend
    (0.05, True, False),   # the switch off: the follower opens where the push left it
])
def test_nothing_moves_that_is_not_past_the_seat_holding_the_cable(depth_m, holding, on):
    poses = {"leader": _pose(0.22, depth_m), "follower": _pose(0.38, depth_m)}
    assert _unwrap(poses, on=on, holding=holding) == []
