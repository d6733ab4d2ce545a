"""Entry levelling: the height of S_t's crossing at a clip, and the arms moved by it."""

import types

import numpy as np
import pytest

from core.sim.clip import ClipHandle, ClipParams
from core.tasks.route_params import RouteFeatures
from core.tasks.routing import leveling


def _clip(yaw_rad=0.3, entry=(0.3, 0.2, 0.024)):
    """A clip opening along u = (cos yaw, sin yaw, 0), its seat's axis along z x u."""
    u = np.array([np.cos(yaw_rad), np.sin(yaw_rad), 0.0])
    z = np.array([0.0, 0.0, 1.0])
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = u, np.cross(z, u), z, entry
    return ClipHandle("C", ClipParams(), T, (), ("a", "b"))


def _line(clip, depth_m, height_m, n=41, half_m=0.1):
    """A straight centre line along the clip's axis, ``depth_m`` in front, ``height_m`` up."""
    s = np.linspace(-half_m, half_m, n)[:, None]
    return (clip.entry_world + depth_m * clip.opening_world + height_m * np.array([0, 0, 1.0])
            + s * clip.axis_world)


@pytest.mark.parametrize(("depth_m", "height_m"), [(0.01, -0.004), (0.002, 0.0025),
                                                   (-0.008, -0.001), (0.04, 0.003)])
def test_entry_height_error_is_the_crossings_height(depth_m, height_m):
    clip = _clip()
    assert leveling.entry_height_error(clip, _line(clip, depth_m, height_m)) == pytest.approx(
        height_m, abs=1e-12)


def test_entry_height_error_ignores_crossings_far_off_or_behind_the_wall():
    clip = _clip()
    assert leveling.entry_height_error(clip, _line(clip, 0.08, 0.0)) is None  # far in front
    assert leveling.entry_height_error(clip, _line(clip, -0.03, 0.0)) is None  # behind the wall
    # Not crossing the middle plane at all: a line along the opening direction beside the clip.
    beside = clip.entry_world + 0.05 * clip.axis_world + np.outer(np.linspace(-0.05, 0.05, 11),
                                                                  clip.opening_world)
    assert leveling.entry_height_error(clip, beside) is None


def test_entry_height_error_takes_the_crossing_nearest_the_lip_line():
    clip = _clip()
    near = _line(clip, 0.004, -0.003)
    far = _line(clip, 0.03, 0.005)[::-1]  # back along the axis: a second crossing, further out
    shape = np.vstack([near, far])
    assert leveling.entry_height_error(clip, shape) == pytest.approx(-0.003)


class _FakeRouter:
    """The parts of a Router the levelling reads: a camera whose S_t moves with the arms."""

    def __init__(self, clip, height_m, fail_after=None):
        self.clip = clip
        self.height_m = height_m  # the cable's true offset from the entry
        self.targets = {a: np.eye(4) for a in ("leader", "follower")}
        for T in self.targets.values():
            T[2, 3] = 0.1
        self.looks = 0
        self.fail_after = fail_after
        self.events = []
        self.params = types.SimpleNamespace(features=RouteFeatures())
        self.state = types.SimpleNamespace(fixture="F1")
        self.perceiver = types.SimpleNamespace(stats=types.SimpleNamespace(failures=0))
        router = self

        class _Motion:
            node = ""

            def on_board_z(self):
                return 0.0

            def command(self, arm, T):
                if arm == "leader":  # the cable follows the arms, which move alike
                    router.height_m += T[2, 3] - router.targets[arm][2, 3]
                router.targets[arm] = T

            def idle(self, duration_s):
                del duration_s

        self.motion = _Motion()
        self.cell = types.SimpleNamespace(state=self._state)

    def _state(self):
        arms = {a: types.SimpleNamespace(T_board_target=T) for a, T in self.targets.items()}
        return types.SimpleNamespace(arm=arms.__getitem__)

    def perceive(self):
        self.looks += 1
        if self.fail_after is not None and self.looks > self.fail_after:
            self.perceiver.stats.failures += 1
        return _line(self.clip, 0.01, self.height_m / 2.0)  # a camera off by half the height

    def event(self, kind, detail):
        self.events.append((kind, detail))


def test_levelling_moves_both_arms_toward_the_entry_in_bounded_steps():
    clip = _clip()
    router = _FakeRouter(clip, height_m=-0.02)
    goal = types.SimpleNamespace(clip=clip)
    leveling.level_at_entry(router, goal)
    # Three rounds of at most 6 mm each against a look that reports half the offset.
    assert router.looks == leveling.LEVEL_ROUNDS
    moved = router.targets["leader"][2, 3] - 0.1
    assert moved == pytest.approx(router.targets["follower"][2, 3] - 0.1)
    assert 0.0 < moved <= leveling.LEVEL_ROUNDS * leveling.LEVEL_STEP_MAX_M + 1e-12
    assert [k for k, _ in router.events] == ["levelled"] * leveling.LEVEL_ROUNDS


def test_levelling_stops_within_tolerance_on_a_failed_look_or_when_off():
    clip = _clip()
    goal = types.SimpleNamespace(clip=clip)
    level = _FakeRouter(clip, height_m=0.0015)  # seen at 0.75 mm: within the tolerance
    leveling.level_at_entry(level, goal)
    assert level.looks == 1 and not level.events
    blind = _FakeRouter(clip, height_m=-0.01, fail_after=0)
    leveling.level_at_entry(blind, goal)
    assert blind.looks == 1 and not blind.events
    off = _FakeRouter(clip, height_m=-0.01)
    off.params = types.SimpleNamespace(features=RouteFeatures().without("entry_level"))
    leveling.level_at_entry(off, goal)
    assert off.looks == 0
