"""Tuning CgLp-PI²D for a vibration spectrum: minimise the RMS error of a band-limited noise disturbance over
(w_r, gamma) subject to a phase-margin floor.

scipy.optimize.differential_evolution (bounded, seeded) on (log10 w_r, gamma); the phase-margin floor is a
NonlinearConstraint on the DF loop's smallest phase margin. Every tried design is recorded (the trajectory).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import NonlinearConstraint, differential_evolution

from .errors import ResetLabError
from .loop import margins
from .plants import Plant
from .presets import PARAMS, preset, resolve_params
from .simulate import Scenario, simulate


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
) -> TuneResult:
    """Best (w_r, gamma) of CgLp-PI²D for the seeded band-limited disturbance, with PM >= ``pm_floor_deg``."""
    base = resolve_params(**(params or {}))
    if not (np.isfinite(pm_floor_deg) and -180 < pm_floor_deg < 90):
        raise ResetLabError("pm_floor_deg must be in (-180, 90)", "pm_floor_deg")
    lo, hi = w_r_bounds_rad_s or (base["w_c_rad_s"] / 5, min(0.9 * base["w_f_cglp_rad_s"], 5 * base["w_c_rad_s"]))
    (w_min, w_max), (g_min, g_max) = PARAMS["w_r_rad_s"].range, PARAMS["gamma"].range
    if not (w_min <= lo < hi <= w_max) or not (g_min <= gamma_bounds[0] < gamma_bounds[1] <= g_max):
        raise ResetLabError("bounds outside the parameter ranges", "bounds")
    scenario = Scenario("noise", "disturbance", rms=rms, band_hz=band_hz, duration_s=duration_s, seed=seed)
    trajectory: list[Trial] = []
    memo: dict[tuple[float, float], Trial] = {}
    budget = (maxiter + 1) * popsize * 2

    def evaluate(x) -> Trial:
        key = (float(x[0]), float(x[1]))
        if key in memo:
            return memo[key]
        p = dict(base, w_r_rad_s=10 ** key[0], gamma=key[1])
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
    feasible = [(t.rms, t) for t in trajectory if t.feasible and t.rms is not None]
    best = min(feasible, key=lambda rms_trial: rms_trial[0])[1] if feasible else None
    baseline = evaluate(np.array([np.log10(base["w_r_rad_s"]), base["gamma"]]))
    if progress is not None:
        progress(1.0, trajectory)
    solved = dict(base, w_r_rad_s=best.w_r_rad_s, gamma=best.gamma) if best else dict(base)
    msg = result.message if best else f"no tried design meets PM >= {pm_floor_deg:g}°"
    return TuneResult(best, solved, trajectory, baseline, msg)
