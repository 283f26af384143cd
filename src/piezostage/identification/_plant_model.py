"""A fitted plant model with its figures of merit.

The transfer function and what the fit and the model file say about it, as one frozen result
instead of attributes on the transfer function (which any arithmetic on it drops).
"""

from __future__ import annotations

import math

import control as ct
import numpy as np

from .._frozen import frozen

__all__ = ["PlantModel"]


@frozen
class PlantModel:
    """A linear plant model u [V] -> y [m] and where it came from.

    Attributes
    ----------
    tf : control.TransferFunction
        Continuous model, descending powers of s, without the delay.
    fit_percent : float
        Weighted fit of the identification, percent (NaN: unknown).
    source : str
        Where the model came from (reported).
    delay : float
        Pure delay beyond the zero-order hold, s: the plant is ``tf(s) exp(-s delay)``.
    phase_lag : float
        Constant phase lag fitted beside the model (the hysteresis' describing function), rad;
        stored, not part of the plant.
    """

    tf: ct.TransferFunction
    fit_percent: float = math.nan
    source: str = ""
    delay: float = 0.0
    phase_lag: float = 0.0

    @classmethod
    def of(cls, model, **overrides) -> PlantModel:
        """Build a PlantModel from a PlantModel or a bare transfer function.

        Parameters
        ----------
        model : PlantModel or control.TransferFunction
            The model, u [V] -> x [m]. A transfer function carries no figures: its fit is
            unknown (NaN), its source empty, its delay 0 unless given in ``overrides``.
        **overrides
            Fields to set instead (``fit_percent``, ``source``, ``delay`` in s, ``phase_lag``
            in rad).

        Returns
        -------
        PlantModel

        Examples
        --------
        >>> import control as ct
        >>> from piezostage.identification import PlantModel
        >>> m = PlantModel.of(ct.tf([1e-6], [1e-3, 1.0]), delay=2e-4)
        >>> m.delay, m.dc_gain
        (0.0002, 1e-06)
        """
        if isinstance(model, cls):
            return cls(**{**model.__dict__, **overrides})
        return cls(tf=model, **overrides)

    @property
    def num(self) -> np.ndarray:
        """Numerator coefficients, descending powers of s (m/V s^k)."""
        return np.asarray(self.tf.num[0][0], dtype=float)

    @property
    def den(self) -> np.ndarray:
        """Denominator coefficients, descending powers of s."""
        return np.asarray(self.tf.den[0][0], dtype=float)

    @property
    def dc_gain(self) -> float:
        """Static gain of the transfer function, m/V."""
        return float(self.num[-1] / self.den[-1])
