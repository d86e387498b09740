"""Preset parameters are checked against the parameter table before any call: a name that collides with a
function's own argument, or a value of the wrong kind, is a 422 naming the parameter (never a 500)."""

import pytest

F = [10.0, 100.0]


def _loc_and_msg(r):
    assert r.status_code == 422, r.text
    (issue,) = r.json()["detail"]
    return issue["loc"], issue["msg"]


@pytest.mark.parametrize("name", ["preset_id", "params", "self"])
@pytest.mark.parametrize("path", ["/api/analyze", "/api/simulate"])
def test_a_colliding_name_in_a_controller_is_an_unknown_parameter(client, path, name):
    body = {"controllers": [{"preset": "pid", "params": {name: 1}}]} | ({"freq_hz": F} if "analyze" in path else {})
    loc, msg = _loc_and_msg(client.post(path, json=body))
    assert loc == ["body", "controllers", 0, "params", name] and f"unknown parameter {name!r}" in msg


@pytest.mark.parametrize(
    ("path", "name"),
    [("/api/table", n) for n in ("duration_s", "quantization_um", "plant")]
    + [("/api/design/cglp", n) for n in ("plant", "solve_for", "target_lead_deg")],
)
def test_a_colliding_name_in_a_whole_table_request_is_refused_before_any_call(client, path, name):
    body = (
        {"params": {name: 1}, "duration_s": 1.0}
        if path == "/api/table"
        else {"params": {name: 1}, "target_lead_deg": 20}
    )
    loc, msg = _loc_and_msg(client.post(path, json=body))
    assert loc == ["body", "params", name] and "unknown parameter" in msg


def test_a_colliding_name_in_the_export_query(client):
    loc, msg = _loc_and_msg(client.get("/api/export/cglp_pi2d/ctl.h?preset_id=1"))
    assert loc == ["query", "preset_id"] and "unknown parameter" in msg


@pytest.mark.parametrize(
    ("name", "value", "says"),
    [
        ("w_r_rad_s", True, "must be a number"),
        ("w_r_rad_s", "10", "must be a number"),
        ("gamma", False, "must be a number"),
        ("normalize", "maybe", "must be true or false"),
        ("normalize", 1, "must be true or false"),
        ("bandpass_realisation", 3, "must be one of"),
    ],
)
def test_a_value_of_the_wrong_kind_is_refused(client, name, value, says):
    body = {"controllers": [{"preset": "c_ibhpf", "params": {name: value}}], "freq_hz": F}
    loc, msg = _loc_and_msg(client.post("/api/analyze", json=body))
    assert loc[-1] == name and says in msg


def test_a_hostile_controller_name_is_exported_as_comment_text(client):
    name = 'PID */\nint evil(void){return system("id");}\n/*'
    r = client.post("/api/export", json={"controller": {"preset": "pid", "name": name}, "name": "ctl"})
    assert r.status_code == 200, r.text
    header = r.json()["files"]["ctl.h"]
    first_comment = header[: header.index("*/")]
    assert "int evil" in first_comment  # the name stays inside the file's first comment


@pytest.mark.parametrize("path", ["/api/analyze", "/api/closed_loop_check"])
@pytest.mark.parametrize("freq_hz", [[150.0, 5.0], [5.0, 5.0, 20.0]])
def test_frequencies_are_sorted_and_unique_or_refused(client, path, freq_hz):
    loc, msg = _loc_and_msg(client.post(path, json={"controllers": [{"preset": "pid"}], "freq_hz": freq_hz}))
    assert loc == ["body", "freq_hz"] and "strictly increasing" in msg


@pytest.mark.parametrize(
    ("body", "loc"),
    [
        ({"freq_hz": ["10"]}, ["body", "freq_hz", 0]),
        ({"freq_hz": [True]}, ["body", "freq_hz", 0]),
        ({"freq_hz": [10.0], "harmonics": "9"}, ["body", "harmonics"]),
        ({"freq_hz": [10.0], "margins": "yes"}, ["body", "margins"]),
        (
            {"freq_hz": [10.0], "controllers": [{"preset": "pid", "normalize": "maybe"}]},
            ["body", "controllers", 0, "normalize"],
        ),
    ],
)
def test_numbers_and_booleans_are_not_coerced(client, body, loc):
    got, _ = _loc_and_msg(client.post("/api/analyze", json={"controllers": [{"preset": "pid"}]} | body))
    assert got == loc


def test_a_block_diagram_is_limited_in_total_states_like_ss(client):
    leaf = {"tf": {"num": [1], "den": [1, 1]}}
    body = {"controllers": [{"blocks": {"series": [{"series": [leaf] * 24}] * 16, "reset": 0}}], "freq_hz": [1.0]}
    loc, msg = _loc_and_msg(client.post("/api/analyze", json=body))  # 384 states: refused before compiling
    assert loc == ["body", "controllers", 0, "blocks"] and "384 states, more than 40" in msg


@pytest.mark.parametrize(
    ("body", "loc"),
    [
        ({"params": {"w_r_rad_s": -5.0}}, ["body", "params", "w_r_rad_s"]),
        ({"params": {"preset_id": 1.0}}, ["body", "params", "preset_id"]),
        ({"plant": {"kind": "frd", "freq_hz": [1, 2], "re": [1, 1], "im": [0, 0]}}, ["body", "plant"]),
    ],
)
def test_bad_tune_requests_are_refused_before_a_job_starts(client, body, loc):
    r = client.post("/api/tune", json=body)
    got, _ = _loc_and_msg(r)
    assert got == loc
