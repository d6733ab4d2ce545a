"""Clip robustness trials: wall time per trial and trials per second on 1 and 2 workers.

Each configuration runs the first ``--trials`` trials of ``--seed`` (both strategies per trial,
as ``clipwright clip-test --trials``) through :func:`core.experiments.trials.run_trials`.
Wall time includes the worker pool's start; CPU time is this process's and its finished
children's, which on a shared machine tells how much of the wall time was waiting for a core.

Usage: ``python bench/clip_trials_bench.py [--trials 2] [--seed 0] [--jobs 1 2] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import os
import time

from core.experiments.trials import run_trials


def _cpu_s() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def bench(trials: int, seed: int, jobs: int) -> dict:
    """Run ``trials`` trials on ``jobs`` workers; a row of the table."""
    wall, cpu = time.perf_counter(), _cpu_s()
    result = run_trials(trials, seed, jobs)
    wall, cpu = time.perf_counter() - wall, _cpu_s() - cpu
    return {
        "jobs": jobs,
        "trials": trials,
        "wall_s": wall,
        "cpu_s": cpu,
        "wall_per_trial_s": wall / trials,
        "cpu_per_trial_s": cpu / trials,
        "trials_per_s": trials / wall,
        "success_rate": {k: s.success_rate for k, s in result.stats.items()},
    }


def main() -> None:
    """Time each worker count and print a table (or JSON)."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", type=int, default=2, help="trials per configuration [2]")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = [bench(args.trials, args.seed, jobs) for jobs in args.jobs]
    if args.json:
        print(json.dumps({"cpus": os.cpu_count(), "loadavg": os.getloadavg(), "rows": rows},
                         indent=1))
        return
    print(f"{'jobs':>4} {'trials':>6} {'wall s':>7} {'cpu s':>7} {'s/trial':>8} {'trials/s':>9}")
    for r in rows:
        print(f"{r['jobs']:>4} {r['trials']:>6} {r['wall_s']:>7.1f} {r['cpu_s']:>7.1f} "
              f"{r['wall_per_trial_s']:>8.1f} {r['trials_per_s']:>9.3f}")
    print(f"({os.cpu_count()} CPUs; os.getloadavg() = "
          f"{', '.join(f'{v:.1f}' for v in os.getloadavg())} at the end)")


if __name__ == "__main__":
    main()
