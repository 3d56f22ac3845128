"""gridpilot's planner selector: a priority and a problem in, a reasoned pick out.

Pure: no HTTP, no SQL. :class:`PaperSelector` is the paper's Algorithm 1; calibrated
selectors implement the same :class:`Selector` interface.
"""

from selector.paper import (
    PAPER_THRESHOLD,
    Decision,
    PaperSelector,
    Priority,
    Selector,
    select_paper,
)

__all__ = ["PAPER_THRESHOLD", "Decision", "PaperSelector", "Priority", "Selector", "select_paper"]
