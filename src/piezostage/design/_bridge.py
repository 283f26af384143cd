"""Pseudo-rigid-body model of the bridge-type amplifier (thesis 2.4, 2.5, replacing Eq. 2.10-2.21).

The bridge has four identical arms of length l (between hinge centres) at angle alpha to the
stack axis, each with a circular notch hinge at both ends (rotational stiffness K_r, axial
stiffness K_a). By symmetry the input and output blocks only translate. With the input block
moved u along the stack axis and the output block v across it, one arm's relative end
displacement has, along the arm, delta_a = u cos(alpha) + v sin(alpha) (shared by its two
hinges in series, stiffness k_a = K_a / 2) and, across it, delta_n = -u sin(alpha) + v cos(alpha)
= l theta (each hinge turns theta; energy 2 * K_r theta^2 / 2, i.e. stiffness k_r = 2 K_r / l^2).
Minimising the stored energy over v gives, with s = sin(alpha), c = cos(alpha):

    amplification ratio   R_amp = s c (k_a - k_r) / (k_r c^2 + k_a s^2)
    input stiffness       K_in  = k_r k_a / (k_r c^2 + k_a s^2)
                          1/K_in = 2 c^2 / K_a + l^2 s^2 / (2 K_r)

(the thesis's Eq. 2.16 is this compliance with 1/(K_l c^2) for the axial term, see
docs/design.md). R_amp -> cot(alpha) when K_a -> inf or K_r -> 0; its maximum over alpha is at
tan(alpha*) = sqrt(k_r / k_a). Amplification ratio is the change of distance between the output
blocks over the stack elongation (= one output block's motion over one input block's).

Stresses at a stack elongation Delta (Eq. 2.5, 2.9, 2.26): bending K_t 6 K_r theta / (t^2 b),
axial N / (t b) with the hinge axial force N = k_a delta_a, and their sum against
yield / safety factor.
"""

from __future__ import annotations

import math
from dataclasses import field

import numpy as np

from .._frozen import frozen
from .._validate import check_choice, check_positive
from ._geometry import THESIS_DESIGN, BridgeGeometry
from ._hinges import (
    AXIAL_MODELS,
    ROTATION_MODELS,
    axial_compliance,
    check_physical,
    check_validity,
    rotational_compliance,
    stress_concentration,
)
from ._matching import ActuatorMatch, match_actuator
from ._materials import Material, StackActuator, get_material, get_stack

__all__ = [
    "DEFAULT_AXIAL_MODEL",
    "DEFAULT_ROTATION_MODEL",
    "DEFAULT_SAFETY_FACTOR",
    "BridgeAnalysis",
    "analyze_bridge",
    "bridge_arrays",
    "bridge_from_hinges",
    "hinge_loads",
    "hinge_stresses",
    "optimum_angle",
]

DEFAULT_ROTATION_MODEL = "schotborgh"
"""The thesis's choice for K_r (Eq. 2.2)."""
DEFAULT_AXIAL_MODEL = "paros-weisbord"
"""The thesis's choice for K_l (Eq. 2.3, the full Paros-Weisbord axial compliance)."""
DEFAULT_SAFETY_FACTOR = 2.0
"""Safety factor of Eq. (2.26) on the yield strength (the thesis prints none)."""


def bridge_from_hinges(K_r, K_a, alpha, la) -> dict[str, np.ndarray]:
    """Bridge two-port from the hinge stiffnesses (vectorised, no validation).

    Parameters
    ----------
    K_r : float or array
        Rotational stiffness of one hinge, N m/rad.
    K_a : float or array
        Axial stiffness of one hinge, N/m.
    alpha : float or array
        Arm angle, rad.
    la : float or array
        Arm length between hinge centres, m.

    Returns
    -------
    dict
        ``K_r``, ``K_a``, ``k_r`` (= 2 K_r / l^2), ``k_a`` (= K_a / 2), the two-port stiffness
        ``K11``, ``K12``, ``K22`` in (stack elongation, output displacement), N/m, ``ratio``
        (amplification ratio) and ``K_in`` (input stiffness, N/m).
    """
    K_r = np.asarray(K_r, dtype=float)
    K_a = np.asarray(K_a, dtype=float)
    alpha = np.asarray(alpha, dtype=float)
    la = np.asarray(la, dtype=float)
    k_r = 2.0 * K_r / la**2
    k_a = 0.5 * K_a
    s, c = np.sin(alpha), np.cos(alpha)
    K22 = k_r * c**2 + k_a * s**2
    return {
        "K_r": K_r, "K_a": K_a, "k_r": k_r, "k_a": k_a,
        "K11": k_r * s**2 + k_a * c**2,
        "K12": (k_r - k_a) * s * c,
        "K22": K22,
        "ratio": s * c * (k_a - k_r) / K22,
        "K_in": k_r * k_a / K22,
    }


def bridge_arrays(R, t, b, alpha, la, E, *, rotation_model: str = DEFAULT_ROTATION_MODEL,
                  axial_model: str = DEFAULT_AXIAL_MODEL) -> dict[str, np.ndarray]:
    """Vectorised bridge model from the geometry, without validation.

    :func:`bridge_from_hinges` with the hinge stiffnesses of the chosen models; all arguments
    broadcast, so a whole GA population is one call.

    Parameters
    ----------
    R, t, b : float or array
        Notch radius, neck thickness and hinge width, m.
    alpha : float or array
        Arm angle, rad.
    la : float or array
        Arm length between hinge centres, m.
    E : float or array
        Young's modulus, Pa.
    rotation_model, axial_model : str
        Hinge models for K_r and K_a (:data:`ROTATION_MODELS`, :data:`AXIAL_MODELS`).

    Returns
    -------
    dict
        The keys of :func:`bridge_from_hinges` (stiffnesses in N/m or N m/rad, ``ratio``).

    Examples
    --------
    >>> import numpy as np
    >>> from piezostage.design import bridge_arrays
    >>> core = bridge_arrays(3e-3, 0.5e-3, 5e-3, np.radians([5.0, 10.0]), 30e-3, 71e9)
    >>> core["ratio"].shape, bool(core["ratio"][0] > core["ratio"][1])
    ((2,), True)
    """
    K_r = 1.0 / rotational_compliance(R, t, b, E, model=rotation_model)
    K_a = 1.0 / axial_compliance(R, t, b, E, model=axial_model)
    return bridge_from_hinges(K_r, K_a, alpha, la)


def hinge_loads(core: dict, alpha, la, stroke) -> tuple[np.ndarray, np.ndarray]:
    """Hinge rotation and axial force at a stack elongation (vectorised).

    Parameters
    ----------
    core : dict
        Output of :func:`bridge_arrays` or :func:`bridge_from_hinges` (uses ``ratio`` and
        ``k_a``).
    alpha : float or array
        Arm angle, rad.
    la : float or array
        Arm length between hinge centres, m.
    stroke : float or array
        Stack elongation, m (the output unloaded).

    Returns
    -------
    theta : ndarray
        Rotation of each hinge, rad.
    N : ndarray
        Axial force in each hinge, N (> 0 tension).
    """
    u = 0.5 * np.asarray(stroke, dtype=float)
    v = -core["ratio"] * u
    s, c = np.sin(alpha), np.cos(alpha)
    delta_n = -u * s + v * c
    delta_a = u * c + v * s
    return delta_n / la, core["k_a"] * delta_a


def hinge_stresses(R, t, b, theta, N, K_r) -> tuple[np.ndarray, np.ndarray]:
    """Bending stress ``K_t 6 K_r |theta| / (t^2 b)`` and axial stress ``|N| / (t b)``.

    Parameters
    ----------
    R, t, b : float or array
        Notch radius, neck thickness and hinge width, m.
    theta : float or array
        Hinge rotation, rad.
    N : float or array
        Hinge axial force, N.
    K_r : float or array
        Rotational stiffness of the hinge, N m/rad.

    Returns
    -------
    sigma_b, sigma_a : ndarray
        Bending (with the stress concentration K_t) and axial stress, Pa.
    """
    sigma_b = stress_concentration(R, t) * 6.0 * K_r * np.abs(theta) / (np.asarray(t)**2 * b)
    sigma_a = np.abs(N) / (np.asarray(t) * b)
    return sigma_b, sigma_a


def optimum_angle(k_r, k_a):
    """Arm angle ``alpha* = arctan(sqrt(k_r / k_a))`` maximising the amplification ratio.

    For given hinges and arm length; the maximum is ``R_amp* = (k_a - k_r) / (2 sqrt(k_r
    k_a))``.

    Parameters
    ----------
    k_r, k_a : float or array
        The arm's transverse and axial stiffnesses, N/m (``k_r`` and ``k_a`` of
        :func:`bridge_from_hinges`).

    Returns
    -------
    alpha : float or ndarray
        Optimum arm angle, rad.
    ratio : float or ndarray
        The amplification ratio there.

    Examples
    --------
    >>> from piezostage.design import optimum_angle
    >>> alpha, ratio = optimum_angle(1.0, 100.0)  # tan(alpha*) = 0.1
    >>> round(float(alpha), 6), round(float(ratio), 6)
    (0.099669, 4.95)
    """
    k_r = np.asarray(k_r, dtype=float)
    k_a = np.asarray(k_a, dtype=float)
    a = np.arctan(np.sqrt(k_r / k_a))
    r = (k_a - k_r) / (2.0 * np.sqrt(k_r * k_a))
    return (a[()] if a.ndim == 0 else a), (r[()] if r.ndim == 0 else r)


@frozen
class BridgeAnalysis:
    """Figures of one bridge design (SI units; angles in rad).

    Attributes
    ----------
    geometry : BridgeGeometry
        The analysed design.
    material, stack : str
        Names of the material and the stack.
    rotation_model, axial_model : str
        Hinge models used for K_r and K_a.
    youngs_modulus : float
        E of the material, Pa.
    hinge_rotational_stiffness : float
        K_r of one hinge, N m/rad.
    hinge_axial_stiffness : float
        K_a of one hinge, N/m.
    amplification_ratio : float
        Change of distance between the output blocks / stack elongation, output unloaded.
    ideal_ratio : float
        cot(alpha), the rigid-hinge (ideal pin) ratio.
    input_stiffness : float
        K_in = stack force / stack elongation, output unloaded, N/m.
    stiffness_matrix : tuple
        Two-port stiffness ((K11, K12), (K12, K22)) in (stack elongation, output motion), N/m.
    optimum_alpha, optimum_ratio : float
        Arm angle maximising the ratio for these hinges and arm length, and that ratio.
    stroke : float
        Stack elongation at which rotation and stresses are given, m.
    stack_force : float
        K_in * stroke, N.
    hinge_rotation : float
        Rotation of each hinge, rad.
    hinge_axial_force : float
        Axial force in each hinge (> 0 tension), N.
    stress_concentration : float
        K_t of the notch (dimensionless).
    bending_stress, axial_stress, total_stress : float
        Pa; total = bending + axial (Eq. 2.26).
    allowable_stress : float
        yield strength / safety factor, Pa.
    safety_factor : float
        On the yield strength (Eq. 2.26).
    match : ActuatorMatch
        Load line at the stack's full voltage.
    warnings : tuple of str
        Validity-range messages of the hinge models.
    """

    geometry: BridgeGeometry
    material: str
    stack: str
    rotation_model: str
    axial_model: str
    youngs_modulus: float
    hinge_rotational_stiffness: float
    hinge_axial_stiffness: float
    amplification_ratio: float
    ideal_ratio: float
    input_stiffness: float
    stiffness_matrix: tuple[tuple[float, float], tuple[float, float]]
    optimum_alpha: float
    optimum_ratio: float
    stroke: float
    stack_force: float
    hinge_rotation: float
    hinge_axial_force: float
    stress_concentration: float
    bending_stress: float
    axial_stress: float
    total_stress: float
    allowable_stress: float
    safety_factor: float
    match: ActuatorMatch
    warnings: tuple[str, ...] = field(default=())

    @property
    def stress_margin(self) -> float:
        """1 - total / allowable (> 0 when Eq. 2.26 holds)."""
        return 1.0 - self.total_stress / self.allowable_stress

    def as_dict(self) -> dict:
        """JSON-ready figures (SI units, the keys of ``piezostage design analyze --json``).

        Returns
        -------
        dict
            Plain floats, strings and lists: the figures above, the load line's, the geometry.
        """
        g = self.geometry
        m = self.match
        return {
            "amplification_ratio": self.amplification_ratio,
            "ideal_ratio": self.ideal_ratio,
            "input_stiffness": self.input_stiffness,
            "hinge_rotational_stiffness": self.hinge_rotational_stiffness,
            "hinge_axial_stiffness": self.hinge_axial_stiffness,
            "hinge_rotation": self.hinge_rotation,
            "hinge_axial_force": self.hinge_axial_force,
            "stress_concentration": self.stress_concentration,
            "bending_stress": self.bending_stress,
            "axial_stress": self.axial_stress,
            "total_stress": self.total_stress,
            "allowable_stress": self.allowable_stress,
            "stress_margin": self.stress_margin,
            "stroke": self.stroke,
            "stack_force": self.stack_force,
            "working_stroke": m.working_stroke,
            "working_force": m.working_force,
            "output_stroke": m.output_stroke,
            "output_force": m.output_force,
            "payload_mass": m.payload_mass,
            "output_force_lossless": m.output_force_lossless,
            "payload_mass_lossless": m.payload_mass_lossless,
            "output_stiffness": m.output_stiffness,
            "stack_stiffness": m.stack_stiffness,
            "stiffness_ok": m.stiffness_ok,
            "optimum_alpha": self.optimum_alpha,
            "optimum_ratio": self.optimum_ratio,
            "youngs_modulus": self.youngs_modulus,
            "material": self.material,
            "stack": self.stack,
            "rotation_model": self.rotation_model,
            "axial_model": self.axial_model,
            "safety_factor": self.safety_factor,
            "geometry": {"notch_radius": g.notch_radius, "neck_thickness": g.neck_thickness,
                         "width": g.width, "alpha": g.alpha, "arm_length": g.arm_length},
            "warnings": list(self.warnings),
        }


def _resolve(material, stack) -> tuple[Material, StackActuator]:
    mat = get_material(material) if isinstance(material, str) else material
    stk = get_stack(stack) if isinstance(stack, str) else stack
    return mat, stk


def analyze_bridge(geometry: BridgeGeometry = THESIS_DESIGN,
                   material: Material | str = "al5083",
                   stack: StackActuator | str = "pst150-10x10-20", *,
                   rotation_model: str = DEFAULT_ROTATION_MODEL,
                   axial_model: str = DEFAULT_AXIAL_MODEL,
                   stroke: float | None = None,
                   safety_factor: float = DEFAULT_SAFETY_FACTOR,
                   strict: bool = False) -> BridgeAnalysis:
    """Analyse a bridge-type amplifier with the pseudo-rigid-body model.

    Parameters
    ----------
    geometry : BridgeGeometry
        R, t, b, alpha, l_a (SI, rad).
    material : Material or str
        Mechanism material (name from :data:`MATERIALS` or an object).
    stack : StackActuator or str
        Piezo stack (name from :data:`STACKS` or an object).
    rotation_model : str
        Hinge model for K_r, one of :data:`ROTATION_MODELS`.
    axial_model : str
        Hinge model for K_a, one of :data:`AXIAL_MODELS`.
    stroke : float, optional
        Stack elongation at which the hinge rotation and stresses are evaluated, m. Default:
        the working stroke of the stack at full voltage in this mechanism (the load line).
    safety_factor : float
        Allowable stress is the yield strength over this (Eq. 2.26).
    strict : bool
        Raise instead of warning when t/R is outside a hinge model's validity range.

    Returns
    -------
    BridgeAnalysis
        Ratio, stiffnesses, hinge loads and stresses, load line; ``warnings`` lists the hinge
        models' validity-range messages.

    Examples
    --------
    The thesis's design (Table 2.6) in Al 5083 with the PST 150 stack:

    >>> from piezostage.design import THESIS_DESIGN, analyze_bridge
    >>> a = analyze_bridge(THESIS_DESIGN, "al5083", "pst150-10x10-20")
    >>> print(f"ratio {a.amplification_ratio:.2f} (cot(alpha) {a.ideal_ratio:.2f}), "
    ...       f"K_in {a.input_stiffness / 1e6:.2f} N/um")
    ratio 10.44 (cot(alpha) 10.99), K_in 2.35 N/um
    >>> print(f"output stroke {a.match.output_stroke * 1e6:.0f} um, "
    ...       f"stress margin {a.stress_margin:.2f}")
    output stroke 270 um, stress margin 0.08
    """
    check_choice("rotation_model", rotation_model, ROTATION_MODELS)
    check_choice("axial_model", axial_model, AXIAL_MODELS)
    check_positive("safety_factor", safety_factor)
    mat, stk = _resolve(material, stack)
    g = geometry
    msgs = check_validity(rotation_model, g.t_over_r, strict=strict)
    if axial_model != rotation_model:
        msgs += check_validity(axial_model, g.t_over_r, strict=strict)
    E = mat.youngs_modulus
    core = bridge_arrays(g.notch_radius, g.neck_thickness, g.width, g.alpha, g.arm_length, E,
                         rotation_model=rotation_model, axial_model=axial_model)
    check_physical(rotation_model, g.t_over_r, float(1.0 / core["K_r"]))
    check_physical(axial_model, g.t_over_r, float(1.0 / core["K_a"]))
    K = np.array([[core["K11"], core["K12"]], [core["K12"], core["K22"]]], dtype=float)
    match = match_actuator(stk, K)
    if stroke is None:
        stroke = match.working_stroke
    else:
        check_positive("stroke", stroke, unit="m", allow_zero=True)
    theta, N = hinge_loads(core, g.alpha, g.arm_length, stroke)
    sigma_b, sigma_a = hinge_stresses(g.notch_radius, g.neck_thickness, g.width, theta, N,
                                      core["K_r"])
    a_opt, r_opt = optimum_angle(core["k_r"], core["k_a"])
    k_in = float(core["K_in"])
    return BridgeAnalysis(
        geometry=g, material=mat.name, stack=stk.name,
        rotation_model=rotation_model, axial_model=axial_model,
        youngs_modulus=E,
        hinge_rotational_stiffness=float(core["K_r"]),
        hinge_axial_stiffness=float(core["K_a"]),
        amplification_ratio=float(core["ratio"]),
        ideal_ratio=1.0 / math.tan(g.alpha),
        input_stiffness=k_in,
        stiffness_matrix=((float(K[0, 0]), float(K[0, 1])), (float(K[1, 0]), float(K[1, 1]))),
        optimum_alpha=float(a_opt), optimum_ratio=float(r_opt),
        stroke=float(stroke), stack_force=k_in * float(stroke),
        hinge_rotation=float(theta), hinge_axial_force=float(N),
        stress_concentration=float(stress_concentration(g.notch_radius, g.neck_thickness)),
        bending_stress=float(sigma_b), axial_stress=float(sigma_a),
        total_stress=float(sigma_b + sigma_a),
        allowable_stress=mat.yield_strength / safety_factor,
        safety_factor=float(safety_factor),
        match=match,
        warnings=tuple(msgs),
    )

