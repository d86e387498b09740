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

import numpy as np

from . import steadystate
from .blocks import ResetStateSpace
from .controller import Controller
from .describing import check_freq, hosidf_w
from .loop import scaled_system
from .plants import Plant
from .simulate import FS_HZ

ASSUMPTION = (
    "HOSIDF closed-loop approximation: the reset instants are those of a pure sine error (two resets "
    "per period at the zero crossings of the first harmonic of e)"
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


def _angles(points: int) -> np.ndarray:
    """θ_k = (k + 1/2) 2π/points, k < points."""
    return (np.arange(points) + 0.5) * (2 * np.pi / points)


@functools.lru_cache(maxsize=32)
def _sin_cos(orders: int, points: int) -> tuple[np.ndarray, np.ndarray]:
    """sin nθ_k and cos nθ_k, (orders, points), for n = 1, 3, 5, ... and the angles of :func:`_angles`."""
    nt = np.arange(1, 2 * orders, 2)[:, None] * _angles(points)[None, :]
    return np.sin(nt), np.cos(nt)


class _Sampled(NamedTuple):
    """The predicted error e(θ) = sum_n Im(E_n e^{jnθ}) sampled once for the peak and the reset count."""

    E: np.ndarray  # (orders, F), non-finite values as 0
    rows: np.ndarray  # the frequencies whose prediction has harmonics (none for a linear controller)
    theta: np.ndarray  # the angles of :func:`_angles`
    e: np.ndarray  # e(θ_k) at those frequencies, (rows, points)


def _sample(E: np.ndarray, points: int | None) -> _Sampled:
    """e at ``points`` angles (default max(256, 16 × the highest order)) for the frequencies with harmonics:
    sum_n (Re E_n sin nθ_k + Im E_n cos nθ_k), two real products (F, orders) @ (orders, points)."""
    E = np.nan_to_num(E)
    points = int(points or max(256, 16 * (2 * E.shape[0] - 1)))
    rows = np.flatnonzero(np.any(E[1:] != 0, axis=0))
    sin, cos = _sin_cos(E.shape[0], points)
    Er = E[:, rows]
    return _Sampled(E, rows, _angles(points), Er.real.T @ sin + Er.imag.T @ cos)


def _peak(s: _Sampled, newton: int) -> np.ndarray:
    out = np.abs(s.E[0])
    if not s.rows.size:
        return out
    Er = s.E[:, s.rows]
    best = np.abs(s.e).argmax(axis=1)
    peak = np.abs(s.e[np.arange(s.rows.size), best])
    th = s.theta[best]
    n = np.arange(1, 2 * s.E.shape[0], 2)[:, None]
    spacing = s.theta[1] - s.theta[0]
    for _ in range(newton):
        z = Er * np.exp(1j * n * th[None, :])
        d1, d2 = (n * z).sum(axis=0).real, -(n * n * z).sum(axis=0).imag
        with np.errstate(divide="ignore", invalid="ignore"):
            th = th - np.clip(np.where(d2 != 0, d1 / d2, 0.0), -spacing, spacing)
    refined = np.abs((Er * np.exp(1j * n * th[None, :])).sum(axis=0).imag)
    out[s.rows] = np.maximum(peak, refined)
    return out


def _resets(s: _Sampled) -> np.ndarray:
    out = np.where(s.E[0] != 0, 2.0, 0.0)  # a pure sine: 2; nothing: 0
    if s.rows.size:
        neg = np.signbit(s.e)
        out[s.rows] = np.count_nonzero(neg[:, 1:] != neg[:, :-1], axis=1) + (neg[:, 0] != neg[:, -1])
    return out


def peak_of_harmonics(E: np.ndarray, points: int | None = None, newton: int = 4) -> np.ndarray:
    """max over θ of |e(θ)|, e(θ) = sum_n Im(E_n e^{jnθ}); E has shape (orders, F) for n = 1, 3, 5, ...

    |E_1| where there are no harmonics; else the largest |e| of the sampled angles (:func:`_sample`), refined by
    ``newton`` Newton steps on e'(θ) = 0 (e' = Re sum n E_n e^{jnθ}, e'' = -Im sum n² E_n e^{jnθ}), each step within
    one sample spacing, keeping the sampled value where a step would lower it.
    """
    return _peak(_sample(E, points), newton)


def resets_per_period(E: np.ndarray, points: int | None = None) -> np.ndarray:
    """Zero crossings per period of e(θ) = sum_n Im(E_n e^{jnθ}); E has shape (orders, F) for n = 1, 3, 5, ...

    The resets a reset element triggered by e would make if e were the predicted signal: sign changes of e over
    the angles of :func:`_sample` (cyclic; by default 14 angles or more between crossings on average), the count
    the TU Delft ResetScope calls nrResets. A pure sine gives 2; 0 where e vanishes (or is not finite).
    """
    return _resets(_sample(E, points))


def peak_and_resets(E: np.ndarray, points: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`peak_of_harmonics` and :func:`resets_per_period` from one sampling of e(θ)."""
    s = _sample(E, points)
    return _peak(s, 4), _resets(s)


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
    f = np.asarray(freq_hz, float)
    w = 2 * np.pi * f
    orders = range(1, 2 * H.shape[0], 2)
    P1 = plant.freqresp(w)
    with np.errstate(divide="ignore", invalid="ignore"):
        e1 = 1.0 / (1.0 + H[0] * P1)  # E_1 = 1 / (1 + L_1)
        if target == "disturbance":
            e1 = -P1 * e1
        base = ResetStateSpace(sys.A, sys.B, sys.C, sys.D, (None,) * sys.n_states)  # the same controller, no reset
        nw = np.concatenate([n * w for n in orders if n > 1]) if H.shape[0] > 1 else np.zeros(0)
        C_bl = hosidf_w(base, nw, [1])[0].reshape(-1, w.size) if nw.size else np.zeros((0, w.size))
        out = {}
        for i, n in enumerate(orders):
            if n == 1:
                continue
            Pn = plant.freqresp(n * w)
            S_bl = 1.0 / (1.0 + C_bl[i - 1] * Pn)  # base-linear sensitivity at nw
            out[n] = -H[i] * Pn * S_bl * np.abs(e1) * np.exp(1j * n * np.angle(e1))  # E_n ([Saikumar2021])
    E = np.vstack([e1] + [out[n] for n in orders if n > 1])
    return ClosedLoop(f, target, e1, out, *peak_and_resets(E))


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
) -> list[list[CheckPoint]]:
    """Simulate a unit sine at each frequency until periodic steady state (all controllers × frequencies batched in
    the kernel, :func:`.steadystate.sine_steady_state`); compare the error peak and harmonics (FFT over a whole
    number of periods) with the prediction; count resets per period. ``[controller][frequency]``. ``max_settle_s``:
    one settling cap for all lanes instead of each controller's :func:`.steadystate.settle_cap_s`."""
    f = check_freq(freq_hz)
    systems = [scaled_system(c, plant)[0] for c in controllers]
    sims = steadystate.sine_steady_state(
        systems, plant, f, target, harmonics, fs_hz, max_settle_s=max_settle_s, threads=threads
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
) -> list[CheckPoint]:
    """:func:`check_many` for one controller."""
    return check_many([controller], plant, freq_hz, harmonics, target, fs_hz)[0]
