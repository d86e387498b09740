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

A lane that has not converged after ``max_settle_s`` plus the periods compared stops there and says so
(``converged`` False, the smallest ``residual``; its numbers come from the longest window compared); a lane whose
output runs away stops as unstable.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from math import gcd

import numpy as np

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
MAX_SETTLE_S = 3.0
TOL = 1e-6
CHUNK = 2000  # samples per kernel call
DRIFT_WINDOW = 5000  # samples: the window of a reset lane run at f itself
DRIFT_WINDOWS = 3  # compared (E_1 of consecutive ones) and the peak taken over all: the reset pattern beats slowly
DRIFT_TOL = 1e-3  # relative change of E_1 between consecutive windows, and a third of it in their peaks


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


def run_samples(f_hz: float, fs_hz: float, max_settle_s: float = MAX_SETTLE_S) -> int:
    """The most samples a lane at f_hz runs: the settling cap plus the longest window compared twice, plus one chunk."""
    n0, _ = discrete_period(f_hz, fs_hz)
    return round(max_settle_s * fs_hz) + max(2 * _orbits(n0) * n0, DRIFT_WINDOWS * _drift_window(n0)) + CHUNK


def _resets(w: np.ndarray) -> int:
    """Sign changes as the kernel counts them (e_k e_{k-1} < 0, or e_k = 0 after a nonzero e_{k-1}); w[0] precedes."""
    a, b = w[1:], w[:-1]
    return int(np.count_nonzero((a * b < 0) | ((a == 0) & (b != 0))))


def sine_steady_state(
    systems: Sequence[ResetStateSpace],
    plant: Plant,
    freq_hz: Sequence[float] | np.ndarray,
    target: str = "reference",
    harmonics: int = 9,
    fs_hz: float = 10_000.0,
    tol: float = TOL,
    max_settle_s: float = MAX_SETTLE_S,
    threads: int = 2,
) -> list[list[SteadyState]]:
    """Periodic steady state of each (already scaled) system at each frequency, for a unit sine on the reference
    (µm) or the plant-input disturbance (V); ``[controller][frequency]``."""
    dp = discretise_plant(plant, fs_hz)
    dcs = [discretise_controller(s, fs_hz) for s in systems]
    full = pad_controllers(dcs)
    F = len(freq_hz)
    lane_c = np.repeat(np.arange(len(dcs)), F)
    lane_f = np.tile(np.arange(F), len(dcs))
    J = lane_c.size
    periods = [discrete_period(float(f), fs_hz) for f in freq_hz]
    n0 = np.array([periods[i][0] for i in lane_f], np.int64)
    p0 = np.array([periods[i][1] for i in lane_f], np.int64)
    cap = np.array([run_samples(float(freq_hz[i]), fs_hz, max_settle_s) - CHUNK for i in lane_f], np.int64)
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
            st.resets_per_period = _resets(tails[j][-W - 1 :]) / (W * fw[j])
        results[j] = st

    bases: dict[int, np.ndarray] = {}

    def _project(j: int, ns, back: int = 0):
        """E_n = 2j mean(e_k e^{-jn 2π f k T}) over a window of W samples ending ``back`` windows before the last."""
        W = int(win[j])
        end = tails[j].size - back * W
        w = tails[j][end - W : end]
        k0 = int(ran[j]) - back * W - W
        if ns == [1]:  # the convergence test: e^{-jωmT} over the window, once per lane, times e^{-jωk0T}
            if j not in bases:
                bases[j] = np.exp(-2j * np.pi * ((fw[j] * np.arange(W)) % 1.0))
            return [2j * np.mean(w * bases[j]) * np.exp(-2j * np.pi * ((fw[j] * k0) % 1.0))]
        z = np.exp(-2j * np.pi * ((fw[j] * (k0 + np.arange(W))) % 1.0))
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
            st.resets_per_period = 0.0 if linear[lane_c[j]] else _resets(tails[j][-N0 - 1 :]) / P0
        results[j] = st

    # one discrete period of each lane's sine, sin(2π P0 m / N0), m < N0, read at k mod N0
    # (one table per frequency, shared by the controllers' lanes)
    table = np.concatenate([np.sin(2 * np.pi * ((p * np.arange(n)) % n) / n) for n, p in periods])
    offset = np.concatenate([[0], np.cumsum([n for n, _ in periods])[:-1]])[lane_f]
    while active.size:
        A = active.size
        k = ran[active][:, None] + np.arange(CHUNK)[None, :]
        s = table[offset[active][:, None] + k % n0[active][:, None]]
        drift = ~snapped[active]
        if drift.any():
            s[drift] = np.sin(2 * np.pi * ((fw[active][drift][:, None] * k[drift]) % 1.0))
        zeros = np.zeros_like(s)
        ref, dist = (s, zeros) if target == "reference" else (zeros, s)
        signals = Signals(np.arange(A, dtype=np.int64), ref, dist, zeros, np.full(A, 1e6))
        bank = ControllerBank(*(a[lane_c[active]] for a in full))
        state = carry.rows(active)  # fancy indexing: a copy, written back below
        state = LoopState(*(np.ascontiguousarray(a) for a in state))
        e, _, _, stats, state = run_bank(bank, dp, signals, 0.0, 0, True, carry=state, threads=threads)
        for a, arr in zip(carry, state, strict=True):
            a[active] = arr
        keep = []
        for i, jj in enumerate(active):
            j = int(jj)
            ran[j] += CHUNK
            N0 = int(n0[j])
            if not stats[i, 4] or stats[i, 3] < CHUNK:
                ran[j] -= CHUNK - int(stats[i, 3])
                finish(j, False, False, float("nan"), 1)
                continue
            if not snapped[j]:
                W = int(win[j])
                tails[j] = np.concatenate([tails[j], e[i]])[-(DRIFT_WINDOWS * W + 1) :]
                if tails[j].size < DRIFT_WINDOWS * W + 1:
                    keep.append(j)
                    continue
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
                if residual <= DRIFT_TOL:
                    finish_drift(j, True, True, residual)
                elif ran[j] >= cap[j]:
                    finish_drift(j, True, False, residual)
                else:
                    keep.append(j)
                continue
            M = _orbits(N0)
            tails[j] = np.concatenate([tails[j], e[i]])[-(2 * M * N0 + 1) :]
            best, best_m = np.inf, M
            for m in range(1, M + 1):
                n = m * N0
                if tails[j].size < 2 * n + 1:
                    break
                last, prev = tails[j][-n:], tails[j][-2 * n : -n]
                top = float(np.abs(last).max())
                residual = float(np.abs(last - prev).max() / top) if top > 0 else 0.0
                if residual < best:
                    best = residual
                if residual <= tol:
                    best_m = m
                    break
            if best <= tol:
                finish(j, True, True, best, best_m)
            elif ran[j] >= cap[j]:
                finish(j, True, False, best, M)
            else:
                keep.append(j)
        active = np.array(keep, np.int64)
    out = [[results[c * F + i] for i in range(F)] for c in range(len(dcs))]
    return out
