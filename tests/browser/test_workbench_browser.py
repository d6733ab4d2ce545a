"""The workbench driven through headless Chromium: draw, tune, step a run, save and reload."""

from __future__ import annotations

import json

import numpy as np
import pytest

from core.planning.params import BOUNDS
from workbench.clip_run import CLIP_FIXING_RUN
from workbench.panels.fixtures import SLIDERS
from workbench.run_source import ReplaySource
from workbench.synthetic_run import synthetic_recording

pytestmark = pytest.mark.browser

#: The contact-aware skill's nodes in the order a successful run visits them.
SKILL_NODES = ("init", "stretch", "establish_contact", "push_in", "success")
SINE = np.column_stack(
    [np.linspace(0.05, 0.65, 40), 0.2 + 0.08 * np.sin(np.linspace(0.0, 3 * np.pi, 40))]
)


def _click(page, x: float, y: float) -> None:
    """A single click, spaced from the previous one so the viewer never sees a double click."""
    page.mouse.click(x, y)
    page.wait_for_timeout(800)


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
    # ... and put it down further back, up and to the left: the drag gizmo that a pick shows
    # has its arrows and plane handle along +x and +y, and a click on it grabs the gizmo.
    _click(page, cx + 80, cy - 60)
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
    slider.press("Home")  # the slider's minimum: the planner's least gripper size
    least = BOUNDS["gripper"].lo
    wait_until(lambda: state.params.gripper == pytest.approx(least), what="the new gripper size")
    wait_until(lambda: state.layout_version > version and state.layout is not before, what="replan")
    after = state.layout
    assert after.params.gripper == pytest.approx(least)
    assert len(after.fixtures) >= len(before.fixtures)
    page.get_by_text(f"{len(after.fixtures)} fixtures", exact=False).first.wait_for(timeout=5_000)

    state.set_params(gripper=0.02)  # half of the least gripper would be below the bound
    page.get_by_role("checkbox").first.click()
    wait_until(lambda: state.half_gripper, what="the 0.5 l_g option")
    wait_until(
        lambda: state.layout is not None
        and state.layout.params.gripper == pytest.approx(0.01),
        what="a layout planned with half the gripper",
    )
    page.get_by_role("checkbox").first.click()
    wait_until(lambda: not state.half_gripper, what="the 0.5 l_g option off")
    assert page.console_errors == []


def test_step_through_a_clip_fixing_run_primitive_by_primitive(workbench, open_page, wait_until):
    """The real simulated run: each Step runs the skill to the end of one primitive, then waits."""
    state = workbench.state
    page = open_page()
    workbench.execution_panel.source.value = CLIP_FIXING_RUN
    page.get_by_role("button", name="Start run").click()
    wait_until(
        lambda: state.source is not None and state.source.name == CLIP_FIXING_RUN,
        what="the clip-fixing run",
    )
    source = state.source
    shown = []
    for _ in range(4):
        count = source.count()
        page.get_by_role("button", name="Next primitive ▶").click()
        wait_until(
            lambda c=count: (source.paused or source.finished) and source.count() > c,
            timeout_s=45.0,  # a loaded machine simulates at a fraction of real time
            what="the end of the next primitive",
        )
        node = source.frame(source.count() - 1).node
        if shown and node == shown[-1]:
            continue
        shown.append(node)
        page.get_by_text(node, exact=True).first.wait_for(timeout=5_000)
        assert not state.playing
        wait_until(lambda: state.play_index == source.count() - 1, what="the newest frame shown")
    # Each Step moved exactly one primitive on along the skill's graph.
    order = list(SKILL_NODES)
    first = order.index(shown[0])
    assert shown == order[first : first + len(shown)] and len(shown) >= 3, shown
    assert "push_in" in shown
    # The status shows the skill's own C = 1 when it entered push_in.
    push = list(source.recording().node).index("push_in")
    assert source.status(push).contact
    page.get_by_role("button", name="◀ Previous primitive").click()
    wait_until(lambda: not state.follow, what="stepping back")
    assert source.frame(state.play_index).node == shown[-2]
    page.get_by_role("button", name="Stop run").click()
    wait_until(lambda: source.finished, what="the stopped run")
    assert source.error is None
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
    assert document["schema"] == "clipwright.session/2"
    # The recording is written under a new name each save, then the document naming it.
    assert document["recording"].startswith("browser_run") and document["recording"].endswith(
        ".npz"
    )
    frames = state.source.count()

    page.get_by_role("button", name="Clear shape").click()
    page.get_by_role("button", name="Clear", exact=True).click()  # the confirmation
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
