"""A refusal's location: the core's dotted field under the part of the body being computed."""

import pytest
from pydantic import ValidationError

from resetlab.api.errors import FieldError, domain, error_detail, field_loc
from resetlab.api.schemas import AnalyzeRequest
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
    assert issue["loc"] == ["body", "controllers"] and set(issue) == {"loc", "msg", "type"}
