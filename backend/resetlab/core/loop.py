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

from .blocks import ResetStateSpace
from .controller import Controller, as_system
from .describing import df_evaluator, hosidf_w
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
    """All gain crossovers with PM, all phase crossovers with GM and the peak of |1/(1+L_1)|.

    L_1 is sampled on ``points`` log-spaced frequencies; each sign change of ln|L_1| (a gain crossover) or of
    Im L_1 / |L_1| (a phase crossover) between neighbouring samples is refined to 1e-10 (1 + |ln w|) in ln w
    (:class:`_Roots`, all brackets at once, from an inverse cubic interpolation of the scan) and the largest sampled
    |S| to 1e-7 in ln w by two local grids (:class:`_PeakGrids`); the refinements share each evaluation of L_1
    (two after the scan for the presets: a root stops where the error of its last Newton step is within the
    tolerance, and L_1 at a root whose last points are far apart is evaluated in the peak's second grid's step).
    """
    lo, hi = scan_hz
    plo, phi = plant.freq_range_hz()
    lo, hi = max(lo, plo), min(hi, phi)
    if not lo < hi:
        raise ResetLabError("the plant's frequency range does not overlap the margin scan range", "plant")
    x = np.linspace(np.log(2 * np.pi * lo), np.log(2 * np.pi * hi), points)  # x = ln w
    G = df_evaluator(sys)

    def L_at(xx):
        w = np.exp(xx)
        return G(w) * plant.freqresp(w)

    with np.errstate(divide="ignore", invalid="ignore"):
        L = L_at(x)
        mag = np.abs(L)
        y_gain, y_phase = np.log(mag), L.imag / mag  # ln|L| = 0 at a gain crossover, sin(angle L) = 0 at a phase one
        S = 1.0 / mag_one_plus(L)
    ig, ip = _brackets(y_gain), _brackets(y_phase)
    idx = np.concatenate([ig, ip])
    is_gain = np.r_[np.ones(ig.size, bool), np.zeros(ip.size, bool)]
    y = np.where(is_gain, y_gain[idx], y_phase[idx]), np.where(is_gain, y_gain[idx + 1], y_phase[idx + 1])
    roots = _Roots(
        x[idx],
        x[idx + 1],
        *y,
        L[idx],
        L[idx + 1],
        t0=_inverse_cubic(x, np.where(is_gain[:, None], y_gain, y_phase), idx),
    )
    finite = np.isfinite(S)
    i = int(np.nanargmax(S)) if finite.any() else -1
    peak = _PeakGrids(x, S, i) if 0 < i < x.size - 1 else None
    for _ in range(MAX_REFINE_STEPS):  # each step: one evaluation of L_1 at the points both refinements ask for
        xr, xf = roots.points(), roots.final_points()
        xp = peak.points() if peak is not None else np.zeros(0)
        if not xr.size and not xf.size and not xp.size:
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            Lv = L_at(np.concatenate([xr, xf, xp]))
            roots.set_final(Lv[xr.size : xr.size + xf.size])
            if xr.size:
                Lg = Lv[: xr.size]
                m = np.abs(Lg)
                roots.update(np.where(roots.active_gain(is_gain), np.log(m), Lg.imag / m), Lg)
            if peak is not None and xp.size:
                peak.update(1.0 / mag_one_plus(Lv[xr.size + xf.size :]))
    root_x, Lr = roots.result()
    missing = np.isnan(Lr)  # a root at a bracket's end, never evaluated in a step
    if missing.any():
        with np.errstate(divide="ignore", invalid="ignore"):
            Lr[missing] = L_at(root_x[missing])
    order = np.argsort(root_x)
    crossings, gms = [], []
    for k in order:
        f_hz = float(np.exp(root_x[k]) / (2 * np.pi))
        if is_gain[k]:
            crossings.append(Crossover(f_hz, float(_wrap_deg(np.degrees(np.angle(Lr[k])) + 180.0))))
        elif Lr[k].real < 0:
            gms.append(GainMargin(f_hz, float(-20 * np.log10(abs(Lr[k])))))
    if i < 0:
        peak_db = peak_hz = float("nan")
    else:
        xs, smax = peak.result() if peak is not None else (x[i], S[i])
        peak_db, peak_hz = 20 * np.log10(smax), np.exp(xs) / (2 * np.pi)
    return Margins(crossings, gms, float(peak_db), float(peak_hz), float(gain_scale_used))


def mag_one_plus(L: np.ndarray) -> np.ndarray:
    """|1 + L|."""
    return np.abs(1.0 + L)


ROOT_XTOL = 1e-10  # in ln w, absolute and relative
ROOT_FTOL = 1e-14
MAX_REFINE_STEPS = 100  # Chandrupatla's method needs about 4 from the scan's brackets
SECANT_STEP = 1e-12  # in (ln w)^2: a root whose secant of L_1 times its step is larger gets L_1 evaluated at it


def _inverse_cubic(x: np.ndarray, y: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """The first step of each root's refinement, as the fraction t of its bracket [x[i], x[i + 1]]: the inverse
    cubic (Lagrange) interpolation of x(y) at y = 0 through the scan's samples i - 1 .. i + 2 of the bracket's
    function (row ``k`` of ``y`` for bracket ``k``); NaN where a sample is missing or the interpolant leaves the
    bracket (the secant is taken there). Its error is of order h^4 in the scan's spacing h: the refinement usually
    ends one evaluation later."""
    n = x.size
    t = np.full(idx.size, np.nan)
    ok = (idx >= 1) & (idx + 2 <= n - 1)
    if not ok.any():
        return t
    k = np.flatnonzero(ok)
    cols = idx[k, None] + np.arange(-1, 3)[None, :]
    ys = y[k[:, None], cols]
    xs = x[cols]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        xi = np.zeros(k.size)
        for m in range(4):  # Lagrange basis in y, evaluated at y = 0
            w = np.ones(k.size)
            for q in range(4):
                if q != m:
                    w *= (0.0 - ys[:, q]) / (ys[:, m] - ys[:, q])
            xi += w * xs[:, m]
        tk = (xi - xs[:, 1]) / (xs[:, 2] - xs[:, 1])
    t[k] = np.where(np.isfinite(tk) & (tk > 0.0) & (tk < 1.0), tk, np.nan)
    return t


class _Roots:
    """Chandrupatla's method ([Chandrupatla1997]: inverse quadratic interpolation where it is safe, else bisection),
    vectorised over brackets [a, b] with f(a) f(b) < 0, to |b - a| <= 2 tol, tol = ROOT_XTOL (1 + |x|), or to a point
    where |f| <= ROOT_FTOL or the Newton step on the bracket's secant is within tol (the root is then that step's
    end); the first step is :func:`_inverse_cubic`'s, else the secant of the bracket. The root is the point with the
    smallest |f| evaluated plus its Newton step, and its L_1 the value computed there plus the same step along the
    secant of L_1 to the nearer of its other two points (the value at the root to first order), or L_1 evaluated at
    the root where that secant and step are long (:data:`SECANT_STEP`)."""

    def __init__(
        self,
        a: np.ndarray,
        b: np.ndarray,
        fa: np.ndarray,
        fb: np.ndarray,
        La: np.ndarray,
        Lb: np.ndarray,
        t0: np.ndarray | None = None,
    ):
        self.x1, self.f1 = a.astype(float), fa.astype(float)  # x1: the newest point; x2: the other end of the bracket
        self.x2, self.f2 = b.astype(float), fb.astype(float)
        self.x3, self.f3 = self.x2.copy(), self.f2.copy()
        self.L1 = La.astype(complex)  # L_1 at x1 and x2
        self.L2 = Lb.astype(complex)
        with np.errstate(divide="ignore", invalid="ignore"):
            secant = np.nan_to_num(fa / (fa - fb), nan=0.5)
        self.t = np.clip(secant if t0 is None else np.where(np.isfinite(t0), t0, secant), 0.0, 1.0)
        self.active = np.ones(a.size, bool)
        self.best_x = np.where(np.abs(fa) <= np.abs(fb), a, b).astype(float)
        self.best_L = np.where(np.abs(fa) <= np.abs(fb), self.L1, self.L2)
        self.best_f = np.minimum(np.abs(fa), np.abs(fb)).astype(float)
        self.best_dx = np.zeros(a.size)  # the Newton step from best_x (the bracket's secant slope)
        self.best_dL = np.zeros(a.size, complex)  # the change of L_1 along that step (the secant of L_1)
        self.best_span = np.full(a.size, np.inf)  # the length of that secant
        self.want_L = np.zeros(a.size, bool)  # stopped with a long secant: L_1 at the root still to be evaluated
        self.final = np.zeros(0, int)
        self._settle(np.ones(a.size, bool))
        self.xt = np.zeros(0)

    def active_gain(self, is_gain: np.ndarray) -> np.ndarray:
        return is_gain[self.active]

    def _settle(self, which: np.ndarray) -> None:
        """Stop the brackets (of ``which``) that are narrow enough; clip the others' next step t."""
        x1, x2 = self.x1[which], self.x2[which]
        width = np.abs(x2 - x1)
        tol = ROOT_XTOL * (1.0 + np.abs(np.where(np.abs(self.f1[which]) < np.abs(self.f2[which]), x1, x2)))
        with np.errstate(divide="ignore", invalid="ignore"):
            tl = np.where(width > 0, tol / width, np.inf)
        # done: narrow enough, or the newest point's value at the level of rounding (|ln|L|| or |sin angle L| <=
        # ROOT_FTOL: within ROOT_FTOL / slope of the root, the slopes being those of ln|L| and angle L in ln w), or
        # the Newton step on the bracket's secant (which the result takes) within tol, or its error: from x1 with
        # the secant slope f[x1, x2] it is about |step| |f[x1, x2, x3] / f[x1, x2]| |x2 - x1| (f'' / 2f' from the
        # divided differences of the last three points), taken 10 times
        f1, f2, x3, f3 = self.f1[which], self.f2[which], self.x3[which], self.f3[which]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            s12 = (f2 - f1) / (x2 - x1)
            newton = np.abs(f1 / s12)
            curvature = np.abs(((f3 - f1) / (x3 - x1) - s12) / (x3 - x2) / s12)
            step_error = 10.0 * newton * curvature * width
        done = (
            (tl > 0.5)
            | (np.abs(f1) <= ROOT_FTOL)
            | (newton <= tol)
            | (step_error <= tol)
            | (f2 == 0)
            | ~np.isfinite(width)
        )
        stopped = np.flatnonzero(which)[done & self.active[which]]
        # L_1 is evaluated at a root in the next step where its value along the secant, off by about
        # |L_1''| span |step| / 2, could be off by more than SECANT_STEP |L_1''| / 2 (a long secant and a long step:
        # roots stopped after the first step, whose other points are the scan's)
        self.want_L[stopped[self.best_span[stopped] * np.abs(self.best_dx[stopped]) > SECANT_STEP]] = True
        self.active[stopped] = False
        self.t[which] = np.clip(self.t[which], np.minimum(tl, 0.5), 1.0 - np.minimum(tl, 0.5))

    def final_points(self) -> np.ndarray:
        """The roots whose L_1 is to be evaluated at the root (:meth:`set_final`)."""
        self.final = np.flatnonzero(self.want_L)
        self.want_L[self.final] = False
        return self.best_x[self.final] + self.best_dx[self.final]

    def set_final(self, L: np.ndarray) -> None:
        self.best_L[self.final], self.best_dL[self.final] = L, 0.0

    def points(self) -> np.ndarray:
        a = self.active
        self.xt = self.x1[a] + self.t[a] * (self.x2[a] - self.x1[a])
        return self.xt

    def update(self, ft: np.ndarray, Lt: np.ndarray) -> None:
        a = np.flatnonzero(self.active)
        xt = self.xt
        x1, f1, x2, f2, L1, L2 = self.x1[a], self.f1[a], self.x2[a], self.f2[a], self.L1[a], self.L2[a]
        same = np.sign(ft) == np.sign(f1)
        # same sign as f1: x3 <- x1, x1 <- xt (x2 stays); else x3 <- x2, x2 <- x1, x1 <- xt
        x3 = np.where(same, x1, x2)
        f3 = np.where(same, f1, f2)
        x2n, f2n, L2n = np.where(same, x2, x1), np.where(same, f2, f1), np.where(same, L2, L1)
        self.x3[a], self.f3[a] = x3, f3
        self.x2[a], self.f2[a], self.L2[a] = x2n, f2n, L2n
        self.x1[a], self.f1[a], self.L1[a] = xt, ft, Lt
        better = ~(np.abs(ft) >= self.best_f[a])  # NaN is not better
        sel = a[better]
        self.best_x[sel], self.best_f[sel], self.best_L[sel] = xt[better], np.abs(ft[better]), Lt[better]
        with np.errstate(divide="ignore", invalid="ignore"):
            dx = -ft * (x2n - xt) / (f2n - ft)
            dx = np.where(np.isfinite(dx) & (np.abs(dx) <= np.abs(x2n - xt)), dx, 0.0)
            # L_1 along the step: its secant to the nearer of the other two points (x2, or x3 on the same side)
            L3 = np.where(same, L1, L2)
            x3_nearer = np.abs(x3 - xt) < np.abs(x2n - xt)
            x_near, L_near = np.where(x3_nearer, x3, x2n), np.where(x3_nearer, L3, L2n)
            dL = (L_near - Lt) / (x_near - xt) * dx
        self.best_dx[sel] = dx[better]
        self.best_dL[sel] = np.where(np.isfinite(dL), dL, 0.0)[better]
        self.best_span[sel] = np.abs(x_near - xt)[better]
        with np.errstate(divide="ignore", invalid="ignore"):
            xi = (xt - x2n) / (x3 - x2n)
            phi = (ft - f2n) / (f3 - f2n)
            iqi = (phi**2 < xi) & ((1 - phi) ** 2 < 1 - xi)
            t_iqi = ft / (f2n - ft) * f3 / (f2n - f3) + (x3 - xt) / (x2n - xt) * ft / (f3 - ft) * f2n / (f3 - f2n)
        self.t[a] = np.where(iqi & np.isfinite(t_iqi), t_iqi, 0.5)
        which = np.zeros(self.active.size, bool)
        which[a] = True
        self._settle(which)

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        """The roots and L_1 at each (NaN where L_1 was never evaluated at the root: filled by the caller)."""
        return self.best_x + self.best_dx, self.best_L + self.best_dL


class _PeakGrids:
    """The largest |S| near the sampled maximum S[i]: two grids of 9 points (spacings h/64 and h/32768, h the
    scan's spacing: 1.4e-7 in ln w), each centred on the vertex of the parabola through the previous best sample and
    its neighbours (the scan's first); the result is the best sample (never below S[i])."""

    STAGES = 2

    def __init__(self, x: np.ndarray, S: np.ndarray, i: int):
        h = (x[i + 1] - x[i - 1]) / 2
        self.spacing = h / 64
        self.best_x, self.best_s = float(x[i]), float(S[i])
        den = S[i - 1] - 2 * S[i] + S[i + 1]  # the vertex of the parabola through the scan's samples i - 1 .. i + 1
        shift = float(np.clip(0.5 * (S[i - 1] - S[i + 1]) / den, -1.0, 1.0)) if den < 0 else 0.0
        self.centre = float(x[i]) + shift * h
        self.stage = 0
        self.xs = np.zeros(0)

    def points(self) -> np.ndarray:
        if self.stage >= self.STAGES:
            return np.zeros(0)
        self.xs = self.centre + self.spacing * np.arange(-4, 5)
        return self.xs

    def update(self, s: np.ndarray) -> None:
        ok = np.isfinite(s)
        if ok.any():
            j = int(np.nanargmax(np.where(ok, s, -np.inf)))
            if s[j] > self.best_s:
                self.best_x, self.best_s = float(self.xs[j]), float(s[j])
            self.centre = float(self.xs[j])
            if 0 < j < s.size - 1 and np.all(ok[j - 1 : j + 2]):
                den = s[j - 1] - 2 * s[j] + s[j + 1]
                if den < 0:
                    self.centre += float(np.clip(0.5 * (s[j - 1] - s[j + 1]) / den, -1.0, 1.0)) * self.spacing
        self.spacing /= 512
        self.stage += 1

    def result(self) -> tuple[float, float]:
        return self.best_x, self.best_s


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
