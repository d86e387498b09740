"""Closed-loop harmonics of a reset control loop (HOSIDF-based), and their check against simulation.

For a unit sine reference r = sin(wt) ([Saikumar2021], [vanEijk2025]):

    E_1(w) = 1 / (1 + L_1(w))
    E_n(w) = -L_n(w) · S_bl(jnw) · |E_1| e^{jn∠E_1},   odd n >= 3,   L_n = C_n(w) P(jnw)

with S_bl the sensitivity of the base-linear loop (the same controller, same gain, no reset). For a sine
disturbance at the plant input, E_1 = -P(jw) / (1 + L_1(w)) and the same E_n. The pseudo-sensitivity is

    S_inf(w) = max over one period of | sum_n Im(E_n e^{jnwt}) |.

Assumption (stated in every result): the loop resets exactly at the zero crossings of the first harmonic
of e, i.e. twice per period; higher harmonics of e that add zero crossings break it (low frequencies).

References
----------
.. [Saikumar2021] N. Saikumar, K. Heinen, S. H. HosseinNia, "Loop-shaping for reset control systems: a higher-order
   sinusoidal-input describing functions approach", Control Engineering Practice 111, 2021.
.. [vanEijk2025] van Eijk, Kostić, HosseinNia, IEEE Control Systems Letters, 2025 (closed-loop HOSIDF of reset
   control systems).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numba
import numpy as np

from . import steadystate
from .blocks import ResetStateSpace
from .controller import Controller
from .describing import base_linear_w, check_freq, hosidf_w
from .loop import scaled_system
from .plants import Plant
from .simulate import FS_HZ

ASSUMPTION = (
    "HOSIDF closed-loop approximation: the reset instants are those of a pure sine error (two resets "
    "per period at the zero crossings of the first harmonic of e, or of e_s = C_s e with a reset trigger)"
)


@dataclass
class ClosedLoop:
    freq_hz: np.ndarray
    target: str
    e1: np.ndarray
    harmonics: dict[int, np.ndarray]
    pseudo_sensitivity: np.ndarray  # S_inf, absolute (per unit input amplitude)
    resets_per_period: np.ndarray  # zero crossings per period of the predicted e (2 where the assumption holds)

    @property
    def pseudo_sensitivity_db(self) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return 20 * np.log10(self.pseudo_sensitivity)


#: from the parabola's vertex (within ~1e-5 rad of the maximum on the default angles) two steps reach it to rounding
NEWTON_STEPS = 2


def _angles(points: int) -> np.ndarray:
    """θ_k = (k + 1/2) 2π/points, k < points."""
    return (np.arange(points) + 0.5) * (2 * np.pi / points)


@functools.lru_cache(maxsize=32)
def _sin_cos_half(orders: int, points: int) -> np.ndarray:
    """[sin nθ_k; cos nθ_k], (2 orders, points / 2), for n = 1, 3, 5, ... and the first half of the angles of
    :func:`_angles` (θ_{k + points/2} = θ_k + π)."""
    nt = np.arange(1, 2 * orders, 2)[:, None] * _angles(points)[None, : points // 2]
    return np.vstack([np.sin(nt), np.cos(nt)])


class _Sampled(NamedTuple):
    """The predicted error e(θ) = sum_n Im(E_n e^{jnθ}) sampled once for the peak and the reset count."""

    E: np.ndarray  # (orders, F), non-finite values as 0
    rows: np.ndarray  # the frequencies whose prediction has harmonics (none for a linear controller)
    theta: np.ndarray  # the angles of :func:`_angles`
    e: np.ndarray  # e(θ_k) at those frequencies for the first half of the angles, (rows, points / 2)


def _sample(E: np.ndarray, points: int | None) -> _Sampled:
    """e at ``points`` angles (default max(256, 16 × the highest order), even) for the frequencies with harmonics:
    sum_n (Re E_n sin nθ_k + Im E_n cos nθ_k), one real product (F, 2 orders) @ (2 orders, points / 2). Only odd
    harmonics: e(θ + π) = -e(θ), so the first half of the angles holds every value up to its sign."""
    E = np.nan_to_num(E)
    points = 2 * ((int(points or max(256, 16 * (2 * E.shape[0] - 1))) + 1) // 2)
    rows = np.flatnonzero(np.any(E[1:] != 0, axis=0))
    Er = E[:, rows]
    return _Sampled(E, rows, _angles(points), np.hstack([Er.real.T, Er.imag.T]) @ _sin_cos_half(E.shape[0], points))


def _scan(s: _Sampled, newton: int) -> tuple[np.ndarray, np.ndarray]:
    """The peak of |e| and the sign changes per period at the sampled frequencies, in one pass (:func:`_scan_rows`);
    |E_1| and 2 (a pure sine; 0 where E_1 vanishes) at the others."""
    peak = np.abs(s.E[0])
    resets = np.where(s.E[0] != 0, 2.0, 0.0)
    if s.rows.size:
        Er = np.ascontiguousarray(s.E[:, s.rows].T)
        peak[s.rows], resets[s.rows] = _scan_rows(s.e, Er, float(s.theta[0]), float(s.theta[1] - s.theta[0]), newton)
    return peak, resets


@numba.njit(cache=True, nogil=True)
def _scan_rows(e, Er, theta0, spacing, newton):  # pragma: no cover - compiled
    """For each row r (a frequency) of e (its first half-period of angles θ_k = θ_0 + k spacing) and Er (E_n for
    n = 1, 3, 5, ...): the peak of |e(θ)| and the sign changes of e over a whole period.

    The peak: the largest sampled |e|, refined from the vertex of the parabola through it and its neighbours
    (cyclic: |e(θ + π)| = |e(θ)|) by ``newton`` Newton steps on e'(θ) = 0 (e' = Re sum n E_n e^{jnθ},
    e'' = -Im sum n² E_n e^{jnθ}), each step clipped to one spacing and none where e'' = 0; the sampled value is
    kept where the refinement would lower it. The sign changes: twice those of the first half and of its step into
    the second (from e(θ_{h-1}) to -e(θ_0))."""
    rows, half = e.shape
    orders = Er.shape[1]
    bits = e.view(np.int64)  # negative where e's sign bit is set (np.signbit)
    peak = np.empty(rows)
    resets = np.empty(rows)
    for r in range(rows):
        best, top = 0, abs(e[r, 0])
        for k in range(1, half):
            if abs(e[r, k]) > top:
                best, top = k, abs(e[r, k])
        changes = 0
        for k in range(1, half):
            changes += (bits[r, k] ^ bits[r, k - 1]) < 0
        resets[r] = 2 * (changes + ((bits[r, 0] ^ bits[r, half - 1]) >= 0))
        m_left, m_right = abs(e[r, best - 1]), abs(e[r, (best + 1) % half])
        den = m_left - 2 * top + m_right
        shift = min(max(0.5 * (m_left - m_right) / den, -0.5), 0.5) if den < 0 else 0.0
        t = theta0 + (best + shift) * spacing
        for _ in range(newton):
            u = np.exp(1j * t)
            u2, zn = u * u, u
            d1 = 0.0
            d2 = 0.0
            for k in range(orders):
                n = 2 * k + 1
                z = Er[r, k] * zn
                d1 += n * z.real
                d2 -= n * n * z.imag
                zn *= u2
            if d2 != 0.0:
                t -= min(max(d1 / d2, -spacing), spacing)
        u = np.exp(1j * t)
        u2, zn = u * u, u
        acc = 0.0
        for k in range(orders):
            acc += (Er[r, k] * zn).imag
            zn *= u2
        peak[r] = max(top, abs(acc))
    return peak, resets


def _odd_powers(u: np.ndarray, orders: int) -> np.ndarray:
    """u^n for n = 1, 3, 5, ... (``orders`` rows): u, then products by u^2."""
    z = np.empty((orders, u.size), complex)
    z[0] = u
    if orders > 1:
        z[1:] = u * u
        np.cumprod(z, axis=0, out=z)
    return z


def peak_of_harmonics(E: np.ndarray, points: int | None = None, newton: int = NEWTON_STEPS) -> np.ndarray:
    """max over θ of |e(θ)|, e(θ) = sum_n Im(E_n e^{jnθ}); E has shape (orders, F) for n = 1, 3, 5, ...

    |E_1| where there are no harmonics; else the largest |e| of the sampled angles (:func:`_sample`), refined from
    the vertex of the parabola through it and its neighbours by ``newton`` Newton steps on e'(θ) = 0
    (e' = Re sum n E_n e^{jnθ}, e'' = -Im sum n² E_n e^{jnθ}), each step within one sample spacing, keeping the
    sampled value where the refinement would lower it.
    """
    return _scan(_sample(E, points), newton)[0]


def resets_per_period(E: np.ndarray, points: int | None = None) -> np.ndarray:
    """Zero crossings per period of e(θ) = sum_n Im(E_n e^{jnθ}); E has shape (orders, F) for n = 1, 3, 5, ...

    The resets a reset element triggered by e would make if e were the predicted signal: sign changes of e over
    the angles of :func:`_sample` (cyclic; by default 14 angles or more between crossings on average), the count
    the TU Delft ResetScope calls nrResets. A pure sine gives 2; 0 where e vanishes (or is not finite).
    """
    return _scan(_sample(E, points), 0)[1]


def peak_and_resets(E: np.ndarray, points: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`peak_of_harmonics` and :func:`resets_per_period` from one sampling of e(θ)."""
    return _scan(_sample(E, points), NEWTON_STEPS)


def closed_loop(
    controller: Controller, plant: Plant, freq_hz, harmonics: int = 9, target: str = "reference"
) -> ClosedLoop:
    """E_1, E_n (odd n <= harmonics) and S_inf for a unit sine reference or plant-input disturbance."""
    f = check_freq(freq_hz)
    w = 2 * np.pi * f
    sys, _ = scaled_system(controller, plant)
    orders = list(range(1, int(harmonics) + 1, 2))
    return from_hosidf(sys, plant, f, hosidf_w(sys, w, orders), target)


def from_hosidf(
    sys: ResetStateSpace, plant: Plant, freq_hz: np.ndarray, H: np.ndarray, target: str = "reference"
) -> ClosedLoop:
    """The closed-loop harmonics from the (scaled) controller's DF and HOSIDFs H (rows n = 1, 3, 5, ...)."""
    return closed_loops(sys, plant, freq_hz, H, (target,))[target]


def closed_loops(
    sys: ResetStateSpace,
    plant: Plant,
    freq_hz: np.ndarray,
    H: np.ndarray,
    targets: Sequence[str] = ("reference", "disturbance"),
    P: np.ndarray | None = None,
) -> dict[str, ClosedLoop]:
    """:func:`from_hosidf` for each target, sharing what they have in common: the plant at nw (``P``, rows as H's,
    if known), the base-linear sensitivities S_bl(jnw), the factors -L_n S_bl of E_n and the sampled error: the
    disturbance's is the reference's scaled by |P| and shifted (where P is finite and nonzero), so its peak and reset
    count are the reference's, with or without the reference's loop asked for."""
    f = np.asarray(freq_hz, float)
    w = 2 * np.pi * f
    n = np.arange(1, 2 * H.shape[0], 2)
    if P is None:
        P = plant.freqresp(n[:, None] * w[None, :])
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        e1_ref = 1.0 / (1.0 + H[0] * P[0])  # E_1 = 1 / (1 + L_1)
        factor = np.zeros((0, w.size), complex)
        if H.shape[0] > 1:
            C_bl = base_linear_w(sys, 1j * n[1:, None] * w[None, :])  # the same controller, no reset, at jnw
            factor = -H[1:] * P[1:] / (1.0 + C_bl * P[1:])  # -L_n S_bl(jnw)

    def error(target: str) -> tuple[np.ndarray, np.ndarray]:
        """E_1 and the E_n (n >= 3) of a target."""
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            e1 = -P[0] * e1_ref if target == "disturbance" else e1_ref
            mag = np.abs(e1)
            unit = np.where(mag > 0, e1 / mag, 1.0 + 0j)  # e^{j angle E_1} (angle 0 where E_1 = 0)
            return e1, factor * mag * _odd_powers(unit, n.size)[1:]  # E_n = -L_n S_bl |E_1| e^{jn angle E_1}

    def peak_resets(e1: np.ndarray, harmonics: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        E = np.vstack([e1[None], harmonics])
        if sys.trigger is None:
            return peak_and_resets(E)
        # a shaped reset: the resets are the zero crossings of e_s = C_s e, harmonic by harmonic C_s(jnw) E_n
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            E_s = E * sys.trigger.freqresp(1j * n[:, None] * w[None, :])
        return peak_of_harmonics(E), resets_per_period(E_s)

    # E_n,d = |P| e^{jn phi} E_n,r for every odd n (phi = angle of -P), so e_d(theta) = |P| e_r(theta + phi): the
    # disturbance's zero crossings are the reference's and its peak |P| times theirs (where P is finite and nonzero)
    P_mag = np.abs(P[0])
    from_reference = bool(np.all(np.isfinite(P_mag) & (P_mag > 0)))
    out: dict[str, ClosedLoop] = {}
    sampled_ref: tuple[np.ndarray, np.ndarray] | None = None
    for target in sorted(targets, key=lambda t: t == "disturbance"):  # the reference first: the disturbance's follows
        e1, harmonics = error(target)
        if target != "disturbance" or not from_reference:
            peak, resets = peak_resets(e1, harmonics)
            if target != "disturbance":
                sampled_ref = peak, resets
        else:
            if sampled_ref is None:
                sampled_ref = peak_resets(*error("reference"))
            peak, resets = P_mag * sampled_ref[0], sampled_ref[1]
        out[target] = ClosedLoop(f, target, e1, {int(k): harmonics[i] for i, k in enumerate(n[1:])}, peak, resets)
    return {t: out[t] for t in targets}


@dataclass
class CheckPoint:
    freq_hz: float
    predicted_peak: float
    simulated_peak: float
    deviation_db: float
    resets_per_period: float
    resets_as_assumed: bool
    predicted_harmonics: dict[int, complex]
    simulated_harmonics: dict[int, complex]
    stable: bool
    sim_freq_hz: float = float("nan")  # the frequency simulated (|f' - f| <= 3e-5 f, :mod:`.steadystate`)
    converged: bool = False  # periodic steady state reached (consecutive orbits agree to 1e-6)
    settled_s: float = float("nan")  # simulated time until then (or until the lane stopped)
    residual: float = float("nan")  # the periodicity test's last relative difference
    orbit_samples: int = 0  # samples after which the steady-state error repeats


def check_samples(freq_hz, fs_hz: float = FS_HZ) -> int:
    """The most samples :func:`check` simulates per controller in the lanes' first MAX_SETTLE_S (each frequency
    stops at its cap); past that the lanes of slow controllers share at most ``steadystate.LONG_BUDGET``."""
    return int(sum(steadystate.run_samples(float(f), fs_hz) for f in check_freq(freq_hz)))


def check_many(
    controllers: Sequence[Controller],
    plant: Plant,
    freq_hz,
    harmonics: int = 9,
    target: str = "reference",
    fs_hz: float = FS_HZ,
    threads: int = 2,
    max_settle_s: float | None = None,
    min_reset_interval_s: float = 0.0,
) -> list[list[CheckPoint]]:
    """Simulate a unit sine at each frequency until periodic steady state (all controllers × frequencies batched in
    the kernel, :func:`.steadystate.sine_steady_state`); compare the error peak and harmonics (FFT over a whole
    number of periods) with the prediction; count resets per period. ``[controller][frequency]``. ``max_settle_s``:
    one settling cap for all lanes instead of each controller's :func:`.steadystate.settle_cap_s`. The simulation
    resets where each controller's trigger signal (e, or e_s = C_s e) changes sign, at least
    ``min_reset_interval_s`` after the previous reset; the prediction knows no interval."""
    f = check_freq(freq_hz)
    systems = [scaled_system(c, plant)[0] for c in controllers]
    sims = steadystate.sine_steady_state(
        systems,
        plant,
        f,
        target,
        harmonics,
        fs_hz,
        max_settle_s=max_settle_s,
        threads=threads,
        min_reset_interval_s=min_reset_interval_s,
    )
    out = []
    for sys, sim in zip(systems, sims, strict=True):
        orders = list(range(1, int(harmonics) + 1, 2))
        pred = from_hosidf(sys, plant, f, hosidf_w(sys, 2 * np.pi * f, orders), target)
        points = []
        for k, st in enumerate(sim):
            pred_h = {1: complex(pred.e1[k])} | {n: complex(v[k]) for n, v in pred.harmonics.items()}
            pk = float(pred.pseudo_sensitivity[k])
            nan = float("nan")
            with np.errstate(divide="ignore", invalid="ignore"):
                dev = float(20 * np.log10(st.peak / pk)) if st.stable else nan
            points.append(
                CheckPoint(
                    float(f[k]),
                    pk,
                    st.peak if st.stable else nan,
                    dev,
                    st.resets_per_period if st.stable else nan,
                    bool(st.stable and (sys.is_linear or abs(st.resets_per_period - 2.0) < 0.05)),
                    pred_h,
                    st.harmonics if st.stable else {},
                    st.stable,
                    st.sim_freq_hz,
                    st.converged,
                    st.settled_s,
                    st.residual,
                    st.orbit_samples,
                )
            )
        out.append(points)
    return out


def check(
    controller: Controller,
    plant: Plant,
    freq_hz,
    harmonics: int = 9,
    target: str = "reference",
    fs_hz: float = FS_HZ,
    min_reset_interval_s: float = 0.0,
) -> list[CheckPoint]:
    """:func:`check_many` for one controller."""
    return check_many(
        [controller], plant, freq_hz, harmonics, target, fs_hz, min_reset_interval_s=min_reset_interval_s
    )[0]
