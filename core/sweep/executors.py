"""Where the trials of a sweep run: this process, local worker processes, or a Dask cluster.

Every executor submits all trials at once and yields each result as it finishes (not in
submission order). A worker that dies while running a trial (killed, out of memory, a crash in
native code) yields :class:`WorkerLost` for that trial, and the runner submits it again. An
exception inside a trial never reaches the executor: :func:`core.sweep.trial.run_guarded`
turns it into a failed record in the worker.
"""

from __future__ import annotations

import itertools
import logging
from abc import ABC, abstractmethod
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import NamedTuple

from core import validate
from core.errors import InputError
from core.sweep.trial import SweepRecord, Trial, TrialFunction, run_guarded

#: Address schemes of a Dask scheduler.
_SCHEMES = ("tcp://", "tls://", "ws://", "wss://", "inproc://")
#: Seconds to wait for a Dask scheduler to answer before giving up.
CONNECT_TIMEOUT_S = 20.0


class WorkerLost(NamedTuple):
    """The worker running a trial died before it returned; ``reason`` says how."""

    reason: str


Outcome = SweepRecord | WorkerLost


class Executor(ABC):
    """Runs trial functions somewhere; a context manager that releases its workers."""

    description: str = "executor"

    @abstractmethod
    def run(self, fn: TrialFunction, trials: Sequence[Trial]) -> Iterator[tuple[Trial, Outcome]]:
        """Run ``fn`` on every trial; yield ``(trial, record or WorkerLost)`` as each ends."""

    def close(self) -> None:
        """Release the workers (the default has none)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class InProcessExecutor(Executor):
    """Trials one after the other in this process (``--jobs 1``)."""

    description = "this process"

    def run(self, fn: TrialFunction, trials: Sequence[Trial]) -> Iterator[tuple[Trial, Outcome]]:
        """See :meth:`Executor.run`."""
        for trial in trials:
            yield trial, run_guarded(fn, trial)


class ProcessPoolSweepExecutor(Executor):
    """``jobs`` local worker processes; a broken pool is replaced for the retries.

    Args:
        jobs: Worker processes (>= 2; use :class:`InProcessExecutor` for one).
    """

    def __init__(self, jobs: int) -> None:
        self.jobs = validate.at_least("jobs", jobs, 2)
        self.description = f"{jobs} local processes"
        self._pool: ProcessPoolExecutor | None = None

    def run(self, fn: TrialFunction, trials: Sequence[Trial]) -> Iterator[tuple[Trial, Outcome]]:
        """See :meth:`Executor.run`."""
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.jobs)
        futures = {self._pool.submit(run_guarded, fn, trial): trial for trial in trials}
        broken = False
        for future in as_completed(futures):
            try:
                yield futures[future], future.result()
            except BrokenProcessPool as exc:
                broken = True
                yield futures[future], WorkerLost(f"a local worker process died ({exc})")
        if broken:  # every trial still running in the dead pool was reported lost above
            self.close()

    def close(self) -> None:
        """Shut the pool down."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


class DaskExecutor(Executor):
    """A Dask distributed cluster: ``tcp://HOST:8786``, or ``local`` for a LocalCluster here.

    Args:
        address: The scheduler's address, or ``local``.
        jobs: Workers of a ``local`` cluster (one thread each; physics holds the GIL).
    """

    def __init__(self, address: str, jobs: int = 1) -> None:
        if address != "local" and not address.startswith(_SCHEMES):
            raise InputError(f"--cluster must be 'local' or a scheduler address such as "
                             f"tcp://HOST:8786, got {address!r}")
        try:
            from distributed import Client, LocalCluster  # noqa: PLC0415  (only for clusters)
        except ImportError as exc:
            raise InputError(f"--cluster needs dask[distributed] installed ({exc})") from None
        self._cluster = None
        if address == "local":
            self._cluster = LocalCluster(
                n_workers=validate.at_least("jobs", jobs, 1), threads_per_worker=1,
                processes=True, dashboard_address=None, silence_logs=logging.ERROR)
            self.description = f"a local Dask cluster of {jobs} worker(s)"
            self._client = Client(self._cluster)
            return
        try:
            self._client = Client(address, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            raise InputError(f"--cluster: no Dask scheduler answers at {address} ({exc}); "
                             "start one with `dask scheduler` and workers with "
                             f"`dask worker {address}`") from None
        self.description = f"the Dask cluster at {address}"

    def run(self, fn: TrialFunction, trials: Sequence[Trial]) -> Iterator[tuple[Trial, Outcome]]:
        """See :meth:`Executor.run` (a dead worker's task is rescheduled by Dask itself first)."""
        from distributed import as_completed as dask_completed  # noqa: PLC0415

        futures = {
            self._client.submit(run_guarded, fn, trial, pure=False,
                                key=f"trial-{trial.key}-{next(_SUBMISSIONS)}"): trial
            for trial in trials
        }
        for future in dask_completed(futures):
            trial = futures[future]
            try:
                yield trial, future.result()
            except Exception as exc:  # noqa: BLE001  (KilledWorker, lost comms: retry elsewhere)
                yield trial, WorkerLost(f"{type(exc).__name__}: {exc}")
            finally:
                future.release()

    def close(self) -> None:
        """Disconnect; a ``local`` cluster is shut down."""
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


#: Makes every Dask task key unique, also when a lost trial is submitted again.
_SUBMISSIONS = itertools.count(1)


def make_executor(jobs: int = 1, cluster: str | None = None) -> Executor:
    """The executor for ``--jobs`` and ``--cluster`` (a cluster wins; ``jobs`` sizes ``local``).

    Raises:
        ParameterError: ``jobs`` < 1.
        InputError: The cluster address is malformed or nobody answers there.
    """
    validate.at_least("--jobs", jobs, 1)
    if cluster is not None:
        return DaskExecutor(cluster, jobs)
    return InProcessExecutor() if jobs == 1 else ProcessPoolSweepExecutor(jobs)
