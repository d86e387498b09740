"""Design-space maps: one preset's metrics over a grid of one or two of its parameters.

A sweep is a :class:`SweepSpec` (the preset, its other parameters, the axes, the metrics, the plant, the scenario);
:func:`tasks` cuts its cells (C order: the last axis fastest) into chunks, :func:`run_task` computes one chunk in
whatever process runs it (no web imports, everything it needs is in the task, which pickles small), and
:func:`assemble` puts the chunks' values into one array per metric shaped by the axes. Where the chunks run is
:mod:`.executors`' business; the chunks depend only on the spec, so every executor gives the same numbers.

The metrics (:data:`METRICS`), per cell, the controller normalised on the plant as the analysis does it
(presets normalise to 0 dB at ω_c by default):

- ``pm_deg``, ``gm_db``, ``peak_sensitivity_db``: :func:`.loop.margins` of the DF loop (the smallest phase margin
  over the gain crossovers; the smallest gain margin over the phase crossovers above the highest gain crossover, as
  ``resetlab margins`` reports it: ∞ without one; the peak of |S|);
  ``crossover_hz``: the highest gain crossover (NaN without one);
- ``lead_deg_at_wc``: the DF phase of the controller minus the phase of its base-linear system (the same
  controller with nothing reset) at its ``w_c_rad_s``: the phase the reset elements add there (for CgLp-PI²D the
  lead of the CgLp; for a linear preset 0), wrapped to (-180°, 180°];
- ``stable``: 1 when the base-linear closed loop (the plant's delay as its Padé approximant of order 3) is
  asymptotically stable and the DF loop has a gain crossover with every phase margin positive, else 0: the
  necessary condition the H_β test starts from plus the first-harmonic margins; not a certificate;
- ``cl_peak_db``: the simulated closed-loop error peak (periodic steady state of the sampled loop, a unit sine of
  ``cl_freq_hz`` on ``cl_target``: :func:`.closedloop.check_many`) in dB, NaN when the lane is unstable;
- ``rms``, ``max``: of the error over the scenario's steady-state window (:func:`.simulate.simulate`), NaN when
  the simulation runs away.

Frequency metrics are computed cell by cell (each a vectorised margin scan); the simulated ones batch a chunk's
cells as lanes of one kernel run. A cell whose design the presets refuse (a parameter out of the table's range, a
controller with an unstable mode) is NaN in every metric.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import cancel
from .errors import ResetLabError
from .params import PARAMS, PRESETS
from .plants import Plant

FREQUENCY_METRICS = ("pm_deg", "crossover_hz", "gm_db", "peak_sensitivity_db", "lead_deg_at_wc", "stable")
TIME_METRICS = ("cl_peak_db", "rms", "max")
METRICS: dict[str, str] = {
    "pm_deg": "phase margin (°), the smallest over the DF loop's gain crossovers",
    "crossover_hz": "the DF loop's highest gain crossover (Hz)",
    "gm_db": "gain margin (dB), the smallest over the phase crossovers above the crossover (∞ without one)",
    "peak_sensitivity_db": "peak |S| = 1/|1 + L_1| (dB)",
    "lead_deg_at_wc": "DF phase minus base-linear phase at ω_c (°): the phase the reset adds",
    "stable": "1: base-linear closed loop stable and every phase margin positive; 0 otherwise",
    "cl_peak_db": "simulated closed-loop error peak at cl_freq_hz (dB, unit sine)",
    "rms": "simulated error RMS over the scenario's steady-state window",
    "max": "simulated error max |e| over the scenario's steady-state window",
}
MAX_AXES = 2
MAX_AXIS_POINTS = 100
MAX_CELLS = MAX_AXIS_POINTS**2
FREQ_CHUNK_CELLS = 25
"""cells per task of a frequency-only sweep (about 0.1 s of margins each)"""
TIME_CHUNK_LANE_SAMPLES = 1_000_000
"""simulated lane-samples per task of a sweep with time metrics (about 0.1 s of kernel each, CgLp-PI²D)"""
PADE_ORDER = 3


@dataclass(frozen=True)
class Axis:
    name: str
    values: tuple[float, ...]


def span(lo: float, hi: float, points: int, scale: str = "linear") -> list[float]:
    """``points`` values from ``lo`` to ``hi``, evenly spaced (``linear``) or evenly in log10 (``log``)."""
    if scale not in ("linear", "log"):
        raise ResetLabError(f"scale must be linear or log, not {scale!r}", "scale")
    if not (isinstance(points, int) and 1 <= points <= MAX_AXIS_POINTS):
        raise ResetLabError(f"points must be an integer in [1, {MAX_AXIS_POINTS}], got {points!r}", "points")
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ResetLabError("the range's ends must be finite", "min")
    if scale == "log":
        if lo <= 0 or hi <= 0:
            raise ResetLabError("a log range needs positive ends", "min")
        return [float(v) for v in np.logspace(math.log10(lo), math.log10(hi), points)]
    return [float(v) for v in np.linspace(lo, hi, points)]


def parse_axis(text: str) -> tuple[str, list[float]]:
    """``name=min:max:points[:log|linear]`` (the CLI's ``--param``) or ``name=v1,v2,...``: the axis's values."""
    name, sep, rest = text.partition("=")
    if not sep or not name:
        raise ResetLabError(f"a parameter axis is name=min:max:points[:log], got {text!r}", "param")
    try:
        if ":" in rest:
            parts = rest.split(":")
            if len(parts) not in (3, 4):
                raise ValueError
            scale = parts[3] if len(parts) == 4 else "linear"
            return name, span(float(parts[0]), float(parts[1]), int(parts[2]), scale)
        return name, [float(v) for v in rest.split(",")]
    except ValueError as exc:
        if isinstance(exc, ResetLabError):
            raise ResetLabError(f"{name}: {exc}", f"grid.{name}") from None
        raise ResetLabError(f"{name}: expected min:max:points[:log] or v1,v2,…, got {rest!r}", f"grid.{name}") from None


def check_axes(grid: Mapping[str, Sequence[float]] | Sequence[tuple[str, Sequence[float]]]) -> tuple[Axis, ...]:
    """The grid's axes, checked: one or two, each a numeric parameter of the table (not ``normalize``) named once,
    with 1 to :data:`MAX_AXIS_POINTS` values each within the parameter's range."""
    from .presets import checked_param

    items = list(grid.items()) if isinstance(grid, Mapping) else list(grid)
    if not 1 <= len(items) <= MAX_AXES:
        raise ResetLabError(f"a sweep has one or two axes, got {len(items)}", "grid")
    axes = []
    seen: set[str] = set()
    for name, values in items:
        where = f"grid.{name}"
        if name not in PARAMS or name == "normalize":
            known = ", ".join(k for k in PARAMS if k != "normalize")
            raise ResetLabError(f"{name!r} is not a numeric parameter; known: {known}", where)
        if name in seen:
            raise ResetLabError(f"{name} is on two axes", where)
        seen.add(name)
        vals = list(values)
        if not 1 <= len(vals) <= MAX_AXIS_POINTS:
            raise ResetLabError(f"{name} has {len(vals)} values; an axis has 1 to {MAX_AXIS_POINTS}", where)
        checked = []
        for v in vals:
            try:
                checked.append(checked_param(name, v))
            except ResetLabError as exc:
                raise ResetLabError(str(exc), where) from None
        axes.append(Axis(name, tuple(checked)))
    return tuple(axes)


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep computes: ``preset_id`` with ``base`` (resolved parameters) and each cell's axis values."""

    preset_id: str
    base: dict[str, Any]
    axes: tuple[Axis, ...]
    metrics: tuple[str, ...]
    plant: Plant
    scenario: Any = None  # a simulate.Scenario, for rms / max
    cl_freq_hz: float = 10.0
    cl_target: str = "reference"
    trigger: tuple[tuple[float, ...], tuple[float, ...]] | None = None  # the controller's reset trigger (num, den)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a.values) for a in self.axes)

    @property
    def cells(self) -> int:
        return math.prod(self.shape)

    def cell_params(self, index: int) -> dict[str, Any]:
        """The parameters of cell ``index`` (flat, C order)."""
        out = dict(self.base)
        for axis, i in zip(self.axes, np.unravel_index(index, self.shape), strict=True):
            out[axis.name] = axis.values[int(i)]
        return out

    @property
    def time_metrics(self) -> tuple[str, ...]:
        return tuple(m for m in self.metrics if m in TIME_METRICS)


def make_spec(
    controller: Any,
    grid: Mapping[str, Sequence[float]] | Sequence[tuple[str, Sequence[float]]],
    metrics: Sequence[str],
    plant: Plant | None = None,
    scenario: Any = None,
    cl_freq_hz: float = 10.0,
    cl_target: str = "reference",
) -> SweepSpec:
    """The checked :class:`SweepSpec`: ``controller`` a preset id or a :class:`.controller.Controller` made by
    :func:`.presets.preset` (its parameters are the base the axes override; its reset trigger, if any, is every
    cell's)."""
    from .controller import Controller
    from .plants import stage_plant
    from .presets import resolve_params

    if isinstance(controller, str):
        preset_id, params = controller, {}
    elif isinstance(controller, Controller) and controller.id in PRESETS and controller.params:
        preset_id, params = controller.id, dict(controller.params)
    else:
        raise ResetLabError(
            "a sweep varies a preset's parameters: give a preset id or a controller made by resetlab.preset",
            "controller",
        )
    if preset_id not in PRESETS:
        raise ResetLabError(f"unknown preset {preset_id!r}; known: {', '.join(PRESETS)}", "controller")
    metrics = tuple(metrics)
    if not metrics:
        raise ResetLabError("name at least one metric", "metrics")
    for m in metrics:
        if m not in METRICS:
            raise ResetLabError(f"unknown metric {m!r}; known: {', '.join(METRICS)}", "metrics")
    if len(set(metrics)) != len(metrics):
        raise ResetLabError("a metric is named twice", "metrics")
    if any(m in ("rms", "max") for m in metrics) and scenario is None:
        raise ResetLabError("rms and max need a scenario", "scenario")
    if not (math.isfinite(cl_freq_hz) and 0.1 <= cl_freq_hz <= 2000.0):
        raise ResetLabError(f"cl_freq_hz must be in [0.1, 2000] Hz, got {cl_freq_hz!r}", "cl_freq_hz")
    if cl_target not in ("reference", "disturbance"):
        raise ResetLabError(f"cl_target must be reference or disturbance, got {cl_target!r}", "cl_target")
    axes = check_axes(grid)
    base = resolve_params(**params)
    plant = plant if plant is not None else stage_plant()
    if set(metrics) & set(TIME_METRICS):
        plant.simulation_model()  # a measured FRF cannot be simulated: PlantError
    trig = controller.trigger if isinstance(controller, Controller) else None
    trigger = (trig.num, trig.den) if trig is not None else None
    return SweepSpec(preset_id, base, axes, metrics, plant, scenario, float(cl_freq_hz), cl_target, trigger)


@dataclass(frozen=True)
class SweepTask:
    """Cells ``start`` to ``stop`` (flat, C order) of ``spec``."""

    spec: SweepSpec
    start: int
    stop: int


def scenario_samples(spec: SweepSpec, fs_hz: float = 10_000.0) -> int:
    """Simulated samples per cell: the scenario's (rms, max) and the steady-state check's first cap (cl_peak_db)."""
    from .steadystate import run_samples

    n = 0
    if spec.scenario is not None and any(m in ("rms", "max") for m in spec.metrics):
        n += round(spec.scenario.duration * fs_hz)
    if "cl_peak_db" in spec.metrics:
        n += run_samples(spec.cl_freq_hz, fs_hz)
    return n


def chunk_cells(spec: SweepSpec) -> int:
    """Cells per task: a function of the spec alone (so every executor cuts the same chunks)."""
    if not spec.time_metrics:
        return FREQ_CHUNK_CELLS
    return int(max(1, min(100, TIME_CHUNK_LANE_SAMPLES // max(1, scenario_samples(spec)))))


def tasks(spec: SweepSpec) -> list[SweepTask]:
    n = chunk_cells(spec)
    return [SweepTask(spec, a, min(a + n, spec.cells)) for a in range(0, spec.cells, n)]


def _wrap_deg(x: float) -> float:
    return float((x + 180.0) % 360.0 - 180.0) if math.isfinite(x) else math.nan


def gain_margin_above_db(m: Any) -> float:
    """The smallest gain margin over the phase crossovers above the highest gain crossover (the margins table's):
    ∞ without one, NaN without a gain crossover."""
    if not m.crossovers:
        return math.nan
    top = max(x.freq_hz for x in m.crossovers)
    return min((g.gain_margin_db for g in m.gain_margins if g.freq_hz > top), default=math.inf)


def _frequency_metrics(spec: SweepSpec, c: Any, want: set[str]) -> dict[str, float]:
    from .describing import base_linear_w, hosidf_w
    from .loop import margins, scaled_system

    out: dict[str, float] = {}
    m = margins(c, spec.plant)
    pm = m.phase_margin_deg
    if "pm_deg" in want:
        out["pm_deg"] = math.nan if pm is None else pm
    if "crossover_hz" in want:
        out["crossover_hz"] = max((x.freq_hz for x in m.crossovers), default=math.nan)
    if "gm_db" in want:
        out["gm_db"] = gain_margin_above_db(m)
    if "peak_sensitivity_db" in want:
        out["peak_sensitivity_db"] = m.peak_sensitivity_db
    if "lead_deg_at_wc" in want:
        w = np.array([c.w_c_rad_s])
        df = hosidf_w(c.system, w, [1])[0, 0]
        bl = base_linear_w(c.system, 1j * w)[0]
        out["lead_deg_at_wc"] = _wrap_deg(math.degrees(float(np.angle(df) - np.angle(bl))))
    if "stable" in want:
        from .stability import _closed_loop

        sys, _ = scaled_system(c, spec.plant)
        A = _closed_loop(sys, spec.plant, PADE_ORDER)[0]
        eig = np.linalg.eigvals(A)
        base_stable = bool(np.all(eig.real < -1e-9 * max(1.0, float(np.abs(eig).max()))))
        margins_ok = bool(m.crossovers) and all(x.phase_margin_deg > 0 for x in m.crossovers)
        out["stable"] = 1.0 if base_stable and margins_ok else 0.0
    return out


def run_task(task: SweepTask) -> dict[str, np.ndarray]:
    """The metrics of the task's cells: metric → array of ``stop - start`` values (NaN where undefined)."""
    from .presets import preset

    spec = task.spec
    n = task.stop - task.start
    out = {m: np.full(n, np.nan) for m in spec.metrics}
    want = set(spec.metrics) & set(FREQUENCY_METRICS)
    built: list[tuple[int, Any]] = []
    for k in range(n):
        cancel.check()
        try:
            c = preset(spec.preset_id, reset_trigger=spec.trigger, **spec.cell_params(task.start + k))
            for name, v in (_frequency_metrics(spec, c, want) if want else {}).items():
                out[name][k] = v
        except ResetLabError:
            continue
        built.append((k, c))
    if spec.time_metrics and built:
        _time_metrics(spec, built, out)
    return out


def _time_metrics(spec: SweepSpec, built: list[tuple[int, Any]], out: dict[str, np.ndarray]) -> None:
    from .closedloop import check_many
    from .simulate import simulate

    idx = [k for k, _ in built]
    ctls = [c for _, c in built]
    if any(m in ("rms", "max") for m in spec.metrics):
        try:
            results = simulate(ctls, spec.plant, spec.scenario, max_points=10, signals=())
        except ResetLabError:
            results = []
        for k, r in zip(idx, results, strict=False):
            for name in ("rms", "max"):
                v = r.metrics.get(name)
                if name in out and r.stable and v is not None:
                    out[name][k] = float(v)
    if "cl_peak_db" in spec.metrics:
        cancel.check()
        try:
            points = check_many(ctls, spec.plant, [spec.cl_freq_hz], harmonics=1, target=spec.cl_target)
        except ResetLabError:
            points = []
        for k, pts in zip(idx, points, strict=False):
            p = pts[0]
            if p.stable and p.simulated_peak > 0:
                out["cl_peak_db"][k] = 20 * math.log10(p.simulated_peak)


class SweepResult(dict[str, np.ndarray]):
    """metric → array shaped by the axes (in the order given); ``axes``: name → values; ``complete``: every
    cell computed (False after a cancel: the cells not computed are NaN); ``where``: what ran it."""

    def __init__(
        self,
        arrays: Mapping[str, np.ndarray],
        axes: dict[str, np.ndarray],
        cells_done: int,
        complete: bool,
        where: str = "",
    ):
        super().__init__(arrays)
        self.axes, self.cells_done, self.complete, self.where = axes, cells_done, complete, where


def empty_arrays(spec: SweepSpec) -> dict[str, np.ndarray]:
    return {m: np.full(spec.cells, np.nan) for m in spec.metrics}


def place(flat: dict[str, np.ndarray], task: SweepTask, values: dict[str, np.ndarray]) -> None:
    for m, v in values.items():
        flat[m][task.start : task.stop] = v


def assemble(spec: SweepSpec, flat: dict[str, np.ndarray], cells_done: int, where: str = "") -> SweepResult:
    return SweepResult(
        {m: flat[m].reshape(spec.shape) for m in spec.metrics},
        {a.name: np.asarray(a.values) for a in spec.axes},
        cells_done,
        cells_done == spec.cells,
        where,
    )


def sweep(
    controller: Any,
    grid: Mapping[str, Sequence[float]],
    metrics: Sequence[str] = ("pm_deg",),
    plant: Plant | None = None,
    scenario: Any = None,
    client: Any = None,
    *,
    cl_freq_hz: float = 10.0,
    cl_target: str = "reference",
    workers: int | None = None,
    progress: Callable[[float], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> SweepResult:
    """``controller``'s metrics over ``grid`` (parameter name → values; one or two axes, in this order).

    Runs on ``client`` (a ``dask.distributed.Client``) when given, else on the local process pool (``workers``
    processes, default all cores). ``progress`` gets the fraction of cells done after each chunk; ``should_stop``
    is asked as chunks finish: True stops the sweep (the result is then not ``complete``).
    """
    from .executors import executor_for

    spec = make_spec(controller, grid, metrics, plant, scenario, cl_freq_hz, cl_target)
    return executor_for(client, workers).run(spec, progress=progress, should_stop=should_stop)
