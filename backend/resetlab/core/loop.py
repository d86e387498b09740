"""Open loops, margins, sensitivity peak and bandwidth normalisation.

L_1(w) = C_1(w) P(jw) (DF open loop) and L_n(w) = C_n(w) P(jnw) (harmonic loops). Margins are
found on a dense log grid and refined ([Chandrupatla1997], vectorised in scipy) on the exact L_1:
gain crossovers where |L_1| = 1 (PM = 180° + angle L_1, wrapped to (-180°, 180°]), phase crossovers
where L_1 crosses the negative real axis (GM = -20 log10 |L_1|). Neither needs an unwrapped phase;
:func:`unwrapped_phase_deg` gives the phase for plotting (delay part added exactly).

References
----------
.. [Chandrupatla1997] T. R. Chandrupatla, "A new hybrid quadratic/bisection algorithm for finding the zero of a
   nonlinear function without using derivatives", Advances in Engineering Software 28(3), 145-149, 1997.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.optimize.elementwise import find_minimum, find_root

from .blocks import ResetStateSpace
from .controller import Controller, as_system
from .describing import hosidf_w
from .errors import ResetLabError
from .plants import Plant

SCAN_HZ = (1e-2, 1e4)
SCAN_POINTS = 3000


def df_loop(sys: ResetStateSpace, plant: Plant, w_rad_s: np.ndarray) -> np.ndarray:
    """L_1(w) = C_1(w) P(jw)."""
    w = np.asarray(w_rad_s, float)
    return hosidf_w(sys, w, [1])[0] * plant.freqresp(w)


def harmonic_loops(sys: ResetStateSpace, plant: Plant, w_rad_s: np.ndarray, orders) -> np.ndarray:
    """L_n(w) = C_n(w) P(jnw) for each order n; shape (len(orders), F)."""
    w = np.asarray(w_rad_s, float)
    orders = np.asarray(list(orders), int)
    C = hosidf_w(sys, w, orders)
    P = plant.freqresp(orders[:, None] * w[None, :])
    return C * P


def gain_scale(sys: ResetStateSpace, plant: Plant, w_c_rad_s: float) -> float:
    """k with |k C_1(jw_c) P(jw_c)| = 1 (bandwidth normalisation; DF scales linearly with k)."""
    L = df_loop(sys, plant, np.array([float(w_c_rad_s)]))[0]
    if not np.isfinite(L) or L == 0:
        raise ResetLabError(
            f"cannot normalise at w_c = {w_c_rad_s:g} rad/s: the loop gain there is "
            f"{'unknown (outside the plant data)' if not np.isfinite(L) else 'zero'}",
            "w_c_rad_s",
        )
    return float(1.0 / abs(L))


def scaled_system(controller: Controller | ResetStateSpace, plant: Plant) -> tuple[ResetStateSpace, float]:
    """The controller's system with its normalisation gain applied (k = 1 when normalisation is off)."""
    sys = as_system(controller)
    if isinstance(controller, Controller) and controller.normalize:
        k = gain_scale(sys, plant, controller.w_c_rad_s)
        return sys.scaled(k), k
    return sys, 1.0


@dataclass(frozen=True)
class Crossover:
    freq_hz: float
    phase_margin_deg: float


@dataclass(frozen=True)
class GainMargin:
    freq_hz: float
    gain_margin_db: float


@dataclass(frozen=True)
class Margins:
    crossovers: list[Crossover] = field(default_factory=list)
    gain_margins: list[GainMargin] = field(default_factory=list)
    peak_sensitivity_db: float = float("nan")
    peak_sensitivity_freq_hz: float = float("nan")
    gain_scale: float = 1.0

    @property
    def phase_margin_deg(self) -> float | None:
        """The smallest phase margin over all gain crossovers (None without a crossover)."""
        return min((c.phase_margin_deg for c in self.crossovers), default=None)

    @property
    def gain_margin_db(self) -> float | None:
        return min((g.gain_margin_db for g in self.gain_margins), default=None)

    def to_dict(self):
        return asdict(self)


def _wrap_deg(x):
    return (np.asarray(x) + 180.0) % 360.0 - 180.0


def _brackets(y: np.ndarray) -> np.ndarray:
    """Indices i where the sampled y changes sign between i and i + 1."""
    ok = np.isfinite(y)
    s = np.sign(y)
    return np.flatnonzero(ok[:-1] & ok[1:] & (s[:-1] * s[1:] < 0))


def loop_margins(
    sys: ResetStateSpace, plant: Plant, scan_hz=SCAN_HZ, points: int = SCAN_POINTS, gain_scale_used: float = 1.0
) -> Margins:
    """All gain crossovers with PM, all phase crossovers with GM and the peak of |1/(1+L_1)|."""
    lo, hi = scan_hz
    plo, phi = plant.freq_range_hz()
    lo, hi = max(lo, plo), min(hi, phi)
    if not lo < hi:
        raise ResetLabError("the plant's frequency range does not overlap the margin scan range", "plant")
    x = np.linspace(np.log(2 * np.pi * lo), np.log(2 * np.pi * hi), points)  # x = ln w

    def L_at(xx):
        xx = np.asarray(xx, float)
        return df_loop(sys, plant, np.exp(xx.ravel())).reshape(xx.shape)

    def crossing_fun(xx, is_gain):
        # gain crossover: ln|L| = 0; phase crossover: Im L / |L| = sin(angle L) = 0
        L = L_at(xx)
        return np.where(is_gain, np.log(np.abs(L)), L.imag / np.abs(L))

    L = L_at(x)
    with np.errstate(divide="ignore", invalid="ignore"):
        ig = _brackets(np.log(np.abs(L)))
        ip = _brackets(L.imag / np.abs(L))
        idx = np.concatenate([ig, ip])
        is_gain = np.r_[np.ones(ig.size, bool), np.zeros(ip.size, bool)]
        roots = np.zeros(0)
        if idx.size:  # all brackets refined at once (Chandrupatla, scipy.optimize.elementwise.find_root)
            roots = find_root(
                crossing_fun, (x[idx], x[idx + 1]), args=(is_gain,), tolerances={"xatol": 1e-11, "xrtol": 1e-11}
            ).x
        Lr = L_at(roots)
    order = np.argsort(roots)
    crossings, gms = [], []
    for k in order:
        f_hz = float(np.exp(roots[k]) / (2 * np.pi))
        if is_gain[k]:
            crossings.append(Crossover(f_hz, float(_wrap_deg(np.degrees(np.angle(Lr[k])) + 180.0))))
        elif Lr[k].real < 0:
            gms.append(GainMargin(f_hz, float(-20 * np.log10(abs(Lr[k])))))
    with np.errstate(divide="ignore", invalid="ignore"):
        S = np.abs(1.0 / (1.0 + L))
    if np.any(np.isfinite(S)):
        i = int(np.nanargmax(S))
        res = None
        if 0 < i < x.size - 1:
            res = find_minimum(
                lambda xx: -np.abs(1.0 / (1.0 + L_at(xx))),
                (x[i - 1], x[i], x[i + 1]),
                tolerances={"xatol": 1e-7, "xrtol": 1e-7},
            )  # peak |S|: error ~ (dx)^2
        xs, smax = (res.x, -res.f_x) if res is not None and res.success and -res.f_x >= S[i] else (x[i], S[i])
        peak_db, peak_hz = 20 * np.log10(smax), np.exp(xs) / (2 * np.pi)
    else:
        peak_db = peak_hz = float("nan")
    return Margins(crossings, gms, float(peak_db), float(peak_hz), float(gain_scale_used))


def margins(controller: Controller | ResetStateSpace, plant: Plant, **kw) -> Margins:
    """Margins of the DF loop; a Controller with ``normalize`` is scaled to 0 dB at its w_c first."""
    sys, k = scaled_system(controller, plant)
    return loop_margins(sys, plant, gain_scale_used=k, **kw)


def unwrapped_phase_deg(L_rational: np.ndarray, w_rad_s: np.ndarray, delay_s: float = 0.0) -> np.ndarray:
    """Unwrapped phase of L = L_rational · e^{-jw delay}, in degrees.

    The delay-free part is unwrapped along the (ascending) grid; its 360° branch is chosen so that the phase
    at the first gain crossover (else at the lowest frequency) lies in (-360°, 0°]; the delay phase
    -w·delay is then added exactly (no sampling limit).
    """
    w = np.asarray(w_rad_s, float)
    ph = np.unwrap(np.angle(L_rational))
    full = ph - w * delay_s
    mag = np.abs(L_rational)
    cross = np.flatnonzero((mag[:-1] >= 1) & (mag[1:] < 1))
    i = int(cross[0]) if cross.size else 0
    shift = -2 * np.pi * np.floor(full[i] / (2 * np.pi) + 1.0 - 1e-12) if full[i] > 0 or full[i] <= -2 * np.pi else 0.0
    return np.degrees(full + shift)
