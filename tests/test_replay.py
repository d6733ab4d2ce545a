"""``clipwright replay``: the HTML page and the Rerun file from a recording, and their errors."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from core.errors import ClipwrightError
from core.recording.rerun_writer import write_rrd
from core.tasks.events import RouteEvent
from workbench.cli import main
from workbench.replay_html import export_from_workbench

sys.path.insert(0, str(Path(__file__).parent))
from test_recording import _context, _recorded  # noqa: E402


def _rrd_text(path: Path) -> str:
    rerun = shutil.which("rerun", path=str(Path(sys.executable).parent))
    if rerun is None:
        pytest.skip("the rerun CLI of the rerun extra is not installed")
    env = {**os.environ, "RERUN_ANALYTICS": "false"}
    verify = subprocess.run([rerun, "rrd", "verify", str(path)], capture_output=True,
                            text=True, env=env, timeout=60, check=False)
    assert verify.returncode == 0, verify.stderr
    return subprocess.run([rerun, "rrd", "print", str(path)], capture_output=True,
                          text=True, env=env, timeout=60, check=True).stdout


def _rows(text: str, entity: str) -> int:
    """Rows logged to ``entity``, summed over its chunks in ``rerun rrd print``'s summary."""
    return sum(int(n) for n in re.findall(rf"with (\d+) rows \([^)]*\) - {entity} -", text))


@pytest.mark.slow
def test_replay_writes_a_rerun_file_with_arms_cable_plots_and_node_logs(tmp_path) -> None:
    pytest.importorskip("rerun")
    events = [RouteEvent(0.5, "clipped", "F1", 1, "F1 seated")]
    npz = _recorded(_context(), events).save(tmp_path / "run.npz")
    assert main(["replay", str(npz), "--rerun", str(tmp_path / "run.rrd")]) == 0
    text = _rrd_text(tmp_path / "run.rrd")
    for entity in ("/leader/panda/visual_geometries", "/follower/panda", "/arms/leader/base",
                   "/arms/follower/joints", "/cable", "/clips", "/board",
                   "/plots/leader/wrench/x", "/plots/follower/wrench_true/z",
                   "/plots/leader/stiffness/rx", "/plots/status/T", "/plots/status/C",
                   "/log/node", "/log/events"):
        assert entity in text, entity
    # One text log per node (stretch, then push_in) and one per event.
    assert _rows(text, "/log/node") == 2 and _rows(text, "/log/events") == 1
    assert _rows(text, "/plots/status/T") == 50 and _rows(text, "/cable") == 50
    assert "/arms/leader/joints - data columns: [Transform3D:child_frame" in text  # named frames


@pytest.mark.slow
def test_an_old_recording_without_context_still_gives_a_rerun_file(tmp_path) -> None:
    pytest.importorskip("rerun")
    path = write_rrd(_recorded(), tmp_path / "old.rrd")
    assert path.stat().st_size > 0


def test_without_the_extra_the_error_names_it(tmp_path, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "rerun", None)  # import rerun now raises ImportError
    with pytest.raises(ClipwrightError, match=r"clipwright\[rerun\]"):
        write_rrd(_recorded(), tmp_path / "x.rrd")


def test_replay_needs_an_output_and_a_readable_recording(tmp_path, capsys) -> None:
    npz = _recorded().save(tmp_path / "run.npz")
    assert main(["replay", str(npz)]) == 2
    assert "--html" in capsys.readouterr().err
    assert main(["replay", str(tmp_path / "missing.npz"), "--html", str(tmp_path / "a.html")]) == 2
    assert "no such recording" in capsys.readouterr().err
    assert not (tmp_path / "a.html").exists()


@pytest.mark.slow
def test_replay_writes_one_self_contained_html_file(tmp_path) -> None:
    npz = _recorded(_context()).save(tmp_path / "run.npz")
    assert main(["replay", str(npz), "--html", str(tmp_path / "run.html"), "--fps", "5"]) == 0
    html = (tmp_path / "run.html").read_text()
    assert "window.__VISER_EMBED_DATA__=" in html
    assert "http://" not in html.split("__VISER_EMBED_DATA__")[1][:200]


class _FakeState:
    """The two things the Session panel's export uses: the run on display and notifications."""

    def __init__(self, recording) -> None:
        self.source = None if recording is None else SimpleNamespace(recording=lambda: recording)
        self.notices: list[tuple[str, str, bool]] = []

    def snapshot(self):
        return SimpleNamespace(source=self.source)

    def notify(self, title, body, error=True, client_id=None) -> None:
        self.notices.append((title, body, error))


@pytest.mark.slow
def test_the_session_panel_export_writes_the_page_and_tells_the_tab(tmp_path) -> None:
    state = _FakeState(_recorded(_context()))
    export_from_workbench(state, tmp_path / "exports", "demo", client_id=1)
    deadline = time.monotonic() + 60
    while not state.notices and time.monotonic() < deadline:
        time.sleep(0.05)
    title, body, error = state.notices[0]
    assert not error and "demo.html" in body
    assert (tmp_path / "exports" / "demo.html").stat().st_size > 100_000
    empty = _FakeState(None)
    export_from_workbench(empty, tmp_path, "demo", client_id=1)
    assert empty.notices[0][2] and "no run on display" in empty.notices[0][1]
    export_from_workbench(state, tmp_path, "../evil", client_id=1)
    assert state.notices[-1][2]
