"""Synthetic observations where the right pick is known by construction."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from gridpilot.selector.rows import Observation

Metrics = Callable[[Mapping[str, float]], Mapping[str, tuple[float, float, float] | None]]


def observations(
    features: list[dict[str, float]],
    metrics: Metrics,
    *,
    groups: int = 10,
) -> list[Observation]:
    """One observation per planner per instance; ``metrics(features)`` maps each planner
    to ``(path_cost, memory_kb, solving_time_ms)``, or ``None`` for a failed run."""
    out = []
    for i, f in enumerate(features):
        for planner, m in metrics(f).items():
            common = {
                "instance_id": f"i{i:04d}",
                "group": f"g{i % groups}",
                "features": f,
                "planner": planner,
                "planner_version": "1.0",
            }
            if m is None:
                out.append(Observation(status="budget_exhausted", **common))  # type: ignore[arg-type]
            else:
                out.append(
                    Observation(
                        status="found",
                        path_cost=m[0],
                        memory_kb=m[1],
                        solving_time_ms=m[2],
                        **common,  # type: ignore[arg-type]
                    )
                )
    return out


def distance_world(n: int = 120, seed: int = 0, *, cut: float = 100.0) -> list[Observation]:
    """``fast_near`` is faster below distance ``cut``, ``fast_far`` above; ``optimal``
    has the best path cost everywhere, ``lean`` the least memory."""
    rng = np.random.default_rng(seed)
    feats = [
        {
            "sg_distance_euclidean": float(d),
            "density": float(rng.uniform(0.0, 0.4)),
            "width": 200.0,
        }
        for d in rng.uniform(5.0, 300.0, size=n)
    ]

    def metrics(f: Mapping[str, float]) -> dict[str, tuple[float, float, float] | None]:
        d = f["sg_distance_euclidean"]
        return {
            "fast_near": (d * 1.3, 50.0, 1.0 + 0.01 * d if d < cut else 5.0 + 0.05 * d),
            "fast_far": (d * 1.5, 80.0, 3.0 + 0.01 * d if d < cut else 2.0 + 0.02 * d),
            "optimal": (d, 60.0, 20.0 + 0.1 * d),
            "lean": (d * 1.1, 10.0, 30.0 + 0.1 * d),
        }

    return observations(feats, metrics)
