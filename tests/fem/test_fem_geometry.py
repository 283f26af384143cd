"""Layout checks (bad geometry refused before meshing), gmsh session handling, mesh fidelity."""

import math

import gmsh
import numpy as np
import pytest

from piezostage._errors import ParameterError
from piezostage.design import THESIS_DESIGN, BridgeGeometry
from piezostage.fem import FemError, FemLayout, bridge_layout, mesh_notch_hinge, mesh_rectangle
from piezostage.fem import _mesh as fem_mesh


@pytest.fixture()
def no_gmsh(monkeypatch):
    """Fail the test if anything tries to start gmsh (the checks must come first)."""
    def boom(*a, **k):
        raise AssertionError("gmsh was started before the geometry was refused")

    monkeypatch.setattr(gmsh, "initialize", boom)


def test_thesis_layout_reproduces_design_variables(stack):
    lay = bridge_layout(THESIS_DESIGN, stack)
    (x1, y1), (x2, y2) = lay.hinges
    # hinge centres are l_a apart at alpha to the stack axis (to rounding)
    assert math.hypot(x1 - x2, y1 - y2) == pytest.approx(THESIS_DESIGN.arm_length, rel=1e-12)
    assert math.atan2(y2 - y1, x1 - x2) == pytest.approx(THESIS_DESIGN.alpha, rel=1e-12)
    R, h = THESIS_DESIGN.notch_radius, THESIS_DESIGN.strip_thickness
    # each notch centre sits on a strip edge, h/2 from the hinge centre line
    for cx, cy in lay.notches:
        d = min(math.hypot(cx - hx, cy - hy) for hx, hy in lay.hinges)
        assert d == pytest.approx(h / 2, rel=1e-12)
    # the cut part of the strip (|s| <= R along the arm) ends at least `land` before each face
    reach = R * math.cos(THESIS_DESIGN.alpha) + h / 2 * math.sin(THESIS_DESIGN.alpha)
    assert lay.upright[0] - (x1 + reach) >= lay.layout.land * (1 - 1e-12)
    assert (x2 - reach) - lay.output_block[2] >= lay.layout.land * (1 - 1e-12)
    # clearances: output block above the stack and tongue, arm above the tongue
    assert lay.output_block[1] - lay.tongue[3] >= lay.layout.gap * (1 - 1e-12)
    assert min(p[1] for p in lay.strip) > lay.tongue[3]


def test_t_ge_2r_refused_by_name():
    with pytest.raises(ParameterError) as exc:
        THESIS_DESIGN.replace(neck_thickness=2 * THESIS_DESIGN.notch_radius)
    assert exc.value.name == "neck_thickness"


@pytest.mark.usefixtures("no_gmsh")
def test_overlapping_notches_refused_before_meshing(stack):
    # l_a just above 2R passes BridgeGeometry but leaves no room for the land between notches
    g = THESIS_DESIGN.replace(arm_length=2 * THESIS_DESIGN.notch_radius + 0.1e-3)
    with pytest.raises(ParameterError) as exc:
        bridge_layout(g, stack)
    assert exc.value.name == "arm_length"
    assert "overlap" in str(exc.value)


@pytest.mark.usefixtures("no_gmsh")
def test_output_block_hitting_stack_refused_before_meshing(stack):
    g = THESIS_DESIGN.replace(alpha=math.radians(1.0))
    with pytest.raises(ParameterError) as exc:
        bridge_layout(g, stack)
    assert exc.value.name == "alpha"
    assert "clears the stack" in str(exc.value)


@pytest.mark.usefixtures("no_gmsh")
def test_stack_longer_than_mechanism_refused(stack):
    g = BridgeGeometry(notch_radius=2e-3, neck_thickness=0.3e-3, width=5e-3,
                       alpha=math.radians(40), arm_length=4.6e-3)
    long_stack = stack.replace(length=0.1)
    with pytest.raises(ParameterError) as exc:
        bridge_layout(g, long_stack)
    assert exc.value.name == "arm_length"


@pytest.mark.usefixtures("no_gmsh")
def test_strip_crossing_symmetry_line_refused(stack):
    with pytest.raises(ParameterError) as exc:
        bridge_layout(THESIS_DESIGN.replace(alpha=math.radians(45)), stack,
                      FemLayout(output_half_length=1e-3))
    assert exc.value.name == "output_half_length"


def test_bad_layout_values_named():
    with pytest.raises(ParameterError) as exc:
        FemLayout(gap=-1e-3)
    assert exc.value.name == "gap"


def test_gmsh_error_is_reported_and_state_cleaned():
    with pytest.raises(FemError, match="gmsh failed"), fem_mesh._gmsh_session("bad") as g:
        g.model.occ.cut([(2, 999)], [(2, 998)])  # no such entities: gmsh raises
    assert not gmsh.isInitialized()


def test_gmsh_state_cleaned_after_our_own_error():
    with pytest.raises(ParameterError), fem_mesh._gmsh_session("ours"):
        raise ParameterError("x", 1.0, "test")
    assert not gmsh.isInitialized()


def test_curved_quadratic_mesh_area_is_exact():
    # notch hinge between two extensions: area = (2R + 2h) h - pi R^2 (two half discs)
    R, t = 4e-3, 0.8e-3
    h = t + 2 * R
    fm = mesh_notch_hinge(R, t, size_factor=2.0)
    from skfem import Basis, ElementTriP2, Functional

    @Functional
    def one(w):
        return 1.0

    area = one.assemble(Basis(fm.mesh, ElementTriP2()))
    exact = (2 * R + 2 * h) * h - math.pi * R ** 2
    # curved 6-node triangles: measured 4e-6 relative on this mesh; the straight-edged
    # triangles of the same vertices are off by 2.8e-3, so 2e-5 tells the two apart
    assert area == pytest.approx(exact, rel=2e-5)


def test_neck_elements_are_at_most_t_over_8(quarter_mesh):
    m = quarter_mesh.mesh
    t = THESIS_DESIGN.neck_thickness
    p = m.p[:, : int(m.t.max()) + 1]
    hinges = quarter_mesh.hinge_centres()
    c = p[:, m.t].mean(axis=1)
    for hx, hy in hinges:
        near = np.hypot(c[0] - hx, c[1] - hy) < t  # elements across the neck itself
        assert near.any()
        tri = m.t[:, near]
        edges = [np.hypot(*(p[:, tri[i]] - p[:, tri[(i + 1) % 3]])) for i in range(3)]
        # gmsh honours the size field to within ~30 % on single edges; the mean is the target
        assert np.mean(edges) <= t / 8 * 1.05
        assert np.max(edges) <= t / 8 * 1.5


def test_rectangle_mesh_counts():
    fm = mesh_rectangle(0.02, 0.01, size=2.5e-3)
    tri = fm.mesh.t[:3]
    V = np.unique(tri).size
    edges = {tuple(sorted(e)) for k in range(3) for e in zip(tri[k], tri[(k + 1) % 3], strict=True)}
    F = tri.shape[1]
    # a triangulated disc: Euler's V - E + F = 1; a quadratic mesh has a node per vertex and
    # per edge
    assert V - len(edges) + F == 1
    assert fm.n_nodes == V + len(edges) and fm.n_elements == F
    assert np.all(fm.region == 0)  # one region: the mechanism


def test_meshing_prints_nothing(capfd):
    mesh_rectangle(0.01, 0.005, size=2.5e-3)
    out, err = capfd.readouterr()
    # General.Terminal = 0: gmsh's progress chatter must not reach stdout/stderr
    assert out == "" and err == ""
