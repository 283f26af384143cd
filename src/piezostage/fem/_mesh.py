"""gmsh meshes (Python API, OpenCASCADE kernel) turned into scikit-fem quadratic meshes.

:func:`mesh_bridge` builds the quarter or the full bridge from a :class:`BridgeLayout`, refined
at the necks (element size ``mesh_size_factor * t / 8`` within 0.4 R of each hinge centre) and
with curved 6-node triangles (``skfem.MeshTri2``). :func:`mesh_rectangle` and
:func:`mesh_notch_hinge` mesh the verification cases. gmsh is initialised and finalised around
each mesh, so no gmsh state survives an error, its terminal output is off, and any gmsh error is
raised as :class:`FemError`.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator

import numpy as np

from .._errors import PiezostageError
from .._frozen import frozen
from .._validate import check_choice, check_memory, check_positive
from ._layout import BridgeLayout

__all__ = ["FemError", "FemMesh", "mesh_bridge", "mesh_notch_hinge", "mesh_rectangle"]

MECHANISM, STACK = 0, 1


class FemError(PiezostageError, RuntimeError):
    """gmsh or the finite-element solution failed (the message says where)."""


@frozen
class FemMesh:
    """A scikit-fem mesh with the region of every element.

    Attributes
    ----------
    mesh : skfem.MeshTri2
        Curved quadratic triangles, coordinates in m.
    region : numpy.ndarray of int
        Per element: 0 for the mechanism, 1 for the stack.
    model : str
        ``"quarter"``, ``"full"`` or the name of a verification case.
    layout : BridgeLayout or None
        The bridge the mesh was built from.
    neck_size, far_size : float
        Target element sizes at the necks and far from them, m.
    """

    mesh: object
    region: np.ndarray
    model: str
    layout: BridgeLayout | None
    neck_size: float
    far_size: float

    @property
    def n_nodes(self) -> int:
        """Number of nodes (vertices and mid-side nodes) of the quadratic mesh."""
        return int(self.mesh.doflocs.shape[1])

    @property
    def n_elements(self) -> int:
        """Number of triangles."""
        return int(self.mesh.t.shape[1])

    def hinge_labels(self) -> list[str]:
        """Names of the hinges of :meth:`hinge_centres` (input/output and quadrant).

        Returns
        -------
        list of str
            ``"input"``, ``"output"`` (quarter) or ``"input +x+y"``, ... (full); empty for a
            verification mesh.
        """
        if self.layout is None:
            return []
        if self.model != "full":
            return ["input", "output"]
        quads = [("+x", "+y"), ("-x", "+y"), ("+x", "-y"), ("-x", "-y")]
        return [f"{kind} {qx}{qy}" for qx, qy in quads for kind in ("input", "output")]

    def hinge_centres(self) -> np.ndarray:
        """Centres of the hinges in the meshed domain.

        Returns
        -------
        numpy.ndarray
            Shape (n, 2), m; (0, 2) for a verification mesh.
        """
        if self.layout is None:
            return np.zeros((0, 2))
        base = np.array(self.layout.hinges)
        if self.model != "full":
            return base
        out = [base * np.array([sx, sy]) for sy in (1.0, -1.0) for sx in (1.0, -1.0)]
        return np.vstack(out)


@contextlib.contextmanager
def _gmsh_session(name: str) -> Iterator[object]:
    import gmsh

    if gmsh.isInitialized():
        raise FemError("gmsh is already initialised by someone else in this process; "
                       "piezostage needs its own gmsh session")
    gmsh.initialize(argv=["piezostage"], readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.logger.start()
        gmsh.model.add(name)
        try:
            yield gmsh
        except PiezostageError:
            raise
        except Exception as exc:
            log = [m for m in gmsh.logger.get() if m.startswith(("Error", "Warning"))]
            detail = f" (gmsh log: {log[-1]})" if log else ""
            raise FemError(f"gmsh failed while meshing {name!r}: {exc}{detail}") from exc
    finally:
        with contextlib.suppress(Exception):
            gmsh.logger.stop()
        gmsh.finalize()


def _to_skfem(gmsh, region_of_surface: dict[int, int]) -> tuple[object, np.ndarray]:
    from skfem import MeshTri2

    tags, coords, _ = gmsh.model.mesh.getNodes()
    xy = coords.reshape(-1, 3)[:, :2]
    index = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    index[tags.astype(np.int64)] = np.arange(len(tags))
    conn, region = [], []
    for (_, surf), reg in region_of_surface.items():
        etypes, _, enodes = gmsh.model.mesh.getElements(2, surf)
        for et, nodes in zip(etypes, enodes, strict=True):
            if et != 9:  # 6-node second-order triangle
                raise FemError(f"gmsh produced element type {et} on surface {surf}; "
                               "expected 6-node triangles (type 9)")
            c = index[nodes.astype(np.int64)].reshape(-1, 6)
            conn.append(c)
            region.append(np.full(len(c), reg, dtype=np.int64))
    if not conn:
        raise FemError("gmsh produced no triangles")
    t = np.vstack(conn)
    reg = np.concatenate(region)
    if np.any(t < 0):
        raise FemError("gmsh element refers to an unknown node")
    used, t_new = np.unique(t, return_inverse=True)
    t_new = t_new.reshape(t.shape)
    p = xy[used]
    # counter-clockwise vertex order (positive Jacobian of the affine part)
    a, b, c = p[t_new[:, 0]], p[t_new[:, 1]], p[t_new[:, 2]]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    flip = cross < 0
    if np.any(flip):
        t_new[flip] = t_new[flip][:, [0, 2, 1, 5, 4, 3]]
    mesh = MeshTri2(np.ascontiguousarray(p.T), np.ascontiguousarray(t_new.T))
    return mesh, reg


def _set_mesh_options(gmsh, size_max: float) -> None:
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.MeshSizeMax", size_max)
    gmsh.option.setNumber("Mesh.Algorithm", 6)
    gmsh.option.setNumber("Mesh.ElementOrder", 2)
    gmsh.option.setNumber("Mesh.SecondOrderLinear", 0)


def _generate(gmsh) -> None:
    gmsh.model.mesh.generate(2)
    gmsh.model.mesh.setOrder(2)


def _rect(occ, box: tuple[float, float, float, float]) -> int:
    x0, y0, x1, y1 = box
    return occ.addRectangle(x0, y0, 0.0, x1 - x0, y1 - y0)


def _polygon(occ, pts) -> int:
    ptags = [occ.addPoint(x, y, 0.0) for x, y in pts]
    lines = [occ.addLine(ptags[i], ptags[(i + 1) % len(ptags)]) for i in range(len(ptags))]
    return occ.addPlaneSurface([occ.addCurveLoop(lines)])


def check_mesh_memory(factor: float, *, model: str = "quarter",
                      name: str = "mesh_size_factor") -> None:
    """Refuse, before meshing, a ``mesh_size_factor`` whose mesh would not fit in memory.

    Nodes scale as 1/factor^2 (every element size scales with it); the thesis bridge has 5 057
    (quarter) and 20 181 (full) nodes at factor 1, other designs about as many. Per node: gmsh,
    the P2 stiffness and mass matrices and the sparse factorisation, about 8 kB.

    Parameters
    ----------
    factor : float
        The mesh size factor (element sizes scale with it; 1 = the default mesh).
    model : {"quarter", "full"}
        The quarter model (symmetry) or the full bridge.
    name : str
        The parameter blamed in the error (the CLI passes its flag).

    Raises
    ------
    ParameterError
        The mesh would need more memory than the budget (the figure is in the message).
    """
    nodes = (6e3 if model == "quarter" else 2.4e4) / factor ** 2
    check_memory(name, factor, items=nodes, bytes_per_item=8e3, what="nodes",
                 allowed=lambda max_nodes: f">= {factor * math.sqrt(nodes / max_nodes):.3g}")


def mesh_bridge(layout: BridgeLayout, *, model: str = "quarter", mesh_size_factor: float = 1.0,
                stack_length: float, stack_width: float) -> FemMesh:
    """Mesh the quarter (x, y >= 0) or the full bridge with its stack.

    Parameters
    ----------
    layout : BridgeLayout
        From :func:`bridge_layout`.
    model : {"quarter", "full"}
    mesh_size_factor : float
        Scales every element size; 1 is the default mesh (t/8 at the necks).
    stack_length, stack_width : float
        In-plane size of the stack, m (the stack fills ``|x| <= L/2, |y| <= w/2``).

    Returns
    -------
    FemMesh
    """
    check_choice("model", model, ("quarter", "full"))
    factor = check_positive("mesh_size_factor", mesh_size_factor)
    if factor > 8.0:
        raise FemError(f"mesh_size_factor = {factor:g} is invalid: valid range is (0, 8]")
    check_mesh_memory(factor, model=model)
    g = layout.geometry
    R, t = g.notch_radius, g.neck_thickness
    h = g.strip_thickness
    neck = factor * t / 8.0
    far = factor * min(h / 4.0, layout.layout.output_half_length / 2.0, stack_width / 4.0)
    far = max(far, neck)

    with _gmsh_session(f"bridge-{model}") as gmsh:
        occ = gmsh.model.occ
        strip = _polygon(occ, layout.strip)
        disks = [(2, occ.addDisk(cx, cy, 0.0, R, R)) for cx, cy in layout.notches]
        arm, _ = occ.cut([(2, strip)], disks)
        blocks = [(2, _rect(occ, b)) for b in (layout.output_block, layout.upright, layout.tongue)]
        mech, _ = occ.fuse(arm, blocks)
        if model == "full":
            parts = list(mech)
            for sx, sy in ((-1, 1), (1, -1), (-1, -1)):
                cp = occ.copy(mech)
                if sx < 0:
                    occ.mirror(cp, 1, 0, 0, 0)
                if sy < 0:
                    occ.mirror(cp, 0, 1, 0, 0)
                parts.extend(cp)
            mech, _ = occ.fuse(parts[:1], parts[1:])
            stack_box = (-stack_length / 2, -stack_width / 2, stack_length / 2, stack_width / 2)
        else:
            stack_box = (0.0, 0.0, stack_length / 2, stack_width / 2)
        stack = [(2, _rect(occ, stack_box))]
        occ.fragment(mech, stack)
        occ.synchronize()

        regions: dict[tuple[int, int], int] = {}
        sx0, sy0, sx1, sy1 = stack_box
        tol = 1e-3 * min(stack_length, stack_width)  # OCC bounding boxes are padded
        for dim, tag in gmsh.model.getEntities(2):
            cx, cy, _ = occ.getCenterOfMass(dim, tag)
            inside = sx0 < cx < sx1 and sy0 < cy < sy1
            bb = gmsh.model.getBoundingBox(dim, tag)
            in_box = (bb[0] >= sx0 - tol and bb[3] <= sx1 + tol and bb[1] >= sy0 - tol
                      and bb[4] <= sy1 + tol)
            regions[(dim, tag)] = STACK if (inside and in_box) else MECHANISM
        n_mech = sum(1 for r in regions.values() if r == MECHANISM)
        if n_mech != 1 or len(regions) != 2:
            raise FemError(f"the {model} bridge is not one connected mechanism plus the stack "
                           f"({n_mech} mechanism surfaces, {len(regions)} surfaces in all)")

        field = gmsh.model.mesh.field
        balls = []
        centres = np.array(layout.hinges)
        if model == "full":
            centres = np.vstack([centres * [sx, sy] for sy in (1, -1) for sx in (1, -1)])
        for cx, cy in centres:
            f = field.add("Ball")
            field.setNumber(f, "XCenter", float(cx))
            field.setNumber(f, "YCenter", float(cy))
            field.setNumber(f, "Radius", 0.4 * R)
            field.setNumber(f, "Thickness", 1.2 * R)
            field.setNumber(f, "VIn", neck)
            field.setNumber(f, "VOut", far)
            balls.append(f)
        fmin = field.add("Min")
        field.setNumbers(fmin, "FieldsList", balls)
        field.setAsBackgroundMesh(fmin)
        _set_mesh_options(gmsh, far)
        _generate(gmsh)
        mesh, region = _to_skfem(gmsh, regions)
    return FemMesh(mesh=mesh, region=region, model=model, layout=layout, neck_size=neck,
                   far_size=far)


def mesh_rectangle(length: float, height: float, *, size: float) -> FemMesh:
    """Mesh the rectangle ``[0, length] x [-height/2, height/2]`` (cantilever check).

    Parameters
    ----------
    length, height : float
        Sides, m.
    size : float
        Element size, m.

    Returns
    -------
    FemMesh
        Quadratic triangles, ``model="rectangle"``.
    """
    check_positive("length", length, unit="m")
    check_positive("height", height, unit="m")
    check_positive("size", size, unit="m")
    with _gmsh_session("rectangle") as gmsh:
        occ = gmsh.model.occ
        tag = _rect(occ, (0.0, -height / 2, length, height / 2))
        occ.synchronize()
        _set_mesh_options(gmsh, size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", size)
        _generate(gmsh)
        mesh, region = _to_skfem(gmsh, {(2, tag): MECHANISM})
    return FemMesh(mesh=mesh, region=region, model="rectangle", layout=None, neck_size=size,
                   far_size=size)


def mesh_notch_hinge(radius: float, neck: float, *, size_factor: float = 1.0) -> FemMesh:
    """Mesh one circular notch hinge between two full-thickness extensions.

    The strip ``|x| <= R + e, |y| <= h/2`` (``h = t + 2R``, ``e = h``) minus the discs of radius
    R centred at ``(0, +-(t/2 + R))``; the thickness is ``t + 2R - 2 sqrt(R^2 - x^2)`` for
    ``|x| <= R``. The sections ``x = +-R`` are mesh lines (where the hinge's end rotations are
    measured): the notch arcs end tangentially there, and loading or clamping such a cusp would
    be singular, hence the extensions. Element size ``size_factor * t/8`` within 0.4 R of the
    neck, growing to ``h/6``.

    Parameters
    ----------
    radius, neck : float
        R and t, m, ``0 < t < 2R``.
    size_factor : float
        Scales the element sizes.

    Returns
    -------
    FemMesh
        Quadratic triangles, ``model="notch-hinge"``.
    """
    R = check_positive("radius", radius, unit="m")
    t = check_positive("neck", neck, unit="m")
    if t >= 2 * R:
        from .._errors import ParameterError

        raise ParameterError("neck", t, f"< 2 R = {2 * R:.6g} m", unit="m")
    f = check_positive("size_factor", size_factor)
    h = t + 2 * R
    ext = h
    neck_size = f * t / 8.0
    far = max(f * h / 6.0, neck_size)
    with _gmsh_session("notch-hinge") as gmsh:
        occ = gmsh.model.occ
        strip = _rect(occ, (-R - ext, -h / 2, R + ext, h / 2))
        disks = [(2, occ.addDisk(0.0, s * (t / 2 + R), 0.0, R, R)) for s in (1.0, -1.0)]
        out, _ = occ.cut([(2, strip)], disks)
        cuts = []
        for xs in (-R, R):
            p0, p1 = occ.addPoint(xs, -h / 2, 0.0), occ.addPoint(xs, h / 2, 0.0)
            cuts.append((1, occ.addLine(p0, p1)))
        out, _ = occ.fragment(out, cuts)
        occ.synchronize()
        surfaces = [dt for dt in gmsh.model.getEntities(2)]
        if len(surfaces) != 3:
            raise FemError(f"notch hinge geometry has {len(surfaces)} surfaces, expected 3")
        field = gmsh.model.mesh.field
        ball = field.add("Ball")
        field.setNumber(ball, "Radius", 0.4 * R)
        field.setNumber(ball, "Thickness", 1.2 * R)
        field.setNumber(ball, "VIn", neck_size)
        field.setNumber(ball, "VOut", far)
        field.setAsBackgroundMesh(ball)
        _set_mesh_options(gmsh, far)
        _generate(gmsh)
        mesh, region = _to_skfem(gmsh, {dt: MECHANISM for dt in surfaces})
    return FemMesh(mesh=mesh, region=region, model="notch-hinge", layout=None,
                   neck_size=neck_size, far_size=far)
