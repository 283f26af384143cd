"""Studies built on the static analysis: mesh convergence and FEM vs PRBM over many designs.

* :func:`convergence_study` refines the mesh (``mesh_size_factor`` from coarse to fine), reports
  the amplification ratio and the peak hinge stress at each level and extrapolates the converged
  ratio (Richardson, with the order observed on the three finest levels).
* :func:`prbm_comparison` runs the FEM on designs spread over the GA's bounds (Eq. 2.22, Latin
  hypercube with a seed) and compares with :func:`piezostage.design.analyze_bridge` for each
  rotational hinge model (the axial model is the design default), at the FEM's own stack
  elongation, so a designer sees when the PRBM can be trusted.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence

import numpy as np

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_integer
from ..design import (
    DEFAULT_AXIAL_MODEL,
    ROTATION_MODELS,
    THESIS_BOUNDS,
    BridgeGeometry,
    DesignBounds,
    HingeValidityWarning,
    Material,
    StackActuator,
    analyze_bridge,
)
from ._layout import FemLayout, bridge_layout
from ._mesh import check_mesh_memory
from ._static import static_analysis

__all__ = ["COMPARED_MODELS", "ComparisonResult", "ConvergenceResult", "convergence_study",
           "prbm_comparison", "sample_designs"]

COMPARED_MODELS = ("exact", "paros-weisbord", "schotborgh")
"""Rotational hinge models compared with the FEM (the issue's three)."""


@frozen
class ConvergenceResult:
    """Mesh refinement study.

    Attributes
    ----------
    size_factors, neck_sizes : numpy.ndarray
        ``mesh_size_factor`` of each level and the element size at the necks, m.
    n_nodes : numpy.ndarray of int
        Nodes of each level's mesh.
    ratios : numpy.ndarray
        Amplification ratio at each level.
    peak_stresses : numpy.ndarray
        Largest hinge von Mises stress, Pa.
    converged_ratio, converged_stress : float
        Richardson extrapolation from the three finest levels (the finest value when the
        levels do not converge monotonically).
    observed_order : float
        Order p of ``ratio(h) = r_inf + C h^p`` on the three finest levels (nan if none).
    default_error : float
        Relative error of the ratio at ``mesh_size_factor = 1`` against ``converged_ratio``
        (nan when 1 is not among the levels).
    """

    size_factors: np.ndarray
    neck_sizes: np.ndarray
    n_nodes: np.ndarray
    ratios: np.ndarray
    peak_stresses: np.ndarray
    converged_ratio: float
    converged_stress: float
    observed_order: float
    default_error: float

    def summary(self) -> dict:
        """JSON-ready figures (SI units; arrays stay numpy arrays, see ``piezostage._json``).

        Returns
        -------
        dict
            The fields above.
        """
        return {
            "size_factors": self.size_factors, "neck_sizes": self.neck_sizes,
            "n_nodes": self.n_nodes, "ratios": self.ratios, "peak_stresses": self.peak_stresses,
            "converged_ratio": self.converged_ratio, "converged_stress": self.converged_stress,
            "observed_order": self.observed_order, "default_error": self.default_error,
        }


def _richardson(h: np.ndarray, q: np.ndarray) -> tuple[float, float]:
    """Extrapolate q(h -> 0) from the three smallest h (any spacing), and the order."""
    order = np.argsort(h)[:3]
    h3, q3 = h[order], q[order]           # finest first
    d1, d2 = q3[1] - q3[0], q3[2] - q3[1]
    if len(h) < 3 or d1 == 0 or d1 * d2 <= 0:
        return float(q3[0]), math.nan
    r21, r32 = h3[1] / h3[0], h3[2] / h3[1]
    if abs(r21 - r32) < 1e-9 * r21:
        p = math.log(abs(d2 / d1)) / math.log(r21)
    else:
        from scipy.optimize import brentq

        def g(p):
            return (h3[2] ** p - h3[1] ** p) / (h3[1] ** p - h3[0] ** p) - d2 / d1

        try:
            p = brentq(g, 0.05, 12.0)
        except ValueError:
            return float(q3[0]), math.nan
    c = d1 / (h3[1] ** p - h3[0] ** p)
    return float(q3[0] - c * h3[0] ** p), float(p)


def convergence_study(geometry: BridgeGeometry, material: Material, stack: StackActuator, *,
                      size_factors: Sequence[float] = (2.0, 1.41, 1.0, 0.71, 0.5, 0.35),
                      voltage: float = 120.0, layout: FemLayout | None = None,
                      model: str = "quarter", plane: str = "stress",
                      progress: Callable[[float, float], None] | None = None,
                      ) -> ConvergenceResult:
    """Amplification ratio and peak hinge stress against the element size.

    Parameters
    ----------
    geometry, material, stack, voltage, layout, model, plane
        As for :func:`static_analysis`.
    size_factors : sequence of float
        ``mesh_size_factor`` levels (at least 3); 1 is the default mesh.
    progress : callable, optional
        ``progress(done, total)`` after each level.

    Returns
    -------
    ConvergenceResult
    """
    sf = np.array([float(s) for s in size_factors])
    if len(sf) < 3 or np.any(~np.isfinite(sf)) or np.any(sf <= 0):
        raise ParameterError("size_factors", list(size_factors), "at least 3 positive values")
    sf = np.sort(sf)[::-1]
    check_mesh_memory(float(sf[-1]), model=model, name="size_factors")  # before any level runs
    ratios, stresses, nodes, necks = [], [], [], []
    for i, f in enumerate(sf):
        r = static_analysis(geometry, material, stack, voltage=voltage, layout=layout,
                            model=model, plane=plane, mesh_size_factor=float(f))
        ratios.append(r.amplification_ratio)
        stresses.append(float(np.nanmax(r.hinge_max_von_mises)))
        nodes.append(r.n_nodes)
        necks.append(r.fmesh.neck_size)
        if progress is not None:
            progress(i + 1, len(sf))
    ratios_a, stress_a = np.array(ratios), np.array(stresses)
    r_inf, p = _richardson(sf, ratios_a)
    s_inf, _ = _richardson(sf, stress_a)
    hit = np.flatnonzero(np.isclose(sf, 1.0))
    default_error = (float(ratios_a[hit[0]] / r_inf - 1.0) if len(hit) else math.nan)
    return ConvergenceResult(size_factors=sf, neck_sizes=np.array(necks),
                             n_nodes=np.array(nodes), ratios=ratios_a, peak_stresses=stress_a,
                             converged_ratio=r_inf, converged_stress=s_inf, observed_order=p,
                             default_error=default_error)


def sample_designs(n: int, *, seed: int = 0, bounds: DesignBounds = THESIS_BOUNDS,
                   stack: StackActuator | None = None, layout: FemLayout | None = None,
                   ) -> tuple[list[BridgeGeometry], list[tuple[dict, str]]]:
    """``n`` buildable designs from a Latin hypercube over ``bounds``, and the refused ones.

    Candidates are drawn in batches until ``n`` pass :func:`bridge_layout` (when ``stack`` is
    given) and :class:`BridgeGeometry`; the refused candidates come back with the reason.
    Same seed, same designs.

    Parameters
    ----------
    n : int
        Number of designs, 1 to 1000.
    seed : int
        Seed of the Latin hypercube.
    bounds : DesignBounds
        Box of the design variables (SI, rad).
    stack : StackActuator, optional
        If given, each design must also fit this stack (:func:`bridge_layout`).
    layout : FemLayout, optional
        Block sizes and clearances for that check.

    Returns
    -------
    designs : list of BridgeGeometry
        ``n`` buildable designs.
    refused : list of (dict, str)
        The refused candidates' variables and the reason.
    """
    from scipy.stats import qmc

    n = check_integer("n", n, low=1, high=1000)
    names = ("notch_radius", "neck_thickness", "width", "alpha", "arm_length")
    lo = np.array([getattr(bounds, k)[0] for k in names])
    hi = np.array([getattr(bounds, k)[1] for k in names])
    sampler = qmc.LatinHypercube(d=5, seed=seed)
    good: list[BridgeGeometry] = []
    refused: list[tuple[dict, str]] = []
    for _ in range(50):
        for row in qmc.scale(sampler.random(2 * n), lo, hi):
            vals = dict(zip(names, (float(v) for v in row), strict=True))
            try:
                g = BridgeGeometry(**vals)
                if stack is not None:
                    bridge_layout(g, stack, layout)
            except ParameterError as exc:
                refused.append((vals, str(exc)))
                continue
            good.append(g)
            if len(good) == n:
                return good, refused
    raise ParameterError("bounds", bounds, f"a region where {n} designs can be built")


@frozen
class ComparisonResult:
    """FEM vs PRBM over many designs.

    Attributes
    ----------
    geometries : list of BridgeGeometry
        The compared designs.
    models : tuple of str
        Rotational hinge models, columns of the PRBM arrays.
    t_over_r : numpy.ndarray
        t / R of each design.
    fem_ratio, fem_input_stiffness, fem_stress : numpy.ndarray
        FEM amplification ratio, K_in (N/m) and peak hinge von Mises stress (Pa) at ``voltage``.
    fem_elongation : numpy.ndarray
        FEM stack elongation at ``voltage``, m (the stroke the PRBM stresses are taken at).
    prbm_ratio, prbm_input_stiffness, prbm_stress : numpy.ndarray
        Shape (n_designs, n_models).
    refused : list
        Candidate designs the layout refused, with the reason.
    voltage : float
        Stack voltage of the FEM runs, V.
    """

    geometries: list
    models: tuple
    t_over_r: np.ndarray
    fem_ratio: np.ndarray
    fem_input_stiffness: np.ndarray
    fem_stress: np.ndarray
    fem_elongation: np.ndarray
    prbm_ratio: np.ndarray
    prbm_input_stiffness: np.ndarray
    prbm_stress: np.ndarray
    refused: list
    voltage: float

    @property
    def ratio_error(self) -> np.ndarray:
        """PRBM ratio / FEM ratio - 1, shape (n_designs, n_models)."""
        return self.prbm_ratio / self.fem_ratio[:, None] - 1.0

    @property
    def stiffness_error(self) -> np.ndarray:
        """PRBM K_in / FEM K_in - 1, shape (n_designs, n_models)."""
        return self.prbm_input_stiffness / self.fem_input_stiffness[:, None] - 1.0

    @property
    def stress_error(self) -> np.ndarray:
        """PRBM stress / FEM peak hinge stress - 1, shape (n_designs, n_models)."""
        return self.prbm_stress / self.fem_stress[:, None] - 1.0

    def summary(self) -> dict:
        """JSON-ready figures (SI units; arrays stay numpy arrays, see ``piezostage._json``).

        Returns
        -------
        dict
            One row per design (FEM figures, PRBM ratio and errors per model), the mean
            and largest |ratio error| per model, the count of refused designs.
        """
        rows = []
        for i, g in enumerate(self.geometries):
            rows.append({
                "notch_radius": g.notch_radius, "neck_thickness": g.neck_thickness,
                "width": g.width, "alpha": g.alpha, "arm_length": g.arm_length,
                "t_over_r": self.t_over_r[i], "fem_ratio": self.fem_ratio[i],
                "fem_input_stiffness": self.fem_input_stiffness[i],
                "fem_stress": self.fem_stress[i],
                "prbm_ratio": dict(zip(self.models, self.prbm_ratio[i], strict=True)),
                "ratio_error": dict(zip(self.models, self.ratio_error[i], strict=True)),
                "stiffness_error": dict(zip(self.models, self.stiffness_error[i], strict=True)),
                "stress_error": dict(zip(self.models, self.stress_error[i], strict=True)),
            })
        err = np.abs(self.ratio_error)
        return {
            "voltage": self.voltage,
            "models": list(self.models),
            "designs": rows,
            "mean_abs_ratio_error": dict(zip(self.models, err.mean(axis=0), strict=True)),
            "max_abs_ratio_error": dict(zip(self.models, err.max(axis=0), strict=True)),
            "n_refused": len(self.refused),
        }


def prbm_comparison(geometries: Sequence[BridgeGeometry], material: Material,
                    stack: StackActuator, *, models: Sequence[str] = COMPARED_MODELS,
                    voltage: float = 120.0, layout: FemLayout | None = None,
                    mesh_size_factor: float = 1.0, refused: list | None = None,
                    progress: Callable[[float, float], None] | None = None,
                    ) -> ComparisonResult:
    """Quarter-model FEM against the PRBM for each design and rotational hinge model.

    The PRBM stresses are evaluated at the FEM's stack elongation (``stroke=``), so both see
    the same input motion; ratios and K_in are independent of the stroke.

    Parameters
    ----------
    geometries : sequence of BridgeGeometry
        The designs (e.g. from :func:`sample_designs`).
    material : Material
        Mechanism material.
    stack : StackActuator
        The piezo stack.
    models : sequence of str
        Rotational hinge models of the PRBM (:data:`piezostage.design.ROTATION_MODELS`).
    voltage : float
        Stack voltage of the FEM runs, V.
    layout : FemLayout, optional
        Block sizes and clearances.
    mesh_size_factor : float
        Scales the FEM element sizes.
    refused : list, optional
        Refused candidates to carry into the result (from :func:`sample_designs`).
    progress : callable, optional
        ``progress(done, total)`` after each design.

    Returns
    -------
    ComparisonResult
        FEM and PRBM figures per design and model.
    """
    for m in models:
        if m not in ROTATION_MODELS:
            raise ParameterError("models", m, "one of: " + ", ".join(ROTATION_MODELS))
    geoms = list(geometries)
    if not geoms:
        raise ParameterError("geometries", geoms, "at least one design")
    n, k = len(geoms), len(models)
    fr, fk, fs, fe = (np.zeros(n) for _ in range(4))
    pr, pk, ps = (np.zeros((n, k)) for _ in range(3))
    for i, g in enumerate(geoms):
        r = static_analysis(g, material, stack, voltage=voltage, layout=layout,
                            mesh_size_factor=mesh_size_factor)
        fr[i], fk[i] = r.amplification_ratio, r.input_stiffness
        fs[i], fe[i] = float(np.nanmax(r.hinge_max_von_mises)), r.stack_elongation
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", HingeValidityWarning)
            for j, m in enumerate(models):
                a = analyze_bridge(g, material, stack, rotation_model=m,
                                   axial_model=DEFAULT_AXIAL_MODEL, stroke=r.stack_elongation)
                pr[i, j], pk[i, j], ps[i, j] = (a.amplification_ratio, a.input_stiffness,
                                                a.total_stress)
        if progress is not None:
            progress(i + 1, n)
    return ComparisonResult(
        geometries=geoms, models=tuple(models), t_over_r=np.array([g.t_over_r for g in geoms]),
        fem_ratio=fr, fem_input_stiffness=fk, fem_stress=fs, fem_elongation=fe,
        prbm_ratio=pr, prbm_input_stiffness=pk, prbm_stress=ps,
        refused=list(refused or []), voltage=float(voltage))
