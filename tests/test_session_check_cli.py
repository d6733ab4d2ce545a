"""``clipwright session check FILE`` and ``serve --session``: exit 0 or 2 with one line."""

from __future__ import annotations

import json
import os
import time

import numpy as np
import pytest

from core import cli
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from workbench.cli import WORKBENCH_COMMANDS
from workbench.session_store import Session, SessionStore
from workbench.synthetic_run import synthetic_recording

SHAPE = np.column_stack([np.linspace(0.05, 0.65, 30), 0.2 + 0.05 * np.sin(np.linspace(0, 6, 30))])
COMMANDS = ("workbench.serve_command", "workbench.session_command")


def _run(capsys, *argv: str) -> tuple[int, list[str], list[str]]:
    status = cli.main(list(argv), extra=COMMANDS)
    out, err = capsys.readouterr()
    return status, out.splitlines(), err.splitlines()


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sessions")
    layout = plan_fixtures(SHAPE, PlanParams())
    run = synthetic_recording(layout, rate_hz=5.0)
    SessionStore(folder).save("good", Session(shape=SHAPE, layout=layout, recording=run))
    return folder, len(layout.fixtures), len(run)


def test_session_check_is_a_workbench_command():
    assert "workbench.session_command" in WORKBENCH_COMMANDS


def test_a_valid_session_exits_0_with_one_line(capsys, saved):
    folder, fixtures, frames = saved
    status, out, err = _run(capsys, "session", "check", str(folder / "good.json"))
    assert status == 0 and err == []
    assert out == [f"{folder / 'good.json'}: valid session: {len(SHAPE)} control points, "
                   f"a layout of {fixtures} fixtures, a recording of {frames} frames"]
    status, out, _ = _run(capsys, "session", "check", "assets/sessions/example.json")
    assert status == 0 and len(out) == 1


def _bad_files(folder, good: dict) -> dict[str, str]:
    """Hostile files, each with the words its one-line error must contain."""
    (folder / "types.json").write_text(json.dumps({**good, "half_gripper": "false"}))
    (folder / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    (folder / "link.json").symlink_to("/etc/hostname")
    os.mkfifo(folder / "fifo.json")
    (folder / "norec.json").write_text(json.dumps({**good, "recording": "gone.0123abcd.npz"}))
    return {
        "types.json": "at `$.half_gripper`",
        "deep.json": "invalid session document",
        "link.json": "outside the sessions folder",
        "fifo.json": "a FIFO, not a regular file",
        "norec.json": "no such recording",
        "missing.json": "no such session file",
    }


def test_hostile_sessions_exit_2_with_one_line_at_once(capsys, saved, tmp_path):
    folder = saved[0]
    good = json.loads((folder / "good.json").read_text())
    for name, words in _bad_files(tmp_path, good).items():
        start = time.perf_counter()
        status, out, err = _run(capsys, "session", "check", str(tmp_path / name))
        assert time.perf_counter() - start < 2.0, name
        assert status == 2 and out == [] and len(err) == 1, (name, err)
        assert err[0].startswith("clipwright session: error: ") and words in err[0], err


def test_serve_refuses_a_bad_session_with_exit_2_before_starting(capsys, tmp_path):
    os.mkfifo(tmp_path / "x.json")
    status, out, err = _run(capsys, "serve", "--session", str(tmp_path / "x.json"), "--port", "0")
    assert status == 2 and out == [] and len(err) == 1 and "FIFO" in err[0]
    bad = {"schema": "clipwright.session/2", "shape": {"points": []}, "params": {"passes": 3.0}}
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    status, _, err = _run(capsys, "serve", "--session", str(tmp_path / "bad.json"), "--port", "0")
    assert status == 2 and len(err) == 1 and "at `$.params.passes`" in err[0]
