"""Both placement methods side by side, and planning time against the number of samples.

Table 1, per shape: fixtures, J_s, converged and time for ``--method greedy`` (the paper's
Algorithm 1) and ``--method optimal`` (dynamic programming), at the default parameters and the
threshold named in the row. Table 2: the time of each method on a ~0.7 m wave resampled to
1k .. 100k samples (target: 20k samples well under a second).

Usage: python bench/plan_bench.py [--json] [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable

import numpy as np

from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.shape.loaders import load_shape

SIZES = (1_000, 10_000, 20_000, 100_000)
#: Table order: the paper's method first.
METHODS = ("greedy", "optimal")


def bench_shape(n_points: int) -> np.ndarray:
    """A ~0.7 m wavy stroke given as ``n_points`` vertices."""
    t = np.linspace(0.0, 1.0, n_points)
    x = 0.6 * t
    y = 0.05 * np.sin(2 * np.pi * t * 2.5) + 0.03 * np.sin(2 * np.pi * t * 0.7)
    return np.c_[x, y]


def noisy_l(seed: int = 2, noise_m: float = 3e-4) -> np.ndarray:
    """Two 0.3 m legs at a right angle drawn every 1 mm with Gaussian jitter."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 0.3, 301)
    pts = np.r_[np.c_[s, np.zeros_like(s)], np.c_[np.full(300, 0.3), s[1:]]]
    return pts + noise_m * rng.standard_normal(pts.shape)


def hook() -> np.ndarray:
    """A semicircle of radius 0.1 m, then 0.4 m straight."""
    a = np.linspace(np.pi, 0.0, 200)
    y = np.linspace(0.0, -0.4, 201)[1:]
    return np.r_[np.c_[0.1 * np.cos(a), 0.1 * np.sin(a)], np.c_[np.full(200, 0.1), y]]


def s_curve() -> np.ndarray:
    """Two opposite quarter-metre bends joined by a straight run."""
    t = np.linspace(0.0, 1.0, 800)
    return np.c_[0.8 * t, 0.12 * np.tanh((t - 0.5) * 8.0)]


#: (name, shape, cost threshold J_s* in m^2)
SHAPES: tuple[tuple[str, Callable[[], np.ndarray], float], ...] = (
    ("noisy L (0.3 mm jitter)", noisy_l, 2e-4),
    ("hook r 0.1 m + 0.4 m", hook, 3e-3),
    ("S curve 0.8 m", s_curve, 1e-3),
    ("wave 0.7 m", lambda: bench_shape(2000), 4e-3),
    ("polyline.csv", lambda: load_shape("assets/shapes/polyline.csv"), 4e-3),
    ("drawn_stroke.png", lambda: load_shape("assets/shapes/drawn_stroke.png"), 4e-3),
    ("route_demo.csv", lambda: load_shape("assets/shapes/route_demo.csv", scale=1.0), 4e-3),
)


def best_time(fn: Callable[[], object], repeat: int) -> tuple[float, object]:
    """(best wall time in [s], last result) over ``repeat`` runs."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def compare_rows(repeat: int) -> list[dict]:
    """One row per shape and method."""
    rows = []
    for name, make, threshold in SHAPES:
        points = make()
        for method in METHODS:
            params = PlanParams(method=method, cost_threshold=threshold)
            seconds, layout = best_time(lambda p=params: plan_fixtures(points, p), repeat)
            rows.append({"shape": name, "threshold": threshold, "method": method,
                         "fixtures": len(layout.fixtures), "shape_cost": layout.shape_cost,
                         "converged": layout.converged, "plan_s": seconds})
    return rows


def scaling_rows(repeat: int) -> list[dict]:
    """Time per method on the wave at 1k .. 100k samples."""
    rows = []
    for n in SIZES:
        pts = bench_shape(n)
        length = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
        for method in METHODS:
            # Step chosen so the planner itself works on n samples (within its bounds).
            params = PlanParams(step=max(length / (n - 1), 1e-5), method=method)
            seconds, layout = best_time(lambda p=params: plan_fixtures(pts, p), repeat)
            rows.append({"samples": len(layout.points), "method": method, "plan_s": seconds,
                         "fixtures": len(layout.fixtures), "shape_cost": layout.shape_cost})
    return rows


def main() -> None:
    """Print both tables (or JSON)."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print JSON rows instead of tables")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    compare, scaling = compare_rows(args.repeat), scaling_rows(args.repeat)
    if args.json:
        print(json.dumps({"methods": compare, "scaling": scaling}))
        return
    print(f"{'shape':<26}{'J_s* m^2':>10} | {'greedy: fix':>11}{'J_s m^2':>10}{'conv':>6}"
          f"{'ms':>7} | {'optimal: fix':>12}{'J_s m^2':>10}{'conv':>6}{'ms':>7}")
    for greedy, opt in zip(compare[::2], compare[1::2], strict=True):
        cells = [f"{r['fixtures']:>{w}}{r['shape_cost']:>10.3g}"
                 f"{'yes' if r['converged'] else 'no':>6}{r['plan_s'] * 1e3:>7.1f}"
                 for r, w in ((greedy, 11), (opt, 12))]
        print(f"{greedy['shape']:<26}{greedy['threshold']:>10.0e} | {cells[0]} | {cells[1]}")
    print()
    print(f"{'samples':>9} {'greedy s':>9} {'optimal s':>10} {'greedy fix':>11} "
          f"{'optimal fix':>12}")
    for greedy, opt in zip(scaling[::2], scaling[1::2], strict=True):
        print(f"{greedy['samples']:>9} {greedy['plan_s']:>9.3f} {opt['plan_s']:>10.3f} "
              f"{greedy['fixtures']:>11} {opt['fixtures']:>12}")


if __name__ == "__main__":
    main()
