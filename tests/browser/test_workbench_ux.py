"""What a new user sees in headless Chromium: examples load, plots draw, typed values stick,
runs say what they do, Stop stops, recordings replay, editing works.

One workbench and one browser for the module (tests/browser/conftest.py); each test opens its
own tab and leaves the state as a next test can use it.
"""

from __future__ import annotations

import io
import multiprocessing

import numpy as np
import pytest
from PIL import Image

from core.tasks.events import RouteEvent
from workbench.clip_run import CLIP_FIXING_RUN
from workbench.live_source import LiveSource
from workbench.panels.fixtures import SLIDERS
from workbench.panels.shape import example_names
from workbench.request_handler import SYNTHETIC_RUN
from workbench.robots import FADED_OPACITY
from workbench.synthetic_run import synthetic_frames, synthetic_recording

pytestmark = pytest.mark.browser

SINE = np.column_stack(
    [np.linspace(0.05, 0.65, 40), 0.2 + 0.08 * np.sin(np.linspace(0.0, 3 * np.pi, 40))]
)


def _use_shape(workbench, wait_until, points: np.ndarray) -> None:
    version = workbench.state.layout_version
    workbench.state.set_shape(points, "drawn")
    wait_until(lambda: workbench.state.layout_version > version, what="a layout of the shape")
    assert workbench.state.layout is not None, workbench.state.plan_error


def _text(page) -> str:
    return page.evaluate("document.body.innerText")


def _coloured_pixels(png: bytes, rgb: tuple[int, int, int], tolerance: int = 40) -> int:
    pixels = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    return int(np.count_nonzero(np.abs(pixels - rgb).max(axis=2) <= tolerance))


def _number_box(page, workbench, field: str):
    """The number box viser draws beside the slider of ``field``."""
    uuid = workbench.fixtures_panel.sliders[field]._impl.uuid
    return page.locator(f"[id='{uuid}'] ~ div input")


def test_every_example_loads_with_at_most_one_notification(workbench, open_page, wait_until):
    page = open_page()
    for name in example_names():
        before = len(workbench.notice_log)
        version = workbench.state.layout_version
        workbench.shape_panel.example.value = name
        page.get_by_role("button", name="Load example").click()
        wait_until(lambda v=version: workbench.state.layout_version > v, what=f"{name} planned")
        page.wait_for_timeout(300)  # any late notification of this example
        notices = list(workbench.notice_log)[before:]
        assert len(notices) <= 1 and not any(n.error for n in notices), (name, notices)
        assert workbench.state.layout is not None, (name, workbench.state.plan_error)
        page.get_by_text(f"source: example:{name}").first.wait_for(timeout=5_000)
    text = _text(page)
    assert "Internal error" not in text and "failed" not in text
    assert page.console_errors == []


def test_the_roc_and_force_plots_draw_on_numeric_axes(workbench, open_page, wait_until):
    _use_shape(workbench, wait_until, SINE)
    page = open_page()
    roc = page.locator(".uplot canvas").nth(0)
    roc.scroll_into_view_if_needed()
    page.wait_for_timeout(500)
    assert _coloured_pixels(roc.screenshot(), (31, 119, 180)) > 100  # the smoothed ROC curve
    assert _coloured_pixels(roc.screenshot(), (214, 39, 40)) > 10  # the extrema markers
    workbench.execution_panel.source.value = SYNTHETIC_RUN
    page.get_by_role("button", name="Start run").click()
    wait_until(
        lambda: workbench.state.source is not None and workbench.state.source.count() > 60,
        what="60 frames of the synthetic run",
    )
    forces = page.locator(".uplot canvas").nth(1)
    forces.scroll_into_view_if_needed()
    page.wait_for_timeout(800)
    assert _coloured_pixels(forces.screenshot(), (214, 39, 40)) > 20  # f_u
    text = _text(page)
    assert "1/1/70" not in text and "12:00" not in text
    # Axis ticks are drawn on the canvas: ask uPlot itself that no x scale is a time scale.
    x_scales = page.evaluate(
        "Object.values(window.__viserTestpoints.uplots).map(u => u.chart.scales.x.time)"
    )
    assert x_scales == [False, False]
    page.get_by_role("button", name="Stop run").click()


def test_typed_values_stick_and_out_of_range_ones_are_clamped(workbench, open_page, wait_until):
    state = workbench.state
    page = open_page()
    box = _number_box(page, workbench, "gripper")
    box.click()
    box.press("Control+a")
    box.press_sequentially("150", delay=80)
    wait_until(lambda: state.params.gripper == 0.15, what="gripper 150 mm in the planner")
    page.wait_for_timeout(1200)  # the server must not overwrite the box meanwhile
    assert box.input_value() == "150"
    slider = page.get_by_role("slider").nth([s.field for s in SLIDERS].index("gripper"))
    assert float(slider.get_attribute("aria-valuenow")) == 150.0
    box.press("Control+a")
    box.press_sequentially("5000", delay=80)
    wait_until(lambda: state.params.gripper == 2.0, what="the gripper clamped to 2000 mm")
    page.get_by_text("outside the planner's range").first.wait_for(timeout=5_000)
    wait_until(lambda: box.input_value() == "2000", what="the box showing the clamped value")
    passes = _number_box(page, workbench, "passes")
    passes.click()
    passes.press("Control+a")
    passes.press_sequentially("7", delay=80)
    wait_until(lambda: state.params.passes == 7, what="passes 7")
    state.set_params(gripper=0.08, passes=3)


def test_a_run_shows_fixture_progress_events_and_step(workbench, open_page, wait_until):
    _use_shape(workbench, wait_until, SINE)
    layout = workbench.state.layout
    ids = [f.id for f in layout.fixtures]

    def routing_like(control) -> None:
        """Synthetic frames, with a routing event where each fixture's work begins."""
        previous, started = None, 0
        for frame in synthetic_frames(layout):
            if frame.node != previous:
                if frame.node == "shape_tracking":  # each fixture's work starts with it
                    fixture, started = ids[started], started + 1
                    event = RouteEvent(frame.t, "skill", fixture, 1, f"clip fixing at {fixture}")
                    control.publish_event(event.to_dict())
                if previous is not None:
                    control.primitive_done()
                previous = frame.node
            control.emit(frame)

    source = LiveSource(routing_like, "routing-like run", start_paused=True)
    workbench.state.set_source(source)
    page = open_page()
    page.get_by_text(f"fixture 1/{len(ids)} ({ids[0]})").first.wait_for(timeout=10_000)
    page.get_by_text(f"clip fixing at {ids[0]}", exact=False).first.wait_for(timeout=5_000)
    page.get_by_role("button", name="Next primitive ▶").click()
    page.get_by_text("paused at a primitive boundary (Step)").first.wait_for(timeout=10_000)
    page.get_by_role("button", name="Stop run").click()
    page.get_by_text("stopped", exact=True).first.wait_for(timeout=10_000)
    assert source.join(5.0) and source.stopped


def test_stop_ends_the_child_process_and_says_stopped(workbench, open_page, wait_until):
    page = open_page()
    workbench.execution_panel.source.value = CLIP_FIXING_RUN
    page.get_by_role("button", name="Start run").click()
    # Stopped while its child still builds the cell (the child does not read its pipe then).
    wait_until(
        lambda: (
            workbench.state.source is not None and workbench.state.source.name == CLIP_FIXING_RUN
        ),
        what="the simulated run",
    )
    source = workbench.state.source
    page.get_by_text("building the cell", exact=False).first.wait_for(timeout=20_000)
    page.get_by_role("button", name="Stop run").click()
    page.get_by_text("stopped", exact=True).first.wait_for(timeout=10_000)
    wait_until(lambda: source.finished, what="the run's end")
    wait_until(lambda: not multiprocessing.active_children(), what="the child process's end")
    assert source.error is None


def test_open_a_recording_and_replay_it(workbench, open_page, wait_until, tmp_path):
    _use_shape(workbench, wait_until, SINE)
    recording = synthetic_recording(workbench.state.layout)
    path = tmp_path / "run.npz"
    recording.save(path)
    page = open_page()
    page.locator("input[type=file]").nth(1).set_input_files(str(path))
    page.get_by_text(f"frame 1/{len(recording)}").first.wait_for(timeout=10_000)
    assert "recorded, paused" in _text(page)
    page.get_by_role("button", name="Play", exact=True).click()
    wait_until(lambda: workbench.state.play_index > 10, what="playback moving on")
    # Camera presets: follow the leader's hand, see-through arms, back to the board view.
    client = workbench.server.get_clients()[max(workbench.server.get_clients())]
    tcp = workbench.arms.tcp_position("leader")
    workbench.state.set_camera_preset("follow")
    wait_until(lambda: np.allclose(client.camera.look_at, tcp, atol=0.01), what="the follow camera")
    workbench.state.set_camera_preset("faded")
    wait_until(
        lambda: all(
            m.opacity == FADED_OPACITY for d in workbench.arms._displays.values() for m in d._meshes
        ),
        what="faded arms",
    )
    workbench.state.set_camera_preset("board")
    wait_until(
        lambda: np.allclose(client.camera.look_at, workbench.cameras.board_view()[1], atol=0.01),
        what="the board view",
    )
    # (The faded preset already looks from the board view: wait for the arms, not the camera.)
    wait_until(
        lambda: all(
            m.opacity is None for d in workbench.arms._displays.values() for m in d._meshes
        ),
        what="opaque arms again",
    )


def test_insert_undo_redo_clear_and_keys(workbench, open_page, wait_until):
    state = workbench.state
    state.set_shape(np.array([[0.15, 0.2], [0.55, 0.2]]), "drawn")
    state.set_edit_mode("insert")
    page = open_page()
    box = page.locator("canvas").first.bounding_box()
    page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    wait_until(lambda: len(state.control_points) == 3, what="the inserted point")
    np.testing.assert_allclose(state.control_points[1], [0.35, 0.2], atol=0.01)
    page.evaluate("document.activeElement && document.activeElement.blur()")
    page.keyboard.press("Control+z")
    wait_until(lambda: len(state.control_points) == 2, what="undo")
    page.keyboard.press("Control+y")
    wait_until(lambda: len(state.control_points) == 3, what="redo")
    page.get_by_role("button", name="Clear shape").click()
    page.get_by_text("Clear the shape?").first.wait_for(timeout=5_000)
    page.get_by_role("button", name="Cancel").click()
    page.get_by_text("Clear the shape?").first.wait_for(state="hidden", timeout=5_000)
    assert len(state.control_points) == 3
    page.get_by_role("button", name="Clear shape").click()
    page.get_by_role("button", name="Clear", exact=True).click()
    wait_until(lambda: len(state.control_points) == 0, what="the cleared shape")
    # Arrow keys on a slider move the slider, not the camera.
    client = workbench.server.get_clients()[max(workbench.server.get_clients())]
    camera_before = np.array(client.camera.position)
    slider = page.get_by_role("slider").nth([s.field for s in SLIDERS].index("window"))
    slider.focus()
    window = state.params.window
    for _ in range(3):
        slider.press("ArrowRight")
    wait_until(lambda: state.params.window == window + 3, what="the window slider stepped")
    page.wait_for_timeout(500)
    np.testing.assert_allclose(client.camera.position, camera_before, atol=1e-6)
    state.set_params(window=window)
    state.set_edit_mode("add")
