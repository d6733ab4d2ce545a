"""The simulated runs streamed to the workbench: clip fixing (stepping, status, faults), routing."""

from __future__ import annotations

import dataclasses
import multiprocessing
import os
import time

import numpy as np
import pytest

from core.errors import ParameterError
from core.experiments.clip_setup import ClipSetupParams
from core.skills import ClipFixingParams
from core.skills.motion_only import POSITION_CONTROLLED_FROM
from workbench.app import Workbench
from workbench.clip_run import CLIP_FIXING_RUN, ClipRunConfig, clip_fixing_producer
from workbench.live_source import LiveSource
from workbench.process_run import ProcessProducer
from workbench.state import Request

pytestmark = pytest.mark.slow


def _wait(predicate, timeout_s: float = 30.0, what: str = "") -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.01)


def test_the_run_pauses_after_each_primitive_and_reports_the_skills_status():
    producer = ProcessProducer(clip_fixing_producer, (ClipRunConfig.quick(),))
    source = LiveSource(producer, "clip", paced=False, start_paused=True)
    try:
        _wait(lambda: source.count() == 1, what="the first frame")
        assert source.frame(0).node == "init" and source.layout.fixtures[0].id == "F1"
        paused_at = []
        while not source.finished:
            count = source.count()
            source.run_to_next_primitive()
            _wait(lambda c=count: source.finished or (source.paused and source.count() > c))
            if not source.finished:
                paused_at.append(source.frame(source.count() - 1).node)
                time.sleep(0.05)
                assert source.paused and source.count() == len(source.recording())
        assert source.error is None
    finally:
        source.close()
    assert source.join()
    # One Step per primitive of the contact-aware skill, then the hold after its end.
    assert paused_at == ["stretch", "establish_contact", "push_in", "success"]
    rec = source.recording()
    assert rec.q_leader.shape[1] == 9 and rec.cable_board.shape[1:] == (21, 3)
    statuses = [source.status(i) for i in range(len(rec))]
    nodes = list(rec.node)
    push = nodes.index("push_in")
    # The skill entered push_in on contact: the force it read on u passed F_c, with T and C set.
    thresholds = ClipFixingParams().thresholds
    assert statuses[push].contact and statuses[push].tensity
    assert statuses[push].f_u > thresholds.F_c_N - thresholds.hysteresis_N
    assert not any(s.contact for s, n in zip(statuses, nodes, strict=True) if n == "stretch")
    # The cell's own clip state: empty until the push, seated at the end.
    assert statuses[0].seated == (False,) and statuses[-1].seated == (True,)
    assert statuses[-1].active == ""
    assert source.real_time_factor > 0.0


def test_a_simulator_fault_is_a_notification_and_the_server_goes_on(tmp_path):
    hopeless = dataclasses.replace(ClipSetupParams(), grasp_timeout_s=0.002)  # fingers can't close
    config = ClipRunConfig.quick()
    config = dataclasses.replace(
        config, experiment=dataclasses.replace(config.experiment, setup=hopeless)
    )
    wb = Workbench(port=0, sessions_dir=tmp_path, arm_detail=None, clip_run=config)
    try:
        wb.state.request(Request("start_run", None, CLIP_FIXING_RUN))
        wb.tick()
        source = wb.state.source
        _wait(lambda: source.finished, what="the failed run")
        wb.tick()
        (notice,) = [n for n in wb.notice_log if n.title == "Run stopped"]
        assert "did not close on the cable" in notice.body
        assert "SceneError" in notice.body
        wb.state.set_shape(np.array([[0.1, 0.2], [0.3, 0.25], [0.5, 0.2]]), "drawn")
        wb.settle()  # planning runs on the worker; settle ticks until it is shown
        assert wb.state.layout is not None  # still serving
    finally:
        wb.stop()


def test_stepping_in_the_workbench_follows_the_live_run_and_back(tmp_path):
    wb = Workbench(port=0, sessions_dir=tmp_path, arm_detail=None, clip_run=ClipRunConfig.quick())
    state = wb.state
    try:
        state.request(Request("start_run", None, CLIP_FIXING_RUN))
        wb.tick()
        state.step_primitive(forward=True)  # before the first frame: run to the first boundary
        source = state.source
        _wait(lambda: source.paused and source.count() > 0, what="the first primitive's end")
        wb.tick()
        assert not state.playing and state.follow
        assert state.play_index == source.count() - 1
        state.step_primitive(forward=True)
        _wait(lambda: source.paused and source.frame(source.count() - 1).node != "stretch")
        wb.tick()
        assert source.frame(state.play_index).node == "establish_contact"
        assert "node **establish_contact**" in wb.execution_panel.status.content
        newest = state.play_index
        state.step_primitive(forward=False)  # back within the frames already recorded
        wb.tick()
        assert source.frame(state.play_index).node == "stretch" and not state.follow
        state.step_primitive(forward=True)  # forward again: the recorded start, no simulation
        wb.tick()
        assert state.play_index == newest and source.count() == newest + 1
    finally:
        wb.stop()


def test_the_routing_run_streams_the_routers_cell_and_stops_on_request():
    from core.planning.params import PlanParams
    from core.planning.planner import plan_fixtures
    from core.shape.loaders import load_shape
    from core.tasks.route_scene import ASSIST_ID, END_ID
    from workbench.route_run import RouteRunConfig, routing_producer

    params = PlanParams(gripper=0.13)
    layout = plan_fixtures(load_shape("assets/shapes/route_demo.csv", scale=0.001), params)
    config = RouteRunConfig(route=RouteRunConfig().route.replace(use_perception=False))
    source = LiveSource(ProcessProducer(routing_producer, (layout, config)), "route", paced=False)
    try:
        _wait(lambda: source.count() >= 5, what="five routing frames")
        shown = source.layout
        ids = [f.id for f in shown.fixtures]
        assert ids[: len(layout.fixtures) + 1] == [ASSIST_ID] + [f.id for f in layout.fixtures]
        assert ids[len(layout.fixtures) + 1:] == [END_ID]  # the demo's end is l_g past F4
        frame, status = source.frame(4), source.status(4)
        assert frame.node == "setup" and frame.q_leader.shape == (9,)
        assert len(status.seated) == len(shown.fixtures)
        assert status.active == layout.fixtures[0].id and not status.contact
        # The router's events reach the source as they happen (the run JSON's events).
        _wait(source.events, what="the first routing event")
        assert source.events()[0]["kind"] == "setup" and source.events()[0]["time_s"] >= 0.0
        source.set_paused(True)  # Stop while paused (the old race left the child alive)
    finally:
        source.close()
        source.set_paused(True)
    assert source.join() and source.error is None  # a stop is not a fault
    assert source.stopped and not multiprocessing.active_children()


def test_the_motion_only_baseline_is_offered_with_its_own_graph():
    config = ClipRunConfig.quick(strategy="motion_only")
    source = LiveSource(clip_fixing_producer(config), "baseline", paced=False, start_paused=True)
    try:
        for node in ("stretch", POSITION_CONTROLLED_FROM):
            count = source.count()
            source.run_to_next_primitive()
            _wait(lambda c=count: source.paused and source.count() > c, what=node)
            assert source.frame(source.count() - 1).node == node
    finally:
        source.close()
    assert source.join() and source.error is None
    with pytest.raises(ParameterError, match="unknown strategy"):
        ClipRunConfig(strategy="guesswork")


def test_the_overhead_camera_streams_when_asked_for():
    producer = ProcessProducer(clip_fixing_producer, (ClipRunConfig.quick(),))
    source = LiveSource(producer, "camera", paced=False, camera=True)
    try:
        _wait(lambda: source.image()[0] >= 1 or source.finished, what="a camera image")
        version, image = source.image()
        assert source.error is None and version >= 1
        assert image.shape == (240, 320, 3) and image.dtype == np.uint8
        assert image.std() > 5.0  # a picture of the cell, not a blank buffer
        source.set_camera(False)
    finally:
        source.close()
    assert source.join()


def _exit_abruptly() -> None:
    os._exit(3)  # a crash of the child: no report, no goodbye


def test_a_child_that_dies_ends_the_run_with_its_exit_code():
    source = LiveSource(ProcessProducer(_exit_abruptly), "crash", paced=False)
    assert source.join(30.0)
    assert "ended unexpectedly (exit code 3)" in source.error
