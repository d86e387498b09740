"""/api/export and the file downloads /api/export/{preset_id}/{filename}."""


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


def test_export_file_takes_a_trigger_and_an_interval_in_the_query(client):
    q = "reset_trigger_num=1&reset_trigger_den=0.01,1&min_reset_interval_s=0.002"
    h = client.get(f"/api/export/picid/ctl.h?{q}&fs_hz=10000")
    assert h.status_code == 200 and "#define CTL_HOLD_SAMPLES 20" in h.text  # 2 ms at 10 kHz
    j = client.get(f"/api/export/picid/ctl.json?{q}").json()
    assert j["min_reset_interval_s"] == 0.002 and j["trigger"]["den"] == [1.0, 100.0]  # den[0] = 1
    plain = client.get("/api/export/picid/ctl.json").json()
    assert plain["trigger"] is None and plain["min_reset_interval_s"] == 0.0
    for query, loc in [
        ("reset_trigger_num=1", ["query"]),
        ("reset_trigger_num=1&reset_trigger_den=1,-1", ["query", "reset_trigger"]),
        ("min_reset_interval_s=5", ["query", "min_reset_interval_s"]),
    ]:
        r = client.get(f"/api/export/picid/ctl.h?{query}")
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == loc, query
