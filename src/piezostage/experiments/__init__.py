"""Experiments: the thesis's procedures run end to end.

On the virtual stage or on data files, and the reproduction of the whole thesis as one report.
"""

from ._demo import DemoResult, run_demo
from ._ranking import TWIN_VARIATIONS, RankingSpread, ranking_spread, twin_variation
from ._reproduce import (
    Context,
    Pipeline,
    PipelineError,
    Reproduction,
    Section,
    Step,
    comparison,
    reproduce,
)
from ._steps import STEPS
from ._thesis import THESIS

__all__ = [
    "STEPS",
    "THESIS",
    "TWIN_VARIATIONS",
    "Context",
    "DemoResult",
    "Pipeline",
    "PipelineError",
    "RankingSpread",
    "Reproduction",
    "Section",
    "Step",
    "comparison",
    "ranking_spread",
    "reproduce",
    "run_demo",
    "twin_variation",
]
