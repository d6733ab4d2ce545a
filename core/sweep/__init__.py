"""Sweeps of independent trials on local processes or a Dask cluster, logged and resumable.

:func:`run_sweep` submits every :class:`Trial` to an :class:`Executor`
(:func:`make_executor` reads ``--jobs`` and ``--cluster``), gathers results as they finish,
appends each to a JSON-lines log, retries trials whose worker was lost, records a trial that
raised as failed, and with ``resume`` skips what the log already holds.
"""

from core.sweep.executors import Executor, WorkerLost, make_executor
from core.sweep.runner import run_sweep
from core.sweep.trial import SweepRecord, Trial, run_guarded

__all__ = ["Executor", "SweepRecord", "Trial", "WorkerLost", "make_executor", "run_guarded",
           "run_sweep"]
