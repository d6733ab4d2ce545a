"""The workbench server without a browser: errors become notices, the loop keeps serving."""

from __future__ import annotations

import socket
import time

import numpy as np
import pytest

from workbench import serve_command
from workbench.app import SYNTHETIC_RUN, Workbench
from workbench.session_store import SessionStore
from workbench.state import Request

SINE = np.column_stack(
    [np.linspace(0.05, 0.65, 40), 0.2 + 0.08 * np.sin(np.linspace(0.0, 3 * np.pi, 40))]
)


@pytest.fixture
def bench(tmp_path):
    wb = Workbench(port=0, sessions_dir=tmp_path, arm_detail=None)
    yield wb
    wb.stop()


def _titles(wb: Workbench) -> list[str]:
    return [n.title for n in wb.notice_log]


def test_a_shape_is_planned_and_shown(bench):
    bench.state.set_shape(SINE, "drawn")
    bench.settle()
    assert bench.state.layout is not None and bench.state.layout.fixtures
    assert "fixtures" in bench.fixtures_panel.summary.content


def test_bad_upload_is_a_notice_and_the_server_goes_on(bench):
    bench.state.request(Request("upload", None, "shape.csv", b"x,y\n1,nope\n", 0.001))
    bench.state.request(Request("upload", None, "shape.docx", b"PK\x03\x04", 0.001))
    bench.settle()
    # The newer upload superseded the older one before it ran: one notice, about the newer.
    assert _titles(bench) == ["Upload failed"]
    assert "shape.docx" in bench.notice_log[0].body
    bench.state.request(Request("upload", None, "shape.csv", b"x,y\n1,nope\n", 0.001))
    bench.settle()
    assert _titles(bench) == ["Upload failed", "Upload failed"]
    assert "shape.csv" in bench.notice_log[1].body
    bench.state.set_shape(SINE, "drawn")
    bench.settle()
    assert bench.state.layout is not None


def test_planner_failure_is_reported_once(bench):
    crossing = np.array([[0.1, 0.1], [0.4, 0.3], [0.4, 0.1], [0.1, 0.3]])  # an X: self-crossing
    bench.state.set_shape(crossing, "drawn")
    bench.settle()
    bench.state.set_params(window=11)  # the same failure again is not repeated
    bench.settle()
    assert bench.state.layout is None and bench.state.plan_error
    assert _titles(bench) == ["Planning failed"]
    assert "No layout" in bench.fixtures_panel.summary.content


def test_run_export_and_save_through_requests(bench, tmp_path):
    bench.state.request(Request("export", None, "early"))
    bench.settle()
    assert _titles(bench) == ["Export failed"]
    bench.state.set_shape(SINE, "drawn")
    bench.settle()
    bench.state.request(Request("start_run", None, SYNTHETIC_RUN))
    bench.settle()
    assert bench.state.source is not None and bench.state.playing
    # The run's producer thread may lag on a loaded machine: stop only once it has frames.
    deadline = time.monotonic() + 10.0
    while bench.state.source.count() == 0 and time.monotonic() < deadline:
        time.sleep(0.01)
    bench.state.request(Request("stop_run"))
    bench.state.request(Request("save", None, "after_run"))
    bench.state.request(Request("export", None, "after_run"))
    bench.state.request(Request("save", None, "no good"))
    bench.settle()
    # Export and save are separate worker jobs: the order of their notices may vary. On a
    # loaded machine the export's render may pass the jobs' budget and say it is slow first.
    titles = _titles(bench)[1:]
    assert sorted(t for t in titles if "stopped" not in t and not t.endswith("is slow")) == [
        "Exported", "Save failed", "Session saved"
    ]
    assert SessionStore(tmp_path).load("after_run").recording is not None
    assert (tmp_path / "exports" / "after_run.pdf").is_file()
    # A save over an existing session waits for the tab's confirmation; with it, it goes ahead.
    saved_at = (tmp_path / "after_run.json").stat().st_mtime_ns
    bench.state.request(Request("save", None, "after_run"))
    bench.settle()
    assert (tmp_path / "after_run.json").stat().st_mtime_ns == saved_at
    bench.state.request(Request("save", None, "after_run", overwrite=True))
    bench.settle()
    assert (tmp_path / "after_run.json").stat().st_mtime_ns != saved_at


def test_a_busy_port_moves_and_the_url_says_where(tmp_path):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        wb = Workbench(port=port, sessions_dir=tmp_path, arm_detail=None)
        try:
            assert wb.port != port and wb.url.endswith(f":{wb.port}")
            assert wb.server.get_host() == "127.0.0.1"
        finally:
            wb.stop()


def test_serve_rejects_an_invalid_port():
    from core.cli import main

    assert main(["serve", "--port", "70000"], extra=(serve_command,)) == 2


def test_the_camera_image_shows_only_while_asked_for(bench):
    from workbench.live_source import LiveSource
    from workbench.synthetic_run import synthetic_frames

    bench.state.set_shape(SINE, "drawn")
    bench.settle()
    picture = np.full((240, 320, 3), 90, dtype=np.uint8)

    def one_frame_with_an_image(control):
        control.emit(next(synthetic_frames(bench.state.layout)))
        control.publish_image(picture)

    source = LiveSource(one_frame_with_an_image, "camera test", paced=False)
    assert source.join()
    bench.state.set_source(source)
    bench.settle()
    assert not bench.execution_panel.image.visible  # the camera is off by default
    bench.state.set_camera(True)
    bench.settle()
    assert bench.execution_panel.image.visible
    np.testing.assert_array_equal(bench.execution_panel.image.image, picture)
    bench.state.set_camera(False)
    bench.settle()
    assert not bench.execution_panel.image.visible


def test_a_run_on_its_own_cell_shows_its_fixtures_until_the_plan_changes(bench):
    from core.experiments.clip_setup import ClipSetupParams, experiment_layout
    from workbench.run_source import ReplaySource
    from workbench.synthetic_run import synthetic_recording

    bench.state.set_shape(SINE, "drawn")
    bench.settle()
    own = experiment_layout(ClipSetupParams(), np.array([0.35, 0.2]), np.array([1.0, 0.0]))
    recording = synthetic_recording(bench.state.layout, rate_hz=5.0)
    bench.state.set_source(ReplaySource(recording, "own cell", layout=own))
    bench.settle()
    assert bench.shown_layout is own
    bench.state.set_params(window=11)
    bench.settle()
    assert bench.shown_layout is bench.state.layout and bench.state.source is not None


def test_serve_replay_opens_a_recording_and_refuses_a_bad_one(tmp_path):
    from core.errors import SessionError
    from core.planning.planner import plan_fixtures
    from workbench.synthetic_run import synthetic_recording

    recording = synthetic_recording(plan_fixtures(SINE))
    path = tmp_path / "run.npz"
    recording.save(path)
    wb = Workbench(port=0, sessions_dir=tmp_path, arm_detail=None, replay=path)
    try:
        wb.settle()
        source = wb.state.source
        assert source is not None and source.count() == len(recording) and not source.live
        assert wb.playback.index == 0 and "recorded, paused" in wb.execution_panel.status.content
    finally:
        wb.stop()
    (tmp_path / "bad.npz").write_bytes(b"not an npz")
    with pytest.raises(SessionError):
        Workbench(port=0, sessions_dir=tmp_path, arm_detail=None, replay=tmp_path / "bad.npz")
