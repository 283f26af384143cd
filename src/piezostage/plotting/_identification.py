"""Figures of identification.

Bode plot of an FRF and fitted models (Fig. 3.4, 3.6), GA convergence (Fig. 3.14), triangle
response and hysteresis loop, measured vs model (Fig. 3.15, 3.16), model validation (Fig. 3.7)
and the feedforward check.
"""

from __future__ import annotations

import numpy as np

from ._common import margin_layout, new_figure

__all__ = ["plot_bode", "plot_bouc_wen_identification", "plot_feedforward",
           "plot_hysteresis_fit", "plot_validation"]


def plot_bode(frf, *, fits=()):
    """Magnitude (dB re 1 m/V) and phase (deg) of a FrequencyResponse, with fitted models.

    Parameters
    ----------
    frf : FrequencyResponse
        Measured FRF, m/V against Hz (:func:`piezostage.identification.estimate_frf`).
    fits : sequence of fitted transfer functions, optional
        Drawn with their fitted phase offset and delay (``model``, ``order``,
        ``fit_percent``, ``phase_offset`` in rad, ``delay`` in s).

    Returns
    -------
    matplotlib.figure.Figure
        Magnitude and phase against frequency (Hz).
    """
    fig = new_figure(figsize=(8, 6), layout=margin_layout(left=0.85, bottom=0.6, top=0.35, hspace=0.15))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    f = frf.frequency
    ax1.semilogx(f, 20 * np.log10(frf.magnitude), lw=0.6, color="0.4", label=f"measured ({frf.method})")
    ax2.semilogx(f, np.degrees(frf.phase), lw=0.6, color="0.4")
    for fit in fits:
        g = fit.model(2j * np.pi * f) * np.exp(1j * (fit.phase_offset - 2 * np.pi * f * fit.delay))
        lbl = f"order {fit.order}: {fit.fit_percent:.1f} %"
        ax1.semilogx(f, 20 * np.log10(np.abs(g)), lw=1.2, label=lbl)
        ax2.semilogx(f, np.degrees(np.unwrap(np.angle(g))), lw=1.2)
    ax1.set_ylabel("magnitude [dB re 1 m/V]")
    ax2.set_ylabel("phase [deg]")
    ax2.set_xlabel("frequency [Hz]")
    ax1.legend()
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3, which="both")
    if fits:
        ax1.set_title("fitted models shown with the fitted phase offset and delay")
    return fig


def plot_bouc_wen_identification(result, record):
    """GA convergence, triangle response and loop, measured vs model.

    Parameters
    ----------
    result : BoucWenIdentification
        From :func:`piezostage.identification.identify_bouc_wen`.
    record : Record
        The triangle test it was identified from (t in s, u in V, y in m).

    Returns
    -------
    matplotlib.figure.Figure
        Three axes: GA objective per generation, displacement (um) against time and voltage.
    """
    fig = new_figure(figsize=(13, 4), layout=margin_layout(left=0.8, top=0.35, wspace=0.75))
    ax1, ax2, ax3 = fig.subplots(1, 3)
    ax1.plot(np.arange(1, result.history.size + 1), result.history, "o-", label="GA best")
    ax1.axhline(result.objective, color="k", ls="--", lw=0.8,
                label=f"final (refined): {result.objective:.3g}")
    ax1.legend()
    ax1.set_xlabel("generation")
    ax1.set_ylabel("best objective 100 - VAF [%]")
    ax1.set_yscale("log")
    ax1.set_title("GA convergence (Fig. 3.14)")
    ax2.plot(record.t, record.y * 1e6, lw=0.6, label="measured")
    ax2.plot(record.t, result.y_model * 1e6, lw=1.0, label="model")
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("displacement [um]")
    ax2.set_title(f"triangle test: VAF {result.vaf_percent:.2f} %")
    ax2.legend()
    ax3.plot(record.u, record.y * 1e6, lw=0.6, label="measured")
    ax3.plot(record.u, result.y_model * 1e6, lw=1.0, label="model")
    ax3.set_xlabel("stack voltage [V]")
    ax3.set_ylabel("displacement [um]")
    ax3.set_title("hysteresis (Fig. 3.16)")
    ax3.legend()
    for ax in (ax1, ax2, ax3):
        ax.grid(alpha=0.3)
    return fig


def plot_validation(result):
    """Record vs model output.

    Parameters
    ----------
    result : ValidationResult
        From :func:`piezostage.identification.validate_model`.

    Returns
    -------
    matplotlib.figure.Figure
        Measured and model displacement (um) against time, with the VAF.
    """
    fig = new_figure(figsize=(8, 4), layout=margin_layout(top=0.35))
    ax = fig.subplots()
    ax.plot(result.t, result.y * 1e6, lw=0.6, label="measured")
    ax.plot(result.t, result.y_model * 1e6, lw=1.0, label="model")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("displacement [um]")
    ax.set_title(f"VAF {result.vaf_percent:.2f} %, RMS error {result.rms_error * 1e6:.3g} um")
    ax.legend()
    ax.grid(alpha=0.3)
    return fig


def plot_feedforward(result):
    """Measured against desired displacement, without and with feedforward (last cycle).

    Parameters
    ----------
    result : FeedforwardComparison
        From :func:`piezostage.identification.compare_feedforward`.

    Returns
    -------
    matplotlib.figure.Figure
        Displacement (um) against the desired one, with the loop widths.
    """
    fig = new_figure(figsize=(6, 5), layout=margin_layout())
    ax = fig.subplots()
    last = result.evaluated
    x = result.x_desired[last] * 1e6
    ax.plot(x, result.y_linear[last] * 1e6, lw=0.8,
            label=f"linear map: width {100 * result.width_linear:.1f} %")
    ax.plot(x, result.y_feedforward[last] * 1e6, lw=0.8,
            label=f"feedforward: width {100 * result.width_feedforward:.2f} %")
    ax.plot(x, x, "k:", lw=0.8)
    ax.set_xlabel("desired displacement [um]")
    ax.set_ylabel("measured displacement [um]")
    ax.legend()
    ax.grid(alpha=0.3)
    return fig


def plot_hysteresis_fit(record, y_model, *, title: str = "model"):
    """Hysteresis loop (y against u) measured and modelled, and the error against time.

    Parameters
    ----------
    record : Record
        The measured record (t in s, u in V, y in m).
    y_model : array_like
        The model's output for ``record.u``, m.
    title : str
        The model's label in the legend.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = new_figure(figsize=(11, 4), layout=margin_layout(top=0.35))
    ax1, ax2 = fig.subplots(1, 2)
    u, y, ym = record.u, record.y, np.asarray(y_model)
    ax1.plot(u, y * 1e6, lw=0.6, color="0.4", label="measured")
    ax1.plot(u, ym * 1e6, lw=0.8, ls="--", label=title)
    ax1.set_xlabel("u [V]")
    ax1.set_ylabel("y [um]")
    ax1.legend()
    ax2.plot(record.t, (y - ym) * 1e6, lw=0.6)
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("measured - model [um]")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    return fig
