"""Exception types shared by the whole package.

Every error a user can cause names the offending parameter, its value and the valid range, so the
CLI can print it as one line and exit with status 2.
"""

from __future__ import annotations

__all__ = ["DataFileError", "ParameterError", "PiezostageError"]


class PiezostageError(Exception):
    """Base class of the errors piezostage raises on bad input."""


class ParameterError(PiezostageError, ValueError):
    """A parameter is outside its valid range.

    Parameters
    ----------
    name : str
        Name of the parameter as the user wrote it (a CLI flag, a TOML key or an argument name).
    value : object
        The value that was given.
    valid : str
        The valid range or set, in words (``"> 0"``, ``"0 to 150 V"``, ``"one of: a, b"``).
    unit : str, optional
        Unit of ``value`` when it is not obvious.
    bounds : tuple, optional
        ``(low, high, low_open, high_open)`` when the valid range is an interval in ``unit``
        (set by ``check_range``), so the CLI can restate it in a flag's unit (um, mm).
    """

    def __init__(self, name: str, value: object, valid: str, *, unit: str = "",
                 bounds: tuple[float, float, bool, bool] | None = None) -> None:
        self.name = name
        self.value = value
        self.valid = valid
        self.unit = unit
        self.bounds = bounds
        shown = f"{value!r}" if not isinstance(value, float) else f"{value:.6g}"
        if unit:
            shown = f"{shown} {unit}"
        super().__init__(f"{name} = {shown} is invalid: valid range is {valid}")

    def __reduce__(self):
        """Pickle by the arguments (an error raised in a worker process is raised again)."""
        return _parameter_error, (self.name, self.value, self.valid, self.unit, self.bounds)


def _parameter_error(name, value, valid, unit, bounds) -> ParameterError:
    return ParameterError(name, value, valid, unit=unit, bounds=bounds)


class DataFileError(PiezostageError, ValueError):
    """A measured-data file cannot be read or fails a consistency check."""
