"""The block-diagonal evaluation: clusters of eigenvalues, parameter sweeps across cluster changes, the compiled
cluster exponential."""

import numpy as np
import pytest
from numerics import mp_hosidf, rel_norm_err, whole_system

from resetlab.core import describing, spectral
from resetlab.core.blocks import state_space
from resetlab.core.presets import preset, structure


def test_nearly_parallel_eigenvectors_are_one_cluster():
    # the band-pass reset factor alone: eigenvalues 0 and -w_b/3000 (twice each) with nearly parallel eigenvectors.
    # Split into two blocks, the decomposition lost 6 digits of its small 3rd harmonic at 1 kHz (1.4e-6).
    # (pinned on the integrator-first band-pass realisation, whose eigenvectors these are)
    head = structure("c_lpf", bandpass_realisation="integrator_first").split_linear_tail[0]
    assert head is not None
    sys = whole_system(head.compile())
    dec = spectral.decompose(sys)
    assert dec is not None and [len(cl.T) for cl in dec.clusters] == [4]
    w = 2 * np.pi * 1000.0
    exact = mp_hosidf(sys, w, 3)
    assert abs(describing.hosidf_w(sys, np.array([w]), [3])[0, 0] - exact) <= 1e-12 * abs(exact)


@pytest.mark.parametrize(
    "pid,params",
    [
        ("cglp_pi2d", {"w_r_rad_s": 20.0}),
        ("cglp_pi2d", {"w_r_rad_s": 100.0}),
        ("cglp_pi2d", {"w_r_rad_s": 8000.0}),
        ("cglp_pi2d", {"gamma": 0.5}),
        ("cglp_pi2d", {"gamma": -0.5}),
        ("c_lpf", {"w_b_rad_s": 1.0}),
        ("c_ibhpf", {"w_b_rad_s": 100.0}),
        ("picid", {"w_i2_rad_s": 2000.0}),
        ("c_hpf", {"w_b_rad_s": 1e-3}),
    ],
)
def test_parameter_sweeps_stay_accurate(pid, params):
    # moving a slider merges or splits pole clusters (e.g. the CgLp lag pole next to the integrators):
    # the decomposition must stay accurate and never overflow at low frequencies
    # pinned on the integrator-first band-pass realisation (filter-first C(LPF) at w_b = 1: 1.6e-8, see the README)
    sys = preset(pid, bandpass_realisation="integrator_first", **params).system
    w = 2 * np.pi * np.logspace(-2, 4, 120)
    fast = describing.hosidf_w(sys, w, [1, 3])
    for i, n in enumerate((1, 3)):
        assert rel_norm_err(fast[i], describing.hosidf_reference(sys, w, n)) < 1e-9, (pid, params, n)


def test_cluster_exponential_equals_scipy_expm():
    # three nearly equal poles in series: one cluster T = shift I + N with a small spread; e^{tT} by the compiled
    # Taylor series with squarings against scipy's expm, from low frequencies (many squarings) to high
    import scipy.linalg as sla

    A = np.array([[-5.0, 0.0, 0.0], [40.0, -5.002, 0.0], [0.0, 30.0, -5.004]])
    sys = state_space(A, [[1.0], [0.0], [0.0]], [[0.0, 0.0, 1.0]], [[0.0]], [0.0, None, 0.3])
    dec = spectral.decompose(sys)
    assert dec is not None and [cl.T.shape[0] for cl in dec.clusters] == [3]
    cl = dec.clusters[0]
    t = np.pi / (2 * np.pi * np.logspace(-3, 3, 25))
    f_u, delta_diag = spectral._cluster_exp(cl, t)
    U = cl.vinv_u.astype(complex)
    for k, tk in enumerate(t):
        E = sla.expm(tk * cl.T)
        I = np.eye(3)
        np.testing.assert_allclose(delta_diag[k], np.diag(I + E), rtol=1e-12, atol=1e-300)
        np.testing.assert_allclose(f_u[k], U - np.linalg.solve(I + E, U), rtol=1e-10, atol=1e-13 * np.abs(U).max())


@pytest.mark.parametrize(
    "m,q,factorial", [(1, 0.0, False), (3, 0.0, True), (2, 0.1, False), (4, 0.25, True), (3, 1.0, False)]
)
def test_series_power_bound(m, q, factorial):
    import math

    p = spectral._series_max_power(m, q, factorial)
    if q == 0:
        assert p == m - 1  # N nilpotent: N^m = 0
        return
    q = min(q, 0.25)

    def tail(j):  # the bound on the terms beyond j extra powers
        return math.comb(m - 1 + j, m - 1) * q**j / (math.factorial(j) if factorial else 1.0)

    j = p - (m - 1)
    assert tail(j) <= 1e-17 < tail(j - 1)
