"""The virtual stage: a digital twin of the thesis's experimental set-up (thesis 3.2, Fig. 3.2).

Signal chain, sampled at ``sample_time`` (10 kHz)::

    command u_cmd [V at the stack]
      -> DAC (16 bit, +/-10 V) -> amplifier (x50, stack range, slew limit)     = u [V]
      -> Bouc-Wen operator, Eq. (3.2)-(3.3):  x_h = d u - h                    [m]
      -> linear dynamics with the poles and zeros of Eq. (3.1), unit DC gain
      -> creep, a Kelvin-Voigt chain: 1 + sum_i c / (tau_i s + 1)              = x [m]
      -> sensor: reading x / 1.5 on aluminium (Fig. 3.3) + noise, 16-bit ADC,
         scaled back by 1.5 as the thesis does                                 = y [m]

Reconciling Eq. (3.1) with the stroke: Eq. (3.1) has a DC gain of 1.44e-3 mm/V, i.e. 216 um at
150 V, while thesis 3.8 measures 153 um at 150 V (the amplification 9.87 times the stack's
15.5 um). The twin takes the *shape* of Eq. (3.1) (its poles and zeros) and sets the gain from
the measured stroke: ``d`` is calibrated so that a step from rest to ``voltage_max`` reads
``stroke_at_max_voltage`` after ``stroke_reference_time`` (hysteresis and creep included). The
ratio 216 / 153 = 1.41 is close to the sensor gain of 1.5, which suggests Eq. (3.1) was fitted
to data scaled by the sensor gain once too often; see docs/virtual_stage.md.
"""

from __future__ import annotations

import collections
from functools import cached_property

import control as ct
import numpy as np
import scipy.linalg

from .._errors import ParameterError
from .._frozen import frozen
from .._prefetch import prefetcher
from ..hysteresis import BOUC_WEN_DU_MAX, BoucWenParameters, bouc_wen_response, exercised_state
from ._kernel import N_PV, run_open_loop
from ._parameters import StageParameters

__all__ = ["StageResponse", "VirtualStage"]

_BLOCK = 10_000  # samples per compiled call, so that long runs can report progress
_NOISE_CHUNK = 8 * _BLOCK  # noise drawn at a time (0.64 MB): few hand-offs to the helper thread


@frozen
class StageResponse:
    """An open-loop run of the virtual stage.

    Attributes
    ----------
    t : ndarray
        Sample times, s.
    command : ndarray
        Requested stack voltage, V.
    u : ndarray
        Voltage the stack received (after DAC, amplifier limits and slew), V.
    y : ndarray
        Measured displacement (noise, quantisation, sensor gain), m.
    y_true : ndarray
        True output displacement, m.
    seed : int
        Seed of the measurement noise.
    """

    t: np.ndarray
    command: np.ndarray
    u: np.ndarray
    y: np.ndarray
    y_true: np.ndarray
    seed: int


class VirtualStage:
    """The digital twin, built from :class:`StageParameters`.

    Parameters
    ----------
    params : StageParameters, optional
        Defaults reproduce the thesis's set-up.

    Examples
    --------
    >>> import numpy as np
    >>> from piezostage.stage import VirtualStage
    >>> stage = VirtualStage()
    >>> u = np.full(20000, 150.0)
    >>> r = stage.simulate(u, seed=1)

    The gain is calibrated so that a step from rest to 150 V reads 153 um after 1 s (thesis
    3.8); creep adds about half a micrometre by 2 s:

    >>> round(float(r.y_true[10000]) * 1e6, 1), round(float(r.y_true[-1]) * 1e6, 1)
    (153.0, 153.5)
    """

    def __init__(self, params: StageParameters | None = None) -> None:
        self.params = params if params is not None else StageParameters()

    # -- model -----------------------------------------------------------------------------
    @cached_property
    def shape_model(self) -> ct.TransferFunction:
        """Eq. (3.1) normalised to unit DC gain (the dynamics' shape), continuous time."""
        p = self.params
        g = ct.tf(list(p.plant_num), list(p.plant_den))
        dc = float(np.real(ct.dcgain(g)))
        if not np.isfinite(dc) or dc == 0:
            raise ParameterError("plant_num", p.plant_num, "a plant with a finite, non-zero DC gain")
        if np.any(np.real(g.poles()) >= 0):
            raise ParameterError("plant_den", p.plant_den, "a stable plant (poles in Re s < 0)")
        return g / dc

    @cached_property
    def creep_weights(self) -> np.ndarray:
        """Weight c of each creep element (one per decade of time constants)."""
        p = self.params
        return np.full(len(p.creep_time_constants), p.creep_per_decade)

    def creep_factor(self, t: float) -> float:
        """Compute the creep step response ``1 + sum c_i (1 - exp(-t / tau_i))``.

        Parameters
        ----------
        t : float
            Time after the step, s.

        Returns
        -------
        float
            The factor, dimensionless (1 at ``t = 0``).
        """
        tau = np.asarray(self.params.creep_time_constants)
        return float(1.0 + np.sum(self.creep_weights * (1.0 - np.exp(-t / tau))))

    @cached_property
    def hysteresis(self) -> BoucWenParameters:
        """Bouc-Wen parameters with ``d`` calibrated to the stroke (see the module docstring)."""
        p = self.params
        unit = BoucWenParameters(d=1.0, alpha=p.bw_alpha, beta=p.bw_beta, gamma=p.bw_gamma,
                                 n=p.bw_n)
        if p.bw_n == 1.0:
            problems = unit.physical_problems()
            if problems:
                raise ParameterError("bw_alpha", p.bw_alpha, "a physical loop: " + problems[0])
        h0, h_top = self._rest_states(unit)
        per_d = (p.voltage_max - p.voltage_min - (h_top - h0)) * self.creep_factor(
            p.stroke_reference_time)
        if per_d <= 0:
            raise ParameterError("bw_alpha", p.bw_alpha, "a loop whose rising branch rises")
        return unit.replace(d=float(p.stroke_at_max_voltage / per_d))

    def _rest_states(self, bw: BoucWenParameters) -> tuple[float, float]:
        """(h at rest, h at the top of a rise from rest) for the operator ``bw``.

        "At rest" is the state of an exercised stage back at ``voltage_min``: after a full
        0 -> max -> 0 cycle, where users zero their sensor. The state sees the play output,
        which lags a monotonic voltage by ``bw_play``.
        """
        p = self.params
        lo, hi, r = p.voltage_min, p.voltage_max, p.bw_play
        h0 = exercised_state(bw, u_min=lo, u_max=hi, play=r)
        _, h_up = bouc_wen_response(np.linspace(lo, hi - r, 2001), bw, h0=h0, u0=lo)
        return h0, float(h_up[-1])

    @cached_property
    def rest_state(self) -> float:
        """Bouc-Wen state h of the stage at rest (exercised, back at ``voltage_min``), m."""
        return self._rest_states(self.hysteresis)[0]

    @cached_property
    def continuous_model(self) -> ct.StateSpace:
        """Linear part from x_h to x: shape model in series with the creep chain (states)."""
        p = self.params
        g = ct.ss(self.shape_model)
        tau = np.asarray(p.creep_time_constants, dtype=float)
        if tau.size:
            creep = ct.ss(np.diag(-1.0 / tau), (1.0 / tau)[:, None],
                          self.creep_weights[None, :], [[1.0]])
            g = ct.series(g, creep)
        return _real_modal_form(g)

    @cached_property
    def discrete_model(self) -> ct.StateSpace:
        """Zero-order-hold discretisation of :attr:`continuous_model` at ``sample_time``."""
        return ct.c2d(self.continuous_model, self.params.sample_time, method="zoh")

    @cached_property
    def nominal_model(self) -> ct.TransferFunction:
        """Linear large-signal model u [V] -> x [m]: (stroke / voltage_max) * shape model."""
        p = self.params
        return (p.stroke_at_max_voltage / p.voltage_max) * self.shape_model

    def packed_parameters(self) -> np.ndarray:
        """Pack the parameter vector the compiled kernel takes (layout in ``_kernel``).

        Returns
        -------
        ndarray, shape (N_PV,)
            SI units (V, m, m/V, ...), in the kernel's order.
        """
        p = self.params
        bw = self.hysteresis
        pv = np.empty(N_PV)
        pv[:] = (
            2.0 * p.dac_range / 2**p.dac_bits, p.dac_range, p.amplifier_gain,
            p.voltage_min, p.voltage_max, p.slew_rate * p.sample_time,
            bw.d, bw.alpha, bw.beta, bw.gamma, bw.n, BOUC_WEN_DU_MAX,
            p.sensor_gain, p.sensor_sensitivity, 2.0 * p.adc_range / 2**p.adc_bits, p.adc_range,
            p.bw_play, bw.d * p.voltage_min - self.rest_state,
        )
        return pv

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, np.ndarray]:
        """Return the arrays the compiled kernel takes.

        Returns
        -------
        A, B, C : ndarray
            Discrete state-space matrices of the linear part (x_h [m] -> x [m]).
        band : int
            Bandwidth of A.
        pv : ndarray
            The packed parameters (:meth:`packed_parameters`).
        """
        m = self.discrete_model
        A = np.ascontiguousarray(m.A, dtype=float)
        B = np.ascontiguousarray(np.ravel(m.B), dtype=float)
        C = np.ascontiguousarray(np.ravel(m.C), dtype=float)
        if np.any(np.asarray(m.D) != 0):
            raise ParameterError("plant_num", self.params.plant_num, "a strictly proper plant")
        return A, B, C, _bandwidth(A), self.packed_parameters()

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the state of the stage at rest.

        Returns
        -------
        x : ndarray
            Linear state, 0 (m).
        st : ndarray
            (h, u, p) = (:attr:`rest_state` in m, voltage_min in V, voltage_min in V).
        """
        n = self.discrete_model.nstates
        v0 = self.params.voltage_min
        return np.zeros(n), np.array([self.rest_state, v0, v0])

    def noise(self, n: int, seed: int) -> np.ndarray:
        """Draw the measurement-noise samples a run of ``n`` samples with ``seed`` uses.

        Parameters
        ----------
        n : int
            Number of samples.
        seed : int
            Seed, as in :meth:`simulate`.

        Returns
        -------
        ndarray
            Noise, m.
        """
        rng = np.random.default_rng(seed)
        return rng.standard_normal(n) * self.params.noise_rms

    # -- simulation ------------------------------------------------------------------------
    def check_command(self, u: np.ndarray, *, name: str = "u") -> np.ndarray:
        """Return ``u`` as float64 if it is finite and inside the stack's voltage range.

        Parameters
        ----------
        u : array_like
            Stack voltage command, V.
        name : str, optional
            Name used in the error message.

        Returns
        -------
        ndarray
            ``u`` as C-contiguous float64, V.

        Raises
        ------
        ParameterError
            Not 1-D, not finite, or outside ``[voltage_min, voltage_max]``.
        """
        p = self.params
        a = np.ascontiguousarray(u, dtype=np.float64)
        if a.ndim != 1 or a.size == 0:
            raise ParameterError(name, f"array of shape {a.shape}", "a non-empty 1-D array")
        if not np.all(np.isfinite(a)):
            raise ParameterError(name, "a signal with NaN or inf", "finite voltages")
        lo, hi = float(a.min()), float(a.max())
        tol = 1e-9 * p.voltage_max
        if lo < p.voltage_min - tol or hi > p.voltage_max + tol:
            bad = lo if lo < p.voltage_min - tol else hi
            raise ParameterError(name, bad, f"[{p.voltage_min:g}, {p.voltage_max:g}] V "
                                 "(the stack's voltage range)", unit="V")
        return a

    def simulate(self, u: np.ndarray, *, seed: int = 0, progress=None,
                 t: np.ndarray | None = None, sink=None, fill=None) -> StageResponse:
        """Run the stage open loop on a stack-voltage command.

        Parameters
        ----------
        u : array_like
            Stack voltage command, V, one value per sample; must lie in the stack's range.
            With ``fill``: a float64 array of the command's length that receives it.
        seed : int
            Seed of the measurement noise: the same seed gives the same numbers.
        progress : callable, optional
            Called as ``progress(done, total)`` (samples) after each block.
        t : ndarray, optional
            The command's sample times, s, to share with the response instead of a new
            ``arange(n) * sample_time`` (a long record's signal already has them).
        sink : callable, optional
            Called as ``sink(k0, k1, u=..., y=...)`` with the stack voltage (V) and measured
            displacement (m) of samples ``k0:k1`` as soon as they are computed, in order, from a
            helper thread while the next samples are computed -- e.g.
            :meth:`piezostage.data.RecordWriter.write`, to write the record during the run.
            Its first exception is raised here.
        fill : callable, optional
            Called as ``fill(k0, k1, out)`` to write the command's samples ``k0:k1`` (V) into
            ``out`` (a view of ``u``), chunk by chunk, from the helper thread a chunk ahead of
            the kernel -- e.g. :meth:`piezostage.signals.LogChirp.fill`, so that a long command
            is made beside the run instead of before it. Each chunk is checked as ``u`` is.

        Returns
        -------
        StageResponse
            Command, stack voltage (V), measured and true displacement (m).
        """
        if fill is None:
            cmd = self.check_command(u)
        else:
            cmd = u
            if not (isinstance(cmd, np.ndarray) and cmd.dtype == np.float64 and cmd.ndim == 1
                    and cmd.size > 0 and cmd.flags.c_contiguous and cmd.flags.writeable):
                raise ParameterError("u", f"{type(u).__name__} of shape {np.shape(u)}",
                                     "a writable, non-empty 1-D float64 array (fill's output)")
        n = cmd.size
        if t is not None and np.shape(t) != (n,):
            raise ParameterError("t", f"array of shape {np.shape(t)}", f"shape ({n},), the "
                                 "command's")
        A, B, C, band, pv = self.kernel_arrays()
        x, st = self.initial_state()
        rng = np.random.default_rng(seed)
        rms = self.params.noise_rms
        u_out = np.empty(n)
        y_true = np.empty(n)
        y_meas = np.empty(n)
        # the noise is drawn chunk by chunk (the same stream as noise(n, seed), without a
        # full-length copy), the next chunk in a helper thread while the kernel (nogil) runs
        # over this one: two buffers, each refilled only after the kernel has used it
        chunks = range(0, n, _NOISE_CHUNK)
        buffers = [np.empty(min(n, _NOISE_CHUNK)) for _ in range(min(2, len(chunks)))]

        def draw(i):
            c0 = chunks[i]
            c1 = min(n, c0 + _NOISE_CHUNK)
            if fill is not None:
                fill(c0, c1, cmd[c0:c1])
                self.check_command(cmd[c0:c1])
            w = buffers[i % 2][: c1 - c0]
            rng.standard_normal(out=w)
            w *= rms
            return w

        def emit(k0, k1):
            sink(k0, k1, u=u_out[k0:k1], y=y_meas[k0:k1])

        sent = collections.deque()  # the sink's calls not yet seen to succeed
        with prefetcher(len(chunks) > 1) as submit:
            pending = submit(draw, 0)
            for i, c0 in enumerate(chunks):
                w = pending.result()
                if i + 1 < len(chunks):
                    pending = submit(draw, i + 1)
                for k0 in range(c0, c0 + w.size, _BLOCK):
                    k1 = min(c0 + w.size, k0 + _BLOCK)
                    run_open_loop(cmd[k0:k1], w[k0 - c0:k1 - c0], A, B, C, band, pv, x, st,
                                  u_out[k0:k1], y_true[k0:k1], y_meas[k0:k1])
                    if progress is not None:
                        progress(k1, n)
                if sink is not None:
                    sent.append(submit(emit, c0, c0 + w.size))
                    while sent and (sent[0].done() or i + 1 == len(chunks)):
                        sent.popleft().result()  # stops the run at the sink's first error
        if t is None:
            t = np.arange(n) * self.params.sample_time
        return StageResponse(t=t, command=cmd, u=u_out, y=y_meas, y_true=y_true, seed=int(seed))

    @classmethod
    def from_model(cls, plant, *, hysteresis=None,
                   params: StageParameters | None = None) -> VirtualStage:
        """Build a stage whose actuator and dynamics are a user's identified models.

        It runs on the twin's kernel (same DAC, amplifier, sensor and noise as ``params``; no
        creep).

        Parameters
        ----------
        plant : control.TransferFunction or PlantModel
            Linear model u [V] -> x [m] (stable, strictly proper). Its shape (unit DC gain) is
            the dynamics; a PlantModel's pure delay is simulated rounded to whole samples.
        hysteresis : BoucWenModel or BoucWenParameters, optional
            The actuator's Bouc-Wen operator ``x_h = d u - h`` (its gain ``d`` then sets the
            static gain; a BoucWenModel's state at rest at ``voltage_min`` is the initial
            state; its play, if any, runs ahead of the operator as the twin's does). None:
            linear, ``x_h`` = the plant's DC gain times ``u``.
        params : StageParameters, optional
            DAQ, amplifier and sensor (default the thesis's set-up). Its plant, Bouc-Wen and
            creep entries are replaced by the models' (so that identification caches keyed by
            the parameters tell the stages apart).

        Returns
        -------
        VirtualStage
        """
        return _ModelStage(plant, hysteresis, params if params is not None
                           else StageParameters())


class _ModelStage(VirtualStage):
    """:meth:`VirtualStage.from_model`: the twin's chain with the user's models inside."""

    def __init__(self, plant, hysteresis, params: StageParameters) -> None:
        from ..identification import PlantModel

        model = PlantModel.of(plant) if isinstance(plant, PlantModel | ct.TransferFunction) \
            else None
        tf = model.tf if model is not None else plant
        if not isinstance(tf, ct.TransferFunction) or not tf.isctime(strict=True) \
                or tf.ninputs != 1 or tf.noutputs != 1:
            raise ParameterError("plant", type(tf).__name__,
                                 "a continuous SISO control.TransferFunction")
        ts = params.sample_time
        delay = model.delay
        if not (np.isfinite(delay) and delay >= 0):
            raise ParameterError("plant delay", delay, ">= 0", unit="s")
        self._delay_steps = round(delay / ts)
        num = tuple(float(c) for c in np.atleast_1d(np.squeeze(tf.num[0][0])))
        den = tuple(float(c) for c in np.atleast_1d(np.squeeze(tf.den[0][0])))
        k0 = float(np.real(ct.dcgain(tf)))
        if not (np.isfinite(k0) and k0 > 0):
            raise ParameterError("plant DC gain", k0, "> 0 and finite (u [V] -> x [m])",
                                 unit="m/V")
        rest, play = 0.0, 0.0
        if hysteresis is None:
            bw = BoucWenParameters(d=k0, alpha=0.0, beta=0.0, gamma=0.0, n=1.0)
        elif isinstance(hysteresis, BoucWenParameters):
            bw = hysteresis
            rest = exercised_state(bw, u_min=params.voltage_min, u_max=params.voltage_max)
        elif hasattr(hysteresis, "state_at") and hasattr(hysteresis, "hysteresis"):
            bw = hysteresis.hysteresis
            rest = float(hysteresis.state_at(params.voltage_min))
            play = float(getattr(hysteresis, "play", 0.0))
        else:
            raise ParameterError("hysteresis", type(hysteresis).__name__,
                                 "a Bouc-Wen model (the twin's kernel runs a Bouc-Wen operator)")
        lo, hi = params.voltage_min, params.voltage_max
        xh, _ = bouc_wen_response(np.linspace(lo, hi, 2001), bw, h0=rest, u0=lo, play=play)
        # the position at voltage_max on the rising branch from rest, measured from rest (the
        # kernel's output is d u - h less its value at rest; unit-DC dynamics, no creep)
        stroke = float(xh[-1] - (bw.d * lo - rest))
        if not (np.isfinite(stroke) and stroke > 0):
            raise ParameterError("hysteresis", "a model whose output does not rise with u",
                                 "a rising branch from rest to voltage_max")
        super().__init__(params.replace(
            plant_num=num, plant_den=den, creep_time_constants=(), creep_per_decade=0.0,
            bw_alpha=bw.alpha, bw_beta=bw.beta, bw_gamma=bw.gamma, bw_n=bw.n, bw_play=play,
            stroke_at_max_voltage=stroke))
        self._bw = bw
        self._rest = rest

    @cached_property
    def hysteresis(self) -> BoucWenParameters:
        """The model's operator (not calibrated: its own gain)."""
        return self._bw

    @cached_property
    def rest_state(self) -> float:
        """The model's Bouc-Wen state at rest at ``voltage_min``, m."""
        return self._rest

    @cached_property
    def discrete_model(self) -> ct.StateSpace:
        """ZOH discretisation with the whole samples of the plant's delay ahead of it."""
        sysd = ct.c2d(self.continuous_model, self.params.sample_time, method="zoh")
        d = self._delay_steps
        if d == 0:
            return sysd
        n = sysd.nstates
        A = np.zeros((n + d, n + d))
        A[:n, :n] = sysd.A
        A[:n, n + d - 1] = np.ravel(sysd.B)  # the oldest input of the shift chain drives it
        A[n + 1:, n:n + d - 1] = np.eye(d - 1)
        B = np.zeros((n + d, 1))
        B[n, 0] = 1.0
        C = np.concatenate([np.ravel(sysd.C), np.zeros(d)])[None, :]
        return ct.ss(A, B, C, sysd.D, self.params.sample_time)


def _real_modal_form(sys: ct.StateSpace) -> ct.StateSpace:
    """Return a similar system with A in real block-diagonal (modal) form.

    Or ``sys`` balanced when A is defective. The modal form keeps Eq. (3.1)'s eight decades of
    coefficients out of the arithmetic and makes A banded, which the kernel exploits.
    """
    # not control.modal_form / canonical_form(form="modal"): both need slycot (SLICOT's mb03rd,
    # Fortran), which piezostage does not depend on; and this form orders the blocks by decay,
    # zeroes round-off outside the 1x1 / 2x2 blocks (the banded A the kernel exploits) and falls
    # back to balancing when A is defective
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    w, v = scipy.linalg.eig(A)
    order = np.argsort(-np.abs(w.real))
    w, v = w[order], v[:, order]
    if np.linalg.cond(v) < 1e8:
        _, vr = scipy.linalg.cdf2rdf(w, v)
        T = vr.real
        Ti = np.linalg.inv(T)
        Am = Ti @ A @ T
        # exact zeros outside the 1x1 / 2x2 blocks (round-off would otherwise fill A)
        i, j = np.indices(Am.shape)
        Am[np.abs(i - j) > 1] = 0.0
        Am[np.abs(Am) < 1e-12 * np.abs(Am).max()] = 0.0
        return ct.ss(Am, Ti @ B, C @ T, D)
    _, (s, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    return ct.ss(A * s[None, :] / s[:, None], B / s[:, None], C * s[None, :], D)


def _bandwidth(A: np.ndarray) -> int:
    i, j = np.nonzero(np.abs(A) > 0)
    return int(np.max(np.abs(i - j))) if i.size else 0
