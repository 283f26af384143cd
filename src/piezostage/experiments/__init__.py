"""Experiments: the thesis's procedures run end to end.

On the virtual stage or on data files, and the reproduction of the whole thesis as one report.
"""

from ._demo import DemoResult, run_demo
from ._ranking import TWIN_VARIATIONS, RankingSpread, ranking_spread, twin_variation
from ._reproduce import STEPS, Context, Reproduction, Section, Step, comparison, reproduce
from ._steps import register_steps
from ._thesis import THESIS

__all__ = [
    "STEPS",
    "THESIS",
    "TWIN_VARIATIONS",
    "Context",
    "DemoResult",
    "RankingSpread",
    "Reproduction",
    "Section",
    "Step",
    "comparison",
    "ranking_spread",
    "register_steps",
    "reproduce",
    "run_demo",
    "twin_variation",
]
