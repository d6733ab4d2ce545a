"""The standalone replay page, opened from disk in headless Chromium: it draws and it plays."""

from __future__ import annotations

import io
import sys
from pathlib import Path

import numpy as np
import pytest

from workbench.headless_chromium import CHROMIUM_ARGS, chromium_executable
from workbench.replay_html import write_replay_html

sys.path.insert(0, str(Path(__file__).parent))
from test_recording import _context, _recorded  # noqa: E402


@pytest.fixture(scope="module")
def page_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("replay") / "run.html"
    # 1 s of recording played at 30 fps: the timeline runs for one second, then loops.
    return write_replay_html(_recorded(_context()), path, fps=30.0)


def _canvas_spread(page) -> float:
    """Spread of the canvas's pixel values (0 for a blank canvas)."""
    from PIL import Image  # noqa: PLC0415

    png = page.locator("canvas").first.screenshot()
    pixels = np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=float)
    return float(pixels.std())


@pytest.mark.browser
@pytest.mark.slow
def test_the_page_opens_from_disk_draws_the_scene_and_its_timeline_moves(page_file) -> None:
    executable = chromium_executable()
    if executable is None:
        pytest.skip("Debian chromium is not installed (make setup installs it)")
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=executable, args=list(CHROMIUM_ARGS))
        try:
            page = browser.new_page(viewport={"width": 640, "height": 480})
            errors: list[str] = []
            page.on("pageerror", lambda exc: errors.append(str(exc)))
            page.goto(page_file.resolve().as_uri())
            # viser's player: play/pause, the current time (an input), the time slider.
            clock = page.locator("input").first
            clock.wait_for(timeout=60_000)
            page.wait_for_timeout(500)
            assert _canvas_spread(page) > 5.0, "the canvas drew nothing"
            seen = set()
            for _ in range(8):
                seen.add(float(clock.input_value()))
                page.wait_for_timeout(150)
            assert len(seen) >= 3, f"the timeline did not move: {sorted(seen)}"
            assert max(seen) <= 1.0 + 1e-6
            assert not errors, errors
        finally:
            browser.close()
