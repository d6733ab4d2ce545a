"""Drawing the span behind a fixed clip taut: the leader's draw ends on the estimated pull."""

from types import SimpleNamespace

import numpy as np
import pytest

from core.skills.roles import ArmRoles
from core.tasks.route_params import RouteFeatures
from core.tasks.routing import taut

DT_S = 0.002


class _World:
    """A leader whose TCP follows its target, on a cable with ``slack_m`` to take up.

    Past the slack the cable pulls back along -axis with ``k_N_m`` per metre; the wrench
    estimate carries a constant offset (the hand's model error), which the draw must tare.
    """

    def __init__(self, axis_xy, slack_m, k_N_m=200.0, offset_N=(0.4, -0.3, 1.2)):
        self.axis = np.r_[axis_xy, 0.0] / np.linalg.norm(axis_xy)
        self.slack_m, self.k_N_m = slack_m, k_N_m
        self.offset_N = np.asarray(offset_N)
        self.T = np.eye(4)
        self.T[:3, 3] = (0.3, 0.2, 0.03)
        self.start = self.T[:3, 3].copy()
        self.target = self.T.copy()
        self.fine = []

    def state(self):
        moved_m = float((self.T[:3, 3] - self.start) @ self.axis)
        pull_N = self.k_N_m * max(moved_m - self.slack_m, 0.0)
        wrench = np.r_[self.offset_N - pull_N * self.axis, np.zeros(3)]
        arm = SimpleNamespace(T_board_tcp=self.T.copy(), T_board_target=self.target.copy(),
                              wrench_estimate=wrench)
        return SimpleNamespace(arm=lambda name: arm)

    def moved_m(self):
        return float((self.T[:3, 3] - self.start) @ self.axis)


class _Motion:
    def __init__(self, world, holding=True):
        self.world, self._holding, self.dt_s = world, holding, DT_S

    def holding(self, arm):
        return self._holding

    def command(self, arm, T, twist=None):
        self.world.target = np.array(T)

    def step(self):
        self.world.T = self.world.target.copy()
        return self.world.state()

    def idle(self, duration_s):
        for _ in range(round(duration_s / self.dt_s)):
            self.step()


def _router(world, features=RouteFeatures(), holding=True):
    events = []
    cell = SimpleNamespace(state=world.state, fine_near=world.fine.append)
    router = SimpleNamespace(
        state=SimpleNamespace(roles=ArmRoles("leader", "follower"), fixture="F1"),
        params=SimpleNamespace(features=features), motion=_Motion(world, holding), cell=cell,
        clips=["A0", "clip"], status=lambda text: None,
        event=lambda kind, detail: events.append((kind, detail)))
    return router, events


def _goal(axis_xy):
    return SimpleNamespace(axis_xy=np.asarray(axis_xy, dtype=float), clip="clip")


@pytest.mark.parametrize("slack_m", [0.0, 0.004, 0.012])
def test_the_draw_takes_up_the_slack_and_stops_on_the_pull(slack_m):
    axis = (0.6, -0.8)
    world = _World(axis, slack_m)
    router, events = _router(world)
    taut.draw_taut(router, _goal(axis))
    # Stopped within a tick's travel of where the pull reaches TAUT_PULL_N, along the axis.
    stop_m = slack_m + taut.TAUT_PULL_N / world.k_N_m
    assert world.moved_m() == pytest.approx(stop_m, abs=2 * taut.TAUT_SPEED_M_S * DT_S)
    off_axis = world.T[:3, 3] - world.start - world.moved_m() * world.axis
    assert np.linalg.norm(off_axis) < 1e-12
    assert np.allclose(world.target, world.T)  # the target back at the TCP: no pull remains
    assert events and events[0][0] == "drawn_taut"
    assert world.fine == [(0, 1, 2), None]  # fine at A0 and the clips up to this one, then off


def test_the_draw_is_bounded_when_the_cable_never_pulls():
    world = _World((1.0, 0.0), slack_m=1.0)
    router, _ = _router(world)
    taut.draw_taut(router, _goal((1.0, 0.0)))
    assert world.moved_m() == pytest.approx(taut.TAUT_MAX_M, abs=taut.TAUT_SPEED_M_S * DT_S)


@pytest.mark.parametrize(("features", "holding"), [
    (RouteFeatures().without("draw_taut"), True), (RouteFeatures(), False)])
def test_no_draw_when_switched_off_or_the_leader_holds_nothing(features, holding):
    world = _World((1.0, 0.0), slack_m=0.0)
    router, events = _router(world, features, holding)
    taut.draw_taut(router, _goal((1.0, 0.0)))
    assert world.moved_m() == 0.0 and not events and not world.fine
