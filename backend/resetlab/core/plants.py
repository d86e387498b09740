"""Plants: the stage model, a transfer function with delay, and a measured FRF."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from .errors import InvalidSystemError, PlantError

if TYPE_CHECKING:  # python-control loads where first used (see blocks.py)
    import control

# Fitted mass-spring-damper of the TU Delft flexure stage (DESIGN.md): m x'' + c x' + k x
STAGE_MASS = 83.57
STAGE_DAMPING = 279.4
STAGE_STIFFNESS = 5.837e5
STAGE_W_C_RAD_S = 942.0  # the paper's bandwidth, 150 Hz
STAGE_PM_DEG = 30.0  # the paper's PID phase margin

#: Why a measured FRF cannot be simulated: the reason of its :class:`PlantError` (see :func:`no_time_domain_model`)
FRF_NO_TIME_DOMAIN_MODEL = (
    "a measured FRF has no time-domain model: it can be used for frequency analysis only; "
    "fit a transfer function (kind 'tf') to simulate"
)


def no_time_domain_model(purpose: str | None = None) -> str:
    """The refusal of a measured FRF where a time-domain model is needed, after ``purpose`` when given:
    ``no_time_domain_model("tuning simulates the loop")`` is "tuning simulates the loop: a measured FRF has no ..."."""
    return f"{purpose}: {FRF_NO_TIME_DOMAIN_MODEL}" if purpose else FRF_NO_TIME_DOMAIN_MODEL


class Plant:
    """A SISO plant P(jw), input in volts, output in micrometres."""

    name: str
    kind: str

    def freqresp(self, w_rad_s) -> np.ndarray:
        """P(jw); NaN where the plant is unknown (outside a measured FRF's range)."""
        raise NotImplementedError

    def rational_freqresp(self, w_rad_s) -> np.ndarray:
        """P(jw) without its pure delay (used to unwrap the phase exactly)."""
        return self.freqresp(w_rad_s)

    delay_s: float = 0.0

    def simulation_model(self) -> tuple[control.TransferFunction, float]:
        """(delay-free rational part, delay in s) for time simulation."""
        raise NotImplementedError

    def freq_range_hz(self) -> tuple[float, float]:
        return (0.0, np.inf)


@dataclass(frozen=True, eq=False)
class TransferFunctionPlant(Plant):
    """P(s) = num(s)/den(s) · e^{-s delay_s}; must be proper with finite coefficients."""

    num: tuple[float, ...]
    den: tuple[float, ...]
    delay_s: float = 0.0
    name: str = "custom"
    kind: str = field(default="tf", init=False)

    def __post_init__(self):
        blk = self._rational  # validates: finite, proper
        d = float(self.delay_s)
        if not np.isfinite(d) or d < 0:
            raise InvalidSystemError(f"delay_s must be finite and >= 0, got {self.delay_s!r}", "delay_s")
        object.__setattr__(self, "delay_s", d)
        object.__setattr__(self, "num", blk.num)
        object.__setattr__(self, "den", blk.den)

    @cached_property
    def tf(self) -> control.TransferFunction:
        import control

        return control.tf(list(self.num), list(self.den))

    @cached_property
    def _rational(self):
        from .blocks import tf

        return tf(self.num, self.den)

    def rational_freqresp(self, w_rad_s) -> np.ndarray:
        return self._rational.freqresp(1j * np.asarray(w_rad_s, float))

    def freqresp(self, w_rad_s) -> np.ndarray:
        w = np.asarray(w_rad_s, float)
        return self.rational_freqresp(w) * np.exp(-1j * w * self.delay_s)

    def simulation_model(self):
        return self.tf, self.delay_s

    def to_dict(self):
        return {"kind": "tf", "num": list(self.num), "den": list(self.den), "delay_s": self.delay_s}


@dataclass(frozen=True, eq=False)
class FrdPlant(Plant):
    """A measured frequency response: interpolated on log-frequency in magnitude (dB) and unwrapped phase.

    Usable for frequency analysis only; outside ``[freq_hz[0], freq_hz[-1]]`` the response is NaN.
    """

    freq_hz: np.ndarray
    response: np.ndarray
    name: str = "measured FRF"
    kind: str = field(default="frd", init=False)

    def __post_init__(self):
        f = np.asarray(self.freq_hz, float).ravel()
        r = np.asarray(self.response, complex).ravel()
        if f.size < 2 or f.size != r.size:
            raise InvalidSystemError("an FRF needs at least two points and one response per frequency", "freq_hz")
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(r))):
            raise InvalidSystemError("FRF frequencies and responses must be finite", "freq_hz")
        if np.any(f <= 0) or np.any(np.diff(f) <= 0):
            raise InvalidSystemError("FRF frequencies must be positive and strictly increasing", "freq_hz")
        if np.any(r == 0):
            raise InvalidSystemError("FRF response has zero magnitude (no finite dB value)", "response")
        object.__setattr__(self, "freq_hz", f)
        object.__setattr__(self, "response", r)

    @cached_property
    def _tables(self):
        return np.log(self.freq_hz), np.log(np.abs(self.response)), np.unwrap(np.angle(self.response))

    def freqresp(self, w_rad_s) -> np.ndarray:
        lf, lmag, ph = self._tables
        x = np.log(np.asarray(w_rad_s, float) / (2 * np.pi))
        inside = (x >= lf[0] - 1e-12) & (x <= lf[-1] + 1e-12)
        out = np.exp(np.interp(x, lf, lmag) + 1j * np.interp(x, lf, ph))
        return np.where(inside, out, np.nan + 0j)

    def simulation_model(self):
        raise PlantError(no_time_domain_model())

    def freq_range_hz(self):
        return float(self.freq_hz[0]), float(self.freq_hz[-1])

    def to_dict(self):
        return {
            "kind": "frd",
            "freq_hz": self.freq_hz.tolist(),
            "re": self.response.real.tolist(),
            "im": self.response.imag.tolist(),
        }


def tf_plant(num, den, delay_s: float = 0.0, name: str = "custom") -> TransferFunctionPlant:
    return TransferFunctionPlant(tuple(np.atleast_1d(num)), tuple(np.atleast_1d(den)), delay_s, name)


def frd_plant(freq_hz, response, name: str = "measured FRF") -> FrdPlant:
    return FrdPlant(np.asarray(freq_hz, float), np.asarray(response, complex), name)


def solve_stage_gain_delay(w_c_rad_s: float = STAGE_W_C_RAD_S, pm_deg: float = STAGE_PM_DEG) -> tuple[float, float]:
    """K and tau such that the paper's PID on K e^{-s tau}/(m s^2 + c s + k)·m crosses 0 dB at w_c with PM pm_deg.

    |PID(jw_c) P0(jw_c)| K = 1 fixes K; the phase condition angle(PID P0)(jw_c) - w_c tau = -180° + PM fixes tau
    (P0 = 1/(s^2 + 2 zeta w_n s + w_n^2), DESIGN.md).
    """
    from .describing import hosidf_w
    from .presets import structure

    pid = structure("pid").compile()
    w = np.array([w_c_rad_s])
    c = hosidf_w(pid, w, [1])[0, 0]
    p0 = 1.0 / np.polyval([1.0, STAGE_DAMPING / STAGE_MASS, STAGE_STIFFNESS / STAGE_MASS], 1j * w_c_rad_s)
    K = 1.0 / abs(c * p0)
    lag = np.angle(c * p0) + np.pi - np.deg2rad(pm_deg)  # phase the delay must remove
    tau = np.mod(lag, 2 * np.pi) / w_c_rad_s
    return float(K), float(tau)


def stage_plant() -> TransferFunctionPlant:
    """The stage model of DESIGN.md: K e^{-s tau} / (s^2 + 2 zeta w_n s + w_n^2), K and tau solved."""
    K, tau = _stage_gain_delay()
    den = (1.0, STAGE_DAMPING / STAGE_MASS, STAGE_STIFFNESS / STAGE_MASS)
    return TransferFunctionPlant((K,), den, tau, name="stage")


@functools.cache
def _stage_gain_delay() -> tuple[float, float]:
    return solve_stage_gain_delay()
