"""The optimal planner (``method="optimal"``): against greedy, brute force and known cases.

Objective: fewest fixtures reaching J_s <= J_s*, then least J_s; if no layout reaches J_s*,
the least J_s. "Never worse than greedy" is that objective: when greedy converges, optimal
converges with at most as many fixtures (and no higher J_s at the same count); when greedy does
not, optimal converges or ends with no higher J_s.
"""

import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core.errors import ShapeError
from core.planning.optimal import optimal_supports
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.planning.sag import BeamSag
from core.planning.shape_cost import shape_cost
from core.planning.span_table import ARC_FACTOR, grid_stride
from core.shape.curve import resample, validate_curve

GREEDY, OPTIMAL = PlanParams(method="greedy"), PlanParams(method="optimal")


def not_worse(opt, greedy) -> bool:
    """The objective's order: optimal is at least as good as greedy."""
    tol = 1e-12
    if greedy.converged:
        fewer = len(opt.fixtures) < len(greedy.fixtures)
        same = len(opt.fixtures) == len(greedy.fixtures) and opt.shape_cost <= (
            greedy.shape_cost + tol)
        return opt.converged and (fewer or same)
    return opt.converged or opt.shape_cost <= greedy.shape_cost + tol


def noisy_l(seed: int, noise_m: float) -> np.ndarray:
    """Two 0.3 m legs at a right angle, drawn every 1 mm with Gaussian jitter."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 0.3, 301)
    pts = np.r_[np.c_[s, np.zeros_like(s)], np.c_[np.full(300, 0.3), s[1:]]]
    return pts + noise_m * rng.standard_normal(pts.shape)


def hook() -> np.ndarray:
    """A semicircle of radius 0.1 m, then 0.4 m straight."""
    a = np.linspace(np.pi, 0.0, 200)
    y = np.linspace(0.0, -0.4, 201)[1:]
    return np.r_[np.c_[0.1 * np.cos(a), 0.1 * np.sin(a)], np.c_[np.full(200, 0.1), y]]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(amplitudes=st.lists(st.floats(-0.06, 0.06), min_size=1, max_size=4),
       length=st.floats(0.3, 0.8), gripper=st.floats(0.03, 0.12),
       threshold=st.floats(1e-5, 3e-3))
def test_optimal_is_never_worse_than_greedy(amplitudes, length, gripper, threshold):
    x = np.linspace(0.0, length, 500)
    y = sum(a * np.sin((k + 1) * np.pi * x / length) for k, a in enumerate(amplitudes))
    params = dict(gripper=gripper, cost_threshold=threshold)
    greedy = plan_fixtures(np.c_[x, y], GREEDY.replace(**params))
    opt = plan_fixtures(np.c_[x, y], OPTIMAL.replace(**params))
    if any("sags" in w for w in greedy.warnings):
        return  # greedy's layout breaks C(d) itself: nothing to compare against
    assert not_worse(opt, greedy), (len(opt.fixtures), opt.shape_cost, opt.converged,
                                    len(greedy.fixtures), greedy.shape_cost, greedy.converged)
    assert opt.params.method == "optimal" and greedy.params.method == "greedy"


def brute_force(points, step, gripper, d_max, threshold):
    """Lexicographic optimum over every support chain satisfying C(d), by enumeration."""
    n = points.shape[0]
    chains = []

    def extend(chain):
        last = chain[-1]
        for nxt in range(last + 1, n):
            chord = np.linalg.norm(points[nxt] - points[last])
            if (nxt - last) * step > ARC_FACTOR * d_max * (1 + 1e-9):
                break
            if chord > d_max:
                continue
            if nxt == n - 1:
                chains.append([*chain, nxt])
            elif chord >= gripper:
                extend([*chain, nxt])

    extend([0])
    scored = []
    for chain in chains:
        p = points[chain]
        gaps = np.linalg.norm(p[:, None] - p[None], axis=2) + np.eye(len(chain)) * 1e9
        gaps[0, -1] = gaps[-1, 0] = 1e9
        if len(chain) > 2 and gaps.min() < gripper:
            continue
        scored.append((len(chain) - 2, shape_cost(points, np.array(chain), step)))
    within = [c for c in scored if c[1] <= threshold]
    if within:
        return min(within)
    return min(scored, key=lambda c: (c[1], c[0]))


@pytest.mark.parametrize("seed", range(6))
def test_brute_force_confirms_the_optimum(seed):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, 200)
    raw = np.c_[0.4 * t, sum(rng.uniform(-0.04, 0.04) * np.sin((k + 1) * np.pi * t)
                             for k in range(3))]
    step = 0.016
    points = resample(validate_curve(raw, "s"), step)
    step = float(np.linalg.norm(np.diff(points, axis=0), axis=1).mean())
    gripper, d_max = 0.05, 0.15
    threshold = float(rng.uniform(2e-5, 4e-4))
    assert grid_stride(points.shape[0], step, d_max) == 1
    found = optimal_supports(points, step, gripper, d_max, threshold)
    expect = brute_force(points, step, gripper, d_max, threshold)
    assert expect is not None and found.supports is not None
    assert found.supports.size - 2 == expect[0]
    assert found.cost == pytest.approx(expect[1], rel=1e-9, abs=1e-15)
    assert found.converged == (expect[1] <= threshold)


@pytest.mark.parametrize("seed", [0, 2, 3])
def test_noisy_l_converges_where_greedy_cannot(seed):
    params = dict(cost_threshold=2e-4)
    greedy = plan_fixtures(noisy_l(seed, 3e-4), GREEDY.replace(**params))
    opt = plan_fixtures(noisy_l(seed, 3e-4), OPTIMAL.replace(**params))
    assert not greedy.converged and greedy.shape_cost > 2e-4
    assert opt.converged and opt.shape_cost <= 2e-4
    corner = min(opt.fixtures, key=lambda f: np.linalg.norm(f.position - [0.3, 0.0]))
    assert np.linalg.norm(corner.position - [0.3, 0.0]) < 0.01


def test_hook_converges_where_greedy_cannot():
    greedy = plan_fixtures(hook(), GREEDY.replace(cost_threshold=3e-3))
    opt = plan_fixtures(hook(), OPTIMAL.replace(cost_threshold=3e-3))
    assert not greedy.converged and greedy.shape_cost == pytest.approx(3.24e-3, abs=1e-5)
    assert opt.converged and opt.shape_cost <= 3e-3
    assert len(opt.fixtures) < len(greedy.fixtures)


def test_layout_satisfies_c_of_d_and_reasons_say_why():
    layout = plan_fixtures(hook(), OPTIMAL.replace(cost_threshold=3e-3))
    sup = np.array([layout.points[0], *layout.fixture_positions, layout.points[-1]])
    gaps = np.linalg.norm(sup[:, None] - sup[None], axis=2) + np.eye(len(sup)) * 1e9
    assert gaps.min() >= OPTIMAL.gripper
    d_max = BeamSag(OPTIMAL.linear_density, OPTIMAL.bending_stiffness).max_span(
        OPTIMAL.sag_limit)
    chords = np.linalg.norm(np.diff(sup, axis=0), axis=1)
    assert chords.max() <= d_max * (1 + 1e-6)
    for k, f in enumerate(layout.fixtures, start=1):
        skip = np.linalg.norm(sup[k + 1] - sup[k - 1])
        if f.reason == "sag":
            assert skip > d_max
        elif f.reason == "shape_error":
            assert skip <= d_max * (1 + 1e-6)
    assert layout.cost_history[-1] == pytest.approx(layout.shape_cost)


def test_unreachable_threshold_gives_least_cost_and_a_warning():
    opt = plan_fixtures(hook(), OPTIMAL.replace(cost_threshold=1e-6))
    greedy = plan_fixtures(hook(), GREEDY.replace(cost_threshold=1e-6))
    assert not opt.converged and opt.shape_cost <= greedy.shape_cost
    assert any("least any layout satisfying C(d)" in w for w in opt.warnings)
    assert opt.shape_cost == pytest.approx(min(opt.cost_history))


def test_a_tight_u_turn_keeps_non_consecutive_supports_apart():
    a = np.linspace(-np.pi / 2, np.pi / 2, 60)
    bend = np.c_[0.03 * np.cos(a), 0.03 * np.sin(a)]
    legs = np.linspace(-0.4, 0.0, 80)
    pts = np.r_[np.c_[legs, np.full(80, -0.03)], bend[1:-1], np.c_[legs[::-1], np.full(80, 0.03)]]
    layout = plan_fixtures(pts, OPTIMAL.replace(gripper=0.05, cost_threshold=1e-4))
    sup = np.array([layout.points[0], *layout.fixture_positions, layout.points[-1]])
    gaps = np.linalg.norm(sup[:, None] - sup[None], axis=2) + np.eye(len(sup)) * 1e9
    gaps[0, -1] = gaps[-1, 0] = 1e9
    assert gaps.min() >= 0.05 or any("closer than the gripper size" in w
                                     for w in layout.warnings)


# --- hand-drawn input --------------------------------------------------------------------------


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(amplitudes=st.lists(st.floats(-0.08, 0.08), min_size=1, max_size=3),
       jitter=st.floats(0.0, 1.0), seed=st.integers(0, 2**16))
def test_jitter_up_to_the_sample_step_is_accepted(amplitudes, jitter, seed):
    """A smooth non-crossing stroke drawn every 1 mm, jittered by up to 1 mm, plans."""
    rng = np.random.default_rng(seed)
    x = np.arange(0.0, 0.6, 0.001)
    y = sum(a * np.sin((k + 1) * np.pi * x / 0.6) for k, a in enumerate(amplitudes))
    pts = np.c_[x, y] + rng.uniform(-1.0, 1.0, (x.size, 2)) * jitter * 1e-3
    layout = plan_fixtures(validate_curve(pts, "drawn.csv"), OPTIMAL)
    assert layout.length > 0.5


@pytest.mark.parametrize("jitter", [0.0, 0.8e-3])
def test_a_figure_eight_is_rejected_with_its_location(jitter):
    rng = np.random.default_rng(1)
    t = np.linspace(-0.3 * np.pi, 1.3 * np.pi, 1500)  # through the crossing at t = 0 and pi
    pts = np.c_[0.2 * np.sin(t), 0.1 * np.sin(2 * t)]
    pts = pts + jitter * rng.standard_normal(pts.shape)
    with pytest.raises(ShapeError, match="crosses itself near") as info:
        plan_fixtures(validate_curve(pts, "eight.csv"), OPTIMAL)
    x, y = (float(v) for v in re.search(r"near \(([^,]+), ([^)]+)\)", str(info.value)).groups())
    assert abs(x) < 0.01 and abs(y) < 0.01  # the figure eight crosses at the origin


def _zigzag(rows: int) -> np.ndarray:
    i = np.arange(rows)
    return resample(np.c_[0.01 * i, 0.005 * (i % 2)], 0.005)


def _counted_layers(monkeypatch) -> list[int]:
    """Patch the DP's layer to record the cells each one computes (band rows x window)."""
    from core.planning import optimal  # noqa: PLC0415

    cells: list[int] = []
    layer = optimal._layer

    def counted(band, cost, triples, banned):
        cells.append(band.best.size)
        return layer(band, cost, triples, banned)

    monkeypatch.setattr(optimal, "_layer", counted)
    return cells


def test_the_dp_work_is_bounded_by_grid_times_window_squared(monkeypatch):
    from core.planning import optimal  # noqa: PLC0415
    from core.planning.span_table import span_table  # noqa: PLC0415

    points = _zigzag(600)  # J_s* out of reach: every support count is explored
    table = span_table(points, 0.005, 0.08, 0.25)
    unit = table.grid.size * (table.window + 1) ** 2
    cells = _counted_layers(monkeypatch)
    full = optimal_supports(points, 0.005, 0.08, 0.25, 1e-9)
    needed = sum(cells) / unit
    assert full.complete and not full.warnings and needed <= optimal.WORK_FACTOR
    monkeypatch.setattr(optimal, "WORK_FACTOR", needed / 2)
    cells.clear()
    found = optimal_supports(points, 0.005, 0.08, 0.25, 1e-9)
    assert sum(cells) <= unit * needed / 2 + table.grid.size * (table.window + 1)
    assert not found.complete and "work bound" in found.warnings[0]
    assert found.supports[0] == 0 and found.supports[-1] == points.shape[0] - 1
    chords = np.linalg.norm(np.diff(points[found.supports], axis=0), axis=1)
    assert chords.min() >= 0.08 and chords.max() <= 0.25 * (1 + 1e-9)
    assert found.cost == pytest.approx(shape_cost(points, found.supports, step=0.005))
    assert found.cost >= full.cost


def test_a_truncated_search_is_said_in_the_layout(monkeypatch):
    from core.planning import optimal  # noqa: PLC0415

    monkeypatch.setattr(optimal, "WORK_FACTOR", 0.05)
    points = _zigzag(600)
    layout = plan_fixtures(points, OPTIMAL.replace(cost_threshold=1e-9))
    greedy = plan_fixtures(points, GREEDY.replace(cost_threshold=1e-9))
    assert any("work bound" in w and "not proven optimal" in w for w in layout.warnings)
    assert not any("least any layout" in w for w in layout.warnings)
    assert layout.shape_cost <= greedy.shape_cost  # never worse than the greedy fallback
