"""Fairness benchmark: the latency of a small plan from one key while another key
keeps 4 plans at the server's maximum time limit in flight.

Starts ``gridpilot serve`` three times on free loopback ports, one after the other,
each with two keys (``long`` and ``probe``): with no long plans at all (the
baseline on this machine), with the default per-key admission (all workers but one),
and with admission opened to 4 plans a key (what the service did before: first
come, first served). Under load the ``long`` key keeps 4
ARA* plans on a 1000x1000 grid running (each runs to the time limit; a refused one
is sent again), and the ``probe`` key sends 100x100 A* plans one after another.
Prints p50/p95/p99 of the probes and what happened to the long plans, side by side.
``python -m gridpilot.service.fairbench --help``.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import socket
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import numpy as np

from gridpilot.plugins.grid import Grid

__all__ = ["FairnessResult", "main", "run_fairness"]

LONG_KEY, PROBE_KEY = "fairbench-long", "fairbench-probe"


@dataclass(frozen=True, slots=True)
class FairnessResult:
    """Probe latencies (ms) and long-plan outcomes of one configuration."""

    label: str
    probes: int
    probe_errors: int
    p50_ms: float
    p95_ms: float
    p99_ms: float
    long_outcomes: dict[str, int]


def _grid(side: int, density: float, seed: int) -> Grid:
    blocked = np.random.default_rng(seed).random((side, side)) < density
    blocked[0, 0] = blocked[-1, -1] = False
    return Grid(blocked)


def _percentile(values: Sequence[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q)) if values else float("nan")


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _start(workdir: Path, workers: int, limit_ms: float, per_key: int) -> tuple[Any, str]:
    port = _free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("GRIDPILOT_")}
    env.update(
        {
            "GRIDPILOT_API_KEYS": f"{LONG_KEY}:write,{PROBE_KEY}:write",
            "GRIDPILOT_MAX_TIME_LIMIT_MS": str(limit_ms),
            "GRIDPILOT_MAX_PLANS_PER_KEY": str(per_key),
            "GRIDPILOT_RATE_LIMIT_KEY": "",
            "GRIDPILOT_RATE_LIMIT_ADDRESS": "",
        }
    )
    command = [sys.executable, "-m", "gridpilot.service.cli", "serve", "--port", str(port),
               "--workers", str(workers), "--log-level", "warning"]  # fmt: skip
    process = subprocess.Popen(command, cwd=workdir, env=env)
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


async def _measure(
    url: str, label: str, seconds: float, limit_ms: float, long_plans: int = 4
) -> FairnessResult:
    big = _grid(1000, 0.2, 1)
    long_body = {
        "grid": {"width": 1000, "height": 1000, "bits": big.to_bits()},
        "start": {"x": 0, "y": 0},
        "goal": {"x": 999, "y": 999},
        "planner": "arastar",
        # 999 passes from 1000 down to 1: it runs until the time limit.
        "params": {"initial_epsilon": 1000, "epsilon_decrement": 1, "final_epsilon": 1},
        "time_limit_ms": limit_ms,
        "measure_memory": False,
    }
    small = _grid(100, 0.2, 2)
    probe_body = {
        "grid": {"rows": small.to_rows()},
        "start": {"x": 0, "y": 0},
        "goal": {"x": 99, "y": 99},
        "planner": "astar",
        "measure_memory": False,
    }
    outcomes: Counter[str] = Counter()
    stop = time.monotonic() + seconds

    async def long_load(http: httpx.AsyncClient) -> None:
        headers = {"Authorization": f"Bearer {LONG_KEY}"}
        while time.monotonic() < stop:
            reply = await http.post("/v1/plan", json=long_body, headers=headers)
            code = reply.json().get("code") if reply.status_code >= 400 else None
            outcomes[f"{reply.status_code} {code or reply.json().get('status')}"] += 1
            if reply.status_code == 429:
                await asyncio.sleep(0.05)

    latencies: list[float] = []
    errors = 0
    timeout = httpx.Timeout(limit_ms / 1000 + 60)
    async with httpx.AsyncClient(base_url=url, timeout=timeout) as http:
        loads = [asyncio.ensure_future(long_load(http)) for _ in range(long_plans)]
        await asyncio.sleep(1.0)  # the long plans are running
        headers = {"Authorization": f"Bearer {PROBE_KEY}"}
        while time.monotonic() < stop:
            started = time.perf_counter()
            reply = await http.post("/v1/plan", json=probe_body, headers=headers)
            if reply.status_code == 200:
                latencies.append((time.perf_counter() - started) * 1000)
            else:
                errors += 1
        await asyncio.gather(*loads)
    return FairnessResult(
        label=label,
        probes=len(latencies),
        probe_errors=errors,
        p50_ms=_percentile(latencies, 50),
        p95_ms=_percentile(latencies, 95),
        p99_ms=_percentile(latencies, 99),
        long_outcomes=dict(outcomes),
    )


def run_fairness(
    *, workers: int, seconds: float, limit_ms: float, url: str | None = None
) -> list[FairnessResult]:
    """Measure each configuration in turn (own server each, or ``url`` as it is)."""
    if url is not None:
        return [asyncio.run(_measure(url, "given server", seconds, limit_ms))]
    results = []
    configurations = (
        ("no long plans (baseline)", 0, 0),
        ("per-key admission (default)", 0, 4),
        ("4 plans a key", 4, 4),
    )
    for label, per_key, long_plans in configurations:
        with tempfile.TemporaryDirectory(prefix="gridpilot-fairbench-") as tmp:
            process, base = _start(Path(tmp), workers, limit_ms, per_key)
            try:
                measured = _measure(base, label, seconds, limit_ms, long_plans)
                results.append(asyncio.run(measured))
            finally:
                process.terminate()
                process.wait(timeout=60)
    return results


def format_table(results: Sequence[FairnessResult]) -> str:
    lines = [
        f"{'configuration':<30} {'probes':>6} {'errors':>6} {'p50 ms':>8} {'p95 ms':>8} "
        f"{'p99 ms':>8}  long plans (status: count)"
    ]
    for r in results:
        long = ", ".join(f"{k}: {v}" for k, v in sorted(r.long_outcomes.items()))
        lines.append(
            f"{r.label:<30} {r.probes:>6} {r.probe_errors:>6} {r.p50_ms:>8.1f} "
            f"{r.p95_ms:>8.1f} {r.p99_ms:>8.1f}  {long}"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m gridpilot.service.fairbench", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--workers", type=int, default=2, help="planning workers (default 2)")
    parser.add_argument("--seconds", type=float, default=20.0, help="probe time per config")
    parser.add_argument(
        "--limit-ms", type=float, default=5000.0, help="the server's maximum time limit"
    )
    parser.add_argument("--url", default=None, help="measure this running server instead")
    args = parser.parse_args(argv)
    results = run_fairness(
        workers=args.workers, seconds=args.seconds, limit_ms=args.limit_ms, url=args.url
    )
    print(f"100x100 A* probes from one key while another keeps 4 ARA* plans at the "
          f"{args.limit_ms:g} ms limit running; {args.workers} workers")  # fmt: skip
    print(format_table(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
