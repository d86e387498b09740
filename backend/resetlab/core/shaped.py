"""DF and HOSIDF of a shaped reset: the reset states jump where e_s = C_s e crosses zero, not where e does.

Derivation (the symbols of :mod:`resetlab.core.describing`; the generalisation of paper eqs. 2-4). For
e = sin(wt) the trigger filter's steady state is e_s = |C_s(jw)| sin(wt + phi_s), phi_s = angle C_s(jw): two zero
crossings per period, at w t_k = -phi_s + k pi (t_{k+1} - t_k = pi / w). Between resets the controller
x' = A x + B e is linear, so with the linear steady state

    x_lin(t) = Im((jwI - A)^-1 B e^{jwt})          (x_lin(t + pi/w) = -x_lin(t))

the periodic solution is x(t) = x_lin(t) + e^{A(t - t_k)} q_k on (t_k, t_{k+1}]. The reset x(t_k^+) = A_R x(t_k^-)
gives q_k = -(I - A_R) x_lin(t_k) + A_R e^{A pi/w} q_{k-1}; half-wave symmetry (x_lin(t_k) alternates in sign)
makes q_{k+1} = -q_k, so

    q_0 = -Delta_R^-1 (I - A_R) x_lin(t_0),   Delta_R = I + A_R e^{A pi/w}.

The output u = C x + D e has the linear part C x_lin + D e (first harmonic C (jwI - A)^-1 B + D) and the
transient part C e^{A(t - t_k)} q_k. Its n-th Fourier coefficient over (t_0, t_0 + 2 pi/w], with
e^{(A - jnw) pi/w} = -e^{A pi/w} for odd n (0 for even n: the two half periods cancel) and u = sum Im(G_n e^{jnwt}):

    G_n = (2 j w / pi) e^{-jn w t_0} C (jnwI - A)^-1 Delta q_0,   Delta = I + e^{A pi/w},   e^{-jn w t_0} = e^{jn phi_s}

    G_1 = C (jwI - A)^-1 B + D + G_n|_{n=1}.

With phi_s = 0, x_lin(0) = Im((jwI - A)^-1 B) = -w Lambda^-1 B, so Delta q_0 = w Delta Delta_R^-1 (I - A_R)
Lambda^-1 B and (2 j w / pi) Delta q_0 = j Theta_D B: eqs. 2-4 exactly (Gamma_R - Lambda^-1 = Delta_R^-1 (A_R - I)
Lambda^-1 in eq. 3). In the Woodbury form of
:mod:`resetlab.core.spectral`, Delta Delta_R^-1 (I - A_R) v = U S^-1 U^T v for any v, so the only changes are

    g   -> g_s = -U^T x_lin(t_0) / w = -U^T Im(e^{-j phi_s} (jwI - A)^-1 B) / w    (g_s = g when phi_s = 0)
    G_n -> e^{jn phi_s} x (the harmonic part of G_n),

both vectorised over frequency: the shaped evaluation costs one more resolvent of A per frequency. A linear tail
after the reset head (:meth:`Block.split_linear_tail`) multiplies as before: the trigger sees e, the head's input.

Symbols and code names: phi_s = ``trigger_phase``; x_lin(t_0) = ``x_lin0``; q_0 = ``q0``; C_s = ``sys.trigger``
(:class:`~resetlab.core.trigger.TriggerFilter`). Literal transcriptions here (:func:`hosidf_direct_shaped`, the
fallback when the decomposition is ill-conditioned; :func:`hosidf_reference_shaped`, the yardstick of the tests).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .blocks import ResetStateSpace
from .spectral import raise_singular
from .trigger import TriggerFilter


def trigger_phase(trigger: TriggerFilter, w: np.ndarray) -> np.ndarray:
    """phi_s(w) = angle C_s(jw) (rad); SingularResetError where C_s(jw) vanishes (e_s = 0: no reset instant)."""
    Cs = trigger.freqresp(1j * np.asarray(w, float))
    mag = np.abs(Cs)
    scale = max(1.0, float(np.abs(trigger.num).max()) / max(float(np.abs(trigger.den).max()), 1e-300))
    bad = ~np.isfinite(Cs) | (mag <= 1e-14 * scale)
    if bad.any():
        raise_singular(np.asarray(w, float), bad, "the trigger filter C_s(jw) (a zero on the jw axis)")
    return np.angle(Cs)


def hosidf_direct_shaped(sys: ResetStateSpace, w: np.ndarray, orders: np.ndarray) -> np.ndarray:
    """The formulas above, vectorised over frequency with batched expm and solve (shape (len(orders), len(w)))."""
    assert sys.trigger is not None
    A, B, C, D, AR = sys.A, sys.B, sys.C, sys.D, sys.reset_matrix
    n_states = A.shape[0]
    eye = np.eye(n_states)
    phi = trigger_phase(sys.trigger, w)
    E = sla.expm((np.pi / w)[:, None, None] * A)  # e^{A pi/w}
    DeltaR = eye + AR @ E
    if np.any(np.linalg.cond(DeltaR) > 1e13):
        raise_singular(w, np.linalg.cond(DeltaR) > 1e13, "Delta_R = I + A_R e^{A pi/w}")
    r = np.linalg.solve((1j * w)[:, None, None] * eye - A, np.broadcast_to(B, (w.size, n_states, 1)).astype(complex))
    x_lin0 = (np.exp(-1j * phi)[:, None, None] * r).imag  # x_lin(t_0), w t_0 = -phi_s
    q0 = -np.linalg.solve(DeltaR, (eye - AR) @ x_lin0)
    dq = q0 + E @ q0  # Delta q_0
    out = np.empty((orders.size, w.size), complex)
    for i, n in enumerate(orders):
        if n % 2 == 0:
            out[i] = 0.0
            continue
        M = (1j * n * w)[:, None, None] * eye - A
        h = (2j * w / np.pi) * np.exp(1j * n * phi) * (C @ np.linalg.solve(M, dq.astype(complex)))[:, 0, 0]
        out[i] = h + ((C @ r)[:, 0, 0] + D[0, 0] if n == 1 else 0.0)
    return out


def hosidf_reference_shaped(sys: ResetStateSpace, w_rad_s, n: int) -> np.ndarray:
    """Per-frequency transcription of the formulas above (scipy.linalg.expm, solve): slow on purpose."""
    assert sys.trigger is not None
    A, B, C, D, AR = sys.A, sys.B[:, 0], sys.C[0], sys.D[0, 0], sys.reset_matrix
    I = np.eye(A.shape[0])
    out = []
    for w in np.atleast_1d(np.asarray(w_rad_s, float)):
        if n % 2 == 0:
            out.append(0j)
            continue
        phi = float(np.angle(sys.trigger.freqresp(np.array(1j * w))))
        E = sla.expm(A * np.pi / w)
        r = np.linalg.solve(1j * w * I - A, B.astype(complex))
        x_lin0 = np.imag(r * np.exp(-1j * phi))
        q0 = -np.linalg.solve(I + AR @ E, (I - AR) @ x_lin0)
        G = (2j * w / np.pi) * np.exp(1j * n * phi) * (C @ np.linalg.solve(1j * n * w * I - A, (I + E) @ q0))
        out.append(G + (C @ r + D if n == 1 else 0.0))
    return np.array(out, complex)
