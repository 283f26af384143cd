"""Assembly of the bridge model shared by the static, modal and harmonic analyses (thesis 2.8).

Plane stress (or plane strain) linear elasticity with curved P2 triangles. The mechanism has
thickness b and the material's E, nu, rho. The stack is a homogenised elastic member of its own
depth d whose modulus is calibrated to the stack stiffness, ``E_s = K_pzt L / (w d)``, with
Poisson ratio 0, and whose voltage acts as a temperature: an axial eigenstrain
``e0 = (free stroke / L) (V / V_max)``. A free stack then extends by the free stroke and a
blocked one pushes with ``K_pzt * free stroke``, so the load line (stroke loss) is right.

Motions are measured as means over faces: the input motion on the stack end faces (bonded to the
tongues), the output motion on the outer faces of the output blocks. The quarter model has
symmetry conditions on x = 0 and y = 0; the full model is either held by three point constraints
that only remove rigid-body motion (``mounting="symmetric"``) or clamped on the outer face of the
lower output block (``mounting="output-fixed"``).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_choice, check_positive
from ..design import Material, StackActuator
from ._layout import BridgeLayout
from ._mesh import MECHANISM, STACK, FemMesh

__all__: list[str] = []

MOUNTINGS = ("symmetric", "output-fixed")
PLANES = ("stress", "strain")


@frozen
class Lame:
    lam: float
    mu: float


def lame(E: float, nu: float, plane: str) -> Lame:
    """Lame parameters of plane stress (``lambda* = E nu / (1 - nu^2)``) or plane strain."""
    mu = E / (2.0 * (1.0 + nu))
    if plane == "stress":
        return Lame(E * nu / (1.0 - nu ** 2), mu)
    return Lame(E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)), mu)


def von_mises(sxx, syy, sxy, *, nu: float, plane: str):
    """Von Mises stress from in-plane stresses (sigma_zz = nu (sxx + syy) in plane strain)."""
    if plane == "stress":
        return np.sqrt(np.maximum(sxx ** 2 - sxx * syy + syy ** 2 + 3.0 * sxy ** 2, 0.0))
    szz = nu * (sxx + syy)
    return np.sqrt(np.maximum(0.5 * ((sxx - syy) ** 2 + (syy - szz) ** 2 + (szz - sxx) ** 2)
                              + 3.0 * sxy ** 2, 0.0))


def elastic_form(lm: Lame, thickness: float):
    from skfem import BilinearForm
    from skfem.helpers import ddot, sym_grad, trace

    @BilinearForm
    def form(u, v, w):
        eu, ev = sym_grad(u), sym_grad(v)
        return thickness * (2.0 * lm.mu * ddot(eu, ev) + lm.lam * trace(eu) * trace(ev))

    return form


def mass_form(density: float, thickness: float):
    from skfem import BilinearForm
    from skfem.helpers import dot

    @BilinearForm
    def form(u, v, w):
        return density * thickness * dot(u, v)

    return form


class BridgeProblem:
    """Matrices, loads and measurement functionals of one meshed bridge."""

    def __init__(self, fmesh: FemMesh, material: Material, stack: StackActuator, *,
                 plane: str = "stress", mounting: str = "symmetric",
                 payload_mass: float = 0.0) -> None:
        from skfem import Basis, ElementTriP2, ElementVector

        check_choice("plane", plane, PLANES)
        check_choice("mounting", mounting, MOUNTINGS)
        check_positive("payload_mass", payload_mass, unit="kg", allow_zero=True)
        if fmesh.layout is None:
            raise ParameterError("fmesh", fmesh.model, "a bridge mesh from mesh_bridge")
        if mounting == "output-fixed" and fmesh.model != "full":
            raise ParameterError("mounting", mounting, "'symmetric' for the quarter model "
                                 "(output-fixed breaks the symmetry; use the full model)")
        self.fmesh = fmesh
        self.layout: BridgeLayout = fmesh.layout
        self.material = material
        self.stack = stack
        self.plane = plane
        self.mounting = mounting
        self.payload_mass = payload_mass
        self.full = fmesh.model == "full"
        mesh = fmesh.mesh
        self.mesh = mesh
        self.element = ElementVector(ElementTriP2())
        self.basis = Basis(mesh, self.element)
        self.mech_elems = np.flatnonzero(fmesh.region == MECHANISM)
        self.stack_elems = np.flatnonzero(fmesh.region == STACK)
        self.basis_mech = Basis(mesh, self.element, elements=self.mech_elems)
        self.basis_stack = Basis(mesh, self.element, elements=self.stack_elems)
        g = self.layout.geometry
        self.b = g.width
        self.lame_mech = lame(material.youngs_modulus, material.poisson_ratio, plane)
        # homogenised stack: axial stiffness K_pzt exactly, no lateral coupling
        self.stack_modulus = stack.stiffness * stack.length / (stack.width * stack.depth)
        self.lame_stack = lame(self.stack_modulus, 0.0, plane)
        self._K_mech = elastic_form(self.lame_mech, self.b).assemble(self.basis_mech)
        self._K_stack = elastic_form(self.lame_stack, stack.depth).assemble(self.basis_stack)
        self.dirichlet = self._dirichlet_dofs()

    # ---------------------------------------------------------------- matrices and loads
    def stiffness(self, *, with_stack: bool = True) -> sp.csr_matrix:
        return (self._K_mech + self._K_stack).tocsr() if with_stack else self._K_mech.tocsr()

    def mass(self) -> sp.csr_matrix:
        from skfem import Basis

        M = mass_form(self.material.density, self.b).assemble(self.basis_mech)
        M = M + mass_form(self.stack.density, self.stack.depth).assemble(self.basis_stack)
        if self.payload_mass > 0.0:
            elems, area = self._output_block_elements()
            if len(elems):
                # spread the payload over each (free) output block as extra density
                rho = self.payload_mass / (area * self.b)
                bp = Basis(self.mesh, self.element, elements=elems)
                M = M + mass_form(rho, self.b).assemble(bp)
        return M.tocsr()

    def voltage_load(self) -> np.ndarray:
        """Load vector per volt of stack voltage (eigenstrain in the stack), N/V."""
        from skfem import LinearForm

        e0 = self.stack.free_stroke / (self.stack.length * self.stack.max_voltage)
        lm, d = self.lame_stack, self.stack.depth
        sxx = (2.0 * lm.mu + lm.lam) * e0
        syy = lm.lam * e0

        @LinearForm
        def load(v, w):
            return d * (sxx * v.grad[0][0] + syy * v.grad[1][1])

        return load.assemble(self.basis_stack)

    def input_force_load(self, force: float = 1.0) -> np.ndarray:
        """Equal and opposite force pair ``force`` (N) on the stack faces, pushing them apart."""
        vec = np.zeros(self.basis.N)
        for sign, fb in self._stack_face_bases():
            from skfem import LinearForm

            per_len = force / self.stack.width

            @LinearForm
            def trac(v, w, s=sign, q=per_len):
                return s * q * v[0]

            vec += trac.assemble(fb)
        return vec

    # ---------------------------------------------------------------- measurements
    def input_functional(self) -> np.ndarray:
        """Functional ``c`` with ``c @ u`` = change of the distance between the stack faces, m."""
        c = np.zeros(self.basis.N)
        for sign, fb in self._stack_face_bases():
            c += sign * self._mean_functional(fb, 0, self.stack.width if self.full
                                              else self.stack.width / 2.0)
        return c if self.full else 2.0 * c

    def output_functional(self) -> np.ndarray:
        """Functional ``c`` with ``c @ u`` = closing of the output blocks (decrease of their distance), m."""
        c = np.zeros(self.basis.N)
        length = 2.0 * self.layout.output_block[2] if self.full else self.layout.output_block[2]
        for sign, fb in self._output_face_bases():
            c -= sign * self._mean_functional(fb, 1, length)
        return c if self.full else 2.0 * c

    def _mean_functional(self, fb, comp: int, length: float) -> np.ndarray:
        from skfem import LinearForm

        @LinearForm
        def mean(v, w):
            return v[comp] / length

        return mean.assemble(fb)

    def _stack_face_bases(self):
        from skfem import FacetBasis

        xs, ws = self.layout.stack_face_x, self.stack.width
        tol = 1e-6 * xs
        out = []
        for sign in ((1.0, -1.0) if self.full else (1.0,)):
            facets = self.mesh.facets_satisfying(
                lambda x, s=sign: (np.abs(x[0] - s * xs) < tol) & (np.abs(x[1]) < ws / 2 + tol),
                boundaries_only=False)
            if len(facets) == 0:
                raise ParameterError("mesh", self.fmesh.model, "a mesh with the stack faces")
            out.append((sign, FacetBasis(self.mesh, self.element, facets=facets)))
        return out

    def _output_face_bases(self):
        from skfem import FacetBasis

        yo, xo = self.layout.output_face_y, self.layout.output_block[2]
        tol = 1e-6 * yo
        out = []
        for sign in ((1.0, -1.0) if self.full else (1.0,)):
            facets = self.mesh.facets_satisfying(
                lambda x, s=sign: (np.abs(x[1] - s * yo) < tol) & (np.abs(x[0]) < xo + tol))
            if len(facets) == 0:
                raise ParameterError("mesh", self.fmesh.model, "a mesh with the output faces")
            out.append((sign, FacetBasis(self.mesh, self.element, facets=facets)))
        return out

    def _output_block_elements(self) -> tuple[np.ndarray, float]:
        x0, y0, x1, y1 = self.layout.output_block
        c = self.mesh.p[:, self.mesh.t[:3]].mean(axis=1)
        ax, ay = np.abs(c[0]), c[1]
        in_top = (ax < x1) & (ay > y0) & (ay < y1)
        if self.full and self.mounting == "symmetric":
            in_top |= (ax < x1) & (-ay > y0) & (-ay < y1)
        elems = np.flatnonzero(in_top & (self.fmesh.region == MECHANISM))
        area = (x1 - x0) * (y1 - y0) * (2.0 if self.full else 1.0)
        return elems, area

    # ---------------------------------------------------------------- constraints
    def _dirichlet_dofs(self) -> np.ndarray:
        mesh, basis = self.mesh, self.basis
        if not self.full:
            scale = self.layout.extent[0]
            tol = 1e-9 * scale
            fx = mesh.facets_satisfying(lambda x: np.abs(x[0]) < tol)
            fy = mesh.facets_satisfying(lambda x: np.abs(x[1]) < tol)
            dx = basis.get_dofs(fx).all(["u^1"])
            dy = basis.get_dofs(fy).all(["u^2"])
            return np.unique(np.concatenate([dx, dy]))
        if self.mounting == "output-fixed":
            yo, xo = self.layout.output_face_y, self.layout.output_block[2]
            tol = 1e-6 * yo
            f = mesh.facets_satisfying(lambda x: (np.abs(x[1] + yo) < tol) & (np.abs(x[0]) < xo + tol))
            return np.unique(basis.get_dofs(f).all())
        # three point constraints: the vertex nearest the centre (both), and the vertex nearest
        # the far end of the x axis (y only); statically determinate, so no stiffness is added
        p = mesh.p
        i0 = int(np.argmin(np.hypot(p[0], p[1])))
        xr = self.layout.extent[0]
        i1 = int(np.argmin(np.hypot(p[0] - xr, p[1])))
        nd = basis.nodal_dofs
        return np.array(sorted({int(nd[0, i0]), int(nd[1, i0]), int(nd[1, i1])}))

    def free_dofs(self, K: sp.spmatrix) -> np.ndarray:
        """DOFs that are neither constrained nor without stiffness (stack removed)."""
        diag = K.diagonal()
        dead = np.flatnonzero(np.abs(diag) <= 1e-12 * np.abs(diag).max())
        fixed = np.union1d(self.dirichlet, dead)
        return np.setdiff1d(np.arange(K.shape[0]), fixed)

    # ---------------------------------------------------------------- stresses
    def stress_at_nodes(self, u: np.ndarray):
        """Von Mises stress at the six nodes of every mechanism element, Pa, shape (n_el, 6)."""
        from skfem import Basis

        X = np.array([[0.0, 1.0, 0.0, 0.5, 0.5, 0.0], [0.0, 0.0, 1.0, 0.0, 0.5, 0.5]])
        W = np.full(6, 1.0 / 12.0)
        bq = Basis(self.mesh, self.element, elements=self.mech_elems, quadrature=(X, W))
        grad = bq.interpolate(u).grad
        exx, eyy = grad[0][0], grad[1][1]
        exy = 0.5 * (grad[0][1] + grad[1][0])
        lm = self.lame_mech
        tr = exx + eyy
        sxx = 2 * lm.mu * exx + lm.lam * tr
        syy = 2 * lm.mu * eyy + lm.lam * tr
        sxy = 2 * lm.mu * exy
        vm = von_mises(sxx, syy, sxy, nu=self.material.poisson_ratio, plane=self.plane)
        return vm, (sxx, syy, sxy)

    def hinge_elements(self) -> list[np.ndarray]:
        """Mechanism element indices (into ``mech_elems``) within R of each hinge centre."""
        R = self.layout.geometry.notch_radius
        c = self.mesh.p[:, self.mesh.t[:3, self.mech_elems]].mean(axis=1)
        return [np.flatnonzero(np.hypot(c[0] - hx, c[1] - hy) <= R)
                for hx, hy in self.fmesh.hinge_centres()]
