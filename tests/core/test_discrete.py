"""The discrete loop: the kernel against python-control's forced response of the same linear loop (integer and
fractional delay), the reset acting on the physical state, and the kernel split across threads."""

import control
import numpy as np
import pytest

import resetlab
from resetlab.core import loop
from resetlab.core.discrete import discretise_controller, discretise_plant, run_kernel
from resetlab.core.plants import tf_plant
from resetlab.core.presets import preset
from resetlab.core.simulate import Scenario, _scenario_arrays, simulate

FS = 10_000.0


def _python_control_loop(ctrl_sys, plant, fs):
    """The same discrete loop assembled with python-control: Tustin controller, ZOH plant with delay."""
    T = 1 / fs
    Cd = control.c2d(control.ss(ctrl_sys.A, ctrl_sys.B, ctrl_sys.C, ctrl_sys.D), T, "tustin")
    dp = discretise_plant(plant, fs)
    n = dp.Phi.shape[0]
    z = control.tf([1, 0], [1], T)
    P0 = control.ss(dp.Phi, dp.G0.reshape(n, 1), dp.C.reshape(1, n), 0, T)
    P1 = control.ss(dp.Phi, dp.G1.reshape(n, 1), dp.C.reshape(1, n), 0, T)
    Pd = (P0 + P1 / z) / z**dp.delay_samples + dp.D / z ** (dp.delay_samples + 1)
    return control.feedback(1, Cd * Pd)  # r -> e


@pytest.mark.parametrize("pid", ["pid", "pi2d"])
def test_linear_kernel_equals_python_control_forced_response(stage, pid):
    c = preset(pid)
    sys, _ = loop.scaled_system(c, stage)
    sc = Scenario("noise", "reference", rms=1.0, duration_s=0.5, seed=3)
    r = simulate([c], stage, sc, max_points=None)[0]
    S = _python_control_loop(sys, stage, FS)
    ref = control.forced_response(S, T=np.arange(r.t_s.size) / FS, U=sc.signal(FS)).outputs
    assert np.max(np.abs(r.e - ref)) <= 1e-9 * np.max(np.abs(ref))


def test_fractional_delay_plant_matches_python_control():
    # a plant whose delay is not a multiple of the sample time, with direct feedthrough
    plant = tf_plant([2e4, 1e6], [1.0, 40.0, 9e4], delay_s=0.37e-3)
    dp = discretise_plant(plant, FS)
    assert dp.delay_samples == 3 and dp.delay_frac == pytest.approx(0.2, abs=1e-9)  # 0.37 ms - T/2 = 3.2 T
    c = resetlab.state_space([[0.0]], [[30.0]], [[1.0]], [[0.02]])
    r = simulate([c], plant, Scenario("noise", rms=1.0, duration_s=0.3, seed=1), max_points=None)[0]
    assert r.stable
    ref = control.forced_response(
        _python_control_loop(c.system, plant, FS),
        T=r.t_s,
        U=Scenario("noise", rms=1.0, duration_s=0.3, seed=1).signal(FS),
    ).outputs
    assert np.max(np.abs(r.e - ref)) <= 1e-9 * np.max(np.abs(ref))


def test_reset_in_discrete_controller_acts_on_physical_state():
    dc = discretise_controller(preset("picid").system, FS)
    assert dc.is_reset.sum() == 1 and dc.gamma[dc.is_reset][0] == 0.0


def test_kernel_on_threads_equals_one_thread(stage):
    # the controller bank is cut into row slices per thread: the jobs are independent, so the results are equal
    dcs = [
        discretise_controller(loop.scaled_system(preset(p), stage)[0], FS)
        for p in ("pid", "picid", "c_hpf", "cglp_pi2d")
    ]
    dp = discretise_plant(stage, FS)
    scs = [Scenario("sine", "disturbance", 1.0, 10.0, duration_s=0.3), Scenario("step", duration_s=0.3)]
    ref, dist, noise, limit = _scenario_arrays(scs, FS, 0.01, 3)
    jobs = np.array([0, 1, 1, 0], np.int64)
    one = run_kernel(dcs, dp, jobs, ref, dist, noise, 0.1, limit, 100, True, threads=1)
    two = run_kernel(dcs, dp, jobs, ref, dist, noise, 0.1, limit, 100, True, threads=2)
    for x, y in zip(one, two, strict=True):
        np.testing.assert_array_equal(x, y)
    assert one[3][:, 4].all() and one[3][[1, 3], 2].sum() > 0  # all stable; the reset controllers reset


def test_controller_state_peak_of_an_integrator(stage):
    # C = 0 opens the loop (u = 0, y = 0), so e = r exactly. Integrator x' = 2 e under a unit step: Tustin from
    # e_{-1} = 0 gives x_k = 2 T (k + 1/2), so the peak after N samples is 2 T (N - 1/2)
    ctl = resetlab.state_space([[0.0]], [[2.0]], [[0.0]], [[0.0]])
    r = simulate([ctl], stage, Scenario("step", duration_s=0.1), max_points=None)[0]
    assert r.metrics["controller_state_peak"] == pytest.approx(2 * (1000 - 0.5) / FS, rel=1e-12)
    # the same integrator reset at the zero crossings of e = sin(wt) (Clegg): the state is the integral since the
    # last crossing, 2 (1 - cos wt) / w, whose peak, just before a crossing, is 4 / w (one sample's error allowed)
    clegg = resetlab.state_space([[0.0]], [[2.0]], [[0.0]], [[0.0]], reset=[0.0])
    w = 2 * np.pi * 10.0
    r = simulate([clegg], stage, Scenario("sine", "reference", 1.0, 10.0, duration_s=0.5), max_points=None)[0]
    assert (r.metrics["resets"] or 0) > 0
    assert r.metrics["controller_state_peak"] == pytest.approx(4 / w, rel=1e-3)


def test_kernel_in_chunks_equals_one_run(stage):
    # the loop state carried across calls (controller, plant, the delayed outputs, the held disturbance) makes a run
    # cut in three chunks equal to the run in one call, reset controllers and quantisation included
    from resetlab.core.discrete import LoopState, Signals, pad_controllers, run_bank

    bank = pad_controllers(
        [discretise_controller(loop.scaled_system(preset(p), stage)[0], FS) for p in ("picid", "cglp_pi2d")]
    )
    dp = discretise_plant(stage, FS)
    scs = [Scenario("sine", "disturbance", 1.0, 7.0, duration_s=0.3), Scenario("noise", seed=2, duration_s=0.3)]
    ref, dist, noise, limit = _scenario_arrays(scs, FS, 0.01, 3)
    jobs = np.array([0, 1], np.int64)
    whole = run_bank(bank, dp, Signals(jobs, ref, dist, noise, limit), 0.1, 0, True)
    carry = LoopState.zeros(2, bank.Ad.shape[1], dp)
    parts = []
    for a, b in ((0, 1000), (1000, 1001), (1001, 3000)):
        sig = Signals(jobs, ref[:, a:b], dist[:, a:b], noise[:, a:b], limit)
        parts.append(run_bank(bank, dp, sig, 0.1, 0, True, carry=carry, threads=2))
    np.testing.assert_array_equal(np.hstack([p[0] for p in parts]), whole[0])
    np.testing.assert_array_equal(np.hstack([p[2] for p in parts]), whole[2])
    np.testing.assert_array_equal(carry.xc, whole[4].xc)
    assert sum(p[3][:, 2] for p in parts).tolist() == whole[3][:, 2].tolist()  # the resets add up
