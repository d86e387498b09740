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
e^{t mu} e^{tN} by a Taylor series with scaling and squaring. When that decomposition is
ill-conditioned the module falls back to batched ``scipy.linalg.expm`` and ``numpy.linalg.solve``.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Iterable, Sequence

import numpy as np
import scipy.linalg as sla

from .blocks import ResetStateSpace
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
            f"{field}[{bad[0]}] = {f[bad[0]]!r}: frequencies must be positive and finite", field)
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
    w = np.asarray(w_rad_s, dtype=float)
    orders = np.asarray(list(orders), dtype=int)
    out = np.zeros((orders.size, w.size), dtype=complex)
    odd = orders % 2 == 1
    if not odd.any():
        return out
    odd_orders = np.unique(orders[odd])
    spec = _spectral(sys)
    if spec is None:
        vals = _direct(sys, w, odd_orders)
    else:
        vals = spec.evaluate(w, odd_orders)
    lookup = {int(k): vals[i] for i, k in enumerate(odd_orders)}
    for i, k in enumerate(orders):
        if k % 2 == 1:
            out[i] = lookup[int(k)]
    return out


def _check_modes(sys: ResetStateSpace) -> np.ndarray:
    lam = np.linalg.eigvals(sys.A) if sys.n_states else np.zeros(0, complex)
    scale = max(1.0, float(np.linalg.norm(sys.A, 1)) if sys.n_states else 1.0)
    bad = lam[lam.real > 1e-9 * scale]
    if bad.size and not sys.is_linear:
        raise UnstableModeError(
            f"controller has a mode with positive real part (s = {bad[0]:.6g}); the describing function of a "
            "reset system is only defined for controllers without unstable modes")
    return lam


def _raise_singular(w: np.ndarray, bad: np.ndarray, what: str):
    i = int(np.flatnonzero(bad)[0])
    f = w[i] / (2 * np.pi)
    raise SingularResetError(f"{what} is singular at {f:.6g} Hz; the describing function is undefined there", f)


# --------------------------------------------------------------------------------------------
# Fast path: block-diagonal (spectral) evaluation


class _Spectral:
    """Precomputed block diagonalisation of A for one controller."""

    def __init__(self, sys: ResetStateSpace, V: np.ndarray, Vinv: np.ndarray, singles: np.ndarray,
                 lam: np.ndarray, clusters: list[tuple[np.ndarray, np.ndarray, complex]]):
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
        self.clusters = [_Cluster(T, mu, b[idx], c[idx], Ur[idx], Vr[:, idx]) for idx, T, mu in clusters]

    def evaluate(self, w: np.ndarray, orders: np.ndarray) -> np.ndarray:
        nr = self.p.size
        w2 = w ** 2
        t = np.pi / w
        jnw = 1j * orders[:, None] * w[None, :]  # (H, F)
        # resolvent terms c (jnwI - A)^-1 [B, U]: (H, F) and (H, F, nr)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            res = 1.0 / (jnw[..., None] - self.lam[None, None, :])  # (H, F, ns)
        lin = (res * (self.c_s * self.b_s)).sum(-1)
        cu = (res * self.c_s) @ self.Ur_s if nr else None
        if nr:
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                lam_inv = 1.0 / (w2[:, None] + self.lam[None, :] ** 2)  # Lambda^-1 (F, ns)
                et = np.exp(t[:, None] * self.lam[None, :])
                delta = 1.0 + et  # Delta (F, ns)
                logistic = et / delta  # e^{tA}(I + e^{tA})^-1
            g = (lam_inv * self.b_s) @ self.Vr_s.T  # (F, nr)
            K = (logistic[:, None, :] * self.Vr_s[None]) @ self.Ur_s  # (F, nr, nr)
            bad_lam = np.abs(w2[:, None] + self.lam[None, :] ** 2) <= 1e-13 * (w2[:, None] + np.abs(self.lam) ** 2)
            bad_delta = np.abs(delta) <= 1e-13 * (1.0 + np.abs(et))
        else:
            g = K = bad_lam = bad_delta = None
        for cl in self.clusters:
            cy = cl.resolvent(jnw, cl.cX)  # c (jnwI - T)^-1 [b, Ur]
            lin = lin + cy[..., 0]
            if nr:
                cu = cu + cy[..., 1:]
                g = g + cl.lambda_inv_b(w2)  # U^T V (w^2 I + T^2)^-1 b
                m = cl.T.shape[0]
                E = _expm_triu(cl, t)  # e^{tT} (F, m, m)
                Dm = np.eye(m) + E
                # f(T) Ur = Ur - (I + E)^-1 Ur
                fU = cl.Ur[None] - _triu_solve(Dm, np.broadcast_to(cl.Ur, (w.size,) + cl.Ur.shape))
                K = K + cl.Vr @ fU
                lam_c = np.diag(cl.T)
                bad_lam = np.concatenate([bad_lam, np.abs(w2[:, None] + lam_c ** 2) <= 1e-13 * (w2[:, None] + np.abs(lam_c) ** 2)], 1)
                dd = np.abs(np.diagonal(Dm, axis1=-2, axis2=-1))
                bad_delta = np.concatenate([bad_delta, dd <= 1e-13 * (1 + np.abs(np.diagonal(E, axis1=-2, axis2=-1)))], 1)
        if not np.all(np.isfinite(lin)):
            _raise_singular(w, ~np.isfinite(lin).all(0), "(jnwI - A)")
        out = lin + self.D * (orders[:, None] == 1)
        if not nr:  # linear controller: the DF is the frequency response, harmonics vanish
            out[orders > 1] = 0.0
            return out
        if bad_lam.any():
            _raise_singular(w, bad_lam.any(1), "Lambda = w^2 I + A^2")
        if bad_delta.any():
            _raise_singular(w, bad_delta.any(1), "Delta_R (via Delta = I + e^{A pi/w})")
        S = np.diag(1.0 / self.p)[None] - K  # diag(p)^-1 - K  (F, nr, nr)
        _check_delta_r(S, K, w)
        sol = g / S[:, 0] if nr == 1 else np.linalg.solve(S, g[..., None])[..., 0]
        theta = (2 * w2 / np.pi)[:, None] * sol  # Theta_D B in U-coordinates
        harm = 1j * (cu * theta).sum(-1)
        return np.where(orders[:, None] == 1, out + harm, harm)


class _Cluster:
    """One upper-triangular block T = mu I + N of the decomposition, with the projections it feeds.

    L (sI - T)^-1 R = sum_k L N^k R / (s - mu)^{k+1} (Neumann series, cut by :func:`_series_terms`)
    where |s - mu| >= 8 rho (rho = spread of the cluster); back substitution elsewhere.
    """

    def __init__(self, T, mu, b, c, Ur, Vr):
        self.T, self.mu, self.Ur, self.Vr = T, mu, Ur, Vr
        m = T.shape[0]
        self.N = T - mu * np.eye(m)
        self.rho = float(np.abs(np.diag(self.N)).max())
        self.K = m + 30  # enough for any tail ratio <= 1/4 (_series_terms)
        powers = [np.eye(m, dtype=complex)]
        for _ in range(self.K):
            powers.append(powers[-1] @ self.N)
        self.powers = np.array(powers)
        X = np.concatenate([b[:, None], Ur], axis=1)  # (m, 1 + nr)
        self.cX = (c[None, None, :] @ self.powers @ X[None])[:, 0, :], c[None, :], X  # (K+1, 1+nr)
        self.Vb = (Vr[None] @ self.powers @ b[None, :, None])[..., 0], Vr, b[:, None]  # (K+1, nr)

    def lambda_inv_b(self, w2: np.ndarray) -> np.ndarray:
        """Vr (w^2 I + T^2)^-1 b for all w: back substitution, the off-diagonal of T^2 is constant."""
        T2 = self.T @ self.T
        m = T2.shape[0]
        b = self.Vb[2][:, 0]
        y = [None] * m
        for i in range(m - 1, -1, -1):
            acc = np.full(w2.shape, b[i], dtype=complex)
            for k in range(i + 1, m):
                if T2[i, k] != 0:
                    acc = acc - T2[i, k] * y[k]
            y[i] = acc / (w2 + T2[i, i])
        return np.stack(y, -1) @ self.Vr.T

    def resolvent(self, s: np.ndarray, proj) -> np.ndarray:
        """L (sI - T)^-1 R for an array of s: Neumann series when it is short, back substitution otherwise."""
        Pk, L, R = proj
        m = self.T.shape[0]
        dist = np.abs(s - self.mu)
        near = dist < 8 * self.rho
        K = _series_terms(m, self.rho / max(float(dist[~near].min(initial=np.inf)), 1e-300))
        if near.any() or K > m * (m + 1) // 2:
            # back substitution with the constant off-diagonal of T: Y_i = (R_i + sum_k T_ik Y_k) / (s - T_ii)
            Y = [None] * m
            for i in range(m - 1, -1, -1):
                acc = np.broadcast_to(R[i], s.shape + R.shape[1:]).astype(complex)
                for k in range(i + 1, m):
                    if self.T[i, k] != 0:
                        acc = acc + self.T[i, k] * Y[k]
                Y[i] = acc / (s - self.T[i, i])[..., None]
            return sum(L[:, i][:, None] * Y[i][..., None, :] for i in range(m)).reshape(s.shape + (-1,))
        z = (1.0 / (s - self.mu))[..., None]
        out = Pk[K] * z
        for k in range(K - 1, -1, -1):  # Horner: z (P_0 + z (P_1 + ...))
            out = (out + Pk[k]) * z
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


def _triu_solve(M: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Back substitution for batches of upper-triangular M (..., m, m) with right-hand sides X (..., m, k)."""
    m = M.shape[-1]
    Y = np.empty(np.broadcast_shapes(M.shape[:-2], X.shape[:-2]) + X.shape[-2:], dtype=complex)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for i in range(m - 1, -1, -1):
            acc = X[..., i, :].astype(complex)
            for k in range(i + 1, m):
                acc = acc - M[..., i, k, None] * Y[..., k, :]
            Y[..., i, :] = acc / M[..., i, i, None]
    return Y


def _series_terms(m: int, q: float) -> int:
    """Highest power needed in a series in N (m x m, nilpotent part exact) whose tail ratio is q <= 1/4."""
    if q <= 0:
        return m - 1  # N strictly upper triangular: N^m = 0
    return m - 1 + int(np.ceil(np.log(1e-17) / np.log(min(q, 0.25))))


def _expm_triu(cl: "_Cluster", t: np.ndarray) -> np.ndarray:
    """e^{tT} for an upper-triangular cluster block T = mu I + N and all t: e^{t mu} e^{tN}.

    N has a small spectral radius rho (the cluster's spread) and a nilpotent off-diagonal part, so the
    Taylor series sum_k (t^k/k!) N^k is cut where the tail (t rho)^j falls below 1e-17 (m terms when the
    cluster is exact). The powers N^k do not depend on t and are formed once per cluster; frequencies
    with t rho > 1/4 are scaled by 2^-s and squared s times; where the result underflows it is 0.
    """
    m = cl.T.shape[0]
    rho = cl.rho
    K = _series_terms(m, min(0.25, float(t.max()) * rho))
    powers = cl.powers[:K + 1].reshape(K + 1, m * m)
    inv_fact = 1.0 / np.cumprod(np.r_[1.0, np.arange(1, K + 1)])
    s_f = np.zeros(t.size, int) if rho == 0 else np.maximum(0, np.ceil(np.log2(np.maximum(4 * t * rho, 1e-300)))).astype(int)
    # where e^{t Re mu} (1 + t||N||)^{m-1} e^{t rho} underflows, e^{tT} is exactly 0 in double precision
    nrm = float(np.abs(cl.N).sum(0).max())
    s_f[t * cl.mu.real + (m - 1) * np.log1p(t * nrm) + t * rho < -760.0] = -1
    E = np.zeros((t.size, m, m), dtype=complex)
    for s in np.unique(s_f[s_f >= 0]):
        idx = np.flatnonzero(s_f == s)
        tt = t[idx] / 2.0 ** s
        tk = np.cumprod(np.concatenate([np.ones((tt.size, 1)), np.broadcast_to(tt[:, None], (tt.size, K))], 1), 1)
        Es = ((tk * inv_fact) @ powers).reshape(-1, m, m)
        for _ in range(int(s)):
            Es = Es @ Es
        E[idx] = Es
    with np.errstate(under="ignore"):
        return np.exp(t * cl.mu)[:, None, None] * E


def _cluster(lam: np.ndarray, scale: float) -> list[np.ndarray]:
    """Single-linkage clusters of eigenvalues closer than 1e-3 relative or 1e-6 * ||A||."""
    n = lam.size
    parent = list(range(n))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            d = abs(lam[i] - lam[j])
            if d <= 1e-3 * max(abs(lam[i]), abs(lam[j])) or d <= 1e-6 * scale:
                parent[find(i)] = find(j)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    return [np.array(g) for g in groups.values()]


def _spectral(sys: ResetStateSpace) -> _Spectral | None:
    cached = sys.__dict__.get("_spectral_cache", False)
    if cached is not False:
        return cached
    spec = _build_spectral(sys)
    object.__setattr__(sys, "_spectral_cache", spec)
    return spec


def _build_spectral(sys: ResetStateSpace) -> _Spectral | None:
    lam = _check_modes(sys)
    n = sys.n_states
    if n == 0:
        return _Spectral(sys, np.zeros((0, 0), complex), np.zeros((0, 0), complex), np.zeros(0, int),
                         np.zeros(0, complex), [])
    scale = max(1.0, float(np.linalg.norm(sys.A, 1)))
    groups = _cluster(lam, scale)
    lam_e, vec_e = np.linalg.eig(sys.A)
    cols, singles_lam, clusters = [], [], []
    singles_pos = []
    pos = 0
    for g in groups:
        if g.size == 1:
            # eigenvector of the eigenvalue of eig() nearest to this one
            k = int(np.argmin(np.abs(lam_e - lam[g[0]])))
            v = vec_e[:, k]
            cols.append(v[:, None])
            singles_lam.append(lam_e[k])
            singles_pos.append(pos)
            pos += 1
            continue
        members = lam[g]
        others = np.delete(lam, g)
        gap = np.min(np.abs(others[:, None] - members[None, :])) if others.size else np.inf
        radius = np.max(np.abs(members[:, None] - members[None, :]))
        tol = radius + 0.5 * (gap - radius) if np.isfinite(gap) else np.inf
        T, Z, sdim = sla.schur(sys.A.astype(complex), output="complex",
                               sort=lambda x, mem=members, tol=tol: bool(np.min(np.abs(x - mem)) <= tol))
        if sdim != g.size:
            return None
        m = g.size
        cols.append(Z[:, :m])
        Tc = np.triu(T[:m, :m])
        clusters.append((np.arange(pos, pos + m), Tc, complex(np.mean(np.diag(Tc)))))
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
    Lam = (w ** 2)[:, None, None] * eye + A @ A
    if np.any(np.linalg.cond(DeltaR) > 1e13):
        _raise_singular(w, np.linalg.cond(DeltaR) > 1e13, "Delta_R = I + A_R e^{A pi/w}")
    LamInvB = np.linalg.solve(Lam, np.broadcast_to(B, (w.size, n, 1)))
    # Theta_D B = -(2w^2/pi) Delta (Delta_R^-1 A_R Delta Lambda^-1 - Lambda^-1) B
    GB = np.linalg.solve(DeltaR, AR @ (Delta @ LamInvB)) - LamInvB
    ThB = -(2 * w ** 2 / np.pi)[:, None, None] * (Delta @ GB)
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
        LamInv = np.linalg.inv(w ** 2 * I + A @ A)
        GammaR = np.linalg.solve(DeltaR, AR @ Delta @ LamInv)
        if n == 1:
            ThetaD = -(2 * w ** 2 / np.pi) * Delta @ (GammaR - LamInv)
            out.append((C @ np.linalg.solve(1j * w * I - A, (I + 1j * ThetaD) @ B) + D)[0, 0])
        else:
            out.append((-2 * w ** 2 / (1j * np.pi) * C @ np.linalg.solve(A - 1j * n * w * I,
                                                                         Delta @ (GammaR - LamInv) @ B))[0, 0])
    return np.array(out, dtype=complex)
