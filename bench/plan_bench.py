"""Planning time against the number of samples (target: 20k samples in < 0.5 s, ~N log N).

Usage: python bench/plan_bench.py [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures

LENGTH_M = 1.0
SIZES = (1_000, 10_000, 20_000, 100_000)


def bench_shape(n_points: int) -> np.ndarray:
    """A ~0.7 m wavy stroke given as ``n_points`` vertices."""
    t = np.linspace(0.0, 1.0, n_points)
    x = 0.6 * t
    y = 0.05 * np.sin(2 * np.pi * t * 2.5) + 0.03 * np.sin(2 * np.pi * t * 0.7)
    return np.c_[x, y]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print JSON rows instead of a table")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    rows = []
    for n in SIZES:
        pts = bench_shape(n)
        # Step chosen so the planner itself works on n samples.
        length = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
        params = PlanParams(step=length / (n - 1))
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            layout = plan_fixtures(pts, params)
            times.append(time.perf_counter() - t0)
        best = min(times)
        rows.append({"samples": len(layout.points), "plan_s": best,
                     "us_per_sample": best / len(layout.points) * 1e6,
                     "fixtures": len(layout.fixtures)})
    if args.json:
        print(json.dumps(rows))
        return
    print(f"{'samples':>9} {'plan [s]':>10} {'us/sample':>10} {'fixtures':>9} {'vs N log N':>11}")
    base = rows[0]
    for r in rows:
        nlogn = (r["samples"] * np.log(r["samples"])) / (base["samples"] * np.log(base["samples"]))
        print(f"{r['samples']:>9} {r['plan_s']:>10.4f} {r['us_per_sample']:>10.2f} "
              f"{r['fixtures']:>9} {r['plan_s'] / base['plan_s'] / nlogn:>11.2f}")


if __name__ == "__main__":
    main()
