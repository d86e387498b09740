"""The sampled loop's periodic steady state under a unit sine: many controllers × frequencies per kernel call.

Each (controller, frequency) pair is a lane of the compiled kernel (:func:`resetlab.core.discrete.run_bank`, the
loop of ``/api/simulate``: 10 kHz, Tustin, exact ZOH with the fractional delay). The lanes run in chunks, the loop
state carried across chunks, until two consecutive discrete periods of the error agree:

    max_k |e_k - e_{k-N0}|  <=  tol · max_k |e_k|      over the last N0 samples,

or, since a sampled reset loop often settles on an orbit that repeats only every m periods (the sample at which e
changes sign cycles: e.g. CgLp-PI²D at 100 Hz repeats every 5 periods), the same test with N0 replaced by m·N0 for
m = 1 … MAX_ORBIT (while m·N0 ≤ max(N0, MAX_ORBIT_SAMPLES)). The last m·N0 samples then give the error peak, the
harmonics (FFT over m·P0 periods) and the resets per period.

The discrete period: a sine whose period is not a whole number of samples never repeats exactly in the sampled loop,
so the lane runs at the nearest frequency f' = P0·fs/N0 (N0 samples hold exactly P0 periods; |f' − f| ≤ 1e-5 f,
reported as ``sim_freq_hz``) for which the samples fall on at least ``min_phases`` distinct phases of the period —
as dense as a long run at f would sample it. The sine is written sin(2π P0 (k mod N0) / N0): exactly periodic.

Reset lanes at a frequency whose period is not a whole number of samples run at f itself instead: snapping locks a
reset loop onto one reset-sample pattern (CgLp-PI²D at 203 Hz: 0.13 dB below a long run at f), while at f the
pattern drifts and the orbit is only quasi-periodic. Their test compares E_1 (projected with the exact phase) over
DRIFT_WINDOWS consecutive windows of whole discrete periods (≥ DRIFT_WINDOW samples) to DRIFT_TOL, and the windows'
peaks to DRIFT_TOL / 3; the peak is taken over all of them.

The settling cap: a lane that has not converged after its controller's cap plus the periods compared stops there
and says so (``converged`` False, the smallest ``residual``; its numbers come from the longest window compared); a
lane whose output runs away stops as unstable. The cap (:func:`settle_cap_s`) is SETTLE_TAUS time constants of the
slowest decaying mode of the closed base-linear loop, within [MAX_SETTLE_S, MAX_SETTLE_LONG_S]: the band-pass family
(paper eq. 10: ω_b = 2π·0.01 rad/s) carries modes at −ω_b that the linear loop hides (their residues are ~1e-8) but
its resets excite (C(IbHPF) at 1 Hz: a mode of period ~3 s and time constant ~30 s that no linear analysis shows).
Past MAX_SETTLE_S all lanes together run at most LONG_BUDGET kernel operations (a lane-sample costs about
(controller states)² + (plant states)² + 16 multiply-adds); then every lane still running stops, not converged: a
call costs at most its lanes' MAX_SETTLE_S runs plus that.

A mode of time constant τ that changes the error by δ over one window still holds about δ·τ/T_w of it: the
window tests pass long before such a mode has decayed (C(IbHPF)'s 1 Hz lane passes the drift test at 55 s, its
peak 0.5 dB above a 470 s run). So a lane of a controller whose cap exceeds MAX_SETTLE_S (τ = cap/SETTLE_TAUS)
must also pass the lag test: its peak agrees to LAG_TOL with its peak at least LAG_TAUS·τ earlier (a remaining
decay of δ then holds at most δ·e^{-1/4}/(1 − e^{-1/4}) ≈ 3.5 δ), or find its orbit by extrapolation:

Such a lane first runs at a frequency whose period is a whole number n of samples (fs/n, the nearest), so that
its loop state after each step of whole periods (≥ RRE_WINDOW samples) is one map applied again: affine while the
samples at which e changes sign stay the same. From RRE_STATES consecutive states, reduced rank extrapolation
(:func:`_extrapolate`) gives the map's fixed point; where it lies no farther than RRE_MAX_JUMP the lane jumps
there, and once the extrapolation changes the step's error peak and RMS by at most RRE_TOL the orbit is found:
C(IbHPF) at 1 Hz in 16 s instead of about 100. A reset lane at a frequency the samples do not repeat then goes on
at f itself with the input's phase continued (a linear lane is there already), and takes the window tests there;
one that jumped also takes the lag test again at f, where the drifting reset pattern moves its slow modes a little
(C(IbHPF) at 14 Hz: 0.07 dB).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from math import gcd

import numpy as np

from . import cancel
from .blocks import ResetStateSpace
from .discrete import (
    ControllerBank,
    LoopState,
    Signals,
    discretise_controller,
    discretise_plant,
    pad_controllers,
    run_bank,
)
from .plants import Plant

FREQ_RTOL = 3e-5  # |f' - f| / f of the simulated frequency
MIN_PHASES = 200  # distinct sample phases per period (a 1 kHz sine at 10 kHz has 10 per period otherwise)
MAX_WINDOW = 16_667  # samples; any N0 >= 0.5 / FREQ_RTOL meets FREQ_RTOL
MAX_ORBIT = 8  # the longest orbit looked for, in discrete periods
MAX_ORBIT_SAMPLES = 20_000
MAX_SETTLE_S = 3.0  # the least settling cap
MAX_SETTLE_LONG_S = 150.0  # the largest
SETTLE_TAUS = 8.0  # the cap in time constants of the slowest decaying closed-loop mode
MIN_DECAY_RAD_S = 1e-6  # slower modes (the loop's hidden integrators) never decay: they do not set the cap
TOL = 1e-6
CHUNK = 2000  # samples per kernel call
LONG_BUDGET = 3_000_000_000  # kernel operations past MAX_SETTLE_S per call (about 2.5 s on two cores)
DRIFT_WINDOW = 5000  # samples: the window of a reset lane run at f itself
DRIFT_WINDOWS = 3  # compared (E_1 of consecutive ones) and the peak taken over all: the reset pattern beats slowly
DRIFT_TOL = 1e-3  # relative change of E_1 between consecutive windows, and a third of it in their peaks
LAG_TAUS = 0.25  # the lag test's lag in time constants of the slowest mode
LAG_TOL = 1e-3  # relative change of the peak over that lag
RRE_STATES = 5  # loop states, one window apart, that a lane of a slow controller extrapolates its orbit from
RRE_START_S = 0.5  # they are taken from then on
RRE_WINDOW = 2500  # samples, at least, between them (whole periods)
RRE_MAX_JUMP = 1.0  # the largest jump (relative to each state's range) taken: farther, the map is not affine there
RRE_MAX_JUMPS = 8
RRE_TOL = LAG_TOL / 3  # the largest change of the window's peak and RMS the extrapolation may still predict


@dataclass
class SteadyState:
    freq_hz: float  # asked
    sim_freq_hz: float  # simulated: P0 fs / N0
    stable: bool
    converged: bool
    settled_s: float  # run length when the test passed (or when the lane stopped)
    residual: float  # max |e_k - e_{k-m N0}| / max |e_k| over the last m N0 samples (the best m)
    peak: float  # max |e| over the last orbit (m N0 samples)
    orbit_samples: int = 0  # m N0: the samples after which e repeats (the longest window compared if not converged)
    harmonics: dict[int, complex] = field(default_factory=dict)  # E_n, e ≈ sum Im(E_n e^{jnωt}), odd n
    resets_per_period: float = float("nan")


def discrete_period(f_hz: float, fs_hz: float) -> tuple[int, int]:
    """(N0, P0): N0 samples holding exactly P0 periods of f' = P0 fs / N0, |f' − f| ≤ FREQ_RTOL f, with at least
    MIN_PHASES distinct phases (N0 / gcd) unless f itself has fewer (e.g. 1 kHz at 10 kHz: 10 samples, exact)."""
    x = fs_hz / f_hz  # samples per period
    for p in range(1, 10**6):
        n = round(p * x)
        if n < 1 or abs(n - p * x) > FREQ_RTOL * n:
            continue
        g = gcd(n, p)
        if abs(n - p * x) < 1e-9 * n or n // g >= MIN_PHASES or n >= MAX_WINDOW:
            return n // g, p // g  # exact (a long run at f has no more phases), dense enough, or long enough
    raise AssertionError("unreachable: n >= MAX_WINDOW meets the tolerance")  # pragma: no cover


def _orbits(n0: int) -> int:
    """The most discrete periods an orbit is looked for over."""
    return max(1, min(MAX_ORBIT, max(n0, MAX_ORBIT_SAMPLES) // n0))


def _drift_window(n0: int) -> int:
    """The window of a lane run at f itself: whole discrete periods, at least DRIFT_WINDOW samples."""
    return n0 * -(-DRIFT_WINDOW // n0)


def settle_cap_s(system: ResetStateSpace, plant: Plant) -> float:
    """The settling cap of ``system``'s lanes: SETTLE_TAUS / (the slowest decay rate of the closed base-linear loop
    with the plant's rational part), within [MAX_SETTLE_S, MAX_SETTLE_LONG_S]."""
    import control  # where first used (see blocks.py)

    P, _ = plant.simulation_model()
    closed = control.feedback(control.series(system.base_linear(), control.ss(P)), 1)
    decay = -np.real(closed.poles())
    decay = decay[decay > MIN_DECAY_RAD_S]
    if not decay.size:
        return MAX_SETTLE_S
    return float(np.clip(SETTLE_TAUS / decay.min(), MAX_SETTLE_S, MAX_SETTLE_LONG_S))


def _cap_samples(f_hz: float, fs_hz: float, max_settle_s: float) -> int:
    """The samples after which a lane at f_hz stops: the settling cap plus the longest window compared twice."""
    n0, _ = discrete_period(f_hz, fs_hz)
    return round(max_settle_s * fs_hz) + max(2 * _orbits(n0) * n0, DRIFT_WINDOWS * _drift_window(n0))


def run_samples(f_hz: float, fs_hz: float, max_settle_s: float = MAX_SETTLE_S) -> int:
    """The most samples a lane at f_hz runs: :func:`_cap_samples` plus the step that crosses it."""
    n0, _ = discrete_period(f_hz, fs_hz)
    step = CHUNK if max_settle_s <= MAX_SETTLE_S else max(CHUNK, _drift_window(n0), RRE_WINDOW + round(fs_hz / f_hz))
    return _cap_samples(f_hz, fs_hz, max_settle_s) + step


def _resets(w: np.ndarray) -> int:
    """Sign changes as the kernel counts them (e_k e_{k-1} < 0, or e_k = 0 after a nonzero e_{k-1}); w[0] precedes."""
    a, b = w[1:], w[:-1]
    return int(np.count_nonzero((a * b < 0) | ((a == 0) & (b != 0))))


def _state(carry: LoopState, j: int, n: int, with_es: bool = False) -> np.ndarray:
    """Lane j's loop state as one vector: the controller's n states, the plant's, the last error, the held outputs
    (and the last trigger signal e_s of a shaped reset, ``with_es``)."""
    parts = [carry.xc[j, :n], carry.xp[j], carry.e_prev[j : j + 1], carry.u_tail[j]]
    return np.concatenate([*parts, carry.es_prev[j : j + 1]] if with_es else parts)


def _set_state(carry: LoopState, j: int, n: int, x: np.ndarray, with_es: bool = False) -> None:
    n_p = carry.xp.shape[1]
    carry.xc[j, :n], carry.xp[j], carry.e_prev[j] = x[:n], x[n : n + n_p], x[n + n_p]
    if with_es:
        carry.u_tail[j], carry.es_prev[j] = x[n + n_p + 1 : -1], x[-1]
    else:
        carry.u_tail[j] = x[n + n_p + 1 :]


def _extrapolate(X: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, float, float]:
    """The fixed point of the window map that the states X[0], …, X[q+1] (one window apart) converge to, by
    reduced rank extrapolation (A. Sidi, Vector Extrapolation Methods with Applications, SIAM 2017):
    s = Σ γ_k X[k] with γ minimising ‖Σ γ_k ΔX[k]‖, Σ γ_k = 1, k ≤ q (exact when the map is affine with at most q
    slowly decaying modes, each state weighed by its range over X); the largest |s − X[q+1]| relative to each
    state's range; and the largest relative change the same extrapolation predicts in the windows' measures Y
    (rows as X: the error's peak and RMS over the window that ended at each state)."""
    scale = np.abs(X).max(axis=0)
    scale = np.maximum(scale, 1e-9 * scale.max() + 1e-300)
    U = (np.diff(X, axis=0) / scale).T  # D × (q+1)
    g = np.linalg.lstsq(U[:, :-1] - U[:, -1:], -U[:, -1], rcond=1e-12)[0]
    gamma = np.append(g, 1.0 - g.sum())
    s = gamma @ X[:-1]
    y = gamma @ Y[1:]  # the measure of window k+1 belongs to state k's orbit point
    return s, float(np.abs((s - X[-1]) / scale).max()), float(np.abs(y / Y[-1] - 1).max())


def sine_steady_state(
    systems: Sequence[ResetStateSpace],
    plant: Plant,
    freq_hz: Sequence[float] | np.ndarray,
    target: str = "reference",
    harmonics: int = 9,
    fs_hz: float = 10_000.0,
    tol: float = TOL,
    max_settle_s: float | Sequence[float] | None = None,
    threads: int = 2,
    min_reset_interval_s: float = 0.0,
) -> list[list[SteadyState]]:
    """Periodic steady state of each (already scaled) system at each frequency, for a unit sine on the reference
    (µm) or the plant-input disturbance (V); ``[controller][frequency]``. ``max_settle_s``: one cap for all, one per
    system, or None for :func:`settle_cap_s` of each. The resets follow each system's trigger (e or e_s = C_s e),
    no reset within ``min_reset_interval_s`` of the previous one; a shaped or time-regularised lane counts the
    kernel's resets, the others the sign changes of e (the same thing there)."""
    dp = discretise_plant(plant, fs_hz)
    dcs = [discretise_controller(s, fs_hz, min_reset_interval_s) for s in systems]
    # lanes whose resets are not the sign changes of e: the kernel records where they reset
    shaped = np.array([d.Ct is not None or d.hold_samples > 0 for d in dcs])
    full = pad_controllers(dcs)
    F = len(freq_hz)
    lane_c = np.repeat(np.arange(len(dcs)), F)
    lane_f = np.tile(np.arange(F), len(dcs))
    J = lane_c.size
    periods = [discrete_period(float(f), fs_hz) for f in freq_hz]
    n0 = np.array([periods[i][0] for i in lane_f], np.int64)
    p0 = np.array([periods[i][1] for i in lane_f], np.int64)
    if max_settle_s is None:
        caps_s = [settle_cap_s(s, plant) for s in systems]
    else:
        caps_s = np.broadcast_to(np.asarray(max_settle_s, float), (len(systems),)).tolist()
    cap = np.array(
        [_cap_samples(float(freq_hz[i]), fs_hz, caps_s[c]) for c, i in zip(lane_c, lane_f, strict=True)],
        np.int64,
    )
    lag = np.array([round(LAG_TAUS * c / SETTLE_TAUS * fs_hz) if c > MAX_SETTLE_S else 0 for c in caps_s])[lane_c]
    peaks: list[list[tuple[int, float]]] = [[] for _ in range(J)]  # (samples run, peak) at each test

    def lag_passed(j: int, peak: float) -> bool:
        """Record lane j's peak now; the lag test of a lane with slow modes (always passed by the others)."""
        if not lag[j]:
            return True
        peaks[j].append((int(ran[j]), peak))
        then = [p for k, p in peaks[j] if k <= ran[j] - lag[j]]
        return bool(then) and abs(peak - then[-1]) <= LAG_TOL * peak

    linear = [not d.is_reset.any() for d in dcs]
    # a reset loop locks onto the snapped frequency's reset-sample pattern (CgLp-PI²D at 203 Hz: 0.13 dB below a
    # long run at f), so reset lanes at a frequency the samples do not repeat exactly run at f itself
    commensurate = [
        abs(periods[i][1] * fs_hz / periods[i][0] - float(freq_hz[i])) <= 1e-12 * float(freq_hz[i]) for i in range(F)
    ]
    snapped = np.array([linear[c] or commensurate[i] for c, i in zip(lane_c, lane_f, strict=True)])
    fw = np.array([float(freq_hz[i]) / fs_hz for i in lane_f])  # cycles per sample at f itself
    win = np.array([_drift_window(int(n)) for n in n0], np.int64)
    carry = LoopState.zeros(J, full.Ad.shape[1], dp)
    tails = [np.zeros(0) for _ in range(J)]
    reset_tails = [np.zeros(0) for _ in range(J)]  # the kernel's reset flags beside tails (shaped lanes)
    ran = np.zeros(J, np.int64)
    active = np.arange(J)
    results: dict[int, SteadyState] = {}
    order = list(range(1, int(harmonics) + 1, 2))

    def finish_drift(j: int, stable: bool, converged: bool, residual: float):
        W = int(win[j])
        st = SteadyState(
            float(freq_hz[lane_f[j]]),
            float(fw[j] * fs_hz),
            stable,
            converged,
            ran[j] / fs_hz,
            residual,
            float("nan"),
            W,
        )
        if stable:
            st.peak = float(np.abs(tails[j][-DRIFT_WINDOWS * W :]).max())
            st.harmonics = {n: complex(c) for n, c in zip(order, _project(j, order), strict=True)}
            count = reset_tails[j][-W:].sum() if shaped[lane_c[j]] else _resets(tails[j][-W - 1 :])
            st.resets_per_period = count / (W * fw[j])
        results[j] = st

    bases: dict[int, np.ndarray] = {}

    def _project(j: int, ns, back: int = 0):
        """E_n = 2j mean(e_k e^{-jn 2π f k T}) over a window of W samples ending ``back`` windows before the last."""
        W = int(win[j])
        end = tails[j].size - back * W
        w = tails[j][end - W : end]
        k0 = int(ran[j]) - back * W - W
        if ns == [1]:  # the convergence test: e^{-jωmT} over the window, once per lane, times e^{-jωk0T}
            if j not in bases:  # cos and sin of ωmT as rows: two real dot products per window
                angle = 2 * np.pi * ((fw[j] * np.arange(W)) % 1.0)
                bases[j] = np.stack([np.cos(angle), np.sin(angle)])
            c, s = bases[j] @ w
            return [2j * complex(c, -s) / W * np.exp(-2j * np.pi * ((fw[j] * k0 + phase[j]) % 1.0))]
        z = np.exp(-2j * np.pi * ((fw[j] * (k0 + np.arange(W)) + phase[j]) % 1.0))
        z2, zn, out = z * z, z.copy(), []
        for n in range(1, max(ns) + 1, 2):  # e^{-jnθ} = z (z^2)^((n-1)/2)
            if n in ns:
                out.append(2j * np.mean(w * zn))
            zn *= z2
        return out

    def finish(j: int, stable: bool, converged: bool, residual: float, m: int):
        fi = int(lane_f[j])
        N0, P0 = int(n0[j]) * m, int(p0[j]) * m
        sim_f = P0 * fs_hz / N0
        st = SteadyState(float(freq_hz[fi]), sim_f, stable, converged, ran[j] / fs_hz, residual, float("nan"), N0)
        if stable:
            w = tails[j][-N0:]
            st.peak = float(np.abs(w).max())
            spec = np.fft.rfft(w) / N0
            # the window starts at sample ks, at phase 2π P0 ks / N0 of the input: E_n = 2j a_n e^{-jn·phase}
            ks = int(ran[j]) - N0
            phase = 2 * np.pi * ((P0 * ks) % N0) / N0
            st.harmonics = {
                n: complex(2j * spec[n * P0] * np.exp(-1j * n * phase)) for n in order if n * P0 < spec.size
            }
            count = reset_tails[j][-N0:].sum() if shaped[lane_c[j]] else _resets(tails[j][-N0 - 1 :])
            st.resets_per_period = 0.0 if linear[lane_c[j]] else count / P0
        results[j] = st

    # one discrete period of each lane's sine, sin(2π P0 m / N0), m < N0, read at k mod N0
    # (one table per frequency, shared by the controllers' lanes)
    sines = [np.sin(2 * np.pi * ((p * np.arange(n)) % n) / n) for n, p in periods]
    short, long_used = round(MAX_SETTLE_S * fs_hz), 0
    ops = np.array([d.Ad.shape[0] ** 2 for d in dcs], np.int64)[lane_c] + dp.Phi.shape[0] ** 2 + 16
    n_c = np.array([d.Ad.shape[0] for d in dcs], np.int64)[lane_c]
    # lanes of slow controllers step by whole periods and jump to their extrapolated orbit; those that would run at f
    # itself (``pre_drift``) do so first at fs / n, n the nearest whole number of samples per period (the
    # extrapolation needs a map that repeats), in steps of at least RRE_WINDOW samples, then go on at f with the
    # input's phase continued
    accel = lag > 0
    pre_drift = accel & ~snapped
    snapped = snapped | pre_drift
    phase = np.zeros(J)  # cycles added to the input sin(2π f k T) of a lane at f itself
    orbit = np.zeros(J, bool)  # found at fs / n without a jump: at f only the window tests remain
    pre_n = np.maximum(1, np.rint(fs_hz / np.array([float(freq_hz[i]) for i in lane_f]))).astype(np.int64)
    stride = win.copy()
    stride[pre_drift] = pre_n[pre_drift] * -(-RRE_WINDOW // pre_n[pre_drift])
    pre_sines = {int(n): np.sin(2 * np.pi * np.arange(n) / n) for n in set(pre_n[pre_drift].tolist())}
    snaps: list[list[tuple[np.ndarray, float, float]]] = [[] for _ in range(J)]  # (state, peak, RMS)
    jumps = np.zeros(J, np.int64)
    rre_start = round(RRE_START_S * fs_hz)

    def advance(lanes: np.ndarray, step: int):
        """Run ``lanes`` ``step`` samples on from their carried state: (e, stats)."""
        nonlocal long_used
        cancel.check()
        long_used += int((np.maximum(0, ran[lanes] + step - np.maximum(ran[lanes], short)) * ops[lanes]).sum())
        if long_used > LONG_BUDGET:  # this chunk is the last one of these lanes
            cap[lanes] = np.minimum(cap[lanes], ran[lanes] + step)
        s = np.empty((lanes.size, step))
        steps = np.arange(step)
        for row, j in zip(s, lanes, strict=True):
            if pre_drift[j]:
                np.take(pre_sines[int(pre_n[j])], steps + ran[j] % pre_n[j], out=row, mode="wrap")
            elif snapped[j]:  # one discrete period of the lane's sine, sin(2π P0 m / N0), read at k mod N0
                np.take(sines[lane_f[j]], steps + ran[j] % n0[j], out=row, mode="wrap")
            else:  # sin(2π (f k T + phase)) at f itself
                np.sin(2 * np.pi * (((fw[j] * ran[j] + phase[j]) % 1.0) + fw[j] * steps), out=row)
        zeros = np.zeros_like(s)
        ref, dist = (s, zeros) if target == "reference" else (zeros, s)
        signals = Signals(np.arange(lanes.size, dtype=np.int64), ref, dist, zeros, np.full(lanes.size, 1e6))
        bank = ControllerBank(*(a[lane_c[lanes]] for a in full))
        state = LoopState(*(np.ascontiguousarray(a) for a in carry.rows(lanes)))  # a copy, written back below
        flags = np.zeros((lanes.size, step)) if shaped[lane_c[lanes]].any() else None
        e, _, _, stats, state = run_bank(bank, dp, signals, 0.0, 0, True, carry=state, threads=threads, reset_at=flags)
        for a, arr in zip(carry, state, strict=True):
            a[lanes] = arr
        return e, stats, flags

    def orbit_found(j: int) -> bool:
        """Lane j's slow modes have decayed: the lag test, or (a lane stepping by windows) the extrapolation of its
        last RRE_STATES states changes the window's error peak and RMS by at most RRE_TOL; if neither, it jumps to
        the extrapolated state (the tests then start again from there)."""
        if orbit[j]:
            return True
        w = tails[j][-int(stride[j]) :]
        lagged = lag_passed(j, float(np.abs(w).max()))
        if lagged or not accel[j] or not snapped[j] or ran[j] < rre_start:
            return lagged
        with_es = bool(shaped[lane_c[j]])
        snaps[j] = [*snaps[j], (_state(carry, j, int(n_c[j]), with_es), np.abs(w).max(), np.sqrt(np.mean(w * w)))]
        snaps[j] = snaps[j][-RRE_STATES:]
        if len(snaps[j]) < RRE_STATES:
            return False
        x, jump, change = _extrapolate(np.array([x for x, _, _ in snaps[j]]), np.array([y for _, *y in snaps[j]]))
        if change <= RRE_TOL:
            return True
        if jump <= RRE_MAX_JUMP and jumps[j] < RRE_MAX_JUMPS and ran[j] < cap[j]:
            _set_state(carry, j, int(n_c[j]), x, with_es)
            jumps[j] += 1
            snaps[j], tails[j], reset_tails[j], peaks[j] = [], np.zeros(0), np.zeros(0), []
        return False

    def _keep(j: int, e_j: np.ndarray, r_j: np.ndarray | None, length: int) -> None:
        """Append lane j's new error samples (and reset flags) to its tails, keeping the last ``length``."""
        tails[j] = np.concatenate([tails[j], e_j])[-length:]
        if r_j is not None:
            reset_tails[j] = np.concatenate([reset_tails[j], r_j])[-length:]

    def _tested(j: int, e_j: np.ndarray, r_j: np.ndarray | None = None) -> bool:
        """Append lane j's new samples and test them: True while it runs on (finished lanes are in ``results``)."""
        N0 = int(n0[j])
        if pre_drift[j]:
            tails[j] = e_j
            if r_j is not None:
                reset_tails[j] = r_j
            if orbit_found(j) or ran[j] >= cap[j] // 2:
                # at f the reset pattern drifts: a lane whose slow modes were excited (it jumped) may still move
                pre_drift[j], snapped[j], orbit[j] = False, False, bool(ran[j] < cap[j] // 2 and not jumps[j])
                k, n = int(ran[j]), int(pre_n[j])
                phase[j], stride[j] = ((k % n) / n - fw[j] * k) % 1.0, CHUNK
                # at f the window tests get the time a controller without slow modes gets (and the lag, if due)
                cap[j] = min(cap[j], k + short + (0 if orbit[j] else lag[j]) + DRIFT_WINDOWS * win[j])
                tails[j], reset_tails[j], peaks[j] = np.zeros(0), np.zeros(0), []
            return True
        if not snapped[j]:
            W = int(win[j])
            _keep(j, e_j, r_j, DRIFT_WINDOWS * W + 1)
            found = orbit_found(j)
            if tails[j].size < DRIFT_WINDOWS * W + 1:
                return True
            e1 = [_project(j, [1], back=b)[0] for b in range(DRIFT_WINDOWS)]
            t = tails[j]
            pk = [np.abs(t[t.size - (b + 1) * W : t.size - b * W]).max() for b in range(DRIFT_WINDOWS)]
            scale, top = abs(e1[0]), max(pk)
            residual = (
                float(
                    max(
                        max(abs(a - b) for a, b in itertools.pairwise(e1)) / scale,
                        3 * (top - min(pk)) / top,  # the peak weighs 3x: it is the slower to settle
                    )
                )
                if scale > 0 and top > 0
                else 0.0
            )
            if found and residual <= DRIFT_TOL:
                finish_drift(j, True, True, residual)
            elif ran[j] >= cap[j]:
                finish_drift(j, True, False, residual)
            else:
                return True
            return False
        M = _orbits(N0)
        _keep(j, e_j, r_j, 2 * M * N0 + 1)
        found = orbit_found(j)
        best, best_m, passed = np.inf, M, False
        for m in range(1, M + 1):
            n = m * N0
            if tails[j].size < 2 * n + 1:
                break
            last, prev = tails[j][-n:], tails[j][-2 * n : -n]
            top = float(np.abs(last).max())
            residual = float(np.abs(last - prev).max() / top) if top > 0 else 0.0
            best = min(best, residual)
            if residual <= (max(tol, DRIFT_TOL) if accel[j] and tol >= 0 else tol):
                best_m, passed = m, True
                break
        if found and passed:
            finish(j, True, True, best, best_m)
        elif ran[j] >= cap[j]:
            finish(j, True, False, best, M)
        else:
            return True
        return False

    while active.size:
        groups = []
        plain = active[~accel[active]]
        if plain.size:
            groups.append((plain, CHUNK))
        fast = active[accel[active]]
        for w in np.unique(stride[fast]):
            groups.append((fast[stride[fast] == w], int(w)))
        keep = []
        for lanes, step in groups:
            e, stats, flags = advance(lanes, step)
            for i, jj in enumerate(lanes):
                j = int(jj)
                ran[j] += step
                if not stats[i, 4] or stats[i, 3] < step:
                    ran[j] -= step - int(stats[i, 3])
                    finish(j, False, False, float("nan"), 1)
                elif _tested(j, e[i], None if flags is None else flags[i]):
                    keep.append(j)
        active = np.array(sorted(keep), np.int64)
    out = [[results[c * F + i] for i in range(F)] for c in range(len(dcs))]
    return out
