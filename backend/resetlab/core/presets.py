"""The eight controllers of the paper (§4.1, DESIGN.md) from one parameter set.

References
----------
.. [Akyuz2019] E. Akyüz, N. Saikumar, S. H. HosseinNia, "Reset Control for Vibration Disturbance Rejection",
   IFAC-PapersOnLine (IFAC conference paper), 2019: "the paper" of the comments.
.. [Saikumar2019] N. Saikumar, R. K. Sinha, S. H. HosseinNia, "'Constant in gain lead in phase' element: application
   in precision motion control", IEEE/ASME Transactions on Mechatronics 24(3), 2019: the CgLp element and the
   correction of its reset corner (alpha).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from .blocks import Block, ResetStateSpace, gain, parallel, series, tf
from .controller import Controller
from .errors import ResetLabError
from .params import (  # noqa: F401 (re-exported: the parameter table's home is params.py)
    BANDPASS_REALISATION_DEFAULT,
    BANDPASS_REALISATIONS,
    CHOICES,
    PARAMS,
    PRESETS,
    W_C_DEFAULT,
    ChoiceSpec,
    ParamSpec,
)


def defaults() -> dict[str, Any]:
    return {**{k: v.value for k, v in PARAMS.items()}, **{k: c.value for k, c in CHOICES.items()}}


def checked_param(name: str, value: Any, ranges: bool = True) -> Any:
    """``value`` of the preset parameter ``name`` as the table wants it: a choice one of its options,
    ``normalize`` a boolean, any other a number (not a boolean or a string), within its range when ``ranges``."""
    where = f"params.{name}"
    if name in CHOICES:
        options = CHOICES[name].options
        if not isinstance(value, str) or value not in options:
            raise ResetLabError(f"{name} must be one of {', '.join(options)}, got {value!r}", where)
        return value
    if name not in PARAMS:
        raise ResetLabError(f"unknown parameter {name!r}; known: {', '.join([*PARAMS, *CHOICES])}", where)
    if name == "normalize":
        if not isinstance(value, bool | np.bool_):
            raise ResetLabError(f"normalize must be true or false, got {value!r}", where)
        return bool(value)
    if isinstance(value, bool | np.bool_ | str) or not isinstance(value, int | float | np.integer | np.floating):
        raise ResetLabError(f"{name} must be a number, got {value!r}", where)
    v = float(value)
    lo, hi = PARAMS[name].range
    if ranges and (not np.isfinite(v) or v < lo or v > hi):
        raise ResetLabError(f"{name} = {value!r} is outside [{lo:g}, {hi:g}] {PARAMS[name].unit}".rstrip(), where)
    return v


def resolve_params(**params) -> dict[str, Any]:
    """Paper defaults overridden by ``params``; names, kinds and ranges are checked (:func:`checked_param`)."""
    return defaults() | {name: checked_param(name, value) for name, value in params.items()}


def cglp_theta_inf(gamma: float) -> float:
    """Θ∞ = 4(1-γ)/(π(1+γ)), the high-frequency DF phase factor of a first-order reset element."""
    return 4 * (1 - gamma) / (np.pi * (1 + gamma))


def _pid(p) -> Block:
    return _pid_block(p["k_p"], p["w_i_rad_s"], p["w_d_rad_s"], p["w_t_rad_s"], p["w_f_rad_s"])


@functools.lru_cache(maxsize=64)
def _pid_block(k_p: float, w_i: float, w_d: float, w_t: float, w_f: float) -> Block:
    """PID = k_p (1 + w_i/s) (s/w_d + 1)/(s/w_t + 1) · 1/(s/w_f + 1)  (paper §4.1): one block for the presets of
    one set of parameters (composed once, :meth:`.blocks.Block._parts`)."""
    return series(
        gain(k_p, label="k_p"),
        tf([1.0, w_i], [1.0, 0.0], label="1 + ω_i/s"),
        tf([1 / w_d, 1.0], [1 / w_t, 1.0], label="lead (s/ω_d+1)/(s/ω_t+1)"),
        tf([1.0], [1 / w_f, 1.0], label="LPF 1/(s/ω_f+1)"),
        label="PID",
    )


def _integrator2(w_i2: float, reset=None) -> Block:
    return tf([w_i2], [1.0, 0.0], reset=reset, label="CI ω_I2/s" if reset is not None else "ω_I2/s")


def _band_pass(p, which: str | None) -> Block:
    how = p.get("bandpass_realisation", BANDPASS_REALISATION_DEFAULT)
    return _band_pass_block(p["gamma"], p["w_b_rad_s"], p["w_i2_rad_s"], how, which)


@functools.lru_cache(maxsize=64)
def _band_pass_block(g: float, wb: float, w_i2: float, how: str, which: str | None) -> Block:
    """1 + I·LPF + I·HPF with I = w_I2/s, LPF = w_b/(s+w_b), HPF = s/(s+w_b); one piece resets (paper §3.1).

    ``how`` (the parameter bandpass_realisation, :data:`BANDPASS_REALISATIONS`) chooses the states; the transfer
    function with nothing reset is 1 + w_I2/s in each: the branches sum to (w_I2/s)(w_b + s)/(s + w_b). One block
    per set of parameters (composed once, :meth:`.blocks.Block._parts`).
    """
    with_filter = how == "reset_with_filter"
    lpf_reset = which == "lpf" or (with_filter and which == "iblpf")
    lpf = tf([wb], [1.0, wb], reset=g if lpf_reset else None, label="LPF ω_b/(s+ω_b)")
    hpf = tf(
        [1.0, 0.0],
        [1.0, wb],
        reset=g if which == "hpf" or (with_filter and which == "ibhpf") else None,
        label="HPF s/(s+ω_b)",
    )
    i_l = _integrator2(w_i2, g if which == "iblpf" else None)
    i_h = _integrator2(w_i2, g if which == "ibhpf" else None)
    b_l: Block
    b_h: Block
    if how == "filter_first":
        b_l, b_h = series(lpf, i_l, label="LPF·I"), series(hpf, i_h, label="HPF·I")
    else:
        b_l, b_h = series(i_l, lpf, label="I·LPF"), series(i_h, hpf, label="I·HPF")
    if how == "minimal_linear_branch" and which in ("iblpf", "lpf"):
        # I·HPF = w_I2 s/(s (s+w_b)) = w_I2/(s+w_b): the integrator the HPF's zero cancels is not a state
        b_h = tf([w_i2], [1.0, wb], label="I·HPF minimal ω_I2/(s+ω_b)")
    return parallel(gain(1.0, label="1"), b_l, b_h, label="band-pass reset factor")


def band_pass_factor(which: str | None = None, **params) -> Block:
    """The band-pass factor alone; ``which`` in {"iblpf", "ibhpf", "lpf", "hpf", None (nothing reset)}."""
    return _band_pass(resolve_params(**params), which)


def structure(preset_id: str, /, **params) -> Block:
    """The block diagram of preset ``preset_id`` with the given parameters (paper defaults otherwise)."""
    p = resolve_params(**params)
    g = p["gamma"]
    pid = _pid(p)
    if preset_id == "pid":
        return pid
    if preset_id == "pi2d":
        return series(pid, tf([1.0, p["w_i2_rad_s"]], [1.0, 0.0], label="1 + ω_I2/s"), label="PI²D")
    if preset_id == "picid":
        # the reset factor (1 + w_I2·CI) sees e directly; PID follows (paper §3.1)
        return series(
            parallel(gain(1.0, label="1"), _integrator2(p["w_i2_rad_s"], g), label="1 + ω_I2·CI"), pid, label="PI(CI)D"
        )
    if preset_id in ("c_iblpf", "c_ibhpf", "c_lpf", "c_hpf"):
        return series(_band_pass(p, preset_id[2:]), pid, label=PRESETS[preset_id])
    if preset_id == "cglp_pi2d":
        # CgLp = R·L, R = 1/(s/w_ra + 1) reset with gamma, w_ra = w_r/alpha, alpha = sqrt(1 + Θ∞²);
        # L = (s/w_r + 1)/(s/w_f,cglp + 1)  (paper eq. 5, DESIGN.md, [Saikumar2019]); in series before PI²D
        w_ra = p["w_r_rad_s"] / np.sqrt(1 + cglp_theta_inf(g) ** 2)
        r = tf([1.0], [1 / w_ra, 1.0], reset=g, label="R 1/(s/ω_rα+1) reset")
        lead = tf([1 / p["w_r_rad_s"], 1.0], [1 / p["w_f_cglp_rad_s"], 1.0], label="L (s/ω_r+1)/(s/ω_f+1)")
        pi2d = structure("pi2d", **params)
        return series(series(r, lead, label="CgLp"), pi2d, label="CgLp-PI²D")
    raise ResetLabError(f"unknown preset {preset_id!r}; known: {', '.join(PRESETS)}", "preset")


# ω_c and normalize only set the normalisation gain (applied in the analysis); every other parameter shapes the
# block diagram, so an ω_c drag compiles nothing.
_GAIN_ONLY = ("w_c_rad_s", "normalize")


@functools.lru_cache(maxsize=256)
def _compiled(preset_id: str, shape: tuple[tuple[str, Any], ...]) -> tuple[Block, ResetStateSpace]:
    block = structure(preset_id, **dict(shape))
    return block, block.compile()


def preset(preset_id: str, /, reset_trigger=None, **params) -> Controller:
    """Preset controller with the paper's defaults; ``params`` override by name (see :data:`PARAMS`).

    ``reset_trigger``: the shaped reset's filter C_s (:func:`~resetlab.core.trigger.make_trigger`); None: the reset
    follows e."""
    p = resolve_params(**params)
    block, system = _compiled(preset_id, tuple((k, v) for k, v in p.items() if k not in _GAIN_ONLY))
    if reset_trigger is not None:
        system = system.with_trigger(reset_trigger)
    return Controller(
        system=system,
        structure=block,
        name=PRESETS[preset_id],
        id=preset_id,
        normalize=bool(p["normalize"]),
        w_c_rad_s=p["w_c_rad_s"],
        params=p,
    )


def all_presets(**params) -> list[Controller]:
    return [preset(i, **params) for i in PRESETS]
