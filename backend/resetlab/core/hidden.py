"""Hidden (unobservable) controller states of a simulation: the states the loop's output does not see, replayed
from the simulated error to find one that drifts (grows unseen; a late reset may release it as a burst).
"""

from __future__ import annotations

import numba
import numpy as np

from .blocks import ResetStateSpace
from .cache import LRU
from .discrete import SINCE_START, DiscreteController

#: a hidden state "drifts" when its peak exceeds this many times the peak of the state the loop sees, or exceeds it
#: and grows by :data:`HIDDEN_GROWTH` from the first to the last third of the run
HIDDEN_RATIO = 10.0
HIDDEN_GROWTH = 2.0


def unobservable_basis(A: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Orthonormal real basis (n × m) of the unobservable subspace of (A, C) (:func:`_unobservable_basis`)."""
    return _unobservable_basis(np.asarray(A, float), np.asarray(C, float).reshape(1, -1))


# by the system's content: a simulation asks for the basis per controller and run
_HIDDEN_BASES = LRU(256)


def _hidden_basis(sys: ResetStateSpace) -> np.ndarray:
    V = _HIDDEN_BASES.get(sys.content_key)
    if V is None:
        V = unobservable_basis(sys.A, sys.C)
        V.setflags(write=False)
        _HIDDEN_BASES.put(sys.content_key, V)
    return V


def _unobservable_basis(A: np.ndarray, C: np.ndarray, rtol: float = 1e-9) -> np.ndarray:
    """Orthonormal real basis (n × m) of the unobservable subspace of (A, C), by the PBH test at each eigenvalue.

    The plant sees the controller only through u = C x + D e, so these directions are invisible to the loop
    (e.g. an integrator before a high-pass filter whose zero at s = 0 cancels it).
    """
    n = A.shape[0]
    scale = max(1.0, float(np.abs(A).max(initial=0.0)), float(np.abs(C).max(initial=0.0)))
    vs = []
    for lam in np.linalg.eigvals(A):
        _, sv, vh = np.linalg.svd(np.vstack([lam * np.eye(n) - A, C]))
        for k in np.flatnonzero(sv <= rtol * scale):
            vs += [vh[k].conj().real, vh[k].conj().imag]
    if not vs:
        return np.zeros((n, 0))
    U, sv, _ = np.linalg.svd(np.array(vs).T, full_matrices=False)
    return np.ascontiguousarray(U[:, sv > 1e-8 * sv.max()])


@numba.njit(cache=True, nogil=True)
def _replay_hidden(Ad, Bt, gam, rst, e, V, Ct, Dt, triggered, hold):  # pragma: no cover - compiled
    """The controller's states (and its trigger filter's, after them) re-run on the recorded e exactly as the kernel
    runs them (Tustin, reset on a sign change of e_s at least ``hold`` samples after the previous reset); per sample
    ||V^T x||_2 (hidden) and ||x - V V^T x||_inf (seen by the loop) over the controller's own states (V's rows)."""
    n, m = V.shape
    na = Ad.shape[0]
    N = e.size
    x = np.zeros(na)
    xn = np.zeros(na)
    p = np.zeros(m)
    hid = np.zeros(N)
    obs = np.zeros(N)
    ep = 0.0
    esp = 0.0
    since = SINCE_START
    for k in range(N):
        ek = e[k]
        for i in range(na):
            acc = Bt[i] * (ek + ep)
            for j in range(na):
                acc += Ad[i, j] * x[j]
            xn[i] = acc
        for i in range(na):
            x[i] = xn[i]
        es = ek
        if triggered:
            es = Dt * ek
            for i in range(na):
                es += Ct[i] * x[i]
        since += 1
        if ((es * esp < 0.0) or (es == 0.0 and esp != 0.0)) and since >= hold:
            for i in range(na):
                if rst[i]:
                    x[i] *= gam[i]
            since = 0
        esp = es
        ep = ek
        h = 0.0
        for a in range(m):
            acc = 0.0
            for i in range(n):
                acc += V[i, a] * x[i]
            p[a] = acc
            h += acc * acc
        hid[k] = np.sqrt(h)
        o = 0.0
        for i in range(n):
            r = x[i]
            for a in range(m):
                r -= V[i, a] * p[a]
            if abs(r) > o:
                o = abs(r)
        obs[k] = o
    return hid, obs


def hidden_state_metrics(sys: ResetStateSpace, dc: DiscreteController, e: np.ndarray) -> dict[str, float | bool | None]:
    """``hidden_state_peak`` (peak of the unobservable part of x_c, None without one), ``hidden_state_ratio`` (that
    peak over the peak of the part the loop sees) and ``hidden_state_drift`` (see :data:`HIDDEN_RATIO`)."""
    V = _hidden_basis(sys)
    if V.shape[1] == 0 or e.size < 3:
        return {"hidden_state_peak": None, "hidden_state_ratio": None, "hidden_state_drift": False}
    Ct = dc.Ct if dc.Ct is not None else np.zeros(dc.Ad.shape[0])
    hid, obs = _replay_hidden(
        dc.Ad,
        dc.Bt,
        dc.gamma,
        dc.is_reset,
        np.ascontiguousarray(e, float),
        V,
        Ct,
        dc.Dt,
        dc.Ct is not None,
        dc.hold_samples,
    )
    peak, seen = float(hid.max()), float(obs.max())
    ratio = peak / seen if seen > 0 else (np.inf if peak > 0 else 0.0)
    third = max(1, e.size // 3)
    first, last = float(hid[:third].max()), float(hid[-third:].max())
    growth = last / first if first > 0 else (np.inf if last > 0 else 1.0)
    drift = bool(ratio > HIDDEN_RATIO or (ratio > 1.0 and growth > HIDDEN_GROWTH))
    return {"hidden_state_peak": peak, "hidden_state_ratio": float(ratio), "hidden_state_drift": drift}
