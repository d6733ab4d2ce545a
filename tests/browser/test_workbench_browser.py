"""The workbench driven through headless Chromium: draw, tune, step a run, save and reload."""

from __future__ import annotations

import json

import numpy as np
import pytest

from workbench.panels.fixtures import SLIDERS
from workbench.run_source import ReplaySource
from workbench.synthetic_run import synthetic_recording

pytestmark = pytest.mark.browser

SINE = np.column_stack(
    [np.linspace(0.05, 0.65, 40), 0.2 + 0.08 * np.sin(np.linspace(0.0, 3 * np.pi, 40))]
)


def _click(page, x: float, y: float) -> None:
    """A single click, spaced from the previous one so the viewer never sees a double click."""
    page.mouse.click(x, y)
    page.wait_for_timeout(350)


def _canvas_centre(page) -> tuple[float, float]:
    box = page.locator("canvas").first.bounding_box()
    return box["x"] + box["width"] / 2, box["y"] + box["height"] / 2


def _slider(page, field: str):
    index = [spec.field for spec in SLIDERS].index(field)
    return page.get_by_role("slider").nth(index)


def _use_shape(workbench, wait_until, points: np.ndarray) -> None:
    version = workbench.state.layout_version
    workbench.state.set_shape(points, "drawn")
    wait_until(lambda: workbench.state.layout_version > version, what="a layout of the test shape")
    assert workbench.state.layout is not None, workbench.state.plan_error


def test_clicks_on_the_board_add_move_and_delete_points(workbench, open_page, wait_until):
    state = workbench.state
    state.set_shape(np.zeros((0, 2)), "drawn")
    state.set_edit_mode("add")
    page = open_page()
    cx, cy = _canvas_centre(page)
    for dx in (0, -120, 120):
        _click(page, cx + dx, cy)
    wait_until(lambda: len(state.control_points) == 3, what="three clicked points")
    pts = state.control_points
    # The camera looks at the board centre, so the canvas centre ray meets M there.
    np.testing.assert_allclose(pts[0], [0.35, 0.2], atol=0.01)
    assert pts[1, 0] < pts[0, 0] < pts[2, 0]
    page.get_by_text("3 points, length").wait_for(timeout=5_000)

    state.set_edit_mode("move")
    _click(page, cx + 120, cy)  # pick the third point ...
    _click(page, cx + 120, cy - 60)  # ... and put it down further back
    wait_until(lambda: state.control_points[2, 1] > pts[2, 1] + 0.02, what="the moved point")

    state.set_edit_mode("delete")
    _click(page, cx - 120, cy)
    wait_until(lambda: len(state.control_points) == 2, what="the deleted point")
    np.testing.assert_allclose(state.control_points[0], pts[0])
    assert page.console_errors == []


def test_slider_and_half_gripper_update_the_fixtures(workbench, open_page, wait_until):
    _use_shape(workbench, wait_until, SINE)
    state = workbench.state
    page = open_page()
    before = state.layout
    version = state.layout_version
    slider = _slider(page, "gripper")
    slider.focus()
    slider.press("Home")  # the slider's minimum, 10 mm
    wait_until(lambda: state.params.gripper == pytest.approx(0.010), what="the new gripper size")
    wait_until(lambda: state.layout_version > version and state.layout is not before, what="replan")
    after = state.layout
    assert after.params.gripper == pytest.approx(0.010)
    assert len(after.fixtures) >= len(before.fixtures)
    page.get_by_text(f"{len(after.fixtures)} fixtures", exact=False).first.wait_for(timeout=5_000)

    page.get_by_role("checkbox").first.click()
    wait_until(lambda: state.half_gripper, what="the 0.5 l_g option")
    wait_until(
        lambda: state.layout is not None and state.layout.params.gripper == pytest.approx(0.005),
        what="a layout planned with half the gripper",
    )
    page.get_by_role("checkbox").first.click()
    wait_until(lambda: not state.half_gripper, what="the 0.5 l_g option off")
    assert page.console_errors == []


def test_step_through_a_clip_fixing_run_primitive_by_primitive(workbench, open_page, wait_until):
    _use_shape(workbench, wait_until, SINE)
    state = workbench.state
    recording = synthetic_recording(state.layout)
    state.set_playing(False)
    state.set_source(ReplaySource(recording, "synthetic test run"))
    page = open_page()
    starts = recording.primitive_starts()
    for k in range(1, 5):
        page.get_by_role("button", name="Next primitive ▶").click()
        wait_until(lambda k=k: state.play_index == starts[k], what=f"primitive {k}")
        node = str(recording.node[starts[k]])
        page.get_by_text(node, exact=True).first.wait_for(timeout=5_000)
    page.get_by_role("button", name="◀ Previous primitive").click()
    wait_until(lambda: state.play_index == starts[3], what="the previous primitive")
    assert not state.playing
    assert page.console_errors == []


def test_save_a_session_and_load_it_back(workbench, open_page, wait_until):
    _use_shape(workbench, wait_until, SINE)
    state = workbench.state
    state.set_source(ReplaySource(synthetic_recording(state.layout), "run"))
    page = open_page()
    boxes = page.get_by_role("textbox")
    name_box = next(
        boxes.nth(i) for i in range(boxes.count()) if boxes.nth(i).input_value() == "session"
    )
    name_box.fill("bad name!")
    name_box.press("Enter")
    page.get_by_role("button", name="Save session").click()
    page.get_by_text("invalid session name", exact=False).first.wait_for(timeout=5_000)

    name_box.fill("browser_run")
    name_box.press("Enter")
    page.get_by_role("button", name="Save session").click()
    saved = workbench.store.json_path("browser_run")
    wait_until(saved.exists, what="the saved session file")
    document = json.loads(saved.read_text())
    assert document["schema"] == "clipwright.session/1"
    assert document["recording"] == "browser_run.npz"
    frames = state.source.count()

    page.get_by_role("button", name="Clear shape").click()
    wait_until(lambda: len(state.control_points) == 0, what="the cleared shape")
    page.get_by_role("button", name="Load session").click()
    wait_until(lambda: len(state.control_points) == len(SINE), what="the loaded shape")
    np.testing.assert_allclose(state.control_points, SINE, atol=1e-9)
    wait_until(lambda: state.source is not None and state.source.count() == frames, what="replay")

    page.reload()
    page.get_by_text(f"{len(SINE)} points, length", exact=False).first.wait_for(timeout=30_000)
    other = open_page()  # a second tab sees the same state
    other.get_by_text(f"{len(SINE)} points, length", exact=False).first.wait_for(timeout=10_000)
    assert page.console_errors == [] and other.console_errors == []
