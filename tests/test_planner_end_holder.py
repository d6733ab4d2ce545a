"""The holders planned on the rod: free first and last supports, the straight lines past them."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.commands.route import ROUTE_GRIPPER_M, route_plan_params
from core.errors import InputError, ParameterError
from core.experiments.harness_paths import harness_path
from core.planning.beam_spans import (
    refine_on_rod,
    rod_cost,
    rod_deviation,
    rod_tangents,
    with_straight_tail,
)
from core.planning.layout import END_HOLDER_ID, Layout
from core.planning.params import HOLDER_RANGE_M, PlanParams
from core.planning.planner import plan_fixtures
from core.shape.curve import resample
from core.tasks.route_features import RouteFeatures
from core.tasks.route_params import RouteParams
from core.tasks.route_scene import assistive_end_fixture, assistive_fixture, wants_end_fixture

STEP = 0.005
BASE = PlanParams(gripper=ROUTE_GRIPPER_M)


def _bent_then_straight() -> np.ndarray:
    """A lead-in along +x, a 50 deg turn at 0.25 m, then 0.3 m straight: (N, 2) at STEP."""
    a = np.radians(50.0)
    corner = np.array([[0.0, 0.0], [0.25, 0.0], [0.25 + 0.3 * np.cos(a), 0.3 * np.sin(a)]])
    return resample(corner, STEP)


def test_the_tail_runs_on_along_the_rods_last_segment():
    rod = np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.1]])
    tail = with_straight_tail(rod, 0.05)
    assert np.allclose(tail[:3], rod)
    assert np.allclose(tail[3], rod[2] + 0.06 * np.array([1.0, 1.0]) / np.sqrt(2.0))


def test_a_sample_past_a_free_end_is_scored_against_the_straight_tail():
    # Straight along x to the corner at x = 0.3, then up along y: the rod through collinear
    # supports on the straight part runs on along x, so a sample d up the y branch is d from it.
    straight = np.column_stack([np.arange(61) * STEP, np.zeros(61)])
    up = np.column_stack([np.full(20, 0.3), (np.arange(1, 21)) * STEP])
    shape = np.vstack([straight, up])
    deviation = rod_deviation(shape, np.array([0, 30, 60]))
    assert deviation[:61].max() < 1e-12
    assert np.allclose(deviation[61:], up[:, 1], atol=1e-9)


def test_a_free_end_moves_in_lowers_the_cost_and_keeps_its_bounds():
    shape = _bent_then_straight()
    supports = np.array([0, 50, len(shape) - 1])
    pinned = refine_on_rod(shape, supports, STEP, min_gap_m=0.13, max_span_m=1.0)
    free = refine_on_rod(shape, supports, STEP, min_gap_m=0.13, max_span_m=1.0,
                         free_m=(0.0, HOLDER_RANGE_M))
    assert pinned[-1] == len(shape) - 1
    assert len(shape) - 1 - HOLDER_RANGE_M / STEP - 1e-9 <= free[-1] < len(shape) - 1
    assert rod_cost(shape, free, STEP) < rod_cost(shape, pinned, STEP)
    p = shape[free]
    assert np.linalg.norm(np.diff(p, axis=0), axis=1).min() >= 0.13 + 0.02 - 1e-9


@settings(max_examples=10, deadline=None)
@given(st.integers(min_value=0, max_value=99))
def test_a_planned_end_holder_never_raises_the_rod_cost_and_lies_along_the_rod(seed):
    beam = plan_fixtures(harness_path(seed), BASE.replace(span_model="beam"))
    held = plan_fixtures(harness_path(seed), BASE.replace(span_model="beam", end_holder=True))
    holder = held.end_holder
    assert beam.end_holder is None and holder is not None and holder.id == END_HOLDER_ID
    assert held.length - HOLDER_RANGE_M - STEP <= holder.arc_length <= held.length + 1e-9
    assert held.shape_cost <= beam.shape_cost + 1e-12
    step = float(np.linalg.norm(np.diff(held.points, axis=0), axis=1).mean())
    supports = [0, *(round(f.arc_length / step) for f in held.fixtures),
                round(holder.arc_length / step)]
    tangent = rod_tangents(held.points[supports])[-1]
    assert abs(float(np.array([holder.opening[1], -holder.opening[0]]) @ tangent)) == (
        pytest.approx(1.0, abs=1e-6))
    last = held.fixtures[-1].position if held.fixtures else held.points[0]
    gap = float(np.linalg.norm(holder.position - last))
    end_gap = float(np.linalg.norm(beam.points[-1] - last))
    assert gap >= min(end_gap, ROUTE_GRIPPER_M) - 1e-9


def test_on_chords_the_end_holder_stands_at_the_end_along_the_shape():
    layout = plan_fixtures(_bent_then_straight(), BASE.replace(end_holder=True))
    p = layout.points
    t = (p[-1] - p[-2]) / np.linalg.norm(p[-1] - p[-2])
    assert np.allclose(layout.end_holder.position, p[-1])
    assert np.allclose(layout.end_holder.opening, [-t[1], t[0]])


def test_the_end_holder_survives_the_layout_document():
    layout = plan_fixtures(harness_path(3), BASE.replace(span_model="beam", end_holder=True))
    again = Layout.from_dict(layout.to_dict())
    assert again.params.end_holder
    assert np.allclose(again.end_holder.position, layout.end_holder.position)
    assert again.end_holder.arc_length == layout.end_holder.arc_length
    doc = layout.to_dict()
    doc["end_holder"]["opening"] = [0.0, 0.0]
    with pytest.raises(InputError, match=r"\$\.end_holder"):
        Layout.from_dict(doc)
    old = layout.to_dict()
    del old["end_holder"]
    assert Layout.from_dict(old).end_holder is None


def test_the_switch_is_checked():
    with pytest.raises(ParameterError, match="end_holder must be true or false"):
        PlanParams(end_holder="yes")


def test_the_cell_puts_ae_where_the_layout_planned_it():
    features = RouteFeatures().with_("end_on_rod")
    assert route_plan_params(BASE, features).end_holder
    assert not route_plan_params(BASE, RouteFeatures()).end_holder
    assert not route_plan_params(BASE, features.without("end_fixture")).end_holder
    layout = plan_fixtures(harness_path(16), route_plan_params(BASE, features))
    assert assistive_end_fixture(layout) is layout.end_holder
    assert wants_end_fixture(layout, RouteParams(features=features))
    plain = plan_fixtures(harness_path(16), route_plan_params(BASE, RouteFeatures()))
    assert np.allclose(assistive_end_fixture(plain).position, plain.points[-1])


def test_a_sample_before_a_free_start_is_scored_against_the_straight_lead_in():
    # Up along y to the corner at the origin, then along x: collinear supports on the x part
    # give a rod along x, run back straight through the first, so a sample d up is d from it.
    up = np.column_stack([np.zeros(20), (np.arange(20, 0, -1)) * STEP])
    along = np.column_stack([np.arange(61) * STEP, np.zeros(61)])
    shape = np.vstack([up, along])
    deviation = rod_deviation(shape, np.array([20, 50, 80]))
    assert np.allclose(deviation[:20], up[:, 1], atol=1e-9)
    assert deviation[20:].max() < 1e-12


def test_a_free_start_moves_in_lowers_the_cost_and_a_held_one_cannot_move():
    shape = _bent_then_straight()[::-1].copy()  # the straight part first, the bend at its end
    supports = np.array([0, len(shape) - 51, len(shape) - 1])
    fixed = refine_on_rod(shape, supports, STEP, min_gap_m=0.13, max_span_m=1.0)
    free = refine_on_rod(shape, supports, STEP, min_gap_m=0.13, max_span_m=1.0,
                         free_m=(HOLDER_RANGE_M, 0.0))
    assert fixed[0] == 0 and 0 < free[0] <= HOLDER_RANGE_M / STEP + 1e-9
    assert free[-1] == len(shape) - 1
    assert rod_cost(shape, free, STEP) < rod_cost(shape, fixed, STEP)
    with pytest.raises(ParameterError, match="held at the shape's start"):
        refine_on_rod(shape, supports, STEP, min_gap_m=0.13, max_span_m=1.0, held=True,
                      free_m=(HOLDER_RANGE_M, 0.0))


def test_a_planned_start_holder_opens_away_from_f1_along_the_rod():
    params = BASE.replace(span_model="beam", end_holder=True, start_on_rod=True)
    layout = plan_fixtures(harness_path(5), params)
    start = layout.start_holder
    assert start.id == "A0" and 0.0 <= start.arc_length <= HOLDER_RANGE_M + STEP
    assert layout.shape_cost <= plan_fixtures(
        harness_path(5), params.replace(start_on_rod=False)).shape_cost + 1e-12
    step = float(np.linalg.norm(np.diff(layout.points, axis=0), axis=1).mean())
    supports = [round(start.arc_length / step),
                *(round(f.arc_length / step) for f in layout.fixtures),
                round(layout.end_holder.arc_length / step)]
    axis = np.array([start.opening[1], -start.opening[0]])
    assert abs(float(axis @ rod_tangents(layout.points[supports])[0])) == pytest.approx(1.0)
    assert start.opening @ (layout.fixtures[0].position - start.position) < 0.0
    again = Layout.from_dict(layout.to_dict())
    assert np.allclose(again.start_holder.position, start.position)
    features = RouteFeatures().with_("start_on_rod")
    assert route_plan_params(BASE, features).start_on_rod
    assert not route_plan_params(BASE, features.with_("start_holder")).start_on_rod
    routed = plan_fixtures(harness_path(5), route_plan_params(BASE, features))
    assert assistive_fixture(routed) is routed.start_holder


def test_off_the_free_rod_the_start_holder_stands_at_the_start():
    for model in ("chord", "beam_held"):
        layout = plan_fixtures(harness_path(5), BASE.replace(span_model=model, start_on_rod=True))
        assert layout.start_holder.arc_length == 0.0
        assert np.allclose(layout.start_holder.position, layout.points[0])
    with pytest.raises(ParameterError, match="start_on_rod must be true or false"):
        PlanParams(span_model="beam", start_on_rod=1)
