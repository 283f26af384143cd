"""Figures of merit.

VAF (thesis Eq. 3.4), RMS and maximum error, steady-state error, step response figures.
"""

from ._metrics import (
    StepInfo,
    max_abs_error,
    rms_error,
    steady_state_error,
    step_info,
    vaf,
)

__all__ = ["StepInfo", "max_abs_error", "rms_error", "steady_state_error", "step_info", "vaf"]
