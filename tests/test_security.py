"""Only the own origin connects; off loopback a token is needed; uploads stop at the limit."""

from __future__ import annotations

import socket
import threading
import time
import urllib.error
import urllib.request

import msgspec
import pytest
import viser
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from workbench.security import TOKEN_COOKIE, AccessPolicy, guarded_server, is_loopback
from workbench.upload_limit import limit_uploads

PROTOCOL = f"viser-v{viser.__version__}"
MB = 2**20
CAMERA = {
    "type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0], "position": [0.0, 0.0, 1.0],
    "fov": 1.0, "near": 0.01, "far": 100.0, "image_height": 480, "image_width": 640,
    "look_at": [0.0, 0.0, 0.0], "up_direction": [0.0, 0.0, 1.0],
}


@pytest.fixture(scope="module")
def loopback():
    server, policy = guarded_server("127.0.0.1", 0, verbose=False)
    yield server, policy
    server.stop()


def _connect(port: int, origin: str | None, host: str = "127.0.0.1", query: str = "", **kw):
    """A websocket to the local server on ``port``, as if its name were ``host``."""
    sock = socket.create_connection(("127.0.0.1", port), timeout=5)
    return connect(f"ws://{host}:{port}/{query}", sock=sock, origin=origin,
                   subprotocols=[PROTOCOL], open_timeout=5, **kw)


def test_the_own_origin_connects_and_receives_the_page_state(loopback):
    server, policy = loopback
    port = server.get_port()
    assert policy.port == port and policy.token is None
    with _connect(port, f"http://127.0.0.1:{port}") as ws:
        assert isinstance(ws.recv(timeout=5), bytes)
    with _connect(port, f"http://localhost:{port}", host="localhost") as ws:
        assert isinstance(ws.recv(timeout=5), bytes)


@pytest.mark.parametrize(
    ("origin", "host"),
    [
        ("http://evil.example", "127.0.0.1"),
        ("http://evil.example:{port}", "127.0.0.1"),
        ("http://127.0.0.1:1", "127.0.0.1"),  # another local server's page
        ("http://localhost:{port}", "127.0.0.1"),  # not the name the page was opened by
        (None, "127.0.0.1"),  # no Origin: not a browser page of this server
        ("http://evil.example:{port}", "evil.example"),  # DNS rebinding to 127.0.0.1
        ("null", "127.0.0.1"),
    ],
)
def test_a_foreign_origin_is_refused_at_the_handshake(loopback, origin, host):
    port = loopback[0].get_port()
    with pytest.raises(InvalidStatus) as info:
        _connect(port, None if origin is None else origin.format(port=port), host)
    assert info.value.response.status_code == 403


@pytest.mark.slow
def test_off_loopback_every_request_needs_the_token():
    server, policy = guarded_server("0.0.0.0", 0, verbose=False)
    try:
        port, token = server.get_port(), policy.token
        assert token and len(token) >= 24 and policy.url_suffix == f"/?token={token}"
        own = f"http://127.0.0.1:{port}"
        with pytest.raises(InvalidStatus):
            _connect(port, own)
        with pytest.raises(InvalidStatus):
            _connect(port, own, query="?token=wrong")
        with pytest.raises(InvalidStatus):  # the token does not excuse a foreign origin
            _connect(port, "http://evil.example", query=f"?token={token}")
        with _connect(port, own, query=f"?token={token}") as ws:
            assert isinstance(ws.recv(timeout=5), bytes)
        cookie = {"Cookie": f"{TOKEN_COOKIE}={token}"}
        with _connect(port, own, additional_headers=cookie) as ws:
            assert isinstance(ws.recv(timeout=5), bytes)
        with pytest.raises(urllib.error.HTTPError) as info:
            urllib.request.urlopen(f"{own}/", timeout=5)
        assert info.value.code == 403
        with urllib.request.urlopen(f"{own}/?token={token}", timeout=5) as page:
            assert page.status == 200 and b"<html" in page.read().lower()
            assert f"{TOKEN_COOKIE}={token}" in page.headers["Set-Cookie"]
            assert "HttpOnly" in page.headers["Set-Cookie"]
    finally:
        server.stop()


def test_loopback_is_told_apart_from_other_interfaces():
    assert is_loopback("127.0.0.1") and is_loopback("localhost") and is_loopback("::1")
    assert is_loopback("127.0.0.2") and is_loopback("[::1]")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.5")
    assert not is_loopback("example.org")
    assert AccessPolicy.for_host("127.0.0.1").token is None
    assert AccessPolicy.for_host("0.0.0.0").token != AccessPolicy.for_host("0.0.0.0").token


class _Uploads:
    """A guarded server with one upload button and a 1 MB limit, and what reached whom."""

    def __init__(self) -> None:
        self.server, _ = guarded_server("127.0.0.1", 0, verbose=False)
        self.button = self.server.gui.add_upload_button("Upload")
        self.refused: list[str] = []
        self.uploaded: list[int] = []
        self.limit = limit_uploads(self.server, 1 * MB, lambda cid, text: self.refused.append(text))
        self.done = threading.Event()

        @self.button.on_upload
        def _(event) -> None:
            self.uploaded.append(len(self.button.value.content))
            self.done.set()

    def send(self, transfer: str, declared: int, parts: list[int]) -> None:
        port = self.server.get_port()
        with _connect(port, f"http://127.0.0.1:{port}") as ws:
            ws.send(msgspec.msgpack.encode(CAMERA))  # a page's first message makes it a client
            ws.send(msgspec.msgpack.encode({
                "type": "FileTransferStartUpload", "source_component_uuid": self.button._impl.uuid,
                "transfer_uuid": transfer, "filename": f"{transfer}.csv", "mime_type": "text/csv",
                "part_count": len(parts), "size_bytes": declared,
            }))
            for index, size in enumerate(parts):
                ws.send(msgspec.msgpack.encode({
                    "type": "FileTransferPart", "source_component_uuid": self.button._impl.uuid,
                    "transfer_uuid": transfer, "part_index": index, "content": b"x" * size,
                }))
            deadline = time.monotonic() + 5
            while time.monotonic() < deadline and not (self.refused or self.done.is_set()):
                time.sleep(0.01)


@pytest.fixture
def uploads():
    bench = _Uploads()
    yield bench
    bench.server.stop()


def test_an_upload_within_the_limit_arrives_whole(uploads):
    uploads.send("ok", MB - 10, [MB // 2, MB // 2 - 10])
    assert uploads.done.wait(5) and uploads.uploaded == [MB - 10] and not uploads.refused


def test_an_oversize_upload_is_refused_at_its_first_message(uploads):
    uploads.send("huge", 208 * MB, [MB // 2] * 4)
    assert len(uploads.refused) == 1 and "208.0 MB declared" in uploads.refused[0]
    assert uploads.limit.passed_bytes == 0 and not uploads.uploaded


def test_an_upload_that_lies_about_its_size_is_refused_at_the_part_that_passes(uploads):
    uploads.send("liar", MB // 2, [MB // 4, MB // 4, MB // 2, MB // 2])
    assert len(uploads.refused) == 1 and "more than" in uploads.refused[0]
    assert uploads.limit.passed_bytes == MB // 2 and not uploads.uploaded
    assert "liar" not in uploads.server.gui._current_file_upload_states


@pytest.mark.slow
def test_the_workbench_serves_through_the_guard_and_the_upload_limit(tmp_path):
    from workbench.app import Workbench
    from workbench.panels.shape import MAX_UPLOAD_BYTES

    bench = Workbench(port=0, sessions_dir=tmp_path, arm_detail=None).start()
    try:
        port = bench.port
        assert bench.access.token is None and bench.url == f"http://localhost:{port}"
        with pytest.raises(InvalidStatus):
            _connect(port, "http://evil.example")
        with _connect(port, f"http://127.0.0.1:{port}") as ws:
            ws.send(msgspec.msgpack.encode(CAMERA))
            ws.send(msgspec.msgpack.encode({
                "type": "FileTransferStartUpload",
                "source_component_uuid": bench.shape_panel.upload._impl.uuid,
                "transfer_uuid": "big", "filename": "big.csv", "mime_type": "text/csv",
                "part_count": 500, "size_bytes": MAX_UPLOAD_BYTES + 1,
            }))
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline and not any(
                    n.title == "Upload refused" for n in bench.notice_log):
                time.sleep(0.05)
        refused = [n for n in bench.notice_log if n.title == "Upload refused"]
        assert len(refused) == 1 and "big.csv" in refused[0].body
    finally:
        bench.stop()
