"""Describing function (DF) and higher-order sinusoidal-input describing functions (HOSIDF) of a reset controller.

For e = sin(wt) the steady-state output of the controller (A, B, C, D, A_R) of paper eq. 1 ([Akyuz2019]) is
u = sum_n Im(G(jw, n) e^{jnwt}), with (paper eqs. 2-4, from [Guo2009] and [Heinen2018], after [Nuij2006]):

    G(jw)    = C (jwI - A)^-1 (I + j Theta_D(w)) B + D                      (eq. 2, the DF, n = 1)
    G(jw, n) = C (jnwI - A)^-1 j Theta_D(w) B,  odd n >= 3;  0 for even n   (eq. 4, the HOSIDF)
    Theta_D(w) = -(2 w^2 / pi) Delta(w) (Gamma_R(w) - Lambda^-1(w))        (eq. 3)
    Lambda(w) = w^2 I + A^2,  Delta(w) = I + e^{A pi/w},  Delta_R(w) = I + A_R e^{A pi/w},
    Gamma_R(w) = Delta_R^-1(w) A_R Delta(w) Lambda^-1(w).

Both are formulas on the whole controller: linear blocks before a reset element are part of its state, because the
reset trigger is the controller's input e. A shaped reset (the states jump where e_s = C_s e crosses zero,
``sys.trigger``) moves the reset instants to wt = -angle C_s(jw) + k pi: its exact generalisation of eqs. 2-4 is
derived in :mod:`resetlab.core.shaped`.

Symbols and code names (here and in :mod:`resetlab.core.spectral`, which evaluates the formulas fast and exactly):

    paper                          code
    A, B, C, D                     sys.A, sys.B, sys.C, sys.D (:class:`ResetStateSpace`)
    A_R = diag(1 or gamma)         sys.reset_matrix; gamma per state in sys.reset (A_rho on the reset states)
    U (n x n_r)                    the identity's columns sys.reset_indices: the states that jump
    p = 1 - gamma                  Decomposition.reset_depth: diag(I - A_R) on the reset states
    t = pi / w                     half_period (s)
    Lambda, Delta, Delta_R         Lam, Delta, DeltaR (literal forms); lambda_diag, delta_diag (their diagonals in
                                   the decomposition's triangular coordinates)
    Gamma_R, Theta_D               GammaR, ThetaD; theta_b = Theta_D B in U coordinates
    g = U^T Lambda^-1 B            g       (the Woodbury form of :mod:`resetlab.core.spectral`)
    K = U^T e^{tA}(I+e^{tA})^-1 U  K       (n_r x n_r per frequency)
    S = diag(p)^-1 - K             S;      s_inv_g = S^-1 g
    C (jnwI - A)^-1 B, ... U       base_linear, c_res_u
    A = V diag(T_1, ..., T_k) V^-1 V, V_inv; a cluster's T_c = mu I + N: Cluster.T, Cluster.shift (mu), Cluster.N,
                                   Cluster.spread (rho, the spectral radius of N)

A controller compiled from a block diagram ``series(head, *tail)`` with a linear tail is evaluated as
G_n(w) = G_n,head(w) T(jnw) (:meth:`Block.split_linear_tail`): only the head, which holds the reset states, is
decomposed, and the tail is a product of rational functions.

Caching: a system's decomposition and its linear-tail split are computed once per system object
(:class:`~resetlab.core.cache.PerObject`, dropped with the system) and shared by equal systems through their
:attr:`~ResetStateSpace.content_key` (:class:`~resetlab.core.cache.LRU`), as are the responses on a grid.

References
----------
.. [Guo2009] Y. Guo, Y. Wang, L. Xie, "Frequency-domain properties of reset systems with application in
   hard-disk-drive systems", IEEE Transactions on Control Systems Technology 17(6), 2009.
.. [Heinen2018] K. Heinen, "Frequency analysis of reset systems containing a Clegg integrator: an introduction to
   higher order sinusoidal input describing functions", MSc thesis, Delft University of Technology, 2018.
.. [Nuij2006] P. W. J. M. Nuij, O. H. Bosgra, M. Steinbuch, "Higher-order sinusoidal input describing functions for
   the analysis of non-linear systems with harmonic responses", Mechanical Systems and Signal Processing 20(8),
   1883-1904, 2006.
.. [Akyuz2019] E. Akyüz, N. Saikumar, S. H. HosseinNia, "Reset Control for Vibration Disturbance Rejection",
   IFAC-PapersOnLine (IFAC conference paper), 2019: the paper whose equation numbers are cited here.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Sequence

import numba
import numpy as np
import scipy.linalg as sla

from .blocks import Block, LTIBlock, ResetStateSpace
from .cache import LRU, PerObject
from .errors import InvalidFrequencyError, ResetLabError
from .shaped import hosidf_direct_shaped, trigger_phase
from .spectral import Decomposition, check_modes, decompose, raise_singular

MAX_ORDER = 99


def check_freq(freq, field: str = "freq_hz") -> np.ndarray:
    """Return a 1-D float array of strictly positive, finite frequencies or raise InvalidFrequencyError."""
    try:
        f = np.atleast_1d(np.asarray(freq, dtype=float))
    except (TypeError, ValueError) as exc:
        raise InvalidFrequencyError(f"{field} must be numbers", field) from exc
    if f.ndim != 1:
        raise InvalidFrequencyError(f"{field} must be a 1-D list of frequencies", field)
    bad = np.flatnonzero(~np.isfinite(f) | (f <= 0))
    if bad.size:
        raise InvalidFrequencyError(
            f"{field}[{bad[0]}] = {f[bad[0]]!r}: frequencies must be positive and finite", field
        )
    return f


def check_orders(n) -> np.ndarray:
    """Harmonic orders as a 1-D int array, each in [1, MAX_ORDER], or ResetLabError on field ``n``."""
    orders = np.atleast_1d(np.asarray(n))
    if orders.ndim != 1 or orders.size == 0 or not np.issubdtype(orders.dtype, np.integer):
        raise ResetLabError("harmonic order n must be an integer or a list of integers", "n")
    if np.any(orders < 1) or np.any(orders > MAX_ORDER):
        raise ResetLabError(f"harmonic order n must be between 1 and {MAX_ORDER}", "n")
    return orders.astype(int)


def hosidf(sys: ResetStateSpace, freq_hz, n: int | Sequence[int] = 1) -> np.ndarray:
    """DF (n = 1) and HOSIDF (n >= 2) of a reset controller at ``freq_hz``.

    ``n`` is an int (result shape ``(F,)``) or a sequence of orders (result ``(len(n), F)``).
    Even orders are exactly zero (eq. 4).
    """
    f = check_freq(freq_hz)
    orders = check_orders(n)
    out = hosidf_w(sys, 2 * np.pi * f, orders)
    return out[0] if np.ndim(n) == 0 else out


def hosidf_w(sys: ResetStateSpace, w_rad_s: np.ndarray, orders: Iterable[int]) -> np.ndarray:
    """Core evaluation on angular frequencies; returns an array ``(len(orders), F)``."""
    if sys.scaled_from is not None:  # k times a system whose decomposition may be known: eqs. 2, 4 are linear in C, D
        base, k = sys.scaled_from
        return k * hosidf_w(base, w_rad_s, orders)
    w = np.asarray(w_rad_s, dtype=float)
    orders = np.asarray(list(orders), dtype=int)
    out = np.zeros((orders.size, w.size), dtype=complex)
    odd = orders % 2 == 1
    if not odd.any():
        return out  # eq. 4: even harmonics vanish
    odd_orders = np.unique(orders[odd])
    key = (sys.content_key, w.tobytes(), odd_orders.tobytes())
    vals = _RESPONSES_BY_CONTENT.get(key)
    if vals is None:
        split = _SPLIT_OF.get(sys)
        if split is not None:
            vals = _with_linear_tail(*split, w, odd_orders)
        else:
            dec = _DECOMPOSITION_OF.get(sys)
            vals = _evaluate(sys, dec, w, odd_orders)
        if w.size >= _RESPONSE_CACHE_MIN_POINTS and vals.nbytes <= _RESPONSE_CACHE_MAX_BYTES:  # the UI's grids
            vals.setflags(write=False)  # shared by later calls: never written, `out` below is a fresh array
            _RESPONSES_BY_CONTENT.put(key, vals)
    row_of = {int(n): vals[i] for i, n in enumerate(odd_orders)}
    for i, n in enumerate(orders):
        if n % 2 == 1:
            out[i] = row_of[int(n)]
    return out


def df_evaluator(sys: ResetStateSpace) -> Callable[[np.ndarray], np.ndarray]:
    """``w -> G(jw)`` (the DF, eq. 2) at any angular frequencies, resolved once for ``sys``: its gain, its linear-tail
    split and decomposition are looked up when this is called, so each evaluation costs only the numerics (a root
    finder's few points per step). The values are those of :func:`hosidf_w` with ``orders=[1]``; the reset head's
    at a scan's many points are cached by content as there (a drag of a tail parameter, such as ω_i, scans the same
    head again)."""
    one = np.ones(1, int)
    k = 1.0
    if sys.scaled_from is not None:
        sys, k = sys.scaled_from
    split = _SPLIT_OF.get(sys)
    tail: tuple[Block, ...] = ()
    head: ResetStateSpace | None = sys
    if split is not None:
        head, tail = split
        if head is not None:
            head_k = 1.0
            if head.scaled_from is not None:
                head, head_k = head.scaled_from
            k *= head_k
    dec = None if head is None else _DECOMPOSITION_OF.get(head)
    T_of = _tail_response(tail) if tail else None

    def evaluate(w: np.ndarray) -> np.ndarray:
        w = np.asarray(w, float)
        if head is None:
            G = np.ones(w.shape, complex)
        elif w.size >= _RESPONSE_CACHE_MIN_POINTS:  # a scan: the head's DF cached by content, as hosidf_w's
            G = hosidf_w(head, w.ravel(), one)[0].reshape(w.shape)
        else:
            G = _evaluate(head, dec, w.ravel(), one)[0].reshape(w.shape)
        if T_of is not None:
            s = 1j * w
            with np.errstate(invalid="ignore", over="ignore"):
                G = G * T_of(s)
            bad = ~np.isfinite(G)
            if bad.any():
                raise_singular(np.abs(s[bad]), np.ones(int(bad.sum()), bool), "(jnwI - A)")
        return k * G if k != 1.0 else G

    return evaluate


def _evaluate(sys: ResetStateSpace, dec: Decomposition | None, w: np.ndarray, orders: np.ndarray) -> np.ndarray:
    """Eqs. 2, 4 (or their shaped-reset generalisation, :mod:`resetlab.core.shaped`) through the decomposition, or
    literally when there is none."""
    if sys.trigger is None or sys.is_linear:
        return hosidf_direct(sys, w, orders) if dec is None else dec.evaluate(w, orders)
    if dec is None:
        return hosidf_direct_shaped(sys, w, orders)
    return dec.evaluate(w, orders, trigger_phase(sys.trigger, w))


@functools.lru_cache(maxsize=256)
def _tail_response(tail: tuple[Block, ...]) -> Callable[[np.ndarray], np.ndarray]:
    """``s -> T(s)``, the product of a linear tail's responses at the points s (any shape): its transfer-function
    leaves num(s)/den(s) by Horner's rule in one compiled pass (:func:`_rational_product`), any other block by its
    own frequency response. Non-finite at a pole."""
    leaves = [b._num_den() if isinstance(b, LTIBlock) and b.reset is None else None for b in tail]
    others = [b for b, nd in zip(tail, leaves, strict=True) if nd is None]
    rational = [nd for nd in leaves if nd is not None]
    degree = max((len(c) for nd in rational for c in nd), default=1)
    num, den = (
        np.array([(0.0,) * (degree - len(nd[i])) + tuple(nd[i]) for nd in rational]).reshape(len(rational), degree)
        for i in (0, 1)
    )

    def response(s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, complex)
        T = _rational_product(num, den, s.ravel()).reshape(s.shape)
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            for block in others:
                T = T * block.freqresp(s)
        return T

    return response


@numba.njit(cache=True, nogil=True)
def _rational_product(num, den, s):  # pragma: no cover - compiled
    """prod_l num_l(s) / den_l(s) at each point of s; row l of num and den holds leaf l's coefficients (descending
    powers, leading zeros as padding: Horner's rule gives the same values)."""
    out = np.empty(s.size, np.complex128)
    for i in range(s.size):
        z = s[i]
        acc = 1.0 + 0.0j
        for leaf in range(num.shape[0]):
            n = num[leaf, 0] + 0.0j
            d = den[leaf, 0] + 0.0j
            for k in range(1, num.shape[1]):
                n = n * z + num[leaf, k]
                d = d * z + den[leaf, k]
            if d == 0:  # a pole: not finite (as numpy's quotient; the callers refuse it)
                acc = complex(np.nan, np.nan)
                break
            acc *= n / d
        out[i] = acc
    return out


def base_linear_w(sys: ResetStateSpace, s: np.ndarray) -> np.ndarray:
    """C (sI - A)^-1 B + D at the points s (any shape): the frequency response of the base-linear system (the same
    controller without reset), through the decomposition of A and the linear-tail split the describing functions use.
    """
    s = np.asarray(s, complex)
    out = _base_linear(sys, s)
    bad = ~np.isfinite(out)
    if bad.any():
        raise_singular(np.abs(s[bad]), np.ones(int(bad.sum()), bool), "(jnwI - A)")
    return out


def _base_linear(sys: ResetStateSpace, s: np.ndarray) -> np.ndarray:
    if sys.scaled_from is not None:
        base, k = sys.scaled_from
        return k * _base_linear(base, s)
    split = _SPLIT_OF.get(sys)
    if split is not None:
        head, tail = split
        T = _tail_response(tail)(s)
        return T if head is None else _base_linear(head, s) * T
    dec = _DECOMPOSITION_OF.get(sys)
    if dec is None:
        return _ss_frequency_response(sys, s.ravel()).reshape(s.shape)
    return dec.base_linear(s)


def _ss_frequency_response(sys: ResetStateSpace, s: np.ndarray) -> np.ndarray:
    n = sys.n_states
    with np.errstate(all="ignore"):
        x = np.linalg.solve(s[:, None, None] * np.eye(n) - sys.A, np.broadcast_to(sys.B, (s.size, n, 1)))
    return (sys.C @ x)[:, 0, 0] + sys.D[0, 0]


def decomposition(sys: ResetStateSpace) -> Decomposition | None:
    """The decomposition of ``sys`` (None: ill-conditioned, eqs. 2/4 are evaluated literally), built once per system
    and shared with equal systems."""
    return _DECOMPOSITION_OF.get(sys)


def linear_tail_split(sys: ResetStateSpace) -> tuple[ResetStateSpace | None, tuple[Block, ...]] | None:
    """(compiled head or None, tail blocks) when ``sys`` was compiled from a series with a linear tail
    (:meth:`Block.split_linear_tail`), else None. Found once per system, the whole controller's modes checked as
    evaluating it whole checks them."""
    return _SPLIT_OF.get(sys)


def _find_split(sys: ResetStateSpace) -> tuple[ResetStateSpace | None, tuple[Block, ...]] | None:
    if sys.structure is not None:
        head, tail = sys.structure.split_linear_tail
        if tail:
            check_modes(sys)
            # the trigger sees e, the head's input: the head carries the controller's trigger filter
            return (None if head is None else head.compile().with_trigger(sys.trigger), tail)
    return None


def _find_decomposition(sys: ResetStateSpace) -> Decomposition | None:
    hit = _DECOMPOSITIONS_BY_CONTENT.get(sys.content_key)
    if hit is not None:
        return hit[0]
    dec = decompose(sys)
    _DECOMPOSITIONS_BY_CONTENT.put(sys.content_key, (dec,))  # a tuple: None (no decomposition) is a result too
    return dec


# By content: a request compiles its controllers afresh, and while ω_c is dragged (it only sets the normalisation
# gain) the systems, so their decompositions and responses, are the same every time.
_DECOMPOSITIONS_BY_CONTENT = LRU(256)
_RESPONSES_BY_CONTENT = LRU(256)
_RESPONSE_CACHE_MAX_BYTES = 256 * 1024  # not a 20 000-point, 50-harmonic request
_RESPONSE_CACHE_MIN_POINTS = 16  # not the few points of a root finder's step (weighing them costs more than they do)
# By system object: computed on first use, dropped with the system.
_DECOMPOSITION_OF: PerObject[ResetStateSpace, Decomposition | None] = PerObject(_find_decomposition)
_SPLIT_OF: PerObject[ResetStateSpace, tuple[ResetStateSpace | None, tuple[Block, ...]] | None] = PerObject(_find_split)


def clear_caches() -> None:
    """Forget every cached decomposition, split and response (benchmarks and tests measure the computation)."""
    for c in (_DECOMPOSITIONS_BY_CONTENT, _RESPONSES_BY_CONTENT, _DECOMPOSITION_OF, _SPLIT_OF):
        c.clear()


def _with_linear_tail(
    head: ResetStateSpace | None, tail: tuple[Block, ...], w: np.ndarray, orders: np.ndarray
) -> np.ndarray:
    """G_n(w) = G_n,head(w) T(jnw) for a controller compiled from series(head, *tail), tail linear
    (:meth:`Block.split_linear_tail`); without a head the controller is linear: G_1 = T, no harmonics.

    The head's decomposition is smaller than the whole controller's (CgLp-PI²D: 1 state of 6) and stays the same
    while a parameter of the tail is dragged; the tail is a product of rational functions at jnw.
    """
    s = 1j * orders[:, None] * w[None, :]
    T = _tail_response(tail)(s)
    bad = ~np.isfinite(T)
    if bad.any():
        raise_singular(np.abs(s[bad]), np.ones(int(bad.sum()), bool), "(jnwI - A)")
    if head is None:
        return np.where((orders == 1)[:, None], T, 0)
    return hosidf_w(head, w, orders) * T


# --------------------------------------------------------------------------------------------
# Literal transcriptions of eqs. 2-4: the fallback, and the yardstick of the tests


def hosidf_direct(sys: ResetStateSpace, w: np.ndarray, orders: np.ndarray) -> np.ndarray:
    """Vectorised literal eqs. 2-4 with batched expm and solve (used when the decomposition is ill-conditioned)."""
    A, B, C, D, AR = sys.A, sys.B, sys.C, sys.D, sys.reset_matrix
    n_states = A.shape[0]
    eye = np.eye(n_states)
    E = sla.expm((np.pi / w)[:, None, None] * A)  # e^{A pi/w}
    Delta = eye + E
    DeltaR = eye + AR @ E
    Lam = (w**2)[:, None, None] * eye + A @ A
    if np.any(np.linalg.cond(DeltaR) > 1e13):
        raise_singular(w, np.linalg.cond(DeltaR) > 1e13, "Delta_R = I + A_R e^{A pi/w}")
    LamInvB = np.linalg.solve(Lam, np.broadcast_to(B, (w.size, n_states, 1)))
    # Theta_D B = -(2w^2/pi) Delta (Delta_R^-1 A_R Delta Lambda^-1 - Lambda^-1) B  (eq. 3)
    GB = np.linalg.solve(DeltaR, AR @ (Delta @ LamInvB)) - LamInvB
    ThB = -(2 * w**2 / np.pi)[:, None, None] * (Delta @ GB)
    out = np.empty((orders.size, w.size), complex)
    for i, n in enumerate(orders):
        M = (1j * n * w)[:, None, None] * eye - A  # jnwI - A
        if n == 1:
            out[i] = (C @ np.linalg.solve(M, B + 1j * ThB))[:, 0, 0] + D[0, 0]  # eq. 2
        else:
            out[i] = (C @ np.linalg.solve(M, 1j * ThB))[:, 0, 0]  # eq. 4
    return out


def hosidf_reference(sys: ResetStateSpace, w_rad_s, n: int) -> np.ndarray:
    """Straightforward per-frequency transcription of eqs. 2-4 (scipy.linalg.expm, solve).

    Slow on purpose: the yardstick for tests and benchmarks.
    """
    A, B, C, D, AR = sys.A, sys.B, sys.C, sys.D, sys.reset_matrix
    I = np.eye(A.shape[0])
    out = []
    for w in np.atleast_1d(w_rad_s):
        if n % 2 == 0:
            out.append(0.0)
            continue
        E = sla.expm(A * np.pi / w)
        Delta = I + E
        DeltaR = I + AR @ E
        LamInv = np.linalg.inv(w**2 * I + A @ A)
        GammaR = np.linalg.solve(DeltaR, AR @ Delta @ LamInv)
        if n == 1:
            ThetaD = -(2 * w**2 / np.pi) * Delta @ (GammaR - LamInv)  # eq. 3
            out.append((C @ np.linalg.solve(1j * w * I - A, (I + 1j * ThetaD) @ B) + D)[0, 0])  # eq. 2
        else:
            out.append(  # eq. 4, in the paper's form -2w^2 C / (j pi) (A - jnwI)^-1 Delta (Gamma_R - Lambda^-1) B
                (-2 * w**2 / (1j * np.pi) * C @ np.linalg.solve(A - 1j * n * w * I, Delta @ (GammaR - LamInv) @ B))[
                    0, 0
                ]
            )
    return np.array(out, dtype=complex)
