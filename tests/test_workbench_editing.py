"""Editing in the workbench: insert, delete, undo/redo, drag latency, off-board warnings, units."""

from __future__ import annotations

import statistics
import time

import numpy as np
import pytest

from core.planning.planner import plan_fixtures
from workbench import shape_edit
from workbench.app import Workbench
from workbench.board import board_size_m
from workbench.panels.fixtures import off_board_warning
from workbench.panels.shape import shape_summary
from workbench.state import WorkbenchState
from workbench.units import panel_units

SINE = np.column_stack(
    [np.linspace(0.05, 0.65, 40), 0.2 + 0.08 * np.sin(np.linspace(0.0, 3 * np.pi, 40))]
)


def test_insert_goes_into_the_nearest_segment_or_extends_an_end():
    pts = np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]])
    np.testing.assert_allclose(shape_edit.insert_point(pts, [0.15, 0.01])[2], [0.15, 0.01])
    np.testing.assert_allclose(shape_edit.insert_point(pts, [0.04, -0.01])[1], [0.04, -0.01])
    np.testing.assert_allclose(shape_edit.insert_point(pts, [-0.05, 0.0])[0], [-0.05, 0.0])
    np.testing.assert_allclose(shape_edit.insert_point(pts, [0.3, 0.0])[-1], [0.3, 0.0])
    assert len(shape_edit.insert_point(pts[:1], [0.1, 0.1])) == 2


def test_undo_and_redo_walk_the_edits_and_a_drag_is_one_step():
    state = WorkbenchState()
    for x in (0.1, 0.2, 0.3):
        state.click(np.array([x, 0.2]))
    state.set_edit_mode("move")
    state.click(np.array([0.2, 0.2]))  # pick the middle point
    for y in (0.21, 0.22, 0.25):  # a drag: three gizmo moves
        state.move_selected(np.array([0.2, y]))
    assert state.control_points[1, 1] == pytest.approx(0.25)
    assert state.undo()  # the whole drag
    assert state.control_points[1, 1] == pytest.approx(0.2)
    assert state.undo() and len(state.control_points) == 2
    assert state.redo() and len(state.control_points) == 3
    assert state.redo() and state.control_points[1, 1] == pytest.approx(0.25)
    assert not state.redo()
    state.set_edit_mode("delete")
    state.click(np.array([0.3, 0.2]))
    assert len(state.control_points) == 2
    assert state.undo() and len(state.control_points) == 3
    state.set_shape(np.zeros((0, 2)), "drawn")  # Clear is undoable too
    assert state.undo() and len(state.control_points) == 3


def test_a_drag_reaches_the_scene_quickly_while_plans_run(tmp_path):
    wb = Workbench(port=0, sessions_dir=tmp_path, arm_detail=None).start()
    try:
        wb.state.set_shape(SINE, "drawn")
        wb.settle()
        wb.state.set_edit_mode("move")
        wb.state.click(SINE[20])
        latencies = []
        for k in range(15):
            t0 = time.perf_counter()
            wb.state.move_selected(SINE[20] + [0.0, 0.002 * (k + 1)])
            deadline = t0 + 5.0
            while wb.shape_shown_at < t0 and time.perf_counter() < deadline:
                time.sleep(0.001)
            latencies.append(wb.shape_shown_at - t0)
            time.sleep(0.03)
        # Planning runs beside the loop (superseded by each move), so a move is drawn at once.
        assert statistics.median(latencies) < 0.25 and max(latencies) < 1.0, latencies
        wb.settle()
        assert wb.state.layout is not None
    finally:
        wb.stop()


def test_warnings_when_the_shape_or_a_fixture_leaves_the_board():
    length, width = board_size_m()
    inside = SINE
    assert "leaves the board" not in shape_summary(inside, "drawn")
    off = inside + [0.0, width - 0.2]  # the upper bends stick out over the board's far edge
    assert "leaves the board" in shape_summary(off, "drawn")
    layout = plan_fixtures(shape_edit.spline_through(off))
    outside = [
        f.id for f in layout.fixtures if shape_edit.outside_board(f.position[None], (length, width))
    ]
    assert outside and all(i in off_board_warning(layout)[0] for i in outside)
    assert off_board_warning(plan_fixtures(shape_edit.spline_through(inside))) == []


def test_messages_use_the_panels_units():
    assert panel_units("sag 0.0052 m over 0.31 m") == "sag 5.2 mm over 310 mm"
    assert panel_units("J_s 0.004 m^2 above 4e-3 m^2") == "J_s 40 cm² above 40 cm²"
    assert panel_units("gripper must be in 0.001..2 m") == "gripper must be in 1..2000 mm"
    assert panel_units("EI 6e-4 N m^2, 0.03 kg/m, 2 s") == "EI 6e-4 N m^2, 0.03 kg/m, 2 s"
