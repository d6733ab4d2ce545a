"""The options every sweeping command shares: ``--jobs``, ``--cluster``, ``--log``, ``--resume``.

Argparse-level only: the executors are imported when the sweep runs.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_sweep_arguments(parser: argparse.ArgumentParser, default_jobs: int = 1) -> None:
    """Register the executor, log and resume options on ``parser``."""
    parser.add_argument("--jobs", type=int, default=default_jobs,
                        help="local worker processes (with --cluster local: Dask workers) "
                             f"[{default_jobs}]")
    parser.add_argument("--cluster", default=None, metavar="ADDRESS",
                        help="run on a Dask cluster: tcp://HOST:8786 (a `dask scheduler`), "
                             "or 'local' for a LocalCluster on this machine")
    parser.add_argument("--log", type=Path, default=None,
                        help="append each result as a JSON line (seed, perturbation, outcome) "
                             "to this file as it arrives")
    parser.add_argument("--resume", action="store_true",
                        help="skip the trials the --log already holds")
