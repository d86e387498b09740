"""Closed-loop simulation: continuous-model consistency, resets, quantisation, noise, metrics, the sample budget."""

import numpy as np
import pytest

import resetlab
from resetlab.core import loop
from resetlab.core.errors import PlantError, ResetLabError
from resetlab.core.plants import frd_plant, tf_plant
from resetlab.core.presets import preset
from resetlab.core.simulate import Scenario, decimate_minmax, simulate

FS = 10_000.0


def _fundamental(t, x, f_hz):
    w = 2 * np.pi * f_hz
    X = np.c_[np.sin(w * t), np.cos(w * t), np.ones_like(t)]
    a = np.linalg.lstsq(X, x, rcond=None)[0]
    return float(np.hypot(a[0], a[1]))


@pytest.mark.parametrize("f_hz", [10.0, 100.0, 150.0])
def test_linear_pid_error_amplitude_equals_continuous_sensitivity(stage, f_hz):
    r = simulate([preset("pid")], stage, Scenario("sine", "reference", 1.0, f_hz, duration_s=2.0), max_points=None)[0]
    m = r.t_s >= 1.0
    assert r.e is not None
    amp = _fundamental(r.t_s[m], r.e[m], f_hz)
    sys, _ = loop.scaled_system(preset("pid"), stage)
    S = abs(1.0 / (1.0 + loop.df_loop(sys, stage, np.array([2 * np.pi * f_hz]))[0]))
    assert amp == pytest.approx(S, rel=0.01)


def test_clegg_loop_resets_twice_per_period(stage):
    # PI(CI)D near the bandwidth: e is close to a sine and crosses zero twice per period
    f = 150.0
    sc = Scenario("sine", "reference", 1.0, f, duration_s=2.0)
    r = simulate([preset("picid")], stage, sc)[0]
    periods = (2.0 - sc.default_settle_s()) * f
    assert r.metrics["resets_in_window"] == pytest.approx(2 * periods, abs=1)
    assert simulate([preset("pid")], stage, sc)[0].metrics["resets"] == 0  # linear: nothing resets


def test_quantisation_makes_error_a_multiple_of_the_step(stage):
    q = 0.1
    r = simulate(
        [preset("cglp_pi2d")],
        stage,
        Scenario("step", amplitude=3.0, duration_s=0.05),
        quantization_um=q,
        max_points=None,
    )[0]
    assert r.e is not None
    k = r.e / q
    assert np.max(np.abs(k - np.round(k))) < 1e-9
    assert len(np.unique(np.round(k))) > 3


def test_unstable_design_is_flagged_without_nan(stage):
    c = preset("pid", k_p=30.0, normalize=False)  # 8.6x the designed gain: GM is 6.3 dB
    r = simulate([c], stage, Scenario("step", duration_s=1.0))[0]
    assert r.stable is False and r.e is not None and r.y is not None and r.u is not None
    assert np.all(np.isfinite(r.e)) and np.all(np.isfinite(r.y)) and np.all(np.isfinite(r.u))
    assert r.t_s[-1] < 1.0  # ended early
    assert r.metrics["overshoot_pct"] is None


def test_seeds_reproduce(stage):
    sc = Scenario("noise", "disturbance", rms=0.01, duration_s=1.0, seed=7)
    a = simulate([preset("pi2d")], stage, sc, noise_rms_um=0.01, noise_seed=2)[0]
    b = simulate([preset("pi2d")], stage, sc, noise_rms_um=0.01, noise_seed=2)[0]
    c = simulate([preset("pi2d")], stage, Scenario("noise", "disturbance", rms=0.01, duration_s=1.0, seed=8))[0]
    assert a.e is not None and c.e is not None
    np.testing.assert_array_equal(a.e, b.e)
    assert not np.allclose(a.e[:100], c.e[:100])


def test_band_limited_noise_has_the_requested_rms_and_band():
    x = Scenario("noise", rms=0.3, duration_s=40.0, seed=5).signal(FS)
    assert np.sqrt(np.mean(x**2)) == pytest.approx(0.3, rel=1e-12)
    f = np.fft.rfftfreq(x.size, 1 / FS)
    p = np.abs(np.fft.rfft(x)) ** 2
    # 8-pole Butterworth band-pass with -3 dB edges at 0.5 and 30 Hz: most power inside, nearly all within an octave
    assert p[(f > 0.5) & (f < 30)].sum() / p.sum() > 0.85
    assert p[(f > 0.25) & (f < 60)].sum() / p.sum() > 0.99


def test_cumulative_psd_end_value_is_the_variance(stage):
    sc = Scenario("noise", "disturbance", rms=0.05, duration_s=30.0, seed=11)
    for r in simulate([preset("pid"), preset("cglp_pi2d")], stage, sc, max_points=None):
        assert r.e is not None and r.cumulative_psd is not None
        e = r.e[r.t_s >= sc.default_settle_s()]
        assert r.cumulative_psd["value"][-1] == pytest.approx(np.var(e), rel=0.05)
        assert r.metrics["rms"] == pytest.approx(np.sqrt(np.mean(e**2)), rel=1e-9)


def test_cumulative_psd_is_sampled_at_log_spaced_frequencies_up_to_max_points(stage):
    sc = Scenario("noise", "disturbance", rms=0.05, duration_s=10.0, seed=3)
    full = simulate([preset("cglp_pi2d")], stage, sc, max_points=None)[0].cumulative_psd
    few = simulate([preset("cglp_pi2d")], stage, sc, max_points=300)[0].cumulative_psd
    assert full is not None and few is not None
    assert full["freq_hz"].size > 10_000 and 200 <= few["freq_hz"].size <= 300
    # exact values of the full spectrum, DC and the end value (the variance) among them
    at = np.searchsorted(full["freq_hz"], few["freq_hz"])
    np.testing.assert_array_equal(full["freq_hz"][at], few["freq_hz"])
    np.testing.assert_array_equal(full["value"][at], few["value"])
    assert few["freq_hz"][0] == 0 and few["value"][-1] == full["value"][-1]
    # log-spaced: about the same number of points in each of the top three decades
    per_decade = [np.count_nonzero((few["freq_hz"] > f) & (few["freq_hz"] <= 10 * f)) for f in (5.0, 50.0, 500.0)]
    assert max(per_decade) - min(per_decade) <= 0.1 * max(per_decade), per_decade


def test_step_metrics_of_a_first_order_loop():
    # C = k on P = 1/s (no delay): y = 1 - exp(-k t); rise 10-90 % = ln 9 / k, settling 2 % = ln 50 / k
    k = 200.0
    plant = tf_plant([1.0], [1.0, 0.0])
    r = simulate(
        [resetlab.state_space(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[k]])],
        plant,
        Scenario("step", amplitude=2.0, duration_s=0.2),
        fs_hz=100_000.0,
        max_points=None,
    )[0]
    assert r.metrics["overshoot_pct"] == pytest.approx(0.0, abs=1e-9)
    assert r.metrics["rise_time_s"] == pytest.approx(np.log(9) / k, abs=2e-5)
    assert r.metrics["settling_time_s"] == pytest.approx(np.log(50) / k, abs=2e-5)


def test_decimation_keeps_peaks():
    rng = np.random.default_rng(0)
    t = np.arange(100_000) / FS
    x = rng.standard_normal(t.size)
    x[54_321] = 50.0
    y = np.sin(t)
    td, xd, yd = decimate_minmax(1000, t, x, y)
    assert td.size <= 1000 and np.all(np.diff(td) > 0)
    assert xd.max() == 50.0 and xd.min() == x.min() and yd.max() == y.max()


def test_frd_plant_is_refused_and_bad_inputs_are_typed(stage):
    frd = frd_plant([1.0, 10.0], [1.0, 0.5])
    with pytest.raises(PlantError, match="frequency analysis only"):
        simulate([preset("pid")], frd, Scenario())
    with pytest.raises(ResetLabError, match="kind"):
        Scenario("ramp")
    with pytest.raises(ResetLabError, match="exceed the limit"):
        simulate([preset("pid")] * 16, stage, Scenario("sine", duration_s=200.0))


def test_sample_budget_check_and_its_messages():
    from resetlab.core.simulate import MAX_SAMPLES, check_sample_budget

    assert MAX_SAMPLES == 30_000_000
    check_sample_budget(MAX_SAMPLES, "scenario.duration_s")  # at the limit: allowed
    with pytest.raises(ResetLabError) as info:
        check_sample_budget(MAX_SAMPLES + 1, "scenario.duration_s")
    assert info.value.field == "scenario.duration_s"
    assert str(info.value) == "30,000,001 simulated samples exceed the limit of 30,000,000 per request"
    # the API's two messages from templates
    with pytest.raises(
        ResetLabError, match=r"^40,000,000 simulated samples \(duration × fs × controllers\) exceed"
    ) as s:
        check_sample_budget(
            40_000_000,
            "scenario.duration_s",
            "{samples:,} simulated samples (duration × fs × controllers) exceed the limit of {limit:,} per request",
        )
    assert str(s.value).endswith("the limit of 30,000,000 per request")
    with pytest.raises(ResetLabError) as c:
        check_sample_budget(
            31_000_000,
            "freq_hz",
            "the check would simulate {samples:,} samples (more than {limit:,}): "
            "fewer controllers or higher frequencies",
        )
    assert c.value.field == "freq_hz"
    assert str(c.value) == (
        "the check would simulate 31,000,000 samples (more than 30,000,000): fewer controllers or higher frequencies"
    )


def test_simulate_counts_duration_times_rate_times_controllers(stage):
    # 16 controllers x 200 s x 10 kHz = 32 000 000 samples
    with pytest.raises(ResetLabError) as info:
        simulate([preset("pid")] * 16, stage, Scenario("sine", duration_s=200.0))
    assert str(info.value) == "32,000,000 simulated samples exceed the limit of 30,000,000 per request"
    assert info.value.field == "scenario.duration_s"


def test_hidden_state_detector_on_a_controller_built_to_drift_and_not_on_pid(stage):
    from resetlab.core.blocks import gain, parallel, series, tf
    from resetlab.core.controller import Controller
    from resetlab.core.hidden import unobservable_basis

    p = resetlab.PARAMS
    w2, wb = p["w_i2_rad_s"].value, 2 * np.pi * 0.01
    # PD · (1 + I·HPF): the HPF's zero at s = 0 cancels the integrator, so the loop never sees it; a step
    # disturbance leaves a constant error (no integral action the loop sees) that the hidden integrator ramps up on
    pd = series(
        gain(p["k_p"].value),
        tf([1 / p["w_d_rad_s"].value, 1.0], [1 / p["w_t_rad_s"].value, 1.0]),
        tf([1.0], [1 / p["w_f_rad_s"].value, 1.0]),
    )
    hidden = parallel(gain(1.0), series(tf([w2], [1.0, 0.0]), tf([1.0, 0.0], [1.0, wb])))
    drifting = Controller.from_block(series(hidden, pd), name="hidden integrator", normalize=True, w_c_rad_s=942.0)
    sys = drifting.system
    V = unobservable_basis(sys.A, sys.C)
    assert V.shape[1] == 1 and np.allclose(sys.C @ V, 0, atol=1e-9)  # exactly the cancelled integrator
    sc = Scenario("step", "disturbance", 1.0, duration_s=5.0)
    d, pid, picid = simulate([drifting, preset("pid"), preset("picid")], stage, sc, signals=())
    ratio = d.metrics["hidden_state_ratio"]
    assert d.stable and d.metrics["hidden_state_drift"] is True and ratio is not None and ratio > 10
    assert pid.metrics["hidden_state_peak"] is None and pid.metrics["hidden_state_drift"] is False
    assert picid.metrics["hidden_state_peak"] is None and picid.metrics["hidden_state_drift"] is False


def test_hidden_state_drift_of_the_integrator_first_band_pass_at_half_a_hertz(stage):
    # the C(IbHPF) realisation that departs from Table 1 (README "Model vs measurement"): resets become rare and
    # the integrator before the HPF drifts; the filter-first realisation (the default) keeps it bounded
    sc = Scenario("sine", "reference", 1.0, 0.5, duration_s=60.0)
    old, new = simulate(
        [preset("c_ibhpf", bandpass_realisation="integrator_first"), preset("c_ibhpf")], stage, sc, signals=()
    )
    assert old.stable and old.metrics["hidden_state_drift"] is True
    assert new.stable and new.metrics["hidden_state_drift"] is False
