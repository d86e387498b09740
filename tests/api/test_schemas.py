"""/openapi.json describes every answer: each route's success response and its refusals carry a schema."""

import pytest

from resetlab.api import create_app

SPEC = create_app(static_dir=None).openapi()
OPERATIONS = [(path, method, op) for path, ops in SPEC["paths"].items() for method, op in ops.items()]


def _schemas(response):
    return [c.get("schema") for c in response.get("content", {}).values()]


@pytest.mark.parametrize("path, method, op", OPERATIONS, ids=[f"{m.upper()} {p}" for p, m, _ in OPERATIONS])
def test_every_success_response_has_a_schema(path, method, op):
    success = {code: r for code, r in op["responses"].items() if code in ("200", "202")}
    assert len(success) == 1, (path, method, list(op["responses"]))
    (schemas,) = [_schemas(r) for r in success.values()]
    assert schemas and all(schemas), (path, method)
    if method == "post":
        assert all("$ref" in s for s in schemas), (path, method, schemas)


@pytest.mark.parametrize("path, method, op", OPERATIONS, ids=[f"{m.upper()} {p}" for p, m, _ in OPERATIONS])
def test_refusals_are_error_responses(path, method, op):
    refusals = {code: r for code, r in op["responses"].items() if code.startswith("4")}
    if method == "post":
        assert {"400", "413", "422"} <= set(refusals), (path, list(refusals))
    for code, r in refusals.items():
        model = "ParseErrorResponse" if code == "400" else "ErrorResponse"  # FastAPI's own 400 has a message
        assert _schemas(r) == [{"$ref": f"#/components/schemas/{model}"}], (path, method, code)


def test_post_routes_answer_200_or_202_with_a_model():
    posts = {path: op for path, method, op in OPERATIONS if method == "post"}
    assert set(posts) == {
        "/api/analyze",
        "/api/simulate",
        "/api/table",
        "/api/closed_loop_check",
        "/api/design/cglp",
        "/api/design/trigger",
        "/api/viz",
        "/api/export",
        "/api/stability",
        "/api/tune",
        "/api/sweep",
    }
    assert "202" in posts["/api/tune"]["responses"] and "200" not in posts["/api/tune"]["responses"]
    assert "202" in posts["/api/sweep"]["responses"] and "200" not in posts["/api/sweep"]["responses"]


def test_no_validation_error_model_of_fastapi_is_left():
    assert not {"HTTPValidationError", "ValidationError"} & set(SPEC["components"]["schemas"])
    assert not [name for name in SPEC["components"]["schemas"] if name.endswith(("-Input", "-Output"))]


def test_always_present_fields_are_required():
    schemas = SPEC["components"]["schemas"]
    # an analysis result has its id and name; every other field is there unless the request's include leaves it out
    assert set(schemas["AnalyzeResult"]["required"]) == {"id", "name"}
    assert schemas["AnalyzeResult"]["properties"]["closed_loop"] == {
        "$ref": "#/components/schemas/ClosedLoop",
        "description": "for a sine reference; absent if not asked (`closed_loop`, `include`)",
    }  # optional means absent, never null
    assert schemas["AnalyzeResult"]["properties"]["df"]["$ref"] == "#/components/schemas/ComplexSeries"
    margins = schemas["AnalyzeResult"]["properties"]["margins"]  # absent when not included, null when not computed
    assert margins["anyOf"] == [{"$ref": "#/components/schemas/Margins"}, {"type": "null"}]
    assert "x-may-be-null" not in margins and "default" not in margins
    assert set(schemas["SimulationResult"]["required"]) == {"id", "name", "stable", "gain_scale", "metrics", "t_s"}
    assert set(schemas["TuneStatus"]["required"]) == set(schemas["TuneStatus"]["properties"])
