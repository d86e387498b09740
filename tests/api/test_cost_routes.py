"""Every compute route refuses, before computing, what the cost model puts over the budget: a 422 naming the limit,
the estimate and the request's shape, at the part of the request to change; the socket answers the same."""

from __future__ import annotations

import re
from typing import Any

import pytest

from resetlab.core import cost

LEAF = {"tf": {"num": [1], "den": [1, 1]}}
BUDGET = re.compile(r"^estimated (\d+(\.\d+)?) s of work exceeds the 10 s budget: ")


def refused(r, loc: list[Any]) -> str:
    assert r.status_code == 422, r.text
    d = r.json()["detail"][0]
    assert d["loc"] == loc, d
    return d["msg"]


def test_the_issues_analysis_probe(client):
    body = {
        "controllers": [{"preset": "cglp_pi2d", "params": {"w_r_rad_s": 1400.0 + k}} for k in range(16)],
        "grid": {"f_min_hz": 1.0, "f_max_hz": 1e4, "points": 20_000},
        "harmonics": 99,
    }
    msg = refused(client.post("/api/analyze", json=body), ["body"])
    m = BUDGET.match(msg)
    assert m and float(m.group(1)) > 30, msg
    assert "16 controllers × 20000 frequencies × 99 harmonics with closed_loop" in msg
    assert msg.endswith("fewer frequencies or harmonics, or closed_loop false, or fewer controllers per request")
    # without the closed loop: 1.1 GB of JSON measured
    msg = refused(client.post("/api/analyze", json=body | {"closed_loop": False, "margins": False}), ["body"])
    assert "exceeds the" in msg and "16 controllers × 20000 frequencies × 99 harmonics;" in msg


def test_forty_clustered_states_are_refused_with_margins_and_answered_without(client):
    body = {
        "controllers": [{"blocks": {"series": [LEAF] * 40, "reset": 0}}],
        "grid": {"f_min_hz": 1.0, "f_max_hz": 1e3, "points": 200},
    }
    msg = refused(client.post("/api/analyze", json=body), ["body"])
    assert "(40 states, 40 repeated eigenvalues)" in msg and msg.endswith(", or margins false"), msg
    r = client.post("/api/analyze", json=body | {"margins": False, "closed_loop": False})
    assert r.status_code == 200 and len(r.json()["results"][0]["df"]["re"]) == 200


def test_a_long_simulation_is_refused_on_its_duration(client):
    body = {
        "controllers": [{"preset": "cglp_pi2d", "params": {"w_r_rad_s": 1400.0 + k}} for k in range(16)],
        "scenario": {"kind": "noise", "duration_s": 180.0},
    }
    msg = refused(client.post("/api/simulate", json=body), ["body", "scenario", "duration_s"])
    assert BUDGET.match(msg) and "1,800,000 samples (duration × fs) × 16 lanes" in msg, msg


def test_a_closed_loop_check_of_many_lanes_is_refused_on_its_frequencies(client):
    body = {
        "controllers": [{"preset": p} for p in ("c_iblpf", "c_ibhpf", "cglp_pi2d", "pi2d")],
        "freq_hz": [1.0 + 5 * k for k in range(100)],
    }
    msg = refused(client.post("/api/closed_loop_check", json=body), ["body", "freq_hz"])
    assert BUDGET.match(msg) and "4 controllers × 100 frequencies" in msg and "slow-settling controllers" in msg, msg


def test_a_stability_test_of_large_lmis_is_refused(client):
    big = {"ss": {"A": [[-1.0 - k if i == k else 0.0 for i in range(40)] for k in range(40)],
                  "B": [[1.0]] * 40, "C": [[1.0] * 40], "D": [[0.0]], "reset": [0.0] * 40}}  # fmt: skip
    msg = refused(client.post("/api/stability", json={"controllers": [big] * 4, "pade_order": 8}), ["body"])
    assert BUDGET.match(msg) and "4 controllers, LMIs of up to 50 states" in msg, msg


def test_the_socket_refuses_as_http_does(client):
    body = {
        "controllers": [{"preset": "pid"}] * 16,
        "grid": {"f_min_hz": 1.0, "f_max_hz": 1e4, "points": 20_000},
        "harmonics": 99,
    }
    with client.websocket_connect("/api/live") as ws:
        ws.send_json({"id": 1, "path": "analyze", "body": body})
        answer = ws.receive_json()
    http = client.post("/api/analyze", json=body)
    assert answer == {"id": 1, "status": 422, "detail": http.json()["detail"]}
    assert http.json()["detail"][0]["loc"] == ["body"] and BUDGET.match(answer["detail"][0]["msg"])


@pytest.mark.parametrize("route", ["/api/table", "/api/design/cglp"])
def test_bounded_routes_are_admitted(client, route):
    body = {"duration_s": 2.0} if route == "/api/table" else {"target_lead_deg": 20.0}
    assert client.post(route, json=body).status_code == 200
    assert cost.fixed("x").work_s < cost.WORK_BUDGET_S
