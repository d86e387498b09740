"""``/api/live``: POST /api/analyze and /api/simulate over one WebSocket, for a tuning session's drags.

A text message ``{"id": 7, "path": "analyze", "body": {...}}`` (``body`` as for the route) is answered by
``{"id": 7, "status": 200, "server_ms": 4.1, "body": {...}}`` or ``{"id": 7, "status": 422, "detail": [...]}``
(the route's validation, caches, results and errors). Answers go out as they finish, so a simulation does not
hold up the analysis after it. Without HTTP's per-request work a browser handles an answer as one task
instead of several (headers, body, promises), each of which waits behind a frame while the user drags.

Bounds: a message over 2 MB is refused by the WebSocket server itself (``UVICORN_OPTIONS``'s ``ws_max_size``:
the connection closes with 1009 before the frame is read whole); at most ``max_pending`` requests compute at once
(429 beyond); a client that does not read its answers (one not taken within SEND_TIMEOUT_S, or more than
MAX_QUEUED_BYTES waiting) is closed with 1008 and its requests cancelled. A page of another origin than the
server's own (or an allowed one, ``Settings.allowed_origins``) cannot open the socket: a browser sends its
``Origin``, and the handshake is refused (403); clients without an ``Origin`` (not a browser) are served.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Callable, Coroutine
from typing import Any
from urllib.parse import urlsplit

import orjson
from fastapi import APIRouter, WebSocket, WebSocketDisconnect
from pydantic import BaseModel, ValidationError
from starlette.concurrency import run_in_threadpool

from ..core.errors import ResetLabError
from .compute import Computations
from .deps import ComputationsDep, SettingsDep
from .errors import FieldError, error_detail, internal_error
from .middleware import MAX_BODY_BYTES
from .schemas import AnalyzeRequest, SimulateRequest
from .serialize import JSONDict, dumps

router = APIRouter(tags=["live"])

Route = tuple[type[BaseModel], Callable[[Any], JSONDict]]

#: the options ``resetlab serve`` runs uvicorn with: the socket's message limit enforced by the server itself
UVICORN_OPTIONS: dict[str, Any] = {"ws_max_size": MAX_BODY_BYTES, "ws_per_message_deflate": False}
SEND_TIMEOUT_S = 10.0
MAX_QUEUED_BYTES = 64 * 1024 * 1024


class _NotReading(Exception):
    """The client does not take its answers."""


class _Refused(Exception):
    def __init__(self, status: int, loc: list[str], msg: str, msg_id: int | None = None):
        super().__init__(msg)
        self.status, self.loc, self.msg, self.msg_id = status, loc, msg, msg_id


class LiveSocket:
    """One client's socket: validates each message, computes it (inline or in the thread pool) and answers."""

    # A drag step's analysis (no margins, no closed-loop harmonics, at most this many controller × frequency values:
    # a few ms) is computed on the event loop: the thread pool's two wake-ups would cost more than it.
    INLINE_MAX_VALUES = 4 * 320

    def __init__(self, ws: WebSocket, computations: Computations, max_pending: int = 8):
        self.ws, self.lock, self.max_pending = ws, asyncio.Lock(), max_pending
        self.queued_bytes = 0
        self.tasks: set[asyncio.Future[None]] = set()
        self.routes: dict[str, Route] = {
            "analyze": (AnalyzeRequest, computations.analyze),
            "simulate": (SimulateRequest, computations.simulate),
        }

    async def serve(self) -> None:
        await self.ws.accept()
        try:
            while True:
                msg = await self.ws.receive()
                if msg["type"] == "websocket.disconnect":
                    break
                self.dispatch(msg.get("text") or msg.get("bytes") or b"")
        except WebSocketDisconnect:
            pass
        finally:
            for task in self.tasks:
                task.cancel()

    def dispatch(self, data: str | bytes) -> None:
        try:
            if len(data) > MAX_BODY_BYTES:
                raise _Refused(413, ["message"], f"message larger than {MAX_BODY_BYTES} bytes")
            try:
                envelope = orjson.loads(data)
            except orjson.JSONDecodeError as exc:
                raise _Refused(400, ["message"], f"not JSON: {exc}") from None
            if not isinstance(envelope, dict):
                raise _Refused(400, ["message"], "a message is an object {id, path, body}")
            msg_id = envelope.get("id")
            if not isinstance(msg_id, int) or isinstance(msg_id, bool):
                raise _Refused(400, ["message", "id"], "id must be an integer")
            if envelope.get("path") not in self.routes:
                raise _Refused(404, ["message", "path"], f"path must be one of {sorted(self.routes)}", msg_id)
            if len(self.tasks) >= self.max_pending:
                raise _Refused(429, ["message"], f"{self.max_pending} requests of this socket are running", msg_id)
        except _Refused as exc:
            detail = [{"loc": exc.loc, "msg": exc.msg, "type": "message"}]
            self.spawn(self.send({"id": exc.msg_id, "status": exc.status, "detail": detail}))
            return
        self.spawn(self.answer(msg_id, *self.routes[envelope["path"]], envelope.get("body")))

    def spawn(self, coro: Coroutine[Any, Any, None]) -> None:
        task = asyncio.ensure_future(coro)
        self.tasks.add(task)
        task.add_done_callback(self.tasks.discard)

    @classmethod
    def _inline(cls, req: BaseModel) -> bool:
        return (
            isinstance(req, AnalyzeRequest)
            and not req.margins
            and not req.closed_loop
            and req.harmonics <= 9
            and len(req.controllers) * len(req.frequencies()) <= cls.INLINE_MAX_VALUES
        )

    async def answer(self, msg_id: int, model: type[BaseModel], run: Callable[[Any], JSONDict], body: Any) -> None:
        started = time.perf_counter()
        try:
            req = model.model_validate(body)
            out = dumps(run(req)) if self._inline(req) else await run_in_threadpool(lambda: dumps(run(req)))
        except (ValidationError, FieldError, ResetLabError) as exc:
            await self.send({"id": msg_id, "status": 422, "detail": error_detail(exc)})
            return
        except Exception as exc:  # a bug: answer it (as HTTP's 500 does), never leave the request hanging
            detail = internal_error(f"/api/live request {msg_id}", exc)
            await self.send({"id": msg_id, "status": 500, "detail": detail})
            return
        ms = (time.perf_counter() - started) * 1e3
        # the body is spliced in as serialised, not parsed and written again
        await self.send(b'{"id":%d,"status":200,"server_ms":%.2f,"body":%s}' % (msg_id, ms, out))

    async def send(self, reply: dict[str, Any] | bytes) -> None:
        text = (reply if isinstance(reply, bytes) else dumps(reply)).decode()
        self.queued_bytes += len(text)
        try:
            if self.queued_bytes > MAX_QUEUED_BYTES:
                raise _NotReading
            async with self.lock:
                try:
                    await asyncio.wait_for(self.ws.send_text(text), SEND_TIMEOUT_S)
                except TimeoutError:
                    raise _NotReading from None
        except _NotReading:
            await self.close_not_reading()
        except (WebSocketDisconnect, RuntimeError, OSError):
            pass  # the browser went away; nothing to answer
        finally:
            self.queued_bytes -= len(text)

    async def close_not_reading(self) -> None:
        """Close the socket of a client that does not read its answers (1008) and cancel its requests."""
        for task in self.tasks:
            if task is not asyncio.current_task():
                task.cancel()
        with contextlib.suppress(WebSocketDisconnect, RuntimeError, OSError):
            await self.ws.close(code=1008, reason="answers are not read")


def origin_allowed(origin: str | None, host: str | None, allowed: tuple[str, ...] = ()) -> bool:
    """A handshake's ``Origin`` is the server's own (its host:port is the ``Host`` the page connected to), one of
    ``allowed``, or absent (not a browser)."""
    if origin is None:
        return True
    if origin.rstrip("/") in {a.rstrip("/") for a in allowed}:
        return True
    parts = urlsplit(origin)
    return parts.scheme in ("http", "https") and host is not None and parts.netloc.lower() == host.lower()


@router.websocket("/api/live")
async def live(ws: WebSocket, computations: ComputationsDep, settings: SettingsDep) -> None:
    """The analyze and simulate routes over one WebSocket (see the module's docstring for the protocol)."""
    if not origin_allowed(ws.headers.get("origin"), ws.headers.get("host"), settings.allowed_origins):
        await ws.close(code=1008, reason="a page of another origin")  # before accept: the handshake gets 403
        return
    await LiveSocket(ws, computations, settings.live_max_pending).serve()
