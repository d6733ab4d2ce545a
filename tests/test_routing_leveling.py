"""Entry levelling: the height of S_t's crossing at a clip, and the arms moved by it."""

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


@pytest.mark.parametrize(("depth_m", "height_m"), [(0.01, -0.004), (0.0025, 0.0025),
                                                   (0.003, -0.001), (0.04, 0.003)])
def test_entry_height_error_is_the_crossings_height(depth_m, height_m):
    clip = _clip()
    assert leveling.entry_height_error(clip, _line(clip, depth_m, height_m)) == pytest.approx(
        height_m, abs=1e-12)


def test_entry_height_error_ignores_crossings_far_off_at_the_lips_or_behind_them():
    clip = _clip()
    assert leveling.entry_height_error(clip, _line(clip, 0.08, 0.0)) is None  # far in front
    assert leveling.entry_height_error(clip, _line(clip, -0.008, 0.0)) is None  # in the seat
    assert leveling.entry_height_error(clip, _line(clip, 0.001, 0.0)) is None  # at the lips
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


class _Plant:
    """Records the plant offsets the levelling makes."""

    def __init__(self):
        self.z_m = 0.0

    def offset(self, delta_world):
        assert delta_world[0] == delta_world[1] == 0.0
        self.z_m += float(delta_world[2])


def _look(clip, true_height_m):
    """A camera that sees the crossing at half its true height, 10 mm in front of the mouth."""
    return _line(clip, 0.01, true_height_m / 2.0)


def test_levelling_moves_the_targets_toward_the_entry_in_bounded_steps():
    clip = _clip()
    plant = _Plant()
    leveller = leveling.EntryLeveller(clip, plant)
    height_m, t_s, steps = -0.02, 0.0, []
    while leveller.due(t_s):
        step = leveller.level(t_s, _look(clip, height_m + plant.z_m))
        steps.append(step)
        t_s += leveling.LEVEL_PERIOD_S
    assert len(steps) == leveling.LEVEL_LOOKS
    assert all(0.0 < s <= leveling.LEVEL_STEP_MAX_M for s in steps)
    assert plant.z_m == pytest.approx(sum(steps))
    assert leveller.last_error_m < 0.0  # still low, the steps bounded


def test_levelling_waits_its_period_and_stops_within_tolerance():
    clip = _clip()
    plant = _Plant()
    leveller = leveling.EntryLeveller(clip, plant)
    assert leveller.due(1.0)
    assert leveller.level(1.0, _look(clip, -0.004)) == pytest.approx(0.002)
    assert not leveller.due(1.0 + leveling.LEVEL_PERIOD_S / 2)
    assert leveller.due(1.0 + leveling.LEVEL_PERIOD_S)
    # Seen within the tolerance: no move, and no more looks.
    assert leveller.level(1.3, _look(clip, 0.0015)) is None
    assert leveller.done and not leveller.due(5.0)
    assert plant.z_m == pytest.approx(0.002)


def test_a_failed_look_moves_nothing_and_counts():
    clip = _clip()
    plant = _Plant()
    leveller = leveling.EntryLeveller(clip, plant)
    assert leveller.level(0.0, None) is None
    assert leveller.looks == 1 and not leveller.done and plant.z_m == 0.0


def test_the_switch_is_on_by_default_and_named():
    assert RouteFeatures().entry_level and "entry_level" in RouteFeatures.names()
    assert not RouteFeatures().without("entry_level").entry_level


def _bridged_look(clip, true_height_m, bridge_depth_m=-0.025):
    """S_t seen 10 mm in front at ``true_height_m`` but its middle a straight bridge.

    The points within 30 mm of the clip's plane are replaced by a chord ``bridge_depth_m`` in
    front of the lip line (behind it if negative) at the entry height, as the tracker draws
    across the arms' occlusion; they are marked unseen.
    """
    line = _line(clip, 0.01, true_height_m)
    along = (line - clip.entry_world) @ clip.axis_world
    hidden = np.abs(along) < 0.03
    line[hidden] = (clip.entry_world + bridge_depth_m * clip.opening_world
                    + along[hidden, None] * clip.axis_world)
    return line, ~hidden


def test_entry_height_error_can_take_only_seen_crossings():
    clip = _clip()
    seen_line = _line(clip, 0.01, -0.003)
    assert leveling.entry_height_error(clip, seen_line, np.ones(41, bool)) == pytest.approx(
        -0.003)
    assert leveling.entry_height_error(clip, seen_line, np.zeros(41, bool)) is None
    # A bridge in front of the mouth at the entry height: taken, it reads the cable level.
    line, observed = _bridged_look(clip, -0.003, bridge_depth_m=0.01)
    assert leveling.entry_height_error(clip, line) == pytest.approx(0.0, abs=1e-12)
    assert leveling.entry_height_error(clip, line, observed) is None


@pytest.mark.parametrize("seen_only", [False, True])
def test_an_unseen_crossing_ends_the_levelling_unless_seen_only(seen_only):
    clip = _clip()
    plant = _Plant()
    leveller = leveling.EntryLeveller(clip, plant, seen_only=seen_only)
    line, observed = _bridged_look(clip, -0.004)
    assert leveller.level(0.0, line, observed) is None
    assert leveller.done is not seen_only
    assert leveller.due(leveling.LEVEL_PERIOD_S) is seen_only
    if seen_only:  # the next look sees the crossing 4 mm low: the arms go up a bounded step
        step = leveller.level(leveling.LEVEL_PERIOD_S, _line(clip, 0.01, -0.004),
                              np.ones(41, bool))
        assert step == pytest.approx(leveling.LEVEL_STEP_MAX_M)
        assert plant.z_m == pytest.approx(leveling.LEVEL_STEP_MAX_M)
