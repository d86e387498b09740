"""Closed-loop simulation of reset control loops: scenarios, the driver and the metrics.

The sampled loop itself (10 kHz, Tustin controller with reset on a sign change of e, exact ZOH plant with its delay)
and its compiled kernel are in :mod:`resetlab.core.discrete`. :func:`simulate` normalises each controller on the
plant when it asks to be, runs the scenario, and reports the metrics (RMS and max of e over the steady-state window,
resets, step metrics) with the decimated signals and the cumulative PSD of e.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from . import cancel
from .blocks import ResetStateSpace
from .controller import Controller
from .discrete import (
    ControllerBank,
    DiscreteController,
    DiscretePlant,
    LoopState,
    Signals,
    discretise_controller,
    discretise_plant,
    pad_controllers,
    run_bank,
    run_kernel,
)
from .errors import ResetLabError
from .hidden import hidden_state_metrics
from .loop import scaled_system
from .plants import Plant

# with the discrete loop's names (resetlab.core.discrete), which callers import from here too
__all__ = [
    "FS_HZ",
    "MAX_SAMPLES",
    "SAMPLE_BUDGET_MESSAGE",
    "SIGNALS",
    "DiscreteController",
    "DiscretePlant",
    "Scenario",
    "SimResult",
    "check_sample_budget",
    "cumulative_psd",
    "decimate_minmax",
    "discretise_controller",
    "discretise_plant",
    "run_kernel",
    "sample_spectrum",
    "simulate",
    "step_metrics",
]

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
        import scipy.signal as sig  # where first used (see blocks.py)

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
    metrics: dict[str, float | int | bool | None]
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
    import scipy.signal as sig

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

CHUNK_OPS = 50_000_000
"""kernel multiply-adds per chunk of :func:`run_chunked` (about 0.05 s): the cancellation check's granularity"""


def run_chunked(
    dcs: Sequence[DiscreteController],
    dp: DiscretePlant,
    ref: np.ndarray,
    dist: np.ndarray,
    noise: np.ndarray,
    q_um: float,
    limit: np.ndarray,
    k0: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`run_kernel` of every controller on the one scenario (row 0 of ``ref``, ``dist``, ``noise``) in chunks
    of about :data:`CHUNK_OPS` multiply-adds, the loop state carried from one to the next, with
    :func:`.cancel.check` between them; the lanes that ran away stop. The same (e, y, u, stats) as one call."""
    J, N = len(dcs), ref.shape[1]
    bank = pad_controllers(dcs)
    ops = bank.Ad.shape[1] ** 2 + dp.Phi.shape[0] ** 2 + 16
    step = max(10_000, CHUNK_OPS // (ops * J))
    if step >= N:
        return run_kernel(dcs, dp, np.zeros(J, np.int64), ref, dist, noise, q_um, limit, k0, True)
    e, y, u = np.zeros((J, N)), np.zeros((J, N)), np.zeros((J, N))
    stats = np.zeros((J, 7))
    stats[:, 4] = 1.0
    carry = LoopState.zeros(J, bank.Ad.shape[1], dp)
    active = np.arange(J)
    for a in range(0, N, step):
        cancel.check()
        b = min(a + step, N)
        chunk = Signals(
            np.zeros(active.size, np.int64),
            np.ascontiguousarray(ref[:, a:b]),
            np.ascontiguousarray(dist[:, a:b]),
            np.ascontiguousarray(noise[:, a:b]),
            limit,
        )
        state = LoopState(*(np.ascontiguousarray(x[active]) for x in carry))
        ce, cy, cu, st, state = run_bank(
            ControllerBank(*(x[active] for x in bank)), dp, chunk, q_um, max(k0 - a, 0), True, carry=state
        )
        for x, v in zip(carry, state, strict=True):
            x[active] = v
        e[active, a:b], y[active, a:b], u[active, a:b] = ce, cy, cu
        stats[active, 0] += st[:, 0]
        stats[active, 1] = np.maximum(stats[active, 1], st[:, 1])
        stats[active, 2] += st[:, 2]
        stats[active, 3] += st[:, 3]
        stats[active, 5] += st[:, 5]
        stats[active, 6] = np.maximum(stats[active, 6], st[:, 6])
        ran_away = (st[:, 4] == 0) | (st[:, 3] < b - a)
        stats[active[ran_away], 4] = 0.0
        active = active[~ran_away]
        if not active.size:
            break
    return e, y, u, stats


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
    min_reset_interval_s: float = 0.0,
) -> list[SimResult]:
    """Simulate each controller (normalised to its w_c on ``plant`` when asked) in closed loop.

    The reset follows the controller's trigger (e, or e_s = C_s e for a shaped reset); ``min_reset_interval_s``:
    no reset within that time of the previous one (time regularisation, 0: none).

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
    dcs = [discretise_controller(s, fs_hz, min_reset_interval_s) for s, _ in scaled]
    ref, dist, noise, limit = _scenario_arrays([scenario], fs_hz, noise_rms_um, noise_seed)
    N = ref.shape[1]
    if N < 2:
        raise ResetLabError(f"duration_s × fs_hz gives {N} samples; at least 2 are needed", "scenario.duration_s")
    check_sample_budget(N * len(dcs), "scenario.duration_s")
    settle = scenario.default_settle_s() if settle_s is None else float(settle_s)
    if not (np.isfinite(settle) and 0 <= settle < scenario.duration):
        raise ResetLabError("settle_s must be >= 0 and shorter than the scenario", "settle_s")
    k0 = round(settle * fs_hz)
    e, y, u, stats = run_chunked(dcs, dp, ref, dist, noise, quantization_um, limit, k0)
    t = np.arange(N) / fs_hz
    runs = [(scaled[j][0], dcs[j], e[j, : int(stats[j, 3])]) for j in range(len(dcs))]
    if N * len(dcs) > 1_000_000 and len(dcs) > 1:  # the re-runs release the GIL: two at a time
        with ThreadPoolExecutor(2) as ex:
            hidden = list(ex.map(lambda a: hidden_state_metrics(*a), runs))
    else:
        hidden = [hidden_state_metrics(*a) for a in runs]
    out = []
    for j, c in enumerate(controllers):
        done = int(stats[j, 3])
        stable = bool(stats[j, 4]) and done == N
        win = max(done - k0, 0)
        has_reset = bool(dcs[j].is_reset.any())
        metrics: dict[str, float | int | bool | None] = {
            "rms": float(np.sqrt(stats[j, 0] / win)) if win else None,
            "max": float(stats[j, 1]) if win else None,
            "resets": int(stats[j, 2]) if has_reset else 0,
            "resets_in_window": int(stats[j, 5]) if has_reset else 0,
            "controller_state_peak": float(stats[j, 6]),  # max over the run of ||x_c||_inf, after resets
            **hidden[j],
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
