"""Every layout the planner returns builds in the cell: each clip's axis is orthogonal to u.

At a polyline's sharp corner the shape's incoming segment is far from the clip's axis; the axis
is one definition (:meth:`Layout.fixture_tangent`), used by the skill's frame and the cell.
"""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from core.planning.params import METHODS, PlanParams
from core.planning.planner import plan_fixtures
from core.shape.loaders import load_shape
from core.sim.clip import ClipParams, entry_for_hold
from core.sim.clip_build import add_clip
from core.skills.task import ClipTask
from workbench.status_trace import StatusTracker

SHAPES = sorted(p for p in Path("assets/shapes").iterdir()
                if p.suffix in (".csv", ".json", ".svg", ".png"))


def corner_polyline(turn_deg: float, leg_m: float = 0.3) -> np.ndarray:
    """Two straight legs meeting at a corner that turns the direction by ``turn_deg``."""
    a = np.deg2rad(turn_deg)
    return np.array([[0.0, 0.0], [leg_m, 0.0], [leg_m + leg_m * np.cos(a), leg_m * np.sin(a)]])


def assert_buildable(layout) -> None:
    """Every fixture makes a skill frame and a clip in a MuJoCo spec without error."""
    assert layout.fixtures
    spec = mujoco.MjSpec()
    clip = ClipParams()
    for fx in layout.fixtures:
        tangent = layout.fixture_tangent(fx)
        assert abs(float(tangent @ fx.opening)) < 1e-12
        assert np.isclose(np.linalg.norm(tangent), 1.0)
        entry = np.array([*entry_for_hold(fx.position, fx.opening, clip), 0.0])
        task = ClipTask(entry, np.array([*fx.opening, 0.0]), np.array([*tangent, 0.0]))
        assert np.allclose(task.tangent_world[:2], tangent)
        add_clip(spec, fx.id, fx.position, fx.opening, clip)
    spec.compile()
    StatusTracker(layout)  # the workbench's estimator builds one ClipTask per fixture


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("path", SHAPES, ids=lambda p: p.name)
def test_every_bundled_example_builds(path, method):
    scale = 1.0 if path.name == "route_demo.csv" else 0.001
    assert_buildable(plan_fixtures(load_shape(path, scale=scale), PlanParams(method=method)))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("turn_deg", [90.0, 135.0, -90.0, -135.0, 45.0])
def test_sharp_corners_build(turn_deg, method):
    assert_buildable(plan_fixtures(corner_polyline(turn_deg), PlanParams(method=method)))
    # Held to a tight threshold the corner gets a fixture, its axis along the legs' bisector.
    layout = plan_fixtures(corner_polyline(turn_deg),
                           PlanParams(method=method, cost_threshold=1e-5))
    assert_buildable(layout)
    corner = min(layout.fixtures, key=lambda f: np.linalg.norm(f.position - [0.3, 0.0]))
    assert np.linalg.norm(corner.position - [0.3, 0.0]) < 0.01
    half = np.deg2rad(turn_deg) / 2
    assert abs(float(layout.fixture_tangent(corner) @ [np.cos(half), np.sin(half)])) > 0.99


def test_tangent_points_along_the_shape():
    layout = plan_fixtures(corner_polyline(90.0), PlanParams(method="greedy"))
    for fx in layout.fixtures:
        i = int(np.argmin(np.abs(layout.curvature.arc_length - fx.arc_length)))
        ahead = layout.points[min(i + 1, len(layout.points) - 1)] - layout.points[max(i - 1, 0)]
        assert layout.fixture_tangent(fx) @ ahead > 0.0
