"""Static finite-element analysis of the bridge amplifier (thesis 2.8, Eq. 2.31, Fig. 2.27, 2.29).

Two load cases on one mesh: the stack driven at ``voltage`` (thermal-strain analogy, see
``_problem``), which gives the block motions, the amplification ratio and the stresses; and the
stack removed with a unit force pair on its faces, which gives the input stiffness
``K_in = F / (change of the distance between the stack faces)`` that the stack works against.

Amplification ratio (one definition everywhere in piezostage): change of the distance between the
two output blocks divided by the stack elongation, which for the symmetric bridge is one output
block's motion over one input block's motion. The thesis's Eq. 2.31, 0.15443 mm / (2 x 0.007853
mm) = 9.83, is the same quantity if 0.15443 mm is the change of the output distance (one output
block held, as on the test bench); see docs/fem.md.
"""

from __future__ import annotations

import math

import numpy as np

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_finite
from ..design import BridgeGeometry, Material, StackActuator
from ._layout import BridgeLayout, FemLayout, bridge_layout
from ._mesh import FemError, FemMesh, mesh_bridge
from ._problem import BridgeProblem

__all__ = ["StaticResult", "build_bridge_mesh", "static_analysis"]


@frozen
class StaticResult:
    """Result of :func:`static_analysis` (SI units).

    Attributes
    ----------
    voltage : float
        Stack voltage, V.
    input_displacement : float
        Motion of one input block along the stack axis (half the stack elongation), m.
    output_displacement : float
        Motion of one output block towards the stack axis (half the closing of the output
        blocks), m. This layout closes as the stack extends, so it is positive.
    stack_elongation, output_closing : float
        Change of the distance between the stack faces and decrease of the distance between the
        output faces, m.
    amplification_ratio : float
        ``output_closing / stack_elongation``.
    input_stiffness : float
        K_in, force of the stack per elongation of the mechanism without the stack, N/m.
    free_stroke : float
        Free stack elongation at ``voltage``, m; ``stack_elongation / free_stroke`` is the
        stroke kept against the mechanism.
    max_von_mises : float
        Largest von Mises stress in the mechanism, Pa.
    hinge_max_von_mises : numpy.ndarray
        Largest von Mises stress near each hinge (within R of its centre), Pa; order of
        :meth:`FemMesh.hinge_centres` (quarter: input hinge, output hinge).
    n_nodes, n_elements : int
        Size of the mesh (quadratic nodes, triangles).
    model, plane, mounting : str
        ``"quarter"`` or ``"full"``; ``"stress"`` or ``"strain"``; how the full model is held.
    displacement : numpy.ndarray
        Nodal solution (skfem DOF order) of the voltage case, m.
    von_mises : numpy.ndarray
        Von Mises stress at the six nodes of each mechanism element, Pa.
    fmesh : FemMesh
        The mesh (for plots).
    """

    voltage: float
    input_displacement: float
    output_displacement: float
    stack_elongation: float
    output_closing: float
    amplification_ratio: float
    input_stiffness: float
    free_stroke: float
    max_von_mises: float
    hinge_max_von_mises: np.ndarray
    n_nodes: int
    n_elements: int
    model: str
    plane: str
    mounting: str
    displacement: np.ndarray
    von_mises: np.ndarray
    fmesh: FemMesh

    def summary(self) -> dict:
        """JSON-ready figures (SI units; arrays stay numpy arrays, see ``piezostage._json``).

        Returns
        -------
        dict
            The scalar figures above, the hinge stresses with their labels, the mesh size.
        """
        return {
            "amplification_ratio": self.amplification_ratio,
            "input_stiffness": self.input_stiffness,
            "input_displacement": self.input_displacement,
            "output_displacement": self.output_displacement,
            "stack_elongation": self.stack_elongation,
            "output_closing": self.output_closing,
            "free_stroke": self.free_stroke,
            "max_von_mises": self.max_von_mises,
            "hinge_max_von_mises": self.hinge_max_von_mises,
            "hinge_labels": self.fmesh.hinge_labels(),
            "n_nodes": self.n_nodes,
            "n_elements": self.n_elements,
            "voltage": self.voltage,
            "model": self.model,
            "plane": self.plane,
            "mounting": self.mounting,
        }


def build_bridge_mesh(geometry: BridgeGeometry, stack: StackActuator, *,
                      layout: FemLayout | BridgeLayout | None = None, model: str = "quarter",
                      mesh_size_factor: float = 1.0) -> FemMesh:
    """Check the geometry (before meshing) and mesh the quarter or full bridge.

    Parameters
    ----------
    geometry : BridgeGeometry
        R, t, b, alpha, l_a (SI, rad).
    stack : StackActuator
        Sets the stack's length and width in the layout, m.
    layout : FemLayout or BridgeLayout, optional
        Block sizes and clearances, or a layout already built by :func:`bridge_layout`.
    model : {"quarter", "full"}
        The quarter with symmetry conditions, or the whole bridge.
    mesh_size_factor : float
        Scales all element sizes (1 = default mesh, t/8 at the necks).

    Returns
    -------
    FemMesh
        Curved quadratic triangles, coordinates in m.

    Raises
    ------
    ParameterError
        A geometry the layout cannot build (overlapping blocks, a stack that does not fit).
    """
    lay = layout if isinstance(layout, BridgeLayout) else bridge_layout(geometry, stack, layout)
    return mesh_bridge(lay, model=model, mesh_size_factor=mesh_size_factor,
                       stack_length=stack.length, stack_width=stack.width)


def _solve(K, f, free) -> np.ndarray:
    from scipy.sparse.linalg import spsolve

    u = np.zeros(K.shape[0])
    Kff = K[free][:, free].tocsc()
    u[free] = spsolve(Kff, f[free])
    if not np.all(np.isfinite(u)):
        raise FemError("the static solution is not finite (singular stiffness: is the "
                       "mechanism held?)")
    return u


def static_analysis(geometry: BridgeGeometry, material: Material, stack: StackActuator, *,
                    voltage: float = 120.0, layout: FemLayout | None = None,
                    model: str = "quarter", plane: str = "stress", mounting: str = "symmetric",
                    mesh_size_factor: float = 1.0, fmesh: FemMesh | None = None) -> StaticResult:
    """Solve the bridge's static response to the stack voltage, and its input stiffness.

    Parameters
    ----------
    geometry : BridgeGeometry
        R, t, b, alpha, l_a in SI units.
    material : Material
        Mechanism material (E, nu).
    stack : StackActuator
        Length, width, depth, stiffness and free stroke of the stack.
    voltage : float
        Stack voltage, V, within the stack's range; 120 V as in the thesis.
    layout : FemLayout, optional
        Block sizes and clearances.
    model : {"quarter", "full"}
        The quarter with symmetry conditions, or the whole bridge.
    plane : {"stress", "strain"}
        Plane stress (a thin plate, the default) or plane strain.
    mounting : {"symmetric", "output-fixed"}
        How the full model is held: rigid-body motion removed only, or the lower output
        block clamped.
    mesh_size_factor : float
        Scales all element sizes (1 = default mesh, t/8 at the necks).
    fmesh : FemMesh, optional
        A mesh from :func:`build_bridge_mesh` to reuse.

    Returns
    -------
    StaticResult
        Block motions, amplification ratio, input stiffness, von Mises stresses, the mesh.

    Examples
    --------
    The thesis's design at 120 V, quarter model, default mesh (about 2 s):

    >>> from piezostage.design import THESIS_DESIGN, get_material, get_stack
    >>> from piezostage.fem import static_analysis
    >>> r = static_analysis(THESIS_DESIGN, get_material("al5083"), get_stack("pst150-10x10-20"))
    >>> print(f"ratio {r.amplification_ratio:.2f}, K_in {r.input_stiffness / 1e6:.2f} N/um, "
    ...       f"max von Mises {r.max_von_mises / 1e6:.0f} MPa")
    ratio 9.64, K_in 2.10 N/um, max von Mises 49 MPa

    References
    ----------
    Thesis 2.8: ANSYS SOLID227 gives 9.83 (Eq. 2.31) and 54 MPa at 120 V.
    """
    v = check_finite("voltage", voltage, unit="V")
    if not stack.min_voltage <= v <= stack.max_voltage:
        raise ParameterError("voltage", v, f"[{stack.min_voltage:g}, {stack.max_voltage:g}] V "
                             f"(range of {stack.name})", unit="V")
    if v == 0.0:
        raise ParameterError("voltage", v, "non-zero (the ratio is a quotient of motions)",
                             unit="V")
    fm = fmesh if fmesh is not None else build_bridge_mesh(
        geometry, stack, layout=layout, model=model, mesh_size_factor=mesh_size_factor)
    prob = BridgeProblem(fm, material, stack, plane=plane, mounting=mounting)

    K = prob.stiffness(with_stack=True)
    u = _solve(K, v * prob.voltage_load(), prob.free_dofs(K))
    c_in, c_out = prob.input_functional(), prob.output_functional()
    elong = float(c_in @ u)
    closing = float(c_out @ u)

    K0 = prob.stiffness(with_stack=False)
    u0 = _solve(K0, prob.input_force_load(1.0), prob.free_dofs(K0))
    k_in = 1.0 / float(c_in @ u0)

    vm, _ = prob.stress_at_nodes(u)
    hinge = np.array([vm[idx].max() if len(idx) else math.nan for idx in prob.hinge_elements()])
    return StaticResult(
        voltage=v,
        input_displacement=elong / 2.0,
        output_displacement=closing / 2.0,
        stack_elongation=elong,
        output_closing=closing,
        amplification_ratio=closing / elong,
        input_stiffness=k_in,
        free_stroke=stack.free_stroke * v / stack.max_voltage,
        max_von_mises=float(vm.max()),
        hinge_max_von_mises=hinge,
        n_nodes=fm.n_nodes,
        n_elements=fm.n_elements,
        model=fm.model,
        plane=plane,
        mounting=mounting,
        displacement=u,
        von_mises=vm,
        fmesh=fm,
    )
