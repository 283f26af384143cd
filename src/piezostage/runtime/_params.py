"""The C runtime's parameters from a tracking design, and a Python handle on one controller.

:func:`controller_params` fills ``piezoctl_params_t`` (``_c/piezoctl.h``) by field name from a
:class:`~piezostage.control.TrackingDesign` and an architecture; :class:`Controller` runs the
compiled ``piezoctl_step`` sample by sample (for tests, exports and one's own loops; the
simulations call it from compiled code, :mod:`piezostage.control`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._errors import ParameterError
from ._build import CONSTANTS, ffi, lib

__all__ = [
    "ARCHITECTURES",
    "Controller",
    "ControllerParams",
    "controller_params",
    "params_fields",
    "strerror",
]

ARCHITECTURES = ("pi", "pi+ff", "pi+zpetc", "pi+ff+zpetc")
_AW = {"none": "PIEZOCTL_AW_NONE", "back-calculation": "PIEZOCTL_AW_BACK_CALCULATION",
       "clamping": "PIEZOCTL_AW_CLAMPING"}
_FF = {"none": "PIEZOCTL_FF_NONE", "parallel": "PIEZOCTL_FF_PARALLEL",
       "series": "PIEZOCTL_FF_SERIES"}
_BOUC_WEN_DU_MAX = 0.25  # V, the operator's sub-step (piezostage.hysteresis._bouc_wen._DU_MAX)


@dataclass
class ControllerParams:
    """A filled ``piezoctl_params_t`` (cffi) and what it points to.

    Attributes
    ----------
    struct : cffi cdata ``piezoctl_params_t *``
    controller : str
        Architecture it was built for.
    learned : ndarray or None
        The learned-feedforward table the struct points to (kept alive here), m.
    source : dict
        Where the design came from (plant, hysteresis, PI method), for exports.
    """

    struct: object
    controller: str
    learned: np.ndarray | None = None
    source: dict = field(default_factory=dict)

    @property
    def preview(self) -> int:
        """Samples of preview P: ``piezoctl_step`` at k takes ``r[k + P]``."""
        return int(lib().piezoctl_preview(self.struct))

    def check(self) -> None:
        """Raise :class:`ParameterError` with ``piezoctl_strerror``'s text if init refuses."""
        rc = int(lib().piezoctl_check(self.struct))
        if rc != 0:
            raise ParameterError("controller parameters", f"piezoctl error {rc}", strerror(rc))


def strerror(code: int) -> str:
    """Return ``piezoctl_strerror(code)``: the text of a runtime error code.

    Parameters
    ----------
    code : int
        A code ``piezoctl_init`` or ``piezoctl_check`` returned (0: no error).

    Returns
    -------
    str
        Its meaning.

    Examples
    --------
    >>> from piezostage.runtime import strerror
    >>> isinstance(strerror(0), str) and strerror(0) != strerror(1)
    True
    """
    return ffi.string(lib().piezoctl_strerror(int(code))).decode()


def _const(name: str) -> int:
    return CONSTANTS[name]


def _set_array(s, name: str, values, limit: str) -> int:
    v = np.asarray(values, dtype=float).ravel()
    if v.size > _const(limit):
        raise ParameterError(name, v.size, f"at most {_const(limit)} coefficients ({limit} in "
                             "piezoctl.h)")
    arr = getattr(s, name)
    for i, x in enumerate(v):
        arr[i] = float(x)
    return int(v.size)


def controller_params(design, controller: str = "pi+ff+zpetc", *,
                      learned: np.ndarray | None = None, inverse=None) -> ControllerParams:
    """Fill ``piezoctl_params_t`` from a tracking design.

    Parameters
    ----------
    design : TrackingDesign
        From :func:`~piezostage.control.design_tracking`.
    controller : {"pi", "pi+ff", "pi+zpetc", "pi+ff+zpetc"}
        The architecture (thesis Fig. 3.22-3.25). The input shaper (if the design has one)
        precedes ZPETC and the feedforward, not PI alone; with feedforward the ZPETC is the
        one designed for the PI + feedforward loop (``design.zpetc_ff``).
    learned : array_like, optional
        Learned feedforward added to the loop reference, m (``learned[k mod len]``).
    inverse : PrandtlIshlinskiiInverse, optional
        A Prandtl-Ishlinskii inverse (attributes ``play_thresholds``, ``play_weights``,
        ``play_initial``, ``deadzone_thresholds``, ``deadzone_weights``, ``u_offset``,
        ``x_offset``, SI) to use instead of the design's Bouc-Wen inverse: it maps the
        target position (m; ``x_ff = r_loop``, in series ``r_loop + K0 u_pi``) to a voltage,
        ``u = u_offset + sum wp_j F_{rp_j}[z]``, ``z = sum ws_i dz(x - x_offset; rs_i)``.

    Returns
    -------
    ControllerParams
        The struct (checked by ``piezoctl_check`` when a :class:`Controller` is built).
    """
    if controller not in ARCHITECTURES:
        raise ParameterError("controller", controller, "one of: " + ", ".join(ARCHITECTURES))
    parts = controller.split("+")
    use_ff, use_zpetc = "ff" in parts, "zpetc" in parts
    st = design.settings
    pi = st.pi
    ts = pi.sample_time
    s = ffi.new("piezoctl_params_t *")
    s.sample_time = ts
    s.kp = pi.kp
    s.ki1 = pi.ki * ts * pi.w1
    s.ki0 = pi.ki * ts * pi.w0
    s.anti_windup = _const(_AW[st.anti_windup])
    tt = st.tracking_time if st.tracking_time is not None else (
        pi.kp / pi.ki if pi.ki > 0 else ts)  # Ti = kp / ki by default
    s.aw_gain = ts / max(tt, ts)
    s.u_min, s.u_max = st.u_min, st.u_max
    pf = getattr(pi, "p_filter", None)
    if pf is not None:  # the proportional path's low-pass on y (piezoctl.h, last fields)
        s.p_filter = 1
        for j in range(3):
            s.p_filter_b[j] = float(pf.b[j])
        s.p_filter_a[0], s.p_filter_a[1] = float(pf.a[1]), float(pf.a[2])
    s.n_notches = len(st.notches)
    if s.n_notches > _const("PIEZOCTL_MAX_NOTCHES"):
        raise ParameterError("notches", s.n_notches, "at most 2 notch filters")
    for i, nt in enumerate(st.notches):
        for j in range(3):
            s.notch_b[i][j] = float(nt.b[j])
        s.notch_a[i][0], s.notch_a[i][1] = float(nt.a[1]), float(nt.a[2])
    shaper = design.shaper if (use_ff or use_zpetc) else None
    if shaper is not None:
        s.n_shaper_taps = _set_array(s, "shaper_taps", shaper.taps, "PIEZOCTL_MAX_SHAPER_TAPS")
        s.shaper_advance = shaper.advance_steps
    if use_zpetc:
        z = design.zpetc_ff if use_ff else design.zpetc_pi
        s.n_zpetc_num = _set_array(s, "zpetc_num", z.num, "PIEZOCTL_MAX_ZPETC")
        s.n_zpetc_den = _set_array(s, "zpetc_den", z.den, "PIEZOCTL_MAX_ZPETC")
        s.zpetc_preview = z.preview_steps
    if inverse is None and getattr(design, "hysteresis_kind", "bouc-wen") == \
            "prandtl-ishlinskii":
        inverse = design.hysteresis_inverse
    if use_ff:
        s.feedforward = _const(_FF[design.feedforward_structure])
        s.series_gain = design.feedforward_scale * design.feedforward_gain
        s.ff_scale = design.feedforward_scale
    if use_ff and inverse is None:
        bw = design.hysteresis
        s.inverse_kind = _const("PIEZOCTL_INV_BOUC_WEN")
        s.ff_offset = bw.d * st.u_min - design.hysteresis_rest_state
        s.bw_d, s.bw_alpha, s.bw_beta, s.bw_gamma, s.bw_n = bw.d, bw.alpha, bw.beta, bw.gamma, bw.n
        s.bw_du_max = _BOUC_WEN_DU_MAX
        s.bw_play = design.hysteresis_play
        s.bw_h0 = design.hysteresis_rest_state
        s.bw_q0 = st.u_min
    elif use_ff:
        # positions are measured from the model's output at rest (the design's
        # hysteresis_rest_output; 0 for an inverse given here)
        _set_prandtl_ishlinskii(s, inverse)
        if design.hysteresis_inverse is inverse:
            s.ff_offset = float(design.hysteresis_rest_output)
            if design.hysteresis_output_range is not None:
                s.pi_x_min, s.pi_x_max = (float(v) for v in design.hysteresis_output_range)
        else:
            s.ff_offset, s.ff_scale = 0.0, 1.0
            s.series_gain = design.feedforward_gain
    table = None
    if learned is not None:
        table = np.ascontiguousarray(learned, dtype=float)
        if table.ndim != 1 or table.size == 0 or not np.all(np.isfinite(table)):
            raise ParameterError("learned", f"array of shape {table.shape}",
                                 "a finite, non-empty 1-D array of positions in m")
        s.learned = ffi.cast("const double *", ffi.from_buffer(table))
        s.n_learned = table.size
    out = ControllerParams(struct=s, controller=controller, learned=table,
                           source={"plant": design.plant_source,
                                   "hysteresis": design.hysteresis_source,
                                   "pi_method": design.pi.method})
    out.check()
    return out


def _set_prandtl_ishlinskii(s, inv) -> None:
    s.inverse_kind = _const("PIEZOCTL_INV_PRANDTL_ISHLINSKII")
    n_play = _set_array(s, "pi_play_thresholds", inv.play_thresholds, "PIEZOCTL_MAX_PI_TERMS")
    for name, values in (("pi_play_weights", inv.play_weights),
                         ("pi_play_initial", inv.play_initial)):
        if _set_array(s, name, values, "PIEZOCTL_MAX_PI_TERMS") != n_play:
            raise ParameterError(name, len(values), f"{n_play} values (one per play threshold)")
    n_dz = _set_array(s, "pi_deadzone_thresholds", inv.deadzone_thresholds,
                      "PIEZOCTL_MAX_PI_TERMS")
    if _set_array(s, "pi_deadzone_weights", inv.deadzone_weights,
                  "PIEZOCTL_MAX_PI_TERMS") != n_dz:
        raise ParameterError("deadzone_weights", len(inv.deadzone_weights),
                             f"{n_dz} values (one per dead-zone threshold)")
    s.pi_n_play, s.pi_n_deadzone = n_play, n_dz
    s.pi_u_offset, s.pi_x_offset = float(inv.u_offset), float(inv.x_offset)


def params_fields(params: ControllerParams) -> dict:
    """Return every field of the struct by name.

    Parameters
    ----------
    params : ControllerParams
        The filled struct.

    Returns
    -------
    dict
        Scalars as numbers, arrays trimmed to their used length (as lists), the learned table
        as a list; SI units (the meanings: :func:`field_meanings`).
    """
    s = params.struct
    out = {}
    counts = {"notch_b": s.n_notches, "notch_a": s.n_notches,
              "shaper_taps": s.n_shaper_taps, "zpetc_num": s.n_zpetc_num,
              "zpetc_den": s.n_zpetc_den, "pi_play_thresholds": s.pi_n_play,
              "pi_play_weights": s.pi_n_play, "pi_play_initial": s.pi_n_play,
              "pi_deadzone_thresholds": s.pi_n_deadzone, "pi_deadzone_weights": s.pi_n_deadzone,
              "p_filter_b": 3 if s.p_filter else 0, "p_filter_a": 2 if s.p_filter else 0}
    for name, fld in ffi.typeof("piezoctl_params_t").fields:
        t = fld.type
        if name == "learned":
            out[name] = [] if params.learned is None else params.learned.tolist()
        elif t.kind == "array":
            v = getattr(s, name)
            n = counts[name]
            if t.item.kind == "array":
                out[name] = [[float(v[i][j]) for j in range(t.item.length)] for i in range(n)]
            else:
                out[name] = [float(v[i]) for i in range(n)]
        else:
            out[name] = getattr(s, name)
    return out


class Controller:
    """One ``piezoctl_t`` in a float64 buffer (the form the compiled loops pass to C).

    Parameters
    ----------
    params : ControllerParams
        Copied into the controller by ``piezoctl_init``.
    """

    def __init__(self, params: ControllerParams) -> None:
        self.params = params
        self.buffer = np.zeros(-(-ffi.sizeof("piezoctl_t") // 8))
        self._c = ffi.cast("piezoctl_t *", ffi.from_buffer(self.buffer))
        self._sig = ffi.new("piezoctl_signals_t *")
        rc = int(lib().piezoctl_init(self._c, params.struct))
        if rc != 0:
            raise ParameterError("controller parameters", f"piezoctl error {rc}", strerror(rc))
        self.preview = int(lib().piezoctl_preview(params.struct))

    def step(self, r_ahead: float, y: float) -> float:
        """Run ``piezoctl_step``: one sample of the controller.

        Parameters
        ----------
        r_ahead : float
            Reference ``r[k + preview]``, m.
        y : float
            Measured position at sample k, m.

        Returns
        -------
        float
            Command, V (stack voltage).
        """
        return float(lib().piezoctl_step(self._c, float(r_ahead), float(y)))

    def reset(self) -> None:
        """Run ``piezoctl_reset``: back to the state after ``piezoctl_init``."""
        lib().piezoctl_reset(self._c)

    def signals(self) -> dict:
        """Return ``piezoctl_signals`` of the last step.

        Returns
        -------
        dict
            Signal name -> value, m for positions, V for voltages.
        """
        lib().piezoctl_signals(self._c, self._sig)
        return {name: float(getattr(self._sig, name))
                for name, _ in ffi.typeof("piezoctl_signals_t").fields}

    def run(self, r_ahead: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Step over whole arrays (compiled loop), from the controller's current state.

        Parameters
        ----------
        r_ahead : array_like
            Reference already advanced by the preview, m.
        y : array_like
            Measurements, m, same length.

        Returns
        -------
        ndarray
            Commands, V.
        """
        from ._replay import replay

        return replay(self, r_ahead, y)
