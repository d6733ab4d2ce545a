"""The carried S_t of a failed look: the last estimate moved with the grasp (known answers)."""

import numpy as np
import pytest

from core.errors import PerceptionError
from core.tasks.routing.paths import bridge_to, carry_with_grasp


def _line(a, b, n=21):
    t = np.linspace(0.0, 1.0, n)[:, None]
    return np.asarray(a, float) + t * (np.asarray(b, float) - np.asarray(a, float))


def test_a_straight_span_turns_about_the_support_with_the_head():
    # Held by a clip at (0.1, 0) after a clipped piece from the origin; the head at (0.3, 0)
    # is carried a quarter turn about the clip to (0.1, 0.2).
    held = _line([0.0, 0.0, 0.03], [0.1, 0.0, 0.03], 11)
    span = _line([0.1, 0.0, 0.03], [0.3, 0.0, 0.03], 21)[1:]
    path = np.vstack([held, span])
    out = carry_with_grasp(path, [0.1, 0.0, 0.03], [0.3, 0.0, 0.0], [0.1, 0.2, 0.0])
    np.testing.assert_allclose(out[:11], held)  # the clipped piece stays
    np.testing.assert_allclose(out[11:, 0], 0.1, atol=1e-12)
    np.testing.assert_allclose(out[11:, 1], span[:, 0] - 0.1, atol=1e-12)
    np.testing.assert_allclose(out[:, 2], 0.03)  # heights kept
    np.testing.assert_allclose(out[-1, :2], [0.1, 0.2], atol=1e-12)


def test_a_bent_span_keeps_its_shape_scaled_to_the_new_head():
    s = np.array([0.0, 0.0, 0.02])
    bulge = np.array([[0.0, 0.0, 0.02], [0.05, 0.02, 0.02], [0.1, 0.0, 0.02]])
    out = carry_with_grasp(bulge, s, [0.1, 0.0, 0.0], [0.2, 0.0, 0.0])
    # Pulled twice as far out: the bulge scales about the support.
    np.testing.assert_allclose(out, [[0.0, 0.0, 0.02], [0.1, 0.04, 0.02], [0.2, 0.0, 0.02]])
    # Distances from the support scale by |b| / |a|; angles between points are kept.
    ratio = np.linalg.norm(out[1:, :2], axis=1) / np.linalg.norm(bulge[1:, :2], axis=1)
    np.testing.assert_allclose(ratio, 2.0)


@pytest.mark.parametrize("head_to", [[0.3, 0.0, 0.0], [0.25, 0.05, 0.0]])
def test_no_move_is_the_identity_and_a_move_then_back_restores_the_path(head_to):
    path = np.vstack([_line([0, 0, 0.03], [0.1, 0, 0.03], 6), _line([0.12, 0.01, 0.03],
                                                                      [0.3, 0.0, 0.03], 10)])
    s, a = np.array([0.1, 0.0, 0.03]), np.array([0.3, 0.0, 0.0])
    np.testing.assert_allclose(carry_with_grasp(path, s, a, a), path, atol=1e-12)
    there = carry_with_grasp(path, s, a, head_to)
    np.testing.assert_allclose(carry_with_grasp(there, s, head_to, a), path, atol=1e-12)


def test_a_head_at_the_support_gives_no_lever_and_leaves_the_path():
    path = _line([0.0, 0.0, 0.03], [0.2, 0.0, 0.03])
    out = carry_with_grasp(path, [0.2, 0.0, 0.03], [0.205, 0.0, 0.0], [0.1, 0.3, 0.0])
    np.testing.assert_array_equal(out, path)


def test_the_carried_path_ends_at_the_head_after_the_bridge():
    path = _line([0.0, 0.0, 0.03], [0.2, 0.0, 0.03])
    carried = carry_with_grasp(path, [0.0, 0.0, 0.03], [0.2, 0.0, 0.0], [0.0, 0.25, 0.0])
    bridged = bridge_to(carried, np.array([0.0, 0.25, 0.0]), 0.01)
    np.testing.assert_allclose(bridged[-1, :2], [0.0, 0.25], atol=1e-12)
    assert np.all(np.linalg.norm(np.diff(bridged, axis=0), axis=1) <= 0.0125 + 1e-9)


class _BlindTracker:
    """A tracker whose looks all fail after ``seen`` successes (the arm hides the cable)."""

    class params:  # noqa: N801 - stands in for TrackerParams
        step_m = 0.01

    def __init__(self, seen):
        self.seen = list(seen)

    def observe(self, rgb, **_):
        if not self.seen:
            raise PerceptionError("no cable in view: 0 cable-coloured pixels")

        class _Obs:
            points_board = self.seen.pop(0)[::-1]
            observed = np.ones(len(points_board), dtype=bool)

        return _Obs()


@pytest.mark.parametrize("carry", [True, False])
def test_a_failed_look_carries_the_last_estimate_moved_with_the_grasp(monkeypatch, carry):
    import core.tasks.routing.perceiver as perceiver_module
    from core.tasks.routing.perceiver import Perceiver

    monkeypatch.setattr(perceiver_module, "render_rgbd",
                        lambda *a: type("F", (), {"rgb": None, "depth_m": None})())
    cell = type("Cell", (), {"data": None})()
    perceiver = Perceiver(cell=cell, scene=None, entry_height_m=0.03, use_perception=True,
                          kinematic_carry=carry)
    monkeypatch.setattr(perceiver, "board_region", lambda: None)
    seen = _line([0.0, 0.0, 0.03], [0.2, 0.0, 0.03])
    perceiver._tracker, perceiver._renderer = _BlindTracker([seen]), object()
    supports = np.array([[0.0, 0.0, 0.03]])
    first, failure = perceiver.look(np.array([0.2, 0.0, 0.1]), True, supports)
    assert failure is None and perceiver.observed.shape == (len(first),)
    assert perceiver.observed.all()  # the seen path ends at the head: no bridge
    np.testing.assert_allclose(first[-1, :2], [0.2, 0.0])
    # The leader carries the head a quarter turn about the support; the camera sees nothing.
    carried, failure = perceiver.look(np.array([0.0, 0.2, 0.1]), True, supports)
    assert failure is not None and perceiver.stats.carried == 1
    assert perceiver.observed.shape == (len(carried),) and not perceiver.observed.any()
    np.testing.assert_allclose(carried[-1, :2], [0.0, 0.2], atol=1e-9)
    middle = carried[np.argmin(np.abs(np.linalg.norm(carried[:, :2], axis=1) - 0.1))]
    if carry:  # the span turned with the grasp: its middle lies on the new chord
        np.testing.assert_allclose(middle[:2], [0.0, 0.1], atol=1e-9)
    else:  # the old path where it lay, bridged to the head
        np.testing.assert_allclose(middle[:2], [0.1, 0.0], atol=1e-9)


def test_the_kinematic_estimate_sags_each_span_by_the_beam_law():
    from core.planning.sag import BeamSag
    from core.tasks.routing.perceiver import kinematic_estimate

    beam = BeamSag(0.03, 6e-4)
    supports = np.array([[0.0, 0.0, 0.03], [0.1, 0.0, 0.03]])
    head = np.array([0.3, 0.0, 0.03])
    taut = kinematic_estimate(supports, head, 0.005)
    np.testing.assert_allclose(taut[:, 2], 0.03)  # no model: taut chords
    out = kinematic_estimate(supports, head, 0.005, beam)
    np.testing.assert_allclose(out[:, :2], taut[:, :2])  # straight in plan
    for a, b in ((0.0, 0.1), (0.1, 0.3)):  # each span's middle sags by its own length's sag
        middle = out[np.argmin(np.abs(out[:, 0] - (a + b) / 2))]
        assert 0.03 - middle[2] == pytest.approx(float(beam.sag(b - a)), rel=1e-9)
        for end in (a, b):  # clamped: no sag at the supports
            assert out[np.argmin(np.abs(out[:, 0] - end)), 2] == pytest.approx(0.03)
    floored = kinematic_estimate(supports[:1], np.array([0.6, 0.0, 0.03]), 0.005, beam, 0.002)
    assert floored[:, 2].min() == pytest.approx(0.002)  # a long span lies on the board


def test_the_bridge_to_the_head_is_marked_unseen(monkeypatch):
    import core.tasks.routing.perceiver as perceiver_module
    from core.tasks.routing.perceiver import Perceiver

    monkeypatch.setattr(perceiver_module, "render_rgbd",
                        lambda *a: type("F", (), {"rgb": None, "depth_m": None})())
    perceiver = Perceiver(cell=type("Cell", (), {"data": None})(), scene=None,
                          entry_height_m=0.03, use_perception=True)
    monkeypatch.setattr(perceiver, "board_region", lambda: None)
    seen = _line([0.0, 0.0, 0.03], [0.2, 0.0, 0.03])
    perceiver._tracker, perceiver._renderer = _BlindTracker([seen]), object()
    shape, failure = perceiver.look(np.array([0.3, 0.0, 0.1]), True, seen[:1])
    assert failure is None
    bridged = shape[:, 0] > 0.2 + 1e-9  # past the seen end, on the chord to the head
    assert bridged.sum() >= 5
    np.testing.assert_array_equal(perceiver.observed, ~bridged)
