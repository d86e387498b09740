"""The margins' refinement (loop.loop_margins: Chandrupatla's method and local grids on one evaluation per step)
against the previous one (scipy.optimize.elementwise find_root / find_minimum on the same scan, copied here) on the
eight presets, and the |S| peak against a dense local evaluation."""

import numpy as np
import pytest
from scipy.optimize.elementwise import find_minimum, find_root

from resetlab.core import loop
from resetlab.core.presets import PRESETS, preset


def previous_margins(sys, plant, scan_hz=loop.SCAN_HZ, points=loop.SCAN_POINTS):  # the previous method, copied
    lo, hi = scan_hz
    x = np.linspace(np.log(2 * np.pi * lo), np.log(2 * np.pi * hi), points)

    def L_at(xx):
        xx = np.asarray(xx, float)
        return loop.df_loop(sys, plant, np.exp(xx.ravel())).reshape(xx.shape)

    def crossing_fun(xx, is_gain):
        L = L_at(xx)
        return np.where(is_gain, np.log(np.abs(L)), L.imag / np.abs(L))

    L = L_at(x)
    with np.errstate(divide="ignore", invalid="ignore"):
        ig = loop._brackets(np.log(np.abs(L)))
        ip = loop._brackets(L.imag / np.abs(L))
        idx = np.concatenate([ig, ip])
        is_gain = np.r_[np.ones(ig.size, bool), np.zeros(ip.size, bool)]
        roots = find_root(
            crossing_fun, (x[idx], x[idx + 1]), args=(is_gain,), tolerances={"xatol": 1e-11, "xrtol": 1e-11}
        ).x
        Lr = L_at(roots)
    pm = sorted(
        (r, loop._wrap_deg(np.degrees(np.angle(v)) + 180.0)) for r, v, g in zip(roots, Lr, is_gain, strict=True) if g
    )
    gm = sorted((r, -20 * np.log10(abs(v))) for r, v, g in zip(roots, Lr, is_gain, strict=True) if not g and v.real < 0)
    S = np.abs(1.0 / (1.0 + L))
    i = int(np.nanargmax(S))
    res = find_minimum(
        lambda xx: -np.abs(1.0 / (1.0 + L_at(xx))),
        (x[i - 1], x[i], x[i + 1]),
        tolerances={"xatol": 1e-7, "xrtol": 1e-7},
    )
    return pm, gm, 20 * np.log10(-res.f_x), float(res.x)


@pytest.mark.parametrize("pid", list(PRESETS))
def test_margins_equal_the_previous_refinement(pid, stage):
    sys, k = loop.scaled_system(preset(pid), stage)
    m = loop.loop_margins(sys, stage, gain_scale_used=k)
    pm, gm, peak_db, peak_x = previous_margins(sys, stage)
    assert len(m.crossovers) == len(pm) >= 1 and len(m.gain_margins) == len(gm) >= 1
    for c, (x, v) in zip(m.crossovers, pm, strict=True):
        assert c.freq_hz == pytest.approx(np.exp(x) / (2 * np.pi), rel=1e-9)
        assert c.phase_margin_deg == pytest.approx(v, rel=1e-9)
    for g, (x, v) in zip(m.gain_margins, gm, strict=True):
        assert g.freq_hz == pytest.approx(np.exp(x) / (2 * np.pi), rel=1e-9)
        assert g.gain_margin_db == pytest.approx(v, rel=1e-9)
    assert m.peak_sensitivity_db == pytest.approx(peak_db, rel=1e-9)
    # the previous peak frequency was found to 1e-7 (1 + |ln w|) in ln w; the refined grids to 7e-8 of the scan
    assert np.log(2 * np.pi * m.peak_sensitivity_freq_hz) == pytest.approx(peak_x, abs=1e-6)


@pytest.mark.parametrize("pid", ["pid", "c_lpf", "cglp_pi2d"])
def test_peak_sensitivity_against_a_dense_local_evaluation(pid, stage):
    sys, _ = loop.scaled_system(preset(pid), stage)
    m = loop.loop_margins(sys, stage)
    x0 = np.log(2 * np.pi * m.peak_sensitivity_freq_hz)
    x = x0 + np.linspace(-1e-3, 1e-3, 2**16 + 1)  # spacing 3e-8
    S = np.abs(1 / (1 + loop.df_loop(sys, stage, np.exp(x))))
    assert m.peak_sensitivity_db == pytest.approx(20 * np.log10(S.max()), abs=1e-12)
    assert x0 == pytest.approx(x[S.argmax()], abs=2e-7)
    assert 20 * np.log10(S.max()) <= m.peak_sensitivity_db + 1e-12  # the refinement is not below the dense maximum
