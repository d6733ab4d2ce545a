"""A run's producer in a child process, so the simulator and the workbench loop share no GIL.

In one process the simulator's Python (controller, sensing, snapshots) and the loop's scene
updates take turns on the interpreter lock: streaming to a browser cut the simulator's speed by
about a third on 2 cores. :class:`ProcessProducer` is a :data:`~workbench.run_source.FrameProducer`
that starts a spawned child, builds the real producer there (``factory(*args)``, all picklable)
and relays what it publishes to the source running it, which keeps every rule of
:class:`~workbench.live_source.LiveSource`:

- frames are acknowledged one by one and the child keeps at most :data:`WINDOW` unacknowledged,
  so a pause of the source holds the child within a few frames;
- at a primitive's end the child waits until the source's ``primitive_done`` returns (a Step
  pauses it exactly there);
- the source's camera wish is forwarded; a stop (checked while the child is still building its
  cell, too), or the source's thread ending, stops the child, which is terminated if it has not
  ended within :data:`STOP_GRACE_S`; a fault in it ends the run with the child's own
  description.
"""

from __future__ import annotations

import multiprocessing
import time
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection

import numpy as np

from core.errors import SimulationError
from core.planning.layout import Layout
from workbench.recording import Frame
from workbench.run_source import (
    CAMERA_PERIOD_S,
    FrameProducer,
    ProducerFailed,
    RunControl,
    RunStopped,
)
from workbench.status_trace import StatusSample

#: Frames the child may send ahead of the source's acknowledgements.
WINDOW = 4
#: Wall time a stopped child gets to end by itself before it is terminated, in [s].
STOP_GRACE_S = 2.0


@dataclass(frozen=True)
class ProcessProducer:
    """Runs ``factory(*args)`` (a producer) in a spawned child process (module docstring).

    Attributes:
        factory: A module-level function returning the producer (importable in the child).
        args: Its arguments (picklable).
    """

    factory: Callable[..., FrameProducer]
    args: tuple = ()

    def __call__(self, control: RunControl) -> None:
        """Start the child and relay until it is done, fails, or the source stops."""
        context = multiprocessing.get_context("spawn")
        ours, theirs = context.Pipe(duplex=True)
        child = context.Process(
            target=_child_main, args=(theirs, self.factory, self.args), daemon=True
        )
        child.start()
        theirs.close()
        try:
            _relay(ours, control, child)
        finally:
            _stop_child(ours, child)


def _relay(conn: Connection, control: RunControl, child: multiprocessing.Process) -> None:
    """Hand the child's messages to ``control`` until the child is done, fails or is stopped."""
    camera = False
    while True:
        if control.should_stop():
            raise RunStopped
        due = control.camera_due()
        if due != camera:
            camera = due
            conn.send(("camera", due))
        if not conn.poll(0.05):
            if not child.is_alive() and not conn.poll():
                raise _died(child)
            continue
        try:
            kind, *payload = conn.recv()
        except EOFError:
            raise _died(child) from None
        if kind == "done":
            return
        if kind == "error":
            raise ProducerFailed(*payload)
        _deliver(conn, control, kind, payload)


def _deliver(conn: Connection, control: RunControl, kind: str, payload: list) -> None:
    """One message of the child: published to ``control``, acknowledged where the child waits."""
    if kind == "frame":
        control.emit(*payload)
        conn.send(("ack",))
    elif kind == "boundary":
        control.primitive_done()
        conn.send(("go",))
    else:
        publish = {
            "layout": control.publish_layout,
            "phase": control.publish_phase,
            "summary": control.publish_summary,
            "event": control.publish_event,
            "image": control.publish_image,
        }
        publish[kind](*payload)


def _died(child: multiprocessing.Process) -> SimulationError:
    child.join(STOP_GRACE_S)
    return SimulationError(f"the run's process ended unexpectedly (exit code {child.exitcode})")


def _stop_child(conn: Connection, child: multiprocessing.Process) -> None:
    if child.is_alive():
        try:
            conn.send(("stop",))
        except OSError:
            pass  # the child has closed its end: it is ending anyway
        child.join(STOP_GRACE_S)
    if child.is_alive():
        child.terminate()
        child.join(STOP_GRACE_S)
    conn.close()


def _child_main(conn: Connection, factory: Callable[..., FrameProducer], args: tuple) -> None:
    """The child's whole life: build the producer, run it, report how it ended."""
    control = _ChildControl(conn)
    try:
        factory(*args)(control)
    except RunStopped:
        pass
    except Exception as exc:  # noqa: BLE001 (reported to the parent, which ends the run)
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
        return
    conn.send(("done",))


class _ChildControl:
    """The :class:`RunControl` a producer sees in the child: messages to the parent."""

    def __init__(self, conn: Connection) -> None:
        self._conn = conn
        self._unacknowledged = 0
        self._camera = False
        self._camera_at = -np.inf

    def emit(self, frame: Frame, status: StatusSample | None = None) -> None:
        self._read(block=False)
        while self._unacknowledged >= WINDOW:
            self._read(block=True)
        self._conn.send(("frame", frame, status))
        self._unacknowledged += 1

    def primitive_done(self) -> None:
        self._conn.send(("boundary",))
        while self._read(block=True) != "go":
            pass

    def publish_layout(self, layout: Layout) -> None:
        self._conn.send(("layout", layout))

    def publish_phase(self, text: str) -> None:
        self._conn.send(("phase", text))

    def publish_summary(self, text: str) -> None:
        self._conn.send(("summary", text))

    def publish_event(self, event: dict) -> None:
        self._conn.send(("event", event))

    def should_stop(self) -> bool:
        self._read(block=False)  # raises RunStopped once the parent said stop
        return False

    def camera_due(self) -> bool:
        self._read(block=False)
        return self._camera and time.perf_counter() - self._camera_at >= CAMERA_PERIOD_S

    def publish_image(self, image: np.ndarray) -> None:
        self._camera_at = time.perf_counter()
        self._conn.send(("image", image))

    def _read(self, block: bool) -> str | None:
        """Handle the parent's messages (all waiting ones, or one if blocking); the last kind."""
        kind = None
        while block or self._conn.poll():
            kind, *payload = self._conn.recv()
            if kind == "ack":
                self._unacknowledged -= 1
            elif kind == "camera":
                self._camera = bool(payload[0])
            elif kind == "stop":
                raise RunStopped
            if block:
                break
        return kind
