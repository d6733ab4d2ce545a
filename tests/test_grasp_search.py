"""The follower's grasp search (``grasp_search``): farther grasps tried within one attempt."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from core.errors import PlanningError
from core.tasks.route_features import RouteFeatures
from core.tasks.route_params import RouteParams
from core.tasks.routing import tracking
from core.tasks.routing.goal import PREVIOUS_CLEARANCE_M


def _router(search: bool) -> SimpleNamespace:
    features = RouteFeatures().with_("grasp_search") if search else RouteFeatures()
    return SimpleNamespace(params=RouteParams(features=features), status=lambda _: None,
                           perceive=lambda: np.zeros((5, 3)))


# The previous support 0.2 m behind the mouth: l_p may reach 0.2 m less the clearance.
GOAL = SimpleNamespace(mouth=np.array([0.4, 0.2, 0.03]), previous_xy=np.array([0.2, 0.2]))
ROOM_M = 0.2 - PREVIOUS_CLEARANCE_M


def _blocked_below(limit_m: float, tried: list[float]):
    def grasp_at(router, index, goal, attempt, *, observed, l_p):
        tried.append(round(l_p, 6))
        if l_p < limit_m - 1e-9:
            raise PlanningError(f"goal at {l_p:.3f} m collides")
        return 0.004
    return grasp_at


def test_a_blocked_grasp_is_tried_farther_back_until_one_is_reachable(monkeypatch):
    tried: list[float] = []
    monkeypatch.setattr(tracking, "_follower_grasp_at", _blocked_below(0.15, tried))
    assert tracking.move_follower_to_grasp(_router(True), 0, GOAL, 1) == 0.004
    assert tried == [0.11, 0.13, 0.15]


def test_without_the_switch_the_first_failure_ends_the_attempt_as_it_was(monkeypatch):
    tried: list[float] = []
    monkeypatch.setattr(tracking, "_follower_grasp_at", _blocked_below(0.15, tried))
    with pytest.raises(PlanningError, match=r"^goal at 0\.110 m collides$"):
        tracking.move_follower_to_grasp(_router(False), 0, GOAL, 1)
    assert tried == [0.11]


def test_the_search_stops_at_the_previous_support_and_reports_every_distance(monkeypatch):
    tried: list[float] = []
    monkeypatch.setattr(tracking, "_follower_grasp_at", _blocked_below(1.0, tried))
    with pytest.raises(PlanningError) as raised:
        tracking.move_follower_to_grasp(_router(True), 0, GOAL, 1)
    # 0.17 m would lie within the clearance of the previous support: capped, tried once.
    assert tried == [0.11, 0.13, 0.15, round(ROOM_M, 6)]
    assert str(raised.value).count("l_p ") == 4
