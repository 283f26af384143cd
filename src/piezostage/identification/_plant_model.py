"""A fitted plant model with its figures of merit.

The transfer function and what the fit and the model file say about it, as one frozen result
instead of attributes on the transfer function (which any arithmetic on it drops).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct

__all__ = ["PlantModel"]


@dataclass(frozen=True)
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
        """Build a PlantModel from a PlantModel or a transfer function.

        Reads the ``fit_percent``, ``source``, ``delay`` and ``phase_lag`` a model file or a fit
        gave the transfer function, if any.

        Parameters
        ----------
        model : PlantModel or control.TransferFunction
            The model, u [V] -> x [m].
        **overrides
            Fields to set instead (``fit_percent``, ``source``, ``delay`` in s, ``phase_lag``
            in rad).

        Returns
        -------
        PlantModel
        """
        if isinstance(model, cls):
            return cls(**{**model.__dict__, **overrides})
        fields = {k: getattr(model, k) for k in ("fit_percent", "source", "delay", "phase_lag")
                  if getattr(model, k, None) is not None}
        return cls(**{"tf": model, **fields, **overrides})
