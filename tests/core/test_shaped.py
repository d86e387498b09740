"""Shaped reset (the states jump where e_s = C_s e crosses zero) and time regularisation (no reset within Δ of the
previous one): the describing functions against an exact simulation, the sampled kernel's reset instants and
hold-off, the closed loop, and the refusals of unusable trigger filters."""

import control
import numpy as np
import pytest
import scipy.linalg as sla

import resetlab as rl
from resetlab.core import closedloop, describing, shaped
from resetlab.core.discrete import (
    DiscretePlant,
    LoopState,
    Signals,
    discretise_controller,
    hold_samples,
    pad_controllers,
    run_bank,
)
from resetlab.core.errors import InvalidSystemError, ResetLabError, SingularResetError
from resetlab.core.trigger import make_trigger

W = 2 * np.pi
LEAD = rl.tf([1 / (W * 20), 1], [1 / (W * 200), 1])  # +55° at 63 Hz
LAG = rl.tf([1], [1 / (W * 30), 1])  # -45° at 30 Hz
BLOCKS = {
    "clegg": rl.tf([1], [1, 0], reset=0.0),
    "fore_partial": rl.tf([1], [1 / (W * 50), 1], reset=0.3),
    "two_state": rl.tf([(W * 100) ** 2], [1, W * 100, (W * 100) ** 2], reset=0.0),
}


def exact_harmonics(sys, freq_hz, orders, periods=400, samples=2**14):
    """G_n from the FFT of an exact open-loop response to e = sin(wt) with the resets at the zero crossings of e_s,
    w t_k = -angle C_s(jw) + k pi: [x; sin; cos] propagated by matrix exponentials between the known reset instants
    (no time step, no root finding), ``periods`` periods to the periodic orbit, then one period sampled at the
    midpoints of ``samples`` intervals (the resets fall on interval boundaries)."""
    w = W * freq_hz
    A, B, C, D, AR = sys.A, sys.B[:, 0], sys.C[0], sys.D[0, 0], sys.reset_matrix
    n = A.shape[0]
    phi = float(np.angle(sys.trigger.freqresp(np.array(1j * w)))) if sys.trigger is not None else 0.0
    M = np.zeros((n + 2, n + 2))
    M[:n, :n], M[:n, n], M[n, n + 1], M[n + 1, n] = A, B, w, -w
    t0 = -phi / w
    z = np.concatenate([np.zeros(n), [np.sin(w * t0), np.cos(w * t0)]])
    R = np.eye(n + 2)
    R[:n, :n] = AR
    half = sla.expm(M * np.pi / w)
    for _ in range(2 * periods):
        z = R @ (half @ z)
    dt = 2 * np.pi / w / samples
    step, mid = sla.expm(M * dt), sla.expm(M * dt / 2)
    u = np.empty(samples)
    t = t0 + (np.arange(samples) + 0.5) * dt
    zz = mid @ z
    for m in range(samples):
        if m == samples // 2:  # the reset at t_0 + pi/w, where the previous half step ended
            zz = mid @ (R @ zz)
        u[m] = C @ zz[:n] + D * zz[n]
        zz = mid @ zz if m + 1 == samples // 2 else step @ zz
    return np.array([2j * np.mean(u * np.exp(-1j * k * w * t)) for k in orders])


@pytest.mark.parametrize("trigger", [LEAD, LAG], ids=["lead", "lag"])
@pytest.mark.parametrize("block", list(BLOCKS.values()), ids=list(BLOCKS))
def test_shaped_hosidf_matches_the_exact_simulation(block, trigger):
    c = rl.blocks(block, reset_trigger=trigger)
    orders = [1, 3, 5, 7]
    for f in (5.0, 40.0, 300.0):
        exact = exact_harmonics(c.system, f, orders)
        G = rl.hosidf(c, [f], orders)[:, 0]
        assert np.max(np.abs(G - exact) / np.abs(exact)) <= 1e-4, f  # measured: <= 1.1e-6
        # the trigger moved the reset: the untriggered DF is another number
        assert abs(rl.hosidf(rl.blocks(block), [f], 1)[0] - G[0]) > 1e-3 * abs(G[0])


@pytest.mark.parametrize("preset_id", ["picid", "cglp_pi2d", "c_ibhpf", "c_iblpf", "pi2d"])
def test_untriggered_path_is_todays(preset_id):
    c = rl.preset(preset_id)
    assert c.system.trigger is None and len(c.system.content_key) == 6
    assert c.system.with_trigger(None) is c.system
    assert "reset_trigger" not in c.system.to_dict()
    f = np.logspace(0, 3, 64)
    orders = np.array([1, 3, 5, 7])
    # a raw state space (no block diagram): the whole controller through its decomposition, as without triggers
    raw = rl.state_space(c.system.A, c.system.B, c.system.C, c.system.D, c.system.reset)
    dec = describing.decomposition(raw.system)
    assert dec is not None
    describing.clear_caches()
    np.testing.assert_array_equal(rl.hosidf(raw, f, orders), dec.evaluate(W * f, orders))


@pytest.mark.parametrize("preset_id", ["picid", "cglp_pi2d", "c_ibhpf", "c_lpf"])
def test_a_zero_phase_trigger_is_the_untriggered_reset(preset_id):
    f = np.logspace(0, 3, 80)
    orders = [1, 3, 5, 9]
    plain = rl.hosidf(rl.preset(preset_id), f, orders)
    gained = rl.hosidf(rl.preset(preset_id, reset_trigger=rl.tf([2.0], [1.0])), f, orders)
    assert np.max(np.abs(gained - plain) / np.maximum(np.abs(plain), 1e-300)) <= 1e-12


def test_fast_literal_and_reference_forms_agree():
    c = rl.preset("picid", reset_trigger=LEAD)
    f = np.logspace(0, 3, 25)
    w = W * f
    orders = np.array([1, 3, 5])
    fast = rl.hosidf(c, f, orders)
    literal = shaped.hosidf_direct_shaped(c.system, w, orders)
    for i, n in enumerate(orders):
        ref = shaped.hosidf_reference_shaped(c.system, w, int(n))
        assert np.max(np.abs(fast[i] - ref) / np.abs(ref)) <= 1e-9
        assert np.max(np.abs(literal[i] - ref) / np.abs(ref)) <= 1e-9


def test_the_linear_tail_split_keeps_the_trigger_on_the_head():
    head = rl.tf([1], [1 / (W * 50), 1], reset=0.0)
    tail = rl.tf([1 / (W * 100), 1], [1 / (W * 1000), 1])
    c = rl.blocks(rl.series(head, tail), reset_trigger=LAG)
    split = describing.linear_tail_split(c.system)
    assert split is not None and split[0] is not None and split[0].trigger is c.system.trigger
    f = np.logspace(0, 3, 30)
    whole = shaped.hosidf_direct_shaped(c.system, W * f, np.array([1, 3, 5]))
    assert np.max(np.abs(rl.hosidf(c, f, [1, 3, 5]) - whole) / np.abs(whole)) <= 1e-9


def test_a_trigger_zero_on_the_axis_is_a_singular_frequency():
    notch = rl.tf([1, 0, (W * 50) ** 2], [1, W * 20, (W * 50) ** 2])  # C_s(j 2π 50) = 0: e_s vanishes there
    c = rl.preset("picid", reset_trigger=notch)
    with pytest.raises(SingularResetError) as err:
        rl.hosidf(c, [10.0, 50.0], 1)
    assert err.value.freq_hz == pytest.approx(50.0)


def test_trigger_filters_refused_or_accepted():
    for bad, why in [
        (([1, 0], [1]), "proper"),
        (([1.0], [1.0, 0.0]), "stable"),
        (([1.0], [1.0, -5.0]), "stable"),
        (([0.0], [1.0, 1.0]), "zero"),
        (rl.tf([1], [1, 1], reset=0.0), "linear"),
        (rl.ss_block([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), "transfer function"),
        (control.tf([1], [1, 1], 0.001), "continuous"),
        ("lead", "transfer function"),
    ]:
        with pytest.raises(InvalidSystemError, match=why) as err:
            rl.preset("picid", reset_trigger=bad)
        assert err.value.field == "reset_trigger"
    keys = [
        t.key if t is not None else None
        for t in (
            make_trigger(control.tf([2, 4], [2, 20])),
            make_trigger(([1, 2], [1, 10])),
            make_trigger({"num": [1, 2], "den": [1, 10]}),
        )
    ]
    assert keys == [("trigger", (1.0, 2.0), (1.0, 10.0))] * 3
    # a common factor cancels: the realisation is minimal
    minimal = make_trigger(([1, 3, 2], [1, 11, 10]))
    assert minimal is not None and minimal.n_states == 1


def test_the_trigger_is_part_of_the_system():
    plain, lead = rl.preset("picid"), rl.preset("picid", reset_trigger=LEAD)
    assert plain.system.content_key != lead.system.content_key
    assert lead.system.to_dict()["reset_trigger"] == {"num": list(lead.trigger.num), "den": list(lead.trigger.den)}
    k = lead.system.scaled(3.0)
    assert k.trigger is lead.system.trigger
    np.testing.assert_allclose(rl.hosidf(k, [20.0], 3), 3 * rl.hosidf(lead, [20.0], 3), rtol=1e-14)
    for make in (
        lambda t: rl.state_space([[0.0]], [[1.0]], [[1.0]], [[0.0]], [0.0], reset_trigger=t),
        lambda t: rl.blocks(rl.tf([1], [1, 0], reset=0.0), reset_trigger=t),
    ):
        assert make(LEAD).system.trigger.key == lead.trigger.key


# --------------------------------------------------------------------------------------------
# The sampled controller

FS = 10_000.0


def _open_loop(dcs, e):
    """The kernel with a plant that outputs nothing: the controllers see e itself; (u, reset flags)."""
    dp = DiscretePlant(np.zeros((1, 1)), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), 0.0, 0, 0.0)
    bank = pad_controllers(dcs)
    J, N = len(dcs), e.size
    ref = np.tile(e, (J, 1))
    zeros = np.zeros_like(ref)
    flags = np.zeros((J, N))
    sig = Signals(np.arange(J, dtype=np.int64), ref, zeros, zeros, np.full(J, 1e9))
    _, _, u, stats, _ = run_bank(
        bank, dp, sig, 0.0, 0, True, carry=LoopState.zeros(J, bank.Ad.shape[1], dp), reset_at=flags
    )
    return u, flags, stats


def test_the_kernel_resets_where_the_shaped_signal_crosses_zero():
    c = rl.blocks(BLOCKS["clegg"], reset_trigger=LEAD)
    f = 10.0
    k = np.arange(int(0.5 * FS))
    e = np.sin(W * f * k / FS)
    _, flags, stats = _open_loop([discretise_controller(c.system, FS)], e)
    at = np.flatnonzero(flags[0])
    assert stats[0, 2] == at.size
    phi = float(np.angle(c.trigger.freqresp(np.array(1j * W * f))))
    assert phi == pytest.approx(np.deg2rad(23.0), abs=np.deg2rad(1.0))  # a real shift: ~65 samples at 10 Hz
    late = at[at > 0.1 * FS]  # the trigger filter's own transient (0.8 ms) long gone
    crossings = (np.arange(1, 20) * np.pi - phi) / (W * f) * FS  # -phi_s + k pi, in samples
    nearest = crossings[np.argmin(np.abs(crossings[None, :] - late[:, None]), axis=1)]
    assert late.size == 8 and np.all(np.abs(late - nearest) <= 1.0)
    # untriggered: at the zero crossings of e itself
    _, flags0, _ = _open_loop([discretise_controller(rl.blocks(BLOCKS["clegg"]).system, FS)], e)
    at0 = np.flatnonzero(flags0[0])
    assert np.all(np.abs(at0[at0 > 0.1 * FS] - np.round(at0[at0 > 0.1 * FS] / 500) * 500) <= 1)


def test_min_reset_interval_suppresses_resets_closer_than_it():
    c = rl.blocks(BLOCKS["clegg"])
    k = np.arange(int(0.2 * FS))
    e = np.sin(W * 10 * k / FS) + 0.05 * np.sin(W * 1000 * k / FS + 0.3)  # chatter near each zero crossing
    delta = 2e-3
    hold = hold_samples(delta, FS)
    assert hold == 20
    dcs = [discretise_controller(c.system, FS), discretise_controller(c.system, FS, delta)]
    _, flags, stats = _open_loop(dcs, e)
    free, held = np.flatnonzero(flags[0]), np.flatnonzero(flags[1])
    assert free.size == stats[0, 2] and held.size == stats[1, 2]
    assert np.diff(free).min() < hold  # the chatter resets within Δ ...
    assert np.diff(held).min() >= hold  # ... the hold-off does not
    # the rule replayed: a sign change resets if at least `hold` samples passed since the last reset
    sign_changes = np.flatnonzero((e[1:] * e[:-1] < 0) | ((e[1:] == 0) & (e[:-1] != 0))) + 1
    expect: list[int] = []
    last = -(10**9)
    for s in sign_changes.tolist():
        if s - last >= hold:
            expect.append(s)
            last = s
    np.testing.assert_array_equal(held, expect)
    assert free.size == sign_changes.size and held.size < free.size


def test_untriggered_without_interval_is_bit_identical_to_a_zero_interval():
    stage = rl.stage_plant()
    c = rl.preset("cglp_pi2d")
    sc = rl.Scenario("noise", rms=1.0, duration_s=0.2, seed=4)
    a = rl.simulate([c], stage, sc, max_points=None)[0]
    b = rl.simulate([c], stage, sc, max_points=None, min_reset_interval_s=0.0)[0]
    np.testing.assert_array_equal(a.e, b.e)
    h = rl.simulate([c], stage, sc, max_points=None, min_reset_interval_s=5e-3)[0]
    assert h.metrics["resets"] < a.metrics["resets"]
    with pytest.raises(ResetLabError) as err:
        rl.simulate([c], stage, sc, min_reset_interval_s=2.0)
    assert err.value.field == "min_reset_interval_s"


def test_triggered_simulation_counts_the_shifted_resets():
    stage = rl.stage_plant()
    sc = rl.Scenario("sine", freq_hz=20.0, duration_s=0.5)
    plain, lowpass = rl.simulate(
        [
            rl.preset("picid"),
            rl.preset("picid", reset_trigger=rl.tf([(W * 15) ** 2], [1, 1.4 * W * 15, (W * 15) ** 2])),
        ],
        stage,
        sc,
        settle_s=0.3,
    )
    # the low-pass trigger filters the harmonics out of e_s: two resets per period, 8 in the 4 periods of the window
    # (measured without: 40, ten per period)
    assert plain.metrics["resets_in_window"] >= 32
    assert lowpass.metrics["resets_in_window"] == 8


# --------------------------------------------------------------------------------------------
# The closed loop


def test_picid_at_10_hz_a_trigger_makes_the_prediction_hold():
    stage = rl.stage_plant()
    lead = rl.tf([1 / (W * 3), 1], [1 / (W * 300), 1])
    lowpass = rl.tf([(W * 15) ** 2], [1, 1.4 * W * 15, (W * 15) ** 2])
    plain, led, low = closedloop.check_many(
        [rl.preset("picid"), rl.preset("picid", reset_trigger=lead), rl.preset("picid", reset_trigger=lowpass)],
        stage,
        [10.0],
    )
    # measured: 5.98 dB and 14 resets per period without, 0.86 dB with the lead; 0.63 dB and 2 resets with the
    # low-pass
    assert plain[0].deviation_db > 5.0 and plain[0].resets_per_period == pytest.approx(14.0)
    assert abs(led[0].deviation_db) < 1.5
    assert abs(low[0].deviation_db) < 1.0 and low[0].resets_per_period == pytest.approx(2.0)
    assert low[0].resets_as_assumed and not plain[0].resets_as_assumed
    pred = closedloop.closed_loop(rl.preset("picid", reset_trigger=lowpass), stage, [10.0])
    assert pred.resets_per_period[0] == 2  # the zero crossings of the predicted e_s, not e
    assert closedloop.closed_loop(rl.preset("picid"), stage, [10.0]).resets_per_period[0] > 2


def test_stability_with_a_gain_trigger_is_the_untriggered_test():
    stage = rl.stage_plant()
    c = rl.preset("picid", reset_trigger=rl.tf([2.0], [1.0]))
    cert, plain = rl.h_beta(c, stage), rl.h_beta(rl.preset("picid"), stage)
    assert cert.verdict == plain.verdict and cert.base_linear_stable == plain.base_linear_stable
    assert "e_s = C_s e" in cert.assumptions[0]


@pytest.mark.parametrize("preset_id", ["c_ibhpf", "cglp_pi2d"])
def test_a_unit_trigger_runs_the_triggered_path_to_the_same_digits(preset_id):
    # e_s = 1·e + 0·x is e exactly: the kernel's and the hidden-state replay's triggered path decide as e does
    sc = rl.Scenario("sine", freq_hz=5.0, duration_s=0.3)
    plain, unit = rl.simulate(
        [rl.preset(preset_id), rl.preset(preset_id, reset_trigger=rl.tf([1.0], [1.0]))], scenario=sc, max_points=None
    )
    assert discretise_controller(rl.preset(preset_id, reset_trigger=rl.tf([1.0], [1.0])).system, FS).Ct is not None
    np.testing.assert_array_equal(plain.e, unit.e)
    np.testing.assert_array_equal(plain.u, unit.u)
    assert plain.metrics == unit.metrics and plain.metrics["resets"] > 0


def test_trigger_states_count_as_controller_states():
    from resetlab.core import cost

    lowpass = rl.tf([(W * 15) ** 2], [1, 1.4 * W * 15, (W * 15) ** 2])
    plain, shaped_c = rl.preset("picid"), rl.preset("picid", reset_trigger=lowpass)
    assert cost.controller_states(plain.system) == plain.system.n_states
    assert cost.controller_states(shaped_c.system) == plain.system.n_states + 2 == shaped_c.system.n_states + 2
    assert cost.trigger_states(shaped_c.system) == 2 and cost.trigger_states(plain.system) == 0
