"""The reset-trigger design helper: a first-order C_s that restores two resets per period over a band.

A reset element triggered by e resets at every zero crossing of e. In closed loop at low frequencies e carries large
odd harmonics (the reset's own, fed back through the loop), which add zero crossings: more than two resets per
period, and the closed-loop HOSIDF (which assumes two) and the loop's performance both suffer. A shaped reset
resets when e_s = C_s(s)·e crosses zero instead ([Zhang2024]); for e = Σ_n Im(E_n e^{jnωt}) (odd n)

    e_s(θ) = Σ_n Im(C_s(jnω) E_n e^{jnθ}),

so a C_s that passes the fundamental and lowers the harmonics' share of e_s (a lag), or that moves the fundamental's
phase so that its crossings fall where the harmonics do not add new ones (a lead), brings the count back to two.
The price is a shift of the reset instants for a sine by ∠C_s(jω), which changes the DF: the helper keeps that
change small at the crossover ω_c, where the phase margin is made.

The two families searched (unity DC gain, one corner f_z each, ω_z = 2π f_z)::

    lead:  C_s(s) = (s/ω_z + 1) / (s/(N ω_z) + 1),  N = LEAD_RATIO   (phase lead up to asin((N-1)/(N+1)))
    lag:   C_s(s) = 1 / (s/ω_z + 1)

The rule: on a log grid of corners (CORNERS_PER_DECADE per decade from the band's low edge / 100 to its high
edge × 100) the cheap closed-loop prediction (the triggered controller's HOSIDF, its closed-loop harmonics E_n,
C_s applied to each, zero crossings of e_s per period: :func:`.closedloop.resets_per_period`) is evaluated on
SEARCH_POINTS log-spaced frequencies of the band; a candidate restores the assumption where every one of them
counts two. Of those, the one with the smallest |change of the DF phase at ω_c| is proposed (changes within
PHASE_TOLERANCE_DEG of it count as equal: of those the middle corner, :func:`choose`); when none does, the one with
the fewest excess resets (then the smallest phase change), and the answer says so. The proposal is then
verified by the simulated closed-loop check (periodic steady state of the sampled loop, :func:`.closedloop.
check_many`) on REPORT_POINTS of the band's frequencies, without and with the trigger.

References
----------
.. [Zhang2024] X. Zhang, S. H. HosseinNia, "Shaped reset control" papers, arXiv 2412.00502 and 2412.13086, 2024;
   public MATLAB code XZ-TUD/Phase_Lead_Shaped_Reset_Control (shaping filters: a lead (s/ω_l + 1)/(s/ω_h + 1),
   there with further low-pass poles).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from . import cancel, closedloop
from .controller import Controller
from .describing import hosidf_w
from .errors import ResetLabError
from .loop import scaled_system
from .plants import Plant

KINDS = ("lead", "lag")
LEAD_RATIO = 10.0
"""pole / zero of the lead (N): about 55° of phase lead at √N times the corner"""
CORNERS_PER_DECADE = 8
SEARCH_POINTS = 16
"""frequencies of the band the prediction counts resets on (every third is a reported one)"""
REPORT_POINTS = 6
BAND_LIMITS_HZ = (0.1, 2000.0)
"""the band must lie in the closed-loop check's frequency range"""
MAX_BAND_DECADES = 2.0
PHASE_TOLERANCE_DEG = 0.5
"""DF phase changes at ω_c within this of the smallest count as equal (see :func:`choose`)"""


def trigger_tf(kind: str, corner_hz: float) -> tuple[list[float], list[float]]:
    """(num, den) of the first-order lead or lag with its corner at ``corner_hz`` (descending powers of s)."""
    if not (np.isfinite(corner_hz) and corner_hz > 0):
        raise ResetLabError("corner_hz must be a positive number", "corner_hz")
    w = 2 * np.pi * float(corner_hz)
    if kind == "lead":  # N (s + ω_z) / (s + N ω_z)
        return [LEAD_RATIO, LEAD_RATIO * w], [1.0, LEAD_RATIO * w]
    if kind == "lag":  # ω_z / (s + ω_z)
        return [w], [1.0, w]
    raise ResetLabError(f"kind must be lead or lag, not {kind!r}", "kind")


def with_trigger(controller: Controller, num: Sequence[float], den: Sequence[float]) -> Controller:
    """The controller with the reset trigger C_s = num/den (its own trigger, if any, replaced)."""
    return controller.with_options(system=controller.system.with_trigger((list(num), list(den))))


def _without_trigger(controller: Controller) -> Controller:
    return (
        controller
        if controller.trigger is None
        else controller.with_options(system=controller.system.with_trigger(None))
    )


@dataclass
class Prediction:
    """The cheap closed-loop prediction at some frequencies: resets per period of e_s and the error peak."""

    resets_per_period: np.ndarray
    peak_db: np.ndarray


def predict(
    controller: Controller,
    plant: Plant,
    freq_hz: np.ndarray,
    num: Sequence[float] | None = None,
    den: Sequence[float] | None = None,
    harmonics: int = 9,
    target: str = "reference",
) -> Prediction:
    """Resets per period of e_s = C_s e (e for no trigger) and the peak of e, from the closed-loop HOSIDF of the
    controller with that trigger."""
    c = _without_trigger(controller) if num is None or den is None else with_trigger(controller, num, den)
    cl = closedloop.closed_loop(c, plant, freq_hz, harmonics, target)  # counts the zero crossings of e_s
    return Prediction(cl.resets_per_period, cl.pseudo_sensitivity_db)


def df_phase_deg(controller: Controller, plant: Plant) -> float:
    """∠ of the controller's DF at its ω_c (degrees)."""
    sys, _ = scaled_system(controller, plant)
    return float(np.degrees(np.angle(hosidf_w(sys, np.array([controller.w_c_rad_s]), [1])[0, 0])))


@dataclass
class Candidate:
    kind: str
    corner_hz: float
    num: list[float]
    den: list[float]
    excess_resets: float  # Σ over the search frequencies of |resets per period - 2|
    df_phase_change_deg: float


@dataclass
class BandPoint:
    freq_hz: float
    predicted_resets_before: float
    predicted_resets_after: float
    predicted_peak_db_before: float
    predicted_peak_db_after: float
    simulated_resets_before: float
    simulated_resets_after: float
    simulated_peak_db_before: float
    simulated_peak_db_after: float


@dataclass
class TriggerProposal:
    kind: str
    corner_hz: float
    num: list[float]
    den: list[float]
    restores_two_resets: bool  # by the prediction, at every search frequency of the band
    df_phase_change_deg: float  # ∠DF(ω_c) with the trigger minus without
    candidates: int
    points: list[BandPoint]
    note: str
    searched: list[Candidate] = field(default_factory=list)


def choose(pool: list[Candidate]) -> Candidate:
    """The fewest excess resets, then the smallest |DF phase change| at ω_c; candidates within
    PHASE_TOLERANCE_DEG of that change count as equal, and of those the middle corner of the kind's run (the grid is
    sorted), the farthest from where the count or the phase changes: a corner at the run's edge (a lag nearly an
    integrator, with a time constant of seconds, or a corner next to one that adds resets) is the least robust."""
    fewest = min(c.excess_resets for c in pool)
    pool = [c for c in pool if c.excess_resets == fewest]
    smallest = min(abs(c.df_phase_change_deg) for c in pool)
    best = min(pool, key=lambda c: abs(c.df_phase_change_deg))
    near = [c for c in pool if c.kind == best.kind and abs(c.df_phase_change_deg) <= smallest + PHASE_TOLERANCE_DEG]
    near.sort(key=lambda c: c.corner_hz)
    return near[(len(near) - 1) // 2]


def corner_grid_hz(band_hz: tuple[float, float]) -> np.ndarray:
    lo, hi = band_hz
    decades = np.log10(hi * 100) - np.log10(lo / 100)
    return np.logspace(np.log10(lo / 100), np.log10(hi * 100), round(decades * CORNERS_PER_DECADE) + 1)


def check_band(band_hz: Sequence[float]) -> tuple[float, float]:
    if len(band_hz) != 2:
        raise ResetLabError("band_hz must be [f_lo_hz, f_hi_hz]", "band_hz")
    lo, hi = (float(b) for b in band_hz)
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise ResetLabError("band_hz must be [f_lo_hz, f_hi_hz] with f_lo_hz < f_hi_hz", "band_hz")
    if lo < BAND_LIMITS_HZ[0] or hi > BAND_LIMITS_HZ[1]:
        raise ResetLabError(
            f"band_hz must lie within {BAND_LIMITS_HZ[0]:g} Hz to {BAND_LIMITS_HZ[1]:g} Hz (the simulated check's "
            "range)",
            "band_hz",
        )
    if np.log10(hi / lo) > MAX_BAND_DECADES:
        raise ResetLabError(f"band_hz may span at most {MAX_BAND_DECADES:g} decades", "band_hz")
    return lo, hi


def search_freqs_hz(band_hz: tuple[float, float]) -> np.ndarray:
    return np.geomspace(band_hz[0], band_hz[1], SEARCH_POINTS)


def report_freqs_hz(band_hz: tuple[float, float]) -> np.ndarray:
    return np.geomspace(band_hz[0], band_hz[1], REPORT_POINTS)


def candidates(
    controller: Controller,
    plant: Plant,
    band_hz: tuple[float, float],
    kind: str = "auto",
    harmonics: int = 9,
    target: str = "reference",
) -> list[Candidate]:
    """Every (kind, corner) of the grid with its excess resets on the band (prediction) and its DF phase change."""
    kinds = KINDS if kind == "auto" else (kind,)
    f = search_freqs_hz(band_hz)
    base_phase = df_phase_deg(_without_trigger(controller), plant)
    out = []
    for k in kinds:
        for corner in corner_grid_hz(band_hz):
            cancel.check()
            num, den = trigger_tf(k, float(corner))
            pred = predict(controller, plant, f, num, den, harmonics, target)
            phase = df_phase_deg(with_trigger(controller, num, den), plant)
            change = float((phase - base_phase + 180.0) % 360.0 - 180.0)
            out.append(Candidate(k, float(corner), num, den, float(np.abs(pred.resets_per_period - 2).sum()), change))
    return out


def _db(x: float) -> float:
    return float(20 * np.log10(x)) if np.isfinite(x) and x > 0 else float("nan")


def propose(
    controller: Controller,
    plant: Plant,
    band_hz: Sequence[float],
    kind: str = "auto",
    min_reset_interval_s: float = 0.0,
    harmonics: int = 9,
    target: str = "reference",
    simulate: bool = True,
) -> TriggerProposal:
    """The proposed trigger for ``controller`` over ``band_hz`` and its effect (see the module's docstring)."""
    band = check_band(band_hz)
    if kind not in ("auto", *KINDS):
        raise ResetLabError("kind must be lead, lag or auto", "kind")
    if not (np.isfinite(min_reset_interval_s) and min_reset_interval_s >= 0):
        raise ResetLabError("min_reset_interval_s must be ≥ 0", "min_reset_interval_s")
    if controller.system.is_linear:
        raise ResetLabError(f"{controller.name} has no reset: a reset trigger does nothing", "controller")
    found = candidates(controller, plant, band, kind, harmonics, target)
    restoring = [c for c in found if c.excess_resets == 0]
    best = choose(restoring or found)
    f = report_freqs_hz(band)
    before = predict(controller, plant, f, harmonics=harmonics, target=target)
    after = predict(controller, plant, f, best.num, best.den, harmonics, target)
    nan = np.full(f.size, np.nan)
    sim_r = [nan, nan]
    sim_pk = [nan, nan]
    if simulate:
        plain, shaped = _without_trigger(controller), with_trigger(controller, best.num, best.den)
        pts = closedloop.check_many(
            [plain, shaped], plant, f, harmonics, target, min_reset_interval_s=min_reset_interval_s
        )
        for i, row in enumerate(pts):
            sim_r[i] = np.array([p.resets_per_period for p in row])
            sim_pk[i] = np.array([_db(p.simulated_peak) for p in row])
    points = [
        BandPoint(
            float(f[k]),
            float(before.resets_per_period[k]),
            float(after.resets_per_period[k]),
            float(before.peak_db[k]),
            float(after.peak_db[k]),
            float(sim_r[0][k]),
            float(sim_r[1][k]),
            float(sim_pk[0][k]),
            float(sim_pk[1][k]),
        )
        for k in range(f.size)
    ]
    lo, hi = band
    if restoring:
        note = (
            f"a first-order {best.kind} with its corner at {best.corner_hz:.3g} Hz makes the predicted e_s cross zero "
            f"twice per period at every one of {SEARCH_POINTS} frequencies from {lo:g} Hz to {hi:g} Hz, shifting "
            f"the DF phase at ω_c by {best.df_phase_change_deg:+.2f}° (within {PHASE_TOLERANCE_DEG:g}° of the smallest "
            f"change of the {len(restoring)} of {len(found)} candidates that do)"
        )
    else:
        searched = " or ".join(KINDS if kind == "auto" else (kind,))
        note = (
            f"no first-order {searched} of the {len(found)} searched restores two resets per period over "
            f"{lo:g}–{hi:g} Hz by the prediction; the proposal ({best.kind}, corner {best.corner_hz:.3g} Hz) leaves "
            f"the fewest extra resets ({best.excess_resets:g} over {SEARCH_POINTS} frequencies)"
        )
    untriggered = predict(controller, plant, search_freqs_hz(band), harmonics=harmonics, target=target)
    if np.all(untriggered.resets_per_period == 2):
        note = (
            f"without a trigger the predicted e already crosses zero twice per period over {lo:g}–{hi:g} Hz: "
            "no trigger is needed for the assumption; " + note
        )
    if simulate:
        sim_after = np.asarray(sim_r[1])
        off = [float(f[k]) for k in range(f.size) if not (abs(sim_after[k] - 2) < 0.05)]
        if off:
            note += "; the simulated loop still resets ≠ 2 times per period at " + ", ".join(f"{x:.3g}" for x in off)
            note += " Hz"
        else:
            note += "; the simulated loop resets twice per period at every reported frequency"
    return TriggerProposal(
        best.kind,
        best.corner_hz,
        best.num,
        best.den,
        bool(restoring),
        best.df_phase_change_deg,
        len(found),
        points,
        note,
        found,
    )


def search_size(kind: str, band_hz: tuple[float, float]) -> int:
    """The candidates :func:`candidates` evaluates (for the cost model)."""
    return (len(KINDS) if kind == "auto" else 1) * corner_grid_hz(band_hz).size
