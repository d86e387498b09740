"""analyze(): the DF, harmonics, loops, sensitivity, phase, margins and closed loop of one controller on one plant,
against python-control's frequency responses of the linear PID loop and the Clegg integrator's analytic values."""

import control
import numpy as np
import pytest

from resetlab.core.analysis import analyze
from resetlab.core.blocks import tf
from resetlab.core.controller import Controller
from resetlab.core.plants import tf_plant
from resetlab.core.presets import preset

W_C = 942.0  # the paper's bandwidth, rad/s


def _python_control_pid(p):
    """The paper's PID written with python-control's algebra (paper §4.1), independent of the block compiler."""
    s = control.tf("s")
    return (
        p["k_p"]
        * (1 + p["w_i_rad_s"] / s)
        * (s / p["w_d_rad_s"] + 1)
        / (s / p["w_t_rad_s"] + 1)
        / (s / p["w_f_rad_s"] + 1)
    )


def _stage_response(stage, w):
    """K e^{-jw tau} / ((jw)^2 + 2 zeta w_n jw + w_n^2) through python-control."""
    return control.tf(list(stage.num), list(stage.den))(1j * w) * np.exp(-1j * w * stage.delay_s)


@pytest.fixture(scope="module")
def pid_analysis(stage):
    f = np.unique(np.r_[np.logspace(0, 3.5, 200), W_C / (2 * np.pi)])
    c = preset("pid")
    return f, c, analyze(c, stage, f, harmonics=5, with_margins=True, with_closed_loop=True)


def test_linear_pid_loop_equals_python_control(pid_analysis, stage):
    f, c, a = pid_analysis
    w = 2 * np.pi * f
    # the stage is solved so that the paper's PID crosses 0 dB at w_c: its normalisation gain is 1
    assert a.gain_scale == pytest.approx(1.0, rel=1e-12)
    C = a.gain_scale * _python_control_pid(c.params)(1j * w)
    P = _stage_response(stage, w)
    np.testing.assert_allclose(a.df, C, rtol=1e-12)
    np.testing.assert_allclose(a.loop, C * P, rtol=1e-12)
    np.testing.assert_allclose(a.sensitivity, 1 / (1 + C * P), rtol=1e-11)
    # a linear controller has no harmonics
    assert sorted(a.hosidf) == [3, 5] and all(np.all(v == 0) for v in a.hosidf.values())
    assert all(np.all(v == 0) for v in a.harmonic_loops.values())


def test_phase_and_margins_at_the_design_point(pid_analysis):
    f, _, a = pid_analysis
    # the paper's design statement: 0 dB at w_c with 30° of phase margin, so the phase there is -150°
    i = int(np.argmin(np.abs(2 * np.pi * f - W_C)))
    assert a.loop_phase_deg is not None
    assert a.loop_phase_deg[i] == pytest.approx(-150.0, abs=1e-6)
    wrapped = np.degrees(np.angle(a.loop))
    np.testing.assert_allclose((a.loop_phase_deg - wrapped + 180) % 360 - 180, 0, atol=1e-9)  # same phase mod 360
    assert a.margins is not None and a.margins.gain_scale == a.gain_scale
    assert [2 * np.pi * x.freq_hz for x in a.margins.crossovers] == pytest.approx([W_C], rel=1e-9)
    assert a.margins.phase_margin_deg == pytest.approx(30.0, abs=1e-6)


def test_closed_loop_first_harmonic_is_the_sensitivity(pid_analysis, stage):
    f, _, a = pid_analysis
    P = _stage_response(stage, 2 * np.pi * f)
    np.testing.assert_allclose(a.closed_loop["reference"].e1, a.sensitivity, rtol=1e-12)
    np.testing.assert_allclose(a.closed_loop["disturbance"].e1, -P * a.sensitivity, rtol=1e-11)


def test_clegg_integrator_harmonics_and_harmonic_loops():
    # Clegg integrator on P = 1/(s + 1): C_1 = (1/jw)(1 + j4/pi), C_n = 4/(n pi w) for odd n, L_n = C_n P(jnw)
    plant = tf_plant([1.0], [1.0, 1.0])
    f = np.array([0.2, 3.0, 40.0])
    w = 2 * np.pi * f
    a = analyze(Controller.from_block(tf([1], [1, 0], reset=0)), plant, f, harmonics=7, with_margins=False)
    assert a.gain_scale == 1.0 and a.margins is None and a.closed_loop == {}
    assert a.df is not None and a.loop is not None and a.hosidf is not None and a.harmonic_loops is not None
    np.testing.assert_allclose(a.df, (1 + 4j / np.pi) / (1j * w), rtol=1e-13)
    assert sorted(a.hosidf) == [3, 5, 7] == sorted(a.harmonic_loops)
    for n in (3, 5, 7):
        np.testing.assert_allclose(a.hosidf[n], 4 / (n * np.pi * w), rtol=1e-12)
        np.testing.assert_allclose(a.harmonic_loops[n], 4 / (n * np.pi * w) / (1j * n * w + 1), rtol=1e-12)
    np.testing.assert_allclose(a.loop, a.df / (1j * w + 1), rtol=1e-13)


def test_normalised_reset_controller_is_at_0db_at_its_w_c(stage):
    f = np.array([10.0, W_C / (2 * np.pi), 400.0])
    a = analyze(preset("cglp_pi2d"), stage, f, harmonics=3, with_margins=False)
    assert a.loop is not None and a.df is not None and a.hosidf is not None
    assert abs(a.loop[1]) == pytest.approx(1.0, rel=1e-12)
    own = analyze(preset("cglp_pi2d", normalize=False), stage, f, harmonics=3, with_margins=False)
    assert own.df is not None and own.hosidf is not None
    np.testing.assert_allclose(a.df, a.gain_scale * own.df, rtol=1e-13)  # DF and HOSIDF scale with the gain
    np.testing.assert_allclose(a.hosidf[3], a.gain_scale * own.hosidf[3], rtol=1e-13)


def test_phase_is_left_out_when_the_grid_is_not_ascending(stage):
    a = analyze(preset("pid"), stage, [100.0, 10.0, 50.0], harmonics=1, with_margins=False)
    assert a.loop_phase_deg is None and a.hosidf == {} and a.loop is not None and a.loop.shape == (3,)
