"""HOSIDF against the Fourier series of an exact open-loop time simulation.

e = sin(wt); between the known zero crossings t = k pi/w the state is propagated exactly with the
matrix exponential of the controller augmented by the sine generator; at each crossing the reset
states jump. After the transient the last period is sampled at M points (averaging the left and
right limits at the two jumps, so the DFT is the trapezoidal rule of a piecewise-smooth signal,
Richardson-extrapolated over M/2 and M samples),
and G_n = 2j a_n with a_n the n-th Fourier coefficient (u = sum Im(G_n e^{jnwt})).
"""

import numpy as np
import pytest
import scipy.linalg as sla

from resetlab.core.blocks import series, state_space, tf
from resetlab.core.describing import hosidf_w
from resetlab.core.presets import preset

M = 2**13  # samples per period (and M/2 for the Richardson step)


def simulate_harmonics(sys, w, orders):
    """Trapezoidal error is O(1/M^2) (kinks at the resets): Richardson-combine M and 2M samples."""
    a, b = _harmonics(sys, w, orders, M // 2), _harmonics(sys, w, orders, M)
    return (4 * b - a) / 3


def _harmonics(sys, w, orders, M, periods=60):
    n = sys.n_states
    Aug = np.zeros((n + 2, n + 2))
    Aug[:n, :n] = sys.A
    Aug[:n, n] = sys.B[:, 0]  # input e = s, generator [s; c]' = [[0, w], [-w, 0]] [s; c]
    Aug[n, n + 1] = w
    Aug[n + 1, n] = -w
    half = np.pi / w
    Phi_half = sla.expm(Aug * half)
    AR = sys.reset_matrix
    z = np.zeros(n + 2)
    z[n + 1] = 1.0  # s(0) = 0, c(0) = 1
    for _ in range(2 * periods):
        z = Phi_half @ z
        z[:n] = AR @ z[:n]
    Phi_h = sla.expm(Aug * (2 * half / M))
    Cx = np.r_[sys.C[0], sys.D[0, 0], 0.0]  # u = C x + D e
    u = np.empty(M)
    zz = z.copy()
    u_before_half = None
    for k in range(M):
        u[k] = Cx @ zz
        zz = Phi_h @ zz
        if k == M // 2 - 1:  # reaching t = T/2: reset, keep the left limit for averaging
            u_before_half = Cx @ zz
            zz[:n] = AR @ zz[:n]
    u_end = Cx @ zz  # left limit at t = T (equals the left limit before the reset at t = 0)
    u[0] = 0.5 * (u[0] + u_end)
    u[M // 2] = 0.5 * (u[M // 2] + u_before_half)
    a = np.fft.fft(u) / M
    return np.array([2j * a[k] for k in orders])


CASES = {
    # partial reset, linear lead after the reset lag (CgLp element, gamma = 0.3)
    "cglp_partial": series(tf([1], [1 / 400.0, 1], reset=0.3), tf([1 / 600.0, 1], [1 / 6000.0, 1])).compile(),
    # a 2-state reset block (second-order reset low-pass) behind a linear lead: the lead is part of the state
    "two_state_reset": series(
        tf([1 / 50.0, 1], [1 / 500.0, 1]), tf([1.0], [1 / 300.0**2, 2 * 0.4 / 300.0, 1], reset=0.0)
    ).compile(),
    # raw state space: Clegg integrator feeding a lag, with direct feedthrough
    "clegg_raw": state_space([[0, 0], [80.0, -80.0]], [[1], [0]], [[20.0, 5.0]], [[0.5]], [0.0, None]),
    # the paper's PI(CI)D preset (linear integrator after the reset factor)
    "picid": preset("picid").system,
}


@pytest.mark.parametrize("name", list(CASES))
@pytest.mark.parametrize("f_hz", [5.0, 40.0])
def test_hosidf_equals_fft_of_exact_simulation(name, f_hz):
    sys = CASES[name]
    w = 2 * np.pi * f_hz
    orders = [1, 3, 5, 7, 9]
    sim = simulate_harmonics(sys, w, orders)
    formula = hosidf_w(sys, np.array([w]), orders)[:, 0]
    scale = abs(formula[0])
    for k, n in enumerate(orders):
        assert abs(sim[k] - formula[k]) <= 1e-4 * max(abs(formula[k]), 1e-3 * scale), (
            name,
            f_hz,
            n,
            sim[k],
            formula[k],
        )
    # even harmonics of the simulation vanish (half-wave symmetry)
    assert abs(simulate_harmonics(sys, w, [2])[0]) < 1e-6 * scale
