"""Every endpoint through FastAPI's TestClient, including the error paths and the limits."""

import math
import threading
import time

import numpy as np
import pytest
from fastapi.testclient import TestClient

from resetlab.api import create_app
from resetlab.core import loop
from resetlab.core.describing import hosidf
from resetlab.core.plants import stage_plant
from resetlab.core.presets import PRESETS, preset

IDS = list(PRESETS)


def _c(d):
    return np.array([complex(r, i) for r, i in zip(d["re"], d["im"])])


def assert_refused(r, loc, msg=""):
    """A 422 whose first issue is at ``loc`` (a prefix of its path) and says ``msg``."""
    assert r.status_code == 422, r.text
    d = r.json()["detail"][0]
    assert d["loc"][: len(loc)] == loc and msg in d["msg"], d


def test_health(client):
    r = client.get("/api/health")
    assert r.status_code == 200 and r.json()["status"] == "ok" and r.json()["version"]


def test_presets_contract(client):
    body = client.get("/api/presets").json()
    assert [c["id"] for c in body["controllers"]] == IDS
    assert body["controllers"][2]["name"] == "PI(CI)D"
    assert body["params"]["w_r_rad_s"] == {
        "value": 1317.0,
        "unit": "rad/s",
        "min": 0.01,
        "max": 1e6,
        "label": body["params"]["w_r_rad_s"]["label"],
    }
    assert body["controllers"][7]["structure"]["series"][0]["series"][0]["reset"] == 0.0
    assert body["plants"][0]["kind"] == "stage" and math.isclose(body["plants"][0]["delay_s"], 4.8475e-4, rel_tol=1e-3)


def test_analyze_matches_the_core(client):
    f = [1.0, 10.0, 150.0, 1000.0]
    r = client.post(
        "/api/analyze", json={"controllers": [{"preset": "picid"}, {"preset": "pid"}], "freq_hz": f, "harmonics": 5}
    )
    assert r.status_code == 200
    body = r.json()
    assert body["freq_hz"] == f
    res = body["results"][0]
    assert res["id"] == "picid" and res["name"] == "PI(CI)D" and set(res["hosidf"]) == {"3", "5"}
    k = res["gain_scale"]
    np.testing.assert_allclose(_c(res["df"]), k * hosidf(preset("picid").system, f, 1), rtol=1e-12)
    np.testing.assert_allclose(_c(res["hosidf"]["3"]), k * hosidf(preset("picid").system, f, 3), rtol=1e-12)
    P = stage_plant().freqresp(2 * np.pi * np.array(f))
    np.testing.assert_allclose(_c(res["loop"]), _c(res["df"]) * P, rtol=1e-12)
    m = loop.margins(preset("picid"), stage_plant())
    assert res["margins"]["crossovers"][0]["phase_margin_deg"] == pytest.approx(m.crossovers[0].phase_margin_deg)
    assert body["results"][1]["margins"]["crossovers"][0]["phase_margin_deg"] == pytest.approx(30.0, abs=1e-6)


def test_analyze_grid_blocks_and_ss_controllers(client):
    ci = {"tf": {"num": [1], "den": [1, 0]}, "reset": 0}
    body = {
        "controllers": [
            {"blocks": {"series": [ci, {"tf": {"num": [100], "den": [1]}}]}, "name": "CI"},
            {"ss": {"A": [[0]], "B": [[1]], "C": [[100]], "D": [[0]], "reset": [0]}},
        ],
        "grid": {"f_min_hz": 1, "f_max_hz": 100, "points": 5},
        "harmonics": 3,
    }
    r = client.post("/api/analyze", json=body)
    assert r.status_code == 200
    a, b = r.json()["results"]
    assert a["name"] == "CI" and a["gain_scale"] == 1.0
    w = 2 * np.pi * np.logspace(0, 2, 5)
    np.testing.assert_allclose(_c(a["df"]), 100 / (1j * w) * (1 + 4j / np.pi), rtol=1e-12)  # Clegg DF
    np.testing.assert_allclose(_c(b["hosidf"]["3"]), 400 / (3 * np.pi * w), rtol=1e-12)


def test_frd_plant_analysis_gives_null_outside_its_range(client):
    f = np.logspace(0, 3, 400)
    P = stage_plant().freqresp(2 * np.pi * f)
    plant = {"kind": "frd", "freq_hz": f.tolist(), "re": P.real.tolist(), "im": P.imag.tolist()}
    r = client.post(
        "/api/analyze",
        json={"plant": plant, "controllers": [{"preset": "pid"}], "freq_hz": [10.0, 100.0], "harmonics": 3},
    )
    assert r.status_code == 200
    res = r.json()["results"][0]
    assert res["harmonic_loops"]["3"]["re"][1] is not None
    r = client.post(
        "/api/analyze",
        json={
            "plant": plant,
            "controllers": [{"preset": "pid", "normalize": False}],
            "freq_hz": [10.0, 5000.0],
            "harmonics": 3,
        },
    )
    res = r.json()["results"][0]
    assert res["loop"]["re"][1] is None and res["undefined_points"] == 1  # null + a count, never NaN


@pytest.mark.parametrize(
    "body,loc,msg",
    [
        (
            {"controllers": [{"preset": "pid", "params": {"k_p": -1}}], "freq_hz": [1]},
            ["body", "controllers", 0, "params", "k_p"],
            "outside",
        ),
        (
            {"controllers": [{"preset": "pid", "params": {"w_x": 1}}], "freq_hz": [1]},
            ["body", "controllers", 0, "params", "w_x"],
            "unknown parameter",
        ),
        (
            {"controllers": [{"blocks": {"tf": {"num": [1, 0, 0], "den": [1, 1]}}}], "freq_hz": [1]},
            ["body", "controllers", 0, "blocks", "num"],
            "improper",
        ),
        (
            {
                "controllers": [
                    {
                        "blocks": {
                            "series": [
                                {"tf": {"num": [1], "den": [1, -2]}},
                                {"tf": {"num": [1], "den": [1, 0]}, "reset": 0},
                            ]
                        }
                    }
                ],
                "freq_hz": [1],
            },
            ["body", "controllers", 0],
            "positive real part",
        ),
        (
            {
                "controllers": [
                    {
                        "ss": {
                            "A": [[0, 30 * 2 * math.pi], [-30 * 2 * math.pi, 0]],
                            "B": [[1], [0]],
                            "C": [[1, 0]],
                            "D": [[0]],
                            "reset": [0.5, None],
                        }
                    }
                ],
                "freq_hz": [10.0],
            },
            ["body", "controllers", 0, "freq_hz"],
            "singular at 10 Hz",
        ),
        (
            {
                "plant": {"kind": "tf", "num": [1, 2, 3], "den": [1, 1]},
                "controllers": [{"preset": "pid"}],
                "freq_hz": [1],
            },
            ["body", "plant", "num"],
            "improper",
        ),
        ({"controllers": [{"preset": "pid"}], "freq_hz": [-1]}, ["body", "freq_hz", 0], "greater than 0"),
        ({"controllers": [{"preset": "pid"}], "freq_hz": [1], "harmonics": 4}, ["body"], "odd"),
        ({"controllers": [{"preset": "pid"}], "freq_hz": [1], "harmonics": 101}, ["body", "harmonics"], "99"),
        ({"controllers": [{"preset": "pid"}] * 17, "freq_hz": [1]}, ["body", "controllers"], "16"),
        ({"controllers": [{"preset": "pid"}], "freq_hz": [1.0] * 20001}, ["body", "freq_hz"], "20000"),
        (
            {"controllers": [{"preset": "pid"}], "grid": {"f_min_hz": 1, "f_max_hz": 2, "points": 20001}},
            ["body", "grid", "points"],
            "20000",
        ),
        ({"controllers": [{"preset": "lqr"}], "freq_hz": [1]}, ["body", "controllers", 0, "preset"], "pid"),
        (
            {"controllers": [{"preset": "pid", "ss": {"A": [], "B": [], "C": [], "D": [[1]]}}], "freq_hz": [1]},
            ["body", "controllers", 0],
            "exactly one",
        ),
    ],
)
def test_analyze_errors_are_422_with_field_and_reason(client, body, loc, msg):
    assert_refused(client.post("/api/analyze", json=body), loc, msg)


def test_non_finite_numbers_are_refused(client):
    r = client.post(
        "/api/analyze",
        content=b'{"controllers": [{"preset": "pid"}], "freq_hz": [NaN]}',
        headers={"content-type": "application/json"},
    )
    assert r.status_code == 422


def test_body_limit_is_413(client):
    r = client.post(
        "/api/analyze",
        content=b'{"controllers": [' + b" " * (2 * 1024 * 1024) + b"]}",
        headers={"content-type": "application/json"},
    )
    assert r.status_code == 413 and "2 MB" in r.json()["detail"][0]["msg"]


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


def test_simulate_signals_select_what_results_carry(client):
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
def test_simulate_errors(client, body, loc, msg):
    assert_refused(client.post("/api/simulate", json=body), loc, msg)


def test_table(client):
    r = client.post("/api/table", json={"duration_s": 4.0})
    assert r.status_code == 200
    cells = r.json()["cells"]
    assert len(cells) == 48 and r.json()["unit"] == "100 nm"
    pid = [c for c in cells if c["preset"] == "pid" and c["target"] == "disturbance" and c["freq_hz"] == 10.0][0]
    assert pid["predicted_rms"] == pytest.approx(318.82) and pid["measured_rms"] == 318.82
    assert client.post("/api/table", json={"duration_s": 4.0, "params": {"gamma": 5}}).status_code == 422


def test_two_simulations_overlap_in_time():
    # routes are sync: FastAPI runs them in its thread pool and the compiled kernel releases the GIL
    client = TestClient(create_app())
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
    (a0, a1), (b0, b1) = sorted(spans)
    assert b0 < a1  # the second started before the first ended
    overlap = (min(a1, b1) - b0) / single
    assert overlap > 0.3, (overlap, single)


def test_analyze_carries_the_closed_loop(client):
    r = client.post("/api/analyze", json={"controllers": [{"preset": "cglp_pi2d"}], "freq_hz": [150.0, 300.0]})
    cl = r.json()["results"][0]["closed_loop"]
    assert set(cl) == {"e1", "harmonics", "pseudo_sensitivity_db", "assumption"} and "two resets" in cl["assumption"]
    assert set(cl["harmonics"]) == {"3", "5", "7", "9"}
    assert r.json()["results"][0]["closed_loop_disturbance"]["pseudo_sensitivity_db"][0] is not None


def test_closed_loop_check_route(client):
    r = client.post("/api/closed_loop_check", json={"controllers": [{"preset": "picid"}], "freq_hz": [150.0, 5.0]})
    assert r.status_code == 200
    p150, p5 = r.json()["results"][0]["points"]
    assert abs(p150["deviation_db"]) < 1 and p150["resets_as_assumed"] is True
    assert p5["resets_as_assumed"] is False and p5["resets_per_period"] > 2.5
    frd = {"kind": "frd", "freq_hz": [1, 2], "re": [1, 1], "im": [0, 0]}
    r = client.post("/api/closed_loop_check", json={"plant": frd, "controllers": [{"preset": "pid"}], "freq_hz": [10]})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "plant"]


def test_design_route(client):
    r = client.post("/api/design/cglp", json={"target_lead_deg": 11.0, "solve_for": "w_r_rad_s"})
    assert r.status_code == 200
    body = r.json()
    assert body["lead_deg"] == pytest.approx(11.0, abs=1e-9) and body["params"]["w_r_rad_s"] == body["value"]
    r = client.post("/api/design/cglp", json={"target_lead_deg": 80.0})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "target_lead_deg"]


def test_stability_route(client):
    r = client.post("/api/stability", json={"controllers": [{"preset": "pid"}, {"preset": "c_hpf"}], "pade_order": 2})
    assert r.status_code == 200
    a, b = r.json()["results"]
    assert a["verdict"] == "certified" and b["verdict"] == "not certified" and "H_beta" in a["test"]
    assert any("order 2" in s for s in a["assumptions"])


def test_tune_job_route(client):
    r = client.post("/api/tune", json={"maxiter": 1, "popsize": 3, "duration_s": 2.0, "pm_floor_deg": 22})
    assert r.status_code == 202
    job = r.json()["job_id"]
    for _ in range(600):
        s = client.get(f"/api/tune/{job}").json()
        if s["status"] != "running":
            break
        time.sleep(0.1)
    assert s["status"] == "done" and s["progress"] == 1.0 and s["best"]["phase_margin_deg"] >= 22
    assert len(s["trajectory"]) >= 6 and s["params"]["w_r_rad_s"] == s["best"]["w_r_rad_s"]
    assert client.get("/api/tune/doesnotexist").status_code == 404
    assert client.post("/api/tune", json={"pm_floor_deg": 95}).status_code == 422


def test_export_routes(client):
    r = client.get("/api/export/cglp_pi2d/ctl.c?w_r_rad_s=1500&fs_hz=20000")
    assert r.status_code == 200 and r.headers["content-disposition"] == 'attachment; filename="ctl.c"'
    assert "double ctl_step(ctl_state_t *s, double e)" in r.text
    j = client.get("/api/export/cglp_pi2d/ctl.json?w_r_rad_s=1500&fs_hz=20000").json()
    assert j["fs_hz"] == 20000 and sum(j["reset"]) == 1 and len(j["Ad"]) == 6
    body = client.post("/api/export", json={"controller": {"preset": "picid"}, "name": "pcid"}).json()
    assert set(body["files"]) == {"pcid.h", "pcid.c", "pcid.json"}
    assert client.get("/api/export/lqr/ctl.c").json()["detail"][0]["loc"] == ["path", "preset_id"]
    assert client.get("/api/export/pid/ctl.exe").status_code == 422
    bad = client.get("/api/export/pid/ctl.c?k_p=-1").json()["detail"][0]
    assert bad["loc"] == ["query", "k_p"] and "outside" in bad["msg"]


def test_analyze_without_margins_or_closed_loop(client):
    body = {"controllers": [{"preset": "cglp_pi2d"}], "freq_hz": [10.0, 150.0], "closed_loop": False, "margins": False}
    res = client.post("/api/analyze", json=body).json()["results"][0]
    assert res["margins"] is None and "closed_loop" not in res and res["df"]["re"][0] is not None


def test_compiled_controllers_are_shared_only_by_equal_specs():
    from resetlab.api.compute import controller as _controller
    from resetlab.api.schemas import ControllerSpec

    spec = lambda **p: ControllerSpec.model_validate({"preset": "cglp_pi2d", "params": p})
    a, b = _controller(spec(w_r_rad_s=1000.0), 0), _controller(spec(w_r_rad_s=1000.0), 3)
    c = _controller(spec(w_r_rad_s=1000.0001), 0)
    assert a is b and c is not a
    assert not np.array_equal(a.system.A, c.system.A)
    np.testing.assert_array_equal(a.system.A, preset("cglp_pi2d", w_r_rad_s=1000.0).system.A)
    # a simulation right after an analysis of the same design gets the analysis' compiled controller
    client = TestClient(create_app())
    ctl = [{"preset": "picid", "params": {"w_c_rad_s": 901.25}}]
    client.post("/api/analyze", json={"controllers": ctl, "freq_hz": [10.0], "margins": False})
    analysed = _controller(ControllerSpec.model_validate(ctl[0]), 0)
    sim = client.post("/api/simulate", json={"controllers": ctl, "scenario": {"kind": "step", "duration_s": 0.02}})
    assert sim.status_code == 200 and sim.json()["results"][0]["stable"]
    assert _controller(ControllerSpec.model_validate(ctl[0]), 0) is analysed


def test_server_timing_header(client):
    r = client.post("/api/analyze", json={"controllers": [{"preset": "pid"}], "freq_hz": [10.0], "margins": False})
    name, dur = r.headers["server-timing"].split(";dur=")
    assert name == "app" and 0 < float(dur) < 10_000
    assert client.get("/api/health").headers["server-timing"].startswith("app;dur=")


def test_simulations_yield_to_a_running_analysis(client):
    body = {"controllers": [{"preset": "pid"}], "scenario": {"kind": "step", "duration_s": 0.02}}
    assert client.post("/api/simulate", json=body).status_code == 200
    gate = client.app.state.computations.analyses_first
    with gate:  # an analysis is running: the simulation waits for it, at most max_wait_s
        started = time.perf_counter()
        r = client.post("/api/simulate", json=body)
        held_s = time.perf_counter() - started
    assert r.status_code == 200 and gate.max_wait_s * 0.9 <= held_s < gate.max_wait_s + 5
    started = time.perf_counter()
    client.post("/api/simulate", json=body)
    assert time.perf_counter() - started < held_s  # no wait once it is done
