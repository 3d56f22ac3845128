"""Reports: the paper's figures, its Table 1, and its claims checked against a sweep.

:mod:`~.aggregate` groups a sweep's rows by setting and planner; :mod:`~.figures`
draws one figure per metric; :mod:`~.table` renders Table 1 through the selector's
renderer; :mod:`~.leaderboard` ranks the planners per setting; :mod:`~.claims` is the
claims language and :mod:`~.paper_claims` the paper's statements in it;
:mod:`~.writer` puts them in a folder.
"""

from gridpilot.benchmarks.report.aggregate import (
    METRICS,
    Aggregates,
    EmptySweepError,
    Stat,
    aggregate,
)
from gridpilot.benchmarks.report.claims import Claim, check_claims, claims_markdown
from gridpilot.benchmarks.report.leaderboard import leaderboard, leaderboard_markdown
from gridpilot.benchmarks.report.paper_claims import CLAIMS
from gridpilot.benchmarks.report.table import table_markdown
from gridpilot.benchmarks.report.writer import write_report

__all__ = [
    "CLAIMS",
    "METRICS",
    "Aggregates",
    "Claim",
    "EmptySweepError",
    "Stat",
    "aggregate",
    "check_claims",
    "claims_markdown",
    "leaderboard",
    "leaderboard_markdown",
    "table_markdown",
    "write_report",
]
