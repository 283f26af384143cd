"""Compliance of circular notch flexure hinges (thesis 2.3, Eq. 2.2-2.4, Fig. 2.9).

A hinge of notch radius R, neck thickness t and out-of-plane width b has the thickness profile

    h(x) = t + 2 R - 2 sqrt(R^2 - x^2),   |x| <= R.

Euler-Bernoulli beam theory gives its three compliances as integrals over the profile:

    rotational   alpha_z / M_z = 12 / (E b) * int dx / h^3                     rad/(N m)
    axial        dx / F_x      =  1 / (E b) * int dx / h                       m/N
    shear        dy / F_y      = 12 / (E b) * int (R - x)^2 / h^3 dx           m/N

(the shear compliance is the end deflection under an end force, bending only, as in Paros and
Weisbord's Eq. 2.4). Models:

``exact``
    the integrals by adaptive quadrature; the reference the others are tested against.
``paros-weisbord``
    Paros and Weisbord (1965) full closed forms, Eq. 2.3 (axial), Eq. 2.4 (shear), and the
    rotational form whose f(beta) is Eq. 2.8 (the thesis prints its arctan argument as
    sqrt((2 + beta)/(2 beta + beta^2)); the right one is sqrt((2 + beta)/beta)).
``paros-weisbord-simplified``
    their thin-hinge limits: alpha/M = 9 pi sqrt(R) / (2 E b t^(5/2)),
    dx/F = (pi sqrt(R/t) - 2.57) / (E b), dy/F = R^2 alpha/M.
``schotborgh``
    Schotborgh et al. (2005) FEM fit of the rotational stiffness, Eq. 2.2 (rotation only).
``wu-zhou``
    Wu and Zhou (2002) closed forms in s = R/t (rotation and axial).

References
----------
J. M. Paros, L. Weisbord, "How to design flexure hinges", Machine Design 37 (1965) 151-156.
W. O. Schotborgh, F. G. M. Kokkeler, H. Tragter, F. J. A. M. van Houten, "Dimensionless design
graphs for flexure elements and a comparison between three flexure elements", Precision
Engineering 29 (2005) 41-47.
Y. Wu, Z. Zhou, "Design calculations for flexure hinges", Review of Scientific Instruments 73
(2002) 3101-3106.
Y. K. Yong, T.-F. Lu, D. C. Handley, "Review of circular flexure hinge design equations and
derivation of empirical formulations", Precision Engineering 32 (2008) 63-70.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_choice, check_positive

__all__ = [
    "AXIAL_MODELS",
    "HINGE_MODELS",
    "ROTATION_MODELS",
    "HingeCompliance",
    "HingeModel",
    "HingeValidityWarning",
    "axial_compliance",
    "check_physical",
    "check_validity",
    "hinge_compliance",
    "rotational_compliance",
    "shear_compliance",
    "stress_concentration",
]


class HingeValidityWarning(UserWarning):
    """A hinge model is used outside the t/R range its authors give it."""


@frozen
class HingeModel:
    """What a hinge model provides and where it is valid.

    Attributes
    ----------
    name : str
        Key in :data:`HINGE_MODELS`.
    t_over_r_min, t_over_r_max : float
        Validity range of t/R (closed ends).
    provides : tuple of str
        Subset of ``("rotational", "axial", "shear")``.
    reference : str
        Where the model comes from.
    """

    name: str
    t_over_r_min: float
    t_over_r_max: float
    provides: tuple[str, ...]
    reference: str

    def valid_range_text(self) -> str:
        """Return the validity range in words.

        Returns
        -------
        str
            ``"min <= t/R <= max"``.
        """
        return f"{self.t_over_r_min:g} <= t/R <= {self.t_over_r_max:g}"


# t < 2R always; the Euler-Bernoulli forms are mathematically defined up to t/R -> 2 but the
# beam assumption (and FEM agreement) degrades with thickness (Yong et al. 2008).
_EB_RANGE = (0.0, 2.0)

HINGE_MODELS: dict[str, HingeModel] = {
    "exact": HingeModel("exact", *_EB_RANGE, ("rotational", "axial", "shear"),
                        "Euler-Bernoulli integrals over the notch profile (quadrature)"),
    "paros-weisbord": HingeModel("paros-weisbord", *_EB_RANGE, ("rotational", "axial", "shear"),
                                 "Paros & Weisbord (1965) full equations; thesis Eq. 2.3, 2.4, 2.8"),
    "paros-weisbord-simplified": HingeModel(
        "paros-weisbord-simplified", 0.0, 0.2, ("rotational", "axial", "shear"),
        "Paros & Weisbord (1965) thin-hinge (t << R) equations; range is ours: rotation within "
        "3 %, axial within 10 % of the full equations for t/R <= 0.2"),
    "schotborgh": HingeModel("schotborgh", 0.05, 0.65, ("rotational",),
                             "Schotborgh et al. (2005) FEM fit; thesis Eq. 2.2"),
    "wu-zhou": HingeModel("wu-zhou", *_EB_RANGE, ("rotational", "axial"),
                          "Wu & Zhou (2002) closed forms, Rev. Sci. Instrum. 73, 3101"),
}

ROTATION_MODELS = tuple(HINGE_MODELS)
AXIAL_MODELS = tuple(k for k, m in HINGE_MODELS.items() if "axial" in m.provides)

# Schotborgh's fit, Eq. 2.2: K = E b t^2 / 12 * (c0 + c1 sqrt(beta) + c2 beta), beta = t / 2R.
# c0 is printed -0.0089 in the thesis; with -0.0089 the fit meets the exact integral for thin
# hinges (within 1.4 % for 0.01 <= t/R <= 0.1), with +0.0089 it would be 10 % stiffer than the
# exact solution at t/R = 0.05 (see docs/design.md).
SCHOTBORGH_COEFFICIENTS = (-0.0089, 1.3556, -0.5227)


@frozen
class HingeCompliance:
    """Compliances of one circular notch hinge (SI).

    Attributes
    ----------
    rotational : float
        alpha_z / M_z, rad/(N m).
    axial : float
        Delta x / F_x along the hinge axis, m/N (NaN if the model does not give it).
    shear : float
        Delta y / F_y, end deflection under an end force, m/N (NaN if not given).
    model : str
        The hinge model used.
    t_over_r : float
        t / R of the hinge.
    in_range : bool
        Whether t/R is within the model's validity range.
    valid_range : tuple of float
        (min, max) of t/R.
    reference : str
        Where the model comes from.
    """

    rotational: float
    axial: float
    shear: float
    model: str
    t_over_r: float
    in_range: bool
    valid_range: tuple[float, float]
    reference: str

    @property
    def rotational_stiffness(self) -> float:
        """K_r = 1 / rotational compliance, N m/rad."""
        return 1.0 / self.rotational

    @property
    def axial_stiffness(self) -> float:
        """K_a = 1 / axial compliance, N/m."""
        return 1.0 / self.axial

    @property
    def shear_stiffness(self) -> float:
        """1 / shear compliance, N/m."""
        return 1.0 / self.shear


def _check_hinge(R: float, t: float, b: float, E: float) -> None:
    check_positive("R", R, unit="m")
    check_positive("t", t, unit="m")
    check_positive("b", b, unit="m")
    check_positive("E", E, unit="Pa")
    if t >= 2.0 * R:
        raise ParameterError("t", t, f"0 < t < 2 R = {2 * R:.6g} m (t >= 2R leaves no notch)",
                             unit="m")


def check_validity(model: str, t_over_r, *, strict: bool, name: str = "t/R") -> list[str]:
    """Warn (or raise with ``strict``) when t/R is outside ``model``'s range.

    Parameters
    ----------
    model : str
        Key in :data:`HINGE_MODELS`.
    t_over_r : float
        t / R of the hinge.
    strict : bool
        Raise :class:`ParameterError` instead of warning with :class:`HingeValidityWarning`.
    name : str
        Parameter name in the message.

    Returns
    -------
    list of str
        The warning messages (empty when in range).
    """
    m = HINGE_MODELS[model]
    tr = float(t_over_r)
    if m.t_over_r_min <= tr <= m.t_over_r_max:
        return []
    valid = f"{m.valid_range_text()} for the {model} hinge model"
    if strict:
        raise ParameterError(name, tr, valid)
    msg = f"{name} = {tr:.4g} is outside {valid}; its result is an extrapolation"
    warnings.warn(msg, HingeValidityWarning, stacklevel=3)
    return [msg]


def check_physical(model: str, t_over_r: float, *compliances: float) -> None:
    """Refuse (always, strict or not) a t/R where a model's compliance is not positive.

    Schotborgh's fit is not positive below t/R ~ 8.6e-5, the simplified axial form above ~1.49.

    Parameters
    ----------
    model : str
        Key in :data:`HINGE_MODELS`.
    t_over_r : float
        t / R of the hinge.
    *compliances : float
        The model's compliances there (NaN ones are ignored).
    """
    if any(not c > 0 for c in compliances if not math.isnan(c)):
        m = HINGE_MODELS[model]
        raise ParameterError("t/R", float(t_over_r),
                             f"{m.valid_range_text()} for the {model} hinge model (its "
                             "compliance is not positive at this t/R)")


# ---------------------------------------------------------------- vectorised model formulas


def _exact_integral(R: float, t: float, kind: str) -> float:
    """Integrate over the notch profile by adaptive quadrature (per unit E b).

    ``int dx/h^3`` (``"i3"``), ``int dx/h`` (``"i1"``) or ``int x^2/h^3 dx`` (``"i3x2"``) over
    ``|x| <= R``.
    """
    def h(x: float) -> float:
        return t + 2.0 * R - 2.0 * math.sqrt(max(R * R - x * x, 0.0))

    integrand = {"i3": lambda x: h(x) ** -3, "i1": lambda x: 1.0 / h(x),
                 "i3x2": lambda x: x * x * h(x) ** -3}[kind]
    # symmetric integrands: integrate over [0, R] and double; the peak at x = 0 has width
    # sqrt(R t), so give quad that breakpoint
    from scipy.integrate import quad  # here, not at import: `piezostage --help` stays fast

    pts = [min(math.sqrt(R * t), 0.5 * R)]
    return 2.0 * quad(integrand, 0.0, R, epsabs=0.0, epsrel=1e-12, limit=400, points=pts)[0]


def _exact(R, t, kind: str):
    return np.vectorize(lambda r, tt: _exact_integral(float(r), float(tt), kind),
                        otypes=[float])(R, t)


def _pw_f(beta):
    """f(beta) of Eq. 2.8 with the arctan argument sqrt((2 + beta) / beta)."""
    q = 2.0 * beta + beta**2
    return (1.0 / q) * ((3.0 + 4.0 * beta + 2.0 * beta**2) / ((1.0 + beta) * q)
                        + 6.0 * (1.0 + beta) / q**1.5 * np.arctan(np.sqrt((2.0 + beta) / beta)))


def _pw_axial_bracket(beta):
    """Eq. 2.3 bracket at gamma = 1 + beta (the whole semicircular notch)."""
    q = 2.0 * beta + beta**2
    return -np.pi / 2.0 + 2.0 * (1.0 + beta) / np.sqrt(q) * np.arctan(np.sqrt((2.0 + beta) / beta))


def _pw_shear_bracket(beta):
    """Curly bracket of Eq. 2.4 at theta_m = pi/2 (it is negative)."""
    q = 2.0 * beta + beta**2
    g = 1.0 + beta
    return ((g / g**2 - (2.0 + g**2 / q) / g)
            + (4.0 * g / np.sqrt(q) - 2.0 * g / q**1.5) * np.arctan(np.sqrt((2.0 + beta) / beta))
            - np.pi)


def rotational_compliance(R, t, b, E, *, model: str = "exact"):
    """Rotational compliance alpha_z/M_z of a circular notch hinge, rad/(N m).

    Array-valued (broadcasts over ``R, t, b, E``); no validity checks (see
    :func:`hinge_compliance`).

    Parameters
    ----------
    R, t, b : float or array
        Notch radius, neck thickness, width, m.
    E : float or array
        Young's modulus, Pa.
    model : str
        One of :data:`ROTATION_MODELS`.

    Returns
    -------
    float or ndarray
        alpha_z / M_z, rad/(N m); broadcast shape of the arguments.

    Examples
    --------
    >>> import numpy as np
    >>> from piezostage.design import rotational_compliance
    >>> t = np.array([0.3e-3, 0.6e-3])  # a thicker neck is stiffer
    >>> np.round(rotational_compliance(3e-3, t, 5e-3, 71e9, model="schotborgh"), 4)
    array([1.401 , 0.2555])
    """
    R, t, b, E = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (R, t, b, E)))
    beta = t / (2.0 * R)
    if model == "exact":
        out = 12.0 / (E * b) * _exact(R, t, "i3")
    elif model == "paros-weisbord":
        out = 3.0 / (2.0 * E * b * R**2) * _pw_f(beta)
    elif model == "paros-weisbord-simplified":
        out = 9.0 * np.pi * np.sqrt(R) / (2.0 * E * b * t**2.5)
    elif model == "schotborgh":
        c0, c1, c2 = SCHOTBORGH_COEFFICIENTS
        out = 1.0 / (E * b * t**2 / 12.0 * (c0 + c1 * np.sqrt(beta) + c2 * beta))
    elif model == "wu-zhou":
        s = R / t
        out = 12.0 / (E * b * R**2) * (
            2.0 * s**3 * (6.0 * s**2 + 4.0 * s + 1.0) / ((2.0 * s + 1.0) * (4.0 * s + 1.0) ** 2)
            + 12.0 * s**4 * (2.0 * s + 1.0) / (4.0 * s + 1.0) ** 2.5
            * np.arctan(np.sqrt(4.0 * s + 1.0)))
    else:
        raise ParameterError("rotation_model", model, "one of: " + ", ".join(ROTATION_MODELS))
    return out[()] if out.ndim == 0 else out


def axial_compliance(R, t, b, E, *, model: str = "exact"):
    """Axial compliance dx/F_x of a circular notch hinge, m/N (array-valued, no checks).

    Parameters
    ----------
    R, t, b : float or array
        Notch radius, neck thickness, width, m.
    E : float or array
        Young's modulus, Pa.
    model : str
        One of :data:`AXIAL_MODELS` (Schotborgh's fit has no axial form).

    Returns
    -------
    float or ndarray
        dx / F_x, m/N; broadcast shape of the arguments.
    """
    R, t, b, E = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (R, t, b, E)))
    beta = t / (2.0 * R)
    if model == "exact":
        out = _exact(R, t, "i1") / (E * b)
    elif model == "paros-weisbord":
        out = _pw_axial_bracket(beta) / (E * b)
    elif model == "paros-weisbord-simplified":
        out = (np.pi * np.sqrt(R / t) - 2.57) / (E * b)
    elif model == "wu-zhou":
        s = R / t
        out = (2.0 * (2.0 * s + 1.0) / np.sqrt(4.0 * s + 1.0) * np.arctan(np.sqrt(4.0 * s + 1.0))
               - np.pi / 2.0) / (E * b)
    else:
        raise ParameterError("axial_model", model, "one of: " + ", ".join(AXIAL_MODELS))
    return out[()] if out.ndim == 0 else out


def shear_compliance(R, t, b, E, *, model: str = "exact"):
    """Shear (transverse) compliance dy/F_y of a circular notch hinge, m/N.

    End deflection under an end force with the other end clamped, bending only (Eq. 2.4).

    Parameters
    ----------
    R, t, b : float or array
        Notch radius, neck thickness, width, m.
    E : float or array
        Young's modulus, Pa.
    model : str
        One of :data:`HINGE_MODELS`.

    Returns
    -------
    float or ndarray
        dy / F_y, m/N; NaN for models that do not give it (``schotborgh``, ``wu-zhou``).
    """
    R, t, b, E = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (R, t, b, E)))
    beta = t / (2.0 * R)
    if model == "exact":
        out = 12.0 / (E * b) * (R**2 * _exact(R, t, "i3") + _exact(R, t, "i3x2"))
    elif model == "paros-weisbord":
        out = (R**2 * rotational_compliance(R, t, b, E, model="paros-weisbord")
               - 3.0 / (2.0 * E * b) * _pw_shear_bracket(beta))
    elif model == "paros-weisbord-simplified":
        out = R**2 * rotational_compliance(R, t, b, E, model="paros-weisbord-simplified")
    elif model in HINGE_MODELS:
        out = np.full(R.shape, np.nan)
    else:
        raise ParameterError("model", model, "one of: " + ", ".join(HINGE_MODELS))
    return out[()] if np.ndim(out) == 0 else out


def hinge_compliance(R: float, t: float, b: float, E: float, *, model: str = "exact",
                     strict: bool = False) -> HingeCompliance:
    """Rotational, axial and shear compliance of one circular notch hinge.

    Parameters
    ----------
    R : float
        Notch radius, m.
    t : float
        Neck (minimum) thickness, m, ``0 < t < 2 R``.
    b : float
        Out-of-plane width, m.
    E : float
        Young's modulus, Pa.
    model : str
        One of :data:`HINGE_MODELS` (see the module docstring).
    strict : bool
        Outside the model's t/R range raise :class:`ParameterError` instead of warning
        (:class:`HingeValidityWarning`).

    Returns
    -------
    HingeCompliance
        Compliances the model does not provide are NaN.

    Examples
    --------
    Paros and Weisbord's full equations are the Euler-Bernoulli integrals in closed form:

    >>> from piezostage.design import hinge_compliance
    >>> exact = hinge_compliance(3e-3, 0.5e-3, 5e-3, 71e9, model="exact")
    >>> pw = hinge_compliance(3e-3, 0.5e-3, 5e-3, 71e9, model="paros-weisbord")
    >>> print(f"{exact.rotational_stiffness:.4f} {pw.rotational_stiffness:.4f} N m/rad")
    2.6188 2.6188 N m/rad
    """
    _check_hinge(R, t, b, E)
    check_choice("model", model, HINGE_MODELS)
    m = HINGE_MODELS[model]
    tr = t / R
    msgs = check_validity(model, tr, strict=strict)
    rot = float(rotational_compliance(R, t, b, E, model=model))
    ax = float(axial_compliance(R, t, b, E, model=model)) if "axial" in m.provides else math.nan
    sh = float(shear_compliance(R, t, b, E, model=model))
    check_physical(model, tr, rot, ax)
    return HingeCompliance(rotational=rot, axial=ax, shear=sh, model=model, t_over_r=tr,
                           in_range=not msgs, valid_range=(m.t_over_r_min, m.t_over_r_max),
                           reference=m.reference)


def stress_concentration(R, t):
    """Stress-concentration factor ``K_t = (1 + beta)^(9/20)``, ``beta = t / 2R``, in bending.

    Of a circular notch (thesis Eq. 2.6, 2.23, after Ling 1952 / Frocht; as used by Smith
    2000).

    Parameters
    ----------
    R, t : float or array
        Notch radius and neck thickness, m.

    Returns
    -------
    float or ndarray
        K_t (dimensionless, >= 1).
    """
    beta = np.asarray(t, dtype=float) / (2.0 * np.asarray(R, dtype=float))
    out = (1.0 + beta) ** 0.45
    return out[()] if out.ndim == 0 else out
