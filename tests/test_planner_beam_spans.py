"""The beam span model: a rod through pin supports, and supports moved on it with C(d) kept."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

from core.commands.route import ROUTE_GRIPPER_M, route_plan_params
from core.errors import ParameterError
from core.experiments.harness_paths import harness_path
from core.planning.beam_spans import (
    ROOM_M,
    refine_on_rod,
    rod_cost,
    rod_deviation,
    rod_tangents,
    rod_through,
    start_tangent,
)
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.planning.sag import sag_model_for
from core.shape.curve import resample
from core.tasks.route_features import RouteFeatures

STEP = 0.005


def _step(layout) -> float:
    return float(np.linalg.norm(np.diff(layout.points, axis=0), axis=1).mean())


def _supports(layout) -> np.ndarray:
    """The support samples of a layout (the planner's arc length is index times mean step)."""
    inner = [int(round(f.arc_length / _step(layout))) for f in layout.fixtures]
    return np.array([0, *inner, len(layout.points) - 1])


def _spline_shape(knots: np.ndarray) -> np.ndarray:
    """A shape that is exactly the natural spline through ``knots``, resampled at STEP."""
    u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(knots, axis=0), axis=1))])
    dense = CubicSpline(u, knots, bc_type="natural")(np.linspace(0.0, u[-1], 4000))
    return resample(dense, STEP)


def test_the_rod_through_collinear_supports_is_their_line():
    line = np.column_stack([np.linspace(0.0, 0.6, 121), np.full(121, 0.2)])
    assert rod_deviation(line, np.array([0, 40, 90, 120])).max() < 1e-9
    rod = rod_through(line[[0, 40, 90, 120]])
    assert np.allclose(rod[:, 1], 0.2) and rod[0, 0] == 0.0 and rod[-1, 0] == pytest.approx(0.6)


def test_the_rod_is_free_of_moment_at_its_ends():
    """The natural spline's curvature vanishes at both ends (a pin holds no moment)."""
    p = np.array([[0.0, 0.0], [0.15, 0.05], [0.3, -0.02], [0.45, 0.0]])
    rod = rod_through(p)
    turn = np.diff(np.arctan2(*np.diff(rod, axis=0).T[::-1]))
    assert abs(turn[0]) < 0.05 * np.abs(turn).max()
    assert abs(turn[-1]) < 0.05 * np.abs(turn).max()


def test_the_rod_tangent_is_known_on_a_line_and_on_a_symmetric_arch():
    line = np.array([[0.0, 0.0], [0.1, 0.1], [0.3, 0.3]])
    assert np.allclose(rod_tangents(line), np.sqrt(0.5))
    arch = rod_tangents(np.array([[0.0, 0.0], [0.2, 0.05], [0.4, 0.0]]))
    assert np.allclose(arch[1], [1.0, 0.0])  # the apex of a symmetric arch is level
    assert arch[0, 1] > 0.0 and np.isclose(arch[2, 1], -arch[0, 1])


def test_a_beam_layout_turns_each_clip_to_the_rod():
    layout = plan_fixtures(harness_path(57), PlanParams(gripper=ROUTE_GRIPPER_M,
                                                        span_model="beam"))
    rod = rod_tangents(layout.points[_supports(layout)])
    for k, fixture in enumerate(layout.fixtures, start=1):
        assert abs(float(layout.fixture_tangent(fixture) @ rod[k])) == pytest.approx(1.0)


def test_a_shape_that_is_a_rod_is_found_again_from_displaced_supports():
    knots = np.array([[0.0, 0.0], [0.15, 0.04], [0.3, -0.03], [0.45, 0.03], [0.6, 0.0]])
    shape = _spline_shape(knots)
    true = np.array([int(np.argmin(np.linalg.norm(shape - k, axis=1))) for k in knots])
    assert rod_deviation(shape, true).mean() < 2e-4
    displaced = true.copy()
    displaced[1:-1] += np.array([6, -5, 4])  # 20-30 mm along the shape
    before = rod_cost(shape, displaced, STEP)
    found = refine_on_rod(shape, displaced, STEP, min_gap_m=0.05, max_span_m=1.0)
    assert rod_cost(shape, found, STEP) < 0.2 * before
    assert rod_deviation(shape, found).mean() < 5e-4
    assert found[0] == 0 and found[-1] == len(shape) - 1


@settings(max_examples=12, deadline=None)
@given(st.integers(min_value=0, max_value=99))
def test_moving_the_supports_keeps_c_d_and_never_raises_the_cost(seed):
    chord = plan_fixtures(harness_path(seed), PlanParams(gripper=ROUTE_GRIPPER_M))
    beam = plan_fixtures(harness_path(seed), PlanParams(gripper=ROUTE_GRIPPER_M,
                                                          span_model="beam"))
    assert len(beam.fixtures) == len(chord.fixtures)
    assert [f.reason for f in beam.fixtures] == [f.reason for f in chord.fixtures]
    supports = _supports(beam)
    assert np.all(np.diff(supports) > 0)
    p = beam.points[supports]
    gaps = np.linalg.norm(p[:, None] - p[None], axis=2) + np.eye(len(p))
    assert gaps.min() >= ROUTE_GRIPPER_M - 1e-9
    # Working room: no span shorter than l_g + ROOM_M unless it was already, then no shorter.
    before = np.linalg.norm(np.diff(chord.points[_supports(chord)], axis=0), axis=1)
    after = np.linalg.norm(np.diff(p, axis=0), axis=1)
    assert np.all(after >= np.minimum(before, ROUTE_GRIPPER_M + ROOM_M) - 1e-9)
    longest = sag_model_for(beam.params).max_span(beam.params.sag_limit)
    assert beam.max_span <= longest * (1.0 + 1e-9) or beam.max_span <= chord.max_span
    assert beam.shape_cost == pytest.approx(rod_cost(beam.points, supports, _step(beam)))
    assert beam.shape_cost <= rod_cost(chord.points, _supports(chord), _step(chord)) + 1e-12


def test_the_span_model_is_checked_and_old_documents_plan_on_chords():
    with pytest.raises(ParameterError, match="span_model must be one of"):
        PlanParams(span_model="spline")
    assert PlanParams.from_dict({"gripper": 0.1}).span_model == "chord"
    assert PlanParams(span_model="beam").to_dict()["span_model"] == "beam"


def test_a_route_plans_on_the_beam_unless_its_switch_is_off():
    base = PlanParams(gripper=ROUTE_GRIPPER_M)
    assert route_plan_params(base, RouteFeatures()).span_model == "beam"
    assert route_plan_params(base, RouteFeatures().without("beam_spans")).span_model == "chord"
    assert route_plan_params(base, RouteFeatures.paper()).span_model == "chord"


def test_a_rod_held_at_its_start_through_two_supports_rises_as_the_clamped_free_cubic():
    # y(0) = y(L) = 0, y'(0) = sin(a), y''(L) = 0: y = m u (1 - 3x/2 + x^2/2), x = u / L, whose
    # peak, at x = 1 - 1/sqrt(3), is L sin(a) / (3 sqrt(3)).
    a = np.radians(20.0)
    held = np.array([np.cos(a), np.sin(a)])
    rod = rod_through(np.array([[0.0, 0.0], [0.4, 0.0]]), held)
    assert rod[:, 1].max() == pytest.approx(0.4 * np.sin(a) / (3 * np.sqrt(3)), rel=1e-3)
    assert np.allclose(rod_tangents(np.array([[0.0, 0.0], [0.4, 0.0]]), held)[0], held)


def test_holding_the_start_of_a_bent_shape_lowers_its_rod_deviation():
    # A lead-in along +x, then a 60 deg turn: pinned, the rod's first span bows across the
    # lead-in; held along the lead-in, it follows it more closely.
    corner = np.array([[0.0, 0.0], [0.25, 0.0], [0.25 + 0.25 * np.cos(np.radians(60)),
                                                  0.25 * np.sin(np.radians(60))]])
    shape = resample(corner, STEP)
    supports = np.array([0, 45, len(shape) - 1])
    pinned, held = rod_deviation(shape, supports), rod_deviation(shape, supports, held=True)
    first = slice(0, supports[1] + 1)  # the span from the held start to the first support
    assert held[first].mean() < 0.7 * pinned[first].mean()
    assert rod_cost(shape, supports, STEP, held=True) < rod_cost(shape, supports, STEP)


def test_a_start_holder_plans_on_the_held_rod_with_the_clips_along_it():
    base = PlanParams(gripper=ROUTE_GRIPPER_M)
    features = RouteFeatures().with_("start_holder")
    assert route_plan_params(base, features).span_model == "beam_held"
    assert route_plan_params(base, features.without("beam_spans")).span_model == "chord"
    layout = plan_fixtures(harness_path(7), route_plan_params(base, features))
    supports = _supports(layout)
    tangents = rod_tangents(layout.points[supports], start_tangent(layout.points))[1:-1]
    axes = np.array([[f.opening[1], -f.opening[0]] for f in layout.fixtures])
    assert np.allclose(np.abs(np.sum(tangents * axes, axis=1)), 1.0, atol=1e-6)
    assert layout.shape_cost == pytest.approx(rod_cost(layout.points, supports, _step(layout),
                                                       held=True))
