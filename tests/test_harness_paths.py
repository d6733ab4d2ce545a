"""The seeded harness-path generator: reproducible, and every path within its bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.control.robot_model import RobotModel
from core.errors import ParameterError
from core.experiments.harness_paths import HarnessPathParams, harness_path
from core.shape.curve import arc_length, find_self_intersection, resample
from core.sim.reach import ReachParams, point_reachable
from core.sim.scene import BoardParams


def _bends(path: np.ndarray) -> int:
    """Turns of more than 20 degrees over 6 cm windows, merged along the path."""
    p = resample(path, 0.01)
    heading = np.unwrap(np.arctan2(*np.diff(p, axis=0).T[::-1]))
    turn = np.abs(heading[6:] - heading[:-6])
    bent = turn > math.radians(20.0)
    return int(np.sum(bent[1:] & ~bent[:-1]) + bent[0])


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 7])
def test_a_path_keeps_its_bounds(seed: int) -> None:
    path = harness_path(seed)
    board, params = BoardParams(), HarnessPathParams()
    assert 0.4 <= arc_length(path)[-1] <= 0.9
    assert 2 <= _bends(path) <= 5
    m = params.margin_m
    assert path.min() >= m - 1e-9
    assert path[:, 0].max() <= board.length - m and path[:, 1].max() <= board.width - m
    assert find_self_intersection(path) is None
    models = [RobotModel(T_board_base=T) for T in board.base_poses().values()]
    for xy in resample(path, 0.05):
        assert all(point_reachable(model, xy, ReachParams()) for model in models)


@pytest.mark.slow
def test_the_same_seed_gives_the_same_path_and_others_differ() -> None:
    np.testing.assert_array_equal(harness_path(3), harness_path(3))
    assert len(harness_path(4)) != len(harness_path(3)) or not np.allclose(
        harness_path(4), harness_path(3))


def test_bad_seeds_and_bounds_are_rejected() -> None:
    with pytest.raises(ParameterError, match="seed"):
        harness_path(-1)
    with pytest.raises(ParameterError, match="bends"):
        HarnessPathParams(bends=(3, 2))
    with pytest.raises(ParameterError, match="no harness path"):
        harness_path(0, params=HarnessPathParams(length_m=(5.0, 6.0), max_draws=3))
