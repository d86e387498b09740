"""Shared fixtures of the API tests: a client whose every answer is checked against /openapi.json."""

from collections.abc import Callable

import httpx
import pytest
import schemathesis
from fastapi import FastAPI
from fastapi.testclient import TestClient

from resetlab.api import create_app

SCHEMA = schemathesis.openapi.from_dict(create_app(static_dir=None).openapi())


def conforms(response: httpx.Response) -> None:
    """Raise unless ``response`` has a documented status and matches the schema documented for it."""
    operation = SCHEMA.find_operation_by_path(response.request.method, response.request.url.path)
    if operation is None:  # the socket, the static files
        return
    response.read()
    assert operation.responses.find_by_status_code(response.status_code) is not None, (
        f"{response.request.method} {response.request.url.path}: undocumented status {response.status_code}"
    )
    operation.validate_response(response)


def conforming_client(app: FastAPI) -> TestClient:
    client = TestClient(app)
    client.event_hooks["response"] = [conforms]
    return client


@pytest.fixture(scope="module")
def client() -> TestClient:
    return conforming_client(create_app())


@pytest.fixture
def new_client() -> Callable[..., TestClient]:
    """A client of a fresh app (fresh caches, its own options): ``new_client(static_dir=None, ...)``."""
    return lambda **options: conforming_client(create_app(**options))


def _assert_refused(r: httpx.Response, loc: list[str | int], msg: str = "") -> None:
    """A 422 whose first issue is at ``loc`` (a prefix of its path) and says ``msg``."""
    assert r.status_code == 422, r.text
    d = r.json()["detail"][0]
    assert d["loc"][: len(loc)] == loc and msg in d["msg"], d


@pytest.fixture
def assert_refused() -> Callable[..., None]:
    return _assert_refused
