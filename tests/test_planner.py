"""Known answers of the paper's Algorithm 1 (``method="greedy"``) and invariants of both methods."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core.planning.layout import SCHEMA, Layout
from core.planning.params import METHODS, PlanParams
from core.planning.planner import plan_fixtures
from core.planning.sag import BeamSag
from core.planning.shape_cost import shape_cost

DEFAULT = PlanParams(method="greedy")


def supports_of(layout):
    return np.array([layout.points[0], *layout.fixture_positions, layout.points[-1]])


def test_l_shape_gets_fixture_at_corner_opening_away_from_centre():
    layout = plan_fixtures(np.array([[0.0, 0.0], [0.3, 0.0], [0.3, 0.3]]), DEFAULT)
    corner = [f for f in layout.fixtures if f.reason == "curvature"]
    assert len(corner) == 1
    assert np.linalg.norm(corner[0].position - [0.3, 0.0]) < 0.01
    # Left turn: the centre of curvature is up-left, so u points down-right.
    assert corner[0].opening @ np.array([1.0, -1.0]) / np.sqrt(2) > 0.99


def test_straight_line_gets_only_sag_fixtures_within_limit():
    layout = plan_fixtures(np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]]), DEFAULT)
    assert layout.fixtures, "a 1 m span sags far beyond 5 mm and must be split"
    assert {f.reason for f in layout.fixtures} == {"sag"}
    chords = np.linalg.norm(np.diff(supports_of(layout), axis=0), axis=1)
    sags = BeamSag(DEFAULT.linear_density, DEFAULT.bending_stiffness).sag(chords)
    assert np.all(sags <= DEFAULT.sag_limit * (1 + 1e-9))
    assert layout.converged and layout.shape_cost == pytest.approx(0.0, abs=1e-12)


def test_noise_on_a_straight_line_creates_no_curvature_fixture():
    rng = np.random.default_rng(3)
    x = np.linspace(0.0, 0.6, 600)
    pts = np.c_[x, rng.normal(0.0, 3e-4, x.size)]
    layout = plan_fixtures(pts, DEFAULT.replace(cost_threshold=1e-3))
    assert not [f for f in layout.fixtures if f.reason == "curvature"]


@pytest.mark.parametrize("noise", [0.0, 3e-4])
def test_sine_gets_fixtures_at_peaks_and_troughs(noise):
    rng = np.random.default_rng(0)
    x = np.linspace(0.0, 0.6, 600)
    pts = np.c_[x, 0.05 * np.sin(2 * np.pi * x / 0.3) + rng.normal(0.0, noise, x.size)]
    layout = plan_fixtures(pts, DEFAULT)
    bends = np.array([f.position for f in layout.fixtures if f.reason == "curvature"])
    apexes = np.array([[0.075, 0.05], [0.225, -0.05], [0.375, 0.05], [0.525, -0.05]])
    assert bends.shape == apexes.shape
    assert np.abs(bends - apexes).max() < 0.01
    for f in layout.fixtures:
        if f.reason == "curvature":
            # Peaks open upward (away from the centre below), troughs downward.
            assert np.sign(f.opening[1]) == np.sign(f.position[1])


def test_shape_cost_never_rises_and_matches_final_supports():
    x = np.linspace(0.0, 0.6, 600)
    pts = np.c_[x, 0.04 * np.sin(2 * np.pi * x / 0.5) + 0.02 * np.sin(2 * np.pi * x / 0.13)]
    layout = plan_fixtures(pts, DEFAULT.replace(gripper=0.04, cost_threshold=1e-5))
    history = np.array(layout.cost_history)
    assert history.size > 1
    assert np.all(np.diff(history) <= 1e-15)
    idx = [0, *(int(round(f.arc_length / (layout.length / (len(layout.points) - 1))))
                for f in layout.fixtures), len(layout.points) - 1]
    step = layout.length / (len(layout.points) - 1)
    assert shape_cost(layout.points, np.array(idx), step) == pytest.approx(layout.shape_cost)


def test_threshold_reached_converges_and_unreachable_warns():
    x = np.linspace(0.0, 0.6, 600)
    pts = np.c_[x, 0.05 * np.sin(2 * np.pi * x / 0.3)]
    loose = plan_fixtures(pts, DEFAULT.replace(cost_threshold=0.05))
    assert loose.converged and loose.shape_cost <= 0.05
    tight = plan_fixtures(pts, DEFAULT.replace(cost_threshold=1e-9))
    assert not tight.converged
    assert any("gripper" in w for w in tight.warnings)


def test_layout_json_has_the_contract_fields_and_round_trips(tmp_path):
    layout = plan_fixtures(np.array([[0.0, 0.0], [0.3, 0.0], [0.3, 0.3]]), DEFAULT)
    path = layout.save(tmp_path / "layout.json")
    doc = json.loads(path.read_text())
    assert doc["schema"] == SCHEMA
    assert set(doc) >= {"schema", "shape", "params", "curvature", "fixtures", "shape_cost",
                        "converged", "max_span", "warnings", "timing"}
    assert set(doc["shape"]) == {"points", "length"}
    assert set(doc["curvature"]) >= {"arc_length", "raw", "smoothed"}
    assert set(doc["fixtures"][0]) == {"id", "position", "arc_length", "opening", "reason"}
    assert set(doc["params"]) >= {"step", "window", "passes", "gripper", "sag_limit",
                                  "linear_density", "bending_stiffness", "sag_table",
                                  "cost_threshold", "scale"}
    assert "plan_s" in doc["timing"]
    again = Layout.load(path)
    assert [f.id for f in again.fixtures] == [f.id for f in layout.fixtures]
    np.testing.assert_allclose(again.points, layout.points, atol=1e-9)


def smooth_curves():
    """Random smooth open curves on a 0.6 m x 0.3 m patch: y(x) as a few random harmonics."""
    return st.tuples(
        st.lists(st.floats(-0.03, 0.03), min_size=1, max_size=4),
        st.floats(0.3, 0.6),
        st.floats(0.02, 0.1),
    )


@pytest.mark.parametrize("method", METHODS)
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(curve=smooth_curves(), gripper=st.floats(0.03, 0.1), cost=st.floats(0.0, 2e-3))
def test_constraints_hold_and_fixtures_lie_on_the_shape_in_order(curve, gripper, cost, method):
    amplitudes, length, _ = curve
    x = np.linspace(0.0, length, 400)
    y = sum(a * np.sin((k + 1) * np.pi * x / length) for k, a in enumerate(amplitudes))
    params = DEFAULT.replace(gripper=gripper, cost_threshold=cost, method=method)
    layout = plan_fixtures(np.c_[x, y], params)

    sup = supports_of(layout)
    gaps = np.linalg.norm(sup[:, None] - sup[None], axis=2) + np.eye(len(sup)) * 1e9
    assert gaps.min() >= gripper - 1e-12
    chords = np.linalg.norm(np.diff(sup, axis=0), axis=1)
    if not any("sags" in w for w in layout.warnings):
        d_max = BeamSag(params.linear_density, params.bending_stiffness).max_span(params.sag_limit)
        assert chords.max() <= d_max * (1 + 1e-6)
    s = [f.arc_length for f in layout.fixtures]
    assert s == sorted(s)
    assert [f.id for f in layout.fixtures] == [f"F{i + 1}" for i in range(len(s))]
    tangent = np.gradient(layout.points, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    for f in layout.fixtures:
        nearest = np.argmin(np.linalg.norm(layout.points - f.position, axis=1))
        assert np.linalg.norm(layout.points[nearest] - f.position) < 1e-12
        assert np.linalg.norm(f.opening) == pytest.approx(1.0)
        assert abs(f.opening @ tangent[nearest]) < 1e-9
    if layout.converged:
        assert layout.shape_cost <= cost
