"""Run a sweep: submit every trial, gather as each finishes, log, retry lost workers, resume.

Results never depend on where a trial ran: each trial carries everything it draws from (its
seed and index, its perturbation), and the records are returned in trial order. A trial whose
worker died is submitted again up to ``max_lost`` times before it is recorded as failed; a trial
that raised is recorded as failed at once (running it again would raise again).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from tqdm import tqdm

from core import validate
from core.errors import ParameterError
from core.sweep.executors import Executor, WorkerLost
from core.sweep.log import SweepLog, check_matches
from core.sweep.trial import SweepRecord, Trial, TrialFunction

#: Times a trial may lose its worker before it is recorded as failed.
MAX_LOST = 3


def run_sweep(
    fn: TrialFunction,
    trials: Sequence[Trial],
    executor: Executor,
    *,
    log: str | os.PathLike | None = None,
    resume: bool = False,
    max_lost: int = MAX_LOST,
    progress: bool | str = True,
    on_record: Callable[[SweepRecord], None] | None = None,
) -> tuple[SweepRecord, ...]:
    """Run ``fn`` on every trial on ``executor``; return one record per trial, in index order.

    Args:
        fn: The trial function (module level, so workers can import it).
        trials: The trials (unique keys).
        executor: Where they run.
        log: JSON-lines file each record is appended to as it arrives.
        resume: Skip the trials ``log`` already holds (their logged records are returned).
        max_lost: Worker losses a trial may suffer before it is recorded as failed.
        progress: Show a tqdm bar on stderr; a string is its description.
        on_record: Called with each new record as it arrives (not the resumed ones).

    Raises:
        ParameterError: Duplicate keys, or ``resume`` without a ``log``.
        InputError: The log holds results but ``resume`` is off, or it was written for other
            trials.
    """
    validate.at_least("max_lost", max_lost, 0)
    keys = [t.key for t in trials]
    if len(set(keys)) != len(keys):
        raise ParameterError("sweep trials need unique keys")
    if resume and log is None:
        raise ParameterError("--resume needs --log, the log to continue")
    sweep_log = SweepLog(log, resume) if log is not None else None
    held = {} if sweep_log is None else sweep_log.held
    if sweep_log is not None:
        check_matches(Path(log), held, list(trials))
    done = {t.key: held[t.key] for t in trials if t.key in held}
    bar = tqdm(total=len(trials), initial=len(done), unit="trial", file=sys.stderr,
               desc=progress if isinstance(progress, str) else "sweep",
               disable=progress is False, dynamic_ncols=True)
    try:
        _gather(fn, [t for t in trials if t.key not in done], executor, done=done,
                max_lost=max_lost, arrived=lambda r: _arrived(r, sweep_log, bar, on_record))
    finally:
        bar.close()
        if sweep_log is not None:
            sweep_log.close()
    return tuple(sorted(done.values(), key=lambda r: r.index))


def _gather(fn: TrialFunction, pending: list[Trial], executor: Executor, *,
            done: dict[str, SweepRecord], max_lost: int,
            arrived: Callable[[SweepRecord], None]) -> None:
    """Run ``pending`` until each has a record, resubmitting trials whose worker was lost."""
    lost: dict[str, list[str]] = {}
    while pending:
        again: list[Trial] = []
        for trial, outcome in executor.run(fn, pending):
            reasons = lost.setdefault(trial.key, [])
            if isinstance(outcome, WorkerLost):
                reasons.append(outcome.reason)
                if len(reasons) <= max_lost:
                    again.append(trial)
                    continue
                record = SweepRecord(
                    trial.index, trial.key, trial.seed, trial.perturbation, "failed",
                    error=f"WorkerLost: {len(reasons)} times; last: {reasons[-1]}")
            else:
                record = outcome
            record = _with_attempts(record, min(1 + len(reasons), max_lost + 1))
            done[trial.key] = record
            arrived(record)
        pending = sorted(again, key=lambda t: t.index)


def _with_attempts(record: SweepRecord, attempts: int) -> SweepRecord:
    if record.attempts == attempts:
        return record
    return SweepRecord(record.index, record.key, record.seed, record.perturbation,
                       record.status, record.outcome, record.error, attempts)


def _arrived(record: SweepRecord, log: SweepLog | None, bar: tqdm,
             on_record: Callable[[SweepRecord], None] | None) -> None:
    if log is not None:
        log.append(record)
    bar.update(1)
    if not record.ok:
        bar.write(f"trial {record.key} failed: {record.error}", file=sys.stderr)
    if on_record is not None:
        on_record(record)
