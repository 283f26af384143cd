"""Finite-element validation of the amplifier (thesis 2.8).

gmsh geometry, scikit-fem statics, modes and harmonic response, verification cases, convergence
and comparison with the pseudo-rigid-body model (PRBM). See :func:`static_analysis` for an
example.
"""

from ._dynamics import (
    IDENTIFIED_DAMPING_RATIO,
    HarmonicResult,
    ModalResult,
    harmonic_analysis,
    modal_analysis,
    payload_for_frequency,
    working_mode,
)
from ._layout import BridgeLayout, FemLayout, bridge_layout
from ._mesh import (
    FemError,
    FemMesh,
    check_mesh_memory,
    mesh_bridge,
    mesh_notch_hinge,
    mesh_rectangle,
)
from ._static import StaticResult, build_bridge_mesh, static_analysis
from ._studies import (
    COMPARED_MODELS,
    ComparisonResult,
    ConvergenceResult,
    convergence_study,
    prbm_comparison,
    sample_designs,
)
from ._verify import (
    CantileverResult,
    HingeResult,
    beam_integral_compliance,
    cantilever,
    notch_hinge_compliance,
)

__all__ = [
    "COMPARED_MODELS",
    "IDENTIFIED_DAMPING_RATIO",
    "BridgeLayout",
    "CantileverResult",
    "ComparisonResult",
    "ConvergenceResult",
    "FemError",
    "FemLayout",
    "FemMesh",
    "HarmonicResult",
    "HingeResult",
    "ModalResult",
    "StaticResult",
    "beam_integral_compliance",
    "bridge_layout",
    "build_bridge_mesh",
    "cantilever",
    "check_mesh_memory",
    "convergence_study",
    "harmonic_analysis",
    "mesh_bridge",
    "mesh_notch_hinge",
    "mesh_rectangle",
    "modal_analysis",
    "notch_hinge_compliance",
    "payload_for_frequency",
    "prbm_comparison",
    "sample_designs",
    "static_analysis",
    "working_mode",
]
