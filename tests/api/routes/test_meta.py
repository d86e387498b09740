"""/api/health and /api/presets: the server's version, the preset parameters, controllers and plants."""

import math

from resetlab.core.presets import PRESETS

IDS = list(PRESETS)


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
