"""Saves never lose data: kill -9 at every step and at random times, failures, modes, leftovers."""

from __future__ import annotations

import dataclasses
import os
import random
import signal
import stat
import time

import numpy as np
import pytest

from core import atomic
from core.atomic import write_atomic
from core.errors import SessionError
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from workbench.session_store import Session, SessionStore
from workbench.synthetic_run import synthetic_recording

SHAPE = np.column_stack([np.linspace(0.05, 0.65, 30), 0.2 + 0.05 * np.sin(np.linspace(0, 6, 30))])
#: The os calls a save makes that change the disk: a kill lands before each of them.
HOOKED = ("open", "replace", "fsync", "unlink", "close")


@pytest.fixture(scope="module")
def versions():
    """An old and a new session with recordings of different lengths (told apart on disk)."""
    layout = plan_fixtures(SHAPE, PlanParams())
    long_run = synthetic_recording(layout, rate_hz=10.0)
    short_run = synthetic_recording(layout, rate_hz=2.0)
    assert len(long_run) != len(short_run)
    old = Session(shape=SHAPE, shape_source="old", layout=layout, recording=long_run)
    new = Session(shape=SHAPE[:20], shape_source="new", layout=layout, recording=short_run)
    return old, new


def _assert_old_or_new(store: SessionStore, old: Session, new: Session) -> str:
    back = store.load("s")
    expected = {"old": old, "new": new}[back.shape_source]
    assert len(back.shape) == len(expected.shape)
    assert len(back.recording) == len(expected.recording)
    np.testing.assert_allclose(back.recording.cable_board, expected.recording.cable_board)
    return back.shape_source


def _fork(body) -> int:
    """Run ``body()`` in a forked child; return its wait status."""
    pid = os.fork()
    if pid == 0:  # the child never returns into pytest
        try:
            body()
        finally:
            os._exit(0)
    return os.waitpid(pid, 0)[1]


def _kill_at_call(n: int):
    """Patch the hooked os calls so that the ``n``-th one kills the process first."""
    calls = [0]

    def hook(function):
        def wrapped(*args, **kwargs):
            calls[0] += 1
            if calls[0] == n:
                os.kill(os.getpid(), signal.SIGKILL)
            return function(*args, **kwargs)

        return wrapped

    for name in HOOKED:
        setattr(os, name, hook(getattr(os, name)))
    return calls


@pytest.mark.slow
def test_kill_9_before_every_step_of_a_save_leaves_the_old_or_the_new_session(tmp_path, versions):
    old, new = versions
    probe = SessionStore(tmp_path / "probe")
    probe.save("s", old)
    count = [0]

    def measure():
        calls = _kill_at_call(0)
        probe.save("s", new)
        count[0] = calls[0]
        os.write(w, count[0].to_bytes(4, "little"))

    r, w = os.pipe()
    _fork(measure)
    steps = int.from_bytes(os.read(r, 4), "little")
    assert steps > 10  # opens, fsyncs and renames of two files, the folder, the old recording
    seen = set()
    for n in range(1, steps + 2):
        store = SessionStore(tmp_path / f"k{n}")
        store.save("s", old)
        status = _fork(lambda n=n, store=store: (_kill_at_call(n), store.save("s", new)))
        killed = os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL
        assert killed == (n <= steps)
        seen.add(_assert_old_or_new(store, old, new))
        store.save("s", old)  # the next save clears what the killed one left
        assert sorted(p.name for p in store.root.iterdir()) == sorted(
            ["s.json", *(p.name for p in store.recordings_of("s"))])
        assert len(store.recordings_of("s")) == 1
    assert seen == {"old", "new"}


def test_kill_9_at_random_times_while_saving_leaves_a_complete_session(tmp_path, versions):
    old, new = versions
    store = SessionStore(tmp_path)
    store.save("s", old)
    start = time.perf_counter()
    store.save("s", new)
    store.save("s", old)
    one_save_s = (time.perf_counter() - start) / 2
    rng = random.Random(18)
    seen = set()
    for _ in range(12):
        pid = os.fork()
        if pid == 0:
            while True:
                store.save("s", new)
                store.save("s", old)
        time.sleep(rng.uniform(0.0, 4.0 * one_save_s))
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        seen.add(_assert_old_or_new(store, old, new))
    assert seen  # each kill left one of the two, complete (both seen in most runs)


def test_a_document_that_cannot_be_encoded_touches_no_file(tmp_path, versions):
    """The reported loss: a NaN in the layout failed the document after the recording was gone."""
    old, new = versions
    store = SessionStore(tmp_path)
    store.save("s", old)
    before = sorted(p.name for p in tmp_path.iterdir())
    broken = dataclasses.replace(new, layout=dataclasses.replace(new.layout, shape_cost=np.nan))
    with pytest.raises(SessionError, match="cannot be saved"):
        store.save("s", broken)
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert _assert_old_or_new(store, old, new) == "old"


def test_a_failing_document_write_removes_the_new_recording_and_leaves_no_temp(
    tmp_path, versions, monkeypatch
):
    old, new = versions
    store = SessionStore(tmp_path)
    store.save("s", old)
    before = sorted(p.name for p in tmp_path.iterdir())

    def full_disk(tmp: str) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(
        "workbench.session_store.write_atomic",
        lambda path, data: atomic.write_atomic_with(path, full_disk),
    )
    with pytest.raises(OSError, match="No space"):
        store.save("s", new)
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert _assert_old_or_new(store, old, new) == "old"


@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_written_files_follow_the_umask(tmp_path, versions, umask):
    previous = os.umask(umask)
    try:
        store = SessionStore(tmp_path)
        store.save("s", versions[0])
        written = [tmp_path / "s.json", *store.recordings_of("s")]
        written.append(write_atomic(tmp_path / "x", b""))
    finally:
        os.umask(previous)
    for path in written:
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask, path


def test_a_live_run_saved_says_it_is_partial(tmp_path, versions):
    store = SessionStore(tmp_path)
    store.save("s", dataclasses.replace(versions[0], partial_run=True))
    assert store.load("s").partial_run
    store.save("s", dataclasses.replace(versions[0], recording=None, partial_run=True))
    assert not store.load("s").partial_run  # no recording, nothing partial
