"""Test and reference signals.

The thesis's chirp, triangle, staircase, sine and step, and a random-phase multisine.
"""

from ._signals import (
    LogChirp,
    Signal,
    UniformGrid,
    log_chirp,
    multisine,
    sine,
    staircase,
    step,
    triangle,
)

__all__ = ["LogChirp", "Signal", "UniformGrid", "log_chirp", "multisine", "sine", "staircase", "step", "triangle"]
