"""Benchmark failure modes, in gridpilot's one error tree."""

from __future__ import annotations

from gridpilot.plugins.errors import InputError

__all__ = ["InstanceNotFoundError", "NoInstancesError", "SweepNotFoundError"]


class NoInstancesError(InputError):
    """A sweep's preset could make none of its instances; nothing was recorded.

    The message names each reason once (a missing map names the folder it was
    looked for in).
    """

    def __init__(self, preset: str, reasons: list[str]):
        unique = list(dict.fromkeys(reasons))
        shown = "; ".join(unique[:3]) + (
            f"; and {len(unique) - 3} more" if len(unique) > 3 else ""
        )
        super().__init__(f"preset {preset!r} made no instances, so no sweep was recorded: {shown}")
        self.preset = preset
        self.reasons = unique


class SweepNotFoundError(InputError):
    """No sweep has this id."""

    def __init__(self, sweep_id: int):
        super().__init__(f"no sweep {sweep_id}; GET /v1/benchmarks/sweeps lists them")
        self.sweep_id = sweep_id


class InstanceNotFoundError(InputError):
    """No benchmark instance has this id."""

    def __init__(self, instance_id: str):
        super().__init__(f"no instance {instance_id!r}; result rows name theirs in instance_id")
        self.instance_id = instance_id
