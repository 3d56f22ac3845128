"""The selector's failures, in gridpilot's one error tree (:mod:`gridpilot.plugins.errors`)::

GridpilotError
├── InputError
│   └── CalibrationInputError   these observations cannot fit or evaluate a
│                               calibration (too few groups, unknown method)
└── CalibrationFormatError      a stored calibration cannot be read back
"""

from __future__ import annotations

from gridpilot.plugins.errors import GridpilotError, InputError

__all__ = ["CalibrationFormatError", "CalibrationInputError"]


class CalibrationInputError(InputError):
    """A calibration cannot be fitted or evaluated from what was given."""


class CalibrationFormatError(GridpilotError):
    """A stored calibration's JSON is not one this version reads (refit it)."""
