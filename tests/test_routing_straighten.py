"""Straightening the grasped segment: the excess length on S_t, and the leader's move by it."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from core.errors import PlanningError
from core.tasks.route_features import RouteFeatures
from core.tasks.routing import straighten as st


def _arc(radius_m: float, n: int = 400) -> np.ndarray:
    """A half circle of ``radius_m`` in the board plane, (n, 3), from (-r, 0) to (r, 0)."""
    a = np.linspace(math.pi, 0.0, n)
    return np.c_[radius_m * np.cos(a), radius_m * np.sin(a), np.zeros(n)]


def test_excess_of_a_half_circle_is_its_arc_less_its_diameter() -> None:
    r = 0.05
    excess = st.slack_between_m(_arc(r), np.array([-r, 0.0, 0.005]), np.array([r, 0.0, 0.005]))
    assert excess == pytest.approx(math.pi * r - 2 * r, abs=1e-5)


def test_excess_of_a_straight_segment_is_zero_whatever_the_grasps_order() -> None:
    line = np.c_[np.linspace(0.0, 0.3, 31), np.zeros(31), np.zeros(31)]
    a, b = np.array([0.05, 0.001, 0.0]), np.array([0.21, -0.001, 0.0])
    assert st.slack_between_m(line, a, b) == pytest.approx(0.0, abs=1e-9)
    assert st.slack_between_m(line, b, a) == pytest.approx(0.0, abs=1e-9)


def test_a_held_point_off_the_perceived_cable_adds_its_gap_beyond_the_hidden_length() -> None:
    line = np.c_[np.linspace(0.0, 0.3, 31), np.zeros(31), np.zeros(31)]
    a, b = np.array([0.1, 0.03, 0.0]), np.array([0.2, 0.0, 0.0])
    expected = 0.1 + (0.03 - st.HIDDEN_M) - float(np.linalg.norm(b - a))
    assert st.slack_between_m(line, a, b) == pytest.approx(expected, abs=1e-9)


def test_a_held_point_far_from_the_perceived_cable_gives_no_excess() -> None:
    line = np.c_[np.linspace(0.0, 0.3, 31), np.zeros(31), np.zeros(31)]
    far = np.array([0.1, st.ON_CABLE_M + 0.01, 0.0])
    assert st.slack_between_m(line, far, np.array([0.2, 0.0, 0.0])) is None


class _FakeRouter:
    """Just what :func:`straighten` uses: a look, the TCPs, a reach check, events."""

    def __init__(self, shape: np.ndarray, follower_xyz, leader_xyz, reachable: bool = True,
                 features: RouteFeatures | None = None) -> None:
        self.shape = shape
        self.tcp = {"follower": np.array(follower_xyz, float),
                    "leader": np.array(leader_xyz, float)}
        self.reachable = reachable
        self.params = SimpleNamespace(features=features or RouteFeatures())
        self.state = SimpleNamespace(roles=SimpleNamespace(leader="leader", follower="follower"),
                                     fixture="F1")
        self.events: list[str] = []
        self.draws: list[float] = []
        self.cell = SimpleNamespace(state=self._state)
        self.planner = SimpleNamespace(check_reach=self._check_reach)
        self.motion = SimpleNamespace(held_dz={"leader": 0.0, "follower": 0.0})

    def look(self):
        return self.shape, None

    def _state(self):
        def arm(name):
            T = np.eye(4)
            T[:3, 3] = self.tcp[name]
            return SimpleNamespace(T_board_tcp=T, tcp_position=self.tcp[name].copy())
        return SimpleNamespace(arm=arm)

    def _check_reach(self, arm, poses):
        if not self.reachable:
            raise PlanningError("out of reach")

    def event(self, kind, detail):
        self.events.append(kind)


@pytest.fixture
def draws(monkeypatch):
    """The guarded draw replaced: it draws what it is asked, and the segment is then straight."""
    def draw(router, arm, goal, length_m):
        assert arm == "leader"
        router.draws.append(length_m)
        router.tcp[arm] = router.tcp[arm] + length_m * np.r_[goal.axis_xy, 0.0]
        router.shape = np.c_[np.linspace(-0.1, 0.2, 300), np.zeros(300), np.zeros(300)]
        return length_m
    monkeypatch.setattr(st, "guarded_draw", draw)


def _goal() -> SimpleNamespace:
    return SimpleNamespace(axis_xy=np.array([1.0, 0.0]))


def test_the_leader_draws_out_by_the_excess_less_what_the_stretch_takes(draws) -> None:
    r = 0.05
    router = _FakeRouter(_arc(r), [-r, 0.0, 0.0], [r, 0.0, 0.0])
    st.straighten(router, _goal())
    assert router.events == ["straightened"]
    assert router.draws == [pytest.approx(math.pi * r - 2 * r - st.LEFT_TO_STRETCH_M, abs=1e-4)]


def test_nothing_moves_when_switched_off_out_of_reach_or_nearly_straight(draws) -> None:
    r = 0.05
    off = _FakeRouter(_arc(r), [-r, 0, 0], [r, 0, 0],
                      features=RouteFeatures().without("straighten"))
    far = _FakeRouter(_arc(r), [-r, 0, 0], [r, 0, 0], reachable=False)
    line = np.c_[np.linspace(-0.1, 0.1, 50), np.zeros(50), np.zeros(50)]
    flat = _FakeRouter(line, [-0.08, 0, 0], [0.08, 0, 0])
    for router in (off, far, flat):
        st.straighten(router, _goal())
        assert router.draws == [] and router.events == []
