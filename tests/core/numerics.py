"""Numerical helpers shared by the core tests: error norms, 50-digit reference values, whole-system copies."""

import mpmath as mp
import numpy as np

from resetlab.core.blocks import state_space


def rel_norm_err(a, b):
    """Normwise relative error max|a - b| / max|b| over a grid."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def mp_hosidf(sys, w, n):
    """eqs. 2 and 4 in 50-digit arithmetic (independent of double-precision cancellation)."""
    mp.mp.dps = 50
    A, B, C = mp.matrix(sys.A.tolist()), mp.matrix(sys.B.tolist()), mp.matrix(sys.C.tolist())
    AR = mp.matrix(sys.reset_matrix.tolist())
    I = mp.eye(A.rows)
    w = mp.mpf(w)
    E = mp.expm(A * mp.pi / w)
    Delta, DeltaR, LamInv = I + E, I + AR * E, (w**2 * I + A * A) ** -1
    GammaR = DeltaR**-1 * AR * Delta * LamInv
    ThetaD = -2 * w**2 / mp.pi * Delta * (GammaR - LamInv)
    if n == 1:
        return complex((C * (mp.mpc(0, 1) * w * I - A) ** -1 * (I + mp.mpc(0, 1) * ThetaD) * B)[0, 0]) + sys.D[0, 0]
    return complex((C * (mp.mpc(0, 1) * n * w * I - A) ** -1 * mp.mpc(0, 1) * ThetaD * B)[0, 0])


def whole_system(sys):
    """The same matrices without the block diagram: evaluated as one system (no linear-tail split)."""
    return state_space(sys.A, sys.B, sys.C, sys.D, sys.reset)
