"""Design helpers: tune the CgLp element for a target phase lead at the bandwidth."""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from scipy.optimize import brentq

from .blocks import Series
from .describing import hosidf_w
from .errors import ResetLabError
from .loop import margins
from .plants import Plant
from .presets import PARAMS, preset, resolve_params, structure


def cglp_lead_deg(**params) -> float:
    """Phase of the CgLp element's DF (R·L) at w_c, in degrees (paper eq. 2 on R·L alone)."""
    p = resolve_params(**params)
    cglp = cast(Series, structure("cglp_pi2d", **params)).blocks[0].compile()  # series(CgLp, PI²D)
    return float(np.degrees(np.angle(hosidf_w(cglp, np.array([p["w_c_rad_s"]]), [1])[0, 0])))


@dataclass
class CglpDesign:
    solve_for: str
    value: float
    lead_deg: float
    phase_margin_deg: float | None
    params: dict


def solve_cglp(target_lead_deg: float, plant: Plant, solve_for: str = "w_r_rad_s", **params) -> CglpDesign:
    """w_r (gamma and w_f,cglp fixed) or gamma (w_r fixed) giving ``target_lead_deg`` of CgLp lead at w_c.

    The lead is a continuous function of the unknown on its range; the root is bracketed on a log grid
    (w_r) or a linear grid (gamma) and refined with Brent's method. Reports the lead achieved and the phase
    margin of CgLp-PI²D (normalised) on ``plant``.
    """
    if solve_for not in ("w_r_rad_s", "gamma"):
        raise ResetLabError("solve_for must be w_r_rad_s or gamma", "solve_for")
    if not np.isfinite(target_lead_deg):
        raise ResetLabError("target_lead_deg must be finite", "target_lead_deg")
    base = {k: v for k, v in params.items() if k != solve_for}
    lo, hi = PARAMS[solve_for].range
    if solve_for == "w_r_rad_s":
        w_f = resolve_params(**base)["w_f_cglp_rad_s"]
        grid = np.geomspace(max(lo, 1e-3 * w_f), 0.999 * w_f, 200)
    else:
        grid = np.linspace(lo, hi, 199)
    lead = np.array([cglp_lead_deg(**base, **{solve_for: float(x)}) for x in grid]) - target_lead_deg
    hits = np.flatnonzero(np.sign(lead[:-1]) * np.sign(lead[1:]) <= 0)
    if hits.size == 0:
        raise ResetLabError(
            f"a CgLp lead of {target_lead_deg:g}° at w_c is not reachable by changing {solve_for} "
            f"(reachable: {lead.min() + target_lead_deg:.2f}° to {lead.max() + target_lead_deg:.2f}°)",
            "target_lead_deg",
        )
    # the root nearest to the current value of the unknown
    current = resolve_params(**params)[solve_for]
    i = hits[np.argmin(np.abs(grid[hits] - current))]
    f = lambda x: cglp_lead_deg(**base, **{solve_for: float(x)}) - target_lead_deg  # noqa: E731
    x = grid[i] if lead[i] == 0 else brentq(f, grid[i], grid[i + 1], xtol=1e-12, rtol=1e-12)
    solved = resolve_params(**base, **{solve_for: float(x)})
    m = margins(preset("cglp_pi2d", **{k: v for k, v in solved.items()}), plant)
    return CglpDesign(solve_for, float(x), cglp_lead_deg(**base, **{solve_for: float(x)}), m.phase_margin_deg, solved)
