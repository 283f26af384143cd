"""Compiled kernel of the virtual stage (numba).

The set-up of thesis Fig. 3.2 as four small per-sample functions, in the order the real-time
loop sees them: the ADC reads the sensor (:func:`sensor_reading` of :func:`output`), then the
DAQ writes the new command, which goes through the amplifier (:func:`amplifier_output`), a
small play operator (:func:`~piezostage.hysteresis.play`), the Bouc-Wen operator (:func:`~piezostage.hysteresis._bouc_wen.hysteresis_step`) and the discretised
linear dynamics (:func:`linear_step`). Closed-loop simulations compose them sample by sample
in their own compiled loops; :func:`run_open_loop` runs them in three passes (the input path
does not depend on the output when the loop is open), which keeps each pass's dependency chain
short and the whole run several times faster than a fused loop.

The packed parameter vector ``pv`` has the layout given by the ``P_*`` indices below.
"""

from __future__ import annotations

import numba
import numpy as np

from ..hysteresis import hysteresis_step

__all__ = [
    "amplifier_output",
    "linear_step",
    "modal_blocks",
    "output",
    "run_open_loop",
    "sensor_reading",
    "stage_step",
]

(P_DAC_LSB, P_DAC_RANGE, P_GAIN, P_VMIN, P_VMAX, P_MAX_DU, P_D, P_ALPHA, P_BETA, P_GAMMA, P_N,
 P_DU_MAX, P_SENSOR_GAIN, P_SENSITIVITY, P_ADC_LSB, P_ADC_RANGE, P_PLAY, P_X0) = range(18)
N_PV = 18
# state vector: Bouc-Wen h (m), stack voltage of the last sample (V), play-operator output (V)
S_H, S_U, S_P = 0, 1, 2

_jit = numba.njit(cache=True, error_model="numpy", inline="always")


@_jit
def _clamp_code(q, lsb, full_scale):
    # a converter's codes span [-full_scale, full_scale - lsb]
    top = full_scale - lsb
    if q > top:
        q = top
    elif q < -full_scale:
        q = -full_scale
    return q


@_jit
def _quantise(v, lsb, full_scale):
    return _clamp_code(np.floor(v / lsb + 0.5) * lsb, lsb, full_scale)


@_jit
def _quantise_scaled(x, den, mul, lsb, full_scale):
    """Return ``_quantise(x / den * mul, lsb, full_scale)``, bit for bit, with no division.

    The code ``floor(fl(fl(fl(x / den) mul) / lsb) + 0.5)`` is found from the estimate
    ``x K + 0.5`` with ``K = mul / (den lsb)`` (a loop invariant, off the per-sample
    dependency chain): the estimate is within 8 rounding units (``2**-53``) of the three-operation
    value, times ``|x K|``, plus the addition's half unit each, so wherever it lies more than
    ``1e-12 (1 + |x K|)`` (a thousand times that bound) from an integer both round down to the
    same integer; there (all but about one sample in 1e11 on a smooth signal) the two exact
    divisions, about 13 cycles each on the loop's dependency chain, are skipped. Elsewhere, and for
    NaN, infinities and codes beyond 2**40 (the test fails), the exact operations are done.
    """
    w = x * (mul / (den * lsb)) + 0.5
    k = np.floor(w)
    f = w - k  # w's fraction (to a rounding unit, far below tol)
    tol = 1e-12 * (1.0 + abs(w))
    if not (f > tol and f < 1.0 - tol):
        k = np.floor(x / den * mul / lsb + 0.5)
    return _clamp_code(k * lsb, lsb, full_scale)


@_jit
def output(x, C):
    """Return the true displacement C x of the linear state.

    Parameters
    ----------
    x : ndarray
        Linear state, m.
    C : ndarray
        Output row.

    Returns
    -------
    float
        Displacement, m.
    """
    y = 0.0
    for i in range(x.shape[0]):
        y += C[i] * x[i]
    return y


@_jit
def sensor_reading(y_true, noise, pv):
    """Return the measured displacement: reading y/1.5 + noise, 16-bit ADC, scaled back by 1.5.

    Parameters
    ----------
    y_true : float
        True displacement, m.
    noise : float
        Measurement noise, m.
    pv : ndarray
        Packed parameters (sensor gain and sensitivity, ADC LSB and range).

    Returns
    -------
    float
        Measured displacement, m.
    """
    g = pv[P_SENSOR_GAIN]
    s = pv[P_SENSITIVITY]
    # _quantise((y_true + noise) / g * s, ...), the same bits, two divisions fewer
    volts = _quantise_scaled(y_true + noise, g, s, pv[P_ADC_LSB], pv[P_ADC_RANGE])
    return volts / s * g


@_jit
def amplifier_output(u_cmd, u_prev, pv):
    """Return the stack voltage for a command: DAC, gain, stack range, slew limit.

    Parameters
    ----------
    u_cmd : float
        Command, V at the stack.
    u_prev : float
        Stack voltage of the previous sample, V.
    pv : ndarray
        Packed parameters (DAC LSB and range, gain, voltage range, largest step per sample).

    Returns
    -------
    float
        Stack voltage, V.
    """
    gain = pv[P_GAIN]
    # _quantise(u_cmd / gain, ...) * gain, the same bits, with no division
    target = _quantise_scaled(u_cmd, gain, 1.0, pv[P_DAC_LSB], pv[P_DAC_RANGE]) * gain
    if target < pv[P_VMIN]:
        target = pv[P_VMIN]
    elif target > pv[P_VMAX]:
        target = pv[P_VMAX]
    du = target - u_prev
    lim = pv[P_MAX_DU]
    if du > lim:
        du = lim
    elif du < -lim:
        du = -lim
    return u_prev + du


def modal_blocks(A: np.ndarray, band: int) -> np.ndarray:
    """Return the layout of A's leading 1x1 and 2x2 diagonal blocks, for :func:`linear_step`.

    Found once per run instead of in every step: the block starts in increasing order, then the
    first row they do not cover (``len(A)`` for the real modal form the twin uses: every row).
    A 2x2 block is a pair of rows coupled by ``A[i, i + 1]`` or ``A[i + 1, i]``; the blocks stop
    at three coupled states (the banded loop does the rest) and, for ``band != 1``, at once.

    Parameters
    ----------
    A : ndarray
        Discrete state matrix.
    band : int
        Bandwidth of A (:meth:`~piezostage.stage.VirtualStage.kernel_arrays`).

    Returns
    -------
    ndarray of int64
        Block starts, then the first row not in a block.
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    starts = []
    i = 0
    while band == 1 and i < n:
        starts.append(i)
        if i + 1 < n and (A[i, i + 1] != 0.0 or A[i + 1, i] != 0.0):
            if i + 2 < n and (A[i + 1, i + 2] != 0.0 or A[i + 2, i + 1] != 0.0):
                starts.pop()
                break  # three coupled states: not a 2x2 block
            i += 2
        else:
            i += 1
    return np.array([*starts, i], dtype=np.int64)


@_jit
def linear_step(x, v, A, B, band, blocks, work):
    """Advance x <- A x + B v (one zero-order-hold step); ``work`` is scratch of x's size.

    ``band`` is the bandwidth of A (A[i, j] = 0 for |i - j| > band): 1 for the real modal form
    the twin uses (1x1 and 2x2 blocks), len(x) for a dense A. The leading diagonal blocks
    (``blocks``, from :func:`modal_blocks`) are stepped with their states in registers, the
    rows after them by the banded loop: the same sums in the same order either way (the terms
    the banded loop would add beyond a block are exact zeros).

    Parameters
    ----------
    x : ndarray
        Linear state, m; updated in place.
    v : float
        Input x_h of the linear part, m.
    A, B : ndarray
        Discrete state matrix and input column.
    band : int
        Bandwidth of A.
    blocks : ndarray
        :func:`modal_blocks` of A and band (integers; float64 holding them is accepted).
    work : ndarray
        Scratch, the size of x.

    Returns
    -------
    None
        ``x`` is updated in place.
    """
    n = x.shape[0]
    nb = blocks.shape[0] - 1
    for b in range(nb):
        i = int(blocks[b])
        if int(blocks[b + 1]) - i == 2:
            s0 = x[i]
            s1 = x[i + 1]
            x[i] = B[i] * v + A[i, i] * s0 + A[i, i + 1] * s1
            x[i + 1] = B[i + 1] * v + A[i + 1, i] * s0 + A[i + 1, i + 1] * s1
        else:
            x[i] = B[i] * v + A[i, i] * x[i]
    start = int(blocks[nb])
    if start < n:
        # the banded loop from the first row not in a block (its one term on a row done above
        # has a zero coefficient)
        for i in range(start, n):
            acc = B[i] * v
            for j in range(max(0, i - band), min(n, i + band + 1)):
                acc += A[i, j] * x[j]
            work[i] = acc
        for i in range(start, n):
            x[i] = work[i]


@_jit
def stage_step(x, h, p, u_prev, u_cmd, A, B, band, blocks, pv, work):
    """Apply one sample's command.

    Returns ``(u, h, p)``: the stack voltage, the Bouc-Wen state and the play-operator state.
    The linear state ``x`` advances in place. The scalars are returned rather than stored so
    that compiled loops keep them in registers.

    Parameters
    ----------
    x : ndarray
        Linear state, m; updated in place.
    h : float
        Bouc-Wen state, m.
    p : float
        Play-operator output, V.
    u_prev : float
        Stack voltage of the previous sample, V.
    u_cmd : float
        Command, V at the stack.
    A, B : ndarray
        Discrete state matrix and input column.
    band : int
        Bandwidth of A.
    blocks : ndarray
        :func:`modal_blocks` of A and band.
    pv : ndarray
        Packed parameters.
    work : ndarray
        Scratch, the size of x.

    Returns
    -------
    u, h, p : float
        Stack voltage (V), Bouc-Wen state (m), play output (V) after the sample.
    """
    u = amplifier_output(u_cmd, u_prev, pv)
    h, pn = hysteresis_step(h, p, u, pv[P_D], pv[P_ALPHA], pv[P_BETA], pv[P_GAMMA], pv[P_N],
                            pv[P_DU_MAX], pv[P_PLAY])
    linear_step(x, pv[P_D] * u - h - pv[P_X0], A, B, band, blocks, work)
    return u, h, pn


# nogil: VirtualStage.simulate draws the next block's noise (and a caller may write the last
# block) in another thread while this runs
@numba.njit(cache=True, error_model="numpy", nogil=True)
def run_open_loop(u_cmd, noise, A, B, C, band, pv, x, st, u_out, y_true, y_meas):
    """Run the stage open loop over a block of samples; ``x`` and ``st`` carry the state.

    Sample k reads the sensor before command k is applied, as in the real-time loop.

    Parameters
    ----------
    u_cmd : ndarray, shape (N,)
        Stack voltage commands, V.
    noise : ndarray, shape (N,)
        Measurement noise, m.
    A, B, C : ndarray
        Discrete linear part (:meth:`~piezostage.stage.VirtualStage.kernel_arrays`).
    band : int
        Bandwidth of A (1: the real modal form).
    pv : ndarray
        Packed parameters (:meth:`~piezostage.stage.VirtualStage.packed_parameters`).
    x : ndarray
        Linear state, m; updated in place.
    st : ndarray, shape (3,)
        (h in m, last stack voltage in V, play output in V); updated in place.
    u_out, y_true, y_meas : ndarray, shape (N,)
        Filled with the stack voltage (V), the true and the measured displacement (m).

    Returns
    -------
    None
        The outputs are written into ``u_out``, ``y_true`` and ``y_meas``.
    """
    v = np.empty(u_cmd.shape[0])
    _input_path(u_cmd, pv, st, u_out, v)
    if band <= 1:
        _modal_response(v, A, B, C, x, y_true)
    else:
        _dense_response(v, A, B, C, band, x, y_true)
    _sensor_path(y_true, noise, pv, y_meas)


@numba.njit(cache=True, error_model="numpy")
def _input_path(u_cmd, pv, st, u_out, v):
    h = st[S_H]
    u = st[S_U]
    p = st[S_P]
    d, alpha, beta, gamma, n, du_max = (pv[P_D], pv[P_ALPHA], pv[P_BETA], pv[P_GAMMA], pv[P_N],
                                        pv[P_DU_MAX])
    r = pv[P_PLAY]
    x0 = pv[P_X0]
    for k in range(u_cmd.shape[0]):
        u = amplifier_output(u_cmd[k], u, pv)
        h, p = hysteresis_step(h, p, u, d, alpha, beta, gamma, n, du_max, r)
        u_out[k] = u
        v[k] = d * u - h - x0
    st[S_H] = h
    st[S_U] = u
    st[S_P] = p


@numba.njit(cache=True, error_model="numpy")
def _sensor_path(y_true, noise, pv, y_meas):
    for k in range(y_true.shape[0]):
        y_meas[k] = sensor_reading(y_true[k], noise[k], pv)


@numba.njit(cache=True, error_model="numpy")
def _dense_response(v, A, B, C, band, x, y):
    # band > 1: no diagonal blocks, every row by the banded loop (modal_blocks gives [0])
    work = np.empty_like(x)
    blocks = np.zeros(1, dtype=np.int64)
    for k in range(v.shape[0]):
        y[k] = output(x, C)
        linear_step(x, v[k], A, B, band, blocks, work)


@numba.njit(cache=True, error_model="numpy")
def _modal_response(v, A, B, C, x, y):
    """y[k] = C x_k for x_{k+1} = A x_k + B v_k with A made of 1x1 and 2x2 diagonal blocks.

    Each block runs over the whole record with its state in registers, several times faster
    than stepping all states sample by sample.
    """
    n = x.shape[0]
    for k in range(v.shape[0]):
        y[k] = 0.0
    i = 0
    while i < n:
        if i + 1 < n and A[i, i + 1] != 0.0:
            a00, a01, a10, a11 = A[i, i], A[i, i + 1], A[i + 1, i], A[i + 1, i + 1]
            b0, b1, c0, c1 = B[i], B[i + 1], C[i], C[i + 1]
            s0, s1 = x[i], x[i + 1]
            for k in range(v.shape[0]):
                y[k] += c0 * s0 + c1 * s1
                t0 = a00 * s0 + a01 * s1 + b0 * v[k]
                s1 = a10 * s0 + a11 * s1 + b1 * v[k]
                s0 = t0
            x[i], x[i + 1] = s0, s1
            i += 2
        else:
            a, b, c, s0 = A[i, i], B[i], C[i], x[i]
            for k in range(v.shape[0]):
                y[k] += c * s0
                s0 = a * s0 + b * v[k]
            x[i] = s0
            i += 1
