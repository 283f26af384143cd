"""Figures of the mechanism design: load line (Fig. 2.21), GA convergence, hinge-model errors."""

from __future__ import annotations

import numpy as np

from ._common import margin_layout, new_figure

__all__ = ["plot_convergence", "plot_hinge_models", "plot_load_line"]


def plot_load_line(analysis):
    """Stack load line against the mechanism's input stiffness (thesis Fig. 2.21).

    Parameters
    ----------
    analysis : BridgeAnalysis
        From :func:`piezostage.design.analyze_bridge` (its ``match`` is drawn).

    Returns
    -------
    matplotlib.figure.Figure
        Stack force (N) against its elongation (um), with the working point.
    """
    m = analysis.match
    fig = new_figure(figsize=(6, 4.5), layout=margin_layout(top=0.35))
    ax = fig.subplots()
    x = np.linspace(0.0, m.free_stroke, 50)
    ax.plot(x * 1e6, m.blocked_force * (1 - x / m.free_stroke), label="stack (full voltage)")
    ax.plot(x * 1e6, m.input_stiffness * x, label=f"mechanism K_in = "
            f"{m.input_stiffness / 1e6:.3g} N/um")
    ax.plot([m.working_stroke * 1e6], [m.working_force], "ko")
    ax.annotate(f"{m.working_stroke * 1e6:.1f} um, {m.working_force:.1f} N",
                (m.working_stroke * 1e6, m.working_force), textcoords="offset points",
                xytext=(-90, 10))
    ax.set_xlabel("stack elongation [um]")
    ax.set_ylabel("stack force [N]")
    ax.set_ylim(0, max(m.working_force * 3, 1.0))
    ax.set_title(f"load line: output stroke {m.output_stroke * 1e6:.0f} um, "
                 f"ratio {analysis.amplification_ratio:.2f}")
    ax.legend()
    ax.grid(alpha=0.3)
    return fig


def plot_convergence(result):
    """Best and mean feasible amplification ratio per GA generation.

    Parameters
    ----------
    result : OptimizationResult
        From :func:`piezostage.design.optimize_bridge`.

    Returns
    -------
    matplotlib.figure.Figure
        Ratio against generation, with the SLSQP polish's ratio when there is one.
    """
    h = result.history
    fig = new_figure(figsize=(6, 4), layout=margin_layout())
    ax = fig.subplots()
    ax.plot(h["generation"], h["best_ratio"], "o-", label="best feasible")
    ax.plot(h["generation"], h["mean_ratio"], ".--", label="population mean (feasible)")
    if result.polish:
        ax.axhline(result.polish["ratio"], color="k", lw=0.8, label="SLSQP polish")
    ax.set_xlabel("generation")
    ax.set_ylabel("amplification ratio")
    ax.legend()
    ax.grid(alpha=0.3)
    return fig


def plot_hinge_models(t_over_r, errors: dict):
    """Relative error of each hinge model's rotational compliance against the exact integral.

    Parameters
    ----------
    t_over_r : array_like
        t / R of the evaluated hinges.
    errors : dict of str to array_like
        Model name -> relative errors (fractions) at ``t_over_r``.

    Returns
    -------
    matplotlib.figure.Figure
        Error in percent against t/R, one line per model.
    """
    fig = new_figure(figsize=(6, 4), layout=margin_layout())
    ax = fig.subplots()
    for name, err in errors.items():
        ax.plot(t_over_r, 100 * np.asarray(err), label=name)
    ax.set_xlabel("t / R")
    ax.set_ylabel("error of alpha_z/M_z vs exact [%]")
    ax.legend()
    ax.grid(alpha=0.3)
    return fig
