"""The eight presets of the paper from one parameter set: structure, contract, validation, compiled-system sharing."""

import numpy as np
import pytest

import resetlab
from resetlab.core.blocks import Series
from resetlab.core.describing import hosidf_w
from resetlab.core.errors import ResetLabError
from resetlab.core.presets import PARAMS, PRESETS, band_pass_factor, cglp_theta_inf, preset, structure

W = 2 * np.pi * np.logspace(-2, 4, 200)


def test_band_pass_factor_with_nothing_reset_is_one_plus_integrator():
    p = resetlab.PARAMS
    got = hosidf_w(band_pass_factor(None).compile(), W, [1])[0]
    np.testing.assert_allclose(got, 1 + p["w_i2_rad_s"].value / (1j * W), rtol=1e-12)


def test_each_band_pass_variant_resets_exactly_one_piece():
    for pid, n_reset_states in [
        ("c_iblpf", 1),
        ("c_ibhpf", 1),
        ("c_lpf", 1),
        ("c_hpf", 1),
        ("picid", 1),
        ("cglp_pi2d", 1),
        ("pid", 0),
        ("pi2d", 0),
    ]:
        assert preset(pid).system.reset_indices.size == n_reset_states, pid


def test_presets_contract():
    assert list(PRESETS) == ["pid", "pi2d", "picid", "c_iblpf", "c_ibhpf", "c_lpf", "c_hpf", "cglp_pi2d"]
    assert [PRESETS[k] for k in PRESETS] == [
        "PID",
        "PI²D",
        "PI(CI)D",
        "C(IbLPF)",
        "C(IbHPF)",
        "C(LPF)",
        "C(HPF)",
        "CgLp-PI²D",
    ]
    assert set(PARAMS) == {
        "w_c_rad_s",
        "k_p",
        "w_i_rad_s",
        "w_d_rad_s",
        "w_t_rad_s",
        "w_f_rad_s",
        "w_i2_rad_s",
        "w_b_rad_s",
        "w_r_rad_s",
        "w_f_cglp_rad_s",
        "gamma",
        "normalize",
    }
    assert PARAMS["w_i2_rad_s"].value == pytest.approx(2 * np.pi * 30)
    assert PARAMS["w_b_rad_s"].value == pytest.approx(2 * np.pi * 0.01)
    assert PARAMS["w_f_cglp_rad_s"].value == pytest.approx(10 * 942)
    for pid in PRESETS:
        c = preset(pid)
        d = c.structure_dict()
        assert c.normalize is True and d is not None and d["series"]


def test_preset_parameters_are_validated():
    with pytest.raises(ResetLabError, match="unknown parameter"):
        preset("pid", w_x=3)
    with pytest.raises(ResetLabError, match="outside"):
        preset("pid", k_p=-1)
    with pytest.raises(ResetLabError, match="unknown preset"):
        preset("lqr")


def test_presets_differing_only_in_normalisation_share_their_compiled_system():
    # ω_c and normalize set the normalisation gain only; the block diagram is compiled once for both
    a, b_ = preset("cglp_pi2d", w_c_rad_s=500.0), preset("cglp_pi2d", w_c_rad_s=900.0, normalize=False)
    assert a.system is b_.system and a.structure is b_.structure
    assert (a.w_c_rad_s, a.normalize, b_.w_c_rad_s, b_.normalize) == (500.0, True, 900.0, False)
    assert a.params["w_c_rad_s"] == 500.0 and b_.params["w_c_rad_s"] == 900.0
    # any other parameter is a different system, with the same values as a fresh compile
    c = preset("cglp_pi2d", w_c_rad_s=500.0, w_r_rad_s=1500.0)
    assert c.system is not a.system
    fresh = structure("cglp_pi2d", w_r_rad_s=1500.0).compile()
    np.testing.assert_array_equal(c.system.A, fresh.A)
    np.testing.assert_array_equal(c.system.C, fresh.C)
    assert c.system.reset == fresh.reset


def test_pi2d_is_pid_times_second_integrator():
    got = hosidf_w(preset("pi2d").system, W, [1])[0]
    ref = hosidf_w(preset("pid").system, W, [1])[0] * (1 + 2 * np.pi * 30 / (1j * W))
    np.testing.assert_allclose(got, ref, rtol=1e-12)


def test_cglp_gain_correction_keeps_high_frequency_gain_flat():
    # R·L with w_ra = w_r / sqrt(1 + Θ∞²): for w_r << w << w_f the DF gain of CgLp -> 1 (DESIGN.md)
    assert cglp_theta_inf(0.0) == pytest.approx(4 / np.pi)
    cglp_pi2d = structure("cglp_pi2d", w_r_rad_s=10.0, w_f_cglp_rad_s=1e6)
    assert isinstance(cglp_pi2d, Series)
    cglp = cglp_pi2d.blocks[0].compile()
    g = hosidf_w(cglp, np.array([1e4]), [1])[0, 0]
    assert abs(g) == pytest.approx(1.0, abs=2e-3)
    assert np.degrees(np.angle(g)) > 45  # the phase lead of the reset lag: 90° - 38.1° - the lead pole


@pytest.mark.parametrize("how", ["integrator_first", "filter_first", "reset_with_filter", "minimal_linear_branch"])
@pytest.mark.parametrize("which", [None, "iblpf", "ibhpf", "lpf", "hpf"])
def test_every_band_pass_realisation_with_its_resets_removed_is_one_plus_integrator(how, which):
    # the base-linear system (A, B, C, D without A_R) of every realisation and choice of reset piece is 1 + w_I2/s
    s = band_pass_factor(which, bandpass_realisation=how).compile()
    w2 = resetlab.PARAMS["w_i2_rad_s"].value
    jw = 1j * W
    lin = np.array([(s.C @ np.linalg.solve(x * np.eye(s.n_states) - s.A, s.B))[0, 0] + s.D[0, 0] for x in jw])
    np.testing.assert_allclose(lin, 1 + w2 / jw, rtol=1e-9)


def test_band_pass_realisations_reset_what_they_say():
    from resetlab.core.presets import BANDPASS_REALISATION_DEFAULT, BANDPASS_REALISATIONS

    assert BANDPASS_REALISATION_DEFAULT in BANDPASS_REALISATIONS
    for how in BANDPASS_REALISATIONS:
        n = {pid: preset(pid, bandpass_realisation=how).system.reset_indices.size for pid in PRESETS if "_" in pid}
        both = 2 if how == "reset_with_filter" else 1  # the integrator and its branch's filter
        assert n == {"c_iblpf": both, "c_ibhpf": both, "c_lpf": 1, "c_hpf": 1, "cglp_pi2d": 1}, how
    # the minimal non-reset branch drops the integrator the HPF's zero cancels
    full = preset("c_iblpf", bandpass_realisation="integrator_first").system.n_states
    assert preset("c_iblpf", bandpass_realisation="minimal_linear_branch").system.n_states == full - 1
    assert preset("c_ibhpf").params["bandpass_realisation"] == BANDPASS_REALISATION_DEFAULT
    with pytest.raises(ResetLabError) as exc:
        preset("c_ibhpf", bandpass_realisation="hpf_twice")
    assert exc.value.field == "params.bandpass_realisation"
    with pytest.raises(ResetLabError) as exc:
        preset("c_ibhpf", w_b_rad_s="0.1")
    assert exc.value.field == "params.w_b_rad_s"


def test_a_parameter_named_like_an_argument_is_unknown_not_a_type_error():
    for make in (preset, structure):
        with pytest.raises(ResetLabError, match="unknown parameter 'preset_id'"):
            make("pid", preset_id=1)
    with pytest.raises(ResetLabError, match="must be a number"):
        preset("pid", gamma=True)
