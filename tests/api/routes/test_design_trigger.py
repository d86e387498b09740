"""/api/design/trigger: the answer's shape and numbers, and its refusals (band, controller, plant, cost)."""

from __future__ import annotations

import math

import pytest

BODY = {"controller": {"preset": "picid"}, "band_hz": [5.0, 20.0]}
LEAF = {"tf": {"num": [1], "den": [1, 1]}}


def test_the_answer_for_picid_at_5_to_20_hz(client):
    r = client.post("/api/design/trigger", json=BODY)
    assert r.status_code == 200, r.text
    d = r.json()
    assert set(d) == {
        "kind", "corner_hz", "num", "den", "restores_two_resets", "df_phase_change_deg", "candidates", "band_hz",
        "min_reset_interval_s", "points", "note",
    }  # fmt: skip
    assert d["kind"] in ("lead", "lag") and d["restores_two_resets"] is True and d["candidates"] == 76
    assert d["band_hz"] == [5.0, 20.0] and d["min_reset_interval_s"] == 0.0
    w = 2 * math.pi * d["corner_hz"]
    assert (d["num"], d["den"]) == (([10.0, 10.0 * w], [1.0, 10.0 * w]) if d["kind"] == "lead" else ([w], [1.0, w]))
    points = d["points"]
    assert [p["freq_hz"] for p in points] == pytest.approx([5.0, 6.5975, 8.7055, 11.487, 15.157, 20.0], rel=1e-4)
    assert [p["predicted_resets_before"] for p in points] == [10, 10, 10, 10, 10, 6]
    assert [p["predicted_resets_after"] for p in points] == [2] * 6
    assert [round(p["simulated_resets_before"]) for p in points] == [30, 22, 18, 14, 10, 10]
    assert all(abs(p["simulated_resets_after"] - 2) < 0.05 for p in points)
    assert all(p["simulated_peak_db_after"] < p["simulated_peak_db_before"] for p in points)
    assert "twice per period" in d["note"]
    # the trigger it proposes is accepted by the other routes as it is
    check = {
        "controllers": [{"preset": "picid", "reset_trigger": {"num": d["num"], "den": d["den"]}}],
        "freq_hz": [5.0],
    }
    r = client.post("/api/closed_loop_check", json=check)
    assert r.status_code == 200 and r.json()["results"][0]["points"][0]["resets_per_period"] == pytest.approx(
        points[0]["simulated_resets_after"], abs=1e-9
    )


def test_the_interval_is_passed_to_the_simulated_check(client):
    r = client.post("/api/design/trigger", json=BODY | {"kind": "lag", "min_reset_interval_s": 0.02})
    assert r.status_code == 200, r.text
    d = r.json()
    assert d["kind"] == "lag" and d["min_reset_interval_s"] == 0.02
    # no reset within 20 ms of the previous one: at most 2 per period of 20 Hz (50 ms), and 10 ms at 5 Hz … 50 ms
    assert all(p["simulated_resets_before"] <= 2 * (1 / p["freq_hz"]) / 0.02 + 1e-9 for p in d["points"])


@pytest.mark.parametrize(
    ("band", "words"),
    [
        ([20.0, 5.0], "f_lo_hz < f_hi_hz"),
        ([0.01, 1.0], "within 0.1 Hz to 2000 Hz"),
        ([1.0, 1000.0], "at most 2 decades"),
    ],
)
def test_a_bad_band_is_refused_on_band_hz(client, band, words):
    r = client.post("/api/design/trigger", json=BODY | {"band_hz": band})
    assert r.status_code == 422
    (issue,) = r.json()["detail"]
    assert issue["loc"] == ["body", "band_hz"] and words in issue["msg"]


def test_refusals_name_their_field(client):
    r = client.post("/api/design/trigger", json=BODY | {"band_hz": [5.0]})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"][:2] == ["body", "band_hz"]
    r = client.post("/api/design/trigger", json=BODY | {"controller": {"preset": "pid"}})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "controller"]
    assert "no reset" in r.json()["detail"][0]["msg"]
    frd = {"kind": "frd", "freq_hz": [1.0, 2.0], "re": [1.0, 1.0], "im": [0.0, 0.0]}
    r = client.post("/api/design/trigger", json=BODY | {"plant": frd})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "plant"]
    r = client.post("/api/design/trigger", json=BODY | {"min_reset_interval_s": -1.0})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "min_reset_interval_s"]


def test_the_cost_model_refuses_a_large_search_on_the_band(client):
    body = {"controller": {"blocks": {"series": [LEAF] * 20, "reset": 0}}, "band_hz": [1.0, 100.0], "harmonics": 99}
    r = client.post("/api/design/trigger", json=body)
    assert r.status_code == 422
    (issue,) = r.json()["detail"]
    assert issue["loc"] == ["body", "band_hz"]
    assert (
        issue["msg"].startswith("estimated ") and "exceeds the 10 s budget: 98 candidate triggers × (" in issue["msg"]
    )
    assert issue["msg"].endswith("fewer harmonics, a narrower band_hz or one kind (lead or lag)")
