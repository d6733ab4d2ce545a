"""Launch flags for Debian's Chromium driving the workbench headless (browser tests, benchmarks).

This machine has no GPU and no network but the package registries: without the
background-networking flags Chromium's own connections are refused many at a time. WebGL then
runs in software. Playwright's own browser download cannot work here; use the system binary.
"""

from __future__ import annotations

import shutil

CHROMIUM_ARGS: tuple[str, ...] = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


def chromium_executable() -> str | None:
    """Path of the system ``chromium``, or None when it is not installed."""
    return shutil.which("chromium")
