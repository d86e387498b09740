"""cancel.check() in the core's long loops: a computation whose scope's event is set stops at its next step
(a chunk of samples, a scenario of the table, a controller, an evaluation), not at its end."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from resetlab.api import compute
from resetlab.api.schemas import AnalyzeRequest
from resetlab.core import cancel, simulate, steadystate, table1
from resetlab.core.loop import scaled_system
from resetlab.core.plants import stage_plant
from resetlab.core.presets import preset
from resetlab.core.tuning import tune_cglp


def spy_setting(module, name: str, event: threading.Event, monkeypatch, after: int = 1) -> list[int]:
    """Replace ``module.name`` (a kernel call) by one that counts its calls and sets ``event`` after ``after``."""
    calls: list[int] = []
    real = getattr(module, name)

    def spied(*args, **kwargs):
        out = real(*args, **kwargs)
        calls.append(1)
        if len(calls) >= after:
            event.set()
        return out

    monkeypatch.setattr(module, name, spied)
    return calls


def test_a_long_simulation_stops_after_the_chunk_under_way(monkeypatch):
    event = threading.Event()
    calls = spy_setting(simulate, "run_bank", event, monkeypatch)
    sc = simulate.Scenario("noise", "disturbance", duration_s=60.0)
    with cancel.scope(event), pytest.raises(cancel.Cancelled):
        simulate.simulate([preset("cglp_pi2d"), preset("pid")], stage_plant(), sc)
    assert len(calls) == 1  # of 600 000 samples / CHUNK_OPS-sized chunks: many more without the check


def test_the_chunks_give_the_signals_of_one_run(monkeypatch):
    sc = simulate.Scenario("sine", "reference", freq_hz=37.0, duration_s=3.0)
    ctl = [preset("cglp_pi2d"), preset("c_iblpf")]
    whole = simulate.simulate(ctl, stage_plant(), sc, quantization_um=0.1)
    monkeypatch.setattr(simulate, "CHUNK_OPS", 200_000)  # chunks of 10 000 samples
    chunked = simulate.simulate(ctl, stage_plant(), sc, quantization_um=0.1)
    for a, b in zip(whole, chunked, strict=True):
        for k in ("e", "y", "u"):
            assert np.array_equal(np.asarray(getattr(a, k)), np.asarray(getattr(b, k)))
        assert a.metrics["resets"] == b.metrics["resets"]
        assert isinstance(a.metrics["resets"], int) and a.metrics["resets"] > 0
        assert a.metrics["max"] == b.metrics["max"]
        assert a.metrics["rms"] == pytest.approx(b.metrics["rms"], rel=1e-12)


def test_the_closed_loop_checks_lanes_stop_after_the_chunk_under_way(monkeypatch):
    event = threading.Event()
    calls = spy_setting(steadystate, "run_bank", event, monkeypatch)
    plant = stage_plant()
    systems = [scaled_system(preset(p), plant)[0] for p in ("cglp_pi2d", "c_iblpf")]
    with cancel.scope(event), pytest.raises(cancel.Cancelled):
        steadystate.sine_steady_state(systems, plant, [3.0, 30.0, 300.0])
    assert len(calls) == 1


def test_the_table_stops_between_its_scenarios(monkeypatch):
    event = threading.Event()
    calls = spy_setting(table1, "run_kernel", event, monkeypatch)
    with cancel.scope(event), pytest.raises(cancel.Cancelled):
        table1.vibration_table(duration_s=5.0)
    assert len(calls) == 1  # of 6 scenarios


def test_an_analysis_stops_between_its_controllers(monkeypatch):
    event = threading.Event()
    calls = spy_setting(compute, "core_analyze", event, monkeypatch)
    req = AnalyzeRequest.model_validate(
        {
            "controllers": [{"preset": "cglp_pi2d", "params": {"gamma": 0.1 * k}} for k in range(5)],
            "grid": {"f_min_hz": 1.0, "f_max_hz": 1e3, "points": 60},
        }
    )
    with cancel.scope(event), pytest.raises(cancel.Cancelled):
        compute.Computations().analyze(req)
    assert len(calls) == 1


def test_tuning_in_a_cancelled_scope_stops_with_its_best_so_far():
    event = threading.Event()

    def progress(_frac, trajectory):
        if len(trajectory) >= 3:
            event.set()

    with cancel.scope(event):
        r = tune_cglp(stage_plant(), duration_s=1.0, maxiter=5, popsize=5, progress=progress)
    assert r.stop_reason == "cancelled"
    assert 3 <= len(r.trajectory) <= 4  # stopped at the next evaluation (a simulation's chunk or its start)
    assert r.baseline is not None
