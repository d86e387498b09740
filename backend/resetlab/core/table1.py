"""The paper's measured Table 1 and the simulated vibration matrix side by side.

Table 1 of [Akyuz2019]: RMS and max of the error, in units of 100 nm, for sinusoidal references and input
disturbances at 0.5, 10 and 20 Hz, 60 s each, on the stage.

References
----------
.. [Akyuz2019] E. Akyüz, N. Saikumar, S. H. HosseinNia, "Reset Control for Vibration Disturbance Rejection",
   IFAC-PapersOnLine (IFAC conference paper), 2019.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import cancel
from .discrete import discretise_controller, discretise_plant, run_kernel
from .errors import ResetLabError
from .loop import scaled_system
from .plants import Plant, stage_plant
from .presets import PRESETS, all_presets
from .simulate import FS_HZ, Scenario, _scenario_arrays, simulate

UNIT_UM = 0.1  # the paper's unit: 100 nm, the encoder resolution
TARGETS = ("reference", "disturbance")
FREQS_HZ = (0.5, 10.0, 20.0)

# MEASURED[preset][target][freq] = (rms, max) in 100 nm
_ROWS = {
    "pid": (5.04, 15, 29.95, 56, 81.90, 121, 20.42, 31, 318.82, 452, 418.31, 593),
    "pi2d": (4.04, 12, 12.49, 26, 53.71, 85, 0.62, 1, 123.77, 176, 278.06, 395),
    "picid": (5.11, 15, 23.03, 66, 54.51, 111, 11.49, 48, 203.93, 622, 279.87, 510),
    "c_iblpf": (4.03, 13, 12.48, 25, 53.80, 85, 0.62, 1, 123.74, 176, 278.03, 395),
    "c_ibhpf": (5.35, 16, 23.08, 64, 55.33, 112, 11.07, 51, 203.14, 619, 279.66, 508),
    "c_lpf": (4.04, 12, 12.48, 25, 53.82, 85, 0.62, 1, 123.74, 176, 277.93, 395),
    "c_hpf": (4.05, 13, 12.49, 25, 53.88, 85, 0.62, 1, 123.78, 176, 278.12, 396),
    "cglp_pi2d": (4.37, 12, 11.30, 28, 44.32, 71, 0.81, 2, 134.49, 198, 248.43, 337),
}
MEASURED: dict[str, dict[str, dict[float, tuple[float, float]]]] = {
    pid: {
        tg: {f: (float(row[2 * (3 * ti + fi)]), float(row[2 * (3 * ti + fi) + 1])) for fi, f in enumerate(FREQS_HZ)}
        for ti, tg in enumerate(TARGETS)
    }
    for pid, row in _ROWS.items()
}


@dataclass
class Cell:
    preset: str
    target: str
    freq_hz: float
    amplitude: float  # µm (reference) or V (disturbance), scaled so the PID RMS matches the measurement
    predicted_rms: float | None
    predicted_max: float | None
    measured_rms: float
    measured_max: float
    predicted_rms_ratio: float | None  # to PID
    measured_rms_ratio: float
    predicted_max_ratio: float | None
    measured_max_ratio: float
    stable: bool
    flag: str | None = None  # why the predicted RMS ratio is > 3× off the measured one (cell_flag); None within 3×


#: a cell is flagged when its predicted RMS ratio to PID is more than this factor off the measured one, either way
FLAG_FACTOR = 3.0
ENCODER_FLOOR_UM = UNIT_UM / np.sqrt(12)  # RMS of the 100 nm quantisation error: 28.9 nm


def cell_flag(cell: Cell, metrics: dict | None, periods: float, unquantised_rms_um: float | None) -> str | None:
    """The flag of one cell: None within :data:`FLAG_FACTOR`, else what the cell's own simulation shows.

    ``metrics``: the cell's :func:`~resetlab.core.simulate.simulate` metrics (resets in the window, hidden state,
    max and RMS of e); ``periods``: periods of the sine in the metrics window; ``unquantised_rms_um``: the cell's
    predicted RMS without the encoder. Reasons, each determined from the simulation:
    resets per period far from 2 (outside [1, 4]), a drifting hidden state (``hidden_state_drift``), bursts
    (max |e| over 5× the RMS; a sine's is 1.41), and a predicted error below the encoder's quantisation floor.
    """
    pr, mr = cell.predicted_rms_ratio, cell.measured_rms_ratio
    if pr is None:
        return "simulation unstable" if not cell.stable else "no ratio: PID's run unstable or its error zero"
    off = pr / mr
    if 1 / FLAG_FACTOR <= off <= FLAG_FACTOR:
        return None
    why = []
    m = metrics or {}
    resets = m.get("resets_in_window") or 0
    if resets and periods > 0:
        rpp = resets / periods
        if not 1.0 <= rpp <= 4.0:
            why.append(f"{rpp:.3g} resets per period, not 2")
    if m.get("hidden_state_drift"):
        why.append(f"hidden state drifts ({m.get('hidden_state_ratio') or 0:.3g}× the state the loop sees)")
    rms, mx = m.get("rms"), m.get("max")
    if rms and mx and mx / rms > 5.0:
        why.append(f"bursts: max |e| {mx / rms:.3g}× the RMS")
    if unquantised_rms_um is not None and unquantised_rms_um < ENCODER_FLOOR_UM:
        why.append(
            f"predicted RMS {unquantised_rms_um * 1e3:.3g} nm is below the encoder floor "
            f"({ENCODER_FLOOR_UM * 1e3:.3g} nm RMS of 100 nm steps)"
        )
    if not why:
        why.append("no cause found in the simulation")
    return f"model {off:.3g}× measured: " + "; ".join(why)


def vibration_table(
    plant: Plant | None = None,
    fs_hz: float = FS_HZ,
    duration_s: float = 60.0,
    quantization_um: float = 0.0,
    threads: int = 2,
    **params,
) -> list[Cell]:
    """The 8 presets × {reference, disturbance} × {0.5, 10, 20 Hz} matrix, scaled to the measured PID RMS.

    Reset systems with zero-crossing resets are homogeneous of degree one (scaling the input scales every
    signal, the reset instants do not move), so each scenario is simulated at unit amplitude and scaled by
    measured/simulated PID RMS. With quantisation (not homogeneous) the matrix is run again at the scaled
    amplitudes, so the quantised prediction is simulated, not scaled.
    """
    if not (np.isfinite(duration_s) and 1.0 <= duration_s <= 600):
        raise ResetLabError("duration_s must be in [1, 600] s", "duration_s")
    plant = plant or stage_plant()
    controllers = all_presets(**params)
    dp = discretise_plant(plant, fs_hz)
    dcs = [discretise_controller(scaled_system(c, plant)[0], fs_hz) for c in controllers]
    keys = [(tg, f) for tg in TARGETS for f in FREQS_HZ]

    def run(amplitudes, q_um):
        pairs = zip(keys, amplitudes, strict=True)
        scs = [Scenario("sine", tg, float(a), f, duration_s=duration_s) for (tg, f), a in pairs]
        ref, dist, noise, limit = _scenario_arrays(scs, fs_hz, 0.0, 0)
        jobs = [(si, ci) for si in range(len(scs)) for ci in range(len(dcs))]
        k0 = round(min(max(1.0, 2.0 / min(FREQS_HZ)), 0.5 * duration_s) * fs_hz)  # steady-state window
        stats = np.zeros((len(jobs), 7))
        for si in range(len(scs)):  # one scenario's lanes per kernel call, a cancellation check between them
            cancel.check()
            rows = [k for k, (s, _) in enumerate(jobs) if s == si]
            stats[rows] = run_kernel(
                [dcs[jobs[k][1]] for k in rows],
                dp,
                np.full(len(rows), si, np.int64),
                ref,
                dist,
                noise,
                q_um,
                limit,
                k0,
                False,
                threads=threads,
            )[3]
        n = ref.shape[1] - k0
        out = {}
        for (si, ci), st in zip(jobs, stats, strict=True):
            ok = bool(st[4]) and int(st[3]) == ref.shape[1]
            out[(si, ci)] = (float(np.sqrt(st[0] / n)), float(st[1]), ok)
        return out

    unit = run([1.0] * len(keys), 0.0)
    ids = list(PRESETS)  # all_presets: one controller per preset, in this order
    pid = ids.index("pid")
    scale = []
    for si, (tg, f) in enumerate(keys):
        rms_pid = unit[(si, pid)][0]
        scale.append(MEASURED["pid"][tg][f][0] * UNIT_UM / rms_pid if rms_pid > 0 else 1.0)
    if quantization_um > 0:
        res = run(scale, quantization_um)
    else:
        res = {k: (v[0] * scale[k[0]], v[1] * scale[k[0]], v[2]) for k, v in unit.items()}

    def ratio(a, b, ok):
        return a / b if ok and b > 0 else None

    cells = []
    for si, (tg, f) in enumerate(keys):
        p_rms, p_max, p_ok = res[(si, pid)]
        m_pid = MEASURED["pid"][tg][f]
        for ci, preset_id in enumerate(ids):
            rms, mx, ok = res[(si, ci)]
            m = MEASURED[preset_id][tg][f]
            cells.append(
                Cell(
                    preset_id,
                    tg,
                    f,
                    scale[si],
                    rms / UNIT_UM if ok else None,
                    mx / UNIT_UM if ok else None,
                    m[0],
                    m[1],
                    ratio(rms, p_rms, ok and p_ok),
                    m[0] / m_pid[0],
                    ratio(mx, p_max, ok and p_ok),
                    m[1] / m_pid[1],
                    ok,
                )
            )
    # the cells outside 3× are simulated again alone, with their signals, for the reasons (cell_flag)
    window_s = duration_s - min(max(1.0, 2.0 / min(FREQS_HZ)), 0.5 * duration_s)
    for c in cells:
        if c.preset == "pid" or cell_flag(c, None, 0.0, None) is None:
            continue
        cancel.check()
        si, ci = keys.index((c.target, c.freq_hz)), ids.index(c.preset)
        sc = Scenario("sine", c.target, scale[si], c.freq_hz, duration_s=duration_s)
        r = simulate([controllers[ci]], plant, sc, fs_hz, quantization_um=quantization_um, signals=())[0]
        settle = sc.default_settle_s()
        periods = c.freq_hz * (duration_s - settle) if window_s > 0 else 0.0
        c.flag = cell_flag(c, r.metrics, periods, unit[(si, ci)][0] * scale[si])
    return cells


def _fmt(x, nd=2):
    return "—" if x is None else f"{x:.{nd}f}"


def table_markdown(cells: list[Cell]) -> str:
    """One row per controller; per scenario: RMS predicted / measured (100 nm) and both as ratios to PID."""
    keys = [(tg, f) for tg in TARGETS for f in FREQS_HZ]
    head = "| controller | " + " | ".join(f"{'ref' if tg == 'reference' else 'dist'} {f:g} Hz" for tg, f in keys) + " |"
    lines = [
        "RMS error in 100 nm: predicted (simulated, scaled so PID matches) / measured (paper Table 1); "
        "[ratio to PID: predicted / measured]",
        "",
        head,
        "|---" * (len(keys) + 1) + "|",
    ]
    by = {(c.preset, c.target, c.freq_hz): c for c in cells}
    for pid in PRESETS:
        row = [PRESETS[pid]]
        for tg, f in keys:
            c = by[(pid, tg, f)]
            row.append(
                f"{_fmt(c.predicted_rms)} / {c.measured_rms:.2f} [{_fmt(c.predicted_rms_ratio)} / "
                f"{c.measured_rms_ratio:.2f}]"
            )
        lines.append("| " + " | ".join(row) + " |")
    lines += ["", "Max error in 100 nm: predicted / measured", "", head, "|---" * (len(keys) + 1) + "|"]
    for pid in PRESETS:
        row = [PRESETS[pid]]
        for tg, f in keys:
            c = by[(pid, tg, f)]
            row.append(f"{_fmt(c.predicted_max, 1)} / {c.measured_max:g}")
        lines.append("| " + " | ".join(row) + " |")
    flagged = [c for c in cells if c.flag]
    lines += ["", f"Cells whose predicted RMS ratio is more than {FLAG_FACTOR:g}× off the measured one", ""]
    lines += ["| controller | scenario | flag |", "|---|---|---|"]
    lines += [f"| {PRESETS[c.preset]} | {c.target} {c.freq_hz:g} Hz | {c.flag} |" for c in flagged] or ["| — | — | — |"]
    return "\n".join(lines)


def table_csv(cells: list[Cell]) -> str:
    cols = [
        "preset",
        "target",
        "freq_hz",
        "amplitude",
        "predicted_rms",
        "measured_rms",
        "predicted_rms_ratio",
        "measured_rms_ratio",
        "predicted_max",
        "measured_max",
        "predicted_max_ratio",
        "measured_max_ratio",
        "stable",
        "flag",
    ]
    lines = [",".join(cols)]
    for c in cells:
        lines.append(
            ",".join(
                ""
                if getattr(c, k) is None
                else (
                    f"{getattr(c, k):.6g}"
                    if isinstance(getattr(c, k), float)
                    else '"' + getattr(c, k).replace('"', "'") + '"'
                    if k == "flag"
                    else str(getattr(c, k))
                )
                for k in cols
            )
        )
    return "\n".join(lines)
