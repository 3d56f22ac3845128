"""Dynamic benchmarks: the presets ``dynamic-unknown`` and ``dynamic-changes``, a
resumable sweep of navigation episodes into the ``episodes`` table, the summary
tables with the issue's targets, the report under ``docs/dynamic/`` and the fit of
the dynamic selector. Run ``python -m gridpilot.benchmarks.dynamic --help``.
"""

from gridpilot.benchmarks.dynamic.presets import PRESETS, EpisodeCase, cases
from gridpilot.benchmarks.dynamic.sweep import episode_row, run_sweep

__all__ = ["PRESETS", "EpisodeCase", "cases", "episode_row", "run_sweep"]
