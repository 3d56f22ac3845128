"""The benchmark database's failures, in gridpilot's one error tree
(:mod:`gridpilot.plugins.errors`)::

    GridpilotError
    └── InputError
        ├── QueryError                a filter, grouping or metric the query cannot use
        ├── SweepNotFoundError        no sweep has this id
        └── CalibrationNotFoundError  no calibration has this id

Fitting a calibration from no results is a
:class:`~gridpilot.selector.errors.CalibrationInputError`.
"""

from __future__ import annotations

from gridpilot.plugins.errors import InputError

__all__ = ["CalibrationNotFoundError", "QueryError", "SweepNotFoundError"]


class QueryError(InputError):
    """A filter, grouping or metric the query cannot use (the message names the choices)."""


class SweepNotFoundError(InputError):
    """No sweep has the given id."""

    def __init__(self, sweep_id: int) -> None:
        super().__init__(f"no sweep {sweep_id} in this database")
        self.sweep_id = sweep_id


class CalibrationNotFoundError(InputError):
    """No calibration has the given id."""

    def __init__(self, calibration_id: int) -> None:
        super().__init__(f"no calibration with id {calibration_id}")
        self.calibration_id = calibration_id
