"""Discrete closed-loop simulation of reset control loops, as they run on a 10 kHz FPGA.

Loop (per sample k, fs = 1/T):
    y_k   = C_p x_p + D_p v(kT^-)                plant output; v is the held input applied just before kT
    y_m   = Q(y_k + n_k)                         measured output: seeded noise, encoder quantisation Q
    e_k   = r_k - y_m                            reference at the summing junction
    x_k   = A_d x_{k-1} + B_t (e_k + e_{k-1})    controller, Tustin (trapezoidal) on the physical state x
    x_r  <- gamma x_r   if e changed sign         reset before u is computed (paper eq. 1, A_R)
    u_k   = C x_k + D e_k
    x_p  <- Phi x_p + G_1 u_{k-d-1} + G_0 u_{k-d} + G_w w_k   plant, exact ZOH with delay (d + eps) T

The controller is discretised with Tustin written on x itself: python-control's ``c2d(..., "tustin")``
realises the same transfer function but in shifted coordinates, where resetting a state would not be
the reset of x. The plant is discretised exactly (zero-order hold) including its delay with the
fractional part eps handled by the modified z-transform ([Franklin1998], §4.3.4):
G_0 = int_0^{(1-eps)T} e^{As} ds B, G_1 = e^{A(1-eps)T} int_0^{eps T} e^{As} ds B. The model's delay tau is the
loop's total delay; the hold contributes T/2 of it, so the discrete plant carries tau - T/2 and the sampled loop
matches the continuous model (tested: |S| within 1 % up to 150 Hz).
The disturbance w enters at the plant input, held, without the actuation delay.

References
----------
.. [Franklin1998] G. F. Franklin, J. D. Powell, M. L. Workman, "Digital Control of Dynamic Systems", 3rd ed.,
   Addison-Wesley, 1998.
.. [VanLoan1978] C. F. Van Loan, "Computing integrals involving the matrix exponential", IEEE Transactions on
   Automatic Control 23(3), 395-404, 1978.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import NamedTuple

import numba
import numpy as np
import scipy.linalg as sla
import scipy.signal as sig

from .blocks import ResetStateSpace
from .controller import Controller
from .errors import ResetLabError
from .loop import scaled_system
from .plants import Plant

FS_HZ = 10_000.0
MAX_SAMPLES = 30_000_000  # simulated samples per request (duration × fs × controllers)
#: :func:`check_sample_budget`'s message, a :meth:`str.format` template with ``samples`` and ``limit``
SAMPLE_BUDGET_MESSAGE = "{samples:,} simulated samples exceed the limit of {limit:,} per request"


def check_sample_budget(samples: int, field: str, message: str = SAMPLE_BUDGET_MESSAGE) -> None:
    """Raise ``ResetLabError(message, field)`` when ``samples`` exceeds :data:`MAX_SAMPLES`.

    ``message`` is a :meth:`str.format` template with the fields ``samples`` and ``limit`` (e.g. ``{samples:,}``), so
    each caller says what was counted and what to change.
    """
    if samples > MAX_SAMPLES:
        raise ResetLabError(message.format(samples=samples, limit=MAX_SAMPLES), field)


# --------------------------------------------------------------------------------------------
# Discretisation


@dataclass(frozen=True)
class DiscreteController:
    Ad: np.ndarray
    Bt: np.ndarray  # (I - AT/2)^-1 B T/2, multiplies e_k + e_{k-1}
    C: np.ndarray
    D: float
    gamma: np.ndarray  # per state: gamma for reset states, 1.0 for linear ones
    is_reset: np.ndarray


def discretise_controller(sys: ResetStateSpace, fs_hz: float) -> DiscreteController:
    """Tustin on the physical state: x_k = (I - AT/2)^-1 [(I + AT/2) x_{k-1} + B T/2 (e_k + e_{k-1})]."""
    T = 1.0 / fs_hz
    n = sys.n_states
    M = np.eye(n) - sys.A * T / 2
    Ad = np.linalg.solve(M, np.eye(n) + sys.A * T / 2)
    Bt = np.linalg.solve(M, sys.B[:, 0] * T / 2)
    gamma = np.ones(n)
    is_reset = np.zeros(n, bool)
    for i in sys.reset_indices:
        gamma[i] = sys.reset[i]
        is_reset[i] = True
    return DiscreteController(Ad, Bt, sys.C[0].copy(), float(sys.D[0, 0]), gamma, is_reset)


class DiscretePlant(NamedTuple):
    """The plant sampled with a zero-order hold and its delay (d + eps) T; a NamedTuple, so the kernel takes it whole.

    x_p <- Phi x_p + G1 u_{k-d-1} + G0 u_{k-d} + Gw w_k,  y = C x_p + D v.
    """

    Phi: np.ndarray
    G0: np.ndarray
    G1: np.ndarray
    Gw: np.ndarray
    C: np.ndarray
    D: float
    delay_samples: int  # d
    delay_frac: float  # eps


class ControllerBank(NamedTuple):
    """J discrete controllers (:class:`DiscreteController`) zero-padded to a common state count n, for the kernel."""

    n_states: np.ndarray  # (J,) int64: the states of each controller
    Ad: np.ndarray  # (J, n, n)
    Bt: np.ndarray  # (J, n)
    C: np.ndarray  # (J, n)
    D: np.ndarray  # (J,)
    gamma: np.ndarray  # (J, n): gamma for reset states, 1 for linear ones
    is_reset: np.ndarray  # (J, n) bool

    def rows(self, sl: slice) -> ControllerBank:
        return ControllerBank(*(a[sl] for a in self))


class Signals(NamedTuple):
    """The kernel's inputs: job j runs scenario ``scenario[j]``, a row of the (S, N) arrays."""

    scenario: np.ndarray  # (J,) int64
    ref: np.ndarray  # (S, N) reference, µm
    dist: np.ndarray  # (S, N) disturbance at the plant input, V
    noise: np.ndarray  # (S, N) measurement noise, µm
    limit: np.ndarray  # (S,) |y| beyond which a run counts as unstable


class Outputs(NamedTuple):
    """The kernel's outputs, written in place; ``e``, ``y``, ``u`` are (J, N) or (J, 0) when not stored."""

    e: np.ndarray
    y: np.ndarray
    u: np.ndarray
    stats: np.ndarray  # (J, 6), see _run_batch
    u_hist: np.ndarray  # (N,) scratch: the controller output history of the running job


def _zoh_integrals(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """(e^{Ah}, int_0^h e^{As} ds B) from one matrix exponential of [[A, B], [0, 0]] h ([VanLoan1978])."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A * h
    M[:n, n] = B * h
    E = sla.expm(M)
    return E[:n, :n], E[:n, n]


def discretise_plant(plant: Plant, fs_hz: float) -> DiscretePlant:
    import control

    tf_rational, delay_s = plant.simulation_model()  # raises PlantError for an FRF
    ss = control.ss(tf_rational)
    A, B = np.asarray(ss.A, float), np.asarray(ss.B, float)[:, 0]
    C, D = np.asarray(ss.C, float)[0], float(np.asarray(ss.D)[0, 0])
    T = 1.0 / fs_hz
    delay = max(delay_s - T / 2, 0.0)  # the hold supplies T/2 of the model's delay
    d = int(np.floor(delay / T + 1e-12))
    eps = delay / T - d
    if eps < 1e-12:
        eps = 0.0
    Phi, Gw = _zoh_integrals(A, B, T)
    E0, G0 = _zoh_integrals(A, B, (1 - eps) * T)
    _, Ieps = _zoh_integrals(A, B, eps * T)
    G1 = E0 @ Ieps
    return DiscretePlant(Phi, G0, G1, Gw, C, D, d, eps)


# --------------------------------------------------------------------------------------------
# The compiled kernel


@numba.njit(cache=True, nogil=True)
def _run_batch(bank, plant, signals, out, q_um, k_window, store):
    """Run J jobs (controller j of ``bank`` on scenario ``signals.scenario[j]``) of N samples each; no allocation
    inside the loop. ``q_um``: quantisation step (0: none); ``k_window``: first sample of the metrics window;
    ``store``: write e, y, u to ``out``.

    out.stats[j] = (sum e^2 over the window, max |e| over the window, resets, samples run, stable, resets in window)
    """
    nst, Ad, Bt, Cc, Dc, gam, rst = bank
    Phi, G0, G1, Gw, Cp, Dp, delay = plant.Phi, plant.G0, plant.G1, plant.Gw, plant.C, plant.D, plant.delay_samples
    scn, ref, dist, noise, limit = signals
    e_out, y_out, u_out, stats, u_hist = out
    J = Ad.shape[0]
    npl = Phi.shape[0]
    N = ref.shape[1]
    xc = np.zeros(Ad.shape[1])
    xn = np.zeros(Ad.shape[1])
    xp = np.zeros(npl)
    xq = np.zeros(npl)
    for j in range(J):
        s = scn[j]
        nc = nst[j]
        for i in range(nc):
            xc[i] = 0.0
        for i in range(npl):
            xp[i] = 0.0
        for k in range(N):
            u_hist[k] = 0.0
        e_prev = 0.0
        sum2 = 0.0
        emax = 0.0
        resets = 0
        resets_w = 0
        stable = 1.0
        done = N
        for k in range(N):
            # plant output with the inputs held just before kT
            v = 0.0
            kk = k - 1 - delay
            if kk >= 0:
                v = u_hist[kk]
            if k >= 1:
                v += dist[s, k - 1]
            y = Dp * v
            for i in range(npl):
                y += Cp[i] * xp[i]
            ym = y + noise[s, k]
            if q_um > 0.0:
                ym = q_um * np.round(ym / q_um)
            e = ref[s, k] - ym
            # controller: trapezoidal step, then reset on a sign change of e
            # (signals are zero before t = 0: e_{-1} = 0, x_{-1} = 0)
            for i in range(nc):
                acc = Bt[j, i] * (e + e_prev)
                for m in range(nc):
                    acc += Ad[j, i, m] * xc[m]
                xn[i] = acc
            for i in range(nc):
                xc[i] = xn[i]
            if (e * e_prev < 0.0) or (e == 0.0 and e_prev != 0.0):
                for i in range(nc):
                    if rst[j, i]:
                        xc[i] *= gam[j, i]
                resets += 1
                if k >= k_window:
                    resets_w += 1
            u = Dc[j] * e
            for i in range(nc):
                u += Cc[j, i] * xc[i]
            if not (np.isfinite(u) and np.isfinite(y)) or abs(y) > limit[s] or abs(u) > 1e12:
                stable = 0.0
                done = k
                break
            u_hist[k] = u
            if store:
                e_out[j, k] = e
                y_out[j, k] = y
                u_out[j, k] = u
            if k >= k_window:
                sum2 += e * e
                if abs(e) > emax:
                    emax = abs(e)
            e_prev = e
            # plant state update (ZOH with delay d + eps, disturbance held at the input)
            u0 = 0.0
            u1 = 0.0
            if k - delay >= 0:
                u0 = u_hist[k - delay]
            if k - delay - 1 >= 0:
                u1 = u_hist[k - delay - 1]
            w = dist[s, k]
            for i in range(npl):
                acc = G0[i] * u0 + G1[i] * u1 + Gw[i] * w
                for m in range(npl):
                    acc += Phi[i, m] * xp[m]
                xq[i] = acc
            for i in range(npl):
                xp[i] = xq[i]
        stats[j, 0] = sum2
        stats[j, 1] = emax
        stats[j, 2] = resets
        stats[j, 3] = done
        stats[j, 4] = stable
        stats[j, 5] = resets_w


# --------------------------------------------------------------------------------------------
# Scenarios


@dataclass(frozen=True)
class Scenario:
    """A test signal. ``kind``: "step" | "sine" | "noise"; ``target``: "reference" | "disturbance".

    Units: reference in µm, disturbance in V at the plant input. ``noise`` is seeded white noise through a
    4th-order Butterworth band-pass (``scipy.signal.butter(4, band_hz)``), scaled to ``rms``.
    """

    kind: str = "step"
    target: str = "reference"
    amplitude: float = 1.0
    freq_hz: float = 10.0
    rms: float = 1.0
    band_hz: tuple[float, float] = (0.5, 30.0)
    duration_s: float | None = None
    seed: int = 0

    def __post_init__(self):
        if self.kind not in ("step", "sine", "noise"):
            raise ResetLabError(f"scenario kind must be step, sine or noise, got {self.kind!r}", "scenario.kind")
        if self.target not in ("reference", "disturbance"):
            raise ResetLabError(
                f"scenario target must be reference or disturbance, got {self.target!r}", "scenario.target"
            )
        for name in ("amplitude", "freq_hz", "rms"):
            v = getattr(self, name)
            if not np.isfinite(v):
                raise ResetLabError(f"{name} must be finite", f"scenario.{name}")
        if self.kind == "sine" and self.freq_hz <= 0:
            raise ResetLabError("freq_hz must be positive", "scenario.freq_hz")
        lo, hi = self.band_hz
        if not (0 < lo < hi):
            raise ResetLabError("band_hz must be (low, high) with 0 < low < high", "scenario.band_hz")
        if self.duration_s is not None and not (np.isfinite(self.duration_s) and self.duration_s > 0):
            raise ResetLabError("duration_s must be positive", "scenario.duration_s")

    @property
    def duration(self) -> float:
        if self.duration_s is not None:
            return float(self.duration_s)
        return 0.1 if self.kind == "step" else 60.0

    def default_settle_s(self) -> float:
        """Steady-state window start: the larger of 1 s and two periods (sine); 0 for a step."""
        if self.kind == "step":
            return 0.0
        if self.kind == "sine":
            return min(max(1.0, 2.0 / self.freq_hz), 0.5 * self.duration)
        return min(1.0, 0.5 * self.duration)

    def signal(self, fs_hz: float) -> np.ndarray:
        n = round(self.duration * fs_hz)
        t = np.arange(n) / fs_hz
        if self.kind == "step":
            return np.full(n, float(self.amplitude))
        if self.kind == "sine":
            return self.amplitude * np.sin(2 * np.pi * self.freq_hz * t)
        lo, hi = self.band_hz
        if hi >= fs_hz / 2:
            raise ResetLabError(f"band_hz upper edge must be below fs/2 = {fs_hz / 2:g} Hz", "scenario.band_hz")
        sos = sig.butter(4, [lo, hi], btype="bandpass", fs=fs_hz, output="sos")
        warm = round(max(2.0, 5.0 / lo) * fs_hz)  # let the filter settle before the record starts
        white = np.random.default_rng(self.seed).standard_normal(n + warm)
        x = sig.sosfilt(sos, white)[warm:]
        std = float(np.sqrt(np.mean(x**2))) if n else 1.0
        return x * (self.rms / std) if std > 0 else x


# --------------------------------------------------------------------------------------------
# Results and metrics


@dataclass
class SimResult:
    id: str | None
    name: str
    stable: bool
    metrics: dict[str, float | int | None]
    t_s: np.ndarray
    e: np.ndarray | None  # None: not asked for (``signals``)
    y: np.ndarray | None
    u: np.ndarray | None
    cumulative_psd: dict[str, np.ndarray] | None = field(default_factory=dict)
    gain_scale: float = 1.0


def step_metrics(t: np.ndarray, y: np.ndarray, r_final: float) -> dict[str, float | None]:
    """Overshoot %, rise time 10–90 %, settling time 2 % of a step response y toward r_final."""
    if r_final == 0 or y.size < 2:
        return {"overshoot_pct": None, "rise_time_s": None, "settling_time_s": None}
    yn = y / r_final
    overshoot = max(0.0, float(yn.max() - 1.0) * 100)
    i10 = np.flatnonzero(yn >= 0.1)
    i90 = np.flatnonzero(yn >= 0.9)
    rise = float(t[i90[0]] - t[i10[0]]) if i10.size and i90.size else None
    outside = np.flatnonzero(np.abs(yn - 1.0) > 0.02)
    if outside.size == 0:
        settle = 0.0
    elif outside[-1] == yn.size - 1:
        settle = None  # not settled within the run
    else:
        settle = float(t[outside[-1] + 1])
    return {"overshoot_pct": overshoot, "rise_time_s": rise, "settling_time_s": settle}


def cumulative_psd(e: np.ndarray, fs_hz: float) -> dict[str, np.ndarray]:
    """Cumulative PSD of e (Welch, Hann, 50 % overlap, mean removed): its final value is the variance."""
    if e.size < 16:
        return {"freq_hz": np.zeros(0), "value": np.zeros(0)}
    nper = int(min(e.size, max(256, 2 ** int(np.floor(np.log2(fs_hz * 4))))))  # ~4 s segments
    f, p = sig.welch(e, fs=fs_hz, nperseg=nper)
    df = f[1] - f[0]
    return {"freq_hz": f, "value": np.cumsum(p) * df}


def sample_spectrum(max_points: int, cpsd: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """At most ``max_points`` points of a cumulative spectrum, at log-spaced frequencies.

    Welch's grid is uniform (16 385 points at 10 kHz) and a log plot shows its top decade in a tenth of its width.
    The points kept are exact values; the first (DC) and the last (the variance) are always among them.
    """
    f, v = cpsd["freq_hz"], cpsd["value"]
    if f.size <= max_points:
        return cpsd
    keep = np.unique(np.concatenate([[0], np.geomspace(1, f.size - 1, max_points - 1).round().astype(int)]))
    return {"freq_hz": f[keep], "value": v[keep]}


def decimate_minmax(max_points: int, t: np.ndarray, *signals: np.ndarray) -> tuple[np.ndarray, ...]:
    """At most ``max_points`` samples, keeping in every bucket the samples where each signal is min and max."""
    n = t.size
    per = 2 * len(signals)
    if n <= max_points or max_points < per:
        return (t, *signals)
    buckets = max(1, max_points // per)
    edges = np.linspace(0, n, buckets + 1).astype(int)
    width = int(np.max(np.diff(edges)))
    pad = buckets * width - n
    idx = []
    for s in signals:
        padded = np.concatenate([s, np.full(pad, s[-1])]) if pad > 0 else s
        # equal-width buckets over the padded array, then clip indices to the data
        m = padded[: buckets * width].reshape(buckets, width)
        base = np.arange(buckets) * width
        idx.append(np.minimum(base + m.argmin(1), n - 1))
        idx.append(np.minimum(base + m.argmax(1), n - 1))
    keep = np.unique(np.concatenate([*idx, np.array([0, n - 1])]))
    return (t[keep], *(s[keep] for s in signals))


# --------------------------------------------------------------------------------------------
# Driver


def _pad_controllers(dcs: Sequence[DiscreteController]) -> ControllerBank:
    J = len(dcs)
    n = max(1, max(d.Ad.shape[0] for d in dcs))
    nst = np.array([d.Ad.shape[0] for d in dcs], np.int64)
    Ad = np.zeros((J, n, n))
    Bt = np.zeros((J, n))
    Cc = np.zeros((J, n))
    Dc = np.zeros(J)
    gam = np.ones((J, n))
    rst = np.zeros((J, n), np.bool_)
    for j, d in enumerate(dcs):
        k = d.Ad.shape[0]
        Ad[j, :k, :k], Bt[j, :k], Cc[j, :k], Dc[j] = d.Ad, d.Bt, d.C, d.D
        gam[j, :k], rst[j, :k] = d.gamma, d.is_reset
    return ControllerBank(nst, Ad, Bt, Cc, Dc, gam, rst)


def run_kernel(
    dcs: Sequence[DiscreteController],
    dp: DiscretePlant,
    scn: np.ndarray,
    ref: np.ndarray,
    dist: np.ndarray,
    noise: np.ndarray,
    q_um: float,
    limit: np.ndarray,
    k_window: int,
    store: bool,
    threads: int = 1,
):
    """Run the compiled kernel for jobs (controller dcs[j], scenario scn[j]); optionally on several threads."""
    J, N = len(dcs), ref.shape[1]
    shape = (J, N) if store else (J, 0)
    e_out, y_out, u_out = np.zeros(shape), np.zeros(shape), np.zeros(shape)
    stats = np.zeros((J, 6))
    bank = _pad_controllers(dcs)
    signals = Signals(scn, ref, dist, noise, limit)

    def part(sl):
        outputs = Outputs(e_out[sl], y_out[sl], u_out[sl], stats[sl], np.zeros(N))
        _run_batch(bank.rows(sl), dp, signals._replace(scenario=scn[sl]), outputs, float(q_um), int(k_window), store)

    if threads > 1 and J > 1:
        chunks = np.array_split(np.arange(J), min(threads, J))
        with ThreadPoolExecutor(len(chunks)) as ex:
            list(ex.map(part, [slice(c[0], c[-1] + 1) for c in chunks]))
    else:
        part(slice(0, J))
    return e_out, y_out, u_out, stats


def _scenario_arrays(scenarios: Sequence[Scenario], fs_hz: float, noise_rms_um: float, noise_seed: int):
    sigs = [s.signal(fs_hz) for s in scenarios]
    N = max(len(x) for x in sigs)
    ref = np.zeros((len(sigs), N))
    dist = np.zeros((len(sigs), N))
    for i, (s, x) in enumerate(zip(scenarios, sigs, strict=True)):
        (ref if s.target == "reference" else dist)[i, : len(x)] = x
    noise = np.zeros((len(sigs), N))
    if noise_rms_um > 0:
        noise[:] = np.random.default_rng(noise_seed).standard_normal(N) * noise_rms_um
    # runaway: the output exceeds a million times the largest input scale
    limit = 1e6 * np.maximum(1.0, np.maximum(np.abs(ref).max(1), np.abs(dist).max(1)))
    return ref, dist, noise, limit


def _check_common(fs_hz: float, quantization_um: float, noise_rms_um: float):
    if not (np.isfinite(fs_hz) and 100.0 <= fs_hz <= 1e6):
        raise ResetLabError("fs_hz must be between 100 Hz and 1 MHz", "fs_hz")
    if not (np.isfinite(quantization_um) and quantization_um >= 0):
        raise ResetLabError("quantization_um must be >= 0", "quantization_um")
    if not (np.isfinite(noise_rms_um) and noise_rms_um >= 0):
        raise ResetLabError("noise_rms_um must be >= 0", "noise_rms_um")


SIGNALS = ("e", "y", "u", "cumulative_psd")


def simulate(
    controllers: Sequence[Controller | ResetStateSpace],
    plant: Plant,
    scenario: Scenario,
    fs_hz: float = FS_HZ,
    settle_s: float | None = None,
    quantization_um: float = 0.0,
    noise_rms_um: float = 0.0,
    noise_seed: int = 0,
    max_points: int | None = 5000,
    signals: Sequence[str] = SIGNALS,
) -> list[SimResult]:
    """Simulate each controller (normalised to its w_c on ``plant`` when asked) in closed loop.

    ``signals`` selects what the results carry besides the metrics (a subset of :data:`SIGNALS`); the
    decimation to ``max_points`` keeps the extrema of the time signals asked for, and t_s is empty if none is; the
    cumulative PSD keeps at most ``max_points`` log-spaced frequencies (:func:`sample_spectrum`).
    """
    _check_common(fs_hz, quantization_um, noise_rms_um)
    unknown = set(signals) - set(SIGNALS)
    if unknown:
        raise ResetLabError(f"unknown signals {sorted(unknown)}; known: {', '.join(SIGNALS)}", "signals")
    dp = discretise_plant(plant, fs_hz)
    scaled = [scaled_system(c, plant) for c in controllers]
    dcs = [discretise_controller(s, fs_hz) for s, _ in scaled]
    ref, dist, noise, limit = _scenario_arrays([scenario], fs_hz, noise_rms_um, noise_seed)
    N = ref.shape[1]
    if N < 2:
        raise ResetLabError(f"duration_s × fs_hz gives {N} samples; at least 2 are needed", "scenario.duration_s")
    check_sample_budget(N * len(dcs), "scenario.duration_s")
    settle = scenario.default_settle_s() if settle_s is None else float(settle_s)
    if not (np.isfinite(settle) and 0 <= settle < scenario.duration):
        raise ResetLabError("settle_s must be >= 0 and shorter than the scenario", "settle_s")
    k0 = round(settle * fs_hz)
    e, y, u, stats = run_kernel(
        dcs, dp, np.zeros(len(dcs), np.int64), ref, dist, noise, quantization_um, limit, k0, True
    )
    t = np.arange(N) / fs_hz
    out = []
    for j, c in enumerate(controllers):
        done = int(stats[j, 3])
        stable = bool(stats[j, 4]) and done == N
        win = max(done - k0, 0)
        has_reset = bool(dcs[j].is_reset.any())
        metrics: dict[str, float | int | None] = {
            "rms": float(np.sqrt(stats[j, 0] / win)) if win else None,
            "max": float(stats[j, 1]) if win else None,
            "resets": int(stats[j, 2]) if has_reset else 0,
            "resets_in_window": int(stats[j, 5]) if has_reset else 0,
            "overshoot_pct": None,
            "rise_time_s": None,
            "settling_time_s": None,
        }
        if scenario.kind == "step" and scenario.target == "reference" and stable:
            metrics.update(step_metrics(t[:done], y[j, :done], scenario.amplitude))
        cpsd = None
        if "cumulative_psd" in signals:
            cpsd = cumulative_psd(e[j, k0:done], fs_hz) if stable else {"freq_hz": np.zeros(0), "value": np.zeros(0)}
            if max_points is not None:
                cpsd = sample_spectrum(max_points, cpsd)
        series = {"e": e[j, :done], "y": y[j, :done], "u": u[j, :done]}
        asked = [k for k in ("e", "y", "u") if k in signals]
        tt = t[:done] if asked else np.zeros(0)
        kept = [series[k] for k in asked]
        if max_points is not None and asked:
            tt, *kept = decimate_minmax(max_points, tt, *kept)
        picked = dict(zip(asked, kept, strict=True))
        name = c.name if isinstance(c, Controller) else "controller"
        cid = c.id if isinstance(c, Controller) else None
        out.append(
            SimResult(
                cid, name, stable, metrics, tt, picked.get("e"), picked.get("y"), picked.get("u"), cpsd, scaled[j][1]
            )
        )
    return out
