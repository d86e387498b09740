"""The 3D stage view started in the background: ``resetlab serve`` answers first, the view (viser, its scene and
its first simulation: seconds) follows in a thread.

:class:`BackgroundStageView` stands for the view from the start: ``status`` is ``starting`` until :meth:`start`
(run in that thread) has built the :class:`~resetlab.viz.stage3d.StageView`, then ``running`` (and the view's
attributes are its own), or ``failed`` with the reason in ``error``. This module imports no viser: only
:meth:`start` does.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Literal

from ..core.plants import Plant

if TYPE_CHECKING:
    from .stage3d import StageView

Status = Literal["starting", "running", "failed"]
_log = logging.getLogger("resetlab")


class NotRunning(RuntimeError):
    """The view is still starting (or could not start): it has no state to read or set."""


class BackgroundStageView:
    """The 3D stage view on ``host:port``, once :meth:`start` has built it (with ``build``, the StageView
    class by default)."""

    def __init__(self, host: str = "127.0.0.1", port: int = 8080, build: Callable[..., Any] | None = None):
        self.host, self.requested_port, self._build = host, port, build
        self.status: Status = "starting"
        self.error: str | None = None
        self._view: StageView | None = None
        self._lock = threading.Lock()
        self._stopped = False

    def start(self) -> StageView | None:
        """Build the view (blocking: import viser, the scene, the first simulation); None when it failed or the
        server stopped meanwhile."""
        try:
            if self._build is None:
                from .stage3d import StageView

                self._build = StageView
            view = self._build(host=self.host, port=self.requested_port)
        except Exception as exc:  # a port that cannot be bound, a broken viser: the app runs on without the view
            _log.exception("the 3D stage view could not start")
            with self._lock:
                self.status, self.error = "failed", f"the 3D view could not start ({type(exc).__name__}: {exc})"
            return None
        with self._lock:
            if self._stopped:
                view.stop()
                return None
            self._view, self.status = view, "running"
        return view

    def stop(self) -> None:
        with self._lock:
            self._stopped = True
            view = self._view
        if view is not None:
            view.stop()

    @property
    def view(self) -> StageView:
        """The running view; :class:`NotRunning` while it starts or after it failed."""
        view = self._view
        if view is None:
            raise NotRunning(self.error or "the 3D view is starting")
        return view

    # -- what the API reads (resetlab.api.deps.StageView), the running view's own -----------------------------
    @property
    def port(self) -> int:
        """Where the view listens (viser takes the next free port when the one asked for is taken); the port asked
        for until it runs."""
        return self._view.port if self._view is not None else self.requested_port

    @property
    def controllers(self) -> tuple[str, ...]:
        return self.view.controllers

    @property
    def scenario(self) -> str:
        return self.view.scenario

    @property
    def node_names(self) -> list[str]:
        return self.view.node_names

    @property
    def names(self) -> tuple[str, ...]:
        return self.view.names

    @property
    def params(self) -> dict[str, float | bool | str] | None:
        return self.view.params

    @property
    def plant_text(self) -> str:
        return self.view.plant_text

    def set_design(
        self,
        controllers: tuple[str, str],
        scenario: str,
        params: dict[str, float | bool | str] | None = None,
        plant: Plant | None = None,
        plant_kind: str = "stage",
    ) -> None:
        self.view.set_design(controllers, scenario, params, plant, plant_kind)
