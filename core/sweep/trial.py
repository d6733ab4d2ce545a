"""One unit of a sweep and its logged result, as typed JSON values (msgspec).

A trial function takes a :class:`Trial` and returns a JSON-able dict, its outcome. The sweep
calls it through :func:`run_guarded`, so an exception inside a trial becomes a ``failed``
:class:`SweepRecord` carrying the error, and the sweep goes on.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable
from typing import Any, Literal

import msgspec

Status = Literal["ok", "failed"]


class Trial(msgspec.Struct, frozen=True):
    """What one trial runs.

    Attributes:
        index: Position in the sweep (results are reported in this order).
        key: Unique name within the sweep; the log and ``--resume`` match on it.
        seed: The sweep's seed (with ``index`` it fixes every random draw of the trial).
        perturbation: The trial's parameters, JSON-able (e.g. a clip pose error).
    """

    index: int
    key: str
    seed: int
    perturbation: dict[str, Any]


class SweepRecord(msgspec.Struct, frozen=True):
    """One trial's result: one JSON line of the log.

    Attributes:
        index: The trial's index.
        key: The trial's key.
        seed: The sweep's seed.
        perturbation: The trial's parameters.
        status: ``ok``, or ``failed`` when the trial raised or its worker was lost too often.
        outcome: What the trial function returned (None when failed).
        error: ``ExceptionType: message`` of a failed trial (None when ok).
        attempts: How many times the trial was started (1 unless a worker was lost).
    """

    index: int
    key: str
    seed: int
    perturbation: dict[str, Any]
    status: Status
    outcome: dict[str, Any] | None = None
    error: str | None = None
    attempts: int = 1

    @property
    def ok(self) -> bool:
        """Whether the trial completed."""
        return self.status == "ok"


TrialFunction = Callable[[Trial], dict[str, Any]]


def run_guarded(fn: TrialFunction, trial: Trial) -> SweepRecord:
    """Run ``fn(trial)``; any exception becomes a failed record with its type and message.

    Only :class:`Exception` is caught: a worker that dies (signal, ``os._exit``) is the
    executor's business, as it can retry the trial elsewhere.
    """
    try:
        outcome = fn(trial)
        # Round-trip through JSON now, so an outcome the log cannot hold fails here, per trial.
        outcome = msgspec.json.decode(msgspec.json.encode(outcome))
    except Exception as exc:  # noqa: BLE001  (a trial's failure is data, the sweep goes on)
        last = traceback.extract_tb(exc.__traceback__)[-1:]
        where = f" (at {last[0].filename}:{last[0].lineno})" if last else ""
        return SweepRecord(trial.index, trial.key, trial.seed, trial.perturbation, "failed",
                           error=f"{type(exc).__name__}: {exc}{where}")
    if not isinstance(outcome, dict):
        return SweepRecord(trial.index, trial.key, trial.seed, trial.perturbation, "failed",
                           error=f"TypeError: the trial returned {type(outcome).__name__}, "
                                 "not a dict")
    return SweepRecord(trial.index, trial.key, trial.seed, trial.perturbation, "ok",
                       outcome=outcome)
