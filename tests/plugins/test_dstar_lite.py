"""D* Lite: static optimality, MovingAI lengths, sessions with changes and start moves."""

from incremental_cases import make_tests

from gridpilot.plugins.builtin.dstar_lite import DStarLitePlanner

globals().update(make_tests(DStarLitePlanner, moves=True))
