"""Drawing the span behind a fixed clip taut: the bow seen on S_t, the draw, its guards."""

from types import SimpleNamespace

import numpy as np
import pytest

from core.skills.roles import ArmRoles
from core.tasks.route_params import RouteFeatures
from core.tasks.routing import taut

DT_S = 0.002
CHORD_M = 0.2


def _arc(chord_m, bow_m, n=81):
    """A parabola from (0, 0) to (chord_m, 0) with sagitta ``bow_m``, and its length."""
    x = np.linspace(0.0, chord_m, n)
    y = 4.0 * bow_m * x * (chord_m - x) / chord_m**2
    xy = np.column_stack([x, y])
    return xy, float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum())


@pytest.mark.parametrize("bow_m", [0.0, 0.003, 0.01, 0.02])
def test_span_bow_and_excess_length_of_a_shallow_arc(bow_m):
    xy, length_m = _arc(CHORD_M, bow_m)
    # Tail and head beyond the holds do not count: only the span between them.
    shape = np.vstack([[-0.05, 0.03], xy, [0.25, -0.04]])
    bow, chord = taut.span_bow(shape, (0.0, 0.0), (CHORD_M, 0.0))
    assert bow == pytest.approx(bow_m, abs=1e-4)
    assert chord == pytest.approx(CHORD_M)
    assert taut.excess_length_m(bow, chord) == pytest.approx(length_m - CHORD_M, rel=0.03,
                                                             abs=1e-6)


class _World:
    """A leader whose TCP follows its target, drawing ``excess_m`` out of a bowed span.

    The camera sees the span's bow for the excess still in it; once the excess is out, the
    cable pulls back along -axis with ``k_N_m`` per metre. The wrench estimate carries a
    constant offset (the hand's model error), which the draw must tare.
    """

    def __init__(self, axis_xy, excess_m, *, k_N_m=200.0, offset_N=(0.4, -0.3, 1.2),
                 fail_looks=False, seen_excess_m=None):
        self.axis = np.r_[axis_xy, 0.0] / np.linalg.norm(axis_xy)
        self.excess_m, self.k_N_m, self.fail_looks = excess_m, k_N_m, fail_looks
        self.seen_excess_m = seen_excess_m  # a camera that always sees this excess
        self.offset_N = np.asarray(offset_N)
        self.T = np.eye(4)
        self.T[:3, 3] = (0.3, 0.2, 0.03)
        self.start = self.T[:3, 3].copy()
        self.target = self.T.copy()
        self.fine, self.looks = [], 0

    def moved_m(self):
        return float((self.T[:3, 3] - self.start) @ self.axis)

    def state(self):
        pull_N = self.k_N_m * max(self.moved_m() - self.excess_m, 0.0)
        wrench = np.r_[self.offset_N - pull_N * self.axis, np.zeros(3)]
        arm = SimpleNamespace(T_board_tcp=self.T.copy(), T_board_target=self.target.copy(),
                              wrench_estimate=wrench)
        return SimpleNamespace(arm=lambda name: arm)

    def look(self):
        self.looks += 1
        left_m = max(self.excess_m - self.moved_m(), 0.0)
        if self.seen_excess_m is not None:
            left_m = self.seen_excess_m
        xy, _ = _arc(CHORD_M, np.sqrt(3.0 * CHORD_M * left_m / 8.0))
        shape = np.column_stack([xy, np.zeros(len(xy))])
        return shape, ("an arm hides the cable" if self.fail_looks else None)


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


def _run(world, features=RouteFeatures().with_("draw_taut"), holding=True):
    events = []
    router = SimpleNamespace(
        state=SimpleNamespace(roles=ArmRoles("leader", "follower"), fixture="F1"),
        params=SimpleNamespace(features=features), motion=_Motion(world, holding),
        cell=SimpleNamespace(state=world.state, fine_near=world.fine.append),
        look=world.look, status=lambda text: None,
        event=lambda kind, detail: events.append((kind, detail)))
    goal = SimpleNamespace(axis_xy=world.axis[:2].copy(), previous_xy=np.zeros(2),
                           clip=SimpleNamespace(hold_world=np.array([CHORD_M, 0.0, 0.02])))
    router.clips = [goal.clip]  # the router's only clip: scene index 1 (A0 is 0)
    taut.draw_taut(router, goal)
    return events


@pytest.mark.parametrize("excess_m", [0.002, 0.006, 0.015])
def test_the_draw_takes_out_the_seen_excess_along_the_axis(excess_m):
    world = _World((0.6, -0.8), excess_m)
    events = _run(world)
    left_m = max(excess_m - world.moved_m(), 0.0)
    assert np.sqrt(3.0 * CHORD_M * left_m / 8.0) <= taut.TAUT_BOW_M  # the span now taut
    assert world.moved_m() <= excess_m + 2 * taut.TAUT_SPEED_M_S * DT_S  # never past it
    off_axis = world.T[:3, 3] - world.start - world.moved_m() * world.axis
    assert np.linalg.norm(off_axis) < 1e-12
    assert np.allclose(world.target, world.T)  # the target back at the TCP: no pull remains
    assert [k for k, _ in events] == ["drawn_taut"]
    # Fine physics at A0 and the clip while each draw runs, coarse again after it.
    assert world.fine and world.fine[::2] == [(0, 1)] * (len(world.fine) // 2)
    assert world.fine[1::2] == [None] * (len(world.fine) // 2)


def test_a_taut_span_is_not_drawn():
    world = _World((1.0, 0.0), excess_m=0.0)
    _run(world)
    assert world.moved_m() == 0.0 and world.looks == 1


def test_the_pull_guard_ends_a_draw_on_a_span_that_is_caught():
    # The camera sees the bow of 10 mm of excess, but the cable is caught: it pulls back from
    # the first millimetre, so each round's draw ends on the guard.
    world = _World((1.0, 0.0), excess_m=0.0, seen_excess_m=0.01)
    _run(world)
    per_draw_m = taut.TAUT_GUARD_N / world.k_N_m
    assert world.moved_m() <= taut.TAUT_ROUNDS * (per_draw_m + 2 * taut.TAUT_SPEED_M_S * DT_S)
    assert world.looks == taut.TAUT_ROUNDS


@pytest.mark.parametrize(("features", "holding", "fail_looks"), [
    (RouteFeatures(), True, False), (RouteFeatures().with_("draw_taut"), False, False),
    (RouteFeatures().with_("draw_taut"), True, True)])
def test_no_draw_when_off_holding_nothing_or_the_look_fails(features, holding, fail_looks):
    world = _World((1.0, 0.0), excess_m=0.01, fail_looks=fail_looks)
    _run(world, features, holding)
    assert world.moved_m() == 0.0 and not world.fine


class _Blocked(_World):
    """A leader that meets an obstacle beside the axis: a sideways push, no pull along it."""

    def __init__(self, axis_xy, k_side_N_m):
        super().__init__(axis_xy, excess_m=1.0)
        self.k_side_N_m = k_side_N_m

    def state(self):
        state = super().state()
        arm = state.arm("leader")
        side = np.r_[-self.axis[1], self.axis[0], 0.0]
        arm.wrench_estimate = arm.wrench_estimate + np.r_[
            self.k_side_N_m * self.moved_m() * side, np.zeros(3)]
        return SimpleNamespace(arm=lambda name: arm)


def test_a_sideways_force_ends_a_draw_that_feels_no_pull():
    world = _Blocked((1.0, 0.0), k_side_N_m=500.0)
    router = SimpleNamespace(
        motion=_Motion(world), cell=SimpleNamespace(state=world.state, fine_near=world.fine.append),
        clips=[None])
    goal = SimpleNamespace(axis_xy=np.array([1.0, 0.0]), clip=None)
    drawn_m = taut.guarded_draw(router, "leader", goal, 0.1)
    # No pull along the axis ever rises; the change of the force in any direction stops it.
    expected_m = taut.BLOCKED_N / world.k_side_N_m
    assert drawn_m == pytest.approx(expected_m, abs=2 * taut.TAUT_SPEED_M_S * DT_S)
    assert drawn_m < 0.1
