"""The reset-trigger example of the README (a script, not a test): PI(CI)D on the stage model.

1. The design helper's proposal for the band 5-20 Hz (:func:`resetlab.core.trigger_design.propose`) and its time;
2. at 5, 10 and 20 Hz, the simulated closed-loop check (periodic steady state, unit sine reference) without and with
   the proposed trigger: resets per period and the error peak (dB per unit input), and the predicted resets per
   period (zero crossings of the predicted e, e_s);
3. the analysis cost with the trigger against without (the full analysis of :func:`resetlab.core.analysis.analyze`
   on the app's 320-point grid, harmonics 9, closed loop and margins), same process, medians of alternating runs.

Run: .venv/bin/python bench/bench_trigger.py [--runs 15]
"""

import argparse
import statistics
import time

import numpy as np

from resetlab.core import closedloop, describing, trigger_design
from resetlab.core.analysis import analyze
from resetlab.core.plants import stage_plant
from resetlab.core.presets import preset

BAND_HZ = (5.0, 20.0)
FREQS_HZ = [5.0, 10.0, 20.0]
GRID_HZ = np.logspace(-3, 4, 320)


def _db(x: float) -> float:
    return float(20 * np.log10(x)) if np.isfinite(x) and x > 0 else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15)
    args = parser.parse_args()
    plant = stage_plant()
    plain = preset("picid")

    t = time.perf_counter()
    proposal = trigger_design.propose(plain, plant, BAND_HZ)
    t_propose = time.perf_counter() - t
    t = time.perf_counter()
    trigger_design.propose(plain, plant, BAND_HZ)
    t_again = time.perf_counter() - t
    print(f"proposal for {BAND_HZ[0]:g}-{BAND_HZ[1]:g} Hz: {proposal.kind}, corner {proposal.corner_hz:.4g} Hz")
    print(f"  C_s = {proposal.num} / {proposal.den}")
    print(f"  restores two resets by the prediction: {proposal.restores_two_resets}")
    print(f"  DF phase change at w_c: {proposal.df_phase_change_deg:+.2f} deg; {proposal.candidates} candidates")
    print(f"  time: {t_propose:.2f} s (first call, compilation included), {t_again:.2f} s (again)")
    print(f"  note: {proposal.note}")

    shaped = trigger_design.with_trigger(plain, proposal.num, proposal.den)
    rows = closedloop.check_many([plain, shaped], plant, FREQS_HZ)
    pred = [closedloop.closed_loop(c, plant, FREQS_HZ) for c in (plain, shaped)]  # e_s's crossings when triggered
    print("\nPI(CI)D, unit sine reference, simulated closed loop (steady state) / prediction:")
    print(" f (Hz) | resets/period sim. off → on | pred. off → on | peak (dB) sim. off → on")
    for k, f in enumerate(FREQS_HZ):
        off, on = rows[0][k], rows[1][k]
        print(
            f" {f:6g} | {off.resets_per_period:9.2f} → {on.resets_per_period:5.2f}       "
            f"| {pred[0].resets_per_period[k]:5g} → {pred[1].resets_per_period[k]:3g}  "
            f"| {_db(off.simulated_peak):7.2f} → {_db(on.simulated_peak):7.2f}"
        )

    times: dict[str, list[float]] = {"off": [], "on": []}
    for c in (plain, shaped):  # warm: compile, the decomposition
        analyze(c, plant, GRID_HZ, 9, True, True)
    for _ in range(args.runs):
        for name, c in (("off", plain), ("on", shaped)):
            describing.clear_caches()
            t = time.perf_counter()
            analyze(c, plant, GRID_HZ, 9, True, True)
            times[name].append(time.perf_counter() - t)
    off, on = statistics.median(times["off"]), statistics.median(times["on"])
    print(f"\nfull analysis, 320 frequencies, harmonics 9, closed loop and margins ({args.runs} runs, medians):")
    print(f"  without trigger {off * 1e3:.1f} ms, with {on * 1e3:.1f} ms: ratio {on / off:.2f}")


if __name__ == "__main__":
    main()
