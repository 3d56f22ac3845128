"""Benchmark failure modes, in gridpilot's one error tree."""

from __future__ import annotations

from gridpilot.plugins.errors import InputError

__all__ = ["NoInstancesError"]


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
