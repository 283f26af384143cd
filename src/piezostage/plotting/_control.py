"""Figures of the control chapter (thesis Fig. 3.20 and 3.26-3.31).

Tracking and error comparisons (Fig. 3.26-3.31), the Bode plots of ZPETC, closed loop and their
product (Fig. 3.20), and the iteration curve of iterative learning control.
"""

from __future__ import annotations

import numpy as np

from ._common import margin_layout, new_figure

__all__ = ["plot_ilc", "plot_tracking", "plot_zpetc_bode"]


def plot_tracking(results, *, zoom: tuple[float, float] | None = None):
    """Plot the reference and position (top) and the error (bottom) of several runs.

    Parameters
    ----------
    results : sequence of TrackingResult
        Runs on the same reference (e.g. the four architectures).
    zoom : (float, float), optional
        Time window, s (Fig. 3.27 shows 4 to 5 s of the staircase).

    Returns
    -------
    matplotlib.figure.Figure
        Two axes: true position and error, in um, against time in s.
    """
    from .._errors import ParameterError

    for res in results:
        if res.y_true is None:
            raise ParameterError("results", f"a {res.controller} run with y_true None",
                                 "runs that kept the true position (track without "
                                 "outputs_only=True)")
    fig = new_figure(figsize=(10, 6), layout=margin_layout(left=0.85, hspace=0.15))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    r0 = results[0]
    sel = slice(None)
    if zoom is not None:
        sel = (r0.t >= zoom[0]) & (r0.t <= zoom[1])
    ax1.plot(r0.t[sel], r0.r[sel] * 1e6, "k--", lw=1.0, label="reference")
    for res in results:
        ax1.plot(res.t[sel], res.y_true[sel] * 1e6, lw=0.8, label=res.controller)
        ax2.plot(res.t[sel], (res.r[sel] - res.y_true[sel]) * 1e6, lw=0.8,
                 label=f"{res.controller}: VAF {res.metrics.vaf_percent:.2f} %")
    ax1.set_ylabel("position [um] (true)")
    ax1.legend(fontsize=8)
    ax1.grid(alpha=0.3)
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("error r - y_true [um]")
    ax2.legend(fontsize=8)
    ax2.grid(alpha=0.3)
    return fig


def plot_zpetc_bode(filt, *, f_min: float = 0.1):
    """Plot the magnitude and phase of G_zpetc, G_cl and G_zpetc G_cl (thesis Fig. 3.20).

    Parameters
    ----------
    filt : ZPETC
        The filter (it holds the closed loop it was designed for).
    f_min : float
        Lowest frequency, Hz (up to the Nyquist frequency).

    Returns
    -------
    matplotlib.figure.Figure
        Two axes: magnitude in dB and phase in degrees, against frequency in Hz.
    """
    f = np.logspace(np.log10(f_min), np.log10(0.5 / filt.sample_time), 600)[:-1]
    gz = filt.frequency_response(f)
    gc = filt.loop_response(f)
    fig = new_figure(figsize=(8, 6), layout=margin_layout(left=0.85, bottom=0.6, hspace=0.15))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for g, label in ((gz, "ZPETC"), (gc, "closed loop"), (gz * gc, "ZPETC x closed loop")):
        ax1.semilogx(f, 20 * np.log10(np.abs(g)), label=label)
        ax2.semilogx(f, np.degrees(np.unwrap(np.angle(g))), label=label)
    ax1.set_ylabel("magnitude [dB]")
    ax1.legend()
    ax1.grid(alpha=0.3, which="both")
    ax2.set_ylabel("phase [deg]")
    ax2.set_xlabel("frequency [Hz]")
    ax2.grid(alpha=0.3, which="both")
    return fig


def plot_ilc(results):
    """Plot the iteration curve of iterative learning control beside the noise floor.

    Top: RMS of the measured error (sensor view), of the true error, and of the in-band error
    ``Q[e]`` per trial, with the estimated sensor noise and the measured in-band noise floor
    as horizontal lines (log scale, nm). Bottom: VAF per trial.

    Parameters
    ----------
    results : ILCResult or sequence of ILCResult
        E.g. one per architecture.

    Returns
    -------
    matplotlib.figure.Figure
        Two axes: RMS errors in nm (log scale) and VAF in percent, against the trial.
    """
    if not isinstance(results, (list, tuple)):
        results = [results]
    fig = new_figure(figsize=(9, 6), layout=margin_layout(left=0.85, hspace=0.15))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for i, res in enumerate(results):
        color = f"C{i}"
        n = [it.trial for it in res.iterations]
        tag = res.controller + ("" if getattr(res, "feedback", "design") == "design"
                                else f", {res.feedback} feedback")
        ax1.semilogy(n, [it.rms_error * 1e9 for it in res.iterations], "o-", color=color,
                     label=f"{tag}: measured")
        ax1.semilogy(n, [it.rms_error_true * 1e9 for it in res.iterations], "s--",
                     color=color, label=f"{tag}: true")
        ax1.semilogy(n, [it.inband_error * 1e9 for it in res.iterations], "^:", color=color,
                     label=f"{tag}: in Q's band")
        ax1.axhline(res.inband_noise_floor * 1e9, color=color, lw=0.8, ls="-.")
        ax2.plot(n, [it.vaf_percent for it in res.iterations], "o-", color=color, label=tag)
    ax1.axhline(results[0].noise_rms * 1e9, color="k", lw=1.0,
                label=f"sensor noise (estimated) {results[0].noise_rms * 1e9:.0f} nm")
    ax1.plot([], [], "k-.", lw=0.8, label="in-band noise floor (measured)")
    ax1.set_ylabel("RMS error [nm]")
    ax1.legend(fontsize=7, ncol=2)
    ax1.grid(alpha=0.3, which="both")
    ax2.set_xlabel("trial")
    ax2.set_ylabel("VAF [%] (measured)")
    ax2.legend(fontsize=8)
    ax2.grid(alpha=0.3)
    return fig
