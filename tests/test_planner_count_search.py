"""``count_search``: where the rod misses J_s*, the fixture count compared on the rod itself."""

from __future__ import annotations

import numpy as np
import pytest

from core.commands.route import ROUTE_GRIPPER_M, route_plan_params
from core.errors import ParameterError
from core.experiments.harness_paths import harness_path
from core.planning.beam_spans import rod_cost
from core.planning.count_search import MIN_GAIN, Counted, _chosen, evenly_spaced
from core.planning.layout import Layout
from core.planning.optimal import optimal_supports, supports_by_count
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.planning.sag import sag_model_for
from core.planning.shape_cost import shape_cost
from core.shape.curve import resample
from core.tasks.route_features import RouteFeatures

ROUTE = route_plan_params(PlanParams(gripper=ROUTE_GRIPPER_M),
                          RouteFeatures().without("count_search"))
SEARCH = ROUTE.replace(count_search=True)
D_MAX = sag_model_for(ROUTE).max_span(ROUTE.sag_limit)


def _positions(layout: Layout) -> np.ndarray:
    return np.array([f.position for f in layout.fixtures])


def _gaps_and_spans(layout: Layout) -> tuple[float, float]:
    """Least distance between two supports (the ends' pair aside) and the longest chord."""
    p = np.vstack([layout.points[0], _positions(layout), layout.points[-1]])
    d = np.linalg.norm(p[:, None] - p[None], axis=2)
    np.fill_diagonal(d, np.inf)
    d[0, -1] = d[-1, 0] = np.inf
    return float(d.min()), float(np.linalg.norm(np.diff(p, axis=0), axis=1).max())


def test_a_bend_the_chords_hold_at_its_apex_gets_a_fixture_on_each_flank():
    # Generated path 72 (0.67 m): the chords meet J_s* with two fixtures, and no chord layout
    # of three is cheaper, so halving the chord threshold keeps two; the rod through them
    # misses J_s* by half again. Three fixtures moved on the rod meet it.
    counted = plan_fixtures(harness_path(72), ROUTE)
    searched = plan_fixtures(harness_path(72), SEARCH)
    assert len(counted.fixtures) == 2 and counted.shape_cost > ROUTE.cost_threshold
    assert len(searched.fixtures) == 3 and searched.shape_cost <= ROUTE.cost_threshold
    assert searched.converged and any("count_search" in w for w in searched.warnings)
    gap, span = _gaps_and_spans(searched)
    assert gap >= ROUTE.gripper - 1e-9 and span <= D_MAX * (1 + 1e-9)


def test_the_layout_cost_is_the_rod_through_its_supports():
    searched = plan_fixtures(harness_path(72), SEARCH)
    step = float(np.linalg.norm(np.diff(searched.points, axis=0), axis=1).mean())
    s = np.array([0, *(round(f.arc_length / step) for f in searched.fixtures),
                  len(searched.points) - 1])
    assert searched.shape_cost == pytest.approx(rod_cost(searched.points, s, step), rel=1e-9)


@pytest.mark.parametrize("seed", [0, 6, 18, 31, 48, 82, 96])
def test_searching_never_raises_the_rod_cost_and_keeps_c_d(seed):
    counted = plan_fixtures(harness_path(seed), ROUTE)
    searched = plan_fixtures(harness_path(seed), SEARCH)
    assert searched.shape_cost <= counted.shape_cost + 1e-15
    if searched.shape_cost < counted.shape_cost:
        assert searched.shape_cost < counted.shape_cost * (1 - MIN_GAIN)
        assert searched.shape_cost <= ROUTE.cost_threshold  # only a count meeting J_s*
    else:
        assert np.array_equal(_positions(searched), _positions(counted))
    gap, span = _gaps_and_spans(searched)
    assert gap >= ROUTE.gripper - 1e-9 and span <= D_MAX * (1 + 1e-9)


@pytest.mark.parametrize("seed", [1, 11, 40])
def test_a_layout_whose_rod_meets_j_s_star_is_never_changed(seed):
    counted = plan_fixtures(harness_path(seed), ROUTE)
    assert counted.shape_cost <= ROUTE.cost_threshold
    searched = plan_fixtures(harness_path(seed), SEARCH)
    assert np.array_equal(_positions(searched), _positions(counted))
    assert searched.shape_cost == counted.shape_cost


def test_supports_by_count_gives_the_dp_optimum_of_each_count():
    shape = resample(harness_path(5), ROUTE.step)
    by_count = supports_by_count(shape, ROUTE.step, ROUTE.gripper, D_MAX, first=1)
    assert by_count and all(s.size == k + 2 for k, s in by_count.items())
    best = optimal_supports(shape, ROUTE.step, ROUTE.gripper, D_MAX, threshold=0.0)
    k = best.supports.size - 2
    # With J_s* = 0 the DP returns the least J_s of every count; it is that count's entry.
    assert shape_cost(shape, by_count[k], ROUTE.step) == pytest.approx(best.cost, rel=1e-9)
    assert all(shape_cost(shape, s, ROUTE.step) >= best.cost * (1 - 1e-9)
               for s in by_count.values())
    assert min(by_count) >= 1 and set(supports_by_count(
        shape, ROUTE.step, ROUTE.gripper, D_MAX, first=max(by_count))) == {max(by_count)}


def test_evenly_spaced_supports_and_their_c_d():
    line = resample(np.array([[0.0, 0.0], [0.6, 0.0]]), 0.005)  # 121 samples
    assert evenly_spaced(line, 3, 0.13, 0.25).tolist() == [0, 30, 60, 90, 120]
    assert evenly_spaced(line, 4, 0.13, 0.25) is None  # 0.12 m apart < l_g
    assert evenly_spaced(line, 1, 0.13, 0.25) is None  # 0.3 m chords > the longest span


def _c(fixtures: int, cost: float, source: str = "chord optimum") -> Counted:
    s = np.arange(fixtures + 2)
    return Counted(s, {}, cost, s, source)


def test_the_choice_keeps_the_placement_unless_a_count_meets_j_s_star():
    placed = _c(2, 5e-3, "placement")
    assert _chosen([placed, _c(3, 4.4e-3), _c(4, 4.1e-3)], 4e-3) is placed  # none meets J_s*
    assert _chosen([placed, _c(4, 3.0e-3), _c(3, 3.9e-3)], 4e-3).fixtures == 3  # fewest meeting
    near = _c(2, 4.1e-3, "placement")  # a meeting candidate must also gain MIN_GAIN on it
    assert _chosen([near, _c(3, 4.1e-3 * (1 - MIN_GAIN / 2))], 4.1e-3) is near
    same = _chosen([placed, _c(2, 3.5e-3, "evenly spaced"), _c(3, 2.0e-3)], 4e-3)
    assert same.fixtures == 2 and same.source == "evenly spaced"


def test_the_switch_is_validated_recorded_and_set_by_the_route_feature():
    with pytest.raises(ParameterError, match="count_search must be true or false"):
        PlanParams(count_search="yes")
    layout = plan_fixtures(harness_path(72), SEARCH)
    again = Layout.from_dict(layout.to_dict())
    assert again.params.count_search
    assert np.allclose(_positions(again), _positions(layout))
    doc = layout.to_dict()
    del doc["params"]["count_search"]
    assert not Layout.from_dict(doc).params.count_search
    base = PlanParams(gripper=ROUTE_GRIPPER_M)
    assert route_plan_params(base, RouteFeatures()).count_search  # on by default
    assert not route_plan_params(base, RouteFeatures().without("count_search")).count_search
    assert not route_plan_params(base, RouteFeatures().without("beam_spans")).count_search
