"""The workbench loop cannot be flooded: heavy work off the loop, every error reported once.

Every bundled example and session goes through the loop as a tab would send it; sharp polyline
corners are planned and their layouts built into clip tasks (what the status trace does for the
scene); faults of any type are reported once, to the tab that caused them, and then handled.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest

from core.planning import planner
from workbench import shape_edit
from workbench.app import Workbench
from workbench.jobs import Job, Jobs
from workbench.panels.shape import example_names
from workbench.state import Request
from workbench.status_trace import StatusTracker

SESSIONS = Path(__file__).resolve().parents[1] / "assets" / "sessions"
SINE = np.column_stack(
    [np.linspace(0.05, 0.65, 40), 0.2 + 0.08 * np.sin(np.linspace(0.0, 3 * np.pi, 40))]
)
TAB = 7  # a client id standing for the tab that made the change


@pytest.fixture
def bench(tmp_path):
    wb = Workbench(port=0, sessions_dir=tmp_path, arm_detail=None)
    yield wb
    wb.stop()


def _errors(wb: Workbench) -> list:
    return [n for n in wb.notice_log if n.error]


def corner_polyline(turn_deg: float) -> np.ndarray:
    """Two 20 cm legs meeting at a corner that turns the tangent by ``turn_deg``, on the board."""
    turn = np.radians(turn_deg)
    corner = np.array([0.3, 0.12])
    start = corner - [0.2, 0.0]
    end = corner + 0.2 * np.array([np.cos(turn), np.sin(turn)])
    return np.array([start, corner, end])


@pytest.mark.parametrize("name", example_names())
def test_every_bundled_example_loads_cleanly_through_the_loop(bench, name):
    bench.state.request(Request("example", TAB, name))
    bench.settle()
    assert _errors(bench) == [], [n.body for n in _errors(bench)]
    assert [n.title for n in bench.notice_log] == ["Shape loaded"]
    assert bench.notice_log[0].client_id == TAB
    layout = bench.state.layout
    assert layout is not None and layout.fixtures, bench.state.plan_error
    StatusTracker(layout)  # the layout is one the cell's clip tasks accept


def test_the_bundled_session_loads_cleanly_through_the_loop():
    wb = Workbench(port=0, sessions_dir=SESSIONS, arm_detail=None)
    try:
        names = wb.store.names()
        assert names
        for name in names:
            wb.notice_log.clear()
            wb.state.request(Request("load", TAB, name))
            wb.settle()
            assert _errors(wb) == [], [n.body for n in _errors(wb)]
            assert [n.title for n in wb.notice_log] == ["Session loaded"]
            assert wb.state.layout is not None, wb.state.plan_error
    finally:
        wb.stop()


@pytest.mark.parametrize("turn_deg", [90.0, 135.0])
def test_polyline_corners_plan_to_a_layout_the_cell_accepts(bench, turn_deg):
    points = shape_edit.control_points_from_curve(corner_polyline(turn_deg))
    bench.state.set_shape(points, "drawn", client_id=TAB)
    bench.settle()
    assert _errors(bench) == [], [n.body for n in _errors(bench)]
    layout = bench.state.layout
    assert layout is not None and layout.fixtures, bench.state.plan_error
    StatusTracker(layout)


def test_any_planning_fault_is_reported_once_to_its_tab_then_handled(bench, monkeypatch):
    def broken(curve, params):
        raise TypeError("a bug in the planner")

    monkeypatch.setattr(planner, "plan_fixtures", broken)
    bench.state.set_shape(SINE, "drawn", client_id=TAB)
    bench.settle()
    for _ in range(20):  # later ticks must not raise it again
        bench.tick()
    errors = _errors(bench)
    assert len(errors) == 1 and errors[0].client_id == TAB
    assert errors[0].title == "Planning failed" and "TypeError" in errors[0].body
    assert bench.state.layout is None and "a bug in the planner" in bench.state.plan_error
    monkeypatch.undo()
    bench.state.set_params(TAB + 1, window=11)  # the loop still answers the next change
    bench.settle()
    assert bench.state.layout is not None and len(_errors(bench)) == 1


def test_a_fault_in_a_request_or_in_the_scene_is_reported_once(bench, monkeypatch):
    from core.shape import loaders

    monkeypatch.setattr(loaders, "load_shape_bytes", lambda *a: 1 / 0)
    bench.state.request(Request("upload", TAB, "x.csv", b"0,0\n", 0.001))
    bench.settle()
    monkeypatch.setattr(bench.scene, "show_shape", lambda *a: {}["missing"])
    bench.state.set_shape(SINE, "drawn", client_id=TAB)
    bench.settle()
    for _ in range(20):
        bench.tick()
    titles = [(n.title, n.client_id) for n in _errors(bench)]
    assert titles[0] == ("Upload failed", TAB)
    assert len(titles) == 2 and "keeps running" in titles[1][0]
    assert bench.state.layout is not None  # planning went on regardless


def test_the_loop_keeps_ticking_while_a_slow_plan_runs(bench, monkeypatch):
    real = planner.plan_fixtures
    release = threading.Event()

    def slow(curve, params):
        release.wait(10.0)
        return real(curve, params)

    monkeypatch.setattr(planner, "plan_fixtures", slow)
    bench.start()
    bench.state.set_shape(SINE, "drawn")
    time.sleep(0.2)
    seeks = bench.state.seek_version
    bench.state.seek(3)  # any state change the loop must pick up while the plan waits
    deadline = time.monotonic() + 2.0
    while bench.playback._seek_seen != seeks + 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert bench.playback._seek_seen == seeks + 1
    for window in (11, 13, 15):  # superseded while the first plan still runs
        bench.state.set_params(window=window)
    release.set()
    bench.settle()
    assert bench.state.layout is not None and bench.state.layout.params.window == 15


def test_jobs_supersede_waiting_work_and_drop_stale_results():
    wake = threading.Event()
    jobs = Jobs(wake, budget_s=0.05)
    gate = threading.Event()
    ran, applied = [], []
    try:
        jobs.submit(Job("plan", "Planning", lambda: (gate.wait(5.0), ran.append(1))[1], print))
        time.sleep(0.1)
        overdue = jobs.overdue()
        assert overdue is not None and overdue.title == "Planning"
        assert jobs.overdue() is None  # reported once
        for k in (2, 3, 4):
            jobs.submit(Job("plan", "Planning", lambda k=k: ran.append(k) or k, applied.append))
        gate.set()
        deadline = time.monotonic() + 5.0
        while not jobs.idle() and time.monotonic() < deadline:
            for done in jobs.finished():
                done.job.apply(done.result)
            time.sleep(0.01)
        assert ran == [1, 4] and applied == [4]
    finally:
        jobs.close()


def test_an_invalid_combination_of_valid_values_is_a_planning_failure_for_its_tab(bench):
    """0.5 l_g of the least gripper is below the planner's bound: reported, then recovered."""
    from core.planning.params import BOUNDS

    bench.state.set_shape(SINE, "drawn")
    bench.state.set_params(TAB, gripper=BOUNDS["gripper"].lo)
    bench.settle()
    bench.state.set_half_gripper(True, TAB)
    bench.settle()
    errors = _errors(bench)
    assert [(n.title, n.client_id) for n in errors] == [("Planning failed", TAB)]
    assert "gripper" in errors[0].body and bench.state.layout is None
    bench.state.set_half_gripper(False, TAB)
    bench.settle()
    assert bench.state.layout is not None and len(_errors(bench)) == 1


def test_the_span_model_replans_and_shows_in_the_fixtures_panel(bench):
    bench.state.set_shape(SINE, "drawn")
    bench.settle()
    chord = bench.state.layout
    assert chord.params.span_model == "chord" and bench.fixtures_panel.span_model.value == "chord"
    bench.state.set_params(TAB, span_model="beam")
    bench.settle()
    beam = bench.state.layout
    assert beam.params.span_model == "beam" and bench.fixtures_panel.span_model.value == "beam"
    assert len(beam.fixtures) == len(chord.fixtures)
    # On this sine no move pays, but each clip turns to the rod's tangent (about 12 deg here).
    turns = [float(a.opening @ b.opening) for a, b in zip(chord.fixtures, beam.fixtures,
                                                          strict=True)]
    assert max(turns) < 0.99
    assert not _errors(bench)


def test_the_end_holder_is_planned_and_shows_in_the_fixtures_panel(bench):
    bench.state.set_shape(SINE, "drawn")
    bench.state.set_params(TAB, span_model="beam")
    bench.settle()
    assert bench.state.layout.end_holder is None and not bench.fixtures_panel.end_holder.value
    bench.state.set_params(TAB, end_holder=True)
    bench.settle()
    layout = bench.state.layout
    assert layout.params.end_holder and bench.fixtures_panel.end_holder.value
    assert layout.end_holder.id == "AE"
    assert layout.length - 0.08 - 1e-9 <= layout.end_holder.arc_length <= layout.length
    bench.state.set_params(TAB, start_on_rod=True)
    bench.settle()
    assert bench.state.layout.start_holder.id == "A0" and bench.fixtures_panel.start_on_rod.value
    assert not _errors(bench)


@pytest.mark.parametrize("field", ["count_on_rod", "count_search"])
def test_counting_fixtures_on_the_rod_is_a_planner_flag_of_the_fixtures_panel(bench, field):
    bench.state.set_shape(SINE, "drawn")
    bench.state.set_params(TAB, span_model="beam")
    bench.settle()
    checkbox = getattr(bench.fixtures_panel, field)
    assert not checkbox.value
    plain = bench.state.layout
    bench.state.set_params(TAB, **{field: True})
    bench.settle()
    counted = bench.state.layout
    assert getattr(counted.params, field) and checkbox.value
    assert counted.shape_cost <= plain.shape_cost + 1e-15
    assert len(counted.fixtures) >= len(plain.fixtures)
    assert not _errors(bench)
