"""Stability certificate: the H_beta condition of [Beker2004].

Closed loop (r = 0) of the plant and the reset controller, states ordered x = [x_p, x_nr, x_rho] (plant,
non-reset controller states, reset states). The reset system is (uniformly bounded-input bounded-state and
asymptotically) stable if the base-linear closed loop A is Hurwitz and there are beta (n_rho x 1) and
P_rho = P_rho^T > 0 such that

    H_beta(s) = C_0 (sI - A)^-1 B_0,   C_0 = [beta C_p, 0, P_rho],   B_0 = [0; 0; I]

is strictly positive real; for partial reset (A_rho = diag(gamma)) also A_rho^T P_rho A_rho - P_rho <= 0.
By the Kalman-Yakubovich-Popov lemma this is the LMI feasibility problem

    P > 0,   A^T P + P A < 0,   P B_0 = C_0^T,   P_rho > 0,   A_rho^T P_rho A_rho <= P_rho,

solved with cvxpy and Clarabel. A delay in the plant is replaced by its Padé approximant of stated order. The
condition is sufficient, not necessary: "not certified" does not mean unstable.

A shaped reset (the states jump where e_s = C_s e crosses zero, C_s = (As, Bs, Cs, Ds)) adds the trigger filter's
states xs to the non-reset states, and the reset surface e = 0, i.e. C_p x_p = 0, becomes e_s = 0, i.e.
C_e x = Ds C_p x_p - Cs xs = 0: C_0 = [beta C_e, P_rho] (C_e over x_p, x_nr, xs; the proof only needs V = x^T P x
not to grow across a jump on the reset surface, where the cross terms x_rho^T beta C_e x vanish; C_e = [C_p, 0]
without a trigger).

References
----------
.. [Beker2004] O. Beker, C. V. Hollot, Y. Chait, H. Han, "Fundamental properties of reset control systems",
   Automatica 40(6), 905-915, 2004.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from .controller import Controller
from .errors import PlantError
from .loop import scaled_system
from .plants import Plant

TEST_NAME = "H_beta condition (Beker, Hollot, Chait & Han, Automatica 2004) as an LMI via the KYP lemma"


@dataclass
class Certificate:
    test: str
    verdict: str  # "certified" | "not certified"
    base_linear_stable: bool
    assumptions: list[str] = field(default_factory=list)
    detail: str = ""
    beta: list[float] | None = None


def _closed_loop(sys, plant: Plant, pade_order: int):
    import control  # python-control and cvxpy load where first used (see blocks.py)

    tf_rat, delay = plant.simulation_model()
    P = control.ss(tf_rat)
    if delay > 0:
        num, den = control.pade(delay, pade_order)
        P = P * control.ss(control.tf(num, den))
    Ap, Bp, Cp, Dp = (np.asarray(m, float) for m in (P.A, P.B, P.C, P.D))
    if np.any(Dp != 0):
        raise PlantError("the H_beta test needs a strictly proper plant (with its Padé approximant)")
    Ac, Bc, Cc, Dc = sys.A, sys.B, sys.C, sys.D
    n_c = sys.n_states
    Ce_c = None
    if sys.trigger is not None:  # the trigger filter's states join the controller's, after them (never reset)
        As, Bs, Cs, Ds = sys.trigger.matrices
        ns = As.shape[0]
        Ac = sla.block_diag(Ac, As)
        Bc = np.vstack([Bc, Bs])
        Cc = np.hstack([Cc, np.zeros((1, ns))])
        Ce_c = np.concatenate([np.zeros(n_c), -Cs[0]])  # C_e on the controller's states: -Cs on xs
        n_c += ns
    # e = -y, u = Cc xc + Dc e, x_p' = Ap x_p + Bp u
    A = np.block([[Ap - Bp @ Dc @ Cp, Bp @ Cc], [-Bc @ Cp, Ac]])
    npl = Ap.shape[0]
    r = list(sys.reset_indices)
    nr = [i for i in range(n_c) if i not in r]
    order = list(range(npl)) + [npl + i for i in nr] + [npl + i for i in r]
    A = A[np.ix_(order, order)]
    gam = np.array([sys.reset[i] for i in r], float)
    if Ce_c is None:
        return A, Cp, npl, len(nr), len(r), gam
    assert sys.trigger is not None
    Ds = float(sys.trigger.matrices[3][0, 0])
    # the reset surface C_e x = Ds C_p x_p - Cs xs over [x_p, x_nr] (x_nr holding the trigger states)
    Ce = np.concatenate([Ds * Cp.ravel(), Ce_c[nr]])
    return A, Ce, npl + len(nr), 0, len(r), gam


def h_beta(controller: Controller, plant: Plant, pade_order: int = 3, eps: float = 1e-7) -> Certificate:
    """The H_beta certificate of the loop (controller normalised on ``plant`` when it asks to be)."""
    import cvxpy as cp

    plant.simulation_model()  # a measured FRF has no state space: PlantError
    sys, _ = scaled_system(controller, plant)
    A, Cp, _, n_nr, n_rho, gam = _closed_loop(sys, plant, pade_order)
    n = A.shape[0]
    eig = np.linalg.eigvals(A)
    marginal = np.abs(eig.real) <= 1e-9 * max(1.0, float(np.abs(eig).max()))
    base_stable = bool(np.all(eig.real < 0) and not marginal.any())
    assumptions = [
        "reset when the controller input e crosses zero; reference and disturbance zero (internal stability)"
        if sys.trigger is None
        else "reset when e_s = C_s e (the reset trigger) crosses zero, C_s's states part of the loop; reference and "
        "disturbance zero (internal stability)",
        f"plant delay replaced by its Padé approximant of order {pade_order}"
        if plant.delay_s > 0
        else "plant without delay",
        "sufficient condition: 'not certified' does not prove instability",
    ]
    if n_rho == 0:
        return Certificate(
            TEST_NAME,
            "certified" if base_stable else "not certified",
            base_stable,
            assumptions,
            "linear controller: stable exactly when the closed loop is"
            if base_stable
            else "linear controller with an unstable closed loop",
        )
    if not base_stable:
        worst = eig[np.argmax(eig.real)]
        why = (
            f"the base-linear closed loop has a marginal mode (eigenvalue {worst:.3g}, e.g. an uncontrollable "
            "integrator of a non-minimal realisation): not asymptotically stable, H_beta needs A Hurwitz"
            if marginal.any() and np.all(eig.real <= 1e-9 * max(1.0, float(np.abs(eig).max())))
            else f"the base-linear closed loop is unstable (eigenvalue {worst:.4g})"
        )
        return Certificate(TEST_NAME, "not certified", False, assumptions, why)
    # time scaling (A -> A / s_t keeps the LMI) and diagonal balancing (a similarity T) for conditioning
    s_t = float(np.max(np.abs(eig)))
    _, (d, _) = sla.matrix_balance(A / s_t, permute=False, separate=True)
    T = np.diag(d)
    Ti = np.diag(1.0 / d)
    As = Ti @ (A / s_t) @ T
    B0 = np.zeros((n, n_rho))
    B0[n - n_rho :, :] = np.eye(n_rho)
    B0s = Ti @ B0
    P = cp.Variable((n, n), symmetric=True)
    Prho = cp.Variable((n_rho, n_rho), symmetric=True)
    beta = cp.Variable((n_rho, 1))
    t = cp.Variable()
    # C_0 = [beta C_p, 0, P_rho] in the original coordinates, times T
    C0 = cp.hstack([beta @ Cp.reshape(1, -1), np.zeros((n_rho, n_nr)), Prho]) @ T
    I = np.eye(n)
    # strict LMIs as a margin t to maximise, with P normalised (P <= I): certified when t* > 0
    cons = [P >> t * I, P << I, As.T @ P + P @ As << -t * I, P @ B0s == C0.T, Prho >> t * np.eye(n_rho)]
    if np.any(gam != 0):
        G = np.diag(gam)
        cons.append(G.T @ Prho @ G - Prho << 0)
    prob = cp.Problem(cp.Maximize(t), cons)
    try:
        prob.solve(solver=cp.CLARABEL)
        status, margin = prob.status, (float(t.value) if t.value is not None else float("nan"))
    except cp.error.SolverError as exc:
        status, margin = f"solver error: {exc}", float("nan")
    ok = status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and margin > eps
    return Certificate(
        TEST_NAME,
        "certified" if ok else "not certified",
        True,
        assumptions,
        f"LMI margin t* = {margin:.3g} ({'feasible' if ok else 'no strictly feasible point'}; "
        f"Clarabel status: {status})",
        beta.value.ravel().tolist() if ok and beta.value is not None else None,
    )
