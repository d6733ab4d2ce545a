"""A seeded generator of plausible harness paths on the default board, for held-out routing.

A path is a turtle walk: a straight lead-in along +x from near the board's left edge (where the
assistive fixture and the cable's reserve are), then 2-5 bends, each turning the heading by 30
to 80 degrees either way with a rounded corner (radius 20-50 mm), joined by straight runs at
least a gripper apart (so each bend can get its own fixture). A draw is kept only if it is
0.4-0.9 m long, stays inside the board's margin, does not cross itself, and every point of it
lies within both arms' top-down reach (:func:`core.sim.reach.point_reachable`); otherwise the
same generator draws again. The same seed gives the same path on any machine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from core import validate
from core.control.robot_model import RobotModel
from core.errors import ParameterError
from core.shape.curve import arc_length, find_self_intersection, resample
from core.sim.reach import ReachParams, point_reachable
from core.sim.scene import BoardParams


@dataclass(frozen=True)
class HarnessPathParams:
    """What a generated path may be; lengths in [m], angles in [rad].

    Attributes:
        bends: Least and most bends.
        length_m: Least and most total length.
        turn_rad: Least and most turn of one bend.
        corner_radius_m: Least and most radius of a bend's rounded corner.
        min_run_m: Least straight run between two bends (and the lead-in).
        margin_m: Least distance of every point from the board's edges.
        step_m: Spacing of the returned points.
        reach_step_m: Spacing of the points checked for both arms' reach.
        max_draws: Draws tried before giving up.
    """

    bends: tuple[int, int] = (2, 5)
    length_m: tuple[float, float] = (0.4, 0.9)
    turn_rad: tuple[float, float] = (math.radians(30.0), math.radians(80.0))
    corner_radius_m: tuple[float, float] = (0.02, 0.05)
    min_run_m: float = 0.13
    margin_m: float = 0.04
    step_m: float = 0.002
    reach_step_m: float = 0.02
    max_draws: int = 2000

    def __post_init__(self) -> None:
        if not 1 <= self.bends[0] <= self.bends[1]:
            raise ParameterError(f"bends must be 1 <= least <= most, got {self.bends}")
        for name in ("length_m", "turn_rad", "corner_radius_m"):
            lo, hi = getattr(self, name)
            if not 0.0 < lo <= hi:
                raise ParameterError(f"{name} must be 0 < least <= most, got {(lo, hi)}")
        for name in ("min_run_m", "margin_m", "step_m", "reach_step_m"):
            validate.positive(name, getattr(self, name))
        validate.at_least("max_draws", self.max_draws, 1)


def harness_path(seed: int, board: BoardParams | None = None,
                 params: HarnessPathParams | None = None) -> np.ndarray:
    """The path (N, 2) [m], board frame, of ``seed`` (module docstring).

    Raises:
        ParameterError: A negative seed, or no draw passed within ``max_draws``.
    """
    validate.at_least("seed", seed, 0)
    board = board or BoardParams()
    params = params or HarnessPathParams()
    rng = np.random.default_rng(seed)
    for _ in range(params.max_draws):
        path = _draw(rng, board, params)
        if path is not None and _acceptable(path, board, params):
            return path
    raise ParameterError(f"no harness path for seed {seed} within {params.max_draws} draws")


def _draw(rng: np.random.Generator, board: BoardParams,
          params: HarnessPathParams) -> np.ndarray | None:
    """One turtle walk, corners rounded; None if a corner does not fit its runs."""
    n = int(rng.integers(params.bends[0], params.bends[1] + 1))
    start = np.array([params.margin_m + rng.uniform(0.0, 0.03),
                      rng.uniform(params.margin_m + 0.06, board.width - params.margin_m - 0.06)])
    runs = params.min_run_m + rng.exponential(0.06, size=n + 1)
    heading = 0.0
    corners = [start]
    turns = []
    for k in range(n + 1):
        corners.append(corners[-1] + runs[k] * np.array([math.cos(heading), math.sin(heading)]))
        if k < n:
            turn = rng.uniform(*params.turn_rad) * rng.choice([-1.0, 1.0])
            turns.append(turn)
            heading += turn
    radii = rng.uniform(*params.corner_radius_m, size=n)
    return _rounded(np.array(corners), np.array(turns), radii, params.step_m)


def _rounded(corners: np.ndarray, turns: np.ndarray, radii: np.ndarray,
             step_m: float) -> np.ndarray | None:
    """The polyline ``corners`` (K, 2) with each inner corner an arc of its radius."""
    pieces = [corners[:1]]
    for k in range(1, len(corners) - 1):
        a = corners[k] - corners[k - 1]
        b = corners[k + 1] - corners[k]
        a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
        cut = radii[k - 1] * math.tan(abs(turns[k - 1]) / 2.0)
        if cut > 0.45 * min(np.linalg.norm(corners[k] - corners[k - 1]),
                            np.linalg.norm(corners[k + 1] - corners[k])):
            return None
        side = math.copysign(1.0, turns[k - 1])
        normal = side * np.array([-a[1], a[0]])
        centre = corners[k] - cut * a + radii[k - 1] * normal
        start = math.atan2(*(corners[k] - cut * a - centre)[::-1])
        angles = start + np.linspace(0.0, turns[k - 1], 24)
        pieces.append(centre + radii[k - 1] * np.c_[np.cos(angles), np.sin(angles)])
    pieces.append(corners[-1:])
    return resample(np.vstack(pieces), step_m)


def _acceptable(path: np.ndarray, board: BoardParams, params: HarnessPathParams) -> bool:
    """Long enough and not too long, inside the margin, not crossing, within both reaches."""
    length = float(arc_length(path)[-1])
    if not params.length_m[0] <= length <= params.length_m[1]:
        return False
    m = params.margin_m
    if (path.min(axis=0) < m).any() or path[:, 0].max() > board.length - m or (
            path[:, 1].max() > board.width - m):
        return False
    if find_self_intersection(path) is not None:
        return False
    probe = resample(path, params.reach_step_m)
    return all(_reachable_by_both(board, round(x, 2), round(y, 2)) for x, y in probe)


@lru_cache(maxsize=8192)
def _reachable_by_both(board: BoardParams, x_cm: float, y_cm: float) -> bool:
    """Whether both arms reach the board point (x, y), rounded to 1 cm, top-down."""
    params = ReachParams()
    return all(point_reachable(RobotModel(T_board_base=T), np.array([x_cm, y_cm]), params)
               for T in board.base_poses().values())
