"""What a small plan request costs the app beyond its floor route, in process (a script
that prints a table, not a test).

``python -m gridpilot.service.loadbench`` measures the same two routes over HTTP,
where the server's HTTP layer and the load client add the same cost to both and the
machine's drift moves the ratio by a tenth from run to run. Here the app is called
as an ASGI callable (no sockets, no HTTP parsing), after its lifespan started, every
planner compiled and the spare workers settled, in alternating rounds of the floor
(``POST /v1/floor``) and a 1x4 A* plan (``POST /v1/plan``): what is left is the
plan route's own work, the figure to change when working on the 1x4 target.

Run: ``python scripts/measure_request_overhead.py [--requests 1000] [--rounds 7]``.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import statistics
import time
from typing import Any

_PLAN = {
    "grid": {"rows": ["...."]},
    "start": {"x": 0, "y": 0},
    "goal": {"x": 3, "y": 0},
    "planner": "astar",
}
_TINY = json.dumps(_PLAN).encode()


async def _call(app: Any, path: str, body: bytes) -> int:
    scope = {
        "type": "http", "asgi": {"version": "3.0"}, "http_version": "1.1", "method": "POST",
        "scheme": "http", "path": path, "raw_path": path.encode(), "query_string": b"",
        "root_path": "", "client": ("127.0.0.1", 50000), "server": ("127.0.0.1", 80),
        "headers": [(b"host", b"localhost"), (b"content-type", b"application/json"),
                    (b"content-length", str(len(body)).encode())],
    }  # fmt: skip
    sent = False
    status = 0

    async def receive() -> dict[str, Any]:
        nonlocal sent
        if not sent:
            sent = True
            return {"type": "http.request", "body": body, "more_body": False}
        await asyncio.sleep(3600)  # the client never disconnects
        return {"type": "http.disconnect"}

    async def send(message: dict[str, Any]) -> None:
        nonlocal status
        if message["type"] == "http.response.start":
            status = int(message["status"])

    await app(scope, receive, send)
    return status


async def _median_us(app: Any, path: str, n: int) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter_ns()
        await _call(app, path, _TINY)
        times.append(time.perf_counter_ns() - t0)
    return statistics.median(times) / 1e3


async def _run(requests: int, rounds: int, settle_s: float) -> None:
    from gridpilot.service.app import create_app

    app = create_app()
    async with app.router.lifespan_context(app):
        state = app.state.gridpilot
        while await _call(app, "/v1/plan", _TINY) != 200 or state.warmup.pending:
            await asyncio.sleep(0.5)
        await asyncio.sleep(settle_s)  # the spare workers start and warm up meanwhile
        for path in ("/v1/floor", "/v1/plan"):
            await _median_us(app, path, requests // 3)
        floor: list[float] = []
        plan: list[float] = []
        for i in range(rounds):
            order = [(floor, "/v1/floor"), (plan, "/v1/plan")]
            for out, path in order if i % 2 == 0 else order[::-1]:
                out.append(await _median_us(app, path, requests))
    print(f"{'round':>5} {'floor us':>9} {'plan us':>9} {'plan - floor':>13}")
    for i, (f, p) in enumerate(zip(floor, plan, strict=True), 1):
        print(f"{i:5d} {f:9.1f} {p:9.1f} {p - f:13.1f}")
    f, p = statistics.median(floor), statistics.median(plan)
    print(f"median: floor {f:.1f} us, 1x4 plan {p:.1f} us, plan - floor {p - f:.1f} us")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--requests", type=int, default=1000, help="requests per round")
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--settle-s", type=float, default=20.0)
    args = parser.parse_args()
    # What loadbench's server runs without: no rate limits, no database URL from outside.
    os.environ.pop("GRIDPILOT_DATABASE_URL", None)
    os.environ.update({"GRIDPILOT_RATE_LIMIT_KEY": "", "GRIDPILOT_RATE_LIMIT_ADDRESS": ""})
    asyncio.run(_run(args.requests, args.rounds, args.settle_s))


if __name__ == "__main__":
    main()
