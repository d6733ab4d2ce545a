"""A router's own recording carries the cell's geometry and its events to the viewers."""

from __future__ import annotations

import dataclasses

import pytest

from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.recording import RunRecording
from core.shape.curve import arc_length
from core.shape.loaders import load_shape
from core.tasks.route_params import RouteParams
from core.tasks.routing import Router
from core.tasks.trajectory import SpeedLimits


def _one_fixture_layout():
    layout = plan_fixtures(load_shape("assets/shapes/route_demo.csv", scale=1.0),
                           PlanParams(gripper=0.13))
    arc = arc_length(layout.points)
    keep = arc <= layout.fixtures[0].arc_length + 0.1
    return dataclasses.replace(layout, points=layout.points[keep], length=float(arc[keep][-1]),
                               fixtures=layout.fixtures[:1])


@pytest.mark.slow
def test_a_routers_recording_holds_its_cell_and_events_and_replays(tmp_path) -> None:
    params = RouteParams(use_perception=False, speed=SpeedLimits(0.25, 0.8))
    router = Router(_one_fixture_layout(), params, record=True)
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
