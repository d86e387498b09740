"""/api/live's bounds on a real server (uvicorn with the options ``resetlab serve`` uses): the message limit enforced
by the WebSocket server, a client that does not read closed with 1008, and pages of another origin refused."""

import asyncio
import base64
import json
import os
import socket
import struct
import threading
import time
from collections.abc import Iterator

import pytest
import uvicorn
import websockets
from starlette.websockets import WebSocketDisconnect

from resetlab.api import create_app, live


@pytest.fixture(scope="module")
def server_url() -> Iterator[str]:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    server = uvicorn.Server(
        uvicorn.Config(
            create_app(static_dir=None), host="127.0.0.1", port=port, log_level="error", **live.UVICORN_OPTIONS
        )
    )
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not server.started and time.monotonic() < deadline:
        time.sleep(0.05)
    yield f"ws://127.0.0.1:{port}/api/live"
    server.should_exit = True
    thread.join(10)


def test_a_message_over_the_limit_is_refused_by_the_server_itself(server_url):
    # a raw client: the handshake, then only the header of a text frame declaring one byte over the limit. The
    # server answers with a close frame 1009 (message too big) without waiting for the payload.
    host, port = server_url.removeprefix("ws://").split("/")[0].split(":")
    key = base64.b64encode(os.urandom(16)).decode()
    with socket.create_connection((host, int(port)), timeout=10) as sock:
        sock.sendall(
            f"GET /api/live HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
            f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n".encode()
        )
        response = b""
        while b"\r\n\r\n" not in response:
            response += sock.recv(4096)
        head, _, rest = response.partition(b"\r\n\r\n")
        assert head.startswith(b"HTTP/1.1 101"), head
        sock.sendall(bytes([0x81, 0x80 | 127]) + struct.pack(">Q", live.MAX_BODY_BYTES + 1) + os.urandom(4))
        frame = rest
        while len(frame) < 4:
            chunk = sock.recv(4096)
            assert chunk, "the server closed without a close frame"
            frame += chunk
    assert frame[0] == 0x88  # a close frame
    assert struct.unpack(">H", frame[2:4])[0] == 1009


def test_a_client_that_does_not_read_is_closed(server_url, monkeypatch):
    monkeypatch.setattr(live, "SEND_TIMEOUT_S", 1.0)
    body = {
        "controllers": [{"preset": p} for p in ("pid", "pi2d", "cglp_pi2d", "picid")],
        "harmonics": 25,
        "grid": {"f_min_hz": 0.1, "f_max_hz": 10_000.0, "points": 20_000},
        "closed_loop": False,
        "margins": False,
    }

    async def run():
        # max_queue=1: the client stops reading from the connection after one message
        async with websockets.connect(server_url, max_size=None, max_queue=1) as ws:
            for i in range(6):
                await ws.send(json.dumps({"id": i, "path": "analyze", "body": body}))
            started = time.monotonic()
            while time.monotonic() - started < 60:
                await asyncio.sleep(0.5)
                if ws.close_code is not None or ws.protocol.close_rcvd is not None:
                    return ws.protocol.close_rcvd.code if ws.protocol.close_rcvd else ws.close_code
            return None

    assert asyncio.run(run()) == 1008


def test_a_page_of_another_origin_cannot_open_the_socket(client, new_client):
    with (
        pytest.raises(WebSocketDisconnect) as refused,
        client.websocket_connect("/api/live", headers={"origin": "http://evil.example"}),
    ):
        pass
    assert refused.value.code == 1008
    with client.websocket_connect("/api/live", headers={"origin": "http://testserver"}):
        pass  # the server's own origin
    allowed = new_client(static_dir=None, allowed_origins=("http://localhost:5173",))
    with allowed.websocket_connect("/api/live", headers={"origin": "http://localhost:5173"}):
        pass


@pytest.mark.parametrize(
    ("origin", "host", "ok"),
    [
        (None, "127.0.0.1:8000", True),
        ("http://127.0.0.1:8000", "127.0.0.1:8000", True),
        ("http://127.0.0.1:8001", "127.0.0.1:8000", False),
        ("http://evil.example", "127.0.0.1:8000", False),
        ("null", "127.0.0.1:8000", False),
        ("file://", "127.0.0.1:8000", False),
    ],
)
def test_origin_allowed(origin, host, ok):
    assert live.origin_allowed(origin, host) is ok
