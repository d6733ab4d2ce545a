"""Sweeps of independent trials on local processes or a Dask cluster, logged and resumable.

:func:`run_sweep` submits every :class:`Trial` to an :class:`Executor`
(:func:`make_executor` reads ``--jobs`` and ``--cluster``), gathers results as they finish,
appends each to a JSON-lines log, retries trials whose worker was lost, records a trial that
raised as failed, and with ``resume`` skips what the log already holds.

The names below are imported on first use, so a command module can import
:mod:`core.sweep.options` (argparse only) without loading the executors.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "Executor": "core.sweep.executors",
    "WorkerLost": "core.sweep.executors",
    "make_executor": "core.sweep.executors",
    "run_sweep": "core.sweep.runner",
    "SweepRecord": "core.sweep.trial",
    "Trial": "core.sweep.trial",
    "run_guarded": "core.sweep.trial",
}
__all__ = ["Executor", "SweepRecord", "Trial", "WorkerLost", "make_executor", "run_guarded",
           "run_sweep"]


def __getattr__(name: str) -> object:
    """Import ``name`` from its module on first use."""
    if name not in _EXPORTS:
        raise AttributeError(f"module 'core.sweep' has no attribute {name!r}")
    return getattr(importlib.import_module(_EXPORTS[name]), name)
