"""Hysteresis of the piezo stack (thesis 3.3, 3.4).

The Bouc-Wen operator, its inverse (feedforward), and the classical and modified
Prandtl-Ishlinskii operators with their exact inverses.
"""


from ._bouc_wen import _DU_MAX as BOUC_WEN_DU_MAX
from ._bouc_wen import (
    BoucWenParameters,
    bouc_wen_batch,
    bouc_wen_response,
    bw_increment,
    exercised_state,
    hysteresis_step,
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
from ._prandtl_ishlinskii import _inverse_dead_zone as inverse_dead_zone

__all__ = [
    "BOUC_WEN_DU_MAX",
    "BoucWenParameters",
    "PrandtlIshlinskii",
    "PrandtlIshlinskiiInverse",
    "bouc_wen_batch",
    "bouc_wen_from_generalised",
    "bouc_wen_response",
    "bouc_wen_structure_batch",
    "bouc_wen_structure_response",
    "bw_increment",
    "dead_zone",
    "exercised_state",
    "hysteresis_step",
    "inverse_dead_zone",
    "invert_bouc_wen",
    "loop_width",
    "play",
    "play_operators",
    "structure_matrices",
]
