"""Property fuzzing of the OpenAPI contract with schemathesis (bounded, seeded): no input produces a 5xx, and every
answer has a documented status, content type and the declared schema."""

import time
from typing import Any

import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis.checks import (
    content_type_conformance,
    not_a_server_error,
    response_schema_conformance,
    status_code_conformance,
)

from resetlab.api import create_app

# tuning and sweep jobs the fuzzer starts stop after 2 s instead of running on behind the rest of the suite
APP = create_app(static_dir=None, tune_seconds=2.0, sweep_seconds=2.0)
schema = schemathesis.openapi.from_asgi("/openapi.json", APP)
SLOW = ("/api/table", "/api/tune", "/api/closed_loop_check", "/api/sweep")
FAST = schema.exclude(path=list(SLOW))
SLOW_OPS = schema.include(path=list(SLOW))
SETTINGS: dict[str, Any] = dict(deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))


@pytest.fixture(scope="module", autouse=True)
def _tuning_stopped():
    """Wait for the fuzzer's tuning jobs to stop: a job thread still running at exit can abort the interpreter."""
    yield
    jobs, deadline = APP.state.jobs, time.monotonic() + 60
    while time.monotonic() < deadline and any(j["status"] == "running" for j in list(jobs.jobs.values())):
        time.sleep(0.1)
    sweeps = APP.state.sweeps
    while time.monotonic() < deadline and any(j["status"] == "running" for j in list(sweeps.jobs.values())):
        time.sleep(0.1)


CHECKS = [not_a_server_error, status_code_conformance, content_type_conformance, response_schema_conformance]


@FAST.parametrize()
@settings(max_examples=60, **SETTINGS)
def test_no_server_errors(case):
    case.call_and_validate(checks=CHECKS)


@SLOW_OPS.parametrize()
@settings(max_examples=5, **SETTINGS)  # each example simulates for seconds (table: 48 runs of up to 120 s)
def test_slow_operations_no_server_errors(case):
    case.call_and_validate(checks=CHECKS)
