"""Figures of merit.

VAF (thesis Eq. 3.4), RMS and maximum error, steady-state error, step response figures, and
the figures of a tracking run (Tables 3.3, 3.4).
"""

from ._metrics import (
    StepInfo,
    max_abs_error,
    rms_error,
    steady_state_error,
    step_info,
    vaf,
)
from ._tracking import (
    SettledError,
    SettledScore,
    TrackingMetrics,
    TrackingScore,
    reference_jumps,
    ringing_percent,
    settled_error,
    tracking_metrics,
)

__all__ = ["SettledError", "SettledScore", "StepInfo", "TrackingMetrics", "TrackingScore", "max_abs_error",
           "reference_jumps", "ringing_percent", "rms_error", "settled_error", "steady_state_error", "step_info", "tracking_metrics", "vaf"]
