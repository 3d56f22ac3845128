"""HTTP load benchmark of the plan service (httpx async client, loopback).

Prints p50/p95/p99 latency and throughput for three workloads: 100x100 inline A*
plans, 100x100 priority plans through the selector, and 1000x1000 plans by map_id.
Without ``--url`` it starts its own ``gridpilot serve`` on a free loopback port in a
temporary directory. ``python -m gridpilot.service.loadbench --help``.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import numpy as np

from gridpilot.plugins.grid import Grid

__all__ = ["Workload", "WorkloadResult", "main", "run_workloads"]


@dataclass(frozen=True, slots=True)
class WorkloadResult:
    """Latencies (ms) and throughput of one workload."""

    name: str
    requests: int
    errors: int
    p50_ms: float
    p95_ms: float
    p99_ms: float
    throughput_rps: float
    solve_p50_ms: float = float("nan")  #: the planner's own solving_time_ms
    note: str = ""


@dataclass(frozen=True, slots=True)
class Workload:
    """A name and a request body factory (called with the request's index)."""

    name: str
    body: Callable[[int], dict[str, Any]]


def _random_grid(side: int, density: float, seed: int) -> Grid:
    rng = np.random.default_rng(seed)
    return Grid(rng.random((side, side)) < density)


def _endpoints(grid: Grid, count: int, seed: int) -> list[tuple[dict[str, int], dict[str, int]]]:
    rng = np.random.default_rng(seed)
    free = np.argwhere(~grid.blocked)  # (y, x)
    picks = free[rng.integers(0, len(free), size=(count, 2))]
    return [({"x": int(s[1]), "y": int(s[0])}, {"x": int(g[1]), "y": int(g[0])}) for s, g in picks]


def _percentile(values: Sequence[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q)) if values else float("nan")


async def _run(
    client: httpx.AsyncClient, workload: Workload, requests: int, concurrency: int
) -> WorkloadResult:
    latencies: list[float] = []
    solving: list[float] = []
    errors = 0
    counter = iter(range(requests))
    statuses: dict[int, int] = {}

    async def worker() -> None:
        nonlocal errors
        for i in counter:
            body = workload.body(i)
            started = time.perf_counter()
            response = await client.post("/v1/plan", json=body)
            latencies.append((time.perf_counter() - started) * 1000)
            statuses[response.status_code] = statuses.get(response.status_code, 0) + 1
            if response.status_code != 200:
                errors += 1
            else:
                solving.append(response.json()["metrics"]["solving_time_ms"])

    started = time.perf_counter()
    await asyncio.gather(*(worker() for _ in range(concurrency)))
    wall = time.perf_counter() - started
    note = "" if not errors else f"statuses {dict(sorted(statuses.items()))}"
    return WorkloadResult(
        workload.name,
        requests,
        errors,
        _percentile(latencies, 50),
        _percentile(latencies, 95),
        _percentile(latencies, 99),
        requests / wall,
        _percentile(solving, 50),
        note,
    )


async def run_workloads(
    url: str, *, requests: int, concurrency: int, big_requests: int, measure_memory: bool
) -> list[WorkloadResult]:
    """Warm up, then run the three workloads one after the other."""
    small = _random_grid(100, 0.2, seed=1)
    small_pairs = _endpoints(small, 512, seed=2)
    rows = small.to_rows()
    big = _random_grid(1000, 0.2, seed=3)
    big_pairs = _endpoints(big, 256, seed=4)
    limits = httpx.Limits(max_connections=concurrency, max_keepalive_connections=concurrency)
    async with httpx.AsyncClient(base_url=url, timeout=120, limits=limits) as client:
        stored = await client.post(
            "/v1/maps", json={"width": 1000, "height": 1000, "bits": big.to_bits()}
        )
        stored.raise_for_status()
        map_id = stored.json()["id"]
        planners = {p["name"] for p in (await client.get("/v1/planners")).json()["planners"]}

        def inline(i: int, **extra: Any) -> dict[str, Any]:
            start, goal = small_pairs[i % len(small_pairs)]
            return {
                "grid": {"rows": rows},
                "start": start,
                "goal": goal,
                "measure_memory": measure_memory,
                **extra,
            }

        def by_map(i: int) -> dict[str, Any]:
            start, goal = big_pairs[i % len(big_pairs)]
            return {
                "map_id": map_id,
                "start": start,
                "goal": goal,
                "planner": "astar",
                "measure_memory": measure_memory,
            }

        workloads = [
            (Workload("100x100 inline astar", lambda i: inline(i, planner="astar")), requests),
            (
                Workload(
                    "100x100 priority=solving_time", lambda i: inline(i, priority="solving_time")
                ),
                requests,
            ),
            (Workload("1000x1000 map_id astar", by_map), big_requests),
        ]
        results = []
        for workload, count in workloads:
            if "priority" in workload.name and not {"arastar", "rtaastar"} & planners:
                results.append(
                    WorkloadResult(
                        workload.name,
                        0,
                        0,
                        *(float("nan"),) * 4,
                        note="arastar/rtaastar not installed",
                    )
                )
                continue
            await _run(client, workload, min(count, 50), concurrency)  # warm connections
            results.append(await _run(client, workload, count, concurrency))
        return results


def format_table(results: Sequence[WorkloadResult], concurrency: int) -> str:
    header = (
        f"{'workload':32} {'requests':>8} {'errors':>6} {'p50 ms':>8} {'p95 ms':>8} "
        f"{'p99 ms':>8} {'req/s':>8} {'solve p50':>9}"
    )
    lines = [f"concurrency {concurrency}", header, "-" * len(header)]
    for r in results:
        note = f"  {r.note}" if r.note else ""
        lines.append(
            f"{r.name:32} {r.requests:8d} {r.errors:6d} {r.p50_ms:8.2f} {r.p95_ms:8.2f} "
            f"{r.p99_ms:8.2f} {r.throughput_rps:8.1f} {r.solve_p50_ms:9.2f}{note}"
        )
    return "\n".join(lines)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _start_server(workers: int, workdir: Path) -> tuple[subprocess.Popen[bytes], str]:
    port = _free_port()
    env = {k: v for k, v in os.environ.items() if k != "GRIDPILOT_DATABASE_URL"}
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "gridpilot.service.cli",
            "serve",
            "--port",
            str(port),
            "--workers",
            str(workers),
            "--log-level",
            "warning",
        ],
        cwd=workdir,
        env=env,
    )
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"gridpilot serve exited with {process.returncode}")
        try:
            if httpx.get(url + "/readyz", timeout=2).status_code == 200:
                return process, url
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    process.kill()
    raise RuntimeError("gridpilot serve did not become ready")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m gridpilot.service.loadbench", description=__doc__
    )
    parser.add_argument("--url", help="a running service (default: start one)")
    parser.add_argument("--workers", type=int, default=2, help="workers of the started server")
    parser.add_argument("--requests", type=int, default=2000, help="requests per 100x100 workload")
    parser.add_argument("--big-requests", type=int, default=100, help="1000x1000 requests")
    parser.add_argument("--concurrency", type=int, default=1, help="requests in flight")
    parser.add_argument(
        "--measure-memory", action="store_true", help="ask for memory_kb (an extra run each)"
    )
    args = parser.parse_args(argv)
    process = None
    with tempfile.TemporaryDirectory(prefix="gridpilot-loadbench-") as tmp:
        url = args.url
        if url is None:
            process, url = _start_server(args.workers, Path(tmp))
        try:
            results = asyncio.run(
                run_workloads(
                    url,
                    requests=args.requests,
                    concurrency=args.concurrency,
                    big_requests=args.big_requests,
                    measure_memory=args.measure_memory,
                )
            )
        finally:
            if process is not None:
                process.terminate()
                process.wait(timeout=30)
    print(format_table(results, args.concurrency))
    print(
        f"p50 median of the 100x100 rows: "
        f"{statistics.median(r.p50_ms for r in results[:2] if r.requests):.2f} ms"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
