"""Figures of the virtual stage: step response and hysteresis loop."""

from __future__ import annotations

from ._common import margin_layout, new_figure

__all__ = ["plot_demo"]


def plot_demo(result):
    """Step response and triangle-test loop of a :class:`~piezostage.experiments.DemoResult`.

    Parameters
    ----------
    result : DemoResult
        The virtual stage's demo (step and triangle records; displacements in m).

    Returns
    -------
    matplotlib.figure.Figure
        Two axes: displacement (um) against time, and against the stack voltage (V).
    """
    fig = new_figure(figsize=(10, 4), layout=margin_layout(top=0.35, wspace=0.75))
    ax1, ax2 = fig.subplots(1, 2)
    st = result.step
    ax1.plot(st.t, st.y * 1e6, lw=0.6, label="measured")
    ax1.plot(st.t, st.y_true * 1e6, lw=1.0, label="true")
    ax1.set_xlabel("time [s]")
    ax1.set_ylabel("displacement [um]")
    ax1.set_title(f"{result.step_voltage:g} V step: stroke {result.stroke * 1e6:.1f} um")
    ax1.legend()
    ax1.grid(alpha=0.3)
    tri = result.triangle
    half = tri.t >= tri.t[-1] / 2
    ax2.plot(tri.u[half], tri.y[half] * 1e6, lw=0.6)
    ax2.set_xlabel("stack voltage [V]")
    ax2.set_ylabel("displacement [um]")
    ax2.set_title(f"triangle test: loop width {result.loop_width * 100:.1f} % of range")
    ax2.grid(alpha=0.3)
    return fig
