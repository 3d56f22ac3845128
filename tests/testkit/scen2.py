"""Random version-2 scenarios for the tests: :func:`gridpilot.benchmarks.scen2_gen.generate`
(reference costs from the independent oracle) on small grids."""

from __future__ import annotations

from gridpilot.benchmarks.scen2_gen import generate as random_scenario

__all__ = ["random_scenario"]
