"""The reset trigger of a shaped reset: a filter C_s(s) on the controller input e whose output e_s = C_s e decides
when the reset states jump (at the zero crossings of e_s instead of those of e).

A :class:`TriggerFilter` is a proper, asymptotically stable SISO transfer function ``num/den`` with its minimal
state-space realisation ``(As, Bs, Cs, Ds)``; :func:`make_trigger` builds one from what a user hands over (a
ResetLab ``tf`` block, a python-control transfer function, ``(num, den)``) and refuses the others with
:class:`~resetlab.core.errors.InvalidSystemError` on the field ``reset_trigger``. The numerics that use it are in
:mod:`resetlab.core.shaped` (describing functions) and :mod:`resetlab.core.discrete` (the sampled controller).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from .errors import InvalidSystemError

FIELD = "reset_trigger"


@dataclass(frozen=True, eq=False)
class TriggerFilter:
    """C_s(s) = num(s)/den(s) (descending powers, ``den[0] = 1``) and its realisation ``(As, Bs, Cs, Ds)``:
    ``xs' = As xs + Bs e``, ``e_s = Cs xs + Ds e``. Build it with :func:`make_trigger`."""

    num: tuple[float, ...]
    den: tuple[float, ...]

    @cached_property
    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(As, Bs, Cs, Ds): the controllable canonical form of num/den (read-only)."""
        from .blocks import _realise_tf

        return _realise_tf(self.num, self.den)

    @property
    def n_states(self) -> int:
        return len(self.den) - 1

    @cached_property
    def key(self) -> tuple:
        """Hashable content key (part of the controller's :attr:`~ResetStateSpace.content_key`)."""
        return ("trigger", self.num, self.den)

    def freqresp(self, s: np.ndarray) -> np.ndarray:
        """C_s at the complex points s (any shape), Horner's rule."""
        s = np.asarray(s, complex)
        n = np.full(s.shape, self.num[0], complex)
        for a in self.num[1:]:
            n = n * s + a
        d = np.full(s.shape, self.den[0], complex)
        for a in self.den[1:]:
            d = d * s + a
        return n / d

    @property
    def dc_gain(self) -> float:
        return self.num[-1] / self.den[-1]

    def to_dict(self) -> dict[str, Any]:
        return {"num": list(self.num), "den": list(self.den)}

    def describe(self) -> str:
        return f"tf({list(self.num)}, {list(self.den)})"


def _trim(c: np.ndarray) -> np.ndarray:
    nz = np.flatnonzero(c)
    return c[nz[0] :] if nz.size else np.zeros(1)


def _coeffs(value: Any, name: str) -> np.ndarray:
    try:
        c = np.atleast_1d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        raise InvalidSystemError(f"{FIELD}: {name} must be a list of numbers", FIELD) from None
    if c.ndim != 1 or c.size == 0:
        raise InvalidSystemError(f"{FIELD}: {name} must be a non-empty list of numbers", FIELD)
    if not np.isfinite(c).all():
        raise InvalidSystemError(f"{FIELD}: {name} has non-finite coefficients", FIELD)
    return _trim(c)


def _num_den_of(value: Any) -> tuple[Any, Any]:
    from .blocks import Block, LTIBlock

    if isinstance(value, TriggerFilter):
        return value.num, value.den
    if isinstance(value, LTIBlock):
        if value.reset is not None:
            raise InvalidSystemError(f"{FIELD} must be linear (a tf block without a reset mark)", FIELD)
        nd = value._num_den()
        if nd is None:
            raise InvalidSystemError(f"{FIELD} must be a transfer function (tf), not a state-space block", FIELD)
        return nd
    if isinstance(value, Block):
        raise InvalidSystemError(f"{FIELD} must be one transfer function (tf), not a block diagram", FIELD)
    if isinstance(value, dict):
        if set(value) != {"num", "den"}:
            raise InvalidSystemError(f"{FIELD} must be {{'num': [...], 'den': [...]}}", FIELD)
        return value["num"], value["den"]
    if hasattr(value, "num") and hasattr(value, "den") and hasattr(value, "ninputs"):  # python-control TF
        if value.ninputs != 1 or value.noutputs != 1:
            raise InvalidSystemError(f"{FIELD} must be SISO", FIELD)
        if getattr(value, "dt", 0) not in (0, None):
            raise InvalidSystemError(f"{FIELD} must be a continuous-time transfer function", FIELD)
        return np.asarray(value.num[0][0], float), np.asarray(value.den[0][0], float)
    if isinstance(value, tuple | list) and len(value) == 2:
        return value[0], value[1]
    raise InvalidSystemError(
        f"{FIELD} must be a transfer function: resetlab.tf(num, den), a python-control TransferFunction or "
        f"(num, den); got {type(value).__name__}",
        FIELD,
    )


def _cancel_common_roots(num: np.ndarray, den: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """num/den without the roots they share (to 1e-9 relative): the realisation is then minimal."""
    if num.size < 2 or den.size < 2:
        return num, den
    zs, ps = list(np.roots(num)), list(np.roots(den))
    cancelled = False
    for z in list(zs):
        for p in ps:
            if abs(z - p) <= 1e-9 * max(1.0, abs(p)):
                zs.remove(z)
                ps.remove(p)
                cancelled = True
                break
    if not cancelled:
        return num, den
    return num[0] * np.real(np.poly(zs)) if zs else num[:1], den[0] * np.real(np.poly(ps)) if ps else den[:1]


def make_trigger(value: Any) -> TriggerFilter | None:
    """The trigger filter of ``value`` (None stays None: the reset follows e), or InvalidSystemError on
    ``reset_trigger``: C_s must be proper, not identically zero, and asymptotically stable (every pole in the open
    left half plane: e_s must not drift, and its steady state for a sine must be a sine)."""
    if value is None:
        return None
    if isinstance(value, TriggerFilter):
        return value
    n_raw, d_raw = _num_den_of(value)
    num, den = _coeffs(n_raw, "num"), _coeffs(d_raw, "den")
    if not np.any(den):
        raise InvalidSystemError(f"{FIELD}: den is zero", FIELD)
    if not np.any(num):
        raise InvalidSystemError(f"{FIELD}: num is zero (e_s = 0 never crosses zero)", FIELD)
    if num.size > den.size:
        raise InvalidSystemError(
            f"{FIELD} must be proper: numerator degree {num.size - 1} > denominator degree {den.size - 1}", FIELD
        )
    num, den = _cancel_common_roots(num, den)
    poles = np.roots(den) if den.size > 1 else np.zeros(0)
    scale = max(1.0, float(np.abs(poles).max())) if poles.size else 1.0
    bad = poles[poles.real >= -1e-9 * scale]
    if bad.size:
        raise InvalidSystemError(
            f"{FIELD} must be asymptotically stable: pole at s = {complex(bad[0]):.6g} (an integrator or unstable "
            "pole lets e_s drift)",
            FIELD,
        )
    num, den = num / den[0], den / den[0]
    return TriggerFilter(num=tuple(float(x) for x in num), den=tuple(float(x) for x in den))
