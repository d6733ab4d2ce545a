"""Heavy work of the workbench loop, done off the loop thread so the loop keeps answering.

Planning, parsing an upload, reading an example, a session or a recording can take seconds;
done on the loop thread they would hold every tab's updates back. :class:`Jobs` runs them on one
worker thread, one *slot* per kind of work (``plan``, ``input``). A job submitted to a slot
supersedes the one waiting there (the older never runs) and the result of one already running
(it is dropped when it arrives). The loop collects finished jobs with :meth:`Jobs.finished` and
applies them itself, so the shared state is still written in one place.

A job still running after :attr:`Jobs.budget_s` is reported once through :meth:`Jobs.overdue`
(Python cannot stop a thread; the work itself is bounded by the planner's and the loaders'
input bounds, and a newer request will replace its result).
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

#: Wall time after which a running job is reported as slow, in [s].
DEFAULT_BUDGET_S = 10.0


@dataclass(frozen=True)
class Job:
    """One piece of work.

    Attributes:
        slot: What kind of work it is; a newer job of the same slot supersedes it.
        title: How the work is named in a notification ("Planning", "Upload", ...).
        work: Called on the worker thread; its return value goes to ``apply``.
        apply: Called on the loop thread with the work's result.
        client_id: The tab that caused the work (errors go there), or None for all.
    """

    slot: str
    title: str
    work: Callable[[], Any]
    apply: Callable[[Any], None]
    client_id: int | None = None


@dataclass(frozen=True)
class Finished:
    """A job that ended: its result, or the exception it raised."""

    job: Job
    result: Any = None
    error: BaseException | None = None
    elapsed_s: float = 0.0


class Jobs:
    """One worker thread running the latest job of each slot (see the module docstring).

    Args:
        wake: Set whenever a job finishes, so the loop looks at once.
        budget_s: Wall time after which a running job counts as overdue.
    """

    def __init__(self, wake: threading.Event, budget_s: float = DEFAULT_BUDGET_S) -> None:
        self.budget_s = budget_s
        self._wake = wake
        self._lock = threading.Condition()
        self._pending: dict[str, Job] = {}  # insertion order: oldest slot first
        self._generation: dict[str, int] = {}
        self._done: deque[Finished] = deque()
        self._running: tuple[Job, int, float] | None = None
        self._overdue_reported = False
        self._closed = False
        self._thread = threading.Thread(target=self._work, name="workbench-jobs", daemon=True)
        self._thread.start()

    def submit(self, job: Job) -> None:
        """Queue ``job``, replacing any job of its slot that has not started."""
        with self._lock:
            self._pending.pop(job.slot, None)
            self._pending[job.slot] = job
            self._generation[job.slot] = self._generation.get(job.slot, 0) + 1
            self._lock.notify()

    def finished(self) -> list[Finished]:
        """Jobs that ended since the last call and were not superseded meanwhile, oldest first."""
        with self._lock:
            out = list(self._done)
            self._done.clear()
        return out

    def idle(self) -> bool:
        """Nothing waiting, nothing running, nothing finished but not collected."""
        with self._lock:
            return not self._pending and self._running is None and not self._done

    def overdue(self) -> Job | None:
        """The running job, once, when it has run longer than :attr:`budget_s`."""
        with self._lock:
            if self._running is None or self._overdue_reported:
                return None
            job, _, started = self._running
            if time.perf_counter() - started < self.budget_s:
                return None
            self._overdue_reported = True
            return job

    def close(self) -> None:
        """Stop the worker after its current job (pending jobs are dropped)."""
        with self._lock:
            self._closed = True
            self._pending.clear()
            self._lock.notify()
        self._thread.join(timeout=5.0)

    def _work(self) -> None:
        while True:
            with self._lock:
                while not self._pending and not self._closed:
                    self._lock.wait()
                if self._closed:
                    return
                slot = next(iter(self._pending))
                job = self._pending.pop(slot)
                generation = self._generation[slot]
                self._running = (job, generation, time.perf_counter())
                self._overdue_reported = False
            started = time.perf_counter()
            result, error = None, None
            try:
                result = job.work()
            except Exception as exc:  # noqa: BLE001 (handed to the loop, which reports it)
                error = exc
            with self._lock:
                self._running = None
                if self._generation[slot] == generation:
                    self._done.append(Finished(job, result, error, time.perf_counter() - started))
            self._wake.set()
