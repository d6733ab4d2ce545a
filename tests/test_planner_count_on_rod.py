"""``count_on_rod``: the shape-error fixtures counted until the rod, not the chords, meets J_s*."""

from __future__ import annotations

import numpy as np
import pytest

from core.commands.route import ROUTE_GRIPPER_M, route_plan_params
from core.errors import ParameterError
from core.experiments.harness_paths import harness_path
from core.planning.layout import Layout
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.shape.curve import resample
from core.tasks.route_features import RouteFeatures

BEAM = PlanParams(gripper=ROUTE_GRIPPER_M, span_model="beam")


def _turn(deg: float = 60.0) -> np.ndarray:
    """0.3 m along +x, a ``deg`` turn, 0.3 m straight on: (N, 2) at 5 mm.

    Its chords through two fixtures meet J_s* = 4e-3 m^2, while the rod through them bows past
    the turn to a J_s of about 5.5e-3 m^2; a third fixture brings the rod to about 2.6e-3.
    """
    a = np.radians(deg)
    return resample(np.array([[0.0, 0.0], [0.3, 0.0],
                              [0.3 + 0.3 * np.cos(a), 0.3 * np.sin(a)]]), 0.005)


def _positions(layout: Layout) -> np.ndarray:
    return np.array([f.position for f in layout.fixtures])


def test_a_rod_above_j_s_star_gets_a_fixture_and_meets_it():
    plain = plan_fixtures(_turn(), BEAM)
    counted = plan_fixtures(_turn(), BEAM.replace(count_on_rod=True))
    assert plain.shape_cost > BEAM.cost_threshold and not plain.converged
    assert len(counted.fixtures) == len(plain.fixtures) + 1
    assert counted.shape_cost <= BEAM.cost_threshold and counted.converged
    assert any("count_on_rod" in w for w in counted.warnings)
    assert not any("stays above the threshold" in w and "beam" in w for w in counted.warnings)
    spans = np.diff([0.0, *(f.arc_length for f in counted.fixtures), counted.length])
    assert spans.min() >= BEAM.gripper - 1e-9


@pytest.mark.parametrize("seed", [3, 16, 23, 40])
def test_counting_on_the_rod_never_raises_its_cost(seed):
    plain = plan_fixtures(harness_path(seed), BEAM)
    counted = plan_fixtures(harness_path(seed), BEAM.replace(count_on_rod=True))
    assert counted.shape_cost <= plain.shape_cost + 1e-15
    assert len(counted.fixtures) >= len(plain.fixtures)
    if plain.shape_cost <= BEAM.cost_threshold:
        assert np.array_equal(_positions(counted), _positions(plain))


def test_on_the_chord_span_model_it_changes_nothing():
    chord = PlanParams(gripper=ROUTE_GRIPPER_M)
    a = plan_fixtures(_turn(), chord)
    b = plan_fixtures(_turn(), chord.replace(count_on_rod=True))
    assert np.array_equal(_positions(a), _positions(b)) and a.shape_cost == b.shape_cost


def test_the_switch_is_validated_recorded_and_set_by_the_route_feature():
    with pytest.raises(ParameterError, match="count_on_rod must be true or false"):
        PlanParams(count_on_rod=1)
    layout = plan_fixtures(_turn(), BEAM.replace(count_on_rod=True))
    again = Layout.from_dict(layout.to_dict())
    assert again.params.count_on_rod
    assert np.allclose(_positions(again), _positions(layout))
    doc = layout.to_dict()
    del doc["params"]["count_on_rod"]
    assert not Layout.from_dict(doc).params.count_on_rod
    base = PlanParams(gripper=ROUTE_GRIPPER_M)
    assert route_plan_params(base, RouteFeatures()).count_on_rod  # on by default
    assert not route_plan_params(base, RouteFeatures().without("count_on_rod")).count_on_rod
