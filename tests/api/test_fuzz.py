"""Property fuzzing of the OpenAPI contract with schemathesis (bounded, seeded): no input produces a 5xx."""

import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis.checks import not_a_server_error

from resetlab.api import create_app

# tuning jobs the fuzzer starts stop after 2 s instead of running on behind the rest of the suite
schema = schemathesis.openapi.from_asgi("/openapi.json", create_app(static_dir=None, tune_seconds=2.0))
SLOW = ("/api/table", "/api/tune", "/api/closed_loop_check")
FAST = schema.exclude(path=list(SLOW))
SLOW_OPS = schema.include(path=list(SLOW))
SETTINGS = dict(deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))


@FAST.parametrize()
@settings(max_examples=60, **SETTINGS)
def test_no_server_errors(case):
    case.call_and_validate(checks=[not_a_server_error])


@SLOW_OPS.parametrize()
@settings(max_examples=5, **SETTINGS)  # each example simulates for seconds (table: 48 runs of up to 120 s)
def test_slow_operations_no_server_errors(case):
    case.call_and_validate(checks=[not_a_server_error])
