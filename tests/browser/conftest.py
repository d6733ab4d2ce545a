"""Real-browser fixtures: a workbench on an ephemeral port and headless Debian Chromium.

Playwright's own browser download cannot work here, so the tests use the system ``chromium``
and skip when it is missing. A failing test leaves a screenshot in ``tests/artifacts/``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from workbench.app import Workbench
from workbench.clip_run import ClipRunConfig
from workbench.headless_chromium import CHROMIUM_ARGS, chromium_executable

ARTIFACTS = Path(__file__).resolve().parents[1] / "artifacts"
VIEWPORT = {"width": 1280, "height": 800}


@pytest.hookimpl(tryfirst=True, hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo) -> Iterator[None]:
    """Remember each phase's report on the item, so fixtures can see whether the test failed."""
    outcome = yield
    report = outcome.get_result()
    setattr(item, f"rep_{report.when}", report)


@pytest.fixture(scope="module")
def workbench(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Workbench]:
    """A running workbench (loop thread started) with its own sessions folder."""
    # Coarse arm meshes: software WebGL on 2 cores cannot redraw 270k triangles interactively;
    # the short clip-fixing run keeps the stepping test within seconds.
    bench = Workbench(
        port=0,
        sessions_dir=tmp_path_factory.mktemp("sessions"),
        arm_detail="collision",
        clip_run=ClipRunConfig.quick(),
    ).start()
    yield bench
    bench.stop()


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    """Headless Chromium through playwright."""
    executable = chromium_executable()
    if executable is None:
        pytest.skip("Debian chromium is not installed (make setup installs it)")
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=executable, args=list(CHROMIUM_ARGS))
        yield chromium
        chromium.close()


@pytest.fixture
def open_page(browser, workbench: Workbench, request: pytest.FixtureRequest) -> Iterator[Callable]:
    """Open tabs on the workbench; on failure, screenshot each one into tests/artifacts/."""
    pages = []

    def open_tab():
        page = browser.new_page(viewport=VIEWPORT)
        page.console_errors = []
        page.on(
            "console", lambda m: page.console_errors.append(m.text) if m.type == "error" else None
        )
        page.on("pageerror", lambda exc: page.console_errors.append(str(exc)))
        page.goto(f"http://127.0.0.1:{workbench.port}/")
        for title in ("Shape", "Fixtures", "Execution", "Session"):
            page.get_by_text(title, exact=True).first.wait_for(timeout=30_000)
        pages.append(page)
        return page

    yield open_tab
    failed = any(
        getattr(request.node, f"rep_{w}", None) and getattr(request.node, f"rep_{w}").failed
        for w in ("setup", "call")
    )
    for k, page in enumerate(pages):
        if failed:
            ARTIFACTS.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(ARTIFACTS / f"{request.node.name}-{k}.png"))
        page.close()


def _wait_until(predicate: Callable[[], bool], timeout_s: float = 10.0, what: str = "") -> None:
    """Poll ``predicate`` until it holds; fail with ``what`` after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.02)
    pytest.fail(f"timed out after {timeout_s:g} s waiting for {what or predicate}")


@pytest.fixture
def wait_until() -> Callable:
    """The polling helper, as a fixture (test modules here are not a package)."""
    return _wait_until
