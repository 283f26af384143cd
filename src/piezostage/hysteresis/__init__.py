"""Hysteresis of the piezo stack (thesis 3.3, 3.4).

The Bouc-Wen operator, its inverse (feedforward), and the classical and modified
Prandtl-Ishlinskii operators with their exact inverses.
"""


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
from ._prandtl_ishlinskii import (
    PrandtlIshlinskii,
    PrandtlIshlinskiiInverse,
    dead_zone,
    play_operators,
)

__all__ = [
    "BoucWenParameters",
    "PrandtlIshlinskii",
    "PrandtlIshlinskiiInverse",
    "bouc_wen_batch",
    "bouc_wen_from_generalised",
    "bouc_wen_response",
    "bouc_wen_structure_batch",
    "bouc_wen_structure_response",
    "dead_zone",
    "exercised_state",
    "invert_bouc_wen",
    "loop_width",
    "play",
    "play_operators",
    "structure_matrices",
]
