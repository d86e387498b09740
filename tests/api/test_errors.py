"""A refusal's location: the core's dotted field under the part of the body being computed."""

import pytest
from pydantic import ValidationError

from resetlab.api.errors import FieldError, bounds_ctx, domain, error_detail, field_loc
from resetlab.api.schemas import AnalyzeRequest, SimulateRequest
from resetlab.core.errors import InvalidFrequencyError, ResetLabError


def test_a_core_errors_field_is_its_location():
    assert field_loc(ResetLabError("x", "params.k_p")) == ("params", "k_p")
    assert field_loc(ResetLabError("x")) == () and field_loc(InvalidFrequencyError("x")) == ("freq_hz",)
    e = domain(("controllers", 2), ResetLabError("too big", "params.k_p"))
    assert e.loc == ("body", "controllers", 2, "params", "k_p") and e.msg == "too big"


def test_every_refusal_has_the_same_detail_shape():
    core = error_detail(ResetLabError("improper", "plant.num"))
    assert core == [{"loc": ["body", "plant", "num"], "msg": "improper", "type": "value_error"}]
    assert error_detail(FieldError(("query",), "numbers")) == [
        {"loc": ["query"], "msg": "numbers", "type": "value_error"}
    ]
    with pytest.raises(ValidationError) as invalid:
        AnalyzeRequest.model_validate({"controllers": [], "freq_hz": [1]})
    (issue,) = error_detail(invalid.value)
    assert issue["loc"] == ["body", "controllers"] and set(issue) == {"loc", "msg", "type", "ctx"}
    assert issue["ctx"]["min_length"] == 1


def test_a_bound_refusal_carries_the_bound_and_nothing_unserialisable():
    with pytest.raises(ValidationError) as invalid:
        SimulateRequest.model_validate(
            {"controllers": [{"preset": "pid"}], "scenario": {"kind": "sine", "freq_hz": 6e5}, "fs_hz": 50.0}
        )
    by_loc = {tuple(issue["loc"]): issue for issue in error_detail(invalid.value)}
    assert by_loc[("body", "scenario", "freq_hz")]["ctx"] == {"le": 500000.0}
    assert by_loc[("body", "scenario", "freq_hz")]["type"] == "less_than_equal"
    assert by_loc[("body", "fs_hz")]["ctx"] == {"ge": 100.0}
    assert bounds_ctx({"error": ValueError("x"), "le": float("inf"), "flag": True, "pattern": "^a$"}) == {
        "pattern": "^a$"
    }


def test_the_422_of_a_route_names_the_bound(client):
    r = client.post(
        "/api/simulate",
        json={"controllers": [{"preset": "pid"}], "scenario": {"kind": "sine", "freq_hz": 6e5}},
    )
    assert r.status_code == 422
    (issue,) = r.json()["detail"]
    assert issue["loc"] == ["body", "scenario", "freq_hz"] and issue["ctx"] == {"le": 500000.0}
