"""/api/tune: a job started, polled until done; unknown jobs and refused requests."""

import time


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
