"""Describing function (DF) and higher-order sinusoidal-input describing functions (HOSIDF).

Paper eq. 2 (Guo et al. 2009) and eq. 4 (Heinen 2018) on the whole controller (A, B, C, D, A_R):

    G(jw)    = C (jwI - A)^-1 (I + j Theta_D(w)) B + D                     (eq. 2)
    G(jw, n) = C (jnwI - A)^-1 j Theta_D(w) B,  odd n >= 3; 0 for even n  (eq. 4)
    Theta_D  = -(2 w^2 / pi) Delta (Gamma_R - Lambda^-1),   Lambda = w^2 I + A^2,
    Delta    = I + e^{A pi/w},  Delta_R = I + A_R e^{A pi/w},  Gamma_R = Delta_R^-1 A_R Delta Lambda^-1.

Fast evaluation (exact algebra, no approximation). Since Delta_R^-1 A_R Delta - I = Delta_R^-1 (A_R - I)
and A_R - I = -U diag(p) U^T with U the columns of the reset states and p = 1 - gamma, the Woodbury
identity gives

    Theta_D B = (2 w^2 / pi) U (diag(p)^-1 - K)^-1 g,    K = U^T e^{tA} (I + e^{tA})^-1 U,
    g = U^T (w^2 I + A^2)^-1 B,   t = pi / w,

an n_r x n_r problem per frequency (n_r = number of reset states), and det Delta_R = det Delta ·
det(I - diag(p) K). The matrix functions of A are evaluated for all frequencies at once through a
block diagonalisation A = V diag(T_1, ..., T_k) V^-1 computed once per controller: singleton
eigenvalues give scalar functions; clusters of (nearly) repeated eigenvalues (double integrators,
equal filter corners) keep an upper-triangular block T_c = mu I + N whose exponential is
e^{t mu} e^{tN} by a Taylor series with scaling and squaring, and whose resolvents are back
substitutions (compiled with numba). When the decomposition is ill-conditioned the module falls back
to batched ``scipy.linalg.expm`` and ``numpy.linalg.solve``.

A controller compiled from a block diagram ``series(head, *tail)`` with a linear tail is evaluated as
G_n(w) = G_n,head(w) T(jnw) (:meth:`Block.split_linear_tail`): only the head, which holds the reset states, is
decomposed, and the tail is a product of rational functions.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numba
import numpy as np
import scipy.linalg as sla

from .blocks import ResetStateSpace
from .cache import LRU
from .errors import InvalidFrequencyError, ResetLabError, SingularResetError, UnstableModeError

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
    scaled_from = sys.__dict__.get("_scaled_from")
    if scaled_from is not None:  # k times a system whose decomposition may be cached: eqs. 2, 4 are linear in C, D
        base, k = scaled_from
        return k * hosidf_w(base, w_rad_s, orders)
    w = np.asarray(w_rad_s, dtype=float)
    orders = np.asarray(list(orders), dtype=int)
    out = np.zeros((orders.size, w.size), dtype=complex)
    odd = orders % 2 == 1
    if not odd.any():
        return out
    odd_orders = np.unique(orders[odd])
    system_key = _content_key(sys)
    key = (system_key, w.tobytes(), odd_orders.tobytes())
    vals = _RESPONSES.get(key)
    if vals is None:
        split = _linear_tail(sys)
        if split is not None:
            vals = _with_linear_tail(*split, w, odd_orders)
        else:
            spec = _spectral(sys, system_key)
            vals = _direct(sys, w, odd_orders) if spec is None else spec.evaluate(w, odd_orders)
        if vals.nbytes <= _RESPONSE_CACHE_MAX_BYTES:  # the UI's grids; not a 20 000-point, 50-harmonic request
            vals.setflags(write=False)  # shared by later calls: never written, `out` below is a fresh array
            _RESPONSES.put(key, vals)
    lookup = {int(k): vals[i] for i, k in enumerate(odd_orders)}
    for i, k in enumerate(orders):
        if k % 2 == 1:
            out[i] = lookup[int(k)]
    return out


def _linear_tail(sys: ResetStateSpace) -> tuple[ResetStateSpace | None, tuple] | None:
    """(compiled head or None, tail blocks) when ``sys`` was compiled from a series with a linear tail
    (:meth:`Block.split_linear_tail`), else None. Found once per system, the whole controller's modes checked as
    evaluating it whole checks them."""
    cached = sys.__dict__.get("_linear_tail", False)
    if cached is not False:
        return cached
    split = None
    if sys.structure is not None:
        head, tail = sys.structure.split_linear_tail
        if tail:
            _check_modes(sys)
            split = (None if head is None else head.compile(), tail)
    object.__setattr__(sys, "_linear_tail", split)
    return split


def _with_linear_tail(head: ResetStateSpace | None, tail, w: np.ndarray, orders: np.ndarray) -> np.ndarray:
    """G_n(w) = G_n,head(w) T(jnw) for a controller compiled from series(head, *tail), tail linear
    (:meth:`Block.split_linear_tail`); without a head the controller is linear: G_1 = T, no harmonics.

    The head's decomposition is smaller than the whole controller's (CgLp-PI²D: 1 state of 6) and stays the same
    while a parameter of the tail is dragged; the tail is a product of rational functions at jnw.
    """
    s = 1j * orders[:, None] * w[None, :]
    T = np.ones(s.shape, complex)
    with np.errstate(invalid="ignore", over="ignore"):
        for block in tail:
            T = T * block.freqresp(s)
    bad = ~np.isfinite(T)
    if bad.any():
        _raise_singular(np.abs(s[bad]), np.ones(int(bad.sum()), bool), "(jnwI - A)")
    if head is None:
        return np.where((orders == 1)[:, None], T, 0)
    return hosidf_w(head, w, orders) * T


def _check_modes(sys: ResetStateSpace, lam: np.ndarray | None = None) -> None:
    """Refuse a reset controller with a mode of positive real part; ``lam``: the eigenvalues of A, if known."""
    if lam is None:
        lam = np.linalg.eigvals(sys.A) if sys.n_states else np.zeros(0, complex)
    scale = max(1.0, float(np.linalg.norm(sys.A, 1)) if sys.n_states else 1.0)
    bad = lam[lam.real > 1e-9 * scale]
    if bad.size and not sys.is_linear:
        raise UnstableModeError(
            f"controller has a mode with positive real part (s = {bad[0]:.6g}); the describing function of a "
            "reset system is only defined for controllers without unstable modes"
        )


def _raise_singular(w: np.ndarray, bad: np.ndarray, what: str):
    i = int(np.flatnonzero(bad)[0])
    f = w[i] / (2 * np.pi)
    raise SingularResetError(f"{what} is singular at {f:.6g} Hz; the describing function is undefined there", f)


# --------------------------------------------------------------------------------------------
# Fast path: block-diagonal (spectral) evaluation


class _Spectral:
    """Precomputed block diagonalisation of A for one controller."""

    def __init__(
        self,
        sys: ResetStateSpace,
        V: np.ndarray,
        Vinv: np.ndarray,
        singles: np.ndarray,
        lam: np.ndarray,
        clusters: list[tuple[np.ndarray, np.ndarray, complex]],
    ):
        self.sys = sys
        r = sys.reset_indices
        self.p = np.array([1.0 - sys.reset[i] for i in r])  # diag(I - A_R) on the reset states
        b = Vinv @ sys.B[:, 0].astype(complex)
        c = sys.C[0].astype(complex) @ V
        Ur = Vinv[:, r]  # V^-1 U
        Vr = V[r, :]  # U^T V
        self.D = complex(sys.D[0, 0])
        self.singles = singles
        self.lam = lam
        self.b_s, self.c_s, self.Ur_s, self.Vr_s = b[singles], c[singles], Ur[singles], Vr[:, singles]
        self.cX_s = self.c_s[:, None] * np.concatenate([self.b_s[:, None], self.Ur_s], 1)  # (ns, 1 + nr)
        self.clusters = [_Cluster(T, mu, b[idx], c[idx], Ur[idx], Vr[:, idx]) for idx, T, mu in clusters]

    def _resolvent_terms(self, s: np.ndarray, with_b: bool = True):
        """c (sI - A)^-1 [B, U] for an array of s, shape s.shape + (1 + nr,); only the U columns if not with_b."""
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            res = 1.0 / (s[..., None] - self.lam)  # singleton modes
        cy = res @ (self.cX_s if with_b else self.cX_s[:, 1:])
        for cl in self.clusters:
            cy = cy + cl.resolvent_cX(s, with_b)
        if not np.all(np.isfinite(cy)):
            bad = ~np.isfinite(cy).all(-1)
            _raise_singular(np.abs(s[bad]), np.ones(int(bad.sum()), bool), "(jnwI - A)")
        return cy

    def evaluate(self, w: np.ndarray, orders: np.ndarray) -> np.ndarray:
        nr = self.p.size
        if not nr:  # linear controller: the DF is the frequency response, harmonics vanish
            out = np.zeros((orders.size, w.size), complex)
            if (orders == 1).any():
                out[orders == 1] = self._resolvent_terms(1j * w)[..., 0] + self.D
            return out
        w2 = w**2
        t = np.pi / w
        # c (jnwI - A)^-1 [B, U]: the B column only for the DF (n = 1), the U columns for every order
        jnw = 1j * orders[:, None] * w[None, :]
        first = self._resolvent_terms(jnw[:1], with_b=orders[0] == 1)
        rest = self._resolvent_terms(jnw[1:], with_b=False) if orders.size > 1 else np.zeros((0, w.size, nr), complex)
        cu = np.concatenate([first[..., -nr:], rest], axis=0)
        lin = first[..., 0] if orders[0] == 1 else np.zeros((1, w.size), complex)
        lin = np.concatenate([lin, np.zeros((orders.size - 1, w.size), complex)], axis=0)  # (H, F)
        # singleton modes: Lambda^-1 = (w^2 + lam^2)^-1, e^{tA}(I + e^{tA})^-1 = logistic
        with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
            et = np.exp(t[:, None] * self.lam)
            delta = 1.0 + et  # Delta (F, ns)
            g = (self.b_s / (w2[:, None] + self.lam**2)) @ self.Vr_s.T  # U^T Lambda^-1 B  (F, nr)
            K = ((et / delta)[:, None, :] * self.Vr_s[None]) @ self.Ur_s  # (F, nr, nr)
        diag_lam = [w2[:, None] + self.lam**2]
        diag_delta = [delta]
        for cl in self.clusters:
            g = g + cl.lambda_inv_b(w2)
            fU, dd = _cluster_delta(cl, t)  # f(T) Ur and the diagonal of Delta on the cluster
            K = K + cl.Vr @ fU
            diag_lam.append(w2[:, None] + np.diag(cl.T) ** 2)
            diag_delta.append(dd)
        # Lambda and Delta are triangular in these coordinates: singular where a diagonal entry vanishes
        dl = np.concatenate(diag_lam, 1)
        bad = np.abs(dl) <= 1e-13 * (w2[:, None] + np.abs(dl - w2[:, None]))
        if bad.any():
            _raise_singular(w, bad.any(1), "Lambda = w^2 I + A^2")
        dd = np.concatenate(diag_delta, 1)
        bad = np.abs(dd) <= 1e-13 * (1.0 + np.abs(dd - 1.0))
        if bad.any():
            _raise_singular(w, bad.any(1), "Delta_R (via Delta = I + e^{A pi/w})")
        S = np.diag(1.0 / self.p)[None] - K  # diag(p)^-1 - K  (F, nr, nr)
        _check_delta_r(S, K, w)
        sol = g / S[:, 0] if nr == 1 else np.linalg.solve(S, g[..., None])[..., 0]
        theta = (2 * w2 / np.pi)[:, None] * sol  # Theta_D B in U-coordinates
        harm = 1j * (cu * theta).sum(-1)
        out = np.where(orders[:, None] == 1, lin + self.D + harm, harm)
        return out


class _Cluster:
    """One upper-triangular block T = mu I + N of the decomposition, with the projections it feeds.

    Resolvents and Lambda^-1 are back substitutions (compiled, :func:`_triu_apply`); e^{tT} is a
    Taylor series in N (:func:`_cluster_delta`) whose powers are formed here once.
    """

    def __init__(self, T, mu, b, c, Ur, Vr):
        self.T, self.mu, self.Ur, self.Vr = T, mu, np.ascontiguousarray(Ur), np.ascontiguousarray(Vr)
        m = T.shape[0]
        self.N = T - mu * np.eye(m)
        self.rho = float(np.abs(np.diag(self.N)).max())
        K = m + 30  # enough for any tail ratio <= 1/4 (_series_terms)
        powers = [np.eye(m, dtype=complex)]
        for _ in range(K):
            powers.append(powers[-1] @ self.N)
        self.powers = np.array(powers)
        self.power_norms = np.abs(self.powers).max(axis=(1, 2))  # max |N^k|, to cut the Taylor series early
        self.c = np.ascontiguousarray(c[None, :])
        self.X = np.ascontiguousarray(np.concatenate([b[:, None], Ur], axis=1))  # [b, Ur]  (m, 1 + nr)
        self.XU = np.ascontiguousarray(self.X[:, 1:])
        self.b = np.ascontiguousarray(b[:, None])
        self.T2 = T @ T

    def lambda_inv_b(self, w2: np.ndarray) -> np.ndarray:
        """Vr (w^2 I + T^2)^-1 b for all w (T^2 is upper triangular with a constant off-diagonal)."""
        diag = np.ascontiguousarray(w2[:, None] + np.diag(self.T2)[None, :], complex)
        return _triu_apply(diag, np.triu(self.T2, 1), self.b, self.Vr)

    def resolvent_cX(self, s: np.ndarray, with_b: bool = True) -> np.ndarray:
        """c (sI - T)^-1 [b, Ur] (or only c (sI - T)^-1 Ur) for an array of s."""
        flat = np.asarray(s, complex).ravel()
        diag = np.ascontiguousarray(flat[:, None] - np.diag(self.T)[None, :])
        X = self.X if with_b else self.XU
        return _triu_apply(diag, -np.triu(self.T, 1), X, self.c).reshape(np.shape(s) + (-1,))


@numba.njit(cache=True, nogil=True)
def _triu_apply(diag, upper, R, L):
    """For each point p: L (diag(diag[p]) + upper)^-1 R with ``upper`` strictly upper triangular; (P, l*k)."""
    P, m = diag.shape
    k = R.shape[1]
    nl = L.shape[0]
    out = np.empty((P, nl * k), dtype=np.complex128)
    Y = np.empty((m, k), dtype=np.complex128)
    for p in range(P):
        for i in range(m - 1, -1, -1):
            for c in range(k):
                acc = R[i, c]
                for j in range(i + 1, m):
                    acc -= upper[i, j] * Y[j, c]
                Y[i, c] = acc / diag[p, i]
        for a in range(nl):
            for c in range(k):
                acc = 0j
                for i in range(m):
                    acc += L[a, i] * Y[i, c]
                out[p, a * k + c] = acc
    return out


def _check_delta_r(S: np.ndarray, K: np.ndarray, w: np.ndarray):
    # det Delta_R = det Delta · det(I - diag(p) K); flag a vanishing or ill-conditioned n_r x n_r factor
    if S.shape[-1] == 1:
        bad = np.abs(S[:, 0, 0]) <= 1e-12 * (np.abs(np.diagonal(S + K, axis1=1, axis2=2)[:, 0]) + np.abs(K[:, 0, 0]))
    else:
        with np.errstate(all="ignore"):
            bad = ~(np.linalg.cond(S) < 1e12)
    if bad.any():
        _raise_singular(w, bad, "Delta_R = I + A_R e^{A pi/w}")


def _series_terms(m: int, q: float, factorial: bool = False) -> int:
    """Highest power needed in a series in N (m x m, nilpotent part exact) whose tail ratio is q <= 1/4.

    Terms past N^{m-1} carry at least one factor of the cluster spread: the tail beyond j extra terms is
    bounded by C(m-1+j, m-1) q^j (Neumann series) or that over j! (exponential series).
    """
    if q <= 0:
        return m - 1  # N strictly upper triangular: N^m = 0
    q = min(q, 0.25)
    j, tail = 0, 1.0
    while tail > 1e-17:
        j += 1
        tail = math.comb(m - 1 + j, m - 1) * q**j / (math.factorial(j) if factorial else 1.0)
    return m - 1 + j


def _cluster_delta(cl: _Cluster, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For all t: f(T) Ur = Ur - (I + e^{tT})^-1 Ur and the diagonal of Delta = I + e^{tT} on the cluster.

    e^{tT} = e^{t mu} e^{tN}, T = mu I + N upper triangular: N has a small spectral radius rho (the cluster's spread)
    and a nilpotent off-diagonal part, so the Taylor series sum_k (t^k/k!) N^k is cut where the tail (t rho)^j / j!
    falls below 1e-17 (m terms when the cluster is exact); the powers N^k are formed once per cluster. Frequencies
    with t rho > 1/4 are scaled by 2^-s and squared s times; where e^{tT} underflows it is 0.
    """
    m = cl.T.shape[0]
    rho = cl.rho
    K = _series_terms(m, min(0.25, float(t.max()) * rho), factorial=True)
    if rho == 0:
        s_f = np.zeros(t.size, np.int64)
    else:
        s_f = np.maximum(0, np.ceil(np.log2(np.maximum(4 * t * rho, 1e-300)))).astype(np.int64)
    nrm = float(np.abs(cl.N).sum(0).max())
    with np.errstate(divide="ignore"):
        s_f[t * cl.mu.real + (m - 1) * np.log1p(t * nrm) + t * rho < -760.0] = -1
    return _delta_kernel(
        np.ascontiguousarray(t), complex(cl.mu), cl.powers, cl.power_norms, K, s_f, cl.Ur.astype(complex)
    )


@numba.njit(cache=True, nogil=True)
def _delta_kernel(t, mu, powers, pnorm, K, s_f, Ur):
    F = t.size
    m = powers.shape[1]
    nr = Ur.shape[1]
    fU = np.empty((F, m, nr), dtype=np.complex128)
    dd = np.empty((F, m), dtype=np.complex128)
    E = np.empty((m, m), dtype=np.complex128)
    E2 = np.empty((m, m), dtype=np.complex128)
    y = np.empty((m, nr), dtype=np.complex128)
    for f in range(F):
        if s_f[f] < 0:  # e^{tT} underflows: Delta = I, f(T) = 0
            for i in range(m):
                dd[f, i] = 1.0
                for c in range(nr):
                    fU[f, i, c] = 0.0
            continue
        tt = t[f] / 2.0 ** s_f[f]
        for i in range(m):
            for j in range(m):
                E[i, j] = 0.0
        coef = 1.0
        emax = 0.0
        for k in range(K + 1):  # sum_k tt^k / k! N^k (upper triangle), cut once the terms are negligible
            if k > 0:
                coef *= tt / k
            if k >= m and coef * pnorm[k] <= 1e-17 * emax:
                break
            for i in range(m):
                for j in range(i, m):
                    E[i, j] += coef * powers[k, i, j]
            if k == m - 1:
                for i in range(m):
                    for j in range(i, m):
                        emax = max(emax, abs(E[i, j]))
        for _ in range(s_f[f]):  # squaring, upper-triangular products
            for i in range(m):
                for j in range(i, m):
                    acc = 0j
                    for q in range(i, j + 1):
                        acc += E[i, q] * E[q, j]
                    E2[i, j] = acc
            for i in range(m):
                for j in range(i, m):
                    E[i, j] = E2[i, j]
        scale = np.exp(t[f] * mu)
        for i in range(m):
            for j in range(i, m):
                E[i, j] *= scale
            E[i, i] += 1.0  # Delta = I + e^{tT}
            dd[f, i] = E[i, i]
        for i in range(m - 1, -1, -1):  # (I + E) y = Ur
            for c in range(nr):
                acc = Ur[i, c]
                for j in range(i + 1, m):
                    acc -= E[i, j] * y[j, c]
                y[i, c] = acc / E[i, i]
        for i in range(m):
            for c in range(nr):
                fU[f, i, c] = Ur[i, c] - y[i, c]
    return fU, dd


def _cluster(lam: np.ndarray, vecs: np.ndarray, scale: float) -> list[np.ndarray]:
    """Single-linkage clusters of eigenvalues closer than 1e-3 relative or 1e-6 * ||A||, or whose eigenvectors
    are parallel to 1e-6 (|cos| >= 1 - 1e-6: near-defective, as 0 and -w_b/3000 of the band-pass reset factor,
    whose separate blocks cost 6 digits of its small harmonics; presets' eigenvectors are >= 1.8e-4 apart)."""
    n = lam.size
    parent = list(range(n))
    unit = vecs / np.linalg.norm(vecs, axis=0)
    parallel = np.abs(unit.conj().T @ unit) >= 1 - 1e-6

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            d = abs(lam[i] - lam[j])
            if d <= 1e-3 * max(abs(lam[i]), abs(lam[j])) or d <= 1e-6 * scale or parallel[i, j]:
                parent[find(i)] = find(j)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    return [np.array(g) for g in groups.values()]


# By system content: a request compiles its controllers afresh, and while ω_c is dragged (it only sets the
# normalisation gain) the systems, so their decompositions and responses, are the same every time.
_SPECTRA = LRU(256)
_RESPONSES = LRU(256)
_RESPONSE_CACHE_MAX_BYTES = 256 * 1024


def _content_key(sys: ResetStateSpace) -> tuple:
    return (sys.A.shape, sys.A.tobytes(), sys.B.tobytes(), sys.C.tobytes(), sys.D.tobytes(), sys.reset)


def _spectral(sys: ResetStateSpace, key: tuple | None = None) -> _Spectral | None:
    """The decomposition of ``sys`` (``key``: its :func:`_content_key`, when the caller has it)."""
    cached = sys.__dict__.get("_spectral_cache", False)
    if cached is not False:
        return cached
    key = _content_key(sys) if key is None else key
    hit = _SPECTRA.get(key)
    spec = hit[0] if hit is not None else _build_spectral(sys)
    if hit is None:
        _SPECTRA.put(key, (spec,))  # a tuple: None (no decomposition, use _direct) is a result too
    object.__setattr__(sys, "_spectral_cache", spec)
    return spec


def _build_spectral(sys: ResetStateSpace) -> _Spectral | None:
    n = sys.n_states
    if n == 0:
        return _Spectral(
            sys, np.zeros((0, 0), complex), np.zeros((0, 0), complex), np.zeros(0, int), np.zeros(0, complex), []
        )
    lam, vecs = np.linalg.eig(sys.A)
    _check_modes(sys, lam)
    groups = _cluster(lam, vecs, max(1.0, float(np.linalg.norm(sys.A, 1))))
    cols, singles_lam, clusters = [], [], []
    singles_pos = []
    pos = 0
    for g in groups:
        if g.size == 1:
            cols.append(vecs[:, g])
            singles_lam.append(lam[g[0]])
            singles_pos.append(pos)
            pos += 1
            continue
        members = lam[g]
        others = np.delete(lam, g)
        gap = np.min(np.abs(others[:, None] - members[None, :])) if others.size else np.inf
        radius = np.max(np.abs(members[:, None] - members[None, :]))
        tol = radius + 0.5 * (gap - radius) if np.isfinite(gap) else np.inf
        T, Z, sdim = sla.schur(
            sys.A.astype(complex),
            output="complex",
            sort=lambda x, mem=members, tol=tol: bool(np.min(np.abs(x - mem)) <= tol),
        )
        if sdim != g.size:
            return None
        m = g.size
        cols.append(Z[:, :m])
        Tc = np.triu(T[:m, :m])
        # shift by the eigenvalue of largest real part: N = T - mu I then has Re(eig) <= 0 and e^{tN} cannot
        # overflow for large t (a mean shift can: e^{t rho} with t = pi/w at low frequency)
        dg = np.diag(Tc)
        clusters.append((np.arange(pos, pos + m), Tc, complex(dg[np.argmax(dg.real)])))
        pos += m
    V = np.hstack(cols)
    if np.linalg.cond(V) > 1e8:
        return None
    Vinv = np.linalg.inv(V)
    return _Spectral(sys, V, Vinv, np.array(singles_pos, dtype=int), np.array(singles_lam, complex), clusters)


# --------------------------------------------------------------------------------------------
# Fallback and reference transcriptions of eqs. 2 and 4


def _direct(sys: ResetStateSpace, w: np.ndarray, orders: np.ndarray) -> np.ndarray:
    """Vectorised literal eqs. 2/4 with batched expm and solve (used when the spectral form is ill-conditioned)."""
    A, B, C, D, AR = sys.A, sys.B, sys.C, sys.D, sys.reset_matrix
    n = A.shape[0]
    eye = np.eye(n)
    E = sla.expm((np.pi / w)[:, None, None] * A)
    Delta = eye + E
    DeltaR = eye + AR @ E
    Lam = (w**2)[:, None, None] * eye + A @ A
    if np.any(np.linalg.cond(DeltaR) > 1e13):
        _raise_singular(w, np.linalg.cond(DeltaR) > 1e13, "Delta_R = I + A_R e^{A pi/w}")
    LamInvB = np.linalg.solve(Lam, np.broadcast_to(B, (w.size, n, 1)))
    # Theta_D B = -(2w^2/pi) Delta (Delta_R^-1 A_R Delta Lambda^-1 - Lambda^-1) B
    GB = np.linalg.solve(DeltaR, AR @ (Delta @ LamInvB)) - LamInvB
    ThB = -(2 * w**2 / np.pi)[:, None, None] * (Delta @ GB)
    out = np.empty((orders.size, w.size), complex)
    for i, k in enumerate(orders):
        M = (1j * k * w)[:, None, None] * eye - A
        if k == 1:
            out[i] = (C @ np.linalg.solve(M, B + 1j * ThB))[:, 0, 0] + D[0, 0]
        else:
            out[i] = (C @ np.linalg.solve(M, 1j * ThB))[:, 0, 0]
    return out


def hosidf_reference(sys: ResetStateSpace, w_rad_s, n: int) -> np.ndarray:
    """Straightforward per-frequency transcription of eqs. 2 and 4 (scipy.linalg.expm, solve).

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
            ThetaD = -(2 * w**2 / np.pi) * Delta @ (GammaR - LamInv)
            out.append((C @ np.linalg.solve(1j * w * I - A, (I + 1j * ThetaD) @ B) + D)[0, 0])
        else:
            out.append(
                (-2 * w**2 / (1j * np.pi) * C @ np.linalg.solve(A - 1j * n * w * I, Delta @ (GammaR - LamInv) @ B))[
                    0, 0
                ]
            )
    return np.array(out, dtype=complex)
