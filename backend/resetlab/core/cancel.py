"""Cooperative cancellation of long computations, and the end of worker processes whose server is gone.

The caller runs a computation inside :func:`scope` with a :class:`threading.Event`; long loops of the core call
:func:`check` between steps of bounded work (a controller, a chunk of samples), which raises :class:`Cancelled`
once the event is set. Outside a scope :func:`check` costs one context-variable read and never raises.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar

_EVENT: ContextVar[threading.Event | None] = ContextVar("resetlab_cancel", default=None)


class Cancelled(Exception):
    """The computation's caller no longer wants its answer (client gone, socket closed, job cancelled)."""


@contextmanager
def scope(event: threading.Event) -> Iterator[threading.Event]:
    """Run the body with ``event`` as the current cancellation flag (per thread / per asyncio context)."""
    token = _EVENT.set(event)
    try:
        yield event
    finally:
        _EVENT.reset(token)


def check() -> None:
    """Raise :class:`Cancelled` if the current scope's event is set."""
    event = _EVENT.get()
    if event is not None and event.is_set():
        raise Cancelled()


PARENT_POLL_S = 1.0


def exit_with_parent(server_pid: int) -> None:
    """In a worker process: exit within :data:`PARENT_POLL_S` of the death of its server ``server_pid`` (killed: no
    shutdown reached the worker, possibly before it had started), from a daemon thread watching the parent."""

    def watch() -> None:
        while os.getppid() == server_pid:
            time.sleep(PARENT_POLL_S)
        os._exit(0)

    threading.Thread(target=watch, name="resetlab-parent-watch", daemon=True).start()
