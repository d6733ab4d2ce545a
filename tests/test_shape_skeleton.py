"""Tracing binary stroke masks to ordered centre lines."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from scipy.spatial import cKDTree

from core.errors import ParameterError
from core.shape.curve import find_self_intersection
from core.shape.skeleton import TraceParams, stroke_components, trace_stroke

SHIFT = 4  # sub-pixel bits for cv2 drawing


def draw(mask: np.ndarray, curve_px: np.ndarray, thickness: int = 5) -> np.ndarray:
    """Draw a (col, row) polyline into a uint8 mask with sub-pixel precision."""
    fixed = np.round(curve_px * (1 << SHIFT)).astype(np.int32)
    cv2.polylines(mask, [fixed], False, 255, thickness=thickness, shift=SHIFT)
    return mask


def wave(width: int, height: int, n: int = 3000) -> np.ndarray:
    """A smooth curve with three bends spanning most of the image, (col, row) in [px]."""
    t = np.linspace(0.0, 1.0, n)
    return np.column_stack(
        [0.1 * width + 0.8 * width * t, 0.5 * height + 0.25 * height * np.sin(3 * np.pi * t)]
    )


def distances(traced: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    """(max distance traced -> truth, max distance truth -> traced), in [px]."""
    return (
        float(cKDTree(truth).query(traced)[0].max()),
        float(cKDTree(traced).query(truth)[0].max()),
    )


@pytest.mark.parametrize("shape", [(480, 640), (600, 1000)])
def test_drawn_curve_is_traced_back_within_2_px_end_to_end(shape):
    height, width = shape
    truth = wave(width, height)
    trace = trace_stroke(draw(np.zeros(shape, np.uint8), truth) > 0)
    to_truth, to_trace = distances(trace.points, truth)
    assert to_truth < 2.0
    assert to_trace < 2.0  # covers the true curve, ends included
    assert np.linalg.norm(trace.points[0] - truth[0]) < 2.0
    assert np.linalg.norm(trace.points[-1] - truth[-1]) < 2.0
    assert (trace.components, trace.pieces, len(trace.branches), len(trace.loops)) == (1, 1, 0, 0)
    assert 4.0 < trace.width_px < 8.0
    steps = np.linalg.norm(np.diff(trace.points, axis=0), axis=1)
    assert steps.max() < 1.5  # dense and ordered: no jumps along the path


def test_trace_runs_from_the_left_end():
    truth = wave(640, 480)[::-1]  # drawn right to left
    trace = trace_stroke(draw(np.zeros((480, 640), np.uint8), truth) > 0)
    assert trace.points[0, 0] < trace.points[-1, 0]


def test_thick_stroke_with_a_small_hole_is_one_simple_path():
    truth = wave(640, 480)
    mask = draw(np.zeros((480, 640), np.uint8), truth, thickness=15)
    mid = np.round(truth[len(truth) // 3]).astype(int)
    mask[mid[1] - 1 : mid[1] + 2, mid[0] - 1 : mid[0] + 2] = 0  # a pen-skip hole
    trace = trace_stroke(mask > 0)
    assert len(trace.loops) == 0 and len(trace.branches) == 0
    assert max(distances(trace.points, truth)) < 2.5


def test_short_spur_is_dropped_and_long_branch_is_reported():
    truth = np.array([[50.0, 100.0], [350.0, 100.0]])
    mask = draw(np.zeros((200, 400), np.uint8), truth)
    spur = draw(mask.copy(), np.array([[200.0, 100.0], [200.0, 108.0]]), thickness=3)
    trace = trace_stroke(spur > 0)
    assert len(trace.branches) == 0
    assert max(distances(trace.points, np.linspace(truth[0], truth[1], 301))) < 2.0
    branch = draw(mask.copy(), np.array([[200.0, 100.0], [200.0, 170.0]]))
    trace = trace_stroke(branch > 0)
    assert len(trace.branches) == 1
    assert np.allclose(trace.branches[0], [200.0, 100.0], atol=4.0)


def test_stroke_crossing_itself_reports_a_loop():
    # A prolate cycloid: the stroke curls once around and crosses its own path.
    t = np.linspace(0.0, 3.0 * np.pi, 2000)
    curve = np.column_stack([80 + 40 * t - 70 * np.sin(t), 150 - 70 * np.cos(t)])
    crossing = find_self_intersection(curve)
    assert crossing is not None
    trace = trace_stroke(draw(np.zeros((300, 600), np.uint8), curve) > 0)
    assert len(trace.loops) == 1
    # The reported point lies on the loop, which passes through the crossing.
    loop = curve[crossing.i : crossing.j + 2]
    assert cKDTree(loop).query(trace.loops[0])[0] < 3.0


def test_components_are_counted_ignoring_specks():
    mask = np.zeros((300, 600), np.uint8)
    for row in (50, 150, 250):
        draw(mask, np.array([[50.0, row], [500.0, row]]))
    mask[10:12, 560:562] = 255  # specks of 4 px
    mask[290, 590] = 255
    labels, comps = stroke_components(mask > 0, min_area_px=30)
    assert len(comps) == 3
    assert labels.shape == mask.shape
    assert np.all(comps[:-1, 4] >= comps[1:, 4])  # largest first
    trace = trace_stroke(mask > 0)
    assert trace.components == 3 and trace.pieces == 1


def test_empty_mask_gives_an_empty_trace():
    trace = trace_stroke(np.zeros((50, 60), bool))
    assert trace.points.shape == (0, 2) and trace.components == 0


def test_bridging_joins_pieces_across_occlusions():
    truth = wave(640, 480)
    mask = draw(np.zeros((480, 640), np.uint8), truth)
    # Two occluders (robot arms) cut the stroke; a distant unrelated blob must stay out.
    mask[:, 200:225] = 0
    mask[:, 420:440] = 0
    cv2.circle(mask, (600, 40), 6, 255, -1)
    trace = trace_stroke(mask > 0, TraceParams(bridge=True))
    assert trace.components == 4
    assert trace.pieces == 3
    # Looser than for whole strokes: the occluders' straight edges cut the cross-sections
    # next to them, which biases the last centroids of each piece.
    to_truth, to_trace = distances(trace.points, truth)
    assert to_truth < 3.5
    assert to_trace < 3.5
    plain = trace_stroke(mask > 0)
    assert plain.pieces == 1
    assert distances(plain.points, truth)[1] > 100.0  # one piece alone misses most of the curve


def test_bridging_refuses_a_piece_that_turns_away():
    mask = draw(np.zeros((300, 500), np.uint8), np.array([[20.0, 150.0], [200.0, 150.0]]))
    # Starts 30 px past the first piece's end but runs perpendicular to it.
    draw(mask, np.array([[230.0, 160.0], [230.0, 290.0]]))
    trace = trace_stroke(mask > 0, TraceParams(bridge=True, max_turn_deg=45.0))
    assert trace.pieces == 1


@pytest.mark.parametrize(
    "kwargs",
    [{"min_area_px": 0}, {"spur_px": -1.0}, {"max_gap_px": 0.0}, {"max_turn_deg": 200.0}],
)
def test_trace_params_are_validated(kwargs):
    with pytest.raises(ParameterError):
        TraceParams(**kwargs)


def test_mask_dtypes_agree_and_a_3d_mask_is_refused():
    mask = draw(np.zeros((200, 300), np.uint8), np.array([[20.0, 100.0], [280.0, 60.0]]))
    as_bool = trace_stroke(mask > 0).points
    assert np.array_equal(trace_stroke(mask).points, as_bool)
    assert np.array_equal(trace_stroke(mask.astype(np.float32) / 255.0).points, as_bool)
    with pytest.raises(ParameterError, match="2-D"):
        trace_stroke(np.zeros((4, 4, 3), np.uint8))
