"""Fast, exact evaluation of the DF and HOSIDF (paper eqs. 2, 4) through a block diagonalisation of A.

The symbols are those of :mod:`resetlab.core.describing` (its table maps them to the code's names). With
``t = pi / w``, ``U`` the columns of the identity at the reset states and ``p = 1 - gamma`` on them (so
``A_R - I = -U diag(p) U^T``), ``Delta_R^-1 A_R Delta - I = Delta_R^-1 (A_R - I)`` and the Woodbury identity give

    Theta_D B = (2 w^2 / pi) U S^-1 g,   S = diag(p)^-1 - K,   K = U^T e^{tA} (I + e^{tA})^-1 U,
    g = U^T Lambda^-1 B,

an n_r x n_r problem per frequency (n_r = number of reset states), and det Delta_R = det Delta · det(I - diag(p) K).
The matrix functions of A are evaluated for all frequencies at once through ``A = V diag(T_1, ..., T_k) V^-1``,
computed once per controller (:func:`decompose`): a singleton eigenvalue gives scalar functions; a cluster of
(nearly) repeated eigenvalues (double integrators, equal filter corners) keeps an upper-triangular block
``T_c = mu I + N`` whose exponential is ``e^{t mu} e^{tN}`` by a Taylor series with scaling and squaring and whose
resolvents are back substitutions (compiled with numba). :func:`decompose` returns None when ``V`` is
ill-conditioned; the caller then evaluates eqs. 2 and 4 literally (:func:`resetlab.core.describing.hosidf_direct`).
"""

from __future__ import annotations

import math

import numba
import numpy as np
import scipy.linalg as sla

from .blocks import ResetStateSpace
from .errors import SingularResetError, UnstableModeError


def check_modes(sys: ResetStateSpace, eig: np.ndarray | None = None) -> None:
    """Refuse a reset controller with a mode of positive real part; ``eig``: the eigenvalues of A, if known."""
    if eig is None:
        eig = np.linalg.eigvals(sys.A) if sys.n_states else np.zeros(0, complex)
    scale = max(1.0, float(np.linalg.norm(sys.A, 1)) if sys.n_states else 1.0)
    bad = eig[eig.real > 1e-9 * scale]
    if bad.size and not sys.is_linear:
        raise UnstableModeError(
            f"controller has a mode with positive real part (s = {bad[0]:.6g}); the describing function of a "
            "reset system is only defined for controllers without unstable modes"
        )


def raise_singular(w: np.ndarray, bad: np.ndarray, what: str):
    """Raise SingularResetError naming the first frequency ``w[bad]`` (rad/s, reported in Hz) where ``what`` is
    singular."""
    i = int(np.flatnonzero(bad)[0])
    f = w[i] / (2 * np.pi)
    raise SingularResetError(f"{what} is singular at {f:.6g} Hz; the describing function is undefined there", f)


class Decomposition:
    """The block diagonalisation ``A = V diag(singletons, clusters) V^-1`` of one controller, with the projections of
    B, C and U that eqs. 2 and 4 need (modal coordinates: ``V^-1 B``, ``C V``, ``V^-1 U``, ``U^T V``)."""

    def __init__(
        self,
        sys: ResetStateSpace,
        V: np.ndarray,
        V_inv: np.ndarray,
        single_pos: np.ndarray,
        single_eig: np.ndarray,
        clusters: list[tuple[np.ndarray, np.ndarray, complex]],
    ):
        r = sys.reset_indices
        self.reset_depth = np.array([1.0 - sys.reset[i] for i in r])  # p = diag(I - A_R) on the reset states
        b = V_inv @ sys.B[:, 0].astype(complex)  # V^-1 B
        c = sys.C[0].astype(complex) @ V  # C V
        vinv_u = V_inv[:, r]  # V^-1 U
        ut_v = V[r, :]  # U^T V
        self.D = complex(sys.D[0, 0])
        self.single_eig = single_eig
        self.b_single, self.c_single = b[single_pos], c[single_pos]
        self.vinv_u_single, self.ut_v_single = vinv_u[single_pos], ut_v[:, single_pos]
        # residues of c (sI - A)^-1 [B, U] at the singleton poles: (n_single, 1 + n_r)
        self.residues = self.c_single[:, None] * np.concatenate([self.b_single[:, None], self.vinv_u_single], 1)
        self.clusters = [Cluster(T, shift, b[idx], c[idx], vinv_u[idx], ut_v[:, idx]) for idx, T, shift in clusters]

    def _resolvent_terms(self, s: np.ndarray, with_b: bool = True) -> np.ndarray:
        """C (sI - A)^-1 [B, U] for an array of s, shape s.shape + (1 + n_r,); only the U columns if not with_b."""
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            res = 1.0 / (s[..., None] - self.single_eig)  # singleton modes
        out = res @ (self.residues if with_b else self.residues[:, 1:])
        for cl in self.clusters:
            out = out + cl.resolvent_terms(s, with_b)
        if not np.all(np.isfinite(out)):
            bad = ~np.isfinite(out).all(-1)
            raise_singular(np.abs(s[bad]), np.ones(int(bad.sum()), bool), "(jnwI - A)")
        return out

    def base_linear(self, s: np.ndarray) -> np.ndarray:
        """C (sI - A)^-1 B + D for an array of s (the base-linear frequency response)."""
        s = np.asarray(s, complex)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            out = (1.0 / (s[..., None] - self.single_eig)) @ self.residues[:, 0] + self.D
        for cl in self.clusters:
            out = out + cl.resolvent_b(s)
        return out

    def ut_resolvent_b(self, s: np.ndarray) -> np.ndarray:
        """U^T (sI - A)^-1 B for a 1-D array of s, shape (len(s), n_r): the reset states' linear response."""
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            out = (self.b_single / (s[:, None] - self.single_eig)) @ self.ut_v_single.T
        for cl in self.clusters:
            out = out + cl.ut_resolvent_b(s)
        return out

    def evaluate(self, w: np.ndarray, orders: np.ndarray, trigger_phase: np.ndarray | None = None) -> np.ndarray:
        """G(jw) for n = 1 (eq. 2) and G(jw, n) for odd n > 1 (eq. 4), shape (len(orders), len(w)); ``orders`` are
        sorted, odd and unique. ``trigger_phase``: phi_s(w) = angle C_s(jw) of a shaped reset's trigger filter: the
        resets at wt = -phi_s + k pi (:mod:`resetlab.core.shaped`: g becomes g_s, the n-th harmonic gains
        e^{jn phi_s})."""
        n_reset = self.reset_depth.size
        if not n_reset:  # linear controller: the DF is the frequency response, harmonics vanish
            out = np.zeros((orders.size, w.size), complex)
            if (orders == 1).any():
                out[orders == 1] = self._resolvent_terms(1j * w)[..., 0] + self.D
            return out
        w_sq = w**2
        half_period = np.pi / w  # t = pi / w
        # C (jnwI - A)^-1 [B, U]: the B column only for the DF (n = 1), the U columns for every order
        jnw = 1j * orders[:, None] * w[None, :]
        first = self._resolvent_terms(jnw[:1], with_b=orders[0] == 1)
        rest = (
            self._resolvent_terms(jnw[1:], with_b=False) if orders.size > 1 else np.zeros((0, w.size, n_reset), complex)
        )
        c_res_u = np.concatenate([first[..., -n_reset:], rest], axis=0)  # C (jnwI - A)^-1 U  (H, F, n_r)
        base_linear = first[..., 0] if orders[0] == 1 else np.zeros((1, w.size), complex)  # C (jwI - A)^-1 B
        base_linear = np.concatenate([base_linear, np.zeros((orders.size - 1, w.size), complex)], axis=0)  # (H, F)
        # singleton modes: Lambda^-1 = (w^2 + eig^2)^-1, e^{tA}(I + e^{tA})^-1 = the logistic function of t·eig
        with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
            exp_t = np.exp(half_period[:, None] * self.single_eig)
            delta = 1.0 + exp_t  # Delta (F, n_single)
            g = (self.b_single / (w_sq[:, None] + self.single_eig**2)) @ self.ut_v_single.T  # U^T Lambda^-1 B (F, n_r)
            K = ((exp_t / delta)[:, None, :] * self.ut_v_single[None]) @ self.vinv_u_single  # (F, n_r, n_r)
        lambda_diags = [w_sq[:, None] + self.single_eig**2]
        delta_diags = [delta]
        for cl in self.clusters:
            g = g + cl.lambda_inv_b(w_sq)
            f_u, delta_diag = _cluster_exp(cl, half_period)  # f(T) V^-1 U and the diagonal of Delta on the cluster
            K = K + cl.ut_v @ f_u
            lambda_diags.append(w_sq[:, None] + cl.T_diag**2)
            delta_diags.append(delta_diag)
        # Lambda and Delta are triangular in these coordinates: singular where a diagonal entry vanishes
        lambda_diag = np.concatenate(lambda_diags, 1)
        bad = np.abs(lambda_diag) <= 1e-13 * (w_sq[:, None] + np.abs(lambda_diag - w_sq[:, None]))
        if bad.any():
            raise_singular(w, bad.any(1), "Lambda = w^2 I + A^2")
        delta_diag = np.concatenate(delta_diags, 1)
        bad = np.abs(delta_diag) <= 1e-13 * (1.0 + np.abs(delta_diag - 1.0))
        if bad.any():
            raise_singular(w, bad.any(1), "Delta_R (via Delta = I + e^{A pi/w})")
        if trigger_phase is not None:  # shaped reset: g_s = -U^T x_lin(t_0) / w (resetlab.core.shaped)
            rotated = np.exp(-1j * trigger_phase)[:, None] * self.ut_resolvent_b(1j * w)
            g = -rotated.imag / w[:, None]
        S = np.diag(1.0 / self.reset_depth)[None] - K  # S = diag(p)^-1 - K  (F, n_r, n_r)
        if n_reset == 1:
            _check_delta_r(S, K, w)
            s_inv_g = g / S[:, 0]
        else:
            s_inv_g = _solve_checked(S, g, w)
        theta_b = (2 * w_sq / np.pi)[:, None] * s_inv_g  # Theta_D B in U coordinates (Woodbury form above)
        harmonic = 1j * (c_res_u * theta_b).sum(-1)  # C (jnwI - A)^-1 j Theta_D B  (eqs. 2, 4)
        if trigger_phase is not None:
            harmonic = harmonic * np.exp(1j * orders[:, None] * trigger_phase[None, :])  # e^{-jn w t_0}
        return np.where(orders[:, None] == 1, base_linear + self.D + harmonic, harmonic)


class Cluster:
    """One upper-triangular block ``T = shift I + N`` of the decomposition, with the projections it feeds.

    Resolvents and Lambda^-1 are back substitutions (compiled, :func:`_triu_apply`); e^{tT} is a Taylor series in N
    (:func:`_cluster_exp`) whose powers are formed here once.
    """

    def __init__(self, T, shift, b, c, vinv_u, ut_v):
        self.T, self.shift = T, shift
        self.vinv_u, self.ut_v = np.ascontiguousarray(vinv_u), np.ascontiguousarray(ut_v)
        m = T.shape[0]
        self.N = T - shift * np.eye(m)
        self.spread = float(np.abs(np.diag(self.N)).max())  # rho: the spectral radius of N
        n_powers = m + 30  # enough for any tail ratio <= 1/4 (_series_max_power)
        self.powers = np.zeros((n_powers + 1, m, m), complex)
        self.powers[0] = np.eye(m)
        for k in range(1, n_powers + 1):
            self.powers[k] = self.powers[k - 1] @ self.N
            if not self.powers[k].any():  # N nilpotent: the higher powers are zero too
                break
        self.power_norms = np.abs(self.powers).max(axis=(1, 2))  # max |N^k|, to cut the Taylor series early
        self.c = np.ascontiguousarray(c[None, :])
        self.rhs = np.ascontiguousarray(np.concatenate([b[:, None], vinv_u], axis=1))  # [V^-1 B, V^-1 U]  (m, 1 + n_r)
        self.rhs_u = np.ascontiguousarray(self.rhs[:, 1:])
        self.b = np.ascontiguousarray(b[:, None])
        self.T_sq = T @ T
        # the triangular solves' operands, formed once: diagonals, and strictly upper parts (of sI - T: negated)
        self.T_diag, self.T_sq_diag = np.diag(T).copy(), np.diag(self.T_sq).copy()
        self.minus_upper = np.ascontiguousarray(-np.triu(T, 1))
        self.T_sq_upper = np.ascontiguousarray(np.triu(self.T_sq, 1))

    def lambda_inv_b(self, w_sq: np.ndarray) -> np.ndarray:
        """U^T V (w^2 I + T^2)^-1 V^-1 B for all w (T^2 is upper triangular with a constant off-diagonal)."""
        diag = np.ascontiguousarray(w_sq[:, None] + self.T_sq_diag[None, :], complex)
        return _triu_apply(diag, self.T_sq_upper, self.b, self.ut_v)

    def ut_resolvent_b(self, s: np.ndarray) -> np.ndarray:
        """U^T V (sI - T)^-1 V^-1 B for a 1-D array of s, shape (len(s), n_r)."""
        diag = np.ascontiguousarray(np.asarray(s, complex)[:, None] - self.T_diag[None, :])
        return _triu_apply(diag, self.minus_upper, self.b, self.ut_v)

    def resolvent_b(self, s: np.ndarray) -> np.ndarray:
        """C V (sI - T)^-1 V^-1 B for an array of s."""
        flat = np.asarray(s, complex).ravel()
        diag = np.ascontiguousarray(flat[:, None] - self.T_diag[None, :])
        return _triu_apply(diag, self.minus_upper, self.b, self.c).reshape(np.shape(s))

    def resolvent_terms(self, s: np.ndarray, with_b: bool = True) -> np.ndarray:
        """C V (sI - T)^-1 V^-1 [B, U] (or only the U columns) for an array of s."""
        flat = np.asarray(s, complex).ravel()
        diag = np.ascontiguousarray(flat[:, None] - self.T_diag[None, :])
        rhs = self.rhs if with_b else self.rhs_u
        return _triu_apply(diag, self.minus_upper, rhs, self.c).reshape((*np.shape(s), -1))


@numba.njit(cache=True, nogil=True)
def _triu_apply(diag, upper, R, L):
    """For each point: L (diag(diag[point]) + upper)^-1 R, ``upper`` strictly upper triangular; (points, rows*cols)."""
    n_points, m = diag.shape
    n_cols = R.shape[1]
    n_rows = L.shape[0]
    out = np.empty((n_points, n_rows * n_cols), dtype=np.complex128)
    Y = np.empty((m, n_cols), dtype=np.complex128)
    for pt in range(n_points):
        for i in range(m - 1, -1, -1):
            for col in range(n_cols):
                acc = R[i, col]
                for j in range(i + 1, m):
                    acc -= upper[i, j] * Y[j, col]
                Y[i, col] = acc / diag[pt, i]
        for row in range(n_rows):
            for col in range(n_cols):
                acc = 0j
                for i in range(m):
                    acc += L[row, i] * Y[i, col]
                out[pt, row * n_cols + col] = acc
    return out


def _check_delta_r(S: np.ndarray, K: np.ndarray, w: np.ndarray):
    # det Delta_R = det Delta · det(I - diag(p) K): flag a vanishing 1 x 1 factor S
    bad = np.abs(S[:, 0, 0]) <= 1e-12 * (np.abs(np.diagonal(S + K, axis1=1, axis2=2)[:, 0]) + np.abs(K[:, 0, 0]))
    if bad.any():
        raise_singular(w, bad, "Delta_R = I + A_R e^{A pi/w}")


def _solve_checked(S: np.ndarray, g: np.ndarray, w: np.ndarray) -> np.ndarray:
    """S^-1 g for each frequency (S: n_r x n_r, n_r > 1), refusing an ill-conditioned S (det Delta_R = det Delta ·
    det(I - diag(p) K) vanishes): the 1-norm condition number ||S||_1 ||S^-1||_1 from the inverse, which the solve
    uses too (an SVD per frequency would cost more than the whole evaluation)."""
    with np.errstate(all="ignore"):
        try:
            S_inv = np.linalg.inv(S)
            cond = np.abs(S).sum(axis=1).max(axis=-1) * np.abs(S_inv).sum(axis=1).max(axis=-1)
        except np.linalg.LinAlgError:  # exactly singular somewhere: find where
            S_inv = np.zeros_like(S)
            cond = np.array([np.linalg.cond(s, 1) for s in S])
    bad = ~(cond < 1e12)
    if bad.any():
        raise_singular(w, bad, "Delta_R = I + A_R e^{A pi/w}")
    return (S_inv @ g[..., None])[..., 0]


def _series_max_power(m: int, q: float, factorial: bool = False) -> int:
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


def _cluster_exp(cl: Cluster, half_period: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For all t: f(T) U_c = U_c - (I + e^{tT})^-1 U_c (U_c = the cluster's rows of V^-1 U) and the diagonal of
    Delta = I + e^{tT} on the cluster.

    e^{tT} = e^{t shift} e^{tN}, T = shift I + N upper triangular: N has a small spectral radius rho (the cluster's
    spread) and a nilpotent off-diagonal part, so the Taylor series sum_k (t^k/k!) N^k is cut where the tail
    (t rho)^j / j! falls below 1e-17 (m terms when the cluster is exact); the powers N^k are formed once per cluster.
    Frequencies with t rho > 1/4 are scaled by 2^-s and squared s times; where e^{tT} underflows it is 0.
    """
    m = cl.T.shape[0]
    rho = cl.spread
    t = half_period
    max_power = _series_max_power(m, min(0.25, float(t.max()) * rho), factorial=True)
    if rho == 0:
        squarings = np.zeros(t.size, np.int64)
    else:
        squarings = np.maximum(0, np.ceil(np.log2(np.maximum(4 * t * rho, 1e-300)))).astype(np.int64)
    n_norm = float(np.abs(cl.N).sum(0).max())
    with np.errstate(divide="ignore"):
        squarings[t * cl.shift.real + (m - 1) * np.log1p(t * n_norm) + t * rho < -760.0] = -1  # underflows
    return _cluster_exp_kernel(
        np.ascontiguousarray(t),
        complex(cl.shift),
        cl.powers,
        cl.power_norms,
        max_power,
        squarings,
        cl.vinv_u.astype(complex),
    )


@numba.njit(cache=True, nogil=True)
def _cluster_exp_kernel(t, shift, powers, power_norms, max_power, squarings, U):
    """The loop of :func:`_cluster_exp`: per t, E = e^{tT} (series, squarings), Delta = I + E and
    f(T) U = U - Delta^-1 U."""
    n_freq = t.size
    m = powers.shape[1]
    n_reset = U.shape[1]
    f_u = np.empty((n_freq, m, n_reset), dtype=np.complex128)
    delta_diag = np.empty((n_freq, m), dtype=np.complex128)
    E = np.empty((m, m), dtype=np.complex128)
    E_sq = np.empty((m, m), dtype=np.complex128)
    y = np.empty((m, n_reset), dtype=np.complex128)
    for f in range(n_freq):
        if squarings[f] < 0:  # e^{tT} underflows: Delta = I, f(T) = 0
            for i in range(m):
                delta_diag[f, i] = 1.0
                for c in range(n_reset):
                    f_u[f, i, c] = 0.0
            continue
        tt = t[f] / 2.0 ** squarings[f]
        for i in range(m):
            for j in range(m):
                E[i, j] = 0.0
        coef = 1.0
        emax = 0.0
        for k in range(max_power + 1):  # sum_k tt^k / k! N^k (upper triangle), cut once the terms are negligible
            if k > 0:
                coef *= tt / k
            if k >= m and coef * power_norms[k] <= 1e-17 * emax:
                break
            for i in range(m):
                for j in range(i, m):
                    E[i, j] += coef * powers[k, i, j]
            if k == m - 1:
                for i in range(m):
                    for j in range(i, m):
                        emax = max(emax, abs(E[i, j]))
        for _ in range(squarings[f]):  # squaring, upper-triangular products
            for i in range(m):
                for j in range(i, m):
                    acc = 0j
                    for q in range(i, j + 1):
                        acc += E[i, q] * E[q, j]
                    E_sq[i, j] = acc
            for i in range(m):
                for j in range(i, m):
                    E[i, j] = E_sq[i, j]
        scale = np.exp(t[f] * shift)
        for i in range(m):
            for j in range(i, m):
                E[i, j] *= scale
            E[i, i] += 1.0  # Delta = I + e^{tT}
            delta_diag[f, i] = E[i, i]
        for i in range(m - 1, -1, -1):  # (I + E) y = U
            for c in range(n_reset):
                acc = U[i, c]
                for j in range(i + 1, m):
                    acc -= E[i, j] * y[j, c]
                y[i, c] = acc / E[i, i]
        for i in range(m):
            for c in range(n_reset):
                f_u[f, i, c] = U[i, c] - y[i, c]
    return f_u, delta_diag


def _eigen_clusters(eig: np.ndarray, vecs: np.ndarray, scale: float) -> list[np.ndarray]:
    """Single-linkage clusters of eigenvalues closer than 1e-3 relative or 1e-6 * ||A||, or whose eigenvectors are
    parallel to 1e-6 (|cos| >= 1 - 1e-6): near-defective pairs, such as 0 and -w_b/3000 of the band-pass reset factor,
    lose digits of the small harmonics in separate blocks."""
    n = eig.size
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
            d = abs(eig[i] - eig[j])
            if d <= 1e-3 * max(abs(eig[i]), abs(eig[j])) or d <= 1e-6 * scale or parallel[i, j]:
                parent[find(i)] = find(j)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    return [np.array(g) for g in groups.values()]


def decompose(sys: ResetStateSpace) -> Decomposition | None:
    """The block diagonalisation of ``sys.A`` (modes checked first), or None when it is ill-conditioned."""
    n = sys.n_states
    if n == 0:
        return Decomposition(
            sys, np.zeros((0, 0), complex), np.zeros((0, 0), complex), np.zeros(0, int), np.zeros(0, complex), []
        )
    eig, vecs = np.linalg.eig(sys.A)
    check_modes(sys, eig)
    groups = _eigen_clusters(eig, vecs, max(1.0, float(np.linalg.norm(sys.A, 1))))
    cols, single_eig, clusters = [], [], []
    single_pos = []
    pos = 0
    for g in groups:
        if g.size == 1:
            cols.append(vecs[:, g])
            single_eig.append(eig[g[0]])
            single_pos.append(pos)
            pos += 1
            continue
        members = eig[g]
        others = np.delete(eig, g)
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
        T_c = np.triu(T[:m, :m])
        # shift by the eigenvalue of largest real part: N = T - shift I then has Re(eig) <= 0 and e^{tN} cannot
        # overflow for large t (a mean shift can: e^{t rho} with t = pi/w at low frequency)
        diag = np.diag(T_c)
        clusters.append((np.arange(pos, pos + m), T_c, complex(diag[np.argmax(diag.real)])))
        pos += m
    V = np.hstack(cols)
    if np.linalg.cond(V) > 1e8:
        return None
    single_pos_arr, single_eig_arr = np.array(single_pos, dtype=int), np.array(single_eig, complex)
    return Decomposition(sys, V, np.linalg.inv(V), single_pos_arr, single_eig_arr, clusters)
