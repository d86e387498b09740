"""The parameter table of the presets (names, defaults, units, ranges, labels; the named choices) and the preset
names: the contract of the API and the UI, importable without the numerics (the CLI's help, the server's start)."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class ParamSpec:
    value: float | bool
    unit: str
    min: float | None
    max: float | None
    label: str

    @property
    def range(self) -> tuple[float, float]:
        """(min, max) of a numeric parameter."""
        if self.min is None or self.max is None:
            raise TypeError(f"{self.label} has no numeric range")
        return self.min, self.max


W_C_DEFAULT = 942.0

#: Parameter names are the contract of the API and the UI. Paper defaults (§4.1).
PARAMS: dict[str, ParamSpec] = {
    "w_c_rad_s": ParamSpec(W_C_DEFAULT, "rad/s", 1.0, 1e5, "ω_c, bandwidth (normalisation)"),
    "k_p": ParamSpec(3.49, "", 1e-6, 1e6, "k_p, proportional gain"),
    "w_i_rad_s": ParamSpec(94.28, "rad/s", 1e-3, 1e5, "ω_i, integrator corner"),
    "w_d_rad_s": ParamSpec(188.57, "rad/s", 1e-3, 1e6, "ω_d, lead zero"),
    "w_t_rad_s": ParamSpec(4714.0, "rad/s", 1e-3, 1e6, "ω_t, lead pole"),
    "w_f_rad_s": ParamSpec(9428.0, "rad/s", 1e-3, 1e6, "ω_f, low-pass filter"),
    "w_i2_rad_s": ParamSpec(2 * math.pi * 30, "rad/s", 1e-3, 1e5, "ω_I2, second integrator corner"),
    "w_b_rad_s": ParamSpec(2 * math.pi * 0.01, "rad/s", 1e-4, 1e5, "ω_b, band-pass LPF/HPF corner"),
    "w_r_rad_s": ParamSpec(1317.0, "rad/s", 1e-2, 1e6, "ω_r, CgLp corner"),
    "w_f_cglp_rad_s": ParamSpec(10 * W_C_DEFAULT, "rad/s", 1e-2, 1e7, "ω_f,cglp, CgLp lead pole (10 ω_c)"),
    "gamma": ParamSpec(0.0, "", -0.99, 0.99, "γ, reset value of every reset element (0 = full reset)"),
    "normalize": ParamSpec(True, "", None, None, "bandwidth normalisation (0 dB at ω_c)"),
}

#: How the band-pass factor 1 + I·LPF + I·HPF (paper §3.1, Fig. "Band-pass resetting part") is realised as states.
#: The transfer function with nothing reset is 1 + ω_I2/s in every one; they differ in which states exist and so in
#: what a reset does. ``docs/model-vs-measurement.md`` compares them against Table 1.
BANDPASS_REALISATIONS: dict[str, str] = {
    "integrator_first": "each branch e → I → filter; the reset piece alone resets. In C(IbHPF) the integrator "
    "before the HPF is unobservable (the HPF's zero at s = 0 cancels it) and drifts",
    "filter_first": "each branch e → filter → I; the reset piece alone resets. Every integrator is observable",
    "reset_with_filter": "as integrator_first, but in C(IbLPF) and C(IbHPF) the branch's filter state resets "
    "together with its integrator, so the branch output restarts from 0 as a Clegg integrator's does",
    "minimal_linear_branch": "as integrator_first, but the branch that does not reset is realised minimally "
    "(I·HPF = ω_I2/(s+ω_b), one state; I·LPF is minimal already)",
}
BANDPASS_REALISATION_DEFAULT = "filter_first"


@dataclass(frozen=True)
class ChoiceSpec:
    """A parameter that takes one of named values (not a slider: not in :data:`PARAMS`)."""

    value: str
    options: dict[str, str]  # value → what it means
    label: str


#: Named-choice parameters of the presets, by name; given like the numeric ones (``preset(id, name=value)``).
CHOICES: dict[str, ChoiceSpec] = {
    "bandpass_realisation": ChoiceSpec(
        BANDPASS_REALISATION_DEFAULT, BANDPASS_REALISATIONS, "realisation of the band-pass reset factor"
    ),
}

PRESETS: dict[str, str] = {
    "pid": "PID",
    "pi2d": "PI²D",
    "picid": "PI(CI)D",
    "c_iblpf": "C(IbLPF)",
    "c_ibhpf": "C(IbHPF)",
    "c_lpf": "C(LPF)",
    "c_hpf": "C(HPF)",
    "cglp_pi2d": "CgLp-PI²D",
}
