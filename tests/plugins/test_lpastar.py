"""LPA*: static optimality, MovingAI lengths, sessions with cell changes."""

from incremental_cases import make_tests

from gridpilot.plugins.builtin.lpastar import LPAStarPlanner

globals().update(make_tests(LPAStarPlanner, moves=False))
