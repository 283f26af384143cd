"""Mechanism design (thesis chapter 2).

Materials and actuators, hinge compliance models, the bridge-type amplifier, actuator matching,
the decision matrix and GA optimisation.

Examples
--------
>>> from piezostage.design import THESIS_DESIGN, analyze_bridge
>>> round(analyze_bridge(THESIS_DESIGN).amplification_ratio, 2)
10.44
"""

from ._bridge import (
    DEFAULT_AXIAL_MODEL,
    DEFAULT_ROTATION_MODEL,
    DEFAULT_SAFETY_FACTOR,
    BridgeAnalysis,
    analyze_bridge,
    bridge_arrays,
    bridge_from_hinges,
    hinge_loads,
    hinge_stresses,
    optimum_angle,
)
from ._decision import THESIS_DECISION, DecisionMatrix, DecisionResult, load_decision_toml
from ._geometry import THESIS_DESIGN, BridgeGeometry
from ._hinges import (
    AXIAL_MODELS,
    HINGE_MODELS,
    ROTATION_MODELS,
    HingeCompliance,
    HingeModel,
    HingeValidityWarning,
    axial_compliance,
    hinge_compliance,
    rotational_compliance,
    shear_compliance,
    stress_concentration,
)
from ._matching import STANDARD_GRAVITY, ActuatorMatch, match_actuator
from ._materials import (
    MATERIALS,
    STACKS,
    Material,
    StackActuator,
    get_material,
    get_stack,
    load_materials_toml,
)
from ._optimize import (
    THESIS_BOUNDS,
    DesignBounds,
    OptimizationResult,
    max_output_stroke,
    optimize_bridge,
)

__all__ = [
    "AXIAL_MODELS",
    "DEFAULT_AXIAL_MODEL",
    "DEFAULT_ROTATION_MODEL",
    "DEFAULT_SAFETY_FACTOR",
    "HINGE_MODELS",
    "MATERIALS",
    "ROTATION_MODELS",
    "STACKS",
    "STANDARD_GRAVITY",
    "THESIS_BOUNDS",
    "THESIS_DECISION",
    "THESIS_DESIGN",
    "ActuatorMatch",
    "BridgeAnalysis",
    "BridgeGeometry",
    "DecisionMatrix",
    "DecisionResult",
    "DesignBounds",
    "HingeCompliance",
    "HingeModel",
    "HingeValidityWarning",
    "Material",
    "OptimizationResult",
    "StackActuator",
    "analyze_bridge",
    "axial_compliance",
    "bridge_arrays",
    "bridge_from_hinges",
    "get_material",
    "get_stack",
    "hinge_compliance",
    "hinge_loads",
    "hinge_stresses",
    "load_decision_toml",
    "load_materials_toml",
    "match_actuator",
    "max_output_stroke",
    "optimize_bridge",
    "optimum_angle",
    "rotational_compliance",
    "shear_compliance",
    "stress_concentration",
]
