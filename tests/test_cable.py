import math

import mujoco
import numpy as np
import pytest

from core.errors import ParameterError
from core.sim.cable import CableParams, add_cable, configure_cable_options, resample_polyline


def _line(length, n=2, z=0.1):
    x = np.linspace(0.0, length, n)
    return np.stack([x, np.zeros_like(x), np.full_like(x, z)], axis=1)


def _compiled(params, points, **kwargs):
    spec = mujoco.MjSpec()
    configure_cable_options(spec, 1e-3)
    handle = add_cable(spec, params, points, **kwargs)
    model = spec.compile()
    data = mujoco.MjData(model)
    handle.place(model, data)
    return spec, handle, model, data


def test_default_cable_matches_the_planner_stiffness_and_mass():
    p = CableParams()
    assert p.bending_stiffness_Nm2 == pytest.approx(6e-4, rel=1e-9)
    assert p.bending_stiffness_Nm2 == pytest.approx(p.young_Pa * math.pi * p.radius_m**4 / 4)
    assert p.mass_kg == pytest.approx(0.03)
    assert p.segment_length_m > p.diameter_m


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"radius_m": -0.001}, "radius_m must be > 0"),
        ({"linear_density_kg_m": 0.0}, "linear_density_kg_m must be > 0"),
        ({"young_Pa": float("nan")}, "young_Pa must be finite"),
        ({"poisson": 0.5}, "poisson must be in"),
        ({"damping_s": -1.0}, "damping_s must be >= 0"),
        ({"n_segments": 1}, "n_segments must be an integer >= 2"),
        ({"n_segments": 300}, "longer than the diameter"),
    ],
)
def test_bad_cable_parameters_are_rejected_with_the_reason(changes, message):
    with pytest.raises(ParameterError, match=message):
        CableParams().replace(**changes)


def test_elements_shorter_than_the_diameter_name_the_largest_valid_count():
    with pytest.raises(ParameterError, match="n_segments <= 249"):
        CableParams(n_segments=250)


def test_resample_polyline_walks_equal_arc_steps_and_cuts_the_excess():
    corner = np.array([[0.0, 0.0, 0.0], [0.6, 0.0, 0.0], [0.6, 0.6, 0.0]])
    out = resample_polyline(corner, 1.0, 11)
    assert np.allclose(out[0], corner[0])
    assert np.allclose(out[-1], [0.6, 0.4, 0.0])
    assert np.allclose(out[3], [0.3, 0.0, 0.0])
    with pytest.raises(ParameterError, match="shorter than the cable"):
        resample_polyline(corner, 1.5, 11)


def test_add_cable_lays_the_vertices_along_the_polyline():
    params = CableParams(n_segments=20)
    arc = np.linspace(0.0, math.pi / 2, 200)
    radius = 1.0 / (math.pi / 2) * 1.01
    curve = np.stack([radius * np.sin(arc), radius * (1 - np.cos(arc)), 0.1 + 0 * arc], axis=1)
    _, handle, model, data = _compiled(params, curve)
    vertices = handle.vertex_positions(model, data)
    assert vertices.shape == (21, 3)
    assert np.allclose(vertices, resample_polyline(curve, 1.0, 21), atol=1e-9)
    assert handle.flex_name == "cable/rod"
    assert model.nflex == 1


def test_place_rejects_a_wrong_vertex_count():
    _, handle, model, data = _compiled(CableParams(n_segments=10), _line(1.0))
    with pytest.raises(ParameterError, match="vertex positions"):
        handle.place(model, data, np.zeros((5, 3)))


@pytest.mark.slow
def test_cable_rest_shape_is_straight_so_a_bent_layout_unbends_without_gravity():
    params = CableParams(n_segments=20, damping_s=0.01)
    bend = np.array([[0.0, 0.0, 0.1], [0.5, 0.0, 0.1], [0.5, 0.5, 0.1]])
    spec, handle, model, data = _compiled(params, bend)
    model.opt.gravity[:] = 0.0
    for _ in range(3000):
        mujoco.mj_step(model, data)
    v = handle.vertex_positions(model, data)
    end_to_end = np.linalg.norm(v[-1] - v[0])
    assert end_to_end > 0.95  # was 0.707 in the right-angle layout


@pytest.mark.slow
def test_dropped_cable_rests_on_the_floor_without_stretching():
    params = CableParams()
    spec = mujoco.MjSpec()
    configure_cable_options(spec, 1e-3)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2, 2, 0.1])
    handle = add_cable(spec, params, _line(1.0, z=0.05))
    model = spec.compile()
    data = mujoco.MjData(model)
    handle.place(model, data)
    for _ in range(1500):
        mujoco.mj_step(model, data)
    v = handle.vertex_positions(model, data)
    assert np.all(np.abs(v[:, 2] - params.radius_m) < 0.5e-3)
    length = np.linalg.norm(np.diff(v, axis=0), axis=1).sum()
    assert length == pytest.approx(params.length_m, rel=2e-3)
