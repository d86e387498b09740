"""The API contract: pydantic v2 models, and their conversion to core objects.

Shape problems are pydantic's 422s; domain problems (improper TF, unstable mode, ...) are the core's typed
errors, re-raised as :class:`FieldError` with the path of the offending field.
"""

from __future__ import annotations

import itertools
from typing import Annotated, Literal

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator

from ...core import blocks as core_blocks
from ...core.controller import Controller
from ...core.errors import ResetLabError
from ...core.plants import Plant, frd_plant, stage_plant, tf_plant
from ...core.presets import BANDPASS_REALISATION_DEFAULT, BANDPASS_REALISATIONS, PARAMS, preset
from ..errors import domain

MAX_FREQS = 20_000
MAX_CONTROLLERS = 16
MAX_COEFFS = 40
MAX_STATES = 40
MAX_BLOCK_DEPTH = 12
MAX_RESET_INTERVAL_S = 1.0

Finite = Annotated[float, Field(allow_inf_nan=False)]
ResetInterval = Annotated[
    float,
    Field(
        ge=0.0,
        le=MAX_RESET_INTERVAL_S,
        allow_inf_nan=False,
        description="time regularisation: no reset within this time of the previous one (0: every sign change "
        "of the trigger signal resets)",
    ),
]
StrictFinite = Annotated[float, Field(allow_inf_nan=False, strict=True)]
PresetId = Literal["pid", "pi2d", "picid", "c_iblpf", "c_ibhpf", "c_lpf", "c_hpf", "cglp_pi2d"]
Gamma = Annotated[float, Field(gt=-1.0, le=1.0, allow_inf_nan=False, description="reset value (0 = full reset)")]
#: the per-controller fields of an analysis a request can ask for (``AnalyzeRequest.include``): those of
#: :class:`.responses.AnalyzeResult` besides its id and name
AnalyzeField = Literal[
    "gain_scale",
    "df",
    "hosidf",
    "loop",
    "harmonic_loops",
    "loop_phase_deg",
    "sensitivity",
    "undefined_points",
    "margins",
    "closed_loop",
    "closed_loop_disturbance",
]


def _increasing(freq_hz: list[float] | None) -> list[float] | None:
    """A frequency list is sorted and has no repeats (each point of an answer is one frequency)."""
    if freq_hz is not None and any(b <= a for a, b in itertools.pairwise(freq_hz)):
        raise ValueError("freq_hz must be strictly increasing (sorted, no repeats)")
    return freq_hz


class Strict(BaseModel):
    """No unknown fields, no non-finite numbers, no coercion: a number is a JSON number (not a string or a
    boolean), a boolean a JSON boolean, an integer a JSON integer."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)


class TFSpec(Strict):
    num: list[Finite] = Field(min_length=1, max_length=MAX_COEFFS)
    den: list[Finite] = Field(min_length=1, max_length=MAX_COEFFS)


class SSSpec(Strict):
    A: list[list[Finite]] = Field(max_length=MAX_STATES)
    B: list[list[Finite]] = Field(max_length=MAX_STATES)
    C: list[list[Finite]] = Field(max_length=1)
    D: list[list[Finite]] = Field(min_length=1, max_length=1)
    reset: list[Gamma | None] | None = Field(default=None, max_length=MAX_STATES)


class BlockSpec(Strict):
    """Exactly one of ``tf``, ``series``, ``parallel``, ``ss``; ``reset`` = gamma marks all its states."""

    tf: TFSpec | None = None
    series: list[BlockSpec] | None = Field(default=None, min_length=1, max_length=64)
    parallel: list[BlockSpec] | None = Field(default=None, min_length=1, max_length=64)
    ss: SSSpec | None = None
    reset: Gamma | None = None
    label: str | None = Field(default=None, max_length=80)

    @model_validator(mode="after")
    def _one_kind(self):
        kinds = [k for k in ("tf", "series", "parallel", "ss") if getattr(self, k) is not None]
        if len(kinds) != 1:
            raise ValueError("a block is exactly one of tf, series, parallel, ss")
        if _depth(self) > MAX_BLOCK_DEPTH:
            raise ValueError(f"blocks nest deeper than {MAX_BLOCK_DEPTH} levels")
        if (n := _states(self)) > MAX_STATES:
            raise ValueError(f"the block diagram has {n} states, more than {MAX_STATES} (as for ss)")
        return self

    def to_core(self) -> core_blocks.Block:
        if self.ss is not None:
            return core_blocks.ss_block(self.ss.A, self.ss.B, self.ss.C, self.ss.D, reset=self.reset, label=self.label)
        return core_blocks.from_dict(self.model_dump(exclude_none=True) | {"reset": self.reset})


def _states(b: BlockSpec) -> int:
    """The states the block diagram compiles to: a transfer function's order, a state space's size, summed."""
    if b.tf is not None:
        return max(len(b.tf.num), len(b.tf.den)) - 1
    if b.ss is not None:
        return len(b.ss.A)
    return sum(_states(k) for k in (b.series or []) + (b.parallel or []))


def _depth(b: BlockSpec) -> int:
    kids = (b.series or []) + (b.parallel or [])
    return 1 + max((_depth(k) for k in kids), default=0)


PARAMS_DESCRIPTION = (
    "preset parameters by name (numbers, `normalize` a boolean); `bandpass_realisation` takes one of "
    + ", ".join(f"`{k}`" for k in BANDPASS_REALISATIONS)
    + f" (default `{BANDPASS_REALISATION_DEFAULT}`): the states of the band-pass factor, see the README"
)
#: ``params`` of a request for all presets at once (the table): checked before any call
PresetParams = Annotated[dict[str, float | bool | str] | None, Field(default=None, description=PARAMS_DESCRIPTION)]


class ControllerSpec(Strict):
    """Exactly one of ``preset`` (with ``params``), ``blocks``, ``ss``."""

    preset: PresetId | None = None
    params: dict[str, float | bool | str] | None = Field(
        default=None,
        description=PARAMS_DESCRIPTION + " (checked where the controller is built: a refusal's loc names it)",
    )
    blocks: BlockSpec | None = None
    ss: SSSpec | None = None
    name: str | None = Field(default=None, max_length=80)
    normalize: bool | None = None
    w_c_rad_s: Finite | None = Field(default=None, gt=0)
    reset_trigger: TFSpec | None = Field(
        default=None,
        description="shaped reset: the reset states jump where e_s = C_s e crosses zero, C_s = num/den a proper, "
        "asymptotically stable transfer function (descending powers of s) on the controller input e; null: the "
        "reset follows e",
    )

    @model_validator(mode="after")
    def _one_kind(self):
        kinds = [k for k in ("preset", "blocks", "ss") if getattr(self, k) is not None]
        if len(kinds) != 1:
            raise ValueError("a controller is exactly one of preset, blocks, ss")
        if self.params is not None and self.preset is None:
            raise ValueError("params go with a preset")
        for k, v in (self.params or {}).items():
            if isinstance(v, float) and not np.isfinite(v):
                raise ValueError(f"params.{k} must be finite")
        return self

    def to_core(self, index: int) -> Controller:
        c = self._untriggered(index)
        if self.reset_trigger is None:
            return c
        try:
            return c.with_options(system=c.system.with_trigger(self.reset_trigger.model_dump()))
        except ResetLabError as exc:
            raise domain(("controllers", index), exc) from None

    def _untriggered(self, index: int) -> Controller:
        loc = ("controllers", index)
        try:
            if self.preset is not None:
                params = dict(self.params or {})
                if "reset_trigger" in params:  # a field of the controller, not a preset parameter
                    raise ResetLabError(
                        "unknown parameter 'reset_trigger': the trigger filter is the controller's field reset_trigger",
                        "params.reset_trigger",
                    )
                if self.normalize is not None:
                    params["normalize"] = self.normalize
                if self.w_c_rad_s is not None:
                    params["w_c_rad_s"] = self.w_c_rad_s
                c = preset(self.preset, **params)
                return c.with_options(name=self.name) if self.name else c
            w_c = self.w_c_rad_s or float(PARAMS["w_c_rad_s"].value)
            norm = bool(self.normalize) if self.normalize is not None else False
            if self.blocks is not None:
                return Controller.from_block(
                    self.blocks.to_core(), name=self.name or "blocks", normalize=norm, w_c_rad_s=w_c
                )
            s = self.ss
            assert s is not None  # exactly one kind (the validator)
            sys = core_blocks.state_space(s.A, s.B, s.C, s.D, s.reset)
            return Controller(sys, name=self.name or "state space", normalize=norm, w_c_rad_s=w_c)
        except ResetLabError as exc:
            kind = "preset" if self.preset is not None else ("blocks" if self.blocks is not None else "ss")
            field = exc.field or ""
            prefix = loc if field.startswith("params") else (*loc, kind)
            raise domain(prefix, exc) from None


class PlantSpec(Strict):
    kind: Literal["stage", "tf", "frd"] = "stage"
    num: list[Finite] | None = Field(default=None, min_length=1, max_length=MAX_COEFFS)
    den: list[Finite] | None = Field(default=None, min_length=1, max_length=MAX_COEFFS)
    delay_s: Finite = Field(default=0.0, ge=0.0, le=1.0)
    freq_hz: list[Finite] | None = Field(default=None, min_length=2, max_length=MAX_FREQS)
    re: list[Finite] | None = Field(default=None, max_length=MAX_FREQS)
    im: list[Finite] | None = Field(default=None, max_length=MAX_FREQS)

    @model_validator(mode="after")
    def _fields(self):
        if self.kind == "tf" and (self.num is None or self.den is None):
            raise ValueError("a tf plant needs num and den")
        if self.kind == "frd":
            if self.freq_hz is None or self.re is None or self.im is None:
                raise ValueError("an frd plant needs freq_hz, re and im")
            if not len(self.freq_hz) == len(self.re) == len(self.im):
                raise ValueError("freq_hz, re and im must have the same length")
        return self

    def to_core(self) -> Plant:
        try:
            if self.kind == "tf":
                return tf_plant(self.num, self.den, self.delay_s)
            if self.kind == "frd":
                return frd_plant(self.freq_hz, np.asarray(self.re) + 1j * np.asarray(self.im))
            return stage_plant()
        except ResetLabError as exc:
            raise domain(("plant",), exc) from None


class GridSpec(Strict):
    f_min_hz: Finite = Field(gt=0)
    f_max_hz: Finite = Field(gt=0)
    points: int = Field(ge=2, le=MAX_FREQS)

    @model_validator(mode="after")
    def _order(self):
        if not self.f_min_hz < self.f_max_hz:
            raise ValueError("f_min_hz must be below f_max_hz")
        return self

    def freq_hz(self) -> np.ndarray:
        return np.logspace(np.log10(self.f_min_hz), np.log10(self.f_max_hz), self.points)


def _odd_harmonics(n: int) -> int:
    if n % 2 == 0:
        raise ValueError("harmonics is the highest odd order (1, 3, ..., 99)")
    return n


class AnalyzeRequest(Strict):
    plant: PlantSpec = Field(default_factory=PlantSpec)
    controllers: list[ControllerSpec] = Field(min_length=1, max_length=MAX_CONTROLLERS)
    freq_hz: Annotated[
        list[Annotated[float, Field(gt=0, allow_inf_nan=False)]] | None,
        Field(default=None, min_length=1, max_length=MAX_FREQS),
        AfterValidator(_increasing),
    ]
    grid: GridSpec | None = None
    harmonics: int = Field(default=9, ge=1, le=99, description="highest odd harmonic order")
    closed_loop: bool = Field(default=True, description="include closed_loop / closed_loop_disturbance")
    margins: bool = Field(default=True, description="compute margins (false: margins null, e.g. while dragging)")
    include: list[AnalyzeField] | None = Field(
        default=None,
        max_length=32,
        description="the fields of each result to answer (besides id and name), e.g. only what a client draws; the "
        "others are neither computed nor sent. Absent: all of them. `margins` and `closed_loop` still apply: a "
        "closed loop is answered when asked for by both, margins are null when `margins` is false",
    )

    @model_validator(mode="after")
    def _grid(self):
        if (self.freq_hz is None) == (self.grid is None):
            raise ValueError("give exactly one of freq_hz and grid")
        _odd_harmonics(self.harmonics)
        return self

    def frequencies(self) -> np.ndarray:
        if self.freq_hz is not None:
            return np.asarray(self.freq_hz, float)
        assert self.grid is not None  # exactly one of freq_hz and grid (the validator)
        return self.grid.freq_hz()


class ScenarioSpec(Strict):
    kind: Literal["step", "sine", "noise"] = "step"
    target: Literal["reference", "disturbance"] = "reference"
    freq_hz: Finite = Field(default=10.0, gt=0, le=5e5)
    amplitude: Finite = Field(default=1.0, ge=-1e9, le=1e9)
    rms: Finite = Field(default=1.0, ge=0, le=1e9)
    band_hz: Annotated[tuple[StrictFinite, StrictFinite], Field(strict=False)] = (0.5, 30.0)
    duration_s: Finite | None = Field(default=None, gt=0, le=3600)
    seed: int = Field(default=0, ge=0, le=2**32 - 1)


class SimulateRequest(Strict):
    plant: PlantSpec = Field(default_factory=PlantSpec)
    controllers: list[ControllerSpec] = Field(min_length=1, max_length=MAX_CONTROLLERS)
    scenario: ScenarioSpec = Field(default_factory=ScenarioSpec)
    fs_hz: Finite = Field(default=10_000.0, ge=100.0, le=1e6)
    settle_s: Finite | None = Field(default=None, ge=0)
    quantization_um: Finite = Field(default=0.0, ge=0)
    noise_rms_um: Finite = Field(default=0.0, ge=0)
    noise_seed: int = Field(default=0, ge=0, le=2**32 - 1)
    max_points: int = Field(default=5000, ge=10, le=200_000)
    signals: list[Literal["e", "y", "u", "cumulative_psd"]] = Field(
        default=["e", "y", "u", "cumulative_psd"],
        max_length=4,
        description="what each result carries besides its metrics; t_s comes with e, y, u (empty without them)",
    )
    min_reset_interval_s: ResetInterval = 0.0


class TableRequest(Strict):
    plant: PlantSpec = Field(default_factory=PlantSpec)
    params: PresetParams
    duration_s: Finite = Field(default=60.0, ge=1.0, le=120)
    quantization_um: Finite = Field(default=0.0, ge=0)


class ClosedLoopCheckRequest(Strict):
    plant: PlantSpec = Field(default_factory=PlantSpec)
    controllers: list[ControllerSpec] = Field(min_length=1, max_length=MAX_CONTROLLERS)
    freq_hz: Annotated[
        list[Annotated[float, Field(ge=0.1, le=2000.0, allow_inf_nan=False)]],
        Field(min_length=1, max_length=200),
        AfterValidator(_increasing),
    ]
    harmonics: int = Field(default=9, ge=1, le=99)
    target: Literal["reference", "disturbance"] = "reference"
    min_reset_interval_s: ResetInterval = 0.0

    @model_validator(mode="after")
    def _odd(self):
        _odd_harmonics(self.harmonics)
        return self


class CglpDesignRequest(Strict):
    plant: PlantSpec = Field(default_factory=PlantSpec)
    params: dict[str, float | bool] | None = Field(default=None, description="preset parameters by name")
    target_lead_deg: Finite = Field(ge=-90, le=90)
    solve_for: Literal["w_r_rad_s", "gamma"] = "w_r_rad_s"


class StabilityRequest(Strict):
    plant: PlantSpec = Field(default_factory=PlantSpec)
    controllers: list[ControllerSpec] = Field(min_length=1, max_length=MAX_CONTROLLERS)
    pade_order: int = Field(default=3, ge=1, le=8)


class TuneRequest(Strict):
    plant: PlantSpec = Field(default_factory=PlantSpec)
    params: dict[str, float | bool] | None = None
    pm_floor_deg: Finite = Field(default=25.0, gt=0, lt=90, description="phase-margin floor (°), in (0°, 90°)")
    rms: Finite = Field(default=0.01, gt=0, le=1e3)
    band_hz: Annotated[tuple[StrictFinite, StrictFinite], Field(strict=False)] = (0.5, 30.0)
    duration_s: Finite = Field(default=10.0, ge=1.0, le=30.0)
    seed: int = Field(default=0, ge=0, le=2**32 - 1)
    maxiter: int = Field(default=8, ge=1, le=20)
    popsize: int = Field(default=6, ge=3, le=15)


class ExportRequest(Strict):
    plant: PlantSpec = Field(default_factory=PlantSpec)
    controller: ControllerSpec
    fs_hz: Finite = Field(default=10_000.0, ge=100.0, le=1e6)
    name: str = Field(default="resetlab", pattern=r"^[A-Za-z_][A-Za-z0-9_]{0,40}$")
    min_reset_interval_s: ResetInterval = 0.0


class VizRequest(Strict):
    """What the 3D view animates: two presets with the design's parameters on its plant, on one of its scenarios."""

    controllers: Annotated[tuple[PresetId, PresetId], Field(strict=False)] = ("pi2d", "cglp_pi2d")
    scenario: str = Field(default="step 1 µm (reference)", max_length=80)
    plant: PlantSpec = Field(default_factory=PlantSpec, description="a model (stage or tf): the view simulates it")
    params: dict[str, float | bool | str] | None = Field(
        default=None,
        max_length=32,
        description="preset parameters by name, as for a controller's `params`; null: the paper's defaults",
    )


class TriggerDesignRequest(Strict):
    """The reset-trigger design helper: a first-order lead or lag C_s for ``controller`` over ``band_hz``."""

    plant: PlantSpec = Field(default_factory=PlantSpec)
    controller: ControllerSpec = Field(description="the reset controller (its own reset_trigger, if any, is replaced)")
    band_hz: Annotated[tuple[StrictFinite, StrictFinite], Field(strict=False)] = Field(
        description="[f_lo_hz, f_hi_hz]: within 0.1 Hz to 2 kHz, f_lo_hz < f_hi_hz, at most two decades"
    )
    kind: Literal["lead", "lag", "auto"] = "auto"
    min_reset_interval_s: ResetInterval = 0.0
    harmonics: int = Field(default=9, ge=1, le=99)
    target: Literal["reference", "disturbance"] = "reference"

    @model_validator(mode="after")
    def _odd(self):
        _odd_harmonics(self.harmonics)
        return self


#: the metrics a sweep computes per cell (:data:`resetlab.core.sweep.METRICS`)
SweepMetric = Literal[
    "pm_deg", "crossover_hz", "gm_db", "peak_sensitivity_db", "lead_deg_at_wc", "stable", "cl_peak_db", "rms", "max"
]


class SweepRange(Strict):
    """An axis as a range: ``points`` values from ``min`` to ``max``, evenly spaced or evenly in log10."""

    min: Finite
    max: Finite
    points: int = Field(ge=1, le=100)
    scale: Literal["linear", "log"] = "linear"


class SweepRequest(Strict):
    controller: ControllerSpec = Field(description="a preset (with its params): the axes override its parameters")
    plant: PlantSpec = Field(default_factory=PlantSpec)
    grid: dict[str, Annotated[list[Finite], Field(min_length=1, max_length=100)] | SweepRange] = Field(
        min_length=1,
        max_length=2,
        description="one or two axes in order (the first is the rows): a parameter name → its values or a range",
    )
    metrics: list[SweepMetric] = Field(default=["pm_deg"], min_length=1, max_length=9)
    scenario: ScenarioSpec | None = Field(default=None, description="the simulated scenario of `rms` and `max`")
    cl_freq_hz: Finite = Field(default=10.0, ge=0.1, le=2000.0, description="the sine of `cl_peak_db` (Hz)")
    cl_target: Literal["reference", "disturbance"] = "reference"
