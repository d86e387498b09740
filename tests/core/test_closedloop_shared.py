"""The closed loops of both targets computed together (closedloop.closed_loops: the plant at nw and the base-linear
sensitivities shared, e(θ) sampled on half a period) against the previous per-target computation (copied here:
the base-linear controller as a new system, e(θ) on the whole period) on the eight presets."""

import control
import numpy as np
import pytest

from resetlab.core import closedloop, describing, loop
from resetlab.core.blocks import ResetStateSpace
from resetlab.core.presets import PRESETS, preset


def previous_sampled_peak_and_resets(E, newton=4):  # the previous _sample, _peak and _resets, copied
    E = np.nan_to_num(E)
    points = max(256, 16 * (2 * E.shape[0] - 1))
    rows = np.flatnonzero(np.any(E[1:] != 0, axis=0))
    theta = (np.arange(points) + 0.5) * (2 * np.pi / points)
    nt = np.arange(1, 2 * E.shape[0], 2)[:, None] * theta[None, :]
    Er = E[:, rows]
    e = Er.real.T @ np.sin(nt) + Er.imag.T @ np.cos(nt)
    peak_out, resets = np.abs(E[0]), np.where(E[0] != 0, 2.0, 0.0)
    if rows.size:
        best = np.abs(e).argmax(axis=1)
        peak = np.abs(e[np.arange(rows.size), best])
        th = theta[best]
        n = np.arange(1, 2 * E.shape[0], 2)[:, None]
        for _ in range(newton):
            z = Er * np.exp(1j * n * th[None, :])
            d1, d2 = (n * z).sum(axis=0).real, -(n * n * z).sum(axis=0).imag
            with np.errstate(divide="ignore", invalid="ignore"):
                th = th - np.clip(np.where(d2 != 0, d1 / d2, 0.0), -(theta[1] - theta[0]), theta[1] - theta[0])
        peak_out[rows] = np.maximum(peak, np.abs((Er * np.exp(1j * n * th[None, :])).sum(axis=0).imag))
        neg = np.signbit(e)
        resets[rows] = np.count_nonzero(neg[:, 1:] != neg[:, :-1], axis=1) + (neg[:, 0] != neg[:, -1])
    return peak_out, resets


def previous_from_hosidf(sys, plant, f, H, target):  # the previous closedloop.from_hosidf, copied
    w = 2 * np.pi * f
    orders = range(1, 2 * H.shape[0], 2)
    P1 = plant.freqresp(w)
    e1 = 1.0 / (1.0 + H[0] * P1)
    if target == "disturbance":
        e1 = -P1 * e1
    base = ResetStateSpace(sys.A, sys.B, sys.C, sys.D, (None,) * sys.n_states)
    nw = np.concatenate([n * w for n in orders if n > 1])
    C_bl = describing.hosidf_w(base, nw, [1])[0].reshape(-1, w.size)
    out = {}
    for i, n in enumerate(orders):
        if n > 1:
            Pn = plant.freqresp(n * w)
            out[n] = -H[i] * Pn / (1.0 + C_bl[i - 1] * Pn) * np.abs(e1) * np.exp(1j * n * np.angle(e1))
    E = np.vstack([e1] + [out[n] for n in orders if n > 1])
    return e1, out, *previous_sampled_peak_and_resets(E)


@pytest.mark.parametrize("pid", list(PRESETS))
def test_closed_loops_equal_the_previous_per_target_computation(pid, stage):
    f = np.logspace(-1, 4, 400)
    sys, _ = loop.scaled_system(preset(pid), stage)
    H = describing.hosidf_w(sys, 2 * np.pi * f, [1, 3, 5, 7, 9])
    both = closedloop.closed_loops(sys, stage, f, H)
    for target in ("reference", "disturbance"):
        e1, harmonics, peak, resets = previous_from_hosidf(sys, stage, f, H, target)
        cl = both[target]
        np.testing.assert_allclose(cl.e1, e1, rtol=1e-12)
        assert sorted(cl.harmonics) == [3, 5, 7, 9]
        for n, v in harmonics.items():
            np.testing.assert_allclose(cl.harmonics[n], v, rtol=1e-9, atol=1e-15 * np.abs(v).max())
        np.testing.assert_allclose(cl.pseudo_sensitivity, peak, rtol=1e-9)
        np.testing.assert_array_equal(cl.resets_per_period, resets)
        single = closedloop.from_hosidf(sys, stage, f, H, target)
        # both targets: the disturbance's peak is |P| times the reference's (e_d(θ) = |P| e_r(θ + ∠-P))
        np.testing.assert_array_equal(single.pseudo_sensitivity, cl.pseudo_sensitivity)
        np.testing.assert_array_equal(single.resets_per_period, cl.resets_per_period)
    np.testing.assert_allclose(
        both["disturbance"].pseudo_sensitivity,
        np.abs(stage.freqresp(2 * np.pi * f)) * both["reference"].pseudo_sensitivity,
        rtol=1e-15,
    )


def test_base_linear_response_through_the_split_equals_python_control(stage):
    # CgLp-PI²D: the head's decomposition times the linear tail, against the whole controller's state space
    sys, _ = loop.scaled_system(preset("cglp_pi2d"), stage)
    s = 1j * 2 * np.pi * np.logspace(-1, 4, 300)
    ss = control.ss(sys.A, sys.B, sys.C, sys.D)
    np.testing.assert_allclose(describing.base_linear_w(sys, s), ss(s), rtol=1e-9)
    np.testing.assert_allclose(describing.base_linear_w(sys, s[None, :]), ss(s)[None, :], rtol=1e-9)  # any shape
