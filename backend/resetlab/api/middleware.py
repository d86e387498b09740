"""ASGI middlewares: the body limit (413), the Server-Timing header and the response cache of identical POSTs."""

from __future__ import annotations

import hashlib
import time
from collections.abc import Iterable

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from ..core.cache import LRU
from .errors import refusal
from .serialize import PartsResponse

MAX_BODY_BYTES = 2 * 1024 * 1024


class _TooLarge(Exception):
    pass


class BodyLimit:
    """413 for bodies over ``limit`` bytes (declared or streamed)."""

    def __init__(self, app: ASGIApp, limit: int = MAX_BODY_BYTES):
        self.app, self.limit = app, limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        declared = dict(scope.get("headers") or []).get(b"content-length")
        too_big = refusal(413, ["body"], f"request body exceeds the limit of {self.limit} bytes (2 MB)", "too_large")
        if declared is not None and declared.isdigit() and int(declared) > self.limit:
            return await too_big(scope, receive, send)
        seen = 0

        async def counted() -> Message:
            nonlocal seen
            msg = await receive()
            if msg["type"] == "http.request":
                seen += len(msg.get("body", b""))
                if seen > self.limit:
                    raise _TooLarge()
            return msg

        try:
            return await self.app(scope, counted, send)
        except _TooLarge:
            return await too_big(scope, receive, send)


class ServerTiming:
    """A ``Server-Timing: app;dur=<ms>`` header (request received → response started), which browsers show in
    their network panel and expose to the Resource Timing API (the UI latency bench reads it)."""

    def __init__(self, app: ASGIApp):
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        started = time.perf_counter()

        async def timed(msg: Message) -> None:
            if msg["type"] == "http.response.start":
                dur = f"app;dur={(time.perf_counter() - started) * 1e3:.2f}".encode()
                msg = {**msg, "headers": [*msg.get("headers", []), (b"server-timing", dur)]}
            await send(msg)

        await self.app(scope, receive, timed)


class ResponseCache:
    """Identical POST bodies to ``paths`` are answered from memory (200 responses only).

    Analyses are pure functions of the request, so a design viewed by many clients, a reload or a shared
    link costs one computation; the per-controller cache below it covers requests that differ.
    """

    def __init__(self, app: ASGIApp, paths: Iterable[str] = ("/api/analyze",), size: int = 64):
        self.app, self.paths, self.cache = app, set(paths), LRU(size, share=3 / 8)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope["method"] != "POST" or scope["path"] not in self.paths:
            return await self.app(scope, receive, send)
        chunks: list[bytes] = []
        while True:
            msg = await receive()
            chunks.append(msg.get("body", b""))
            if not msg.get("more_body"):
                break
        body = b"".join(chunks)
        key = (scope["path"], hashlib.sha256(body).digest())
        hit: tuple[bytes, ...] | None = self.cache.get(key)
        if hit is not None:  # the parts as they were sent (an analysis's: its controllers' cached answers, shared)
            await PartsResponse(hit)(scope, receive, send)
            return
        sent = False

        async def replay() -> Message:
            nonlocal sent
            if sent:  # the client's own messages after the body: its disconnect, when it goes
                return await receive()
            sent = True
            return {"type": "http.request", "body": body, "more_body": False}

        status, parts = 0, list[bytes]()

        async def capture(msg: Message) -> None:
            nonlocal status
            if msg["type"] == "http.response.start":
                status = msg["status"]
            elif msg["type"] == "http.response.body":
                parts.append(msg.get("body", b""))
                if not msg.get("more_body") and status == 200:
                    self.cache.put(key, tuple(parts), sum(map(len, parts)))
            await send(msg)

        await self.app(scope, replay, capture)
