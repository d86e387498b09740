"""3D view of the stage (viser). ``StageView`` loads viser when first named; ``BackgroundStageView`` does not."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .background import BackgroundStageView

if TYPE_CHECKING:
    from .stage3d import StageView

__all__ = ["BackgroundStageView", "StageView"]


def __getattr__(name: str) -> Any:
    if name == "StageView":
        from .stage3d import StageView

        return StageView
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
