"""Tuning CgLp-PI²D for a vibration spectrum: minimise the RMS error of a band-limited noise disturbance over
(w_r, gamma) subject to a phase-margin floor.

scipy.optimize.differential_evolution (bounded, seeded) on (log10 w_r, gamma); the phase-margin floor is a
NonlinearConstraint on the DF loop's smallest phase margin. Every tried design is recorded (the trajectory). The
design the search starts from (the baseline) is evaluated first; the answer is the feasible design with the least
RMS, which is the baseline itself when no tried design beats it. The result says in words why: which constraint
is active at the best, whether the baseline is infeasible and by how much, and why the search stopped (converged,
iteration limit, cancelled, time limit).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy.optimize import NonlinearConstraint, differential_evolution

from . import cancel
from .errors import ResetLabError
from .loop import margins
from .plants import Plant
from .presets import PARAMS, preset, resolve_params
from .simulate import Scenario, simulate

StopReason = Literal["converged", "iteration_limit", "cancelled", "time_limit"]
Outcome = Literal["improved", "feasible_found", "baseline_kept", "none_feasible"]
Constraint = Literal["pm_floor", "w_r_lower", "w_r_upper", "gamma_lower", "gamma_upper"]

PM_ACTIVE_DEG = 1.0
"""The PM floor counts as active at a design whose phase margin is within this of the floor."""
BOUND_ACTIVE_FRACTION = 0.01
"""A search bound counts as active at a design within this fraction of the search range (log ω_r, γ) from it."""


@dataclass
class Trial:
    w_r_rad_s: float
    gamma: float
    rms: float | None
    phase_margin_deg: float | None
    feasible: bool


@dataclass
class TuneResult:
    best: Trial | None
    params: dict
    trajectory: list[Trial] = field(default_factory=list)
    baseline: Trial | None = None
    message: str = ""
    outcome: Outcome = "none_feasible"
    stop_reason: StopReason = "converged"
    active_constraints: list[Constraint] = field(default_factory=list)
    baseline_pm_shortfall_deg: float | None = None
    """How far the baseline's phase margin lies below the floor (positive), None when it meets it or has none."""
    reasons: list[str] = field(default_factory=list)


class _Stopped(Exception):
    def __init__(self, reason: StopReason):
        super().__init__(reason)
        self.reason: StopReason = reason


def _hz(w_rad_s: float) -> str:
    return f"{w_rad_s:.4g} rad/s ({w_rad_s / (2 * math.pi):.4g} Hz)"


def _um(rms: float | None) -> str:
    return "unstable" if rms is None else f"{rms:.4g} µm"


def tune_cglp(
    plant: Plant,
    params: dict | None = None,
    pm_floor_deg: float = 25.0,
    rms: float = 0.01,
    band_hz: tuple[float, float] = (0.5, 30.0),
    duration_s: float = 10.0,
    seed: int = 0,
    maxiter: int = 8,
    popsize: int = 6,
    w_r_bounds_rad_s: tuple[float, float] | None = None,
    gamma_bounds: tuple[float, float] = (0.0, 0.9),
    progress: Callable[[float, list[Trial]], None] | None = None,
    should_stop: Callable[[], StopReason | None] | None = None,
) -> TuneResult:
    """Best (w_r, gamma) of CgLp-PI²D for the seeded band-limited disturbance, with PM >= ``pm_floor_deg``.

    ``should_stop`` is asked before each evaluation after the baseline's; a reason ("cancelled", "time_limit")
    stops the search there and the result keeps the best design found so far.
    """
    base = resolve_params(**(params or {}))
    if not (np.isfinite(pm_floor_deg) and 0 < pm_floor_deg < 90):
        raise ResetLabError(f"PM floor must be in (0°, 90°), not {pm_floor_deg:g}°", "pm_floor_deg")
    lo, hi = w_r_bounds_rad_s or (base["w_c_rad_s"] / 5, min(0.9 * base["w_f_cglp_rad_s"], 5 * base["w_c_rad_s"]))
    (w_min, w_max), (g_min, g_max) = PARAMS["w_r_rad_s"].range, PARAMS["gamma"].range
    if not (w_min <= lo < hi <= w_max) or not (g_min <= gamma_bounds[0] < gamma_bounds[1] <= g_max):
        raise ResetLabError("bounds outside the parameter ranges", "bounds")
    scenario = Scenario("noise", "disturbance", rms=rms, band_hz=band_hz, duration_s=duration_s, seed=seed)
    trajectory: list[Trial] = []
    memo: dict[tuple[float, float], Trial] = {}
    budget = (maxiter + 1) * popsize * 2 + 1
    checking = False

    def evaluate(x, w_r_rad_s: float | None = None) -> Trial:
        """The trial at x = (log10 w_r, gamma); ``w_r_rad_s`` the exact w_r when x[0] is its logarithm."""
        key = (float(x[0]), float(x[1]))
        if key in memo:
            return memo[key]
        if checking and should_stop is not None and (why := should_stop()) is not None:
            raise _Stopped(why)
        if checking:
            try:
                cancel.check()  # a caller's scope (cancel.scope) stops the search like should_stop's "cancelled"
            except cancel.Cancelled:
                raise _Stopped("cancelled") from None
        p = dict(base, w_r_rad_s=w_r_rad_s if w_r_rad_s is not None else 10 ** key[0], gamma=key[1])
        c = preset("cglp_pi2d", **p)
        pm = margins(c, plant).phase_margin_deg
        r = simulate([c], plant, scenario, max_points=10)[0]
        trial = Trial(
            p["w_r_rad_s"],
            p["gamma"],
            r.metrics["rms"] if r.stable else None,
            pm,
            bool(r.stable and pm is not None and pm >= pm_floor_deg),
        )
        memo[key] = trial
        trajectory.append(trial)
        if progress is not None:
            progress(min(0.99, len(trajectory) / budget), trajectory)
        return trial

    def objective(x):
        t = evaluate(x)
        return t.rms if t.rms is not None else 1e9

    def pm_of(x):
        t = evaluate(x)
        return t.phase_margin_deg if t.phase_margin_deg is not None else -180.0

    baseline = evaluate(np.array([np.log10(base["w_r_rad_s"]), base["gamma"]]), base["w_r_rad_s"])
    checking = True
    stop_reason: StopReason
    try:
        result = differential_evolution(
            objective,
            bounds=[(np.log10(lo), np.log10(hi)), gamma_bounds],
            seed=seed,
            maxiter=maxiter,
            popsize=popsize,
            tol=1e-3,
            polish=False,
            constraints=[NonlinearConstraint(pm_of, pm_floor_deg, np.inf)],
        )
        stop_reason = "iteration_limit" if not result.success and result.nit >= maxiter else "converged"
    except _Stopped as stopped:
        stop_reason = stopped.reason
    except cancel.Cancelled:  # within an evaluation (the simulation's chunks check the caller's scope)
        stop_reason = "cancelled"
    if progress is not None:
        progress(1.0, trajectory)

    feasible = [t for t in trajectory if t.feasible and t.rms is not None]
    found = min(feasible, key=lambda t: t.rms if t.rms is not None else math.inf) if feasible else None
    if baseline.feasible:
        outcome: Outcome = "baseline_kept" if found is baseline else "improved"
    else:
        outcome = "feasible_found" if found is not None else "none_feasible"
    best = found
    solved = dict(base) if best is None else dict(base, w_r_rad_s=best.w_r_rad_s, gamma=best.gamma)
    shortfall = (
        pm_floor_deg - baseline.phase_margin_deg
        if baseline.phase_margin_deg is not None and baseline.phase_margin_deg < pm_floor_deg
        else None
    )
    active = _active_constraints(best, pm_floor_deg, (lo, hi), gamma_bounds)
    reasons = _explain(
        outcome, stop_reason, best, baseline, active, pm_floor_deg, shortfall, len(trajectory), maxiter, popsize
    )
    return TuneResult(
        best, solved, trajectory, baseline, " ".join(reasons), outcome, stop_reason, active, shortfall, reasons
    )


def _active_constraints(
    best: Trial | None, pm_floor_deg: float, w_r_bounds: tuple[float, float], gamma_bounds: tuple[float, float]
) -> list[Constraint]:
    """The constraints that hold the best design where it is: the PM floor and the search bounds it touches."""
    if best is None:
        return []
    active: list[Constraint] = []
    if best.phase_margin_deg is not None and best.phase_margin_deg - pm_floor_deg < PM_ACTIVE_DEG:
        active.append("pm_floor")
    log_lo, log_hi = np.log10(w_r_bounds[0]), np.log10(w_r_bounds[1])
    log_w = np.log10(best.w_r_rad_s)
    if log_w - log_lo <= BOUND_ACTIVE_FRACTION * (log_hi - log_lo):
        active.append("w_r_lower")
    if log_hi - log_w <= BOUND_ACTIVE_FRACTION * (log_hi - log_lo):
        active.append("w_r_upper")
    g_span = gamma_bounds[1] - gamma_bounds[0]
    if best.gamma - gamma_bounds[0] <= BOUND_ACTIVE_FRACTION * g_span:
        active.append("gamma_lower")
    if gamma_bounds[1] - best.gamma <= BOUND_ACTIVE_FRACTION * g_span:
        active.append("gamma_upper")
    return active


def _explain(
    outcome: Outcome,
    stop_reason: StopReason,
    best: Trial | None,
    baseline: Trial,
    active: list[Constraint],
    pm_floor_deg: float,
    shortfall_deg: float | None,
    tried: int,
    maxiter: int,
    popsize: int,
) -> list[str]:
    """Why the best is what it is, in sentences: the outcome, the baseline, the active constraints, the stop."""
    floor = f"{pm_floor_deg:g}°"
    reasons: list[str] = []
    if baseline.rms is None:
        reasons.append("The baseline (the current design) is unstable in simulation, so it is infeasible.")
    elif shortfall_deg is not None:
        reasons.append(
            f"The baseline (the current design) is infeasible: its PM is {baseline.phase_margin_deg:.3g}°, "
            f"{shortfall_deg:.3g}° below the {floor} floor."
        )
    elif baseline.phase_margin_deg is None:
        reasons.append("The baseline (the current design) has no gain crossover, so it is infeasible.")
    if outcome == "baseline_kept":
        reasons.append(
            f"No tried design beats the baseline's error rms of {_um(baseline.rms)} with PM ≥ {floor}: "
            "the baseline is kept."
        )
    elif outcome == "none_feasible":
        reasons.append(
            f"No tried design meets PM ≥ {floor}: the design is left unchanged. Lower the PM floor, or raise "
            "maxiter / popsize to search further."
        )
    elif best is not None and outcome == "improved":
        reasons.append(
            f"The best design (ω_r {_hz(best.w_r_rad_s)}, γ {best.gamma:.3g}) lowers the error rms from "
            f"{_um(baseline.rms)} to {_um(best.rms)} with PM {best.phase_margin_deg:.3g}° ≥ {floor}."
        )
    elif best is not None:
        worse = baseline.rms is not None and best.rms is not None and best.rms > baseline.rms
        reasons.append(
            f"The best feasible design (ω_r {_hz(best.w_r_rad_s)}, γ {best.gamma:.3g}) has error rms "
            f"{_um(best.rms)} with PM {best.phase_margin_deg:.3g}°"
            + (
                f": higher than the baseline's {_um(baseline.rms)}, which buys its lower rms with a PM below the floor."
                if worse
                else "."
            )
        )
    if best is not None:
        words = {
            "pm_floor": f"the PM floor (PM {best.phase_margin_deg:.3g}° against {floor}: a lower floor allows a "
            "lower rms)",
            "w_r_lower": f"ω_r's lower search bound ({_hz(best.w_r_rad_s)})",
            "w_r_upper": f"ω_r's upper search bound ({_hz(best.w_r_rad_s)})",
            "gamma_lower": f"γ's lower search bound ({best.gamma:.3g})",
            "gamma_upper": f"γ's upper search bound ({best.gamma:.3g})",
        }
        reasons.append(
            "Active at the best: " + "; ".join(words[a] for a in active) + "."
            if active
            else "No constraint is active at the best: it lies inside the search bounds with PM above the floor."
        )
    designs = f"{tried} design{'' if tried == 1 else 's'}"
    reasons.append(
        {
            "converged": f"The search converged after {tried} designs.",
            "iteration_limit": f"The search stopped at the iteration limit ({maxiter} generation"
            f"{'' if maxiter == 1 else 's'} of "
            f"{popsize} × 2 designs, {tried} designs tried): raise maxiter or popsize to search further.",
            "cancelled": f"Cancelled after {designs}: the best so far is kept.",
            "time_limit": f"Stopped at the time limit after {designs}: the best so far is kept "
            "(lower maxiter, popsize or duration to finish).",
        }[stop_reason]
    )
    return reasons
