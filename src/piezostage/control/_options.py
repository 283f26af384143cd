"""The options of a tracking design (:func:`~piezostage.control.design_tracking`).

They are gathered in one frozen dataclass that the CLI, the report's experiments and the tests
build once and pass down: an option is added here, and only here.

The models themselves (plant, hysteresis) are not options: they are the design's inputs, given
to :func:`~piezostage.control.design_tracking` beside the options.
"""

from __future__ import annotations

import os
from dataclasses import fields

import numpy as np

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_choice, check_positive, check_range
from ._discrete import Notch, check_filter_order
from ._loop import ANTI_WINDUP
from ._pi import DISCRETISATIONS, PI_METHODS, PIDesign
from ._shaper import SHAPER_PHASES

__all__ = [
    "DESIGN_SOURCES",
    "FEEDFORWARD_GAIN_SOURCES",
    "FEEDFORWARD_STRUCTURES",
    "SHAPER_CHOICES",
    "TrackingOptions",
]

DESIGN_SOURCES = ("identified", "truth")
FEEDFORWARD_STRUCTURES = ("series", "parallel")
#: what the feedforward's static gain is matched to (TrackingOptions.feedforward_gain_from)
FEEDFORWARD_GAIN_SOURCES = ("plant", "hysteresis")
#: "auto": ZVD for a pole pair damped below 0.3, else none
SHAPER_CHOICES = ("auto", "none", "zv", "zvd")
_MAX_NOTCHES = 2  # the C runtime's notch slots


@frozen
class TrackingOptions:
    """How to design the tracking controllers (everything but the models).

    Attributes
    ----------
    pi : PIDesign, optional
        Given PI gains (``kp`` V/m, ``ki`` V/(m s)); None: designed by ``pi_method``.
    pi_method : {"spec", "ziegler-nichols", "thesis"}
        PI tuning when ``pi`` is None (:func:`~piezostage.control.design_pi`).
    discretisation : {"tustin", "zoh"}
        PI discretisation.
    anti_windup : {"back-calculation", "clamping", "none"}
        The integrator's anti-windup (:class:`LoopSettings`).
    notches : tuple of Notch
        Notch filters on the command, designed already.
    notch_frequencies : tuple of float
        Centres of notches to design at the loop's rate, Hz (with ``notch_damping`` and
        ``notch_depth``), after ``notches``.
    notch_auto : bool
        Notches at the design plant's lightly damped resonances
        (:func:`~piezostage.control.resonance_notches`, poles damped below 0.3, their zeros
        cancelling them), after ``notches``.
    notch_damping : float
        Damping ratio of the designed notches' poles (their width), dimensionless.
    notch_depth : float
        Gain at the centre of the notches of ``notch_frequencies``, dimensionless in (0, 1).
    zero_radius, minus_one_margin : float
        ZPETC's rule for unacceptable zeros (:func:`~piezostage.control.zpetc`).
    hysteresis_play : float, optional
        Play half-width of the feedforward model, V; default the twin's ``bw_play`` with the
        twin's own parameters, 0 (the plain operator of Eq. 3.3) otherwise.
    feedforward_structure : {"series", "parallel", "auto"}
        Where the hysteresis inverse sits (:class:`~piezostage.control.TrackingDesign`);
        ``"auto"``: series for Bouc-Wen, parallel for Prandtl-Ishlinskii.
    feedforward_gain_from : {"plant", "hysteresis"}
        The feedforward's static gain, i.e. its scale ``c`` (the reference is multiplied by
        ``c`` before the inverse; in series the PI output by ``c K0``). ``"plant"``
        (default): the inverse's voltage over the full range is ``r / K0``, the design plant's
        DC gain (``c = x_h range / (K0 u range)``; right for the twin's own operator, whose
        ``x_h`` excludes the creep of the large-signal ``K0``). ``"hysteresis"``: ``c = 1``,
        the hysteresis model's output is the position (a model fitted to measured positions,
        as the identified one is: the loop is then the design's own, ``P (1/K0 + C)/(1 + C
        P)``; docs/control.md, "Bouc-Wen feedforward").
    shaper : {"auto", "none", "zv", "zvd"}
        Input shaper on the reference of PI+FF, PI+ZPETC and PI+FF+ZPETC.
    shaper_phase : {"centroid", "zero"}
        The shaper's placement (:func:`~piezostage.control.input_shaper`): Singer & Seering's
        causal impulses advanced by their centroid, or the time-symmetric (zero-phase)
        impulse train smoothed by a Hann window; both use preview.
    design_from : {"identified", "truth"}
        Where the models not given come from.
    design_seed : int
        Seed of the identification experiments (noise and GA).
    design_play : float or "fit"
        The play of the Bouc-Wen model identified for the design, V (0, default: the thesis's
        plain operator), or ``"fit"``: its half-width a GA variable
        (:func:`~piezostage.control.design_models`); the feedforward then uses the model's
        play (unless ``hysteresis_play`` says otherwise).
    cache : bool or path, optional
        Cache of the identified models (:func:`~piezostage.control.design_models`).
    hysteresis_rest_state : float, optional
        Bouc-Wen state h of the feedforward model at rest at ``voltage_min``, m.
    plant_delay : float, optional
        Pure delay of the plant beyond the ZOH, s; default the plant model's own.
    p_filter_frequency : float, optional
        Cut-off of a low-pass on the measurement the PI's proportional path sees, Hz (None,
        default: off; :func:`~piezostage.control.low_pass`). The integrator sees the raw
        error; the closed loop the ZPETC inverts includes the filter.
    p_filter_order : {1, 2}
        Its order (2: Butterworth).

    Raises
    ------
    ParameterError
        A choice outside its set or a number outside its range, named by the field.
    """

    pi: PIDesign | None = None
    pi_method: str = "spec"
    discretisation: str = "tustin"
    anti_windup: str = "back-calculation"
    notches: tuple[Notch, ...] = ()
    notch_frequencies: tuple[float, ...] = ()
    notch_auto: bool = False
    notch_damping: float = 0.7
    notch_depth: float = 0.12
    zero_radius: float = 1.0
    minus_one_margin: float = 0.0
    hysteresis_play: float | None = None
    feedforward_structure: str = "series"
    feedforward_gain_from: str = "plant"
    shaper: str = "auto"
    shaper_phase: str = "centroid"
    design_from: str = "identified"
    design_seed: int = 0
    design_play: float | str = 0.0
    cache: bool | str | os.PathLike[str] | None = None
    hysteresis_rest_state: float | None = None
    plant_delay: float | None = None
    p_filter_frequency: float | None = None
    p_filter_order: int = 2

    def __post_init__(self) -> None:
        check_choice("pi_method", self.pi_method, PI_METHODS)
        check_choice("discretisation", self.discretisation, DISCRETISATIONS)
        check_choice("anti_windup", self.anti_windup, ANTI_WINDUP)
        check_choice("feedforward_structure", self.feedforward_structure,
                     ("auto", *FEEDFORWARD_STRUCTURES))
        check_choice("feedforward_gain_from", self.feedforward_gain_from,
                     FEEDFORWARD_GAIN_SOURCES)
        check_choice("shaper", self.shaper, SHAPER_CHOICES)
        check_choice("shaper_phase", self.shaper_phase, SHAPER_PHASES)
        check_choice("design_from", self.design_from, DESIGN_SOURCES)
        if self.pi is not None and not isinstance(self.pi, PIDesign):
            raise ParameterError("pi", type(self.pi).__name__, "a PIDesign or None")
        if isinstance(self.design_seed, bool) or not isinstance(self.design_seed, int | np.integer) \
                or self.design_seed < 0:
            raise ParameterError("design_seed", self.design_seed, "an integer >= 0")
        from ._identified import check_design_play

        object.__setattr__(self, "design_play", check_design_play(self.design_play,
                                                                     name="design_play"))
        object.__setattr__(self, "notches", tuple(self.notches))
        object.__setattr__(self, "notch_frequencies",
                           tuple(float(f) for f in self.notch_frequencies))
        if self.notch_auto and self.notch_frequencies:
            raise ParameterError("notch_auto", True, "either notch_auto or notch_frequencies")
        if len(self.notches) + len(self.notch_frequencies) > _MAX_NOTCHES:
            raise ParameterError("notch_frequencies", list(self.notch_frequencies),
                                 f"at most {_MAX_NOTCHES} notch filters")
        if self.notch_frequencies or self.notch_auto:
            check_range("notch_damping", self.notch_damping, 0.0, 1.0, low_open=True)
        if self.notch_frequencies:
            check_range("notch_depth", self.notch_depth, 0.0, 1.0, low_open=True,
                        high_open=True)
        if self.plant_delay is not None:
            check_positive("plant_delay", self.plant_delay, unit="s", allow_zero=True)
        check_filter_order("p_filter_order", self.p_filter_order)
        if self.p_filter_frequency is not None:
            check_positive("p_filter_frequency", self.p_filter_frequency, unit="Hz")

    def replace(self, **changes) -> TrackingOptions:
        """Return a copy with some options changed, checked again.

        Parameters
        ----------
        **changes
            New values, by field name (the units of the fields).

        Returns
        -------
        TrackingOptions
            The copy.
        """
        import dataclasses

        return dataclasses.replace(self, **changes)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """List the option names (the keyword arguments :func:`design_tracking` accepts).

        Returns
        -------
        tuple of str
            The field names, in declaration order.
        """
        return tuple(f.name for f in fields(cls))
