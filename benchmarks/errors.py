"""The benchmark database's failures, in gridpilot's one error tree
(:mod:`gridpilot.plugins.errors`)::

    GridpilotError
    └── InputError
        ├── QueryError                a filter, grouping or metric the query cannot use
        ├── UnknownPresetError        no preset has this name
        ├── NoInstancesError          a preset could make none of its instances
        ├── SweepNotFoundError        no sweep has this id
        ├── EmptySweepError           a sweep has no result rows to report
        ├── InstanceNotFoundError     no benchmark instance has this id
        └── CalibrationNotFoundError  no calibration has this id

Fitting a calibration from no results is a
:class:`~gridpilot.selector.errors.CalibrationInputError`.
"""

from __future__ import annotations

from gridpilot.plugins.errors import InputError

__all__ = [
    "CalibrationNotFoundError",
    "EmptySweepError",
    "InstanceNotFoundError",
    "NoInstancesError",
    "QueryError",
    "SweepNotFoundError",
    "UnknownPresetError",
]


class QueryError(InputError):
    """A filter, grouping or metric the query cannot use (the message names the choices)."""


class UnknownPresetError(InputError):
    """No preset has this name (the message suggests the nearest and lists them)."""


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
        super().__init__(f"no sweep {sweep_id} in this database")
        self.sweep_id = sweep_id


class EmptySweepError(InputError):
    """The sweep has no result rows, so there is nothing to draw or tabulate."""


class InstanceNotFoundError(InputError):
    """No benchmark instance has this id."""

    def __init__(self, instance_id: str):
        super().__init__(f"no instance {instance_id!r}; result rows name theirs in instance_id")
        self.instance_id = instance_id


class CalibrationNotFoundError(InputError):
    """No calibration has the given id."""

    def __init__(self, calibration_id: int) -> None:
        super().__init__(f"no calibration with id {calibration_id}")
        self.calibration_id = calibration_id
