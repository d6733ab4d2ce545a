"""Route suite: ``clipwright route`` on >= 8 generated shapes; success rate, shape error, time.

Shapes (board frame, in [m]; all start near the left edge heading along +x, where the
assistive fixture and the cable's reserve are): corners, sines, S-curves, hooks and drawn
strokes (splines through hand-placed knots, the routing demo among them). Each shape is
planned with the route command's l_g and routed as one trial of a sweep (:mod:`core.sweep`):
``--jobs`` local processes or a Dask cluster (``--cluster tcp://HOST:8786`` or ``local``),
each row logged as it finishes (``--log rows.jsonl``) and skipped by ``--resume``.
``--seeds A-B`` routes the generated harness paths of those seeds instead
(:mod:`core.experiments.harness_paths`, each routed with its own seed); every row carries its
failure class (:mod:`core.experiments.harness_routes`). ``--paper``, ``--with NAME`` and
``--without NAME`` set the router's additions beyond the paper, for ablations.

Usage: ``python bench/route_suite.py [--jobs 2] [--cluster ADDRESS] [--log FILE] [--resume]
[--only NAME ... | --seeds A-B] [--paper] [--with NAME ...] [--without NAME ...]
[--no-perception] [--json | --markdown]``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np
from scipy.interpolate import CubicSpline

from core.errors import ClipwrightError
from core.experiments.harness_paths import harness_path
from core.experiments.harness_routes import (
    MARKDOWN_HEADER,
    TABLE_HEADER,
    format_row,
    markdown_row,
    parse_seeds,
    route_points,
)
from core.shape.curve import arc_length
from core.sweep import SweepRecord, Trial, make_executor, run_sweep
from core.sweep.options import add_sweep_arguments
from core.tasks.route_params import RouteFeatures, RouteParams

SAMPLES = 600


def _spline(knots: list[list[float]]) -> np.ndarray:
    k = np.asarray(knots, dtype=float)
    t = np.linspace(0.0, 1.0, len(k))
    slope = (k[1, 0] - k[0, 0]) * (len(k) - 1)
    return CubicSpline(t, k, bc_type=((1, [slope, 0.0]), "not-a-knot"))(
        np.linspace(0.0, 1.0, SAMPLES))


def _polyline(corners: list[list[float]], radius: float = 0.03) -> np.ndarray:
    """Straight runs with corners rounded (Chaikin), densely sampled."""
    p = np.asarray(corners, dtype=float)
    for _ in range(int(math.ceil(math.log2(max(radius, 1e-3) * 100)) + 2)):
        q = 0.75 * p[:-1] + 0.25 * p[1:]
        r = 0.25 * p[:-1] + 0.75 * p[1:]
        p = np.vstack([p[:1], np.ravel(np.column_stack([q, r])).reshape(-1, 2), p[-1:]])
    return p


def _sine(amplitude: float, periods: float) -> np.ndarray:
    x = np.linspace(0.05, 0.64, SAMPLES)
    ramp = np.clip((x - 0.05) / 0.1, 0.0, 1.0)  # level start for the assistive fixture
    return np.c_[x, 0.2 + ramp * amplitude * np.sin(2 * np.pi * periods * (x - 0.1) / 0.54)]


SHAPES: dict[str, np.ndarray] = {
    "demo_stroke": _spline([[0.05, 0.2], [0.22, 0.2], [0.34, 0.32], [0.46, 0.2], [0.58, 0.08],
                            [0.66, 0.2]]),
    "corner_l": _polyline([[0.05, 0.12], [0.4, 0.12], [0.45, 0.32]]),
    "corners_z": _polyline([[0.05, 0.1], [0.3, 0.1], [0.38, 0.3], [0.64, 0.3]]),
    "sine_low": _sine(0.06, 1.0),
    "sine_two": _sine(0.08, 1.5),
    "s_curve": _spline([[0.05, 0.28], [0.2, 0.28], [0.32, 0.2], [0.45, 0.12], [0.62, 0.12]]),
    "hook": _spline([[0.05, 0.15], [0.3, 0.15], [0.5, 0.2], [0.55, 0.3], [0.45, 0.33]]),
    "drawn_wave": _spline([[0.04, 0.25], [0.2, 0.25], [0.28, 0.34], [0.38, 0.24],
                           [0.46, 0.1], [0.56, 0.08], [0.65, 0.2]]),
}


def suite_shapes(only: list[str] | None = None) -> dict[str, np.ndarray]:
    """The suite's shapes by name (board frame, [m]); ``only`` picks some, in that order."""
    return {name: SHAPES[name] for name in (only or SHAPES)}


def seed_shapes(seeds: tuple[int, ...]) -> dict[str, np.ndarray]:
    """The generated harness paths of ``seeds``, named ``seed<S>``."""
    return {f"seed{s}": harness_path(s) for s in seeds}


def shape_trials(shapes: dict[str, np.ndarray], use_perception: bool,
                 features: RouteFeatures | None = None,
                 seeds: tuple[int, ...] | None = None) -> list[Trial]:
    """One sweep trial per shape; the perturbation carries the shape's points and options."""
    features = features or RouteFeatures()
    return [Trial(i, name, 0 if seeds is None else seeds[i],
                  {"shape": name, "points": points.tolist(), "use_perception": use_perception,
                   "features": list(features.enabled())})
            for i, (name, points) in enumerate(shapes.items())]


def run_shape(trial: Trial) -> dict:
    """Plan and route one shape; a row of the table (a routing failure is a row too)."""
    p = trial.perturbation
    on = set(p.get("features", RouteFeatures().enabled()))
    features = RouteFeatures(**{n: n in on for n in RouteFeatures.names()})
    params = RouteParams(use_perception=p["use_perception"], seed=trial.seed, features=features)
    return route_points(p["shape"], np.asarray(p["points"], dtype=float), params)


def _length_m(points: np.ndarray | None) -> float | None:
    """The path's length in [m] (None for an unknown shape)."""
    return None if points is None else float(arc_length(np.asarray(points))[-1])


def _row(record: SweepRecord) -> dict:
    if record.ok:
        return record.outcome
    return {"shape": record.key, "success": False, "error": record.error}


def main() -> None:
    """Run the suite and print a table (or JSON)."""
    parser = argparse.ArgumentParser(description=__doc__)
    add_sweep_arguments(parser, default_jobs=2)
    parser.add_argument("--only", nargs="*", choices=sorted(SHAPES))
    parser.add_argument("--seeds", help="route the generated harness paths of seeds A-B")
    parser.add_argument("--paper", action="store_true", help="every addition off")
    parser.add_argument("--without", action="append", default=[],
                        choices=RouteFeatures.names(), help="one addition off (repeatable)")
    parser.add_argument("--with", dest="with_", action="append", default=[],
                        choices=RouteFeatures.names(), help="one addition on (repeatable)")
    parser.add_argument("--no-perception", action="store_true")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--markdown", action="store_true",
                        help="print the results document's table (with --resume and a full "
                             "--log, the rows come from the log and nothing is re-run)")
    args = parser.parse_args()
    features = (RouteFeatures.paper() if args.paper else RouteFeatures()).with_(
        *args.with_).without(*args.without)
    try:
        seeds = parse_seeds(args.seeds) if args.seeds else None
        shapes = seed_shapes(seeds) if seeds else suite_shapes(args.only)
    except ClipwrightError as exc:
        sys.exit(f"route_suite: error: {exc}")
    trials = shape_trials(shapes, not args.no_perception, features, seeds)
    try:
        with make_executor(args.jobs, args.cluster) as executor:
            records = run_sweep(
                run_shape, trials, executor, log=args.log, resume=args.resume,
                progress=f"route suite ({executor.description})",
                # Each row as it lands (a run takes minutes), the table or JSON at the end.
                on_record=lambda r: print(json.dumps(_row(r)), file=sys.stderr, flush=True))
    except ClipwrightError as exc:
        sys.exit(f"route_suite: error: {exc}")
    rows = [_row(r) for r in records]
    ok = sum(r["success"] for r in rows)
    summary = {"shapes": len(rows), "success_rate": ok / len(rows)}
    if args.json:
        print(json.dumps({"summary": summary, "rows": rows}, indent=1))
        return
    if args.markdown:
        print(MARKDOWN_HEADER)
        for r in rows:
            print(markdown_row(r, _length_m(shapes.get(r["shape"]))))
        print(f"\nSuccess: {ok} of {len(rows)} ({summary['success_rate']:.0%}).")
        return
    print(TABLE_HEADER)
    for r in rows:
        print(format_row({"failure": "error", **r}))
    print(f"success {ok}/{len(rows)} = {summary['success_rate']:.0%}")


if __name__ == "__main__":
    main()
