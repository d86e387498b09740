"""``/api/live``: POST /api/analyze and /api/simulate over one WebSocket, for a tuning session's drags.

A text message ``{"id": 7, "path": "analyze", "body": {...}}`` (``body`` as for the route) is answered by
``{"id": 7, "status": 200, "server_ms": 4.1, "body": {...}}`` or ``{"id": 7, "status": 422, "detail": [...]}``
(the route's validation, caches, results and errors). Answers go out as they finish, so a simulation does not
hold up the analysis after it. Without HTTP's per-request work a browser handles an answer as one task
instead of several (headers, body, promises), each of which waits behind a frame while the user drags.

Where the work runs: every request is parsed (beyond a few KB), validated, computed and serialised in the socket
pool (``LIVE_WORKERS`` threads shared by all sockets, apart from the thread pool HTTP routes run in); the event
loop only receives, hands over and sends, so busy sockets neither stall ``/api/health`` nor take HTTP's threads.
Each request computes under a :func:`resetlab.core.cancel.scope` of its own: when its socket closes (or is closed
for not reading) the requests it left stop at the core's next ``check()``, and those still queued never start.

Bounds: a message over 2 MB is refused by the WebSocket server itself (``UVICORN_OPTIONS``'s ``ws_max_size``:
the connection closes with 1009 before the frame is read whole); at most ``max_pending`` requests of a socket are
in the pool at once (429 beyond); a client that does not read its answers (one not taken within SEND_TIMEOUT_S, or
more than MAX_QUEUED_BYTES waiting) is closed with 1008 and its requests cancelled. A page of another origin than the
server's own (or an allowed one, ``Settings.allowed_origins``) cannot open the socket: a browser sends its
``Origin``, and the handshake is refused (403); clients without an ``Origin`` (not a browser) are served.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import re
import threading
import time
from collections.abc import Callable, Coroutine
from concurrent.futures import ThreadPoolExecutor
from typing import Any
from urllib.parse import urlsplit

import orjson
from fastapi import APIRouter, WebSocket, WebSocketDisconnect
from pydantic import BaseModel, ValidationError

from ..core import cancel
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
#: the socket pool's threads: enough for one client's analysis and time plots at once, few enough that threads do
#: not fight over the interpreter lock for the same cores
LIVE_WORKERS = min(8, max(4, os.cpu_count() or 1))
#: messages up to this size are parsed on the event loop, larger ones in the pool
PARSE_HERE_BYTES = 64 * 1024
ROUTES = ("analyze", "simulate")
MAX_QUEUED_BYTES = 64 * 1024 * 1024


class _NotReading(Exception):
    """The client does not take its answers."""


class _Refused(Exception):
    def __init__(self, status: int, loc: list[str], msg: str, msg_id: int | None = None):
        super().__init__(msg)
        self.status, self.loc, self.msg, self.msg_id = status, loc, msg, msg_id


class LiveSocket:
    """One client's socket: each message is validated, computed and serialised in the socket pool (:func:`pool`),
    never on the event loop, which only receives, counts, hands over and sends."""

    def __init__(self, ws: WebSocket, computations: Computations, max_pending: int = 8):
        self.ws, self.lock, self.max_pending = ws, asyncio.Lock(), max_pending
        self.queued_bytes = 0
        self.running = 0  # requests handed to the pool and not finished (answers being sent are not counted)
        self.tasks: set[asyncio.Future[None]] = set()
        self.events: set[threading.Event] = set()  # the cancellation flags of the requests in the pool
        self.routes: dict[str, Route] = {
            "analyze": (AnalyzeRequest, lambda req: computations.analyze(req).content()),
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
            self.cancel_all()

    def cancel_all(self) -> None:
        """The client is gone: its requests in the pool stop at their next ``cancel.check()``, those still queued
        never start, and nothing more is sent."""
        for event in self.events:
            event.set()
        for task in self.tasks:
            if task is not asyncio.current_task():
                task.cancel()

    def dispatch(self, data: str | bytes) -> None:
        try:
            if len(data) > MAX_BODY_BYTES:
                raise _Refused(413, ["message"], f"message larger than {MAX_BODY_BYTES} bytes")
            # a message of a few KB (every drag step's) is parsed here in well under a millisecond; a larger one
            # in the pool, its id read off its start when it has to be refused before that
            envelope = _envelope(data) if len(data) <= PARSE_HERE_BYTES else None
            if self.running >= self.max_pending:
                msg_id = envelope[0] if envelope is not None else _leading_id(data)
                raise _Refused(429, ["message"], f"{self.max_pending} requests of this socket are running", msg_id)
        except _Refused as exc:
            self.spawn(self.send(_refusal(exc)))
            return
        self.running += 1
        self.spawn(self.answer(data, envelope))

    def spawn(self, coro: Coroutine[Any, Any, None]) -> None:
        task = asyncio.ensure_future(coro)
        self.tasks.add(task)
        task.add_done_callback(self.tasks.discard)

    async def answer(self, data: str | bytes, envelope: Envelope | None) -> None:
        event = threading.Event()
        self.events.add(event)
        try:
            reply = await asyncio.get_running_loop().run_in_executor(pool(), self.work, data, envelope, event)
        finally:
            self.running -= 1
            self.events.discard(event)
        if reply is not None:
            await self.send(reply)

    def work(self, data: str | bytes, envelope: Envelope | None, event: threading.Event) -> str | None:
        """In a pool thread: one message's answer, serialised (None: the socket closed meanwhile)."""
        started = time.perf_counter()
        msg_id: int | None = None
        try:
            with cancel.scope(event):
                cancel.check()  # queued while the socket closed: never started
                msg_id, path, body = envelope if envelope is not None else _envelope(data)
                model, run = self.routes[path]
                req = model.model_validate(body)
                out = dumps(run(req))
        except cancel.Cancelled:
            return None
        except _Refused as exc:
            return _refusal(exc)
        except (ValidationError, FieldError, ResetLabError) as exc:
            return dumps({"id": msg_id, "status": 422, "detail": error_detail(exc)}).decode()
        except Exception as exc:  # a bug: answer it (as HTTP's 500 does), never leave the request hanging
            detail = internal_error(f"/api/live request {msg_id}", exc)
            return dumps({"id": msg_id, "status": 500, "detail": detail}).decode()
        ms = (time.perf_counter() - started) * 1e3
        # the body is spliced in as serialised, not parsed and written again
        return (b'{"id":%d,"status":200,"server_ms":%.2f,"body":%s}' % (msg_id, ms, out)).decode()

    async def send(self, text: str) -> None:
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
        self.cancel_all()
        with contextlib.suppress(WebSocketDisconnect, RuntimeError, OSError):
            await self.ws.close(code=1008, reason="answers are not read")


Envelope = tuple[int, str, Any]


def _envelope(data: str | bytes) -> Envelope:
    """A message's id, path and body, or :class:`_Refused` naming what is wrong with it."""
    try:
        envelope = orjson.loads(data)
    except orjson.JSONDecodeError as exc:
        raise _Refused(400, ["message"], f"not JSON: {exc}") from None
    if not isinstance(envelope, dict):
        raise _Refused(400, ["message"], "a message is an object {id, path, body}")
    msg_id = envelope.get("id")
    if not isinstance(msg_id, int) or isinstance(msg_id, bool):
        raise _Refused(400, ["message", "id"], "id must be an integer")
    path = envelope.get("path")
    if path not in ROUTES:
        raise _Refused(404, ["message", "path"], f"path must be one of {list(ROUTES)}", msg_id)
    return msg_id, path, envelope.get("body")


_LEADING_ID = re.compile(rb'\s*\{\s*"id"\s*:\s*(-?\d{1,18})\s*[,}]')


def _leading_id(data: str | bytes) -> int | None:
    """The id of a message that starts with it (as the app's client writes them), without parsing the rest."""
    head = data[:64].encode() if isinstance(data, str) else data[:64]
    match = _LEADING_ID.match(head)
    return int(match.group(1)) if match else None


def _refusal(exc: _Refused) -> str:
    detail = [{"loc": exc.loc, "msg": exc.msg, "type": "message"}]
    return dumps({"id": exc.msg_id, "status": exc.status, "detail": detail}).decode()


_POOL: ThreadPoolExecutor | None = None
_POOL_LOCK = threading.Lock()


def pool() -> ThreadPoolExecutor:
    """The threads every socket's requests run in (``LIVE_WORKERS``; created on first use). Of their own: busy
    sockets queue here, in arrival order, and cannot take the threads HTTP routes run in."""
    global _POOL
    with _POOL_LOCK:
        if _POOL is None:
            _POOL = ThreadPoolExecutor(LIVE_WORKERS, thread_name_prefix="resetlab-live")
        return _POOL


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
