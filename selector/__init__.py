"""gridpilot's planner selector: a priority and a problem in, a reasoned pick out.

Pure: no HTTP, no SQL. :class:`PaperSelector` is the paper's Algorithm 1;
:class:`CalibratedSelector` runs a :class:`CalibrationModel` (rules in
:mod:`gridpilot.selector.rules`) fitted from benchmark observations
(:mod:`gridpilot.selector.fitting`), scored by
:mod:`gridpilot.selector.evaluation`.
"""

from gridpilot.selector.calibrated import CalibratedSelector, CalibrationModel
from gridpilot.selector.features import Features, compute_features
from gridpilot.selector.fitting import fit, fit_threshold, fit_tree
from gridpilot.selector.paper import (
    PAPER_THRESHOLD,
    Decision,
    FeatureSelector,
    PaperSelector,
    Priority,
    Selector,
    decide_paper,
    select_paper,
)
from gridpilot.selector.rows import Observation

__all__ = [
    "PAPER_THRESHOLD",
    "CalibratedSelector",
    "CalibrationModel",
    "Decision",
    "FeatureSelector",
    "Features",
    "Observation",
    "PaperSelector",
    "Priority",
    "Selector",
    "compute_features",
    "decide_paper",
    "fit",
    "fit_threshold",
    "fit_tree",
    "select_paper",
]
