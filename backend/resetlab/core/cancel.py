"""Cooperative cancellation of long computations.

The caller runs a computation inside :func:`scope` with a :class:`threading.Event`; long loops of the core call
:func:`check` between steps of bounded work (a controller, a chunk of samples), which raises :class:`Cancelled`
once the event is set. Outside a scope :func:`check` costs one context-variable read and never raises.
"""

from __future__ import annotations

import threading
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
