"""AnalyzeRequest.include: only the listed fields of each result are answered (and computed); absent: all of them."""

import typing

import numpy as np
import pytest

from resetlab.api.schemas import AnalyzeRequest
from resetlab.api.schemas.requests import AnalyzeField
from resetlab.api.schemas.responses import AnalyzeResult
from resetlab.core.analysis import analyze
from resetlab.core.presets import preset

BODY = {"controllers": [{"preset": "cglp_pi2d"}, {"preset": "pid"}], "freq_hz": [3.0, 40.0, 150.0, 900.0]}
ALL = set(typing.get_args(AnalyzeField))


def test_the_names_are_the_fields_of_a_result():
    assert set(AnalyzeResult.model_fields) - {"id", "name"} == ALL


def test_without_include_every_field_is_answered(client):
    full = client.post("/api/analyze", json=BODY).json()["results"]
    assert all(set(r) == ALL | {"id", "name"} for r in full)
    same = client.post("/api/analyze", json=BODY | {"include": sorted(ALL)}).json()["results"]
    assert same == full


@pytest.mark.parametrize(
    "include",
    [
        ["loop"],
        ["df", "hosidf", "margins"],
        ["gain_scale", "undefined_points"],
        ["closed_loop"],
        ["closed_loop_disturbance", "loop_phase_deg", "sensitivity", "harmonic_loops"],
        [],
    ],
)
def test_only_the_included_fields_are_answered_with_the_same_values(client, include):
    full = client.post("/api/analyze", json=BODY).json()["results"]
    part = client.post("/api/analyze", json=BODY | {"include": include}).json()["results"]
    for f, p in zip(full, part, strict=True):
        assert set(p) == set(include) | {"id", "name"}
        assert p == {k: f[k] for k in p}


def test_the_flags_still_apply(client):
    body = BODY | {"include": ["margins", "closed_loop", "loop"], "margins": False, "closed_loop": False}
    for r in client.post("/api/analyze", json=body).json()["results"]:
        assert set(r) == {"id", "name", "margins", "loop"} and r["margins"] is None


def test_the_cache_tells_includes_apart(client):
    body = {"controllers": [{"preset": "c_lpf"}], "freq_hz": [5.0, 50.0]}
    a = client.post("/api/analyze", json=body | {"include": ["df"]}).json()["results"][0]
    b = client.post("/api/analyze", json=body | {"include": ["loop"]}).json()["results"][0]
    c = client.post("/api/analyze", json=body).json()["results"][0]
    assert set(a) == {"id", "name", "df"} and set(b) == {"id", "name", "loop"}
    assert a["df"] == c["df"] and b["loop"] == c["loop"]


@pytest.mark.parametrize(
    "include,loc,msg",
    [
        (["loop", "bode"], ["body", "include", 1], "'gain_scale'"),  # the message lists the names
        (["margins", 3], ["body", "include", 1], "'closed_loop_disturbance'"),
        ("loop", ["body", "include"], "list"),
    ],
)
def test_unknown_names_are_refused_naming_the_field(client, assert_refused, include, loc, msg):
    assert_refused(client.post("/api/analyze", json=BODY | {"include": include}), loc, msg)


def test_the_request_model_keeps_the_names():
    req = AnalyzeRequest.model_validate(BODY | {"include": ["loop", "margins"]})
    assert req.include == ["loop", "margins"]
    assert AnalyzeRequest.model_validate(BODY).include is None


def test_the_core_computes_only_the_parts_asked_for(stage):
    f = np.array([3.0, 40.0, 150.0])
    full = analyze(preset("cglp_pi2d"), stage, f, 9, True, True)
    a = analyze(preset("cglp_pi2d"), stage, f, 9, False, True, parts=["df"], targets=["disturbance"])
    assert a.loop is None and a.sensitivity is None and a.hosidf is None and a.harmonic_loops is None
    assert a.loop_phase_deg is None and a.margins is None and set(a.closed_loop) == {"disturbance"}
    assert a.df is not None and full.df is not None
    np.testing.assert_array_equal(a.df, full.df)
    np.testing.assert_array_equal(a.closed_loop["disturbance"].e1, full.closed_loop["disturbance"].e1)
    b = analyze(preset("cglp_pi2d"), stage, f, 9, True, False, parts=[])
    assert b.df is None and b.closed_loop == {} and b.margins is not None
    assert b.margins.crossovers == full.margins.crossovers if full.margins else False
