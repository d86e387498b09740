"""Block composition, reset placement, JSON round trip and the eight presets."""

import control
import numpy as np
import pytest

import resetlab
from resetlab.core import blocks as b
from resetlab.core.describing import hosidf_w
from resetlab.core.errors import InvalidSystemError, ResetLabError
from resetlab.core.presets import PARAMS, PRESETS, band_pass_factor, cglp_theta_inf, preset, structure

W = 2 * np.pi * np.logspace(-2, 4, 200)


def test_series_parallel_equal_python_control_composition():
    g1 = b.tf([2.0, 3.0], [1.0, 4.0, 5.0])
    g2 = b.tf([1.0], [0.01, 1.0])
    g3 = b.tf([5.0, 0.0], [1.0, 2.0])
    blk = b.series(g1, b.parallel(g2, g3), b.gain(0.7))
    ref = control.series(g1.sys, control.parallel(g2.sys, g3.sys), 0.7)
    got = hosidf_w(blk.compile(), W, [1])[0]
    np.testing.assert_allclose(got, ref(1j * W), rtol=1e-12)


def test_realisation_is_python_controls():
    """blocks realises num/den with scipy's tf2ss directly; python-control's ss(tf(...)) must give the same matrices
    (static gains without states), for every leaf of the presets and random proper transfer functions."""
    rng = np.random.default_rng(7)
    cases = {(lf.num, lf.den) for pid in PRESETS for lf in _leaves(structure(pid)) if lf.num is not None}
    for _ in range(100):
        order = int(rng.integers(0, 4))
        num = b._poly(rng.normal(size=int(rng.integers(1, order + 2))), "num")
        cases.add((tuple(num.tolist()), tuple(b._poly(rng.normal(size=order + 1), "den").tolist())))
    cases |= {((0.0,), (1.0, 2.0)), ((3.0,), (2.0,)), ((0.0,), (5.0,))}
    assert any(len(den) == 1 for _, den in cases) and len(cases) > 100
    for num, den in cases:
        ref = control.ss(control.tf(list(num), list(den)))
        n = ref.nstates
        want = (
            np.reshape(ref.A, (n, n)),
            np.reshape(ref.B, (n, 1)),
            np.reshape(ref.C, (1, n)),
            np.reshape(ref.D, (1, 1)),
        )
        for got, exp in zip(b._realise_tf(num, den), want):
            np.testing.assert_array_equal(got, exp, err_msg=f"{num}/{den}")


def _leaves(block):
    if isinstance(block, b.LTIBlock):
        yield block
    for child in getattr(block, "blocks", ()):
        yield from _leaves(child)


def test_reset_marks_land_on_the_right_states():
    blk = b.series(
        b.tf([1], [1, 1]), b.parallel(b.gain(1.0), b.tf([3], [1, 0], reset=0.2)), b.tf([1], [1, 2, 3], reset=0.0)
    )
    sys = blk.compile()
    assert sys.reset == (None, 0.2, 0.0, 0.0)
    np.testing.assert_array_equal(sys.reset_indices, [1, 2, 3])
    np.testing.assert_array_equal(np.diag(sys.reset_matrix), [1, 0.2, 0, 0])
    # a composite mark resets every state inside it
    assert b.series(b.tf([1], [1, 1]), b.tf([1], [1, 0]), reset=0.5).compile().reset == (0.5, 0.5)


def test_block_json_round_trip():
    blk = structure("cglp_pi2d")
    back = b.from_dict(blk.to_dict())
    s1, s2 = blk.compile(), back.compile()
    assert s1.reset == s2.reset
    np.testing.assert_allclose(hosidf_w(s2, W, [1, 3]), hosidf_w(s1, W, [1, 3]), rtol=1e-12)


@pytest.mark.parametrize(
    "num,den,msg",
    [
        ([1, 0, 0], [1, 1], "improper"),
        ([1], [0, 0], "den is zero"),
        ([np.nan], [1, 1], "non-finite"),
        ([], [1], "non-empty"),
    ],
)
def test_bad_transfer_functions(num, den, msg):
    with pytest.raises(InvalidSystemError, match=msg):
        b.tf(num, den)


def test_bad_state_spaces():
    with pytest.raises(InvalidSystemError, match="one entry per state"):
        b.state_space([[0]], [[1]], [[1]], [[0]], [0, 0])
    with pytest.raises(InvalidSystemError, match="gamma"):
        b.state_space([[0]], [[1]], [[1]], [[0]], [1.5])
    with pytest.raises(InvalidSystemError, match="B must be"):
        b.state_space([[0, 1], [0, 0]], [[1]], [[1, 0]], [[0]])
    with pytest.raises(InvalidSystemError, match="without states"):
        b.gain(2.0).with_reset(0.0).compile()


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
        assert c.normalize is True and c.structure_dict()["series"]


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
    cglp = structure("cglp_pi2d", w_r_rad_s=10.0, w_f_cglp_rad_s=1e6).blocks[0].compile()
    g = hosidf_w(cglp, np.array([1e4]), [1])[0, 0]
    assert abs(g) == pytest.approx(1.0, abs=2e-3)
    assert np.degrees(np.angle(g)) > 45  # the phase lead of the reset lag: 90° - 38.1° - the lead pole
