"""Notifications in the page: one per error, to the tab that caused it, in words a user reads."""

from __future__ import annotations

import viser

from core.errors import ClipwrightError
from workbench.state import Notice

#: How long a green (success) notification stays, in [s]; red ones stay until closed.
OK_SECONDS = 4.0


def readable(exc: BaseException) -> str:
    """A ClipwrightError's own message; any other error named by its type (it is a bug)."""
    if isinstance(exc, ClipwrightError):
        return str(exc)
    return f"unexpected {type(exc).__name__}: {exc} (details in the server log)"


def show(server: viser.ViserServer, notice: Notice) -> None:
    """Show ``notice`` to its tab, or to every tab when it names none (a closed tab: nobody)."""
    clients = server.get_clients()
    targets = clients.values() if notice.client_id is None else [clients.get(notice.client_id)]
    for client in targets:
        if client is not None:
            client.add_notification(
                notice.title,
                notice.body,
                color="red" if notice.error else "green",
                auto_close_seconds=None if notice.error else OK_SECONDS,
            )
