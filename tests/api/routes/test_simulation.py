"""/api/simulate and /api/table: metrics and signals, unstable loops as results, limits, concurrency."""

import threading
import time

import numpy as np
import pytest

from resetlab.core import loop
from resetlab.core.plants import stage_plant
from resetlab.core.presets import preset


def test_simulate_step_and_sine(client):
    r = client.post(
        "/api/simulate",
        json={
            "controllers": [{"preset": "pid"}, {"preset": "cglp_pi2d"}],
            "scenario": {"kind": "step", "amplitude": 1.0, "duration_s": 0.05},
            "max_points": 200,
        },
    )
    assert r.status_code == 200
    res = r.json()["results"]
    assert [x["id"] for x in res] == ["pid", "cglp_pi2d"]
    assert all(x["stable"] for x in res) and len(res[0]["t_s"]) <= 200
    assert (
        res[0]["metrics"]["overshoot_pct"] > 0 and res[0]["metrics"]["resets"] == 0 and res[1]["metrics"]["resets"] > 0
    )
    r = client.post(
        "/api/simulate",
        json={
            "controllers": [{"preset": "pid"}],
            "settle_s": 1.0,
            "scenario": {"kind": "sine", "freq_hz": 100.0, "duration_s": 2.0},
        },
    )
    m = r.json()["results"][0]["metrics"]
    sys, _ = loop.scaled_system(preset("pid"), stage_plant())
    S = abs(1 / (1 + loop.df_loop(sys, stage_plant(), np.array([2 * np.pi * 100.0]))[0]))
    assert m["max"] == pytest.approx(S, rel=0.01)


def test_simulate_signals_select_what_results_carry(client, assert_refused):
    body = {
        "controllers": [{"preset": "picid"}],
        "scenario": {"kind": "sine", "freq_hz": 20.0, "duration_s": 0.5},
        "max_points": 300,
    }
    full = client.post("/api/simulate", json=body).json()["results"][0]
    only_e = client.post("/api/simulate", json=body | {"signals": ["e"]}).json()["results"][0]
    assert {"e", "y", "u", "cumulative_psd"} <= set(full) and "y" not in only_e and "cumulative_psd" not in only_e
    assert only_e["metrics"] == full["metrics"]  # metrics do not depend on what is sent
    # decimated on e alone: its extrema are those of the undecimated e (min/max buckets)
    dense = client.post("/api/simulate", json=body | {"signals": ["e"], "max_points": 200_000}).json()["results"][0]
    assert max(only_e["e"]) == max(dense["e"]) and min(only_e["e"]) == min(dense["e"])
    assert len(only_e["t_s"]) == len(only_e["e"]) <= 300
    psd = client.post("/api/simulate", json=body | {"signals": ["cumulative_psd"]}).json()["results"][0]
    assert psd["t_s"] == [] and psd["cumulative_psd"] == full["cumulative_psd"]
    assert_refused(client.post("/api/simulate", json=body | {"signals": ["x"]}), ["body", "signals"])


def test_simulate_unstable_is_a_result(client):
    r = client.post(
        "/api/simulate",
        json={
            "controllers": [{"preset": "pid", "params": {"k_p": 30, "normalize": False}}],
            "scenario": {"kind": "step", "duration_s": 1.0},
        },
    )
    assert r.status_code == 200
    res = r.json()["results"][0]
    assert res["stable"] is False and None not in res["e"]


@pytest.mark.parametrize(
    "body,loc,msg",
    [
        (
            {
                "controllers": [{"preset": "pid"}],
                "plant": {"kind": "frd", "freq_hz": [1, 2], "re": [1, 1], "im": [0, 0]},
            },
            ["body", "plant"],
            "frequency analysis only",
        ),
        (
            {"controllers": [{"preset": "pid"}] * 16, "scenario": {"kind": "sine", "duration_s": 200}},
            ["body", "scenario", "duration_s"],
            "30,000,000",
        ),
        ({"controllers": [{"preset": "pid"}], "scenario": {"kind": "ramp"}}, ["body", "scenario", "kind"], "step"),
        (
            {"controllers": [{"preset": "pid"}], "scenario": {"kind": "noise", "band_hz": [30, 1]}},
            ["body", "scenario", "band_hz"],
            "band_hz",
        ),
        (
            {"controllers": [{"preset": "pid"}], "settle_s": 5, "scenario": {"kind": "step", "duration_s": 1}},
            ["body", "settle_s"],
            "settle_s",
        ),
    ],
)
def test_simulate_errors(client, assert_refused, body, loc, msg):
    assert_refused(client.post("/api/simulate", json=body), loc, msg)


def test_table(client):
    r = client.post("/api/table", json={"duration_s": 4.0})
    assert r.status_code == 200
    cells = r.json()["cells"]
    assert len(cells) == 48 and r.json()["unit"] == "100 nm"
    pid = next(c for c in cells if c["preset"] == "pid" and c["target"] == "disturbance" and c["freq_hz"] == 10.0)
    assert pid["predicted_rms"] == pytest.approx(318.82) and pid["measured_rms"] == 318.82
    assert client.post("/api/table", json={"duration_s": 4.0, "params": {"gamma": 5}}).status_code == 422
    # flag: null within 3× of the measured ratio, the simulated reason otherwise
    assert pid["flag"] is None
    pi2d = next(c for c in cells if c["preset"] == "pi2d" and c["target"] == "reference" and c["freq_hz"] == 0.5)
    assert "encoder floor" in pi2d["flag"]
    bad = client.post("/api/table", json={"duration_s": 4.0, "params": {"bandpass_realisation": "hpf_twice"}})
    assert bad.status_code == 422 and bad.json()["detail"][0]["loc"][-1] == "bandpass_realisation"


def test_simulate_reports_the_hidden_state(client):
    body = {
        "controllers": [
            {"preset": "pid"},
            {"preset": "c_ibhpf", "params": {"bandpass_realisation": "integrator_first"}},
        ],
        "scenario": {"kind": "sine", "freq_hz": 0.5, "duration_s": 60.0},
        "signals": [],
    }
    r = client.post("/api/simulate", json=body)
    assert r.status_code == 200
    pid, old = (x["metrics"] for x in r.json()["results"])
    assert pid["hidden_state_peak"] is None and pid["hidden_state_drift"] is False
    assert old["hidden_state_drift"] is True and old["hidden_state_ratio"] > 10


def test_two_simulations_overlap_in_time(new_client):
    # routes are sync: FastAPI runs them in its thread pool and the compiled kernel releases the GIL
    client = new_client()
    body = {"controllers": [{"preset": "cglp_pi2d"}], "scenario": {"kind": "sine", "duration_s": 20.0}}
    client.post("/api/simulate", json={"controllers": [{"preset": "pid"}], "scenario": {"duration_s": 0.01}})
    spans = []

    def one():
        t0 = time.perf_counter()
        assert client.post("/api/simulate", json=body).status_code == 200
        spans.append((t0, time.perf_counter()))

    t0 = time.perf_counter()
    one()
    single = time.perf_counter() - t0
    spans.clear()
    threads = [threading.Thread(target=one) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    (_, a1), (b0, b1) = sorted(spans)
    assert b0 < a1  # the second started before the first ended
    overlap = (min(a1, b1) - b0) / single
    assert overlap > 0.3, (overlap, single)
