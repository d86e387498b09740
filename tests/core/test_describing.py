"""DF/HOSIDF: analytic Clegg values, the literal transcription, 50-digit arithmetic, errors, linear tails, caches."""

from typing import Any

import numpy as np
import pytest
from numerics import mp_hosidf, rel_norm_err, whole_system

import resetlab
from resetlab.core import describing, spectral
from resetlab.core.blocks import ResetStateSpace, Series, series, state_space, tf
from resetlab.core.errors import InvalidFrequencyError, ResetLabError, SingularResetError, UnstableModeError
from resetlab.core.presets import PRESETS, preset, structure

W_GRID = 2 * np.pi * np.logspace(-1, 4, 120)


def test_clegg_df_and_harmonics_are_analytic():
    ci = tf([1], [1, 0], reset=0).compile()
    f = np.array([0.3, 5.0, 150.0, 4000.0])
    w = 2 * np.pi * f
    df = describing.hosidf(ci, f, 1)
    # DF = (1/jw)(1 + j 4/pi): gain 1.6190/w, phase -38.146 deg (DESIGN.md)
    np.testing.assert_allclose(np.abs(df) * w, np.sqrt(1 + 16 / np.pi**2), rtol=1e-13)
    assert abs(np.sqrt(1 + 16 / np.pi**2) - 1.6190) < 5e-5
    np.testing.assert_allclose(np.degrees(np.angle(df)), -38.146, atol=5e-4)
    for n in (3, 5, 9, 99):
        h = describing.hosidf(ci, f, n)
        np.testing.assert_allclose(h, 4 / (n * np.pi * w), rtol=1e-12)  # 4/(n pi w) at 0 deg
    for n in (2, 4, 98):
        assert np.all(describing.hosidf(ci, f, n) == 0)


@pytest.mark.parametrize("pid", list(PRESETS))
def test_presets_match_per_frequency_transcription(pid):
    sys = preset(pid).system
    orders = [1, 3, 5, 9, 99]
    fast = describing.hosidf_w(sys, W_GRID, orders)
    for i, n in enumerate(orders):
        ref = describing.hosidf_reference(sys, W_GRID, n)
        if np.max(np.abs(ref)) < 1e-12 * np.max(np.abs(fast[0])):  # linear: harmonics are rounding noise
            assert np.all(fast[i] == 0) if n > 1 else False
            continue
        assert rel_norm_err(fast[i], ref) < 1e-9, (pid, n)


def _random_reset_system(rng, n, n_reset, repeated=False):
    A = np.tril(rng.standard_normal((n, n)) * 50)
    d = -np.abs(rng.uniform(5, 500, n))
    if repeated:  # a Jordan-type cluster: repeated poles coupled in series
        d[1] = d[0]
        d[2] = 0.0
        d[3] = 0.0
    np.fill_diagonal(A, d)
    B = rng.standard_normal((n, 1))
    C = rng.standard_normal((1, n))
    reset: list[float | None] = [None] * n
    for i in rng.choice(n, n_reset, replace=False):
        reset[i] = float(rng.uniform(0, 0.8))
    return state_space(A, B, C, [[0.3]], reset)


@pytest.mark.parametrize("seed", range(6))
def test_random_systems_match_transcription(seed):
    rng = np.random.default_rng(seed)
    sys = _random_reset_system(rng, 6, 1 + seed % 3, repeated=seed % 2 == 1)
    for n in (1, 3, 7):
        ref = describing.hosidf_reference(sys, W_GRID, n)
        assert rel_norm_err(describing.hosidf_w(sys, W_GRID, [n])[0], ref) < 1e-9


@pytest.mark.parametrize(
    "pid,f_hz,n",
    [("c_lpf", 1000.0, 3), ("c_iblpf", 1e4, 3), ("cglp_pi2d", 0.1, 3), ("picid", 10.0, 1), ("c_hpf", 30.0, 5)],
)
def test_against_50_digit_arithmetic_pointwise(pid, f_hz, n):
    # pinned on the integrator-first band-pass realisation: filter-first C(IbLPF)'s 3rd harmonic at 10 kHz is ~1e-14
    sys = preset(pid, bandpass_realisation="integrator_first").system
    exact = mp_hosidf(sys, 2 * np.pi * f_hz, n)
    got = describing.hosidf(sys, [f_hz], n)[0]
    assert abs(got - exact) <= 1e-10 * abs(exact)


def test_linear_controller_equals_python_control_frequency_response():
    import control

    p = preset("pi2d").params
    s = control.tf("s")
    ref = (
        p["k_p"]
        * (1 + p["w_i_rad_s"] / s)
        * (s / p["w_d_rad_s"] + 1)
        / (s / p["w_t_rad_s"] + 1)
        / (s / p["w_f_rad_s"] + 1)
        * (1 + p["w_i2_rad_s"] / s)
    )
    expected = ref(1j * W_GRID)
    got = describing.hosidf_w(preset("pi2d").system, W_GRID, [1])[0]
    np.testing.assert_allclose(got, expected, rtol=1e-12)


def test_even_orders_are_exactly_zero_and_shapes():
    sys = preset("picid").system
    out = resetlab.hosidf(sys, [1.0, 2.0], [1, 2, 3, 4])
    assert out.shape == (4, 2)
    assert np.all(out[[1, 3]] == 0) and np.all(out[[0, 2]] != 0)


@pytest.mark.parametrize("bad", [[0.0], [-1.0], [np.nan], [np.inf], [1.0, -2.0]])
def test_bad_frequencies_raise_typed_error(bad):
    with pytest.raises(InvalidFrequencyError, match="positive and finite"):
        resetlab.hosidf(preset("picid"), bad, 1)


def test_order_limits():
    bad_orders: tuple[Any, ...] = (0, 100, 1.5)  # 1.5: the wrong type on purpose
    for n in bad_orders:
        with pytest.raises(ResetLabError):
            resetlab.hosidf(preset("picid"), [1.0], n)


def test_unstable_mode_is_refused():
    unstable = series(tf([1], [1, -3.0]), tf([1], [1, 0], reset=0)).compile()
    with pytest.raises(UnstableModeError, match="positive real part"):
        describing.hosidf(unstable, [1.0], 1)


def test_singular_delta_r_names_the_frequency():
    # an undamped oscillator x'' = -w0^2 x with only its first state reset (gamma = 0.5):
    # det Delta_R = (1 + gamma)(1 + cos(pi w0 / w)) vanishes at w = w0/3
    w0 = 2 * np.pi * 30.0
    sys = state_space([[0, w0], [-w0, 0]], [[1], [0]], [[1, 0]], [[0]], [0.5, None])
    f_sing = w0 / 3 / (2 * np.pi)
    with pytest.raises(SingularResetError) as info:
        describing.hosidf(sys, [1.0, f_sing, 50.0], 1)
    assert info.value.freq_hz == pytest.approx(10.0)
    assert "10 Hz" in str(info.value)
    # away from it the DF is defined and matches the transcription
    f_ok = np.array([7.0, 13.0, 55.0])
    np.testing.assert_allclose(
        describing.hosidf(sys, f_ok, 1), describing.hosidf_reference(sys, 2 * np.pi * f_ok, 1), rtol=1e-9
    )


def test_output_gain_scales_every_harmonic():
    sys = preset("cglp_pi2d").system
    scaled = sys.scaled(2.5)
    b = describing.hosidf_w(scaled, W_GRID, [1, 3, 5])
    # the scaled system reuses sys's decomposition; the same matrices built afresh are evaluated on their own
    assert scaled not in describing._DECOMPOSITION_OF
    fresh = state_space(scaled.A, scaled.B, scaled.C, scaled.D, scaled.reset)
    np.testing.assert_allclose(b, describing.hosidf_w(fresh, W_GRID, [1, 3, 5]), rtol=1e-12)
    for i, n in enumerate([1, 3, 5]):
        assert rel_norm_err(b[i], 2.5 * describing.hosidf_reference(sys, W_GRID, n)) <= 1e-9


def test_equal_systems_share_decomposition_and_responses():
    # two compiles of one design are equal systems (presets compile a design once: compile its structure twice)
    a, b = structure("c_ibhpf").compile(), structure("c_ibhpf").compile()
    w = W_GRID[::7]
    first = describing.hosidf_w(a, w, [1, 3])
    again = describing.hosidf_w(b, w, [1, 3])
    assert again is not first and again.flags.writeable  # callers get their own array
    np.testing.assert_array_equal(again, first)
    # equal matrices (no structure: evaluated whole) share one decomposition, and the shared answer is the
    # uncached one: the decomposition evaluated directly
    ra, rb = (state_space(s.A, s.B, s.C, s.D, s.reset) for s in (a, b))
    describing._RESPONSES_BY_CONTENT.clear()  # (the responses are cached by content: a's are there)
    assert describing.decomposition(ra) is describing.decomposition(rb)
    describing.hosidf_w(ra, w, [1, 3])
    np.testing.assert_array_equal(describing.hosidf_w(rb, w, [1, 3]), _decomposed(rb).evaluate(w, np.array([1, 3])))


@pytest.mark.parametrize("pid", list(PRESETS))
def test_linear_tail_is_evaluated_apart_and_agrees(pid, monkeypatch):
    # every preset is series(head, linear tail): G_n = G_n,head(w) T(jnw). Only the head is decomposed
    # (CgLp-PI²D: 1 state of 6), and the result is the whole system's.
    rng = np.random.default_rng(7)
    params = {
        "w_r_rad_s": 1317 * 10 ** rng.uniform(-0.5, 0.5),
        "w_i_rad_s": 94 * 10 ** rng.uniform(-0.5, 0.5),
        "w_b_rad_s": 10 ** rng.uniform(-1, 2),
    }
    c = preset(pid, **params)
    assert c.structure is not None
    head, tail = c.structure.split_linear_tail
    assert tail and (head is None) == c.system.is_linear
    built: list[int] = []
    real_build = describing.decompose

    def counting_build(s):
        built.append(s.n_states)
        return real_build(s)

    monkeypatch.setattr(describing, "decompose", counting_build)
    describing.clear_caches()
    orders = [1, 3, 5, 9]
    got = describing.hosidf_w(c.system, W_GRID, orders)
    assert built == ([] if head is None else [head.compile().n_states]) and max(built, default=0) < c.system.n_states
    whole = describing.hosidf_w(whole_system(c.system), W_GRID, orders)
    for i, n in enumerate(orders):
        if c.system.is_linear and n > 1:
            assert np.all(got[i] == 0)
        else:
            assert rel_norm_err(got[i], whole[i]) < 1e-12, (pid, n)


def test_linear_tail_of_a_custom_diagram():
    # a linear pre-filter stays in the head (the reset trigger is e, the head's input); the tail holds a parallel
    # block and a state-space leaf
    from resetlab.core.blocks import parallel, ss_block

    lead = tf([1 / 50, 1], [1 / 500, 1])
    reset = tf([1], [1 / 80, 1], reset=0.2)
    tail = parallel(tf([3.0], [1.0]), tf([200.0], [1, 0]))
    leaf = ss_block([[-300.0, 0], [1, -40]], [[1], [0]], [[0, 12000.0]], [[0]])
    block = series(lead, reset, tail, leaf)
    head, rest = block.split_linear_tail
    assert isinstance(head, Series) and head.blocks == (lead, reset) and rest == (tail, leaf)
    sys = block.compile()
    w = 2 * np.pi * np.logspace(-1, 3.5, 80)
    got = describing.hosidf_w(sys, w, [1, 3, 5])
    for i, n in enumerate((1, 3, 5)):
        assert rel_norm_err(got[i], describing.hosidf_reference(sys, w, n)) < 1e-9, n
    # a reset mark on a series makes it one factor: nothing after its last block is split off
    marked = series(lead, tf([1], [1 / 80, 1]), reset=0.0)
    assert series(marked, tail).split_linear_tail == (marked, (tail,))


def test_unstable_mode_in_a_linear_tail_is_refused_too():
    unstable = series(tf([1], [1, 0], reset=0), tf([1], [1, -3.0])).compile()
    assert unstable.structure is not None and unstable.structure.split_linear_tail[1]
    with pytest.raises(UnstableModeError, match="positive real part"):
        describing.hosidf(unstable, [1.0], 1)


def test_pole_of_a_linear_tail_on_the_frequency_names_it():
    w0 = 2 * np.pi * 40.0
    sys = series(tf([1], [1, 0], reset=0), tf([w0**2], [1, 0, w0**2])).compile()
    with pytest.raises(SingularResetError) as info:
        describing.hosidf_w(sys, np.array([w0 / 3, w0]), [3])  # the 3rd harmonic of w0/3 is on the pole
    assert info.value.freq_hz == pytest.approx(40.0)


def _decomposed(sys: ResetStateSpace) -> spectral.Decomposition:
    dec = spectral.decompose(sys)
    assert dec is not None  # well-conditioned
    return dec


def _counting_decompose(monkeypatch):
    """Count the decompositions built (describing looks decompose up at call time)."""
    built: list[ResetStateSpace] = []
    real = describing.decompose

    def counting(s):
        built.append(s)
        return real(s)

    monkeypatch.setattr(describing, "decompose", counting)
    describing.clear_caches()
    return built


def test_decomposition_is_built_once_per_system_and_not_shared_between_systems(monkeypatch):
    built = _counting_decompose(monkeypatch)
    rng = np.random.default_rng(11)
    a = _random_reset_system(rng, 5, 2)
    first = describing.hosidf_w(a, W_GRID[:40], [1, 3])
    describing.hosidf_w(a, W_GRID[40:], [1, 3, 5])  # another grid: not a cached response, the same decomposition
    assert built == [a]
    # the per-system cache survives the content cache: still built once
    describing._DECOMPOSITIONS_BY_CONTENT.clear()
    np.testing.assert_array_equal(
        describing.hosidf_w(a, W_GRID[:40] * 1.5, [1]), describing.hosidf_w(a, W_GRID[:40] * 1.5, [1])
    )
    assert built == [a]
    # a different system gets its own decomposition, and its own answers
    b = state_space(a.A, a.B, a.C, a.D, [None if g is None else g / 2 for g in a.reset])
    other = describing.hosidf_w(b, W_GRID[:40], [1, 3])
    assert built == [a, b] and describing.decomposition(a) is not describing.decomposition(b)
    assert not np.allclose(other[1], first[1])
    for i, n in enumerate((1, 3)):
        assert rel_norm_err(other[i], describing.hosidf_reference(b, W_GRID[:40], n)) < 1e-9


def test_caches_are_dropped_with_the_system():
    import gc
    import weakref

    sys = _random_reset_system(np.random.default_rng(12), 4, 1)
    describing.hosidf_w(sys, W_GRID, [1, 3])
    assert sys in describing._DECOMPOSITION_OF and sys in describing._SPLIT_OF
    ref = weakref.ref(sys)
    del sys
    gc.collect()
    assert ref() is None  # nothing cached refers back to the system


def test_linear_tail_split_is_found_once():
    sys = structure("cglp_pi2d", w_r_rad_s=1234.5).compile()
    split = describing.linear_tail_split(sys)
    assert split is not None and describing.linear_tail_split(sys) is split
    head, tail = split
    assert head is not None and head.n_states == 1 and len(tail) > 0
    assert describing.linear_tail_split(whole_system(sys)) is None  # no block diagram: evaluated whole
