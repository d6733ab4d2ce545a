"""Workbench logic without a browser: plane-M picking, shape edits, state, run sources, status."""

from __future__ import annotations

import time

import numpy as np
import pytest

from core.errors import ShapeError
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from workbench import shape_edit
from workbench.live_source import LiveSource
from workbench.run_source import ReplaySource, frames_producer
from workbench.state import WorkbenchState
from workbench.status_trace import StatusTracker, seated_flags
from workbench.synthetic_run import synthetic_frames, synthetic_recording

SINE = np.column_stack(
    [np.linspace(0.05, 0.65, 40), 0.2 + 0.08 * np.sin(np.linspace(0.0, 3 * np.pi, 40))]
)


@pytest.fixture(scope="module")
def layout():
    return plan_fixtures(shape_edit.spline_through(SINE), PlanParams())


def test_click_ray_meets_plane_m_where_it_should():
    xy = shape_edit.intersect_plane_m((0.1, 0.2, 1.0), (0.1, -0.2, -0.5))
    np.testing.assert_allclose(xy, [0.3, -0.2])
    assert shape_edit.intersect_plane_m((0, 0, 1), (1, 0, 0)) is None  # parallel to M
    assert shape_edit.intersect_plane_m((0, 0, 1), (0, 0, 1)) is None  # pointing away


def test_spline_passes_through_every_control_point():
    curve = shape_edit.spline_through(SINE)
    gaps = [np.linalg.norm(curve - p, axis=1).min() for p in SINE]
    assert max(gaps) < shape_edit.PREVIEW_STEP_M
    assert len(shape_edit.spline_through(SINE[:2])) > 2  # a straight segment
    assert len(shape_edit.spline_through(SINE[:1])) == 1


def test_control_points_follow_a_sparse_polyline_corner():
    corner = np.array([[0.1, 0.1], [0.4, 0.1], [0.4, 0.3]])
    curve = shape_edit.spline_through(shape_edit.control_points_from_curve(corner))
    assert np.linalg.norm(curve - [0.4, 0.1], axis=1).min() < 0.005


def test_edit_modes_add_move_and_delete():
    state = WorkbenchState()
    for x in (0.1, 0.2, 0.3):
        state.click(np.array([x, 0.2]))
    assert len(state.control_points) == 3
    state.set_edit_mode("move")
    state.click(np.array([0.205, 0.2]))  # pick the middle one ...
    assert state.selected == 1
    state.click(np.array([0.2, 0.3]))  # ... and drop it
    np.testing.assert_allclose(state.control_points[1], [0.2, 0.3])
    assert state.selected is None
    state.set_edit_mode("delete")
    state.click(np.array([0.5, 0.5]))  # nothing within reach: no change
    assert len(state.control_points) == 3
    state.click(np.array([0.1, 0.2]))
    np.testing.assert_allclose(state.control_points, [[0.2, 0.3], [0.3, 0.2]])
    with pytest.raises(ShapeError, match="edit mode"):
        state.set_edit_mode("paint")


def test_invalid_parameter_is_a_notice_not_a_change():
    state = WorkbenchState()
    version = state.params_version
    state.set_params(client_id=7, window=0)
    assert state.params.window == PlanParams().window and state.params_version == version
    (notice,) = state.take_notices()
    assert notice.client_id == 7 and "window" in notice.body


def test_half_gripper_halves_only_what_the_planner_sees():
    state = WorkbenchState()
    state.set_half_gripper(True)
    snap = state.snapshot()
    assert snap.params.gripper == pytest.approx(0.08)
    assert snap.planner_params.gripper == pytest.approx(0.04)


def test_replay_steps_primitive_by_primitive(layout):
    state = WorkbenchState()
    rec = synthetic_recording(layout)
    state.set_source(ReplaySource(rec))
    starts = rec.primitive_starts()
    state.step_primitive(forward=True)
    assert state.play_index == starts[1]
    state.step_primitive(forward=True)
    assert state.play_index == starts[2]
    state.step_primitive(forward=False)
    assert state.play_index == starts[1]


def test_live_source_pauses_at_the_next_primitive(layout):
    source = LiveSource(
        frames_producer(lambda: synthetic_frames(layout)),
        "synthetic",
        paced=False,
        start_paused=True,
    )
    try:
        time.sleep(0.05)
        assert source.count() == 1  # paused after the first frame
        source.run_to_next_primitive()
        deadline = time.monotonic() + 5
        while source.count() < 2 or source.frame(source.count() - 1).node == source.frame(0).node:
            assert time.monotonic() < deadline, "the run never reached a second primitive"
            time.sleep(0.01)
        time.sleep(0.1)
        count = source.count()
        time.sleep(0.1)
        assert source.count() == count  # paused right after the node changed
        assert source.frame(count - 1).node != source.frame(0).node
        assert not source.finished and source.paused
    finally:
        source.close()
    assert source.join() and source.finished


def test_a_failing_producer_reports_instead_of_raising(layout):
    def broken():
        yield next(synthetic_frames(layout))
        raise FloatingPointError("simulated divergence at t=0.03 s")

    source = LiveSource(frames_producer(broken), "broken", paced=False)
    deadline = time.monotonic() + 5
    while not source.finished:
        assert time.monotonic() < deadline
        time.sleep(0.01)
    assert "divergence" in source.error and source.count() == 1


def test_status_sees_contact_and_seating_in_order(layout):
    rec = synthetic_recording(layout)
    tracker = StatusTracker(layout)
    samples = [tracker.update(rec.frame(i)) for i in range(len(rec))]
    assert not any(samples[0].seated)
    assert all(samples[-1].seated)
    # Clips are seated one after the other, in layout order.
    first_seated = [
        next(k for k, s in enumerate(samples) if s.seated[j]) for j in range(len(layout.fixtures))
    ]
    assert first_seated == sorted(first_seated)
    pushing = [s for s, n in zip(samples, rec.node, strict=True) if n == "push_in"]
    assert any(s.contact for s in pushing) and max(s.f_u for s in pushing) > 5.0
    assert not any(
        s.contact for s, n in zip(samples, rec.node, strict=True) if n == "shape_tracking"
    )


def test_seated_flags_measure_distance_to_the_cable_polyline(layout):
    fx = layout.fixtures[0]
    t = np.array([-fx.opening[1], fx.opening[0]])
    cable = np.array([[*(fx.position - 0.05 * t), 0.0], [*(fx.position + 0.05 * t), 0.0]])
    assert seated_flags(layout, cable)[0]
    cable[:, :2] += 0.01 * fx.opening
    assert not seated_flags(layout, cable)[0]


def test_a_frame_not_after_the_previous_one_ends_the_run(layout):
    def stuttering():
        frame = next(synthetic_frames(layout))
        yield frame
        yield frame  # the same time again: a producer bug

    source = LiveSource(frames_producer(stuttering), "stutter", paced=False)
    assert source.join()
    assert "does not come after" in source.error and len(source.recording()) == 1


def test_a_throttled_redraw_is_delayed_never_lost():
    from workbench.panels.base import Throttle

    throttle = Throttle(0.05)
    assert throttle.due(True)
    assert not throttle.due(True)  # too soon: remembered
    assert not throttle.due(False)
    time.sleep(0.06)
    assert throttle.due(False)  # the remembered change, once the period has passed
    time.sleep(0.06)
    assert not throttle.due(False)  # nothing new


def test_a_live_run_keeps_its_primitive_starts_as_the_frames_come(layout):
    source = LiveSource(frames_producer(lambda: synthetic_frames(layout)), "starts", paced=False)
    assert source.join() and source.error is None
    rec = source.recording()
    np.testing.assert_array_equal(source.primitive_starts(), rec.primitive_starts())
    starts = rec.primitive_starts()
    assert source.step_primitive(starts[2], forward=True) == starts[3]
    assert source.step_primitive(starts[2], forward=False) == starts[1]
    assert source.step_primitive(len(rec) - 1, forward=True) == len(rec) - 1
