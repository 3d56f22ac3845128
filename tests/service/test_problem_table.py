"""Every HTTP error comes from the one problem table (service/problems.py): each
error class has its own row, every route's declared error responses are problem+json
with codes from the table, and no reply carries a traceback or a path of the server."""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from crashing_planner import SECRET
from service_helpers import InProcess, assert_problem, make_settings

import gridpilot.benchmarks.runner
import gridpilot.service.app
from gridpilot.plugins.errors import GridpilotError
from gridpilot.service.problems import PROBLEM_MEDIA_TYPE, PROBLEMS, ROUTING_CODES
from gridpilot.service.routes.responses import _DESCRIPTIONS

pytest_plugins = ["service_fixtures"]

REPO = Path(__file__).resolve().parents[2]
assert gridpilot.service.app and gridpilot.benchmarks.runner  # every error class loaded


def _error_classes() -> list[type[GridpilotError]]:
    out: list[type[GridpilotError]] = []
    todo: list[type[GridpilotError]] = [GridpilotError]
    while todo:
        cls = todo.pop()
        if cls.__module__.startswith("gridpilot."):
            out.append(cls)
        todo.extend(cls.__subclasses__())
    return out


def test_every_gridpilot_error_class_has_its_own_row() -> None:
    classes = _error_classes()
    assert len(classes) > 20
    missing = sorted(f"{c.__module__}.{c.__qualname__}" for c in classes if c not in PROBLEMS)
    assert not missing, f"no row in service/problems.py PROBLEMS for {missing}"


def _codes_in(description: str) -> set[str]:
    return set(re.findall(r"\b[a-z]+(?:_[a-z]+)+\b|\b(?:unavailable)\b", description))


def test_every_row_is_documented_under_its_status() -> None:
    rows = [*PROBLEMS.values(), *ROUTING_CODES.items()]
    undocumented = [(s, c) for s, c in rows if c not in _codes_in(_DESCRIPTIONS.get(s, ""))]
    assert not undocumented, f"codes missing from routes/responses.py: {undocumented}"
    for status, description in _DESCRIPTIONS.items():
        known = {c for s, c in rows if s == status}
        assert _codes_in(description) <= known, (status, _codes_in(description) - known)


def test_route_error_responses_come_from_the_table(client: InProcess) -> None:
    document = client.get("/openapi.json").json()
    for path, ops in document["paths"].items():
        for method, op in ops.items():
            for status, response in op["responses"].items():
                if int(status) < 400:
                    continue
                where = f"{method.upper()} {path} {status}"
                assert int(status) in _DESCRIPTIONS, f"{where}: no row describes this status"
                content = response.get("content", {})
                assert list(content) == [PROBLEM_MEDIA_TYPE], f"{where}: {list(content)}"
                ref = content[PROBLEM_MEDIA_TYPE]["schema"]["$ref"]
                assert ref.endswith("/Problem"), f"{where}: {ref}"


@pytest.fixture(scope="module")
def crashing(tmp_path_factory: pytest.TempPathFactory) -> Iterator[InProcess]:
    settings = make_settings(
        tmp_path_factory.mktemp("crash"), extra_planners=("crashing_planner:CrashingPlanner",)
    )
    wrapper = InProcess(gridpilot.service.app.create_app(settings))
    yield wrapper
    wrapper.close()


def _no_leak(text: str) -> None:
    assert "Traceback" not in text and 'File "' not in text, text
    assert SECRET not in text and str(REPO) not in text, text


def test_a_crashing_planner_answers_planner_fault_without_traceback_or_path(
    crashing: InProcess,
) -> None:
    body = {"grid": {"rows": ["...", "..."]}, "start": {"x": 0, "y": 0}, "goal": {"x": 2, "y": 1}}
    response = crashing.post("/v1/plan", json={**body, "planner": "crashing"})
    problem = assert_problem(response, 500, "planner_fault")
    assert "RuntimeError" in problem["detail"]
    _no_leak(response.text)
    # The worker survived the exception and still plans.
    assert crashing.post("/v1/plan", json={**body, "planner": "astar"}).status_code == 200


@pytest.mark.parametrize(
    ("method", "url", "json", "status", "code"),
    [
        ("get", "/v1/benchmarks/sweeps/987654", None, 404, "sweep_not_found"),
        ("get", "/v1/benchmarks/results?where=nosuchcolumn=1", None, 422, "bad_query"),
        ("get", "/v1/benchmarks/results?metric=planner&group_by=planner", None, 422, "bad_query"),
        ("get", "/v1/calibrations/987654", None, 404, "calibration_not_found"),
        ("post", "/v1/calibrations/987654/activate", None, 404, "calibration_not_found"),
        ("post", "/v1/calibrations", {"sweeps": [987654]}, 422, "calibration_input"),
        ("get", "/v1/no/such/route", None, 404, "not_found"),
        ("put", "/v1/plan", None, 405, "method_not_allowed"),
    ],
)
def test_benchmark_calibration_and_routing_errors_have_their_codes(
    client: InProcess, method: str, url: str, json: Any, status: int, code: str
) -> None:
    response = client.request(method.upper(), url, **({"json": json} if json is not None else {}))
    assert_problem(response, status, code)
    _no_leak(response.text)
