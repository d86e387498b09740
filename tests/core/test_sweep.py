"""Design-space sweeps: cells equal the single-design functions, the local pool and a Dask LocalCluster give the
same arrays, a stop ends the work, bad grids are refused naming the field."""

import math
import threading
import time

import numpy as np
import pytest

import resetlab
from resetlab.core import sweep as sw
from resetlab.core.closedloop import check
from resetlab.core.describing import base_linear_w, hosidf_w
from resetlab.core.errors import ResetLabError
from resetlab.core.executors import IN_FLIGHT_PER_SLOT, local_pool
from resetlab.core.simulate import Scenario, simulate

W_R = [400.0, 1317.0, 2500.0]
GAMMA = [-0.2, 0.3]
SINE = Scenario("sine", "disturbance", freq_hz=10.0, duration_s=2.0)


@pytest.fixture(scope="module")
def freq_map():
    return resetlab.sweep(
        "cglp_pi2d",
        {"w_r_rad_s": W_R, "gamma": GAMMA},
        ["pm_deg", "crossover_hz", "gm_db", "peak_sensitivity_db", "lead_deg_at_wc", "stable"],
        workers=2,
    )


def test_cells_equal_the_margins_of_the_same_design(freq_map, stage):
    assert freq_map.complete and freq_map["pm_deg"].shape == (3, 2)
    np.testing.assert_array_equal(freq_map.axes["w_r_rad_s"], W_R)
    for i, w_r in enumerate(W_R):
        for j, g in enumerate(GAMMA):
            m = resetlab.margins(resetlab.preset("cglp_pi2d", w_r_rad_s=w_r, gamma=g), stage)
            assert freq_map["pm_deg"][i, j] == m.phase_margin_deg
            assert freq_map["crossover_hz"][i, j] == max(x.freq_hz for x in m.crossovers)
            assert freq_map["peak_sensitivity_db"][i, j] == m.peak_sensitivity_db
            top = max(x.freq_hz for x in m.crossovers)
            gm = min(x.gain_margin_db for x in m.gain_margins if x.freq_hz > top)
            assert freq_map["gm_db"][i, j] == gm
    # the normalisation puts the crossover at ω_c = 942 rad/s = 149.9 Hz for every design
    np.testing.assert_allclose(freq_map["crossover_hz"], 942.0 / (2 * math.pi), rtol=1e-6)
    # the paper's design: PM 20.6°
    paper = resetlab.sweep("cglp_pi2d", {"gamma": [0.0]}, ["pm_deg"], workers=2)
    assert round(float(paper["pm_deg"][0]), 1) == 20.6


def test_lead_is_the_df_phase_over_the_base_linear_phase_at_wc(freq_map):
    c = resetlab.preset("cglp_pi2d", w_r_rad_s=W_R[0], gamma=GAMMA[1])
    w = np.array([c.w_c_rad_s])
    lead = np.degrees(np.angle(hosidf_w(c.system, w, [1])[0, 0]) - np.angle(base_linear_w(c.system, 1j * w)[0]))
    assert freq_map["lead_deg_at_wc"][0, 1] == pytest.approx(lead, abs=1e-9)
    # more lead for a smaller γ and a lower ω_r (paper Fig. of CgLp's phase lead)
    lead_map = freq_map["lead_deg_at_wc"]
    assert np.all(np.diff(lead_map, axis=1) < 0) and np.all(np.diff(lead_map, axis=0) < 0)
    assert 20 < lead_map[0, 0] < 80
    pid = resetlab.sweep("pid", {"k_p": [1.0, 3.49]}, ["lead_deg_at_wc"], workers=2)
    np.testing.assert_array_equal(pid["lead_deg_at_wc"], [0.0, 0.0])  # nothing resets


def test_stable_follows_the_base_linear_loop_and_the_margins(freq_map, stage):
    for i, w_r in enumerate(W_R):
        for j, g in enumerate(GAMMA):
            c = resetlab.preset("cglp_pi2d", w_r_rad_s=w_r, gamma=g)
            base = resetlab.h_beta(c, stage).base_linear_stable
            pm_ok = freq_map["pm_deg"][i, j] > 0
            assert freq_map["stable"][i, j] == float(base and pm_ok)
    # γ < 0 with ω_r at 400 rad/s: the base-linear CgLp (R below L) lags, its closed loop is unstable
    s = resetlab.sweep("cglp_pi2d", {"gamma": [-0.5, 0.0]}, ["stable"], workers=2)
    np.testing.assert_array_equal(s["stable"], [0.0, 1.0])


def test_time_cells_equal_the_simulation_and_the_check_of_the_same_design(stage):
    r = resetlab.sweep("cglp_pi2d", {"gamma": [0.0, 0.5]}, ["rms", "max", "cl_peak_db"], scenario=SINE, workers=2)
    for j, g in enumerate([0.0, 0.5]):
        c = resetlab.preset("cglp_pi2d", gamma=g)
        m = simulate([c], stage, SINE, max_points=10, signals=())[0].metrics
        assert r["rms"][j] == pytest.approx(m["rms"], rel=1e-12)
        assert r["max"][j] == pytest.approx(m["max"], rel=1e-12)
        p = check(c, stage, [10.0], harmonics=1)[0]
        assert r["cl_peak_db"][j] == pytest.approx(20 * math.log10(p.simulated_peak), abs=1e-9)
    assert 0.005 < r["rms"][0] < 0.1  # µm for a 1 V 10 Hz disturbance (the simulate tests' order)


def test_a_dask_local_cluster_gives_the_same_arrays_as_the_local_pool():
    distributed = pytest.importorskip("distributed")
    grid = {"w_r_rad_s": [500.0, 1317.0, 2000.0], "gamma": [0.0, 0.4]}
    metrics = ["pm_deg", "gm_db", "lead_deg_at_wc", "rms"]
    local = resetlab.sweep("cglp_pi2d", grid, metrics, scenario=SINE, workers=2)
    seen: list[float] = []
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    with cluster, distributed.Client(cluster) as client:
        remote = resetlab.sweep("cglp_pi2d", grid, metrics, scenario=SINE, client=client, progress=seen.append)
    assert remote.where.startswith("dask tcp://") and local.where == "local pool (2 processes)"
    for m in metrics:
        np.testing.assert_array_equal(remote[m], local[m])
    assert seen[-1] == 1.0 and seen == sorted(seen)


def test_a_stop_ends_the_work_within_the_chunks_running():
    stop = threading.Event()
    done: list[float] = []

    def progress(frac):
        done.append(frac)
        stop.set()  # after the first chunk

    grid = {"w_r_rad_s": sw.span(300, 3000, 40, "log"), "gamma": sw.span(-0.5, 0.5, 40)}
    t0 = time.monotonic()
    r = resetlab.sweep("cglp_pi2d", grid, ["pm_deg"], workers=2, progress=progress, should_stop=stop.is_set)
    elapsed = time.monotonic() - t0
    assert not r.complete and 0 < r.cells_done < 1600
    # at most the chunks in flight when it stopped (2 per process) finished: 4 × 25 of the 1600 cells
    assert r.cells_done <= IN_FLIGHT_PER_SLOT * 2 * sw.FREQ_CHUNK_CELLS
    assert np.isnan(r["pm_deg"]).sum() == 1600 - r.cells_done
    assert elapsed < 5.0  # the whole map takes ~4 s of two cores; the stop leaves after the chunks in flight
    # the pool is free again: a small sweep completes at once
    t0 = time.monotonic()
    assert resetlab.sweep("cglp_pi2d", {"gamma": [0.1]}, ["pm_deg"], workers=2).complete
    assert time.monotonic() - t0 < 2.0


def test_chunks_depend_on_the_spec_alone():
    spec = sw.make_spec("cglp_pi2d", {"gamma": sw.span(0, 0.5, 60)}, ["pm_deg"])
    assert [(t.start, t.stop) for t in sw.tasks(spec)] == [(0, 25), (25, 50), (50, 60)]
    timed = sw.make_spec("cglp_pi2d", {"gamma": sw.span(0, 0.5, 60)}, ["rms"], scenario=SINE)
    assert sw.scenario_samples(timed) == 20_000 and sw.chunk_cells(timed) == 50 and len(sw.tasks(timed)) == 2
    long = sw.make_spec("cglp_pi2d", {"gamma": [0.0]}, ["rms"], scenario=Scenario("noise", duration_s=30.0))
    assert sw.chunk_cells(long) == 3  # 1,000,000 lane-samples per task of 300,000-sample runs


@pytest.mark.parametrize(
    ("grid", "metrics", "field", "words"),
    [
        ({"w_x": [1.0]}, ["pm_deg"], "grid.w_x", "not a numeric parameter"),
        ({"normalize": [1.0]}, ["pm_deg"], "grid.normalize", "not a numeric parameter"),
        ({"gamma": [0.0], "k_p": [1.0], "w_i_rad_s": [1.0]}, ["pm_deg"], "grid", "one or two axes"),
        ([("gamma", [0.0]), ("gamma", [0.5])], ["pm_deg"], "grid.gamma", "on two axes"),
        ({"gamma": [0.0, 1.5]}, ["pm_deg"], "grid.gamma", r"outside \[-0.99, 0.99\]"),
        ({"gamma": list(np.linspace(0, 0.5, 101))}, ["pm_deg"], "grid.gamma", "1 to 100"),
        ({"gamma": [0.0]}, ["pm"], "metrics", "unknown metric 'pm'"),
        ({"gamma": [0.0]}, ["rms"], "scenario", "need a scenario"),
    ],
)
def test_bad_grids_are_refused_naming_the_field(grid, metrics, field, words):
    with pytest.raises(ResetLabError, match=words) as exc:
        sw.make_spec("cglp_pi2d", grid, metrics)
    assert exc.value.field == field


def test_the_controller_must_be_a_preset():
    with pytest.raises(ResetLabError, match="preset") as exc:
        sw.make_spec(resetlab.blocks(resetlab.tf([1.0], [1.0, 1.0])), {"gamma": [0.0]}, ["pm_deg"])
    assert exc.value.field == "controller"
    c = resetlab.preset("cglp_pi2d", w_r_rad_s=2000.0, gamma=0.2)
    spec = sw.make_spec(c, {"gamma": [0.5]}, ["pm_deg"])
    assert spec.cell_params(0)["w_r_rad_s"] == 2000.0 and spec.cell_params(0)["gamma"] == 0.5


def test_parse_axis_reads_the_cli_forms():
    name, vals = sw.parse_axis("w_r_rad_s=300:3000:3:log")
    assert name == "w_r_rad_s" and vals == pytest.approx([300.0, 948.6832980505138, 3000.0])
    assert sw.parse_axis("gamma=-0.5:0.5:3") == ("gamma", [-0.5, 0.0, 0.5])
    assert sw.parse_axis("gamma=0,0.2") == ("gamma", [0.0, 0.2])
    with pytest.raises(ResetLabError, match="min:max:points"):
        sw.parse_axis("gamma=0:1")
    with pytest.raises(ResetLabError, match="positive"):
        sw.parse_axis("gamma=-1:1:3:log")


def test_the_pool_is_shared_per_size():
    assert local_pool(2) is local_pool(2) and local_pool(2) is not local_pool(2, nice=10)


def test_a_controllers_reset_trigger_is_every_cells(stage):
    lag = resetlab.tf([1.0], [1 / (2 * np.pi * 0.28), 1.0])
    c = resetlab.preset("picid", reset_trigger=lag)
    s = resetlab.sweep(c, {"w_i2_rad_s": [150.0, 250.0]}, ["pm_deg", "lead_deg_at_wc"], workers=1)
    plain = resetlab.sweep("picid", {"w_i2_rad_s": [150.0, 250.0]}, ["lead_deg_at_wc"], workers=1)
    for k, w in enumerate([150.0, 250.0]):
        m = resetlab.margins(resetlab.preset("picid", reset_trigger=lag, w_i2_rad_s=w), stage)
        assert s["pm_deg"][k] == pytest.approx(m.phase_margin_deg, abs=1e-9)
    assert np.all(np.abs(s["lead_deg_at_wc"] - plain["lead_deg_at_wc"]) > 0.1)  # the trigger moves the DF phase


def test_the_pools_processes_exit_when_the_process_that_started_them_dies():
    import subprocess
    import sys

    from processes import all_exit

    script = (
        "import os\n"
        "from resetlab.core.executors import local_pool\n"
        "pool = local_pool(2).pool()\n"
        "import time\n"
        "futures = [pool.submit(time.sleep, 0.2) for _ in range(4)]\n"
        "[f.result() for f in futures]\n"
        "pids = sorted(pool._processes)\n"
        "print(' '.join(map(str, pids)), flush=True)\n"
        "os._exit(9)  # killed: no atexit shutdown of the pool\n"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    pids = [int(p) for p in out.stdout.split()]
    assert len(pids) == 2, out.stderr  # four concurrent tasks: both processes started

    assert all_exit(pids, within_s=10)
