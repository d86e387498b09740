"""3D view of the stage (viser)."""

from .stage3d import StageView

__all__ = ["StageView"]
