"""Actuator-mechanism matching: the stack's load line against the mechanism (thesis 2.7, Fig. 2.21).

The stack is a force source with internal stiffness K_pzt: pushing against a load of stiffness
K_in it elongates Delta = delta_0 K_pzt / (K_pzt + K_in) and pushes with F = K_in Delta
(the crossing of the two lines of Fig. 2.21). The mechanism is a linear two-port in
(stack elongation Delta, output displacement w) with symmetric stiffness matrix K:

    [F_stack ]   [K11 K12] [Delta]
    [-F_load ] = [K21 K22] [  w  ]

so the free output stroke is w = -K12/K22 Delta, and with the output blocked (w = 0) the output
force is F_bl = -K12 Delta_bl, Delta_bl = delta_0 K_pzt / (K_pzt + K11).
The thesis instead divides the working force by the ratio (F / R_amp, a lossless lever); both are
reported. Eq. (2.27), K_in < K_pzt, is checked.
"""

from __future__ import annotations

import numpy as np

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_range
from ._materials import StackActuator

__all__ = ["STANDARD_GRAVITY", "ActuatorMatch", "match_actuator"]

STANDARD_GRAVITY = 9.80665
"""g in m/s^2 (the thesis uses 9.81)."""


@frozen
class ActuatorMatch:
    """Working point of a stack in a mechanism (SI units).

    Attributes
    ----------
    stack_stiffness : float
        K_pzt, N/m.
    free_stroke : float
        Unloaded stack elongation at the drive voltage, m.
    blocked_force : float
        Stack force when clamped, N.
    input_stiffness : float
        K_in = stack force / stack elongation with the output unloaded, N/m.
    amplification_ratio : float
        Output displacement / stack elongation, output unloaded.
    working_stroke : float
        Stack elongation in the mechanism, m (Fig. 2.21's crossing, x).
    working_force : float
        Stack force there, N (Fig. 2.21's crossing, y).
    output_stroke : float
        Free output displacement = ratio x working stroke, m.
    output_stiffness : float
        Stiffness seen at the output with the stack (undriven) in place, N/m.
    output_force : float
        Output force with the output blocked (the largest static force the stage can exert), N.
    payload_mass : float
        output_force / g, kg: the weight the stage can just lift.
    output_force_lossless : float
        The thesis's figure: working_force / amplification_ratio, N.
    payload_mass_lossless : float
        output_force_lossless / g, kg (the thesis's 354 g).
    stiffness_ok : bool
        K_in < K_pzt (Eq. 2.27).
    """

    stack_stiffness: float
    free_stroke: float
    blocked_force: float
    input_stiffness: float
    amplification_ratio: float
    working_stroke: float
    working_force: float
    output_stroke: float
    output_stiffness: float
    output_force: float
    payload_mass: float
    output_force_lossless: float
    payload_mass_lossless: float
    stiffness_ok: bool

    @property
    def stiffness_margin(self) -> float:
        """1 - K_in / K_pzt (> 0 when Eq. 2.27 holds)."""
        return 1.0 - self.input_stiffness / self.stack_stiffness


def match_actuator(stack: StackActuator, stiffness_matrix, *, voltage: float | None = None,
                   ) -> ActuatorMatch:
    """Load line of ``stack`` against a mechanism with two-port ``stiffness_matrix``.

    Parameters
    ----------
    stack : StackActuator
        The piezo stack (free stroke, m; stiffness K_pzt, N/m; voltage range, V).
    stiffness_matrix : (2, 2) array
        Mechanism stiffness in (stack elongation, output displacement), N/m
        (:attr:`BridgeAnalysis.stiffness_matrix`).
    voltage : float, optional
        Drive voltage, V; the free stroke scales linearly from ``min_voltage`` (0 stroke) to
        ``max_voltage`` (full free stroke). Default: ``max_voltage``.

    Returns
    -------
    ActuatorMatch
        Working stroke and force (Fig. 2.21's crossing), output stroke and force, payload.

    Examples
    --------
    The working stroke is the crossing of the two lines, ``delta_0 K_pzt / (K_pzt + K_in)``:

    >>> from piezostage.design import analyze_bridge, get_stack, match_actuator
    >>> stack = get_stack("pst150-10x10-20")
    >>> m = match_actuator(stack, analyze_bridge().stiffness_matrix)
    >>> closed_form = stack.free_stroke * stack.stiffness / (stack.stiffness + m.input_stiffness)
    >>> print(f"{m.working_stroke * 1e6:.3f} um, {closed_form * 1e6:.3f} um")
    25.871 um, 25.871 um
    """
    K = np.asarray(stiffness_matrix, dtype=float)
    if K.shape != (2, 2) or not np.all(np.isfinite(K)):
        raise ParameterError("stiffness_matrix", K.shape, "a finite 2 x 2 matrix, N/m")
    if voltage is None:
        voltage = stack.max_voltage
    check_range("voltage", voltage, stack.min_voltage, stack.max_voltage, unit="V")
    delta0 = stack.free_stroke * (voltage - stack.min_voltage) / stack.voltage_range
    kp = stack.stiffness
    k11, k12, k22 = K[0, 0], 0.5 * (K[0, 1] + K[1, 0]), K[1, 1]
    k_in = k11 - k12**2 / k22
    ratio = -k12 / k22
    work = delta0 * kp / (kp + k_in)
    force = k_in * work
    d_blocked = delta0 * kp / (kp + k11)
    f_out = abs(k12) * d_blocked
    k_out = k22 - k12**2 / (k11 + kp)
    f_lossless = force / ratio if ratio != 0 else float("inf")
    return ActuatorMatch(
        stack_stiffness=kp, free_stroke=delta0, blocked_force=kp * delta0,
        input_stiffness=float(k_in), amplification_ratio=float(ratio),
        working_stroke=float(work), working_force=float(force),
        output_stroke=float(ratio * work), output_stiffness=float(k_out),
        output_force=float(f_out), payload_mass=float(f_out / STANDARD_GRAVITY),
        output_force_lossless=float(f_lossless),
        payload_mass_lossless=float(f_lossless / STANDARD_GRAVITY),
        stiffness_ok=bool(k_in < kp),
    )
