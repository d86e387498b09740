"""/api/health and /api/presets: the server's version, the preset parameters, controllers and plants."""

import math

from resetlab.core.presets import PRESETS

IDS = list(PRESETS)
FREQ_HZ = [10.0, 100.0, 150.0, 200.0, 1000.0]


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


def test_presets_list_the_band_pass_realisations_and_each_is_accepted(client):
    choice = client.get("/api/presets").json()["choices"]["bandpass_realisation"]
    assert choice["value"] == "filter_first"
    assert set(choice["options"]) == {"integrator_first", "filter_first", "reset_with_filter", "minimal_linear_branch"}
    margins = {}
    for option in choice["options"]:
        body = {"controllers": [{"preset": "c_ibhpf", "params": {"bandpass_realisation": option}}], "freq_hz": FREQ_HZ}
        r = client.post("/api/analyze", json=body)
        assert r.status_code == 200, (option, r.text)
        margins[option] = r.json()["results"][0]["margins"]["phase_margin_deg"]
    # the realisations share the transfer function: the DF loop's margins agree to the grid's resolution
    assert max(margins.values()) - min(margins.values()) < 0.1, margins
    bad = {"controllers": [{"preset": "c_ibhpf", "params": {"bandpass_realisation": "spline"}}], "freq_hz": FREQ_HZ}
    r = client.post("/api/analyze", json=bad)
    assert r.status_code == 422 and "integrator_first" in r.text
