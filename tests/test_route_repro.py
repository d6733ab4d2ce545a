"""Reproducible routing: the same seed gives the same run (OMPL's sampling included)."""

from __future__ import annotations

import numpy as np
import pytest
from route_layouts import one_fixture_layout  # tests/ is on sys.path

from core.tasks.route_params import RouteFeatures, RouteParams
from core.tasks.routing import Router, tracking
from core.tasks.trajectory import SpeedLimits


def _shape_tracking(seed: int) -> tuple[np.ndarray, list, dict]:
    """Shape tracking at the first fixture: the leader's carry, the follower's planned move."""
    params = RouteParams(seed=seed, use_perception=False, speed=SpeedLimits(0.25, 0.8),
                         free_speed=SpeedLimits(0.5, 1.5),
                         features=RouteFeatures(end_fixture=False))
    router = Router(one_fixture_layout(), params, record=False)
    router.grasp_head()
    router.track_leader(0)
    tracking.move_follower_to_grasp(router, 0, router.goal(0), 1)
    events = [e.to_dict() for e in router.events]
    return np.array(router.cell.data.qpos), events, router.perceiver.stats.to_dict()


@pytest.mark.slow
def test_the_same_seed_gives_the_same_shape_tracking() -> None:
    q_first, events_first, stats = _shape_tracking(3)
    q_second, events_second, _ = _shape_tracking(3)
    np.testing.assert_array_equal(q_first, q_second)
    assert events_first == events_second
    # Without perception every S_t is the simulator's: the run says so.
    assert stats["oracle_reads"] > 0 and stats["looks"] == 0
