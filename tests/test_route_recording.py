"""A router's own recording carries the cell's geometry and its events to the viewers."""

from __future__ import annotations

import pytest
from route_layouts import one_fixture_layout  # tests/ is on sys.path

from core.recording import RunRecording
from core.tasks.route_params import RouteParams
from core.tasks.routing import Router
from core.tasks.trajectory import SpeedLimits


@pytest.mark.slow
def test_a_routers_recording_holds_its_cell_and_events_and_replays(tmp_path) -> None:
    params = RouteParams(use_perception=False, speed=SpeedLimits(0.25, 0.8))
    router = Router(one_fixture_layout(), params, record=True)
    router.grasp_head()
    recording = router.recorder.recording(events=router.events)
    path = recording.save(tmp_path / "run.npz")
    loaded = RunRecording.load(path)
    assert loaded.context is not None
    assert loaded.context.shape_board.shape[1] == 2
    assert len(loaded.events) == len(router.events) > 0
    assert loaded.stiffness_leader.shape == (len(loaded.t), 6)
    from workbench.replay_html import write_replay_html  # noqa: PLC0415  (viser)

    html = write_replay_html(loaded, tmp_path / "run.html")
    assert html.stat().st_size > 10_000
