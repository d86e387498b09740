"""/api/analyze: the core's numbers, the controllers' forms, null where undefined, refusals with their field."""

import math

import numpy as np
import pytest

from resetlab.core import loop
from resetlab.core.describing import hosidf
from resetlab.core.plants import stage_plant
from resetlab.core.presets import preset


def _c(d):
    return np.array([complex(r, i) for r, i in zip(d["re"], d["im"], strict=True)])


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
def test_analyze_errors_are_422_with_field_and_reason(client, assert_refused, body, loc, msg):
    assert_refused(client.post("/api/analyze", json=body), loc, msg)


def test_non_finite_numbers_are_refused(client):
    r = client.post(
        "/api/analyze",
        content=b'{"controllers": [{"preset": "pid"}], "freq_hz": [NaN]}',
        headers={"content-type": "application/json"},
    )
    assert r.status_code == 422


def test_analyze_carries_the_closed_loop(client):
    r = client.post("/api/analyze", json={"controllers": [{"preset": "cglp_pi2d"}], "freq_hz": [150.0, 300.0]})
    cl = r.json()["results"][0]["closed_loop"]
    assert set(cl) == {"e1", "harmonics", "pseudo_sensitivity_db", "resets_per_period", "assumption"}
    assert "two resets" in cl["assumption"]
    assert set(cl["harmonics"]) == {"3", "5", "7", "9"}
    assert r.json()["results"][0]["closed_loop_disturbance"]["pseudo_sensitivity_db"][0] is not None


def test_analyze_says_where_the_two_resets_assumption_fails(client):
    # resets per period counted on the predicted error, one per frequency: PI(CI)D at 2 Hz has more than 2, PID 2
    f = [2.0, 150.0]
    body = {"controllers": [{"preset": "picid"}, {"preset": "pid"}], "freq_hz": f}
    picid, pid = client.post("/api/analyze", json=body).json()["results"]
    for res in (picid, pid):
        for key in ("closed_loop", "closed_loop_disturbance"):
            assert len(res[key]["resets_per_period"]) == len(f)
    assert picid["closed_loop"]["resets_per_period"][0] > 2 and picid["closed_loop"]["resets_per_period"][1] == 2
    assert pid["closed_loop"]["resets_per_period"] == [2, 2]


def test_analyze_without_margins_or_closed_loop(client):
    body = {"controllers": [{"preset": "cglp_pi2d"}], "freq_hz": [10.0, 150.0], "closed_loop": False, "margins": False}
    res = client.post("/api/analyze", json=body).json()["results"][0]
    assert res["margins"] is None and "closed_loop" not in res and res["df"]["re"][0] is not None
