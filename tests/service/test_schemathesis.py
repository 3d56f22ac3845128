"""A schemathesis run over every operation of the API: at least 2,000 generated
cases (positive and negative), then stateful scenarios along the links schemathesis
infers between operations (upload a map, read it, plan on it, delete it, ...).

Every response is checked by schemathesis's checks: no server error; status codes,
content types, headers and bodies as the OpenAPI document declares them; schema-
violating requests rejected. One check is left out: ``positive_data_acceptance``
fails any schema-valid request answered 4xx, but some rules cannot be put in a JSON
schema (an unknown planner name, text rows that are not a grid, a filter expression
that does not parse, a sweep that does not exist); those answers are declared 4xx
problem documents and are checked as such.

Marked slow; CI runs it. The app has its own database and no rate limits, so that
what is measured is the contract, not the limiter."""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator
from typing import Any

import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis.checks import positive_data_acceptance
from service_helpers import InProcess, make_settings

from gridpilot.benchmarks.db.base import Base
from gridpilot.service.app import create_app
from gridpilot.service.sessions import InProcessSessionStore
from gridpilot.service.state import MapCache

#: Cases per operation: with about 20 operations this is well over 2,000 (operations
#: without parameters have fewer distinct cases; the count test checks the total).
EXAMPLES = 150
EXCLUDED = [positive_data_acceptance]
CASES: Counter[str] = Counter()

schema = schemathesis.pytest.from_fixture("full_schema")


def _service(tmp: Any) -> InProcess:
    return InProcess(
        create_app(
            make_settings(
                tmp,
                workers=2,
                max_time_limit_ms=2_000,
                default_time_limit_ms=1_000,
                max_cells=250_000,
                rate_limit_key="",
                rate_limit_address="",
                # Warm: a cold kernel's first compile would overrun the short limits.
            )
        )
    )


@pytest.fixture(scope="module")
def full_schema(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    own = _service(tmp_path_factory.mktemp("schemathesis-full"))
    yield schemathesis.openapi.from_asgi("/openapi.json", own.app)
    own.close()


@pytest.mark.slow
@schema.parametrize()
@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck))
@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # starlette's test client under it
def test_every_operation_conforms(case: Any) -> None:
    CASES[f"{case.method} {case.path}"] += 1
    case.call_and_validate(excluded_checks=EXCLUDED)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_at_least_2000_cases_over_every_operation(full_schema: Any) -> None:
    operations = {f"{op.method.upper()} {op.path}" for op in _operations(full_schema)}
    # CASES also counts the negative phase's unsupported methods (DELETE /healthz, ...).
    assert operations and operations <= set(CASES), operations - set(CASES)
    assert sum(CASES.values()) >= 2000, CASES


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_stateful_scenarios_along_inferred_links(stateful_app: InProcess) -> None:
    loaded = schemathesis.openapi.from_asgi("/openapi.json", stateful_app.app)

    class Scenarios(loaded.as_state_machine()):  # type: ignore[misc]
        def setup(self) -> None:
            # Every scenario starts from an empty service: hypothesis replays the
            # same choices expecting the same steps, and which links can be followed
            # depends on earlier replies (a map stored by the last scenario makes the
            # same upload a 200 instead of a 201, and lists differ).
            _empty(stateful_app)

        def validate_response(self, response: Any, case: Any, **kwargs: Any) -> None:
            case.validate_response(response, excluded_checks=EXCLUDED)

    Scenarios.run(
        settings=settings(
            max_examples=40,
            stateful_step_count=8,
            deadline=None,
            suppress_health_check=list(HealthCheck),
        )
    )


@pytest.fixture(scope="module")
def stateful_app(tmp_path_factory: pytest.TempPathFactory) -> Iterator[InProcess]:
    # Its own service: the conformance cases above leave their uploads behind.
    own = _service(tmp_path_factory.mktemp("schemathesis-stateful"))
    yield own
    own.close()


def _empty(client: InProcess) -> None:
    """Every stored row, the map cache and the replanning sessions gone."""
    state = client.app.state.gridpilot
    with state.engine.begin() as conn:
        for table in reversed(Base.metadata.sorted_tables):
            conn.execute(table.delete())
    state.maps = MapCache(state.maps.size, fresh_s=state.maps.fresh_s)
    settings_ = state.settings
    state.replanning = InProcessSessionStore(settings_.max_sessions, settings_.session_ttl_s)


def _operations(loaded: Any) -> list[Any]:
    return [result.ok() for result in loaded.get_all_operations()]
