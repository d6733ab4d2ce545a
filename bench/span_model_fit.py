"""How well span models predict where a routed cable lies: taut chords, clamped spans, the rod.

Routes generated harness paths planned on the paper's chords (``--without beam_spans``), keeps
the shapes whose every fixture was clipped, and compares each span's measured mean shape error
(desired samples between two supports, to the final cable) with three predictions through the
same supports (``A0`` at the shape's start, the fixtures, the shape's end):

- ``chord``: the taut chords of eq. 3;
- ``clamped``: cubic Hermite spans leaving each support along its clip's axis (``A0``'s as the
  router builds it, the end's tangent at the end);
- ``rod``: the natural cubic spline through the supports, an elastic rod through pins
  (:mod:`core.planning.beam_spans`).

Prints one row per span and the RMS and correlation of each model. Usage: ``python
bench/span_model_fit.py [--seeds 52-63] [--jobs 2]``.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from core.commands.route import ROUTE_GRIPPER_M
from core.experiments.harness_paths import harness_path
from core.experiments.harness_routes import parse_seeds
from core.planning.beam_spans import rod_through
from core.planning.layout import Layout, clip_axis
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.shape.curve import point_to_polyline
from core.tasks.route_features import RouteFeatures
from core.tasks.route_params import RouteParams
from core.tasks.route_scene import assistive_fixture


def _routed(seed: int) -> tuple[int, Layout, np.ndarray | None]:
    """Seed's chord layout and final cable (V, 2), None unless every fixture was clipped."""
    from core.tasks.routing import route  # noqa: PLC0415  (the cell loads in the worker)

    layout = plan_fixtures(harness_path(seed), PlanParams(gripper=ROUTE_GRIPPER_M))
    params = RouteParams(seed=seed, features=RouteFeatures().without("beam_spans"))
    result = route(layout, params, record=False)
    return seed, layout, result.cable_xy if all(result.clipped) else None


def _hermite(p0: np.ndarray, t0: np.ndarray, p1: np.ndarray, t1: np.ndarray) -> np.ndarray:
    """A clamped span: the cubic leaving p0 along t0 and reaching p1 along t1, (60, 2)."""
    s = np.linspace(0.0, 1.0, 60)[:, None]
    chord = float(np.linalg.norm(p1 - p0))
    return ((2 * s**3 - 3 * s**2 + 1) * p0 + (s**3 - 2 * s**2 + s) * chord * t0
            + (-2 * s**3 + 3 * s**2) * p1 + (s**3 - s**2) * chord * t1)


def span_errors(layout: Layout, cable_xy: np.ndarray) -> list[tuple[float, float, float, float]]:
    """Per span: the measured mean error and the chord, clamped and rod predictions, in [mm]."""
    points = layout.points
    step = float(np.linalg.norm(np.diff(points, axis=0), axis=1).mean())
    inner = [int(round(f.arc_length / step)) for f in layout.fixtures]
    supports = np.array([0, *inner, len(points) - 1])
    p = points[supports]
    start = assistive_fixture(layout)
    tangents = [clip_axis(start.opening, points[1] - points[0]),
                *[layout.fixture_tangent(f) for f in layout.fixtures],
                (points[-1] - points[-2]) / np.linalg.norm(points[-1] - points[-2])]
    rod = rod_through(p)
    rows = []
    for k in range(len(supports) - 1):
        desired = points[supports[k]:supports[k + 1] + 1]
        models = (p[k:k + 2], _hermite(p[k], tangents[k], p[k + 1], tangents[k + 1]), rod)
        rows.append(tuple(float(point_to_polyline(desired, c).mean() * 1e3)
                          for c in (cable_xy, *models)))
    return rows


def main() -> None:
    """Route, score the spans, print the table and each model's fit."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", default="52-63", help="generated paths A-B [52-63]")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes [2]")
    args = parser.parse_args()
    with ProcessPoolExecutor(args.jobs) as pool:
        routed = list(pool.map(_routed, parse_seeds(args.seeds)))
    rows = []
    print("seed span  measured  chord  clamped  rod   (mean error, mm)")
    for seed, layout, cable in routed:
        if cable is None:
            print(f"{seed:>4}  not every fixture clipped: left out")
            continue
        for k, row in enumerate(span_errors(layout, cable)):
            rows.append(row)
            print(f"{seed:>4} {k:>4} {row[0]:>9.1f} {row[1]:>6.1f} {row[2]:>8.1f} {row[3]:>5.1f}")
    if len(rows) < 3:
        print("too few spans to fit")
        return
    table = np.array(rows)
    for j, name in enumerate(("chord", "clamped", "rod"), start=1):
        rms = float(np.sqrt(np.mean((table[:, 0] - table[:, j]) ** 2)))
        corr = float(np.corrcoef(table[:, 0], table[:, j])[0, 1])
        print(f"{name:<8} RMS {rms:.2f} mm, correlation {corr:.2f} over {len(rows)} spans")


if __name__ == "__main__":
    main()
