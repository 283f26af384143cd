"""The report's steps in thesis order (each a section of ``report.html``)."""

from __future__ import annotations

from ._reproduce import STEPS, Step
from ._sec_control import pi_zpetc_section, ranking_section, tracking_section
from ._sec_design import bridge_section, mechanism_section, optimisation_section
from ._sec_fem import fem_section, verification_section
from ._sec_identification import hysteresis_section, identification_section
from ._sec_stage import stage_section

__all__ = ["register_steps"]


def register_steps() -> None:
    """Fill :data:`STEPS` once, in the order of the thesis."""
    if STEPS:
        return
    STEPS.extend([
        Step("virtual_stage", "The virtual stage", stage_section),
        Step("mechanism_choice", "Mechanism choice (Table 2.1)", mechanism_section),
        Step("bridge_model", "Bridge model and load line (Table 2.2, Fig. 2.21)", bridge_section),
        Step("optimisation", "GA optimisation (2.6)", optimisation_section),
        Step("fem", "Finite-element validation (2.8)", fem_section),
        Step("identification", "Identification (3.2)", identification_section),
        Step("hysteresis", "Bouc-Wen hysteresis (3.3, 3.4)", hysteresis_section),
        Step("pi_zpetc", "PI design and ZPETC (3.5, 3.6)", pi_zpetc_section),
        Step("tracking", "Tracking with the four architectures (3.7)", tracking_section),
        Step("tracking_ranking", "Tracking ranking over seeds and twin variations (3.7)",
             ranking_section),
        Step("design_verification", "Design verification (3.8)", verification_section),
    ])


register_steps()
