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

from dataclasses import dataclass

import numpy as np

from .blocks import ResetStateSpace
from .controller import Controller
from .describing import check_freq, hosidf_w
from .loop import scaled_system
from .plants import Plant
from .simulate import FS_HZ, Scenario, simulate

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

    @property
    def pseudo_sensitivity_db(self) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return 20 * np.log10(self.pseudo_sensitivity)


def peak_of_harmonics(E: np.ndarray, points: int = 256) -> np.ndarray:
    """max over theta of |sum_n Im(E_n e^{j n theta})|; E has shape (orders, F) for n = 1, 3, 5, ...

    Sampled on ``points`` angles, then refined on a fine grid (1/64 of a step) around each maximum; e^{jn theta}
    from powers of e^{j theta} (relative error ~1e-9).
    """
    orders = E.shape[0]
    step = 2 * np.pi / points

    def signal(theta):  # theta (F, K) -> |s| (F, K), with e^{jn theta} = z (z^2)^((n-1)/2)
        z = np.exp(1j * theta)
        z2 = z * z
        zn = z.copy()
        acc = E[0][:, None] * zn
        for k in range(1, orders):
            zn *= z2
            acc += E[k][:, None] * zn
        return np.abs(acc.imag)

    n = np.arange(1, 2 * orders, 2)
    basis = np.exp(1j * n[:, None] * (np.arange(points) * step)[None, :])  # (orders, points), shared by all F
    i = np.abs((E.T @ basis).imag).argmax(axis=1)
    fine = (i * step)[:, None] + np.linspace(-step, step, 129)[None, :]
    return signal(fine).max(axis=1)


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
    return ClosedLoop(f, target, e1, out, peak_of_harmonics(E))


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


def _periods_window(f_hz: float, fs_hz: float, min_periods: int) -> int:
    """Number of samples of a window holding an integer number (>= min_periods) of periods, if any."""
    for p in range(min_periods, min_periods + 2000):
        n = p * fs_hz / f_hz
        if abs(n - round(n)) < 1e-9:
            return round(n)
    return round(min_periods * fs_hz / f_hz)


def _check_run(f_hz: float, fs_hz: float, periods: int) -> tuple[float, int, float]:
    """(settling time, window samples, duration) of the simulation that checks frequency f_hz."""
    settle = max(1.0, 30.0 / f_hz)
    n_win = _periods_window(f_hz, fs_hz, periods)
    return settle, n_win, settle + n_win / fs_hz


def check_samples(freq_hz, fs_hz: float = FS_HZ, periods: int = 20) -> int:
    """Samples :func:`check` simulates per controller."""
    return int(sum(round(_check_run(float(f), fs_hz, periods)[2] * fs_hz) for f in check_freq(freq_hz)))


def check(
    controller: Controller,
    plant: Plant,
    freq_hz,
    harmonics: int = 9,
    target: str = "reference",
    fs_hz: float = FS_HZ,
    periods: int = 20,
) -> list[CheckPoint]:
    """Simulate a unit sine at each frequency; compare the steady-state error peak and harmonics (FFT over an
    integer number of periods) with the prediction; count resets per period."""
    f = check_freq(freq_hz)
    pred = closed_loop(controller, plant, f, harmonics, target)
    out = []
    for k, fk in enumerate(f):
        settle, n_win, duration = _check_run(float(fk), fs_hz, periods)
        r = simulate(
            [controller],
            plant,
            Scenario("sine", target, 1.0, float(fk), duration_s=duration),
            fs_hz=fs_hz,
            settle_s=settle,
            max_points=None,
        )[0]
        if not r.stable:
            out.append(
                CheckPoint(
                    float(fk),
                    float(pred.pseudo_sensitivity[k]),
                    float("nan"),
                    float("nan"),
                    float("nan"),
                    False,
                    {},
                    {},
                    False,
                )
            )
            continue
        assert r.e is not None  # simulate() returns e unless asked not to
        e = r.e[-n_win:]
        spec = np.fft.rfft(e) / n_win
        periods_in = n_win * fk / fs_hz
        sim_h = {}
        for n in range(1, harmonics + 1, 2):
            b = round(n * periods_in)
            if b < spec.size:
                sim_h[n] = complex(2j * spec[b])  # e ≈ sum Im(E_n e^{jnwt})  =>  E_n = 2j a_n
        pred_h = {1: complex(pred.e1[k])} | {n: complex(v[k]) for n, v in pred.harmonics.items()}
        sim_peak = float(np.abs(e).max())
        resets = r.metrics["resets_in_window"] / ((duration - settle) * fk)
        linear = controller.system.is_linear
        out.append(
            CheckPoint(
                float(fk),
                float(pred.pseudo_sensitivity[k]),
                sim_peak,
                float(20 * np.log10(sim_peak / pred.pseudo_sensitivity[k])),
                float(resets),
                bool(linear or abs(resets - 2.0) < 0.05),
                pred_h,
                sim_h,
                True,
            )
        )
    return out
