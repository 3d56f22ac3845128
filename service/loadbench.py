"""HTTP load benchmark of the plan service, against a floor route of the same app.

Workloads, each measured in several rounds on one server and reported as medians of
the rounds: the floor (``POST /v1/floor``, a constant body of a small plan reply's
size), a 1x4 A* plan, 100x100 A* plans (random, density 0.25, start-goal distance
about 70), batches of MovingAI scenarios (bucket <= 10) on a 512x512 sample map,
and ``/healthz`` while four plans run to the server's maximum time limit. The
floor's and the 1x4 plan's rounds alternate, so a drift of the shared machine reaches
both, and their ratio is given round by round as well.
``--fresh-start`` also times a start with an empty numba cache. A started server is
measured once ready and its spare workers are up. The load client is
a minimal asyncio HTTP/1.1 client (pre-encoded requests on keep-alive connections),
so the client costs little of the cores it shares with the server. A route the
server lacks (an older version) is reported as such. ``--help`` for the options.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gridpilot.plugins.formats import read_movingai_map, read_scenarios
from gridpilot.plugins.grid import Grid

__all__ = ["Row", "main"]

#: The server's time-limit ceiling in the started server: the "long plans" run to it.
MAX_TIME_LIMIT_MS = 1000


@dataclass(frozen=True, slots=True)
class Row:
    """Medians over rounds of one workload."""

    name: str
    requests: int
    errors: int
    p50_ms: float
    p99_ms: float
    rate: float  #: requests (or queries) per second
    unit: str = "req/s"
    note: str = ""


class Connection:
    """One keep-alive HTTP/1.1 connection; ``request`` returns (status, body)."""

    def __init__(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        self.reader, self.writer = reader, writer

    @classmethod
    async def open(cls, host: str, port: int) -> Connection:
        reader, writer = await asyncio.open_connection(host, port)
        return cls(reader, writer)

    async def request(self, raw: bytes) -> tuple[int, bytes]:
        self.writer.write(raw)
        head = await self.reader.readuntil(b"\r\n\r\n")
        status = int(head[9:12])
        length = 0
        for line in head.split(b"\r\n"):
            if line[:15].lower() == b"content-length:":
                length = int(line[15:])
        return status, await self.reader.readexactly(length)

    def close(self) -> None:
        self.writer.close()


def encode(method: str, path: str, body: Any = None) -> bytes:
    """A pre-encoded request."""
    data = b"" if body is None else json.dumps(body).encode()
    head = f"{method} {path} HTTP/1.1\r\nHost: bench\r\nContent-Length: {len(data)}\r\n"
    if body is not None:
        head += "Content-Type: application/json\r\n"
    return head.encode() + b"\r\n" + data


async def _load(
    host: str, port: int, requests: Sequence[bytes], concurrency: int
) -> tuple[list[float], int, float, list[bytes]]:
    """Send ``requests`` over ``concurrency`` connections: latencies, errors, wall time and
    the bodies of the failed requests."""
    conns = [await Connection.open(host, port) for _ in range(concurrency)]
    latencies: list[float] = []
    bodies: list[bytes] = []
    errors = 0
    work = iter(requests)

    async def drive(conn: Connection) -> None:
        nonlocal errors
        for raw in work:
            t0 = time.perf_counter()
            status, body = await conn.request(raw)
            latencies.append((time.perf_counter() - t0) * 1000)
            if status != 200:
                errors += 1
                bodies.append(body)

    t0 = time.perf_counter()
    await asyncio.gather(*(drive(c) for c in conns))
    wall = time.perf_counter() - t0
    for c in conns:
        c.close()
    return latencies, errors, wall, bodies


def _pct(values: Sequence[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else float("nan")


@dataclass
class _Rounds:
    """One workload's figures, a round at a time."""

    name: str
    requests: Sequence[bytes]
    concurrency: int
    per_request: int = 1
    unit: str = "req/s"
    p50: list[float] = field(default_factory=list)
    p99: list[float] = field(default_factory=list)
    rate: list[float] = field(default_factory=list)
    errors: int = 0
    note: str = ""

    async def warm(self, host: str, port: int) -> None:
        n = max(self.concurrency, len(self.requests) // 10)
        await _load(host, port, self.requests[:n], self.concurrency)

    async def round(self, host: str, port: int) -> None:
        lat, err, wall, bodies = await _load(host, port, self.requests, self.concurrency)
        self.p50.append(_pct(lat, 50))
        self.p99.append(_pct(lat, 99))
        self.rate.append(len(self.requests) * self.per_request / wall)
        self.errors += err
        if bodies and not self.note:
            self.note = bodies[0][:120].decode(errors="replace")

    def row(self) -> Row:
        med = statistics.median
        return Row(self.name, len(self.requests), self.errors, med(self.p50), med(self.p99),
                   med(self.rate), self.unit, self.note)  # fmt: skip


async def _rounds(
    name: str, host: str, port: int, requests: Sequence[bytes], *, concurrency: int,
    rounds: int, per_request: int = 1, unit: str = "req/s",
) -> Row:  # fmt: skip
    work = _Rounds(name, requests, concurrency, per_request, unit)
    await work.warm(host, port)
    for _ in range(rounds):
        await work.round(host, port)
    return work.row()


async def _paired(
    floor: _Rounds, work: _Rounds, host: str, port: int, rounds: int
) -> tuple[Row, Row]:
    # Rounds of the floor and the work alternate (f w, w f, f w, ...), so a drift of
    # the shared machine reaches both; the work's note gives each round's p50 ratio.
    await floor.warm(host, port)
    await work.warm(host, port)
    for i in range(rounds):
        for w in (floor, work) if i % 2 == 0 else (work, floor):
            await w.round(host, port)
    ratios = " ".join(f"{q / p:.2f}" for p, q in zip(floor.p50, work.p50, strict=True))
    work.note = work.note or f"p50 / floor p50 by round: {ratios}"
    return floor.row(), work.row()


def _random_problem(side: int, density: float, distance: float, seed: int) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    grid = Grid(rng.random((side, side)) < density)
    free = np.argwhere(~grid.blocked)
    while True:
        (sy, sx), (gy, gx) = free[rng.integers(0, len(free), size=2)]
        if abs(np.hypot(gx - sx, gy - sy) - distance) <= 3:
            break
    return {
        "grid": {"rows": grid.to_rows()},
        "start": {"x": int(sx), "y": int(sy)},
        "goal": {"x": int(gx), "y": int(gy)},
        "planner": "astar",
    }


def _sample_map(root: Path | None) -> Path | None:
    if root is None:
        return None
    for path in sorted(root.rglob("*.map")):
        scen = path.with_name(path.name + ".scen")
        if scen.exists() and "512" in path.read_text()[:60] and "maze" not in path.name:
            return path
    return None


async def _long_plans(host: str, port: int, rounds: int) -> Row:
    # A 2048x2048 open grid whose goal is walled in: a search that floods about
    # four million cells runs until the server's time-limit ceiling stops it.
    side = 2048
    blocked = np.zeros((side, side), dtype=bool)
    blocked[side - 3, side - 3 :] = blocked[side - 3 :, side - 3] = True
    bits = __import__("base64").b64encode(np.packbits(blocked).tobytes()).decode()
    body = {
        "grid": {"width": side, "height": side, "bits": bits},
        "start": {"x": 0, "y": 0},
        "goal": {"x": side - 1, "y": side - 1},
        "planner": "dijkstra",
        "time_limit_ms": MAX_TIME_LIMIT_MS,
    }
    raw = encode("POST", "/v1/plan", body)
    health = [encode("GET", "/healthz")] * 400
    p99s, p50s = [], []
    for _ in range(rounds):
        long = asyncio.gather(*(_load(host, port, [raw], 1) for _ in range(4)))
        await asyncio.sleep(0.2)  # the four plans are running
        lat, _, _, _ = await _load(host, port, health[:200], 1)
        p50s.append(_pct(lat, 50))
        p99s.append(_pct(lat, 99))
        await long
    return Row(
        "/healthz during 4 long plans", 200, 0, statistics.median(p50s),
        statistics.median(p99s), float("nan"), note=f"plans to {MAX_TIME_LIMIT_MS} ms",
    )  # fmt: skip


async def run(host: str, port: int, args: argparse.Namespace) -> list[Row]:
    tiny = {"grid": {"rows": ["...."]}, "start": {"x": 0, "y": 0}, "goal": {"x": 3, "y": 0},
            "planner": "astar"}  # fmt: skip
    mid = [_random_problem(100, 0.25, 70.0, seed) for seed in range(16)]
    floor, plan = await _paired(
        _Rounds("floor (POST /v1/floor)", [encode("POST", "/v1/floor", tiny)] * args.requests, 1),
        _Rounds("1x4 astar plan", [encode("POST", "/v1/plan", tiny)] * args.requests, 1),
        host, port, args.rounds,
    )  # fmt: skip
    rows = [
        floor,
        plan,
        await _rounds("100x100 astar, c=4", host, port,
                      [encode("POST", "/v1/plan", mid[i % 16]) for i in range(args.requests)],
                      concurrency=4, rounds=args.rounds),
    ]  # fmt: skip
    sample = _sample_map(args.movingai)
    if sample is None:
        rows.append(Row("batch", 0, 0, *(float("nan"),) * 3, note="no MovingAI map (--movingai)"))
    else:
        grid = read_movingai_map(sample)
        scens = [s for s in read_scenarios(sample.with_name(sample.name + ".scen"), grid)
                 if s.bucket <= 10]  # fmt: skip
        queries = [{"start": {"x": s.start[0], "y": s.start[1]},
                    "goal": {"x": s.goal[0], "y": s.goal[1]}} for s in scens]  # fmt: skip
        queries = (queries * (1 + 1000 // len(queries)))[:1000]
        conn = await Connection.open(host, port)
        bits = __import__("base64").b64encode(np.packbits(grid.blocked).tobytes()).decode()
        up = {"width": grid.width, "height": grid.height, "bits": bits}
        status, body = await conn.request(encode("POST", "/v1/maps", up))
        conn.close()
        assert status in (200, 201), body[:200]
        map_id = json.loads(body)["id"]
        raw = encode("POST", f"/v1/maps/{map_id}/plans", {"queries": queries, "planner": "astar"})
        name = f"batch 1000 astar, {sample.stem}"
        rows.append(await _rounds(name, host, port, [raw] * 5, concurrency=1,
                                  rounds=args.rounds, per_request=1000, unit="q/s"))  # fmt: skip
    rows.append(await _long_plans(host, port, args.rounds))
    return rows


def format_table(rows: Sequence[Row]) -> str:
    head = f"{'workload':38} {'n':>5} {'err':>4} {'p50 ms':>8} {'p99 ms':>8} {'rate':>10}"
    lines = [head, "-" * len(head)]
    for r in rows:
        note = f"  {r.note}" if r.note else ""
        lines.append(f"{r.name:38} {r.requests:5d} {r.errors:4d} {r.p50_ms:8.2f} "
                     f"{r.p99_ms:8.2f} {r.rate:8.0f} {r.unit}{note}")  # fmt: skip
    floor, tiny = rows[0], rows[1]
    lines.append(f"1x4 plan p50 / floor p50: {tiny.p50_ms / floor.p50_ms:.2f}")
    return "\n".join(lines)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start_server(workdir: Path, env_extra: dict[str, str]) -> tuple[subprocess.Popen[bytes], int]:
    """``gridpilot serve`` on a free loopback port in ``workdir`` (not waited for)."""
    port = _free_port()
    env = {k: v for k, v in os.environ.items() if k != "GRIDPILOT_DATABASE_URL"}
    # The rate limits are a policy for strangers; this measures what the server can do.
    env.update({"GRIDPILOT_MAX_TIME_LIMIT_MS": str(MAX_TIME_LIMIT_MS),
                "GRIDPILOT_RATE_LIMIT_KEY": "", "GRIDPILOT_RATE_LIMIT_ADDRESS": "",
                **env_extra})  # fmt: skip
    cmd = [sys.executable, "-m", "gridpilot.service.cli", "serve", "--port", str(port),
           "--log-level", "warning"]  # fmt: skip
    log = (workdir / "serve.log").open("wb")
    return subprocess.Popen(cmd, cwd=workdir, env=env, stdout=log, stderr=log), port


def _wait(port: int, path: str, timeout: float, body: Any = None) -> float | None:
    """Seconds until ``path`` answers 200 (``None``: not within ``timeout``)."""
    started = time.monotonic()
    raw = encode("GET" if body is None else "POST", path, body)
    while time.monotonic() - started < timeout:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=2) as s:
                s.sendall(raw)
                if s.recv(16)[9:12] == b"200":
                    return time.monotonic() - started
        except OSError:
            pass
        time.sleep(0.05)
    return None


def _metric(text: str, name: str) -> float | None:
    for line in text.splitlines():
        if line.startswith(name + " "):
            return float(line.split()[-1])
    return None


def _wait_settled(port: int, timeout: float) -> None:
    """Wait until the server's spare workers are up: they start after the warm-up,
    and a process importing numba would share the cores with the first workloads."""
    started = time.monotonic()
    while time.monotonic() - started < timeout:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=2) as s:
                s.sendall(b"GET /metrics HTTP/1.1\r\nHost: bench\r\nConnection: close\r\n\r\n")
                text = b"".join(iter(lambda: s.recv(65536), b"")).decode(errors="replace")
        except OSError:
            text = ""
        wanted = _metric(text, 'gridpilot_executor_pool_size{kind="spare"}')
        ready = _metric(text, "gridpilot_workers_spare")
        if wanted is not None and ready is not None and ready >= wanted:
            return
        time.sleep(0.2)


def fresh_start(workdir: Path) -> str:
    """Time ``gridpilot serve`` with an empty numba cache: /healthz, then an A* plan."""
    cache = workdir / "numba-cache"
    cache.mkdir()
    started = time.monotonic()
    process, port = start_server(workdir, {"NUMBA_CACHE_DIR": str(cache)})
    try:
        health = _wait(port, "/healthz", 120)
        body = {"grid": {"rows": ["...."]}, "start": {"x": 0, "y": 0}, "goal": {"x": 3, "y": 0},
                "planner": "astar"}  # fmt: skip
        plan = _wait(port, "/v1/plan", 600, body)
        ready = _wait(port, "/readyz", 900)
    finally:
        process.terminate()
        process.wait(timeout=30)
    total = time.monotonic() - started

    def fmt(t: float | None) -> str:
        return "not reached" if t is None else f"{t:.1f} s"

    return (
        f"fresh start (empty NUMBA_CACHE_DIR): /healthz after {fmt(health)}, first astar "
        f"plan after {fmt(plan)}, /readyz 200 after {fmt(ready)} ({total:.0f} s in all)"
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m gridpilot.service.loadbench", description=__doc__
    )
    parser.add_argument("--url", help="host:port of a running service (default: start one)")
    parser.add_argument("--requests", type=int, default=2000, help="requests per round")
    parser.add_argument("--rounds", type=int, default=3, help="rounds per workload")
    parser.add_argument("--movingai", type=Path, default=os.environ.get("GRIDPILOT_MOVINGAI_DIR"),
                        help="folder of MovingAI maps (for the batch workload)")  # fmt: skip
    parser.add_argument("--fresh-start", action="store_true", help="also time a fresh start")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="gridpilot-loadbench-") as tmp:
        process = None
        if args.url:
            host, _, port_text = args.url.removeprefix("http://").partition(":")
            port = int(port_text)
        else:
            host = "127.0.0.1"
            process, port = start_server(Path(tmp), {})
            if _wait(port, "/readyz", 1200) is None:
                process.kill()
                raise SystemExit("the server did not become ready")
            _wait_settled(port, 60)
        try:
            rows = asyncio.run(run(host, port, args))
        finally:
            if process is not None:
                process.terminate()
                process.wait(timeout=30)
        print(format_table(rows))
        if args.fresh_start:
            fresh = Path(tmp) / "fresh"
            fresh.mkdir()
            print(fresh_start(fresh))
    print(f"load: {os.getloadavg()[0]:.1f} (1-min average), {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
