"""Test and reference signals.

The thesis's chirp, triangle, staircase, sine and step, and a random-phase multisine.
"""

from ._signals import Signal, log_chirp, multisine, sine, staircase, step, triangle

__all__ = ["Signal", "log_chirp", "multisine", "sine", "staircase", "step", "triangle"]
