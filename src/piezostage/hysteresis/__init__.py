"""Hysteresis of the piezo stack (thesis 3.3, 3.4): the Bouc-Wen operator, its inverse
(feedforward) and, later, its identification."""

from ._bouc_wen import (
    BoucWenParameters,
    bouc_wen_batch,
    bouc_wen_response,
    exercised_state,
    invert_bouc_wen,
    loop_width,
    play,
)
from ._dynamics import (
    bouc_wen_from_generalised,
    bouc_wen_structure_batch,
    bouc_wen_structure_response,
    structure_matrices,
)

__all__ = [
    "BoucWenParameters",
    "bouc_wen_batch",
    "bouc_wen_from_generalised",
    "bouc_wen_response",
    "bouc_wen_structure_batch",
    "bouc_wen_structure_response",
    "exercised_state",
    "invert_bouc_wen",
    "loop_width",
    "play",
    "structure_matrices",
]
