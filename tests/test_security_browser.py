"""A real page passes the origin check, on loopback and, with the printed token, off it."""

from __future__ import annotations

import pytest

from workbench.headless_chromium import CHROMIUM_ARGS, chromium_executable
from workbench.security import guarded_server

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def browser():
    executable = chromium_executable()
    if executable is None:
        pytest.skip("Debian chromium is not installed (make setup installs it)")
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=executable, args=list(CHROMIUM_ARGS))
        yield chromium
        chromium.close()


def _server(host: str):
    server, policy = guarded_server(host, 0)
    server.gui.add_button("Only for the own page")
    return server, policy


@pytest.mark.parametrize("name", ["127.0.0.1", "localhost"])
def test_the_page_connects_on_loopback_by_either_name(browser, name):
    server, _ = _server("127.0.0.1")
    try:
        page = browser.new_page()
        page.goto(f"http://{name}:{server.get_port()}/")
        page.get_by_text("Only for the own page").first.wait_for(timeout=30_000)
        assert len(server.get_clients()) == 1
        page.close()
    finally:
        server.stop()


def test_off_loopback_the_page_needs_the_token_and_then_connects(browser):
    server, policy = _server("0.0.0.0")
    try:
        page = browser.new_page()
        response = page.goto(f"http://127.0.0.1:{server.get_port()}/")
        assert response.status == 403 and "token" in page.content()
        page.goto(f"http://127.0.0.1:{server.get_port()}{policy.url_suffix}")
        page.get_by_text("Only for the own page").first.wait_for(timeout=30_000)
        assert len(server.get_clients()) == 1  # the websocket carried the cookie
        page.close()
    finally:
        server.stop()
