"""A shaped reset (``reset_trigger``) and time regularisation (``min_reset_interval_s``) through the routes."""

import math

import pytest

W = 2 * math.pi
LOWPASS = {"num": [(W * 15) ** 2], "den": [1.0, 1.4 * W * 15, (W * 15) ** 2]}


def _df(result):
    return [complex(a, b) for a, b in zip(result["df"]["re"], result["df"]["im"], strict=True)]


def test_analyze_with_a_trigger(client):
    body = {
        "controllers": [
            {"preset": "picid"},
            {"preset": "picid", "reset_trigger": LOWPASS},
            {"preset": "picid", "reset_trigger": {"num": [2.0], "den": [1.0]}},
        ],
        "freq_hz": [5.0, 10.0, 50.0],
        "include": ["df", "closed_loop"],
    }
    r = client.post("/api/analyze", json=body)
    assert r.status_code == 200, r.text
    plain, low, gain = r.json()["results"]
    assert all(abs(a - b) > 1e-3 * abs(a) for a, b in zip(_df(plain), _df(low), strict=True))
    assert all(abs(a - b) <= 1e-12 * abs(a) for a, b in zip(_df(plain), _df(gain), strict=True))
    # the predicted resets are the zero crossings of e_s: two per period at 10 Hz with the low-pass trigger
    assert low["closed_loop"]["resets_per_period"][1] == 2 and plain["closed_loop"]["resets_per_period"][1] > 2


@pytest.mark.parametrize(
    "trigger, msg",
    [
        ({"num": [1.0, 0.0], "den": [1.0]}, "proper"),
        ({"num": [1.0], "den": [1.0, 0.0]}, "stable"),
        ({"num": [0.0], "den": [1.0, 3.0]}, "zero"),
    ],
)
def test_an_unusable_trigger_is_refused_at_its_field(client, assert_refused, trigger, msg):
    for route, extra in (
        ("/api/analyze", {"freq_hz": [10.0]}),
        ("/api/simulate", {}),
        ("/api/closed_loop_check", {"freq_hz": [10.0]}),
        ("/api/stability", {}),
    ):
        body = {"controllers": [{"preset": "pid"}, {"preset": "picid", "reset_trigger": trigger}], **extra}
        assert_refused(client.post(route, json=body), ["body", "controllers", 1, "reset_trigger"], msg)
    r = client.post("/api/export", json={"controller": {"preset": "picid", "reset_trigger": trigger}})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"][-1] == "reset_trigger"


def test_simulate_with_an_interval_and_a_trigger(client, assert_refused):
    body = {
        "controllers": [{"preset": "picid"}, {"preset": "picid", "reset_trigger": LOWPASS}],
        "scenario": {"kind": "sine", "freq_hz": 20.0, "duration_s": 0.5},
        "settle_s": 0.3,
        "signals": [],
    }
    plain, low = (x["metrics"]["resets_in_window"] for x in client.post("/api/simulate", json=body).json()["results"])
    assert plain >= 32 and low == 8  # 4 periods in the window: ten resets per period without, two with
    held = client.post("/api/simulate", json=body | {"min_reset_interval_s": 0.02}).json()["results"]
    assert held[0]["metrics"]["resets_in_window"] <= 10  # at most one reset per 20 ms
    assert_refused(
        client.post("/api/simulate", json=body | {"min_reset_interval_s": 1.5}), ["body", "min_reset_interval_s"]
    )
    assert_refused(
        client.post("/api/simulate", json=body | {"min_reset_interval_s": -1e-3}), ["body", "min_reset_interval_s"]
    )


def test_check_stability_and_export_take_the_trigger(client):
    r = client.post(
        "/api/closed_loop_check",
        json={"controllers": [{"preset": "picid"}, {"preset": "picid", "reset_trigger": LOWPASS}], "freq_hz": [10.0]},
    )
    assert r.status_code == 200, r.text
    plain, low = (x["points"][0] for x in r.json()["results"])
    assert plain["resets_per_period"] == pytest.approx(14.0) and not plain["resets_as_assumed"]
    assert low["resets_per_period"] == pytest.approx(2.0) and low["resets_as_assumed"]
    assert abs(low["deviation_db"]) < 1.0 < plain["deviation_db"]
    held = client.post(
        "/api/closed_loop_check",
        json={"controllers": [{"preset": "picid"}], "freq_hz": [10.0], "min_reset_interval_s": 0.03},
    ).json()["results"][0]["points"][0]
    assert held["resets_per_period"] <= 100 / 30 + 1e-9  # one reset per 30 ms at most: 3.33 per 100 ms period
    r = client.post("/api/stability", json={"controllers": [{"preset": "picid", "reset_trigger": LOWPASS}]})
    assert r.status_code == 200 and "e_s = C_s e" in r.json()["results"][0]["assumptions"][0]
    body = {"controller": {"preset": "picid", "reset_trigger": LOWPASS}, "name": "ctl", "min_reset_interval_s": 1e-3}
    files = client.post("/api/export", json=body).json()["files"]
    assert "CT[" in files["ctl.c"] and "#define CTL_HOLD_SAMPLES 10" in files["ctl.h"]


def test_reset_trigger_is_not_a_preset_parameter(client, assert_refused):
    body = {"controllers": [{"preset": "picid", "params": {"reset_trigger": 1.0}}], "freq_hz": [10.0]}
    assert_refused(
        client.post("/api/analyze", json=body), ["body", "controllers", 0, "params", "reset_trigger"], "unknown"
    )


def test_the_live_socket_takes_the_trigger_and_the_interval(client):
    import json

    analyze = {
        "controllers": [{"preset": "picid", "reset_trigger": LOWPASS}],
        "grid": {"f_min_hz": 1.0, "f_max_hz": 1000.0, "points": 40},
        "harmonics": 3,
    }
    simulate = {
        "controllers": [{"preset": "picid", "reset_trigger": LOWPASS}],
        "scenario": {"kind": "sine", "freq_hz": 20.0, "duration_s": 0.2},
        "min_reset_interval_s": 0.01,
        "max_points": 50,
    }
    with client.websocket_connect("/api/live") as ws:
        for msg_id, (path, body) in enumerate([("analyze", analyze), ("simulate", simulate)]):
            ws.send_text(json.dumps({"id": msg_id, "path": path, "body": body}))
            reply = json.loads(ws.receive_text())
            assert reply["status"] == 200 and reply["body"] == client.post(f"/api/{path}", json=body).json()
        bad = analyze | {"controllers": [{"preset": "picid", "reset_trigger": {"num": [1.0], "den": [1.0, 0.0]}}]}
        ws.send_text(json.dumps({"id": 9, "path": "analyze", "body": bad}))
        reply = json.loads(ws.receive_text())
        assert reply["status"] == 422 and reply["detail"][0]["loc"][-1] == "reset_trigger"
