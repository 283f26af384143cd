"""The virtual stage: a seeded digital twin of the thesis's set-up (thesis 3.2, Fig. 3.2)."""

from ._kernel import (
    amplifier_output,
    linear_step,
    modal_blocks,
    output,
    run_open_loop,
    sensor_reading,
    stage_step,
)
from ._parameters import PARAMETER_DOCS, StageParameters, load_stage_parameters
from ._twin import StageResponse, VirtualStage

__all__ = [
    "PARAMETER_DOCS",
    "StageParameters",
    "StageResponse",
    "VirtualStage",
    "amplifier_output",
    "linear_step",
    "load_stage_parameters",
    "modal_blocks",
    "output",
    "run_open_loop",
    "sensor_reading",
    "stage_step",
]
