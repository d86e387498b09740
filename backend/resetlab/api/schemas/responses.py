"""The answers of the API: pydantic models describing each JSON body exactly as the routes serialise it.

The routes answer with pre-serialised orjson bytes; these models document the answers in /openapi.json (the
frontend generates its TypeScript types from it) and are not used to validate them. Class names follow the
frontend's interfaces. Non-finite numbers are written as null, so every computed float is ``float | None``;
fields the server always writes are required (no default), fields it may leave out have a default of None.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field
from pydantic.json_schema import JsonDict

Num = float | None
"""A computed float: null where it is not finite (NaN, infinity)."""

Loc = list[str | int]


#: marks an optional field that is null when present (e.g. margins not computed) as well as absent when not asked for
MAY_BE_NULL: JsonDict = {"x-may-be-null": True}


def _absent_not_null(schema: dict[str, Any]) -> None:
    """An optional field is left out of the answer, never null: drop its default and its null alternative (but for
    a field marked :data:`MAY_BE_NULL`, which keeps its null)."""
    required = set(schema.get("required", ()))
    for name, prop in schema.get("properties", {}).items():
        if name in required:
            continue
        prop.pop("default", None)
        if prop.pop("x-may-be-null", False):
            continue
        alternatives = [a for a in prop.get("anyOf", ()) if a != {"type": "null"}]
        if "anyOf" in prop and len(alternatives) == 1:
            del prop["anyOf"]
            prop.update(alternatives[0])


class Answer(BaseModel):
    model_config = ConfigDict(extra="forbid", json_schema_extra=_absent_not_null)


# ------------------------------------------------------------------------------------------------
# Shared pieces


class ComplexSeries(Answer):
    """A complex array, as its real and imaginary parts (null where not finite)."""

    re: list[Num]
    im: list[Num]


class Complex(Answer):
    """One complex number (null parts where not finite)."""

    re: Num
    im: Num


class ValidationIssue(Answer):
    """Where in the request (``loc``) and why (``msg``) it was refused."""

    loc: Loc
    msg: str
    type: str
    ctx: dict[str, float | int | str] | None = Field(
        default=None, description="the violated bounds of a validation error (e.g. le, gt), when it has any"
    )


class ErrorResponse(Answer):
    """The body of every refusal (422, 404, 413, 429): a list of issues."""

    detail: list[ValidationIssue]


class ParseErrorResponse(Answer):
    """A body that could not be read at all (not UTF-8 text, say): FastAPI's 400, with a message."""

    detail: str


# ------------------------------------------------------------------------------------------------
# meta


class HealthResponse(Answer):
    status: Literal["ok"]
    version: str
    analysis_workers: int = Field(description="worker processes computing analyses (0: starting, or none)")


class ParamSpec(Answer):
    value: float | bool
    unit: str
    min: float | None
    max: float | None
    label: str


class ChoiceInfo(Answer):
    """A preset parameter that takes one of named values (given in a controller's or table's `params`)."""

    value: str = Field(description="the default")
    options: dict[str, str] = Field(description="each value and what it means")
    label: str


class PresetController(Answer):
    """A preset controller (the frontend's ``ControllerSpec``) with its block structure."""

    id: str
    name: str
    structure: dict[str, Any] = Field(description="the block tree, as accepted by a controller's `blocks`")


class StagePlantInfo(Answer):
    """The built-in stage model, with its coefficients."""

    kind: Literal["stage"]
    name: str
    num: list[float]
    den: list[float]
    delay_s: float
    default: bool


class PlantKindInfo(Answer):
    """A kind of plant a request may give, with the fields it needs."""

    kind: Literal["tf", "frd"]
    name: str
    fields: list[str]


class PresetsResponse(Answer):
    params: dict[str, ParamSpec]
    choices: dict[str, ChoiceInfo]
    controllers: list[PresetController]
    plants: list[StagePlantInfo | PlantKindInfo]


# ------------------------------------------------------------------------------------------------
# analysis


class Crossover(Answer):
    freq_hz: float
    phase_margin_deg: float


class GainMargin(Answer):
    freq_hz: float
    gain_margin_db: float


class Margins(Answer):
    crossovers: list[Crossover]
    gain_margins: list[GainMargin]
    peak_sensitivity_db: Num
    peak_sensitivity_freq_hz: Num
    phase_margin_deg: Num


class ClosedLoop(Answer):
    """Closed-loop error for a unit sine input at each analysis frequency: the first harmonic E_1, the higher odd
    harmonics E_n and the pseudo-sensitivity S∞ (dB, the peak of their sum)."""

    e1: ComplexSeries
    harmonics: dict[str, ComplexSeries]
    pseudo_sensitivity_db: list[Num]
    resets_per_period: list[Num] = Field(
        description="zero crossings per period of the error rebuilt from the predicted harmonics, "
        "e(θ) = Σ Im(E_n e^{jnθ}), per frequency: 2 where the prediction's two-resets assumption holds"
    )
    assumption: str


_ABSENT = " Absent when the request's `include` leaves it out."


class AnalyzeResult(Answer):
    """One controller's analysis: every field when the request has no `include`, else its id, name and the fields
    it includes."""

    id: str | None = Field(description="the preset's id; null for a controller given by blocks or ss")
    name: str
    gain_scale: Num = Field(
        default=None, description="the normalisation gain applied (1 without)." + _ABSENT, json_schema_extra=MAY_BE_NULL
    )
    df: ComplexSeries | None = Field(default=None, description="C_1(jw), the describing function." + _ABSENT)
    hosidf: dict[str, ComplexSeries] | None = Field(
        default=None, description="C_n(jw) by odd harmonic order 3, 5, ..." + _ABSENT
    )
    loop: ComplexSeries | None = Field(default=None, description="L_1 = C_1 P(jw)." + _ABSENT)
    harmonic_loops: dict[str, ComplexSeries] | None = Field(
        default=None, description="L_n = C_n P(jnw) by odd order 3, 5, ..." + _ABSENT
    )
    loop_phase_deg: list[Num] | None = Field(
        default=None,
        description="the unwrapped phase of L_1; null when the grid is not ascending or L_1 not finite." + _ABSENT,
        json_schema_extra=MAY_BE_NULL,
    )
    sensitivity: ComplexSeries | None = Field(default=None, description="1 / (1 + L_1)." + _ABSENT)
    undefined_points: int | None = Field(
        default=None, description="frequencies where the loop is not defined (null values)." + _ABSENT
    )
    margins: Margins | None = Field(
        default=None, description="null when the request asked for no margins." + _ABSENT, json_schema_extra=MAY_BE_NULL
    )
    closed_loop: ClosedLoop | None = Field(
        default=None, description="for a sine reference; absent if not asked (`closed_loop`, `include`)"
    )
    closed_loop_disturbance: ClosedLoop | None = Field(
        default=None,
        description="for a sine disturbance at the plant input; absent if not asked (`closed_loop`, `include`)",
    )


class AnalyzeResponse(Answer):
    freq_hz: list[float]
    results: list[AnalyzeResult]


# ------------------------------------------------------------------------------------------------
# simulation


class SimulationMetrics(Answer):
    rms: Num
    max: Num
    resets: int
    resets_in_window: int
    controller_state_peak: Num = Field(
        description="peak over the run of the controller state's max-norm ||x_c||_inf (after resets), in the "
        "controller's state units"
    )
    hidden_state_peak: Num = Field(
        description="peak of the controller state's component the loop cannot see (the unobservable subspace of "
        "(A, C), re-run on the simulated e); null when the controller has none",
    )
    hidden_state_ratio: Num = Field(
        description="hidden_state_peak over the peak of the state the loop sees; null without one"
    )
    hidden_state_drift: bool = Field(
        description="the hidden state drifts: its peak exceeds 10× the seen state's, or exceeds it and grows 2× "
        "from the first to the last third of the run. `stable` only says the loop's signals stayed bounded",
    )
    overshoot_pct: Num
    rise_time_s: Num
    settling_time_s: Num


class CumulativePsd(Answer):
    freq_hz: list[float]
    value: list[Num]


class SimulationResult(Answer):
    id: str | None
    name: str
    stable: bool
    gain_scale: Num
    metrics: SimulationMetrics
    t_s: list[float] = Field(description="empty unless e, y or u is asked for")
    e: list[Num] | None = Field(default=None, description="present when asked for in `signals`")
    y: list[Num] | None = None
    u: list[Num] | None = None
    cumulative_psd: CumulativePsd | None = None


class SimulateResponse(Answer):
    fs_hz: float
    results: list[SimulationResult]


class TableCell(Answer):
    preset: str
    target: Literal["reference", "disturbance"]
    freq_hz: float
    amplitude: Num
    predicted_rms: Num
    predicted_max: Num
    measured_rms: Num
    measured_max: Num
    predicted_rms_ratio: Num
    measured_rms_ratio: Num
    predicted_max_ratio: Num
    measured_max_ratio: Num
    stable: bool
    flag: str | None = Field(
        description="why the predicted RMS ratio to PID is more than 3× off the measured one (either way), as the "
        "simulation found it; null when within 3×",
    )


class TableResponse(Answer):
    unit: str
    unit_um: float
    duration_s: float
    cells: list[TableCell]


# ------------------------------------------------------------------------------------------------
# closed loop


class ClosedLoopCheckPoint(Answer):
    freq_hz: float
    predicted_peak_db: Num
    simulated_peak_db: Num
    deviation_db: Num
    resets_per_period: Num
    resets_as_assumed: bool
    stable: bool
    predicted_harmonics: dict[str, Complex]
    simulated_harmonics: dict[str, Complex]
    sim_freq_hz: Num = Field(
        description="the frequency simulated: for a linear controller, or a frequency whose period is a whole "
        "number of samples, the nearest one (within 3e-5 relative) whose period the samples repeat exactly; "
        "otherwise freq_hz itself"
    )
    converged: bool = Field(
        description="steady state reached: consecutive orbits of e agree to 1e-6 (a reset "
        "controller at a frequency the samples do not repeat: E_1 over consecutive 0.5 s windows to 1e-3, peaks "
        "to 3.3e-4)"
    )
    settled_s: Num = Field(description="simulated time until steady state (or until the run stopped at its cap)")
    residual: Num = Field(description="the periodicity test's last max |e_k - e_(k-orbit)| / max |e|")
    orbit_samples: int = Field(
        description="samples after which the steady-state error repeats (a whole number of "
        "periods; the longest compared when not converged)"
    )


class ClosedLoopCheckResult(Answer):
    id: str | None
    name: str
    points: list[ClosedLoopCheckPoint]


class ClosedLoopCheckResponse(Answer):
    assumption: str
    target: Literal["reference", "disturbance"]
    results: list[ClosedLoopCheckResult]


class StabilityResult(Answer):
    id: str | None
    name: str
    test: str
    verdict: Literal["certified", "not certified"]
    base_linear_stable: bool
    assumptions: list[str]
    detail: str
    beta: list[float] | None


class StabilityResponse(Answer):
    results: list[StabilityResult]


# ------------------------------------------------------------------------------------------------
# design, export, tuning, 3D view


class DesignCglpResponse(Answer):
    solve_for: Literal["w_r_rad_s", "gamma"]
    value: float
    lead_deg: Num
    phase_margin_deg: Num
    params: dict[str, float | bool | str]


class ExportResponse(Answer):
    name: str
    fs_hz: float
    gain_scale: Num
    files: dict[str, str] = Field(description="NAME.h, NAME.c and NAME.json by file name")
    json_: dict[str, Any] = Field(alias="json", description="the discretised controller (NAME.json's content)")


class TuneStarted(Answer):
    job_id: str
    poll: str = Field(description="the URL to poll: GET /api/tune/{job_id}")


class TunePoint(Answer):
    w_r_rad_s: float
    gamma: float
    rms: Num
    phase_margin_deg: Num
    feasible: bool


class JobError(Answer):
    """Why a tuning job failed: where in its request (``loc``) and why (``msg``)."""

    loc: Loc
    msg: str


class TuneStatus(Answer):
    """A tuning job's state. Once it has stopped (done or cancelled), ``best`` is the feasible design with the least
    rms (the baseline itself when no tried design beats it), ``params`` the design to use, and ``reasons`` say in
    words why: the baseline's feasibility, the outcome, the constraints active at the best, why the search stopped
    (``message`` is the same sentences in one string)."""

    status: Literal["running", "done", "cancelled", "error"]
    progress: float
    trajectory: list[TunePoint]
    best: TunePoint | None
    baseline: TunePoint | None
    params: dict[str, float | bool | str] | None
    message: str
    reasons: list[str]
    outcome: Literal["improved", "feasible_found", "baseline_kept", "none_feasible"] | None = Field(
        description="improved: better than a feasible baseline; feasible_found: the baseline is infeasible and a "
        "feasible design was found; baseline_kept: no tried design beats the feasible baseline; none_feasible: no "
        "tried design meets the floor (params are the baseline's). Null while running."
    )
    stop_reason: Literal["converged", "iteration_limit", "cancelled", "time_limit"] | None
    active_constraints: list[Literal["pm_floor", "w_r_lower", "w_r_upper", "gamma_lower", "gamma_upper"]] = Field(
        description="the constraints holding the best design: the PM floor (PM within 1° of it), the search bounds"
    )
    baseline_pm_shortfall_deg: Num = Field(
        description="how far the baseline's PM lies below the floor (°); null when it meets it or has no crossover"
    )
    error: JobError | None


class VizState(Answer):
    status: Literal["off", "starting", "running", "failed"] = Field(
        description="off: the server runs without the view; starting: it starts (seconds after the server answers); "
        "running; failed: it could not start (``error`` says why)"
    )
    error: str | None = Field(default=None, description="why the view could not start; absent unless failed")
    port: int | None = Field(description="where the 3D view (viser) listens; null unless it is running")
    scenarios: list[str]
    controllers: list[str] | None
    scenario: str | None
    nodes: int | None = Field(default=None, description="scene nodes; absent when the view is not running")
    names: list[str] | None = Field(default=None, description="the two controllers' display names, left and right")
    params: dict[str, float | bool | str] | None = Field(
        default=None, description="the parameters the view animates; absent: the paper's defaults"
    )
    plant: str | None = Field(default=None, description="the plant the view simulates, in words")


class TriggerBandPoint(Answer):
    freq_hz: float
    predicted_resets_before: Num = Field(description="zero crossings per period of the predicted e")
    predicted_resets_after: Num = Field(description="zero crossings per period of the predicted e_s = C_s e")
    predicted_peak_db_before: Num
    predicted_peak_db_after: Num
    simulated_resets_before: Num = Field(description="resets per period of the simulated loop (steady state)")
    simulated_resets_after: Num
    simulated_peak_db_before: Num = Field(description="the simulated error's peak per unit input (dB)")
    simulated_peak_db_after: Num


class DesignTriggerResponse(Answer):
    kind: Literal["lead", "lag"]
    corner_hz: float
    num: list[float]
    den: list[float]
    restores_two_resets: bool = Field(description="by the prediction, at every searched frequency of the band")
    df_phase_change_deg: Num = Field(description="∠DF(ω_c) with the trigger minus without")
    candidates: int
    band_hz: list[float]
    min_reset_interval_s: float
    points: list[TriggerBandPoint]
    note: str


class SweepStarted(Answer):
    job_id: str
    poll: str = Field(description="the URL to poll: GET /api/sweep/{job_id}")
    cells: int
    estimated_work_s: float = Field(description="the cost model's estimate of the work (seconds on one core)")


class SweepAxis(Answer):
    name: str
    values: list[float]


class SweepStatus(Answer):
    """A sweep job's state. ``result`` (once stopped: done, or cancelled with the cells computed so far): metric →
    values nested by the axes (one axis: a list; two: a list of rows, one per value of the first axis); null where
    a cell is undefined or not computed (``gm_db``: null also for ∞, no phase crossover above the crossover, see
    ``infinite``)."""

    status: Literal["running", "done", "cancelled", "error"]
    progress: float
    cells: int
    cells_done: int
    axes: list[SweepAxis]
    metrics: list[str]
    where: str = Field(description="what runs it: the local process pool or a Dask scheduler")
    elapsed_s: float
    result: dict[str, list[Num] | list[list[Num]]] | None
    infinite: dict[str, list[list[int]]] | None = Field(
        description="per metric, the cells (index per axis) whose value is +∞ (written null); null without any"
    )
    error: JobError | None
