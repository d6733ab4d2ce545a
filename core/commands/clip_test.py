"""``clipwright clip-test``: the contact-aware clip-fixing skill against pure motion control."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from core import validate
from core.sweep.options import add_sweep_arguments

NAME = "clip-test"
HELP = (
    "Fix the cable into one 2 cm clip with the contact-aware skill and with pure motion "
    "(JSON and plot of f_u); with --trials, robustness trials of both."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the output and trial options."""
    parser.add_argument("--out", type=Path, default=None,
                        help="write the runs (or with --trials the statistics) as JSON here")
    parser.add_argument("--plot", type=Path, default=None,
                        help="write f_u over time (with --trials: the peak forces) as PNG here")
    parser.add_argument("--trials", type=int, default=None,
                        help="run this many robustness trials instead of the single test")
    parser.add_argument("--seed", type=int, default=0, help="seed of the trials [0]")
    add_sweep_arguments(parser)


def run(args: argparse.Namespace) -> int:
    """Run the test or the trials, print a summary, write the requested files."""
    validate.at_least("--jobs", args.jobs, 1)
    if args.trials is not None:
        return _run_trials(args)
    from core.experiments.clip_plot import plot_clip_test  # noqa: PLC0415  (heavy: run only)
    from core.experiments.clip_test import ClipTestConfig, run_clip_test  # noqa: PLC0415

    config = ClipTestConfig()
    result = run_clip_test(config)
    print(f"{'strategy':<14}{'success':>8}{'seated':>7}{'stages':>7}{'peak N':>8}"
          f"{'depth mm':>9}{'seat mm':>8}{'wall':>6}{'wall N':>7}{'end N':>6}{'T N':>6}"
          f"{'strain %':>9}{'t s':>6}{'est RMS N':>10}{'wall s':>7}")
    for r in result.runs:
        print(f"{r.strategy:<14}{r.success!s:>8}{r.seated!s:>7}{r.contact_stages:>7}"
              f"{r.peak_force_N:>8.2f}{r.final_depth_m * 1000:>9.2f}{r.seat_depth_m * 1000:>8.2f}"
              f"{r.back_wall_contact!s:>6}{r.peak_wall_force_N:>7.2f}{r.final_wall_force_N:>6.2f}"
              f"{r.peak_tension_N:>6.2f}{r.peak_stretch * 100:>9.2f}{r.duration_s:>6.2f}"
              f"{r.estimator_rms_N:>10.3f}{r.wall_s:>7.1f}")
    print("peak N: largest f_u read; wall N / end N: back-wall force on the cable, peak / at the "
          "end; T N: peak tension read; strain: peak cable stretch")
    if args.out is not None:
        print(f"wrote {result.write_json(args.out)}")
    if args.plot is not None:
        print(f"wrote {plot_clip_test(result, args.plot, config.skill.F_c_N)}")
    return 0


def _run_trials(args: argparse.Namespace) -> int:
    from core.experiments.clip_plot import plot_trial_peaks  # noqa: PLC0415  (heavy: run only)
    from core.experiments.trials import TrialOutcome, run_trials  # noqa: PLC0415

    validate.at_least("--trials", args.trials, 1)

    def progress(o: TrialOutcome) -> None:
        print(f"trial {o.index:>3} {o.strategy:<14} success={o.success!s:<5} "
              f"seated={o.seated!s:<5} back_wall={o.back_wall_contact!s:<5} "
              f"peak={o.peak_force_N:.2f} N wall={o.peak_wall_force_N:.2f} N ({o.final_node})",
              flush=True)

    start = time.perf_counter()
    result = run_trials(args.trials, args.seed, args.jobs, cluster=args.cluster, log=args.log,
                        resume=args.resume, progress=progress)
    wall_s = time.perf_counter() - start
    print(f"{'strategy':<14}{'n':>4}{'success':>9}{'back wall':>10}"
          f"{'peak f_u N: min':>16}{'q25':>6}{'median':>7}{'q75':>6}{'max':>6}")
    for strategy, s in result.stats.items():
        lo, q25, median, q75, hi = s.peak_quantiles_N()
        print(f"{strategy:<14}{s.n:>4}{s.success_rate:>9.0%}{s.back_wall_hits:>10}"
              f"{lo:>16.2f}{q25:>6.2f}{median:>7.2f}{q75:>6.2f}{hi:>6.2f}")
    for record in result.failed:
        print(f"trial {record.index} failed: {record.error}")
    where = args.cluster and f"the {args.cluster} Dask cluster" or f"{args.jobs} worker(s)"
    print(f"{args.trials} trials ({len(result.failed)} failed) on {where} in {wall_s:.0f} s "
          f"wall ({wall_s / args.trials:.1f} s per trial)")
    if args.out is not None:
        print(f"wrote {result.write_json(args.out)}")
    if args.plot is not None and result.outcomes:
        print(f"wrote {plot_trial_peaks(result, args.plot)}")
    return 0
