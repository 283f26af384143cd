"""Verification cases of the finite-element pipeline (gmsh -> skfem -> solve), with references.

* :func:`cantilever` -- an end-loaded cantilever (parabolic shear traction on the free end,
  fully clamped root) against Euler-Bernoulli ``P L^3 / (3 E I)`` and Timoshenko
  ``P L^3 / (3 E I) + P L / (kappa G A)`` with kappa = 5/6 (plane stress, rectangular section).
* :func:`notch_hinge_compliance` -- one circular notch hinge (|x| <= R) between full-thickness
  extensions (clamped at one end, a pure moment as a linear traction on the other); the FEM
  compliance is the relative least-squares rotation of the sections x = -R and x = +R per unit
  moment, against the Euler-Bernoulli integral
  ``alpha_z / M_z = 12 / (E b) int_{-R}^{R} dx / h(x)^3``, ``h = t + 2R - 2 sqrt(R^2 - x^2)``.
  The beam integral neglects the spreading of the bending stress into the thick parts and the
  shear, so the FEM is more compliant, by more as t/R grows (Yong, Lu and Handley, Precision
  Engineering 32 (2008) 63-70, Fig. 2.10 of the thesis).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import quad

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_positive
from ._mesh import mesh_notch_hinge, mesh_rectangle
from ._problem import elastic_form, lame

__all__ = ["CantileverResult", "HingeResult", "beam_integral_compliance", "cantilever",
           "notch_hinge_compliance"]


@frozen
class CantileverResult:
    """Tip deflection of a cantilever by FEM and by beam theories.

    Attributes
    ----------
    fem : float
        Mean vertical displacement of the loaded end face, m.
    euler_bernoulli : float
        ``P L^3 / (3 E I)``, m.
    timoshenko : float
        Euler-Bernoulli plus the shear deflection ``P L / (k G A)``, k = 5/6, m.
    n_nodes : int
        Nodes of the quadratic mesh.
    """

    fem: float
    euler_bernoulli: float
    timoshenko: float
    n_nodes: int


@frozen
class HingeResult:
    """Rotational compliance of one notch hinge, rad/(N m).

    Attributes
    ----------
    fem : float
        Least-squares rotation of the loaded face per unit moment.
    beam_integral : float
        Euler-Bernoulli integral (the "exact" hinge model).
    t_over_r : float
        t / R of the hinge.
    n_nodes : int
        Nodes of the quadratic mesh.
    """

    fem: float
    beam_integral: float
    t_over_r: float
    n_nodes: int

    @property
    def excess(self) -> float:
        """Relative excess ``fem / beam_integral - 1`` (> 0: the FEM hinge is more compliant)."""
        return self.fem / self.beam_integral - 1.0


def cantilever(*, length: float = 0.1, height: float = 0.01, thickness: float = 0.005,
               youngs_modulus: float = 70e9, poisson_ratio: float = 0.3, load: float = 100.0,
               element_size: float | None = None) -> CantileverResult:
    """End-loaded plane-stress cantilever ``[0, L] x [-H/2, H/2]``, clamped at x = 0.

    Parameters
    ----------
    length, height, thickness : float
        L, H and the out-of-plane thickness b, m.
    youngs_modulus, poisson_ratio : float
        E (Pa), nu.
    load : float
        Total end shear force P, N, as the parabolic traction ``3P/(2bH) (1 - (2y/H)^2)``.
    element_size : float, optional
        Element size, m (default H/4).

    Returns
    -------
    CantileverResult
        FEM tip deflection beside the Euler-Bernoulli and Timoshenko values, m.

    Examples
    --------
    The FEM tip deflection lies between Euler-Bernoulli (no shear) and Timoshenko:

    >>> from piezostage.fem import cantilever
    >>> c = cantilever(length=0.1, height=0.01, load=100.0)
    >>> print(f"{c.euler_bernoulli * 1e3:.4f} < {c.fem * 1e3:.4f} < {c.timoshenko * 1e3:.4f} mm")
    1.1429 < 1.1494 < 1.1518 mm
    """
    from scipy.sparse.linalg import spsolve
    from skfem import Basis, ElementTriP2, ElementVector, FacetBasis, LinearForm

    L = check_positive("length", length, unit="m")
    H = check_positive("height", height, unit="m")
    b = check_positive("thickness", thickness, unit="m")
    E = check_positive("youngs_modulus", youngs_modulus, unit="Pa")
    nu = float(poisson_ratio)
    if not 0.0 <= nu < 0.5:
        raise ParameterError("poisson_ratio", nu, "[0, 0.5)")
    size = element_size if element_size is not None else H / 4.0
    fm = mesh_rectangle(L, H, size=size)
    mesh = fm.mesh
    e = ElementVector(ElementTriP2())
    basis = Basis(mesh, e)
    K = elastic_form(lame(E, nu, "stress"), b).assemble(basis).tocsr()
    tol = 1e-9 * L
    D = basis.get_dofs(mesh.facets_satisfying(lambda x: x[0] < tol)).all()
    fb = FacetBasis(mesh, e, facets=mesh.facets_satisfying(lambda x: x[0] > L - tol))

    @LinearForm
    def shear(v, w):
        y = w.x[1]
        return b * 1.5 * load / (b * H) * (1.0 - (2.0 * y / H) ** 2) * v[1]

    @LinearForm
    def mean_v(v, w):
        return v[1] / H

    f = shear.assemble(fb)
    free = np.setdiff1d(np.arange(basis.N), D)
    u = np.zeros(basis.N)
    u[free] = spsolve(K[free][:, free].tocsc(), f[free])
    inertia = b * H ** 3 / 12.0
    G = E / (2.0 * (1.0 + nu))
    eb = load * L ** 3 / (3.0 * E * inertia)
    return CantileverResult(fem=float(mean_v.assemble(fb) @ u), euler_bernoulli=eb,
                            timoshenko=eb + load * L / (5.0 / 6.0 * G * b * H),
                            n_nodes=fm.n_nodes)


def beam_integral_compliance(radius: float, neck: float, width: float,
                             youngs_modulus: float) -> float:
    """Rotational compliance ``12 / (E b) int_{-R}^{R} dx / h(x)^3`` (Euler-Bernoulli).

    Parameters
    ----------
    radius, neck : float
        R and t, m.
    width : float
        Out-of-plane width b, m.
    youngs_modulus : float
        E, Pa (E / (1 - nu^2) for plane strain).

    Returns
    -------
    float
        alpha_z / M_z, rad/(N m).
    """
    R, t = radius, neck

    def inv_h3(x: float) -> float:
        return (t + 2.0 * R - 2.0 * math.sqrt(max(R * R - x * x, 0.0))) ** -3

    integral = 2.0 * quad(inv_h3, 0.0, R, points=[min(math.sqrt(R * t), 0.5 * R)],
                          epsabs=0.0, epsrel=1e-11, limit=400)[0]
    return 12.0 / (youngs_modulus * width) * integral


def notch_hinge_compliance(radius: float, neck: float, *, width: float = 6.6e-3,
                           youngs_modulus: float = 70.3e9, poisson_ratio: float = 0.33,
                           plane: str = "stress", size_factor: float = 1.0) -> HingeResult:
    """Rotational compliance of one circular notch hinge by FEM and by the beam integral.

    Parameters
    ----------
    radius, neck : float
        R and t, m, ``0 < t < 2R``.
    width : float
        Out-of-plane width b, m.
    youngs_modulus, poisson_ratio : float
        E (Pa) and nu.
    plane : {"stress", "strain"}
        Plane stress (thin plate) or plane strain.
    size_factor : float
        Scales the mesh (1: t/8 at the neck).

    Returns
    -------
    HingeResult
        FEM and beam-integral compliances, rad/(N m).
    """
    from scipy.sparse.linalg import spsolve
    from skfem import Basis, ElementTriP2, ElementVector, FacetBasis, LinearForm

    R = check_positive("radius", radius, unit="m")
    t = check_positive("neck", neck, unit="m")
    b = check_positive("width", width, unit="m")
    E = check_positive("youngs_modulus", youngs_modulus, unit="Pa")
    fm = mesh_notch_hinge(R, t, size_factor=size_factor)
    mesh = fm.mesh
    h = t + 2.0 * R
    x_end = R + h  # the extensions are h long
    e = ElementVector(ElementTriP2())
    basis = Basis(mesh, e)
    K = elastic_form(lame(E, poisson_ratio, plane), b).assemble(basis).tocsr()
    tol = 1e-9 * R
    D = basis.get_dofs(mesh.facets_satisfying(lambda x: x[0] < -x_end + tol)).all()
    fb = FacetBasis(mesh, e, facets=mesh.facets_satisfying(lambda x: x[0] > x_end - tol))
    inertia = h ** 3 / 12.0  # per unit thickness

    @LinearForm
    def moment(v, w):
        # sigma_xx = -M y / I for a unit counter-clockwise moment M
        return -b * w.x[1] / (b * inertia) * v[0]

    @LinearForm
    def rotation(v, w):
        # least-squares rotation of a section: u_x = -theta y
        return -w.x[1] * v[0] / inertia

    free = np.setdiff1d(np.arange(basis.N), D)
    u = np.zeros(basis.N)
    u[free] = spsolve(K[free][:, free].tocsc(), moment.assemble(fb)[free])
    theta = []
    for xs in (-R, R):
        facets = mesh.facets_satisfying(lambda x, s=xs: np.abs(x[0] - s) < tol,
                                        boundaries_only=False)
        theta.append(float(rotation.assemble(FacetBasis(mesh, e, facets=facets)) @ u))
    E_eff = E if plane == "stress" else E / (1.0 - poisson_ratio ** 2)
    return HingeResult(fem=theta[1] - theta[0],
                       beam_integral=beam_integral_compliance(R, t, b, E_eff),
                       t_over_r=t / R, n_nodes=fm.n_nodes)
