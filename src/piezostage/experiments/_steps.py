"""The report's steps in thesis order (each a section of ``report.html``).

They form a checked :class:`~piezostage.experiments.Pipeline`: a step's keyword parameters are
the outputs of earlier steps it needs (see each ``*Outputs`` dataclass).
"""

from __future__ import annotations

from ._reproduce import Pipeline, Step
from ._sec_control import DesignOutputs, pi_zpetc_section, ranking_section, tracking_section
from ._sec_design import BridgeOutputs, bridge_section, mechanism_section, optimisation_section
from ._sec_fem import FemOutputs, fem_section, verification_section
from ._sec_identification import (
    HysteresisOutputs,
    IdentificationOutputs,
    hysteresis_section,
    identification_section,
)
from ._sec_stage import StageOutputs, stage_section

__all__ = ["BESIDE", "STEPS"]

STEPS = Pipeline([
    Step("virtual_stage", "The virtual stage", stage_section, StageOutputs),
    Step("mechanism_choice", "Mechanism choice (Table 2.1)", mechanism_section),
    Step("bridge_model", "Bridge model and load line (Table 2.2, Fig. 2.21)", bridge_section,
         BridgeOutputs),
    Step("optimisation", "GA optimisation (2.6)", optimisation_section),
    Step("fem", "Finite-element validation (2.8)", fem_section, FemOutputs),
    Step("identification", "Identification (3.2)", identification_section,
         IdentificationOutputs),
    Step("hysteresis", "Bouc-Wen hysteresis (3.3, 3.4)", hysteresis_section, HysteresisOutputs),
    Step("pi_zpetc", "PI design and ZPETC (3.5, 3.6)", pi_zpetc_section, DesignOutputs),
    Step("tracking", "Tracking with the four architectures (3.7)", tracking_section),
    Step("tracking_ranking", "Tracking ranking over seeds and twin variations (3.7)",
         ranking_section),
    Step("design_verification", "Design verification (3.8)", verification_section),
])
"""The whole thesis, in order (checked when this module is imported)."""

BESIDE = frozenset({"mechanism_choice", "bridge_model", "optimisation", "fem", "hysteresis",
                    "tracking_ranking"})
"""The steps :func:`~piezostage.experiments.reproduce` computes in a second process with
``jobs=2``: the design, FEM, hysteresis and ranking sections, which take nothing from the
others (the hysteresis model first: the control design waits for it); the twin's, the
identification's and the control sections stay in the main process (about half the CPU each,
figures included)."""
