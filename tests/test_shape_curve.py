"""Polyline helpers: arc length, resampling, self-intersection, plane crossings, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.errors import ParameterError, ShapeError
from core.shape.curve import (
    MAX_POINTS,
    arc_length,
    drop_repeats,
    find_self_intersection,
    nearest_arc,
    plane_crossing_segments,
    plane_crossings,
    resample,
    rotated,
    validate_curve,
)


def circle(radius: float, n: int, turns: float = 1.0) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi * turns, n + 1)
    return np.column_stack([radius * np.cos(t), radius * np.sin(t)])


def figure_eight(n: int) -> np.ndarray:
    """An open lemniscate through the origin twice (at t = 0 and t = pi)."""
    t = np.linspace(-0.3, np.pi + 0.3, n)
    return np.column_stack([np.sin(t), np.sin(t) * np.cos(t)])


def spiral(n: int) -> np.ndarray:
    theta = np.linspace(0.0, 20.0 * np.pi, n)
    r = 0.1 + 0.01 * theta
    return np.column_stack([r * np.cos(theta), r * np.sin(theta)])


def brute_force_crosses(p: np.ndarray) -> bool:
    """O(N^2) reference: do two non-adjacent closed segments share a point?"""

    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    def on_segment(a, b, c):  # c collinear with a-b: inside its box?
        return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(
            a[1], b[1]
        )

    for i in range(len(p) - 1):
        for j in range(i + 2, len(p) - 1):
            a, b, c, d = p[i], p[i + 1], p[j], p[j + 1]
            o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
            if o1 * o2 < 0 and o3 * o4 < 0:
                return True
            if (
                (o1 == 0 and on_segment(a, b, c))
                or (o2 == 0 and on_segment(a, b, d))
                or (o3 == 0 and on_segment(c, d, a))
                or (o4 == 0 and on_segment(c, d, b))
            ):
                return True
    return False


# --- arc length ------------------------------------------------------------------------------


def test_arc_length_of_a_circle_matches_the_polygon_perimeter_and_2_pi_r():
    s = arc_length(circle(0.3, 10_000))
    assert s[0] == 0.0
    assert s[-1] == pytest.approx(2 * 10_000 * 0.3 * math.sin(math.pi / 10_000), rel=1e-12)
    assert s[-1] == pytest.approx(2 * math.pi * 0.3, rel=1e-7)
    assert np.all(np.diff(s) > 0)


def test_arc_length_of_an_l_shape():
    assert arc_length(np.array([[0, 0], [3, 0], [3, 4]])).tolist() == [0.0, 3.0, 7.0]


# --- resampling -------------------------------------------------------------------------------


def test_resample_spacing_is_uniform_and_keeps_the_endpoints():
    pts = np.array([[0.0, 0.0], [0.3, 0.0], [0.3, 0.2], [0.55, 0.21]])
    out = resample(pts, 0.005)
    gaps = np.linalg.norm(np.diff(out, axis=0), axis=1)
    # On straight stretches the chords are the arc steps; corners shorten at most two chords.
    s = arc_length(pts)[-1]
    n = len(out) - 1
    assert n == math.ceil(s / 0.005)
    straight = gaps > s / n - 1e-9
    assert np.count_nonzero(~straight) <= 4
    assert np.allclose(gaps[straight], s / n, atol=1e-9)
    assert np.array_equal(out[0], pts[0])
    assert np.array_equal(out[-1], pts[-1])


def test_resample_of_a_straight_line_has_exactly_uniform_steps():
    out = resample(np.array([[0.0, 0.0], [0.25, 0.0], [1.0, 0.0]]), 0.01)
    assert len(out) == 101  # exactly 100 steps: no extra interval from rounding
    assert np.allclose(np.diff(out[:, 0]), 0.01, atol=1e-12)
    assert out[-1, 0] == 1.0


def test_resample_short_curve_still_has_three_samples():
    out = resample(np.array([[0.0, 0.0], [0.001, 0.0], [0.002, 0.0005]]), 0.05)
    assert len(out) == 3
    assert np.array_equal(out[[0, -1]], [[0.0, 0.0], [0.002, 0.0005]])


def test_resample_rejects_bad_step_and_zero_length():
    with pytest.raises(ParameterError, match="step"):
        resample(np.array([[0, 0], [1, 0], [2, 0]]), 0.0)
    with pytest.raises(ParameterError, match="step"):
        resample(np.array([[0, 0], [1, 0], [2, 0]]), float("nan"))
    with pytest.raises(ShapeError, match="zero length"):
        resample(np.array([[1.0, 1.0], [1.0, 1.0]]), 0.1)


def test_resample_works_in_any_dimension():
    out = resample(np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]), 0.1)
    assert out.shape[1] == 3
    assert np.allclose(np.diff(out, axis=0), out[1] - out[0])


smooth_curves = st.tuples(
    st.floats(0.2, 1.0),  # length scale of the curve in [m]
    st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),  # Fourier coefficients
    st.floats(0.002, 0.02),  # resampling step in [m]
)


@settings(max_examples=40, deadline=None)
@given(smooth_curves)
def test_resample_loses_no_more_length_than_chords_of_its_curvature(args):
    size, coeffs, step = args
    t = np.linspace(0.0, 1.0, 20_001)
    y = sum(0.05 * size * c * np.sin((k + 1) * np.pi * t) for k, c in enumerate(coeffs))
    pts = np.column_stack([size * t, y])
    # Largest curvature of the fine polyline, from its vertex triples.
    d1 = np.gradient(pts, t, axis=0)
    d2 = np.gradient(d1, t, axis=0)
    kappa = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.linalg.norm(d1, axis=1) ** 3
    length = arc_length(pts)[-1]
    out = resample(pts, step)
    new_length = arc_length(out)[-1]
    # A chord of arc h on radius R is shorter by at most h^3 / (24 R^2).
    bound = length * step**2 * kappa.max() ** 2 / 24.0 + 1e-12
    # Never longer (but for rounding: a straight curve keeps its length to 1e-16).
    assert -1e-12 <= length - new_length <= bound * 1.05
    s = arc_length(out)
    assert np.all(np.diff(s) > 0)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(st.integers(-1000, 1000), st.integers(-1000, 1000)).map(
            lambda v: (v[0] / 1000.0, v[1] / 1000.0)
        ),
        min_size=2,
        max_size=12,
    ),
    st.floats(0.01, 0.5),
)
def test_resampled_points_lie_on_the_polyline_in_order(vertices, step):
    pts = drop_repeats(np.array(vertices))
    if len(pts) < 2:
        return
    out = resample(pts, step)
    s_in = arc_length(pts)
    # Arc length of each sample along the input, from the uniform spacing.
    s_out = np.linspace(0.0, s_in[-1], len(out))
    expect = np.column_stack([np.interp(s_out, s_in, pts[:, k]) for k in range(2)])
    assert np.allclose(out, expect, atol=1e-12)
    assert np.all(np.diff(s_out) <= step + 1e-12)
    assert len(out) >= 3


# --- self-intersection -----------------------------------------------------------------------


def test_figure_eight_crosses_itself_at_the_origin():
    crossing = find_self_intersection(figure_eight(2001))
    assert crossing is not None
    assert crossing.j >= crossing.i + 2
    assert np.allclose(crossing.point, [0.0, 0.0], atol=1e-3)


def test_large_figure_eight_is_found_and_large_spiral_is_clean():
    crossing = find_self_intersection(figure_eight(100_000))
    assert crossing is not None and np.allclose(crossing.point, 0.0, atol=1e-4)
    assert find_self_intersection(spiral(100_000)) is None


def test_crossing_point_of_a_known_x():
    pts = np.array([[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]])
    i, j, point = find_self_intersection(pts)
    assert (i, j) == (0, 2)
    assert np.allclose(point, [1.0, 1.0])


def test_repeated_vertices_are_no_crossing_and_indices_refer_to_the_input():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0]])
    assert find_self_intersection(pts) is None
    x = np.array([[0.0, 0.0], [0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [2.0, 0.0], [0.0, 2.0]])
    i, j, point = find_self_intersection(x)
    assert (i, j) == (1, 4)  # the input's segments 1: (0,0)-(2,2) and 4: (2,0)-(0,2)
    assert np.allclose(point, [1.0, 1.0])


def test_adjacent_segments_and_a_sharp_v_do_not_count():
    assert find_self_intersection(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])) is None
    assert find_self_intersection(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1e-9]])) is None


def test_touching_and_collinear_overlap_count_as_crossings():
    touch = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 0.0]])
    assert find_self_intersection(touch) is not None
    overlap = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [3.0, 1.0], [3.0, 0.0], [1.0, 0.0]])
    crossing = find_self_intersection(overlap)
    assert crossing is not None and crossing.point[1] == 0.0


def test_one_long_segment_across_many_short_ones_is_found():
    n = 50_000
    line = np.column_stack([np.linspace(0.0, 1.0, n), np.zeros(n)])
    pts = np.vstack([line, [[1.0, 1.0], [0.5, -1.0]]])
    crossing = find_self_intersection(pts)
    assert crossing is not None
    assert crossing.j == n
    assert np.allclose(crossing.point, [0.75, 0.0])


@settings(max_examples=150, deadline=None)
@given(
    st.lists(
        st.tuples(st.integers(0, 6), st.integers(0, 6)),
        min_size=2,
        max_size=9,
    )
)
def test_self_intersection_agrees_with_brute_force(vertices):
    # Integer grids make touching and collinear cases common, and exact.
    pts = drop_repeats(np.array(vertices, dtype=float))
    found = find_self_intersection(pts)
    assert (found is not None) == brute_force_crosses(pts)


# --- validation -------------------------------------------------------------------------------


def test_validate_curve_returns_a_clean_copy():
    raw = np.array([[0.0, 0.0], [0.0, 0.0], [0.1, 0.0], [0.2, 0.1], [0.2, 0.1]])
    out = validate_curve(raw, "s.csv")
    assert out.tolist() == [[0.0, 0.0], [0.1, 0.0], [0.2, 0.1]]
    assert out is not raw


@pytest.mark.parametrize(
    ("points", "problem"),
    [
        ([[0, 0], [1, float("nan")], [2, 0]], "not finite"),
        ([[0, 0], [1, float("inf")], [2, 0]], "not finite"),
        ([[0, 0], [1, 1]], "2 distinct points"),
        ([[0, 0], [1, 1], [0, 0], [1, 1]], "2 distinct points"),
        (np.empty((0, 2)), "no points"),
        ([[1, 1], [1, 1], [1, 1]], "zero length"),
        ([[0, 0], [1, 0], [1, 1], [0, 0]], "closed"),
        ([[0, 0], [2, 2], [2, 0], [0, 2]], r"crosses itself near \(1, 1\) m between samples 1 and"),
        ([[0, 0, 0], [1, 1, 1], [2, 2, 2]], "x,y pairs"),
        ([["a", "b"], ["c", "d"], ["e", "f"]], "numbers"),
    ],
)
def test_validate_curve_rejects_bad_shapes_with_one_line(points, problem):
    with pytest.raises(ShapeError, match=problem) as info:
        validate_curve(points, "shape.csv")
    assert str(info.value).startswith("shape.csv: ")
    assert "\n" not in str(info.value)


def test_crossing_message_numbers_the_input_rows():
    pts = [[0, 0], [0, 0], [2, 2], [2, 0], [2, 0], [0, 2]]
    with pytest.raises(ShapeError, match="between samples 2 and 5"):
        validate_curve(pts, "dup.csv")


def test_validate_curve_rejects_too_many_points_before_other_checks():
    pts = np.zeros((MAX_POINTS + 1, 2))
    with pytest.raises(ShapeError, match="at most 1000000"):
        validate_curve(pts, "big.csv")


def test_plane_crossings_of_a_zigzag_are_interpolated_in_order():
    zigzag = np.array([[0.0, -1.0, 0.0], [1.0, 1.0, 2.0], [2.0, -3.0, 4.0], [3.0, -1.0, 0.0]])
    crossings = plane_crossings(zigzag, axis=1)
    np.testing.assert_allclose(crossings, [[0.5, 0.0, 1.0], [1.25, 0.0, 2.5]])
    np.testing.assert_array_equal(plane_crossing_segments(zigzag, axis=1), [0, 1])
    # Vertices on the plane count with the <= 0 side: z leaves 0 at the start, returns at the end.
    on_plane = plane_crossings(zigzag, axis=2)
    np.testing.assert_allclose(on_plane, [[0.0, -1.0, 0.0], [3.0, -1.0, 0.0]])
    assert plane_crossings(zigzag + [1.0, 0.0, 0.0], axis=0).shape == (0, 3)
    with pytest.raises(ShapeError, match="axis"):
        plane_crossings(zigzag, axis=3)


@pytest.mark.parametrize("unit", [1e-300, 1.0, 1e150, 1e300])
def test_validate_curve_judges_crossings_at_any_magnitude(unit):
    # The same X and the same back-and-forth at every scale: found, named, never an overflow.
    with pytest.raises(ShapeError, match=r"crosses itself .* between samples 1 and 3"):
        validate_curve(np.array([[0, 0], [2, 2], [2, 0], [0, 2]]) * unit, "x.csv")
    with pytest.raises(ShapeError, match="crosses itself"):
        validate_curve(np.array([[0, 0], [0, 1e-3], [0, 0], [0, 1]]) * unit, "b.csv")
    open_v = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]]) * unit
    np.testing.assert_array_equal(validate_curve(open_v, "v.csv"), open_v)


def test_validate_curve_runs_the_callers_check_before_the_curve_checks():
    seen = []

    def refuse(points, source):
        seen.append(points.shape)
        raise ShapeError(f"{source}: refused by the caller")

    with pytest.raises(ShapeError, match="refused by the caller"):  # a crossing, not reached
        validate_curve([[0, 0], [2, 2], [2, 0], [0, 2]], "c.csv", check=refuse)
    assert seen == [(4, 2)]


def test_rotated_turns_counter_clockwise_and_keeps_the_length():
    np.testing.assert_allclose(rotated(np.array([1.0, 0.0]), math.pi / 2), [0.0, 1.0],
                               atol=1e-15)
    np.testing.assert_allclose(rotated(np.array([0.0, 2.0]), -math.pi / 2), [2.0, 0.0],
                               atol=1e-15)


@given(st.floats(-10.0, 10.0), st.floats(-10.0, 10.0), st.floats(-math.pi, math.pi))
@settings(max_examples=50, deadline=None)
def test_rotated_is_an_isometry_that_turns_by_the_angle(x, y, angle):
    v = np.array([x, y])
    w = rotated(v, angle)
    assert np.linalg.norm(w) == pytest.approx(np.linalg.norm(v), abs=1e-9)
    if np.linalg.norm(v) > 1e-6:
        turned = math.atan2(v[0] * w[1] - v[1] * w[0], v @ w)
        assert math.remainder(turned - angle, 2.0 * math.pi) == pytest.approx(0.0, abs=1e-9)


def test_nearest_arc_is_the_arc_length_of_the_nearest_vertex():
    # An L: 0.1 m along +x, then 0.2 m up +y, 1 cm steps; z is ignored.
    shape = np.r_[np.c_[np.linspace(0, 0.1, 11), np.zeros(11)],
                  np.c_[np.full(20, 0.1), np.linspace(0.01, 0.2, 20)]]
    assert nearest_arc(shape, [0.03, 0.004]) == pytest.approx(0.03)
    assert nearest_arc(shape, [0.13, 0.152]) == pytest.approx(0.25)
    assert nearest_arc(np.c_[shape, np.ones(len(shape))], [0.13, 0.152, 5.0]) == pytest.approx(0.25)
