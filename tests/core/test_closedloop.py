"""Closed-loop HOSIDF prediction: the peak of a harmonic sum, linear loops, and the check against simulation."""

import numpy as np
import pytest

from resetlab.core import closedloop, loop
from resetlab.core.presets import preset


def test_peak_of_a_single_harmonic_is_its_magnitude():
    E = np.array([[0.3 + 0.4j, 2.0j]])
    np.testing.assert_allclose(closedloop.peak_of_harmonics(E), [0.5, 2.0], rtol=1e-9)
    # E1 = 1, E3 = 1/3 in phase: the peak of sin t + sin(3t)/3 is at t = pi/2: 1 - 1/3 ... and elsewhere 0.8889
    E = np.array([[1.0 + 0j], [1 / 3 + 0j]])
    t = np.linspace(0, 2 * np.pi, 200001)
    assert closedloop.peak_of_harmonics(E)[0] == pytest.approx(np.abs(np.sin(t) + np.sin(3 * t) / 3).max(), rel=1e-8)


def test_linear_loop_pseudo_sensitivity_is_the_sensitivity(stage):
    f = np.array([1.0, 10.0, 150.0, 400.0])
    cl = closedloop.closed_loop(preset("pi2d"), stage, f)
    sys, _ = loop.scaled_system(preset("pi2d"), stage)
    S = np.abs(1 / (1 + loop.df_loop(sys, stage, 2 * np.pi * f)))
    np.testing.assert_allclose(cl.pseudo_sensitivity, S, rtol=1e-6)
    assert all(np.all(v == 0) for v in cl.harmonics.values())


@pytest.mark.parametrize("pid", ["picid", "cglp_pi2d"])
def test_prediction_matches_simulation_near_the_bandwidth(stage, pid):
    pts = closedloop.check(preset(pid), stage, [150.0, 300.0])
    for p in pts:
        assert abs(p.deviation_db) < 1.0, (pid, p.freq_hz, p.deviation_db)
        assert p.resets_as_assumed and p.resets_per_period == pytest.approx(2.0, abs=0.01)
        # the first harmonic of e and the third agree with the FFT of the simulation
        assert abs(p.simulated_harmonics[1] - p.predicted_harmonics[1]) < 0.1 * abs(p.predicted_harmonics[1])
        assert abs(p.simulated_harmonics[3]) == pytest.approx(abs(p.predicted_harmonics[3]), rel=0.15)


def test_low_frequencies_report_the_drift_and_extra_resets(stage):
    pts = {p.freq_hz: p for p in closedloop.check(preset("picid"), stage, [5.0, 20.0])}
    assert all(np.isfinite(p.deviation_db) for p in pts.values())
    assert pts[5.0].resets_per_period > 2.5 and not pts[5.0].resets_as_assumed  # extra zero crossings of e
    assert abs(pts[5.0].deviation_db) > 1.0  # the known drift of the method there


def test_disturbance_target(stage):
    cl = closedloop.closed_loop(preset("cglp_pi2d"), stage, [150.0], target="disturbance")
    sys, _ = loop.scaled_system(preset("cglp_pi2d"), stage)
    w = np.array([2 * np.pi * 150.0])
    np.testing.assert_allclose(cl.e1, -stage.freqresp(w) / (1 + loop.df_loop(sys, stage, w)), rtol=1e-12)
    p = closedloop.check(preset("cglp_pi2d"), stage, [150.0], target="disturbance")[0]
    assert abs(p.deviation_db) < 1.0
