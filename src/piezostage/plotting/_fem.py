"""Figures of the finite-element analyses.

Deformed shape and von Mises stress (Fig. 2.27, 2.29), mode shapes, the FEM FRF beside the
identified model (Fig. 2.31, 3.32), mesh convergence and FEM vs PRBM over many designs.
"""

from __future__ import annotations

import math

import numpy as np

from ._common import margin_layout, new_figure

__all__ = ["plot_fem_comparison", "plot_fem_convergence", "plot_fem_frf", "plot_fem_modes",
           "plot_fem_static"]


def _vertex_field(fmesh, u):
    """Vertex displacements (2, n_vertices) of a P2 vector solution."""
    from skfem import ElementTriP2, ElementVector
    from skfem.assembly import Dofs

    # the numbering of the degrees of freedom only (a Basis would evaluate the element's
    # functions at every quadrature point too: 20 times the time)
    nd = Dofs(fmesh.mesh, ElementVector(ElementTriP2())).nodal_dofs
    return np.vstack([u[nd[0]], u[nd[1]]])


def _draw_shape(ax, fmesh, u, scale, *, values=None, cmap="viridis", label=None, fig=None):
    m = fmesh.mesh
    d = _vertex_field(fmesh, u)
    p = m.p[:, :d.shape[1]]  # a quadratic mesh lists its vertices first
    x, y = p[0] + scale * d[0], p[1] + scale * d[1]
    tri = m.t[:3].T
    ax.triplot(p[0] * 1e3, p[1] * 1e3, tri, color="0.8", lw=0.2)
    if values is None:
        ax.triplot(x * 1e3, y * 1e3, tri, color="C0", lw=0.3)
    else:
        pc = ax.tripcolor(x * 1e3, y * 1e3, tri, values, shading="gouraud", cmap=cmap)
        if fig is not None:
            fig.colorbar(pc, ax=ax, label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")


def _scale(fmesh, u) -> float:
    d = _vertex_field(fmesh, u)
    peak = float(np.abs(d).max())
    size = float(np.ptp(fmesh.mesh.p[1]))
    return 0.15 * size / peak if peak > 0 else 1.0


def plot_fem_static(result):
    """Deformed shape and von Mises stress of a :class:`~piezostage.fem.StaticResult`.

    Parameters
    ----------
    result : StaticResult
        From :func:`piezostage.fem.static_analysis`.

    Returns
    -------
    matplotlib.figure.Figure
        Deformed mesh (exaggerated, mm) and the von Mises stress (MPa).
    """
    fm = result.fmesh
    u = result.displacement
    scale = _scale(fm, u)
    nv = int(fm.mesh.t[:3].max()) + 1
    vm_v = np.zeros(nv)
    count = np.zeros(nv)
    mech = np.flatnonzero(fm.region == 0)
    t3 = fm.mesh.t[:3, mech]
    np.add.at(vm_v, t3.ravel(), result.von_mises[:, :3].T.ravel())
    np.add.at(count, t3.ravel(), 1.0)
    vm_v = np.divide(vm_v, count, out=np.zeros(nv), where=count > 0) / 1e6
    fig = new_figure(figsize=(11, 8), layout=margin_layout(left=0.8, bottom=0.3, top=0.35, hspace=0.6))
    ax1, ax2 = fig.subplots(2, 1)
    _draw_shape(ax1, fm, u, scale)
    ax1.set_title(f"deformed shape x{scale:.0f} at {result.voltage:g} V: ratio "
                  f"{result.amplification_ratio:.3f}, output {result.output_displacement * 1e6:.1f}"
                  f" um per block ({result.model} model, {result.n_nodes} nodes)")
    _draw_shape(ax2, fm, u, 0.0, values=vm_v, cmap="inferno", label="von Mises [MPa]", fig=fig)
    ax2.set_title(f"von Mises stress: max {result.max_von_mises / 1e6:.1f} MPa; per hinge "
                  + ", ".join(f"{s / 1e6:.1f}" for s in result.hinge_max_von_mises) + " MPa")
    return fig


def plot_fem_modes(modal, *, n: int = 4):
    """Draw the first ``n`` mode shapes of a :class:`~piezostage.fem.ModalResult`.

    Parameters
    ----------
    modal : ModalResult
        From :func:`piezostage.fem.modal_analysis`.
    n : int
        Number of modes drawn (at most the number computed).

    Returns
    -------
    matplotlib.figure.Figure
        One panel per mode with its frequency (Hz).
    """
    k = min(n, len(modal.frequencies))
    fig = new_figure(figsize=(11, 2.6 * k), layout=margin_layout(left=0.2, top=0.35, hspace=0.8))
    axes = np.atleast_1d(fig.subplots(k, 1))
    for i, ax in enumerate(axes):
        phi = modal.modes[:, i]
        _draw_shape(ax, modal.fmesh, phi, _scale(modal.fmesh, phi))
        share = (modal.output_participation[i] * modal.voltage_participation[i]
                 / (2 * math.pi * modal.frequencies[i]) ** 2)
        ax.set_title(f"mode {i + 1}: {modal.frequencies[i]:.1f} Hz, static closing per volt "
                     f"{share * 1e6:+.3g} um/V")
    return fig


def plot_fem_frf(harmonic, *, identified=None, extra=None):
    """FEM FRF (voltage -> closing of the output blocks) beside the identified model.

    Parameters
    ----------
    harmonic : HarmonicResult
        From :func:`piezostage.fem.harmonic_analysis` (m/V against Hz).
    identified : python-control LTI, optional
        The identified model (Eq. 3.1 shape), u [V] -> x [m].
    extra : list of (label, HarmonicResult), optional
        More FEM curves (other mountings or damping).

    Returns
    -------
    matplotlib.figure.Figure
        Magnitude (dB re 1 m/V) and phase (deg) against frequency (Hz).
    """
    f = harmonic.frequency
    fig = new_figure(figsize=(8, 6), layout=margin_layout(left=0.85, hspace=0.15))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    label0 = f"FEM ({harmonic.modal.model}, {harmonic.modal.mounting}; {harmonic.damping})"
    curves = [(label0, harmonic), *(extra or [])]
    for label, h in curves:
        ax1.plot(h.frequency, h.magnitude * 1e6, label=label)
        ax2.plot(h.frequency, np.degrees(h.phase))
    if identified is not None:
        w = 2 * math.pi * np.maximum(f, 1e-3)
        H = np.array([complex(identified(1j * wi)) for wi in w])
        ax1.plot(f, np.abs(H) * 1e6, "k--", label="identified model (Eq. 3.1 shape)")
        ax2.plot(f, np.degrees(np.unwrap(np.angle(H))), "k--")
    ax1.set_ylabel("|X/V| [um/V]")
    ax1.set_yscale("log")
    ax1.legend(fontsize=7)
    ax1.grid(alpha=0.3, which="both")
    ax2.set_ylabel("phase [deg]")
    ax2.set_xlabel("frequency [Hz]")
    ax2.grid(alpha=0.3)
    return fig


def plot_fem_convergence(conv):
    """Amplification ratio and peak hinge stress against the neck element size.

    Parameters
    ----------
    conv : ConvergenceResult
        From :func:`piezostage.fem.convergence_study`.

    Returns
    -------
    matplotlib.figure.Figure
        Two axes: ratio and stress (MPa) against the neck element size (um).
    """
    fig = new_figure(figsize=(9, 4), layout=margin_layout(top=0.35))
    ax1, ax2 = fig.subplots(1, 2)
    h = conv.neck_sizes * 1e3
    ax1.semilogx(h, conv.ratios, "o-")
    ax1.axhline(conv.converged_ratio, color="k", ls="--", lw=0.8,
                label=f"extrapolated {conv.converged_ratio:.4f}")
    ax1.axhspan(conv.converged_ratio * 0.995, conv.converged_ratio * 1.005, color="C2",
                alpha=0.15, label="+-0.5 %")
    ax1.set_xlabel("element size at the necks [mm]")
    ax1.set_ylabel("amplification ratio")
    ax1.legend()
    ax1.grid(alpha=0.3, which="both")
    ax2.semilogx(h, conv.peak_stresses / 1e6, "s-", color="C1")
    ax2.axhline(conv.converged_stress / 1e6, color="k", ls="--", lw=0.8)
    ax2.set_xlabel("element size at the necks [mm]")
    ax2.set_ylabel("peak hinge von Mises [MPa]")
    ax2.grid(alpha=0.3, which="both")
    return fig


def plot_fem_comparison(comp):
    """PRBM error against the FEM for each hinge model, against t/R and alpha.

    Parameters
    ----------
    comp : ComparisonResult
        From :func:`piezostage.fem.prbm_comparison`.

    Returns
    -------
    matplotlib.figure.Figure
        Ratio error (percent) against t/R and against alpha (deg), one series per model.
    """
    fig = new_figure(figsize=(11, 4), layout=margin_layout(top=0.35))
    ax1, ax2, ax3 = fig.subplots(1, 3)
    alpha = np.degrees([g.alpha for g in comp.geometries])
    for j, m in enumerate(comp.models):
        mk = "os^v"[j % 4]
        ax1.plot(alpha, comp.ratio_error[:, j] * 100, mk, label=m, alpha=0.8)
        ax2.plot(comp.t_over_r, comp.ratio_error[:, j] * 100, mk, label=m, alpha=0.8)
        ax3.plot(alpha, comp.stiffness_error[:, j] * 100, mk, label=m, alpha=0.8)
    ax1.set_xlabel("alpha [deg]")
    ax1.set_ylabel("PRBM ratio / FEM ratio - 1 [%]")
    ax2.set_xlabel("t/R")
    ax2.set_ylabel("PRBM ratio / FEM ratio - 1 [%]")
    ax3.set_xlabel("alpha [deg]")
    ax3.set_ylabel("PRBM K_in / FEM K_in - 1 [%]")
    for ax in (ax1, ax2, ax3):
        ax.axhline(0, color="k", lw=0.6)
        ax.grid(alpha=0.3)
    ax1.legend()
    return fig
