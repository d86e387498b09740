"""Controllers as block diagrams, compiled to one reset state space (paper eq. 1).

A controller is a tree of blocks: LTI leaves (python-control transfer functions or state spaces),
``series`` and ``parallel`` composites, and a reset mark (gamma, 0 = full reset) on any block.
:meth:`Block.compile` flattens the tree into :class:`ResetStateSpace` ``(A, B, C, D, reset)`` with
``reset[i]`` = ``None`` for a linear state or gamma for a state that jumps ``x_i <- gamma x_i`` when
the controller input e crosses zero (a shaped reset: when e_s = C_s e does, ``ResetStateSpace.trigger``).
The composition is written out explicitly (rather than with ``control.series``) because the state order
must follow the blocks so that reset marks land on the right states.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from .errors import InvalidSystemError
from .trigger import TriggerFilter, make_trigger

if TYPE_CHECKING:  # python-control (with scipy.signal and matplotlib) loads where first used: a fast start
    import control

Reset = float | None


def _check_gamma(gamma: Reset, where: str) -> Reset:
    if gamma is None:
        return None
    g = float(gamma)
    if not np.isfinite(g) or not -1.0 < g <= 1.0:
        raise InvalidSystemError(f"reset value gamma must be in (-1, 1] (0 = full reset), got {gamma!r}", where)
    return g


@dataclass(frozen=True, eq=False)
class ResetStateSpace:
    """Reset controller ``x' = A x + B e``, ``x+ = A_R x`` at ``e = 0`` (``e_s = 0`` with a trigger filter),
    ``u = C x + D e`` (paper eq. 1).

    ``reset`` holds one entry per state: ``None`` (linear) or gamma, so ``A_R = diag(1 or gamma)``.
    A, B, C and D are private read-only copies (an in-place edit raises): a system does not change, so what is derived
    from it once (:attr:`content_key`, the describing functions' decomposition of A) stays true.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    reset: tuple[Reset, ...]  # None is accepted too (all linear): see state_space
    #: the block diagram this system was compiled from, if any: the describing functions then evaluate a linear
    #: tail of a series apart (:meth:`Block.split_linear_tail`)
    structure: Block | None = field(default=None, repr=False, kw_only=True)
    #: (base, k) when this system is ``base`` with its output scaled by k (:meth:`scaled`): the describing functions
    #: evaluate ``base``, whose decomposition may be known already, and scale (eqs. 2, 4 are linear in C and D)
    scaled_from: tuple[ResetStateSpace, float] | None = field(default=None, repr=False, kw_only=True)
    #: the shaped reset's trigger filter C_s (None: the reset follows e): the states jump where e_s = C_s e crosses
    #: zero (:mod:`resetlab.core.trigger`, :mod:`resetlab.core.shaped`)
    trigger: TriggerFilter | None = field(default=None, kw_only=True)

    def __post_init__(self):
        mats = {}
        for name in ("A", "B", "C", "D"):
            try:
                mats[name] = np.array(getattr(self, name), dtype=float)  # a copy: the caller's array stays its own
            except (TypeError, ValueError):
                raise InvalidSystemError(f"{name} must be a rectangular matrix of numbers", name) from None
        A = np.atleast_2d(mats["A"]) if mats["A"].size else np.zeros((0, 0))
        n = A.shape[0]
        if A.ndim != 2 or A.shape != (n, n):
            raise InvalidSystemError(f"A must be square, got shape {mats['A'].shape}", "A")
        B, C, D = mats["B"], mats["C"], mats["D"]
        if B.size != n:
            raise InvalidSystemError(f"B must be {n}x1 (single input e), got shape {B.shape}", "B")
        if C.size != n:
            raise InvalidSystemError(f"C must be 1x{n} (single output u), got shape {C.shape}", "C")
        if D.size != 1:
            raise InvalidSystemError(f"D must be 1x1, got shape {D.shape}", "D")
        B, C, D = B.reshape(n, 1), C.reshape(1, n), D.reshape(1, 1)
        for name, M in (("A", A), ("B", B), ("C", C), ("D", D)):
            if not np.isfinite(M).all():
                raise InvalidSystemError(f"{name} has non-finite entries", name)
        reset = tuple(self.reset) if self.reset is not None else (None,) * n
        if len(reset) != n:
            raise InvalidSystemError(f"reset needs one entry per state ({n}), got {len(reset)}", "reset")
        reset = tuple(_check_gamma(g, f"reset[{i}]") for i, g in enumerate(reset))
        for M in (A, B, C, D):
            M.setflags(write=False)
        trigger = make_trigger(self.trigger)
        for name, value in (("A", A), ("B", B), ("C", C), ("D", D), ("reset", reset), ("trigger", trigger)):
            object.__setattr__(self, name, value)  # the frozen dataclass's own fields, normalised once
        if self.scaled_from is not None:
            base, k = self.scaled_from
            same = A.tobytes() == base.A.tobytes() and B.tobytes() == base.B.tobytes() and reset == base.reset
            same = same and _trigger_key(trigger) == _trigger_key(base.trigger)
            if not (same and C.tobytes() == (k * base.C).tobytes() and D.tobytes() == (k * base.D).tobytes()):
                raise InvalidSystemError(
                    "scaled_from = (base, k) but this system is not base with k C, k D", "scaled_from"
                )

    @cached_property
    def content_key(self) -> tuple:
        """A hashable key of the content (A, B, C, D, reset): two systems with the same matrices (two compiles of one
        design) have equal keys, so what is computed from the content is shared between them. Neither the block
        diagram nor ``scaled_from`` is part of it; the trigger filter is, when there is one."""
        key = (self.A.shape, self.A.tobytes(), self.B.tobytes(), self.C.tobytes(), self.D.tobytes(), self.reset)
        return key if self.trigger is None else (*key, self.trigger.key)

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @cached_property
    def reset_indices(self) -> np.ndarray:
        """Indices of the states that actually jump (gamma != 1)."""
        return _read_only(np.array([i for i, g in enumerate(self.reset) if g is not None and g != 1.0], dtype=int))

    @property
    def is_linear(self) -> bool:
        return self.reset_indices.size == 0

    @cached_property
    def reset_matrix(self) -> np.ndarray:
        """A_R = diag(1 for linear states, gamma for reset states) (paper eq. 1)."""
        return _read_only(np.diag([1.0 if g is None else g for g in self.reset]))

    def scaled(self, k: float) -> ResetStateSpace:
        """Output scaled by k: DF and every HOSIDF scale by k, the reset trigger (e, or e_s = C_s e) is unchanged.

        The result remembers (self, k) in ``scaled_from``: the describing functions reuse this system's decomposition.
        """
        return ResetStateSpace(
            self.A, self.B, k * self.C, k * self.D, self.reset, scaled_from=(self, float(k)), trigger=self.trigger
        )

    def with_trigger(self, trigger) -> ResetStateSpace:
        """The same controller whose states reset where ``trigger`` (a :class:`TriggerFilter`, anything
        :func:`~resetlab.core.trigger.make_trigger` takes, or None) applied to e crosses zero; block structure kept."""
        trig = make_trigger(trigger)
        if _trigger_key(trig) == _trigger_key(self.trigger):
            return self
        scaled = None
        if self.scaled_from is not None:
            base, k = self.scaled_from
            scaled = (base.with_trigger(trig), k)
        return ResetStateSpace(
            self.A, self.B, self.C, self.D, self.reset, structure=self.structure, scaled_from=scaled, trigger=trig
        )

    def base_linear(self) -> control.StateSpace:
        """The same controller with no reset (its base-linear system)."""
        import control

        return control.ss(self.A, self.B, self.C, self.D)

    def to_dict(self) -> dict[str, Any]:
        return {
            "A": self.A.tolist(),
            "B": self.B.tolist(),
            "C": self.C.tolist(),
            "D": self.D.tolist(),
            "reset": list(self.reset),
        } | ({} if self.trigger is None else {"reset_trigger": self.trigger.to_dict()})


def _trigger_key(trigger: TriggerFilter | None) -> tuple | None:
    return None if trigger is None else trigger.key


def _read_only(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def state_space(A, B, C, D, reset: Sequence[Reset] | None = None, reset_trigger=None) -> ResetStateSpace:
    """A raw reset state space; ``reset`` lists ``None`` or gamma per state (default: all linear); ``reset_trigger``:
    the shaped reset's filter C_s (see :func:`~resetlab.core.trigger.make_trigger`), None: the reset follows e."""
    # None becomes one linear entry per state once __post_init__ knows the state count
    return ResetStateSpace(
        A,
        B,
        C,
        D,
        tuple(reset) if reset is not None else None,  # type: ignore[arg-type]
        trigger=make_trigger(reset_trigger),
    )


# --------------------------------------------------------------------------------------------
# Blocks


@dataclass(frozen=True, eq=False)
class Block:
    """Base of the block tree. ``reset`` = gamma marks every state of the block as resetting."""

    reset: Reset = field(default=None, kw_only=True)
    label: str | None = field(default=None, kw_only=True)

    def compile(self) -> ResetStateSpace:
        A, B, C, D, reset = self._parts()
        return ResetStateSpace(A, B, C, D, tuple(reset), structure=self)

    @cached_property
    def has_reset_mark(self) -> bool:
        """A reset mark somewhere in the tree (even gamma = 1, which the compiled system counts as linear)."""
        return self.reset is not None or any(b.has_reset_mark for b in getattr(self, "blocks", ()))

    @cached_property
    def split_linear_tail(self) -> tuple[Block | None, tuple[Block, ...]]:
        """``(head, tail)`` with this block = ``series(head, *tail)``: ``tail`` the linear blocks at the end of the
        (flattened) series, ``head`` the rest, which holds every reset mark (None when the whole tree is linear).

        The reset trigger is the controller input e, which is head's input, and a linear block after head passes
        head's n-th harmonic on multiplied by its response at jnw: G_n(w) = G_n,head(w) T(jnw) (eqs. 2, 4 with
        T = the tail's transfer function).
        """
        factors = self._series_factors()
        cut = max((i + 1 for i, b in enumerate(factors) if b.has_reset_mark), default=0)
        head = None if cut == 0 else factors[0] if cut == 1 else Series(blocks=tuple(factors[:cut]))
        return head, tuple(factors[cut:])

    def _series_factors(self) -> list[Block]:
        return [self]

    def freqresp(self, s: np.ndarray) -> np.ndarray:
        """Transfer function of a linear tree at the complex points ``s`` (any shape)."""
        if self.has_reset_mark:
            raise ValueError("freqresp of a block with reset marks")
        return self._freqresp(np.asarray(s, complex))

    def with_reset(self, gamma: Reset = 0.0) -> Block:
        """A copy of this block whose states all reset to gamma times their value."""
        return _replace(self, reset=_check_gamma(gamma, "reset"))

    def _parts(self):
        """(A, B, C, D, reset) of this block, composed once (blocks do not change; a preset's PID is one block
        shared by the presets of one set of parameters); the arrays are read-only."""
        return self._composed

    @cached_property
    def _composed(self):
        A, B, C, D, reset = self._linear_parts()
        if self.reset is not None:
            if A.shape[0] == 0:
                raise InvalidSystemError(f"reset mark on a block without states ({self.describe()})", "reset")
            reset = [self.reset] * A.shape[0]
        for M in (A, B, C, D):
            M.setflags(write=False)
        return A, B, C, D, tuple(reset)

    def _linear_parts(self):  # pragma: no cover - abstract
        raise NotImplementedError

    def _freqresp(self, s: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        raise NotImplementedError

    def describe(self) -> str:
        raise NotImplementedError

    def _meta(self, d: dict[str, Any]) -> dict[str, Any]:
        d["reset"] = self.reset
        if self.label:
            d["label"] = self.label
        return d


def _replace(block: Block, **changes) -> Block:
    import dataclasses

    return dataclasses.replace(block, **changes)


@functools.lru_cache(maxsize=4096)
def _realise_tf(num: tuple[float, ...], den: tuple[float, ...]):
    """The realisation of num/den that python-control's ``ss(tf(num, den))`` gives (it calls scipy's tf2ss for a
    SISO system without slycot), taken from scipy directly: a drag step realises its changed leaves anew, and the
    python-control objects around the realisation cost more than the realisation itself. Cached: presets rebuild the
    same leaves on every change. ``test_realisation_is_python_controls`` checks the two agree."""
    if len(den) == 1 or not any(num):  # a static gain (or zero): no states, as python-control makes it
        A, B, C, D = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[num[-1] / den[0]]])
    else:
        import scipy.signal

        A, B, C, D = scipy.signal.tf2ss(np.asarray(num, float), np.asarray(den, float))
    n = A.shape[0]
    mats = (
        np.asarray(A, float).reshape(n, n),
        np.asarray(B, float).reshape(n, 1),
        np.asarray(C, float).reshape(1, n),
        np.asarray(D, float).reshape(1, 1),
    )
    for m in mats:
        m.setflags(write=False)
    return mats


@dataclass(frozen=True, eq=False)
class LTIBlock(Block):
    """A SISO LTI leaf: a transfer function ``num/den`` or a state space ``(A, B, C, D)``.

    ``sys`` is the python-control object (``TransferFunction`` or ``StateSpace``).
    """

    num: tuple[float, ...] | None = None
    den: tuple[float, ...] | None = None
    mats: tuple[np.ndarray, ...] | None = None

    def __post_init__(self):
        if (self.num is None) == (self.mats is None):
            raise InvalidSystemError("an LTI block is either a transfer function or a state space")
        object.__setattr__(self, "reset", _check_gamma(self.reset, "reset"))

    def _num_den(self) -> tuple[tuple[float, ...], tuple[float, ...]] | None:
        """(num, den) of a transfer-function leaf (:func:`tf` sets both), None for a state-space leaf."""
        return None if self.num is None else (self.num, cast(tuple[float, ...], self.den))

    def _abcd(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D) of a state-space leaf (:func:`ss_block`)."""
        return cast(tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray], self.mats)

    @cached_property
    def sys(self) -> control.TransferFunction | control.StateSpace:
        import control

        nd = self._num_den()
        if nd is not None:
            return control.tf(list(nd[0]), list(nd[1]))
        return control.ss(*self._abcd())

    def _freqresp(self, s: np.ndarray) -> np.ndarray:
        # num(s)/den(s), C (sI - A)^-1 B + D: plain numpy (python-control's objects cost more than the evaluation)
        nd = self._num_den()
        if nd is not None:
            return _rational(*nd, s)
        return _ss_response(*self._abcd(), s.ravel()).reshape(s.shape)

    def _linear_parts(self):
        nd = self._num_den()
        if nd is not None:
            A, B, C, D = _realise_tf(*nd)
        else:
            A, B, C, D = self._abcd()
        return A, B, C, D, [None] * A.shape[0]

    def to_dict(self) -> dict[str, Any]:
        nd = self._num_den()
        if nd is not None:
            d: dict[str, Any] = {"tf": {"num": list(nd[0]), "den": list(nd[1])}}
        else:
            d = {"ss": {k: m.tolist() for k, m in zip("ABCD", self._abcd(), strict=True)}}
        return self._meta(d)

    def describe(self) -> str:
        if self.label:
            return self.label
        nd = self._num_den()
        if nd is not None:
            return f"tf({list(nd[0])}, {list(nd[1])})"
        return f"ss({self._abcd()[0].shape[0]} states)"


def _rational(num: tuple[float, ...], den: tuple[float, ...], s: np.ndarray) -> np.ndarray:
    """num(s)/den(s) (descending powers) by Horner's rule: the values of ``np.polyval``'s quotient at finite s,
    without its overhead (a plant is evaluated at thousands of points several times per controller)."""
    n = np.full(s.shape, num[0], complex)
    for a in num[1:]:
        n = n * s + a
    d = np.full(s.shape, den[0], complex)
    for a in den[1:]:
        d = d * s + a
    with np.errstate(divide="ignore", invalid="ignore"):
        return n / d


def _ss_response(A, B, C, D, s: np.ndarray) -> np.ndarray:
    """C (sI - A)^-1 B + D at the points of the 1-D array s; inf on a pole."""
    n = A.shape[0]
    if n == 0:
        return np.full(s.shape, D[0, 0], complex)
    try:
        x = np.linalg.solve(s[:, None, None] * np.eye(n) - A, np.broadcast_to(B, (s.size, n, 1)))
    except np.linalg.LinAlgError:  # some s is a pole: point by point
        if s.size == 1:
            return np.array([np.inf + 0j])
        return np.concatenate([_ss_response(A, B, C, D, s[i : i + 1]) for i in range(s.size)])
    return (C @ x)[:, 0, 0] + D[0, 0]


@dataclass(frozen=True, eq=False)
class Series(Block):
    """Blocks in cascade: e enters ``blocks[0]``, the output of the last one is u."""

    blocks: tuple[Block, ...] = ()

    def _linear_parts(self):
        if not self.blocks:
            raise InvalidSystemError("series of no blocks")
        A, B, C, D, reset = self.blocks[0]._parts()
        for blk in self.blocks[1:]:
            A2, B2, C2, D2, r2 = blk._parts()
            n1, n2 = A.shape[0], A2.shape[0]
            # x1' = A1 x1 + B1 e, y1 = C1 x1 + D1 e ; x2' = A2 x2 + B2 y1 ; u = C2 x2 + D2 y1
            joint = np.zeros((n1 + n2, n1 + n2))  # not np.block: slower, and this runs on every drag step
            joint[:n1, :n1], joint[n1:, :n1], joint[n1:, n1:] = A, B2 @ C, A2
            A = joint
            B = np.vstack([B, B2 @ D])
            C = np.hstack([D2 @ C, C2])
            D = D2 @ D
            reset = reset + r2
        return A, B, C, D, reset

    def _series_factors(self) -> list[Block]:
        if self.reset is not None:  # all its states reset: one factor
            return [self]
        return [f for b in self.blocks for f in b._series_factors()]

    def _freqresp(self, s: np.ndarray) -> np.ndarray:
        out = np.ones(s.shape, complex)
        for b in self.blocks:
            out = out * b._freqresp(s)
        return out

    def to_dict(self):
        return self._meta({"series": [b.to_dict() for b in self.blocks]})

    def describe(self) -> str:
        return self.label or " · ".join(b.describe() for b in self.blocks)


@dataclass(frozen=True, eq=False)
class Parallel(Block):
    """Blocks driven by the same e whose outputs add up."""

    blocks: tuple[Block, ...] = ()

    def _linear_parts(self):
        if not self.blocks:
            raise InvalidSystemError("parallel of no blocks")
        parts = [b._parts() for b in self.blocks]
        A = _blkdiag([p[0] for p in parts])
        B = np.vstack([p[1] for p in parts])
        C = np.hstack([p[2] for p in parts])
        D = sum(p[3] for p in parts)
        reset = [g for p in parts for g in p[4]]
        return A, B, C, D, reset

    def _freqresp(self, s: np.ndarray) -> np.ndarray:
        return sum((b._freqresp(s) for b in self.blocks), np.zeros(s.shape, complex))

    def to_dict(self):
        return self._meta({"parallel": [b.to_dict() for b in self.blocks]})

    def describe(self) -> str:
        return self.label or "(" + " + ".join(b.describe() for b in self.blocks) + ")"


def _blkdiag(mats):
    n = sum(m.shape[0] for m in mats)
    out = np.zeros((n, n))
    i = 0
    for m in mats:
        k = m.shape[0]
        out[i : i + k, i : i + k] = m
        i += k
    return out


# --------------------------------------------------------------------------------------------
# Constructors


def _poly(coeffs, name: str) -> np.ndarray:
    try:
        c = np.atleast_1d(np.asarray(coeffs, dtype=float))
    except (TypeError, ValueError) as exc:
        raise InvalidSystemError(f"{name} must be a list of numbers", name) from exc
    if c.ndim != 1 or c.size == 0:
        raise InvalidSystemError(f"{name} must be a non-empty list of numbers", name)
    if not np.all(np.isfinite(c)):
        raise InvalidSystemError(f"{name} has non-finite coefficients", name)
    nz = np.flatnonzero(c)
    return c[nz[0] :] if nz.size else np.zeros(1)


def tf(num, den, reset: Reset = None, label: str | None = None) -> LTIBlock:
    """Transfer-function block ``num(s)/den(s)`` (descending powers of s); must be proper."""
    num, den = _poly(num, "num"), _poly(den, "den")
    if not np.any(den):
        raise InvalidSystemError("den is zero", "den")
    if num.size > den.size and np.any(num):
        raise InvalidSystemError(
            f"improper transfer function: numerator degree {num.size - 1} > denominator degree {den.size - 1}", "num"
        )
    return LTIBlock(num=tuple(num.tolist()), den=tuple(den.tolist()), reset=reset, label=label)


def ss_block(A, B, C, D, reset: Reset = None, label: str | None = None) -> LTIBlock:
    """State-space leaf block (use :func:`state_space` for a per-state reset list)."""
    s = state_space(A, B, C, D)
    return LTIBlock(mats=(s.A, s.B, s.C, s.D), reset=reset, label=label)


def gain(k: float, label: str | None = None) -> LTIBlock:
    """Static output gain k."""
    return tf([k], [1.0], label=label)


def series(*blocks: Block, reset: Reset = None, label: str | None = None) -> Series:
    return Series(blocks=tuple(blocks), reset=_check_gamma(reset, "reset"), label=label)


def parallel(*blocks: Block, reset: Reset = None, label: str | None = None) -> Parallel:
    return Parallel(blocks=tuple(blocks), reset=_check_gamma(reset, "reset"), label=label)


def from_dict(d: dict[str, Any]) -> Block:
    """Inverse of :meth:`Block.to_dict` (the block JSON of the API)."""
    reset, label = d.get("reset"), d.get("label")
    if "tf" in d:
        return tf(d["tf"]["num"], d["tf"]["den"], reset=reset, label=label)
    if "ss" in d:
        s = d["ss"]
        return ss_block(s["A"], s["B"], s["C"], s["D"], reset=reset, label=label)
    if "series" in d:
        return series(*[from_dict(b) for b in d["series"]], reset=reset, label=label)
    if "parallel" in d:
        return parallel(*[from_dict(b) for b in d["parallel"]], reset=reset, label=label)
    raise InvalidSystemError("a block is one of tf, ss, series, parallel")
