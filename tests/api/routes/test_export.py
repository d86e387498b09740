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
