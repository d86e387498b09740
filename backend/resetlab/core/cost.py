"""The cost model: a request's work (seconds on a 2-core machine), answer size and working memory, estimated from
what drives them before anything is computed, and the one budget every request must fit.

The estimates are upper bounds for the worst shapes measured (``bench/bench_cost.py`` prints estimate against
measured time for a spread of requests), not fits of the mean: a request the model admits answers within
:data:`WORK_BUDGET_S`; some requests it refuses would have been faster. What drives each route:

- analysis, per controller: frequencies F, odd orders K = (harmonics + 1) / 2, the controller's states n and its
  largest cluster of (nearly) repeated eigenvalues m (a cluster's matrix exponential is a series whose length grows
  with m, evaluated per frequency) — of the reset head when the controller is a series with a linear tail — and the
  tail's and the plant's states; the closed loop adds the base-linear response at the harmonics' frequencies and
  the period's maximum of e(θ), sampled at max(256, 16 × the highest order) angles; the margins scan and refine
  (:data:`MARGIN_EVALS` frequencies of the size-dependent cost);
- simulation: samples (duration × fs) × controllers (lanes), each lane-sample costing about (padded controller
  states)² + (plant states)² + 16 multiply-adds, the hidden-state replay the same again, the error's spectrum;
- closed-loop check: lanes (controllers × frequencies) × the samples a lane may run in its first settling cap
  (:func:`.steadystate.run_samples`) plus, when a controller's cap is longer, the long phase's
  :data:`.steadystate.LONG_BUDGET` operations;
- table: 48 scenario lanes × duration × fs, twice with quantisation, and the flagged cells simulated again;
- stability: one LMI per controller, its size that of the closed loop (controller + plant + Padé states);
- a shaped reset's trigger filter: its states count as the controller's (:func:`controller_states`) in the
  simulated loop and the LMI, and as tail states in the analysis (a rational function per frequency);
- tuning: one evaluation (a margin scan and a simulation of ``duration_s``) must fit the budget: the job checks
  for cancellation and its time limit between evaluations.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .cache import LRU
from .errors import ResetLabError

# --------------------------------------------------------------------------------------------
# The budget

WORK_BUDGET_S = 10.0
"""estimated seconds of work one request may take (on the 2-core machine the coefficients were measured on)"""
ANSWER_BUDGET_BYTES = 200_000_000
"""the largest answer (JSON bytes) one request may produce"""
MEMORY_BUDGET_BYTES = 600_000_000
"""the working memory (arrays alive at once) one request may need"""

# --------------------------------------------------------------------------------------------
# Coefficients (seconds per unit), measured with bench/bench_cost.py and set above the worst shape measured

JSON_FLOAT_BYTES = 25  # the longest float orjson writes ("-2.2250738585072014e-308") and its comma
T_ANSWER_BYTE = 1.2e-8  # per byte of the answer: the JSON, the caches' copies and weighing, sending it
T_REQUEST = 2e-3  # a request's fixed part: validation, compile, serialisation's setup
T_CONTROLLER = 1e-2  # per controller: its decomposition, normalisation, the answer's assembly
T_FREQ = 1.5e-6  # per frequency: the matrix functions of a controller without clusters
T_FREQ_STATE2 = 3e-7  # per frequency and state²
T_FREQ_CLUSTER2 = 6e-7  # per frequency and (cluster size)²: the series and squarings of a cluster's exponential
T_ORDER = 1.5e-6  # per frequency and order: a resolvent, the loop with the plant, the JSON
T_ORDER_STATE = 4.5e-7  # per frequency, order and state
T_ORDER_PLANT = 2e-9  # per frequency, order and plant coefficient
T_BASE_STATE2 = 1e-7  # closed loop, per frequency, order and state²: the base-linear response at n·w
T_ANGLE = 1.5e-8  # closed loop, per frequency, angle of the period (and target): sampling e(θ), its peak, resets
T_ANGLE_ORDER = 1.2e-9  # per frequency, angle and order: the product that samples e(θ)
MARGIN_EVALS = 50_000  # the margins' scan and refinements, in frequencies of the size-dependent cost
T_MARGINS = 2e-2  # the margins' fixed part
T_LANE_SAMPLE_OP = 1.8e-9  # simulation kernel, per lane-sample and multiply-add
T_SAMPLE = 2e-7  # simulation, per sample and lane outside the kernel: the scenario, copies, decimation
T_PSD = 1.5e-8  # simulation, per sample, lane and log2(segment): the error's Welch spectrum
T_CHUNK_LANE = 2e-4  # closed-loop check, per lane and chunk: the periodicity tests in Python
T_CHECK_SAMPLE = 1e-7  # closed-loop check, per lane-sample outside the kernel: the sine, e/y/u, the lookups
T_LONG_OP = 1.2e-9  # closed-loop check, per kernel operation of the long phase, all included
T_CHECK_LANE = 3e-4  # closed-loop check, per lane: its discrete period, the prediction, the answer
T_LMI = 6e-7  # stability: per (closed-loop states)^4.5 of the LMI (an interior-point solve, Clarabel)
T_LMI_FIXED = 0.05  # stability, per controller: cvxpy's problem setup
T_FIXED_ROUTE = 0.5  # design, export: a root search / discretisation of one controller (bounded by the schema)

#: bytes of working memory per float of an answer's arrays (the core's arrays, their copies for the answer)
ARRAY_BYTES_PER_FLOAT = 24


@dataclass(frozen=True)
class Cost:
    """A request's estimated work, answer and working memory, with what drives them in the request's own words
    (``shape``) and what to change (``advice``)."""

    work_s: float
    answer_bytes: float
    memory_bytes: float
    shape: str
    advice: str


class OverBudget(ResetLabError):
    """The request's estimated cost exceeds the budget; the message names the limit, the estimate and the shape."""


def check(cost: Cost, field: str | None = None) -> Cost:
    """``cost`` if it fits the budget, else :class:`OverBudget` naming the first limit it exceeds."""
    if cost.work_s > WORK_BUDGET_S:
        what = f"estimated {cost.work_s:.3g} s of work exceeds the {WORK_BUDGET_S:g} s budget"
    elif cost.answer_bytes > ANSWER_BUDGET_BYTES:
        mb = cost.answer_bytes / 1e6
        what = f"an estimated {mb:.4g} MB answer exceeds the {ANSWER_BUDGET_BYTES / 1e6:g} MB budget"
    elif cost.memory_bytes > MEMORY_BUDGET_BYTES:
        what = (
            f"an estimated {cost.memory_bytes / 1e6:.4g} MB of working memory exceeds the "
            f"{MEMORY_BUDGET_BYTES / 1e6:g} MB budget"
        )
    else:
        return cost
    raise OverBudget(f"{what}: {cost.shape}; {cost.advice}", field)


# --------------------------------------------------------------------------------------------
# What drives the work: a system's states and its largest cluster of eigenvalues


@dataclass(frozen=True)
class SystemShape:
    """A controller's size for the model: ``states`` of the part evaluated through its matrix functions (the reset
    head of a series with a linear tail, else all); ``cluster``, that part's largest group of eigenvalues closer
    than 1e-3 relative (or 1e-6 of ‖A‖), as the spectral evaluation groups them; ``tail``, the states of the linear
    tail (rational functions at each order's frequencies)."""

    states: int
    cluster: int
    tail: int = 0


_SHAPES = LRU(1024)


def controller_states(system) -> int:
    """The states a controller runs with: its own and its trigger filter's (a shaped reset, ``system.trigger``)."""
    trigger = getattr(system, "trigger", None)
    return int(system.n_states) + (trigger.n_states if trigger is not None else 0)


def trigger_states(system) -> int:
    """The trigger filter's states (0 without a shaped reset)."""
    trigger = getattr(system, "trigger", None)
    return trigger.n_states if trigger is not None else 0


def system_shape(A: np.ndarray, tail: int = 0) -> SystemShape:
    """The :class:`SystemShape` of a state matrix ``A`` (and ``tail`` linear states after it), remembered by
    content: a drag asks for the same ones."""
    A = np.asarray(A, float)
    key = (A.tobytes(), A.shape, tail)
    hit = _SHAPES.get(key)
    if hit is not None:
        return hit
    shape = SystemShape(A.shape[0], _largest_cluster(A), tail)
    _SHAPES.put(key, shape)
    return shape


def _largest_cluster(A: np.ndarray) -> int:
    n = A.shape[0]
    if n <= 1:
        return n
    if not np.all(np.isfinite(A)):
        return n
    eig = np.linalg.eigvals(A)
    scale = max(1.0, float(np.linalg.norm(A, 1)))
    d = np.abs(eig[:, None] - eig[None, :])
    near = (d <= 1e-3 * np.maximum(np.abs(eig)[:, None], np.abs(eig)[None, :])) | (d <= 1e-6 * scale)
    # single linkage: the connected components of `near`
    label = np.arange(n)
    for _ in range(n):
        new = np.where(near, label[None, :], n).min(axis=1)
        if np.array_equal(new, label):
            break
        label = new
    return int(np.bincount(label).max())


def _size_cost(s: SystemShape) -> float:
    """Seconds per frequency that grow with the controller's size (states², cluster², states × one order)."""
    m = s.cluster if s.cluster > 1 else 0
    return T_FREQ_STATE2 * s.states**2 + T_FREQ_CLUSTER2 * m**2 + T_ORDER_STATE * s.states


def _freq_cost(s: SystemShape) -> float:
    """Seconds per frequency of the matrix functions of one controller (shared by its orders)."""
    m = s.cluster if s.cluster > 1 else 0
    return T_FREQ + T_FREQ_STATE2 * s.states**2 + T_FREQ_CLUSTER2 * m**2


def _order_cost(s: SystemShape, plant_coeffs: int) -> float:
    return T_ORDER + T_ORDER_STATE * s.states + T_ORDER_PLANT * (plant_coeffs + s.tail)


def _controllers(n: int) -> str:
    return f"{n} controller{'s' if n != 1 else ''}"


# --------------------------------------------------------------------------------------------
# Routes


def analyze(
    shapes: Sequence[SystemShape],
    plant_coeffs: int,
    freqs: int,
    harmonics: int,
    closed_loop: bool,
    margins: bool,
) -> Cost:
    """The analysis of each controller (``shapes``) on ``freqs`` frequencies up to odd order ``harmonics``."""
    K = (harmonics + 1) // 2
    points = max(256, 16 * harmonics)  # closedloop._sample's angles
    work = margin_work = T_REQUEST
    floats_per_freq = 7 + 4 * (K - 1) + (4 * K + 4 if closed_loop else 0)
    for s in shapes:
        fc, oc = _freq_cost(s), _order_cost(s, plant_coeffs)
        w = T_CONTROLLER + freqs * fc + freqs * K * oc
        if closed_loop:
            w += freqs * K * (oc + T_BASE_STATE2 * s.states**2)
            w += 2 * freqs * (K * oc + points * (T_ANGLE + T_ANGLE_ORDER * K))
        if margins:
            margin_work += T_MARGINS + MARGIN_EVALS * _size_cost(s)
            w += T_MARGINS + MARGIN_EVALS * _size_cost(s)
        work += w
    answer = JSON_FLOAT_BYTES * freqs * (1 + floats_per_freq * len(shapes)) + 1000 * len(shapes)
    work += T_ANSWER_BYTE * answer
    memory = ARRAY_BYTES_PER_FLOAT * freqs * floats_per_freq * len(shapes)
    if closed_loop:
        memory += 5 * 8 * freqs * points  # e(θ) and its temporaries, for one controller and target at a time
    states = max((s.states for s in shapes), default=0)
    cluster = max((s.cluster for s in shapes), default=0)
    shape = f"{_controllers(len(shapes))} × {freqs} frequencies × {harmonics} harmonics"
    if closed_loop:
        shape += " with closed_loop"
    if states >= 20 and (cluster >= 8 or work > WORK_BUDGET_S):
        shape += f" ({states} states, {cluster} repeated eigenvalues)"
    advice = "fewer frequencies or harmonics" + (", or closed_loop false" if closed_loop else "")
    if margin_work > 0.3 * work:
        advice += ", or margins false"
    if len(shapes) > 1:
        advice += ", or fewer controllers per request"
    return Cost(work, answer, memory, shape, advice)


def _lane_ops(controller_states: int, plant_states: int) -> int:
    """Multiply-adds per lane-sample of the kernel (the bank pads every lane to its largest controller)."""
    return controller_states**2 + plant_states**2 + 16


def simulate(
    controller_states: Sequence[int],
    plant_states: int,
    samples: int,
    max_points: int,
    signals: Sequence[str],
    fs_hz: float = 10_000.0,
) -> Cost:
    """A simulation of ``samples`` samples (duration × fs) per controller."""
    J = len(controller_states)
    n = max(controller_states, default=0)
    ops = _lane_ops(n, plant_states)
    # kernel run and hidden-state replay (at most the same again), then copies, decimation, the spectrum
    work = T_REQUEST + J * (T_CONTROLLER + samples * (2 * ops * T_LANE_SAMPLE_OP + T_SAMPLE))
    if "cumulative_psd" in signals:  # segments of ~4 s (simulate.cumulative_psd)
        work += J * T_PSD * samples * math.log2(max(256, min(samples, 4 * fs_hz)))
    kept = min(samples, max_points)
    series = sum(k in signals for k in ("e", "y", "u"))
    spectrum = 2 * min(max_points, 16_385) if "cumulative_psd" in signals else 0
    per_lane = (series + 1 if series else 0) * kept + spectrum
    answer = JSON_FLOAT_BYTES * J * per_lane + 1000 * J
    work += T_ANSWER_BYTE * answer
    memory = 8 * samples * (3 * J + 8)  # e, y, u of every lane; the scenario's arrays, t, a replay
    lanes = f"{J} lane{'s' if J != 1 else ''}"
    shape = f"{samples:,} samples (duration × fs) × {lanes}"
    return Cost(work, answer, memory, shape, "a shorter duration_s, a lower fs_hz or fewer controllers")


def closed_loop_check(
    controller_states: Sequence[int],
    plant_states: int,
    lane_samples: Sequence[int],
    long_phase: bool,
    harmonics: int,
    lane_steps: Sequence[int] | None = None,
) -> Cost:
    """The closed-loop check: each controller at each frequency (``lane_samples``: the most samples a lane at each
    frequency runs in its first settling cap); ``long_phase``: some controller's cap is longer, so the lanes still
    running share :data:`.steadystate.LONG_BUDGET` more operations, stepping ``lane_steps`` samples at a time (whole
    periods at each frequency; :data:`.steadystate.CHUNK` otherwise)."""
    from .steadystate import CHUNK, LONG_BUDGET

    C, F = len(controller_states), len(lane_samples)
    lanes = C * F
    ops = _lane_ops(max(controller_states, default=0), plant_states)
    samples = C * int(sum(lane_samples))
    per_sample = ops * T_LANE_SAMPLE_OP + T_CHECK_SAMPLE + T_CHUNK_LANE / CHUNK
    work = T_REQUEST + lanes * T_CHECK_LANE + samples * per_sample
    steps = [max(CHUNK, s) for s in lane_steps] if long_phase and lane_steps is not None else [CHUNK] * F
    if long_phase:  # two kernel threads; steps of whole windows
        work += LONG_BUDGET * T_LONG_OP
    # per step: the sine, e/y/u, the stats and the tests' copies, per lane
    memory = 10 * 8 * C * sum(steps)
    K = (harmonics + 1) // 2
    answer = lanes * (600 + 2 * 2 * K * 2 * JSON_FLOAT_BYTES)
    shape = f"{_controllers(C)} × {F} frequencies ({samples:,} simulated samples"
    shape += ", slow-settling controllers)" if long_phase else ")"
    return Cost(work, answer, memory, shape, "fewer controllers or frequencies")


def table(controller_states: Sequence[int], plant_states: int, samples: int, quantized: bool, lanes: int = 48) -> Cost:
    """The vibration table: ``lanes`` (scenarios × presets) of ``samples`` samples, run twice with quantisation,
    and each flagged cell (at most every non-PID cell) simulated again alone."""
    ops = _lane_ops(max(controller_states, default=0), plant_states)
    runs = 2 if quantized else 1
    flagged = lanes - lanes // len(controller_states) if controller_states else 0
    # the matrix on the kernel's two threads; a flagged cell alone, without signals or spectrum
    work = T_REQUEST + samples * ops * T_LANE_SAMPLE_OP * runs * lanes / 2
    work += flagged * (T_CONTROLLER + samples * (ops * T_LANE_SAMPLE_OP + T_SAMPLE / 4))
    memory = 8 * samples * 12  # the scenarios' arrays; a flagged cell's e, y, u and replay
    shape = f"{lanes} lanes × {samples:,} samples (duration × fs)" + (", twice with quantisation" if quantized else "")
    return Cost(work, 200 * lanes, memory, shape, "a shorter duration_s")


def stability(lmi_states: Sequence[int]) -> Cost:
    """The H_beta LMI of each controller (``lmi_states``: its closed loop's states, Padé included)."""
    work = T_REQUEST + sum(T_LMI_FIXED + T_LMI * n**4.5 for n in lmi_states)
    n = max(lmi_states, default=0)
    memory = max((8 * 4 * k**4 for k in lmi_states), default=0)  # the solver's KKT system, one LMI at a time
    shape = f"{_controllers(len(lmi_states))}, LMIs of up to {n} states"
    return Cost(work, 2000 * len(lmi_states), memory, shape, "fewer controllers or a lower pade_order")


def fixed(route: str) -> Cost:
    """A route whose work the schema bounds (design: one root search; export: one discretisation)."""
    return Cost(T_REQUEST + T_FIXED_ROUTE, 200_000, 50_000_000, route, "")


def tune_evaluation(controller_states: int, plant_states: int, samples: int, shape: SystemShape) -> Cost:
    """One evaluation of a tuning job: the margins and a simulation of ``samples`` samples."""
    sim = simulate([controller_states], plant_states, samples, 10, ())
    work = sim.work_s + T_MARGINS + MARGIN_EVALS * _size_cost(shape)
    return Cost(work, 0, sim.memory_bytes, f"one evaluation of {samples:,} samples", "a shorter duration_s")


def design_trigger(search: Cost, candidates: int, check: Cost) -> Cost:
    """The reset-trigger design helper: the closed-loop prediction of each of ``candidates`` triggers (``search``:
    one of them, an analysis with closed loop on the band's search frequencies) and the simulated check of the
    controller without and with the proposal (``check``)."""
    work = T_REQUEST + candidates * search.work_s + check.work_s
    memory = max(search.memory_bytes, check.memory_bytes)
    shape = f"{candidates} candidate triggers × ({search.shape}), then {check.shape}"
    return Cost(work, 20_000, memory, shape, "fewer harmonics, a narrower band_hz or one kind (lead or lag)")


# --------------------------------------------------------------------------------------------
# Sweeps (design maps): background jobs on a process pool or a Dask cluster, so their budget is per worker slot

SWEEP_BUDGET_S = 120.0
"""estimated seconds of a sweep's work per worker slot (a process of the local pool, a thread of a Dask worker)"""
T_SWEEP_CELL = 1e-2  # per cell: the preset's compile and its frequency metrics (measured ≤ 6 ms, bench_sweep.py)
T_SWEEP_BUILD = 3e-3  # per cell of a sweep without frequency metrics: the compile alone


def sweep(
    cells: int,
    metrics: int,
    frequency: bool,
    controller_states: int,
    plant_states: int,
    sim_samples: int,
    check_samples: int,
    long_phase_chunks: int,
    slots: int,
) -> Cost:
    """A sweep of ``cells`` designs: per cell its compile and frequency metrics (``frequency``), a simulation of
    ``sim_samples`` samples (rms, max) and a steady-state check of at most ``check_samples`` samples in its first
    settling cap (cl_peak_db); ``long_phase_chunks`` chunks of a slow-settling preset each add the check's long
    phase. ``slots``: the executor's worker slots, which scale the budget (:func:`check_sweep`)."""
    from .steadystate import CHUNK, LONG_BUDGET

    ops = _lane_ops(controller_states, plant_states)
    work = T_REQUEST + cells * (T_SWEEP_CELL if frequency else T_SWEEP_BUILD)
    if sim_samples:
        work += cells * (T_CONTROLLER + sim_samples * (2 * ops * T_LANE_SAMPLE_OP + T_SAMPLE))
    if check_samples:
        per_sample = ops * T_LANE_SAMPLE_OP + T_CHECK_SAMPLE + T_CHUNK_LANE / CHUNK
        work += cells * (T_CHECK_LANE + check_samples * per_sample) + long_phase_chunks * LONG_BUDGET * T_LONG_OP
    answer = JSON_FLOAT_BYTES * cells * metrics + 2000
    memory = ARRAY_BYTES_PER_FLOAT * cells * metrics + 8 * max(sim_samples, 10 * CHUNK) * 3 * min(cells, 100) * slots
    shape = f"{cells:,} cells × {metrics} metric{'s' if metrics != 1 else ''}"
    if sim_samples or check_samples:
        shape += f" ({sim_samples + check_samples:,} simulated samples per cell)"
    advice = "fewer grid points or metrics" + (", a shorter scenario" if sim_samples else "")
    return Cost(work, answer, memory, shape, advice + ", or more workers (a Dask cluster)")


def check_sweep(cost: Cost, slots: int, field: str | None = None) -> Cost:
    """``cost`` if the sweep fits :data:`SWEEP_BUDGET_S` per slot on ``slots`` worker slots (and the answer and
    memory budgets), else :class:`OverBudget` naming the limit and the estimate."""
    limit = SWEEP_BUDGET_S * max(1, slots)
    if cost.work_s > limit:
        raise OverBudget(
            f"estimated {cost.work_s:.3g} s of work exceeds the {limit:g} s a sweep may take on {slots} worker "
            f"slot{'s' if slots != 1 else ''} ({SWEEP_BUDGET_S:g} s each): {cost.shape}; {cost.advice}",
            field,
        )
    check(Cost(0.0, cost.answer_bytes, cost.memory_bytes, cost.shape, cost.advice), field)
    return cost
