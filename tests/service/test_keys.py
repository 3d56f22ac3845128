"""API keys and scopes, map owners, cross-site requests, rate limits and per-key
admission, through the app in process (one app with keys for the module)."""

from __future__ import annotations

import asyncio
import os
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import httpx
import numpy as np
import pytest
from fastapi.routing import APIRoute, iter_route_contexts
from service_helpers import InProcess, assert_problem, make_settings

from gridpilot.plugins.grid import Grid
from gridpilot.service.app import create_app
from gridpilot.service.auth import plan_access, write_access
from gridpilot.service.cli.serve import exposure_problem
from gridpilot.service.keys import KeyRing, KeyScope, key_id

ADMIN, WRITER, OTHER, READER = "adm1n-k3y", "wr1te-k3y", "wr1te-tw0", "re4d-k3y"
KEYS = f"{ADMIN}:admin,{WRITER}:write,{OTHER}:write,{READER}:read"
ROWS = ["....", ".##.", "...."]
PLAN = {"grid": {"rows": ROWS}, "start": {"x": 0, "y": 0}, "goal": {"x": 3, "y": 2}}


def bearer(key: str) -> dict[str, str]:
    return {"Authorization": f"Bearer {key}"}


def random_rows(seed: int) -> list[str]:
    return Grid(np.random.default_rng(seed).random((6, 7)) < 0.3).to_rows()


@pytest.fixture(scope="module")
def keyed(tmp_path_factory: pytest.TempPathFactory) -> Iterator[InProcess]:
    settings = make_settings(
        tmp_path_factory.mktemp("keys"),
        api_keys=KEYS,
        allowed_origins=("https://app.example",),
        max_maps_per_key=3,
        warm=False,
    )
    client = InProcess(create_app(settings))
    yield client
    client.close()


def test_key_ring_parses_scopes_and_files(tmp_path: Path) -> None:
    keys_file = tmp_path / "keys"
    keys_file.write_text("# operators\nfile-key:admin\n\nother:read, third:write\n")
    ring = KeyRing.load("env-key:write", keys_file)
    assert len(ring) == 4
    assert ring.scope_of("env-key") is KeyScope.WRITE
    assert ring.scope_of("file-key") is KeyScope.ADMIN
    assert ring.scope_of("third") is KeyScope.WRITE
    assert ring.scope_of("env-ke") is None and ring.scope_of("") is None
    assert key_id("env-key") != key_id("file-key") and "env-key" not in key_id("env-key")
    with pytest.raises(ValueError, match="scope 'root'"):
        KeyRing.parse("k:root")
    with pytest.raises(ValueError, match="not KEY:scope"):
        KeyRing.parse("just-a-key")


def _unsafe_routes(client: InProcess) -> list[tuple[str, str, bool]]:
    """(method, path with dummy ids, is a planning route) of every state-changing route."""
    out = []
    for context in iter_route_contexts(client.app.routes):
        route = context.original_route
        if not isinstance(route, APIRoute):
            continue
        full_path = str(context.path)
        calls = {d.call for d in route.dependant.dependencies}
        for method in sorted(route.methods & {"POST", "PUT", "PATCH", "DELETE"}):
            path = re.sub(r"\{[^}]*id\}", "1", full_path)
            path = re.sub(r"\{[^}]*\}", "x", path)
            planning = plan_access in calls
            assert planning or write_access in calls, f"{method} {route.path} takes no key"
            out.append((method, path, planning))
    return out


def test_every_write_route_refuses_a_missing_or_wrong_key(keyed: InProcess) -> None:
    writes = [(m, p) for m, p, planning in _unsafe_routes(keyed) if not planning]
    assert ("POST", "/v1/maps") in writes and ("DELETE", "/v1/maps/1") in writes
    assert ("POST", "/v1/calibrations/1/activate") in writes
    for method, path in writes:
        missing = keyed.request(method, path, json={})
        assert_problem(missing, 401, "missing_api_key")
        assert missing.headers["www-authenticate"].startswith("Bearer")
        assert_problem(keyed.request(method, path, json={}, headers=bearer("nope")), 401,
                       "invalid_api_key")  # fmt: skip
        assert_problem(keyed.request(method, path, json={}, headers=bearer(READER)), 403,
                       "insufficient_scope")  # fmt: skip
        basic = {"Authorization": f"Basic {WRITER}"}
        assert_problem(keyed.request(method, path, json={}, headers=basic), 401,
                       "invalid_api_key")  # fmt: skip


def test_planning_and_reads_are_open_by_default(keyed: InProcess) -> None:
    assert keyed.post("/v1/plan", json={**PLAN, "planner": "astar"}).status_code == 200
    assert keyed.get("/v1/maps").status_code == 200
    assert keyed.get("/v1/planners").status_code == 200
    # A wrong key is refused even where no key is needed: it is a client bug.
    assert_problem(keyed.get("/v1/maps", headers=bearer("nope")), 401, "invalid_api_key")


def test_closed_planning_and_reads_need_a_read_key(tmp_path: Path) -> None:
    settings = make_settings(
        tmp_path, api_keys=KEYS, open_planning=False, open_reads=False, warm=False
    )
    client = InProcess(create_app(settings))
    try:
        for method, path, body in (("POST", "/v1/plan", {**PLAN, "planner": "astar"}),
                                   ("POST", "/v1/select", {**PLAN, "planner": "astar"}),
                                   ("GET", "/v1/maps", None), ("GET", "/v1/planners", None),
                                   ("GET", "/v1/calibrations", None),
                                   ("GET", "/v1/benchmarks/sweeps", None)):  # fmt: skip
            assert_problem(client.request(method, path, json=body), 401, "missing_api_key")
            ok = client.request(method, path, json=body, headers=bearer(READER))
            assert ok.status_code == 200, (path, ok.text)
        assert client.get("/healthz").status_code == 200
        assert client.get("/readyz").status_code == 200
    finally:
        client.close()


def test_owner_and_admin_rules(keyed: InProcess) -> None:
    rows = random_rows(1)
    stored = keyed.post("/v1/maps", json={"rows": rows}, headers=bearer(WRITER))
    assert stored.status_code == 201, stored.text
    map_id = stored.json()["id"]
    # Another key storing the same content gets the same map but does not own it.
    again = keyed.post("/v1/maps", json={"rows": rows}, headers=bearer(OTHER))
    assert again.status_code == 200 and again.json()["id"] == map_id
    assert_problem(keyed.delete(f"/v1/maps/{map_id}", headers=bearer(OTHER)), 403, "not_owner")
    assert_problem(
        keyed.delete(f"/v1/maps/{map_id}", headers=bearer(READER)), 403, "insufficient_scope"
    )
    assert keyed.delete(f"/v1/maps/{map_id}", headers=bearer(WRITER)).status_code == 204
    assert_problem(keyed.get(f"/v1/maps/{map_id}"), 404, "map_not_found")
    # Stored again, by the other key this time; the admin deletes anyone's map.
    assert keyed.post("/v1/maps", json={"rows": rows}, headers=bearer(OTHER)).status_code == 201
    assert_problem(keyed.delete(f"/v1/maps/{map_id}", headers=bearer(WRITER)), 403, "not_owner")
    assert keyed.delete(f"/v1/maps/{map_id}", headers=bearer(ADMIN)).status_code == 204


def test_map_quota_per_key(keyed: InProcess) -> None:
    made = []
    for seed in range(10, 13):  # the module's app allows 3 maps a key
        reply = keyed.post("/v1/maps", json={"rows": random_rows(seed)}, headers=bearer(OTHER))
        assert reply.status_code == 201, reply.text
        made.append(reply.json()["id"])
    over = keyed.post("/v1/maps", json={"rows": random_rows(13)}, headers=bearer(OTHER))
    assert "quota" in assert_problem(over, 403, "quota_exceeded")["detail"]
    # Storing content it already owns costs nothing; other keys have their own quota.
    same = keyed.post("/v1/maps", json={"rows": random_rows(12)}, headers=bearer(OTHER))
    assert same.status_code == 200
    assert keyed.post(
        "/v1/maps", json={"rows": random_rows(13)}, headers=bearer(WRITER)
    ).status_code == 201  # fmt: skip
    assert keyed.delete(f"/v1/maps/{made[0]}", headers=bearer(OTHER)).status_code == 204
    freed = keyed.post("/v1/maps", json={"rows": random_rows(14)}, headers=bearer(OTHER))
    assert freed.status_code == 201


def test_cross_site_state_changes_are_refused(keyed: InProcess) -> None:
    evil = {"Origin": "https://evil.example", **bearer(ADMIN)}
    upload = keyed.post(
        "/v1/maps", files={"file": ("m.txt", "\n".join(random_rows(20)))}, headers=evil
    )
    assert_problem(upload, 403, "cross_origin")
    activate = keyed.post("/v1/calibrations/1/activate", headers=evil)
    assert_problem(activate, 403, "cross_origin")
    plain = keyed.post(
        "/v1/maps",
        content="\n".join(random_rows(20)),
        headers={"Content-Type": "text/plain", **bearer(ADMIN)},
    )
    assert_problem(plain, 415, "unsupported_media_type")
    # The server's own origin and the configured ones may; reads from anywhere may.
    for origin in ("http://testserver", "https://app.example"):
        ok = keyed.post(
            "/v1/maps",
            json={"rows": random_rows(21)},
            headers={"Origin": origin, **bearer(ADMIN)},
        )
        assert ok.status_code in (200, 201), ok.text
    assert keyed.get("/v1/maps", headers={"Origin": "https://evil.example"}).status_code == 200
    # CORS is off by default: a preflight gets no grant.
    preflight = keyed.request(
        "OPTIONS",
        "/v1/maps",
        headers={"Origin": "https://app.example", "Access-Control-Request-Method": "POST"},
    )
    assert "access-control-allow-origin" not in preflight.headers


def test_cors_when_configured(tmp_path: Path) -> None:
    settings = make_settings(
        tmp_path, allowed_origins=("https://app.example",), cors=True, warm=False
    )
    client = InProcess(create_app(settings))
    try:
        preflight = client.request(
            "OPTIONS",
            "/v1/maps",
            headers={"Origin": "https://app.example", "Access-Control-Request-Method": "POST"},
        )
        assert preflight.status_code == 200
        assert preflight.headers["access-control-allow-origin"] == "https://app.example"
        other = client.request(
            "OPTIONS",
            "/v1/maps",
            headers={"Origin": "https://evil.example", "Access-Control-Request-Method": "POST"},
        )
        assert "access-control-allow-origin" not in other.headers
    finally:
        client.close()


def test_rate_limits_per_key_and_address(tmp_path: Path) -> None:
    settings = make_settings(
        tmp_path,
        api_keys=KEYS,
        rate_limit_key="3/minute",
        rate_limit_address="5/minute",
        warm=False,
    )
    client = InProcess(create_app(settings))
    try:
        codes = [client.get("/v1/planners", headers=bearer(READER)).status_code for _ in range(4)]
        assert codes == [200, 200, 200, 429]
        limited = client.get("/v1/planners", headers=bearer(READER))
        body = assert_problem(limited, 429, "rate_limited")
        assert "key" in body["detail"] and int(limited.headers["retry-after"]) >= 1
        # Another key from the same address has its own key window but shares the
        # address's (refused requests do not count): 3 + 2 fill the address's 5.
        assert client.get("/v1/planners", headers=bearer(WRITER)).status_code == 200
        assert client.get("/v1/planners", headers=bearer(OTHER)).status_code == 200
        by_address = client.get("/v1/planners", headers=bearer(OTHER))
        assert "address" in assert_problem(by_address, 429, "rate_limited")["detail"]
        assert client.get("/healthz").status_code == 200  # probes are never limited
    finally:
        client.close()


def test_admission_bounds_one_keys_concurrent_plans(tmp_path: Path) -> None:
    settings = make_settings(
        tmp_path,
        api_keys=KEYS,
        workers=2,
        max_plans_per_key=1,
        admission_wait_ms=300,
        extra_planners=("stalling_planner:StallingPlanner",),
        warm=False,
    )
    client = InProcess(create_app(settings))
    stall = {**PLAN, "planner": "stalling", "params": {"stall_s": 1.5}, "measure_memory": False}

    async def burst() -> list[httpx.Response]:
        transport = httpx.ASGITransport(app=client.app)
        async with httpx.AsyncClient(transport=transport, base_url="http://testserver") as http:
            first = asyncio.ensure_future(
                http.post("/v1/plan", json=stall, headers=bearer(WRITER))
            )
            await asyncio.sleep(0.2)
            second = http.post("/v1/plan", json=stall, headers=bearer(WRITER))
            quick = http.post("/v1/plan", json={**PLAN, "planner": "astar"}, headers=bearer(OTHER))
            return list(await asyncio.gather(first, second, quick))

    try:
        first, second, quick = client._run(burst())
        assert first.status_code == 200, first.text
        body = assert_problem(second, 429, "too_many_plans")
        assert "1 plan(s) at once" in body["detail"] and second.headers["retry-after"]
        assert quick.status_code == 200 and quick.json()["status"] == "found"
    finally:
        client.close()


@pytest.mark.parametrize(
    ("host", "keys", "insecure", "refused"),
    [
        ("127.0.0.1", 0, False, False),
        ("localhost", 0, False, False),
        ("::1", 0, False, False),
        ("0.0.0.0", 0, False, True),
        ("192.168.1.5", 0, False, True),
        ("example.org", 0, False, True),
        ("0.0.0.0", 1, False, False),
        ("0.0.0.0", 0, True, False),
    ],
)
def test_serve_binds_loopback_only_without_keys(
    host: str, keys: int, insecure: bool, refused: bool
) -> None:
    problem = exposure_problem(host, keys=keys, insecure=insecure)
    assert (problem is not None) == refused
    if problem is not None:
        assert "GRIDPILOT_API_KEYS" in problem and "--insecure" in problem


def test_serve_refuses_a_public_host_without_keys(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if not k.startswith("GRIDPILOT_")}
    done = subprocess.run(
        [sys.executable, "-m", "gridpilot.service.cli", "serve", "--host", "0.0.0.0"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2
    assert "refusing to listen on 0.0.0.0" in done.stderr and "Traceback" not in done.stderr


def test_a_draining_app_refuses_new_requests(tmp_path: Path) -> None:
    client = InProcess(create_app(make_settings(tmp_path, warm=False)))
    try:
        client.app.state.drain.start()
        refused = client.get("/v1/planners")
        assert_problem(refused, 503, "shutting_down")
        assert refused.headers["connection"] == "close" and refused.headers["retry-after"]
    finally:
        client.close()
