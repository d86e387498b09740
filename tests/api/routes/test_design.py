"""/api/design/cglp."""

import pytest


def test_design_route(client):
    r = client.post("/api/design/cglp", json={"target_lead_deg": 11.0, "solve_for": "w_r_rad_s"})
    assert r.status_code == 200
    body = r.json()
    assert body["lead_deg"] == pytest.approx(11.0, abs=1e-9) and body["params"]["w_r_rad_s"] == body["value"]
    r = client.post("/api/design/cglp", json={"target_lead_deg": 80.0})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "target_lead_deg"]
