"""Closed-loop HOSIDF prediction: the peak of a harmonic sum, linear loops, and the check against simulation."""

import control
import numpy as np
import pytest

from resetlab.core import closedloop, loop, steadystate
from resetlab.core.discrete import discretise_plant
from resetlab.core.presets import preset
from resetlab.core.simulate import Scenario, simulate


def test_peak_of_a_single_harmonic_is_its_magnitude():
    E = np.array([[0.3 + 0.4j, 2.0j]])
    np.testing.assert_allclose(closedloop.peak_of_harmonics(E), [0.5, 2.0], rtol=1e-9)
    # E1 = 1, E3 = 1/3 in phase: the peak of sin t + sin(3t)/3 is at t = pi/2: 1 - 1/3 ... and elsewhere 0.8889
    E = np.array([[1.0 + 0j], [1 / 3 + 0j]])
    t = np.linspace(0, 2 * np.pi, 200001)
    assert closedloop.peak_of_harmonics(E)[0] == pytest.approx(np.abs(np.sin(t) + np.sin(3 * t) / 3).max(), rel=1e-8)


def test_peak_of_harmonics_against_a_dense_evaluation():
    # random predictions with strong harmonics (several local maxima per period) against 2^17 angles
    rng = np.random.default_rng(3)
    E = (rng.normal(size=(5, 400)) + 1j * rng.normal(size=(5, 400))) / np.arange(1, 10, 2)[:, None] ** 0.5
    E[1:, :50] = 0  # linear: |E_1|
    t = np.linspace(0, 2 * np.pi, 2**17, endpoint=False)
    n = np.arange(1, 10, 2)[:, None]
    dense = np.array([np.abs(np.imag(E[:, k : k + 1] * np.exp(1j * n * t)).sum(axis=0)).max() for k in range(400)])
    peak = closedloop.peak_of_harmonics(E)
    assert np.all(peak >= dense * (1 - 1e-12))  # never below a sampled value
    # the dense grid misses the top by up to (π/2^17)² · n² / 2 ~ 1e-8 of it (n = 9): the peak is at or above it
    np.testing.assert_allclose(peak, dense, rtol=5e-8)
    np.testing.assert_array_equal(peak[:50], np.abs(E[0, :50]))
    p2, r2 = closedloop.peak_and_resets(E)
    np.testing.assert_array_equal(p2, peak)
    np.testing.assert_array_equal(r2, closedloop.resets_per_period(E))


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


# ------------------------------------------------------------------------------------------------
# the periodic steady state of the sampled loop (resetlab.core.steadystate)


def _long_run_peak(c, stage, target, f_hz, duration_s=12.0, last_s=4.0):
    """max |e| over the last ``last_s`` of a long simulate() run at f itself, its transient decayed."""
    r = simulate([c], stage, Scenario("sine", target, 1.0, f_hz, duration_s=duration_s), max_points=None)[0]
    assert r.stable and r.e is not None
    return float(np.abs(r.e[-round(last_s * 1e4) :]).max())


@pytest.mark.parametrize("target", ["reference", "disturbance"])
def test_steady_state_stop_matches_a_long_run(stage, target):
    ids = ["pid", "picid", "c_lpf", "cglp_pi2d"]
    f = [3.7, 23.0, 150.0, 611.0]
    pts = closedloop.check_many([preset(i) for i in ids], stage, f, target=target)
    for pid, row in zip(ids, pts, strict=True):
        for p in row:
            long = _long_run_peak(preset(pid), stage, target, p.freq_hz)
            assert p.stable and abs(p.sim_freq_hz - p.freq_hz) <= 3e-5 * p.freq_hz
            assert abs(20 * np.log10(p.simulated_peak / long)) <= 0.1, (pid, p.freq_hz, p.simulated_peak, long)
            if pid == "pid":
                assert p.converged and p.settled_s < 4.0 and p.residual <= 1e-6  # stops well before the long run


def test_linear_first_harmonic_is_the_discrete_sensitivity(stage):
    # E_1 of the sampled linear loop = S(e^{jωT}) with S = 1 / (1 + C_d P_d): python-control's Tustin controller
    # (sample_system) and the ZOH plant with its fractional delay, closed with feedback
    sys, _ = loop.scaled_system(preset("pi2d"), stage)
    T = 1e-4
    Cd = control.sample_system(control.ss(sys.A, sys.B, sys.C, sys.D), T, "tustin")
    dp = discretise_plant(stage, 1e4)
    n = dp.Phi.shape[0]
    z = control.tf([1, 0], [1], T)
    P0 = control.ss(dp.Phi, dp.G0.reshape(n, 1), dp.C.reshape(1, n), 0, T)
    P1 = control.ss(dp.Phi, dp.G1.reshape(n, 1), dp.C.reshape(1, n), 0, T)
    Pd = (P0 + P1 / z) / z**dp.delay_samples + dp.D / z ** (dp.delay_samples + 1)
    S = control.feedback(1, Cd * Pd)
    pts = closedloop.check(preset("pi2d"), stage, [1.0, 13.3, 150.0, 999.0])
    for p in pts:
        expect = complex(S(np.exp(2j * np.pi * p.sim_freq_hz * T)))
        assert p.converged and abs(p.simulated_harmonics[1] - expect) <= 1e-5 * abs(expect), (p.freq_hz, expect)
        assert abs(p.simulated_harmonics[3]) <= 1e-6 * abs(expect)  # linear: no harmonics


def test_non_convergence_is_reported_not_hung(stage):
    # a negative tolerance is never met: every lane stops at its cap and says so
    systems = [loop.scaled_system(preset(i), stage)[0] for i in ("pid", "c_ibhpf")]
    f = [2.0, 80.0]
    res = steadystate.sine_steady_state(systems, stage, f, tol=-1.0, max_settle_s=0.5)
    for row in res:
        for fk, st in zip(f, row, strict=True):
            assert st.stable and not st.converged and st.residual >= 0
            assert st.settled_s * 1e4 <= steadystate.run_samples(fk, 1e4, 0.5)
            assert np.isfinite(st.peak)


def test_settle_cap_follows_the_slowest_closed_loop_mode(stage):
    pid, ibhpf = (loop.scaled_system(preset(i), stage)[0] for i in ("pid", "c_ibhpf"))
    assert steadystate.settle_cap_s(pid, stage) == steadystate.MAX_SETTLE_S  # its slowest mode: 12 ms
    # the band-pass factor's modes at -w_b = -2π·0.01 rad/s (hidden in the linear loop, excited by the resets)
    # (closing the loop moves them by 2e-5 relative)
    expect = steadystate.SETTLE_TAUS / (2 * np.pi * 0.01)
    assert steadystate.settle_cap_s(ibhpf, stage) == pytest.approx(expect, rel=1e-4)


@pytest.mark.parametrize("f_hz", [1.0, 2.0, 10.0])
def test_slow_modes_are_settled_against_a_long_run(stage, f_hz):
    # C(IbHPF)'s slow modes take ~100 s to decay (at 3 s the peak is 1.2 dB off); the extrapolated orbit within
    # 0.1 dB of a 400 s run, reached in far less simulated time
    c = preset("c_ibhpf")
    st = steadystate.sine_steady_state([loop.scaled_system(c, stage)[0]], stage, [f_hz])[0][0]
    long = _long_run_peak(c, stage, "reference", st.sim_freq_hz, duration_s=400.0, last_s=10.0)
    assert st.converged and st.settled_s < 40.0
    assert abs(20 * np.log10(st.peak / long)) <= 0.1, (f_hz, st.peak, long, st.settled_s)


def test_long_phase_budget_stops_every_lane(stage, monkeypatch):
    monkeypatch.setattr(steadystate, "LONG_BUDGET", 2 * 10_000 * 7**2)  # C(IbHPF): 7 states; 1 Hz steps 10⁴
    sys = loop.scaled_system(preset("c_ibhpf"), stage)[0]
    row = steadystate.sine_steady_state([sys], stage, [1.0, 1.3])[0]
    for st in row:  # each lane's first long step spends the budget: both stop soon after (its cap: 127 s)
        assert st.stable and not st.converged
        assert st.settled_s <= steadystate.MAX_SETTLE_S + 10.0


def test_discrete_period():
    assert steadystate.discrete_period(1000.0, 1e4) == (10, 1)  # exact: a long run has only these 10 phases
    assert steadystate.discrete_period(1.0, 1e4) == (10000, 1)
    n0, p0 = steadystate.discrete_period(611.0, 1e4)
    assert n0 >= steadystate.MIN_PHASES and abs(p0 * 1e4 / n0 - 611.0) <= 3e-5 * 611.0


# ------------------------------------------------------------------------------------------------
# validity of the prediction: resets per period of the predicted error


def test_resets_counted_on_hand_made_signals():
    # columns: sin θ (2), cos θ (2), sin θ + sin 3θ / 2 = sin θ (5/2 - 2 sin²θ) (2),
    # sin θ - sin 3θ = sin θ (4 sin²θ - 2) (zeros at 0, π and the four sin²θ = 1/2: 6), sin 5θ alone (10), nothing (0)
    E = np.array([[1, 1j, 1, 1, 0, 0], [0, 0, 0.5, -1, 0, 0], [0, 0, 0, 0, 1, 0]], complex)
    np.testing.assert_array_equal(closedloop.resets_per_period(E), [2, 2, 2, 6, 10, 0])


def test_picid_predicts_extra_resets_at_low_frequency_and_pid_two(stage):
    f = np.array([2.0, 5.0, 150.0])
    picid = closedloop.closed_loop(preset("picid"), stage, f)
    pid = closedloop.closed_loop(preset("pid"), stage, f)
    assert picid.resets_per_period[0] > 2 and picid.resets_per_period[1] > 2 and picid.resets_per_period[2] == 2
    np.testing.assert_array_equal(pid.resets_per_period, [2, 2, 2])
    dist = closedloop.closed_loop(preset("picid"), stage, f, target="disturbance")
    assert dist.resets_per_period.shape == f.shape and dist.resets_per_period[2] == 2
