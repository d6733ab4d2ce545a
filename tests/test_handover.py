"""Handover geometry with known answers: where a head is laid down and where it is picked up."""

from __future__ import annotations

import numpy as np
import pytest

from core.errors import ParameterError
from core.sim.scene import BoardParams
from core.tasks.handover import (
    HEAD_MARGIN_M,
    LAY_DOWN_EDGE_M,
    LAY_MIN_M,
    LAY_SLACK_M,
    PICK_UP_INSET_M,
    PICK_UP_STEP_M,
    head_grasp_index,
    head_grasp_indices,
    held_reach,
    lay_down_point,
)

BOARD = BoardParams()  # 0.7 m x 0.4 m


def _line(through, direction, before: float, after: float) -> np.ndarray:
    """A straight S_t (N, 3) at z = 0 through ``through`` along ``direction``, 5 mm steps:
    ``before`` of it toward the tail, ``after`` toward the head, in [m]."""
    s = np.arange(-before, after + 1e-9, 0.005)
    return np.c_[np.asarray(through) + s[:, None] * np.asarray(direction), np.zeros(len(s))]


def test_head_is_laid_straight_out_of_the_support_toward_the_next_clip():
    # The axis given backwards is turned toward the goal; the full reach fits.
    point, along = lay_down_point([0.2, 0.2], [-1.0, 0.0], [0.4, 0.25], np.zeros((0, 2)),
                                  board=BOARD, reach_m=0.14)
    np.testing.assert_allclose(point, [0.34, 0.2])
    np.testing.assert_allclose(along, [1.0, 0.0])


def test_lay_down_shortens_for_the_board_edge_then_gives_up_midway():
    # Reaches 0.14, 0.1167, 0.0933, 0.07 m: from x = 0.55 the first ends past the edge's
    # margin (0.69 > 0.67 m), the second fits.
    point, _ = lay_down_point([0.55, 0.2], [1.0, 0.0], [0.6, 0.1], np.zeros((0, 2)),
                              board=BOARD, reach_m=0.14)
    assert point[0] == pytest.approx(0.55 + 0.14 * 5 / 6)
    assert point[0] <= BOARD.length - LAY_DOWN_EDGE_M
    # From x = 0.63, with the goal on the +x side, nothing along the axis fits: midway.
    point, along = lay_down_point([0.63, 0.2], [1.0, 0.0], [0.66, 0.1], np.zeros((0, 2)),
                                  board=BOARD, reach_m=0.14)
    np.testing.assert_allclose(point, [0.645, 0.15])
    np.testing.assert_allclose(along, np.array([0.03, -0.1]) / np.hypot(0.03, 0.1))


def test_held_reach_is_the_cable_held_from_the_support_less_the_slack():
    # S_t leaves the support at (0.1, 0.2) along +x for 0.1 m, then turns up +y for 0.2 m;
    # the hand holds it 0.15 m up the turn: 0.25 m of cable from the support.
    run = _line([0.1, 0.2], [1.0, 0.0], 0.05, 0.1)
    rise = _line([0.2, 0.2], [0.0, 1.0], 0.0, 0.2)[1:]
    observed = np.r_[run, rise]
    reach = held_reach(observed, [0.1, 0.2], [0.2, 0.35])
    assert reach == pytest.approx(0.25 - LAY_SLACK_M, abs=1e-9)
    # A hand next to the support holds almost nothing: the shortest lay.
    assert held_reach(observed, [0.1, 0.2], [0.11, 0.2]) == LAY_MIN_M
    with pytest.raises(ParameterError, match="polyline"):
        held_reach(np.zeros(4), [0.1, 0.2], [0.2, 0.35])


def test_lay_down_keeps_the_laid_line_clear_of_other_clips():
    # Reaches 0.4, 0.333, 0.267, 0.2 m from x = 0.1 past a clip 2.5 cm beside the axis at
    # x = 0.4: the full reach's end is 10 cm clear of it but its line passes 2.5 cm from it;
    # the next two end within 7 cm of it; the half reach stops 10 cm short. Without the
    # line's clearance the full reach is taken.
    clip = np.array([[0.4, 0.225]])
    point, _ = lay_down_point([0.1, 0.2], [1.0, 0.0], [0.6, 0.25], clip, board=BOARD,
                              reach_m=0.4, line_clearance_m=0.03)
    np.testing.assert_allclose(point, [0.3, 0.2])
    point, _ = lay_down_point([0.1, 0.2], [1.0, 0.0], [0.6, 0.25], clip, board=BOARD,
                              reach_m=0.4)
    np.testing.assert_allclose(point, [0.5, 0.2])


def test_a_clip_on_the_axis_turns_the_laid_line_toward_the_goal_side():
    # A clip on the axis 0.2 m out: the axis's line runs through it; turned 10 deg toward
    # the goal (on the +y side) the line passes it 3.5 cm off and ends 10.8 cm from it.
    clip = np.array([[0.3, 0.2]])
    point, along = lay_down_point([0.1, 0.2], [1.0, 0.0], [0.5, 0.3], clip, board=BOARD,
                                  reach_m=0.3, line_clearance_m=0.03,
                                  turns_rad=(np.deg2rad(10.0),))
    turned = np.array([np.cos(np.deg2rad(10.0)), np.sin(np.deg2rad(10.0))])
    np.testing.assert_allclose(along, turned)
    np.testing.assert_allclose(point, np.array([0.1, 0.2]) + 0.3 * turned)
    # With the goal on the -y side the line turns the other way.
    _, along = lay_down_point([0.1, 0.2], [1.0, 0.0], [0.5, 0.1], clip, board=BOARD,
                              reach_m=0.3, line_clearance_m=0.03,
                              turns_rad=(np.deg2rad(10.0),))
    np.testing.assert_allclose(along, turned * [1.0, -1.0])


def test_lay_down_keeps_clear_of_other_clips():
    # A clip at the full reach: 0.1167 and 0.0933 m end within 7 cm of it, 0.07 m does not.
    point, _ = lay_down_point([0.2, 0.2], [1.0, 0.0], [0.4, 0.25], np.array([[0.34, 0.2]]),
                              board=BOARD, reach_m=0.14)
    assert point[0] == pytest.approx(0.2 + 0.14 * 0.5)
    with pytest.raises(ParameterError, match="non-zero axis"):
        lay_down_point([0.2, 0.2], [0.0, 0.0], [0.4, 0.25], [], board=BOARD, reach_m=0.14)


def test_a_head_on_the_board_is_picked_up_a_margin_from_its_end():
    shape = _line([0.3, 0.2], [0.0, 1.0], 0.2, 0.1)  # head end at y = 0.3
    assert shape[head_grasp_index(shape, BOARD), 1] == pytest.approx(0.3 - HEAD_MARGIN_M)


def test_a_head_off_the_board_is_picked_up_at_its_last_point_on_the_board():
    # Sprang 2 cm past the far edge: taken at the margin inside it instead (one 5 mm step).
    off = _line([0.3, BOARD.width], [0.0, 1.0], 0.3, 0.02)
    assert off[head_grasp_index(off, BOARD), 1] == pytest.approx(
        BOARD.width - LAY_DOWN_EDGE_M, abs=0.0051)
    # 9 cm past it (drawn_wave's head after F2): still taken on the board.
    over = _line([0.3, BOARD.width], [0.0, 1.0], 0.3, 0.09)
    assert over[head_grasp_index(over, BOARD), 1] == pytest.approx(
        BOARD.width - LAY_DOWN_EDGE_M, abs=0.0051)
    # 15 cm past it, beyond the inset: the margin's point all the same.
    far = _line([0.3, BOARD.width], [0.0, 1.0], 0.3, 0.15)
    assert far[head_grasp_index(far, BOARD), 1] == pytest.approx(
        BOARD.width + 0.15 - HEAD_MARGIN_M)
    with pytest.raises(ParameterError, match="polyline"):
        head_grasp_index(np.zeros((2, 3)), BOARD)


def test_further_pick_up_points_step_in_along_the_cable_on_the_board():
    shape = _line([0.3, 0.2], [0.0, 1.0], 0.3, 0.1)  # head end at y = 0.3, 5 mm steps
    ys = shape[list(head_grasp_indices(shape, BOARD)), 1]
    # The margin's point first, then every 2 cm further in, up to the inset from the end.
    expected = 0.3 - HEAD_MARGIN_M - PICK_UP_STEP_M * np.arange(len(ys))
    np.testing.assert_allclose(ys, expected, atol=1e-9)
    assert 0.3 - ys[-1] <= HEAD_MARGIN_M + PICK_UP_INSET_M + 1e-9
    assert 0.3 - ys[-1] >= HEAD_MARGIN_M + PICK_UP_INSET_M - PICK_UP_STEP_M - 1e-9
    # A head 2 cm over the far edge: only points inside the board's margin.
    off = _line([0.3, BOARD.width], [0.0, 1.0], 0.3, 0.02)
    assert np.all(off[list(head_grasp_indices(off, BOARD)), 1] <= BOARD.width - LAY_DOWN_EDGE_M
                  + 1e-9)


def test_a_pick_up_that_missed_moves_further_in_and_keeps_all_when_every_point_missed():
    from core.tasks.routing.exchange import untried  # noqa: PLC0415  (the routing package)

    shape = _line([0.3, 0.2], [0.0, 1.0], 0.3, 0.1)
    candidates = head_grasp_indices(shape, BOARD)
    assert untried(shape, candidates, ()) == candidates
    first = tuple(shape[candidates[0], :2])
    assert untried(shape, candidates, (first,)) == candidates[1:]
    # A miss 1 cm from a point rules it out: 1 cm toward the head only the first, 1 cm in
    # from it the first two (each 1 cm away).
    assert untried(shape, candidates, ((first[0], first[1] + 0.01),)) == candidates[1:]
    assert untried(shape, candidates, ((first[0], first[1] - 0.01),)) == candidates[2:]
    every = tuple(tuple(shape[k, :2]) for k in candidates)
    assert untried(shape, candidates, every) == candidates
