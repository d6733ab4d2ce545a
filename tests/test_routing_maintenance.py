"""``reseat``: fixtures behind seen out of their seats are un-believed and routed again."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from core.sim.clip import ClipHandle, ClipParams
from core.tasks.route_features import RouteFeatures
from core.tasks.routing import fixing, fixture_loop, maintenance
from core.tasks.routing.router import Router, RouteState
from core.tasks.routing.task_planner import SeenOutOfSeat


def _clip(name: str, x_m: float) -> ClipHandle:
    """A clip at (x_m, 0.2) opening along -y, its seat's axis along +x."""
    u, z = np.array([0.0, -1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = u, np.cross(z, u), z, (x_m, 0.2, 0.024)
    return ClipHandle(name, ClipParams(), T, (), ("a", "b"))


CLIPS = (_clip("F1", 0.2), _clip("F2", 0.4), _clip("F3", 0.6))


def _cable(depths_m: tuple[float, ...]) -> np.ndarray:
    """S_t along +x at y = 0.2 - depth past each clip (a depth > 0 lies in front of a mouth).

    Between the clips the line runs through the given depths, so each clip's middle plane is
    crossed at its own depth; negative depths lie behind the lips, in the seat.
    """
    x = np.linspace(0.0, 0.8, 801)
    y = 0.2 - np.interp(x, [0.0, 0.2, 0.4, 0.6, 0.8], [depths_m[0], *depths_m, depths_m[-1]])
    return np.c_[x, y, np.full_like(x, 0.024)]


class _FakeRouter:
    """What :func:`maintenance.check_behind` uses: features, fixtures, clips, state, a look."""

    def __init__(self, shape: np.ndarray, *, believed=("F1", "F2"), failure=None,
                 reseat: bool = True) -> None:
        self.params = SimpleNamespace(features=RouteFeatures(reseat=reseat))
        self.route_fixtures = tuple(SimpleNamespace(id=c.name) for c in CLIPS)
        self.clips = CLIPS
        self.state = RouteState(believed=frozenset(believed))
        self.shape, self.failure, self.looks = shape, failure, 0
        self.events: list[tuple[str, str]] = []

    def look(self):
        self.looks += 1
        return self.shape, self.failure

    def event(self, kind: str, detail: str) -> None:
        self.events.append((kind, detail))


SEATED = -ClipParams().hold_depth_m


def test_a_fixture_seen_in_front_of_its_mouth_is_unbelieved_and_routed_again():
    router = _FakeRouter(_cable((SEATED, 0.01, 0.0)))
    with pytest.raises(SeenOutOfSeat) as exc:
        maintenance.check_behind(router, 2)
    assert exc.value.index == 1
    assert router.state.believed == {"F1"} and router.state.reseated == {"F2"}
    assert router.events[0][0] == "unseated" and "F2" in router.events[0][1]


def test_seated_fixtures_a_failed_look_and_the_switch_off_change_nothing():
    seated = _FakeRouter(_cable((SEATED, SEATED, 0.0)))
    maintenance.check_behind(seated, 2)
    assert seated.state.believed == {"F1", "F2"} and seated.looks == 1
    # A carried estimate runs through the believed supports by construction: never used.
    carried = _FakeRouter(_cable((0.01, 0.01, 0.0)), failure="an arm hides the cable")
    maintenance.check_behind(carried, 2)
    assert carried.state.believed == {"F1", "F2"} and not carried.events
    off = _FakeRouter(_cable((0.01, 0.01, 0.0)), reseat=False)
    maintenance.check_behind(off, 2)
    assert off.looks == 0


def test_only_believed_fixtures_behind_and_not_yet_routed_again_are_checked():
    out = _cable((0.01, 0.01, 0.01))
    ahead = _FakeRouter(out)
    maintenance.check_behind(ahead, 0)  # nothing behind F1
    assert ahead.looks == 0
    once = _FakeRouter(out, believed=("F1",))
    once.state = RouteState(believed=frozenset({"F1"}), reseated=frozenset({"F1"}))
    maintenance.check_behind(once, 2)  # F1 was routed again already; F2 is not believed
    assert once.looks == 0 and once.state.believed == {"F1"}


def test_the_router_routes_a_lost_fixture_again_then_comes_back(monkeypatch):
    # Fixture 2 finds fixture 0 out of its seat once; fixture 0 is routed, then 2 again.
    answers = {2: [0, None], 0: [None]}
    calls: list[int] = []

    def route_fixture(router, index, fixture):
        calls.append(index)
        return answers[index].pop(0)

    monkeypatch.setattr(fixture_loop, "route_fixture", route_fixture)
    router = SimpleNamespace(route_fixtures=(0, 1, 2))
    router.route_at = lambda i: Router.route_at(router, i)
    router.route_at(2)
    assert calls == [2, 0, 2]


class _ReleasingRouter:
    """What :func:`fixing.release_tension` uses: the follower's gripper, moves, the cell."""

    def __init__(self, fine_hold: bool) -> None:
        self.params = SimpleNamespace(features=RouteFeatures(fine_hold=fine_hold))
        self.calls: list[object] = []
        gripper = SimpleNamespace(width_m=0.0)
        self.cell = SimpleNamespace(
            state=lambda: SimpleNamespace(arm=lambda _: SimpleNamespace(gripper=gripper)),
            fine_near=self.calls.append)
        self.motion = SimpleNamespace(
            grasp=SimpleNamespace(params=SimpleNamespace(open_width_m=0.08)),
            open=lambda arm: self.calls.append(("open", arm)),
            lift=lambda arm, dz: self.calls.append(("lift", arm, dz)))


@pytest.mark.parametrize("fine_hold", [False, True])
def test_the_physics_goes_coarse_after_the_release_unless_fine_hold(fine_hold):
    router = _ReleasingRouter(fine_hold)
    fixing.release_tension(router, "follower")
    assert router.calls[:2] == [("open", "follower"), ("lift", "follower", 0.05)]
    assert (None in router.calls) is not fine_hold
