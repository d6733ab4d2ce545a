"""Uploads refused as soon as they pass their limit, not after they are all in memory.

viser receives an upload as a ``FileTransferStartUpload`` message (name, declared size, part
count) followed by ``FileTransferPart`` messages (the page sends 512 KiB each) that it buffers
until every part is in, and only then calls the upload button's callback. A size check in that
callback comes after the whole file is held (a 208 MB upload was). :func:`limit_uploads`
replaces viser's two handlers, through the server's ``register_handler`` and
``unregister_handler``, with ones that check first:

- a declared size over the limit is refused at the start message, so no part is buffered;
- a client whose parts add up to more than it declared, or to more than the limit, is refused
  at the first part that passes, and the parts viser buffered for it are dropped;
- each client may have a few uploads in flight at once, so buffered bytes stay bounded.

Each refusal is reported once through ``on_refused(client_id, message)``. One websocket
message is still read whole before any handler sees it (viser accepts messages of up to 50 MB).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

import viser
from viser import _messages

#: Uploads one client may have in flight at once.
MAX_UPLOADS_IN_FLIGHT = 4


@dataclass
class _Transfer:
    """What the limiter knows of one upload in flight."""

    client_id: int
    filename: str
    declared_bytes: int
    part_count: int
    received_bytes: int = 0
    received_parts: int = 0


class UploadLimit:
    """Checks viser's upload messages against a byte limit before viser buffers them.

    Args:
        max_bytes: The largest upload accepted, in bytes.
        on_refused: Called once per refused upload with the client id and a message.
    """

    def __init__(self, max_bytes: int, on_refused: Callable[[int, str], None]) -> None:
        self.max_bytes = int(max_bytes)
        self._on_refused = on_refused
        self._transfers: dict[str, _Transfer] = {}
        self._lock = threading.Lock()
        self._drop: Callable[[str], None] = lambda transfer_uuid: None
        #: Bytes of parts passed on to viser so far (for tests and benches).
        self.passed_bytes = 0

    def install(self, server: viser.ViserServer) -> UploadLimit:
        """Put the checked handlers in place of viser's own; returns self."""
        websock, gui = server._websock_server, server.gui
        start, part = gui._handle_file_transfer_start, gui._handle_file_transfer_part
        websock.unregister_handler(_messages.FileTransferStartUpload, start)
        websock.unregister_handler(_messages.FileTransferPart, part)
        websock.register_handler(_messages.FileTransferStartUpload, self._checked_start(start))
        websock.register_handler(_messages.FileTransferPart, self._checked_part(part))
        buffers = gui._current_file_upload_states
        self._drop = lambda transfer_uuid: buffers.pop(transfer_uuid, None)
        server.on_client_disconnect(lambda client: self._forget_client(client.client_id))
        return self

    def _checked_start(self, inner: Callable) -> Callable:
        def handle(client_id: int, message: _messages.FileTransferStartUpload) -> None:
            size, name = int(message.size_bytes), str(message.filename)
            with self._lock:
                busy = sum(t.client_id == client_id for t in self._transfers.values())
                if size > self.max_bytes or size < 0 or busy >= MAX_UPLOADS_IN_FLIGHT:
                    reason = (
                        f"{busy} uploads already in flight" if 0 <= size <= self.max_bytes
                        else f"{size / 2**20:.1f} MB declared"
                    )
                    refused = True
                else:
                    if size > 0:  # an empty file has no parts: viser finishes it at once
                        self._transfers[message.transfer_uuid] = _Transfer(
                            client_id, name, size, int(message.part_count)
                        )
                    refused = False
            if refused:
                self._refuse(client_id, name, reason)
                return
            inner(client_id, message)

        return handle

    def _checked_part(self, inner: Callable) -> Callable:
        def handle(client_id: int, message: _messages.FileTransferPart) -> None:
            with self._lock:
                transfer = self._transfers.get(message.transfer_uuid)
                if transfer is None or transfer.client_id != client_id:
                    return  # refused or unknown: never buffered
                transfer.received_bytes += len(message.content)
                transfer.received_parts += 1
                over = transfer.received_bytes > min(transfer.declared_bytes, self.max_bytes)
                if over or transfer.received_parts >= transfer.part_count:
                    del self._transfers[message.transfer_uuid]
                if not over:
                    self.passed_bytes += len(message.content)
            if over:
                self._drop(message.transfer_uuid)
                self._refuse(
                    client_id, transfer.filename,
                    f"more than {min(transfer.declared_bytes, self.max_bytes)} bytes sent",
                )
                return
            inner(client_id, message)

        return handle

    def _refuse(self, client_id: int, filename: str, reason: str) -> None:
        self._on_refused(
            client_id,
            f"{filename}: refused, uploads are at most {self.max_bytes / 2**20:g} MB ({reason})",
        )

    def _forget_client(self, client_id: int) -> None:
        with self._lock:
            gone = [u for u, t in self._transfers.items() if t.client_id == client_id]
            for transfer_uuid in gone:
                del self._transfers[transfer_uuid]


def limit_uploads(
    server: viser.ViserServer, max_bytes: int, on_refused: Callable[[int, str], None]
) -> UploadLimit:
    """Install an :class:`UploadLimit` of ``max_bytes`` on ``server``; returns it."""
    return UploadLimit(max_bytes, on_refused).install(server)
