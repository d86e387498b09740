"""Open loops, margins, sensitivity peak, unwrapped phase and normalisation: analytic and python-control values."""

import control
import numpy as np
import pytest

import resetlab
from resetlab.core import loop
from resetlab.core.blocks import gain
from resetlab.core.describing import hosidf_w
from resetlab.core.plants import tf_plant
from resetlab.core.presets import PRESETS, preset


@pytest.mark.parametrize("pid", list(PRESETS))
def test_normalisation_puts_every_preset_at_0db_at_wc(pid, stage):
    c = preset(pid)
    sys, _ = loop.scaled_system(c, stage)
    L = loop.df_loop(sys, stage, np.array([942.0]))[0]
    assert abs(L) == pytest.approx(1.0, rel=1e-12)
    m = loop.margins(c, stage)
    assert any(abs(2 * np.pi * x.freq_hz - 942.0) < 1e-6 for x in m.crossovers)


def test_margins_match_python_control_on_a_rational_loop():
    # PID on the delay-free stage: compare with control.stability_margins
    plant = tf_plant([5.0e4], [1.0, 3.343, 6984.6])
    c = resetlab.state_space(*(lambda s: (s.A, s.B, s.C, s.D))(preset("pid").system))
    m = loop.margins(c, plant)
    L = control.ss(*(lambda s: (s.A, s.B, s.C, s.D))(preset("pid").system)) * control.tf([5.0e4], [1.0, 3.343, 6984.6])
    gm, pm, _, wpc, wgc, _ = control.stability_margins(L, returnall=True)
    assert sorted(2 * np.pi * x.freq_hz for x in m.crossovers) == pytest.approx(sorted(wgc), rel=1e-6)
    assert sorted(x.phase_margin_deg for x in m.crossovers) == pytest.approx(sorted(pm), abs=1e-5)
    ours = sorted((2 * np.pi * g.freq_hz, g.gain_margin_db) for g in m.gain_margins)
    in_scan = lambda w: 2 * np.pi * loop.SCAN_HZ[0] < w < 2 * np.pi * loop.SCAN_HZ[1]  # noqa: E731
    theirs = sorted((w, 20 * np.log10(g)) for w, g in zip(wpc, gm, strict=True) if in_scan(w) and np.isfinite(g))
    assert [w for w, _ in ours] == pytest.approx([w for w, _ in theirs], rel=1e-6)
    assert [g for _, g in ours] == pytest.approx([g for _, g in theirs], abs=1e-5)


def test_integrator_with_delay_has_analytic_margins():
    # L = k e^{-s tau} / s: crossover w = k, PM = 90° - k tau; phase crossovers at w tau = pi/2 + 2 pi j
    k, tau = 100.0, 2e-3
    plant = tf_plant([1.0], [1.0, 0.0], delay_s=tau)
    m = loop.margins(resetlab.blocks(gain(k)), plant, scan_hz=(0.1, 2000))
    assert 2 * np.pi * m.crossovers[0].freq_hz == pytest.approx(k, rel=1e-10)
    assert m.crossovers[0].phase_margin_deg == pytest.approx(90 - np.degrees(k * tau), abs=1e-8)
    w_pc = (np.pi / 2 + 2 * np.pi * np.arange(len(m.gain_margins))) / tau
    np.testing.assert_allclose([2 * np.pi * g.freq_hz for g in m.gain_margins], w_pc, rtol=1e-9)
    np.testing.assert_allclose([g.gain_margin_db for g in m.gain_margins], 20 * np.log10(w_pc / k), atol=1e-7)


def test_peak_sensitivity_matches_dense_grid(stage):
    c = preset("cglp_pi2d")
    m = loop.margins(c, stage)
    sys, _ = loop.scaled_system(c, stage)
    w = 2 * np.pi * np.linspace(100, 300, 200001)
    S = np.abs(1 / (1 + loop.df_loop(sys, stage, w)))
    assert m.peak_sensitivity_db == pytest.approx(20 * np.log10(S.max()), abs=1e-6)


def test_unwrapped_phase_of_double_integrator_with_delay():
    w = np.logspace(-1, 5, 4000)
    tau = 1e-3
    L_rat = 1.0 / (1j * w) ** 2
    ph = loop.unwrapped_phase_deg(L_rat, w, tau)
    np.testing.assert_allclose(ph, -180.0 - np.degrees(w * tau), atol=1e-9)
    # python-control's wrapped phase is the trap this avoids: it jumps by 360°
    assert np.ptp(np.degrees(np.angle(L_rat * np.exp(-1j * w * tau)))) <= 360


def test_harmonic_loop_uses_plant_at_n_times_w(stage):
    sys = preset("picid").system
    w = np.array([10.0, 100.0])
    L3 = loop.harmonic_loops(sys, stage, w, [3])[0]
    np.testing.assert_allclose(L3, hosidf_w(sys, w, [3])[0] * stage.freqresp(3 * w), rtol=1e-14)
