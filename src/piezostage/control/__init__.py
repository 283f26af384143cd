"""Control (thesis 3.5-3.7): PI, ZPETC, feedforward, tracking and iterative learning control.

PI design, ZPETC, Bouc-Wen feedforward, closed-loop tracking and iterative learning control
for repeated motion.

The tracking references (:func:`thesis_reference`, :func:`read_reference`) live in
:mod:`piezostage.data` and the tracking figures (:func:`tracking_metrics`) in
:mod:`piezostage.metrics`; they are re-exported here for convenience.
"""

from ..data import read_reference, thesis_reference
from ..metrics import TrackingMetrics, tracking_metrics
from ._band import SineBand, sine_band
from ._discrete import (
    DiscretePI,
    Notch,
    closed_loop,
    discrete_plant,
    discretize_pi,
    loop_poles,
    notch,
    resonance_notches,
)
from ._identified import (
    CACHE_ENV,
    DesignModels,
    HysteresisIdentification,
    PlantIdentification,
    cache_directory,
    design_models,
    identified_hysteresis,
    identify_hysteresis_on_stage,
    identify_plant_on_stage,
)
from ._ilc import (
    ILC_FEEDBACK,
    LEARNED_FORMAT,
    ILCIteration,
    ILCResult,
    LearnedFeedforward,
    ilc_learning_design,
    ilc_noise_floor,
    ilc_trial_seed,
    learn_ilc,
    noise_rms_estimate,
    read_learned,
    write_learned,
)
from ._loop import ANTI_WINDUP, LoopRun, LoopSettings, run_closed_loop
from ._options import DESIGN_SOURCES, FEEDFORWARD_STRUCTURES, SHAPER_CHOICES, TrackingOptions
from ._pi import (
    DISCRETISATIONS,
    FOPDT,
    PI_FILE_KIND,
    PI_METHODS,
    PIDesign,
    check_plant,
    design_pi,
    fopdt_tangent,
    read_pi,
    spec_pi,
    thesis_pi,
    write_pi,
    ziegler_nichols_pi,
)
from ._shaper import (
    SHAPER_PHASES,
    SHAPERS,
    InputShaper,
    input_shaper,
    lightly_damped_pair,
    residual_vibration,
)
from ._tracking import (
    CONTROLLERS,
    TRUTH_HYSTERESIS_SOURCE,
    TRUTH_PLANT_SOURCE,
    TrackingDesign,
    TrackingResult,
    design_tracking,
    stroke_limits,
    track,
)
from ._zpetc import ZPETC, zpetc

__all__ = [
    "ANTI_WINDUP",
    "CACHE_ENV",
    "CONTROLLERS",
    "DESIGN_SOURCES",
    "DISCRETISATIONS",
    "FEEDFORWARD_STRUCTURES",
    "FOPDT",
    "ILC_FEEDBACK",
    "LEARNED_FORMAT",
    "PI_FILE_KIND",
    "PI_METHODS",
    "SHAPERS",
    "SHAPER_CHOICES",
    "SHAPER_PHASES",
    "TRUTH_HYSTERESIS_SOURCE",
    "TRUTH_PLANT_SOURCE",
    "ZPETC",
    "DesignModels",
    "DiscretePI",
    "HysteresisIdentification",
    "ILCIteration",
    "ILCResult",
    "InputShaper",
    "LearnedFeedforward",
    "LoopRun",
    "LoopSettings",
    "Notch",
    "PIDesign",
    "PlantIdentification",
    "SineBand",
    "TrackingDesign",
    "TrackingMetrics",
    "TrackingOptions",
    "TrackingResult",
    "cache_directory",
    "check_plant",
    "closed_loop",
    "design_models",
    "design_pi",
    "design_tracking",
    "discrete_plant",
    "discretize_pi",
    "fopdt_tangent",
    "identified_hysteresis",
    "identify_hysteresis_on_stage",
    "identify_plant_on_stage",
    "ilc_learning_design",
    "ilc_noise_floor",
    "ilc_trial_seed",
    "input_shaper",
    "learn_ilc",
    "lightly_damped_pair",
    "loop_poles",
    "noise_rms_estimate",
    "notch",
    "read_learned",
    "read_pi",
    "read_reference",
    "residual_vibration",
    "resonance_notches",
    "run_closed_loop",
    "sine_band",
    "spec_pi",
    "stroke_limits",
    "thesis_pi",
    "thesis_reference",
    "track",
    "tracking_metrics",
    "write_learned",
    "write_pi",
    "ziegler_nichols_pi",
    "zpetc",
]
