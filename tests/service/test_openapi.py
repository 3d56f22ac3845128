"""The OpenAPI document: valid, every route/field/error described, and a
schemathesis run over it (in process, ASGI) that finds no server error."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from openapi_spec_validator import validate
from service_helpers import InProcess, make_settings

from gridpilot.plugins import errors as plugin_errors
from gridpilot.service.app import create_app
from gridpilot.service.problems import PROBLEMS

# Named fixture module, not a conftest.py (see service_fixtures).
pytest_plugins = ["service_fixtures"]


@pytest.fixture(scope="module")
def document(client: InProcess) -> dict[str, Any]:
    response = client.get("/openapi.json")
    assert response.status_code == 200
    doc: dict[str, Any] = response.json()
    return doc


def test_openapi_document_is_valid(document: dict[str, Any]) -> None:
    validate(document)


def test_every_route_field_and_error_is_described(document: dict[str, Any]) -> None:
    expected = {
        ("post", "/v1/plan"),
        ("post", "/v1/select"),
        ("get", "/v1/planners"),
        ("get", "/v1/planners/{name}"),
        ("post", "/v1/maps"),
        ("get", "/v1/maps"),
        ("get", "/v1/maps/{map_id}"),
        ("delete", "/v1/maps/{map_id}"),
        ("get", "/healthz"),
        ("get", "/readyz"),
        ("get", "/metrics"),
    }
    seen = {(m, p) for p, ops in document["paths"].items() for m in ops}
    assert expected <= seen
    for path, ops in document["paths"].items():
        for method, op in ops.items():
            assert op.get("summary") and op.get("description"), (method, path)
    for name, schema in document["components"]["schemas"].items():
        if name in {"HTTPValidationError", "ValidationError"}:
            continue  # FastAPI's own; our handlers answer with Problem instead
        for field, spec in schema.get("properties", {}).items():
            described = bool(spec.get("description")) or _described_ref(document, spec)
            assert described, f"{name}.{field} has no description"
    plan_errors = document["paths"]["/v1/plan"]["post"]["responses"]
    for status in ("413", "422", "503", "504"):
        assert "application/problem+json" in plan_errors[status]["content"]


def _described_ref(document: dict[str, Any], spec: dict[str, Any]) -> bool:
    # A field that is just a reference is described by the schema it points at.
    ref = spec.get("$ref")
    if ref is None:
        return False
    target = document["components"]["schemas"][ref.rsplit("/", 1)[-1]]
    return bool(target.get("description"))


def test_every_error_class_has_a_row() -> None:
    classes = [
        getattr(plugin_errors, name)
        for name in plugin_errors.__all__
        if isinstance(getattr(plugin_errors, name), type)
    ]
    assert classes
    missing = [cls.__name__ for cls in classes if cls not in PROBLEMS]
    assert not missing, f"no HTTP row for {missing}"
    codes = [code for _status, code in PROBLEMS.values()]
    assert len(codes) == len(set(codes)), "two error classes share a code"


schema = schemathesis.pytest.from_fixture("asgi_schema")


@pytest.fixture(scope="module")
def asgi_schema(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    # An app of its own: schemathesis's ASGI transport runs the app's lifespan, and
    # its shutdown would leave the shared ``client`` app without state for later tests.
    own = InProcess(create_app(make_settings(tmp_path_factory.mktemp("schemathesis"))))
    yield schemathesis.openapi.from_asgi("/openapi.json", own.app)
    own.close()


@schema.parametrize()
@settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck))
@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # starlette's test client under it
def test_no_server_errors(case: Any) -> None:
    # Sent through schemathesis's ASGI transport to the fixture's own app; the worker
    # pool serves any event loop.
    response = case.call()
    assert response.status_code < 500, (case.method, case.formatted_path, response.text)
    if response.status_code >= 400:
        assert response.headers["content-type"][0].startswith("application/problem+json")
