"""A controller as the rest of ResetLab sees it: a reset state space with a name and its structure."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from .blocks import Block, ResetStateSpace


@dataclass(frozen=True, eq=False)
class Controller:
    """A named reset controller.

    ``normalize`` asks for bandwidth normalisation: the output is scaled so that the DF open loop
    is at 0 dB at ``w_c_rad_s`` on the plant it is analysed with (:func:`resetlab.core.loop.gain_scale`).
    """

    system: ResetStateSpace
    name: str = "controller"
    id: str | None = None
    structure: Block | None = None
    normalize: bool = False
    w_c_rad_s: float = 942.0
    params: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_block(cls, block: Block, reset_trigger=None, **kw) -> Controller:
        """The controller of a block diagram; ``reset_trigger``: the shaped reset's filter C_s (None: the reset
        follows e)."""
        system = block.compile()
        return cls(
            system=system.with_trigger(reset_trigger) if reset_trigger is not None else system, structure=block, **kw
        )

    @property
    def trigger(self):
        """The shaped reset's trigger filter C_s (:class:`~resetlab.core.trigger.TriggerFilter`), None if none."""
        return self.system.trigger

    def with_options(self, **changes) -> Controller:
        return replace(self, **changes)

    def structure_dict(self) -> dict[str, Any] | None:
        return self.structure.to_dict() if self.structure is not None else None


def as_system(c: Controller | ResetStateSpace | Block) -> ResetStateSpace:
    if isinstance(c, Controller):
        return c.system
    if isinstance(c, Block):
        return c.compile()
    if isinstance(c, ResetStateSpace):
        return c
    raise TypeError(f"expected a Controller, Block or ResetStateSpace, got {type(c).__name__}")
