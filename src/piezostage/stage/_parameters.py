"""Parameters of the virtual stage, the digital twin of the thesis's set-up (thesis 3.2, Fig. 3.2).

Every field has a default, a unit and a source. A user overrides any of them from TOML::

    [stage]
    noise_rms = 0.2e-6
    slew_rate = 5e4

Numbers the thesis does not give (DAQ ranges, sensor sensitivity, slew rate, creep) are marked
"assumed" with the reasoning in ``docs/virtual_stage.md``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import field
from pathlib import Path

from .._errors import ParameterError
from .._frozen import frozen
from .._toml import check_keys, closest, read_toml
from .._validate import check_integer, check_positive, check_range

__all__ = ["PARAMETER_DOCS", "StageParameters", "load_stage_parameters"]

# name -> (unit, source / meaning); also the table in docs/virtual_stage.md
PARAMETER_DOCS: dict[str, tuple[str, str]] = {
    "sample_time": ("s", "Ts = 1e-4 s, 10 kHz real-time loop (thesis 3.6, Eq. 3.12)"),
    "dac_bits": ("-", "NI PCI-6259 analog output resolution, 16 bit (thesis 3.2)"),
    "dac_range": ("V", "PCI-6259 analog output range +/-10 V (datasheet)"),
    "amplifier_gain": ("V/V", "PI E-413.D2 voltage gain 50 (thesis 3.2)"),
    "voltage_min": ("V", "lowest stack voltage the amplifier delivers (stack range, thesis 3.8)"),
    "voltage_max": ("V", "highest stack voltage, 150 V (PSt 150, thesis 3.8)"),
    "slew_rate": ("V/s", "amplifier slew-rate limit, current-limited (I_peak / C); assumed "
                  "(thesis and found datasheets silent): 1e5 V/s"),
    "stroke_at_max_voltage": ("m", "153 um at 150 V (thesis 3.8), 1 s after a step from rest"),
    "stroke_reference_time": ("s", "time after the step at which the stroke is defined; assumed 1 s"),
    "plant_num": ("-", "numerator of Eq. (3.1), descending powers of s (only its shape is used)"),
    "plant_den": ("-", "denominator of Eq. (3.1), descending powers of s"),
    "bw_alpha": ("-", "Bouc-Wen alpha; Table 3.2's |alpha| = 1.2 is unphysical, see docs"),
    "bw_beta": ("1/V", "Bouc-Wen beta = 0.02 (Table 3.2)"),
    "bw_gamma": ("1/V", "Bouc-Wen gamma = 0.05 (Table 3.2)"),
    "bw_n": ("-", "Bouc-Wen exponent n = 1 (Eq. 3.3)"),
    "bw_play": ("V", "half-width of the play ahead of the Bouc-Wen state: small excursions (the "
                "noise a controller feeds back) keep the major loop, as the return-point memory "
                "of piezoceramics does; value assumed 1 V"),
    "creep_per_decade": ("-", "creep as a fraction of the step per decade of time, 1 %: the low "
                         "end of PI's creep factor 0.01-0.02 (piezo tutorial)"),
    "creep_time_constants": ("s", "time constants of the Kelvin-Voigt creep chain, one per decade"),
    "sensor_gain": ("-", "Keyence EX-V64 gain on aluminium, 1.5 (Fig. 3.3): reading = x / 1.5"),
    "sensor_sensitivity": ("V/m", "EX-V64 analog output per metre of raw reading; assumed 5 V/mm"),
    "adc_bits": ("-", "PCI-6259 analog input resolution, 16 bit"),
    "adc_range": ("V", "PCI-6259 analog input range +/-10 V"),
    "noise_rms": ("m", "white measurement noise, 0.5 um RMS; assumed (thesis 3.7: the sensor's "
                  "resolution sets the steady-state error)"),
}


@frozen
class StageParameters:
    """All parameters of the virtual stage (SI units; see :data:`PARAMETER_DOCS`).

    The unit and source of each field (the text of :data:`PARAMETER_DOCS`):

    Attributes
    ----------
    sample_time : float
        s: Ts = 1e-4 s, 10 kHz real-time loop (thesis 3.6, Eq. 3.12).
    dac_bits : int
        Bits: NI PCI-6259 analog output resolution, 16 bit (thesis 3.2).
    dac_range : float
        V: PCI-6259 analog output range +/-10 V (datasheet).
    amplifier_gain : float
        V/V: PI E-413.D2 voltage gain 50 (thesis 3.2).
    voltage_min : float
        V: lowest stack voltage the amplifier delivers (stack range, thesis 3.8).
    voltage_max : float
        V: highest stack voltage, 150 V (PSt 150, thesis 3.8).
    slew_rate : float
        V/s: amplifier slew-rate limit, current-limited (I_peak / C); assumed (thesis and found
        datasheets silent): 1e5 V/s.
    stroke_at_max_voltage : float
        m: 153 um at 150 V (thesis 3.8), 1 s after a step from rest.
    stroke_reference_time : float
        s: time after the step at which the stroke is defined; assumed 1 s.
    plant_num : tuple of float
        Numerator of Eq. (3.1), descending powers of s (only its shape is used).
    plant_den : tuple of float
        Denominator of Eq. (3.1), descending powers of s.
    bw_alpha : float
        Dimensionless: Bouc-Wen alpha; Table 3.2's |alpha| = 1.2 is unphysical, see docs.
    bw_beta : float
        1/V: Bouc-Wen beta = 0.02 (Table 3.2).
    bw_gamma : float
        1/V: Bouc-Wen gamma = 0.05 (Table 3.2).
    bw_n : float
        Dimensionless: Bouc-Wen exponent n = 1 (Eq. 3.3).
    bw_play : float
        V: half-width of the play ahead of the Bouc-Wen state: small excursions (the noise a
        controller feeds back) keep the major loop, as the return-point memory of piezoceramics
        does; value assumed 1 V.
    creep_per_decade : float
        Dimensionless: creep as a fraction of the step per decade of time, 1 %: the low end of
        PI's creep factor 0.01-0.02 (piezo tutorial).
    creep_time_constants : tuple of float
        s: time constants of the Kelvin-Voigt creep chain, one per decade.
    sensor_gain : float
        Dimensionless: Keyence EX-V64 gain on aluminium, 1.5 (Fig. 3.3): reading = x / 1.5.
    sensor_sensitivity : float
        V/m: EX-V64 analog output per metre of raw reading; assumed 5 V/mm.
    adc_bits : int
        Bits: PCI-6259 analog input resolution, 16 bit.
    adc_range : float
        V: PCI-6259 analog input range +/-10 V.
    noise_rms : float
        m: white measurement noise, 0.5 um RMS; assumed (thesis 3.7: the sensor's resolution
        sets the steady-state error).
    """

    sample_time: float = 1e-4
    dac_bits: int = 16
    dac_range: float = 10.0
    amplifier_gain: float = 50.0
    voltage_min: float = 0.0
    voltage_max: float = 150.0
    slew_rate: float = 1e5
    stroke_at_max_voltage: float = 153e-6
    stroke_reference_time: float = 1.0
    plant_num: tuple[float, ...] = (0.39, 108.6, 4.9e5)
    plant_den: tuple[float, ...] = (1.0, 635.8, 7.6e5, 3.4e8)
    bw_alpha: float = 0.6
    bw_beta: float = 0.02
    bw_gamma: float = 0.05
    bw_n: float = 1.0
    bw_play: float = 1.0
    creep_per_decade: float = 0.01
    creep_time_constants: tuple[float, ...] = field(default=(0.1, 1.0, 10.0, 100.0))
    sensor_gain: float = 1.5
    sensor_sensitivity: float = 5000.0
    adc_bits: int = 16
    adc_range: float = 10.0
    noise_rms: float = 0.5e-6

    def __post_init__(self) -> None:
        check_range("sample_time", self.sample_time, 1e-6, 1e-1, unit="s")
        check_integer("dac_bits", self.dac_bits, low=8, high=32)
        check_integer("adc_bits", self.adc_bits, low=8, high=32)
        for name in ("dac_range", "amplifier_gain", "slew_rate", "stroke_at_max_voltage",
                     "stroke_reference_time", "sensor_gain", "sensor_sensitivity", "adc_range"):
            check_positive(name, getattr(self, name))
        check_positive("noise_rms", self.noise_rms, unit="m", allow_zero=True)
        check_positive("creep_per_decade", self.creep_per_decade, allow_zero=True)
        check_range("creep_per_decade", self.creep_per_decade, 0.0, 0.1)
        for tau in self.creep_time_constants:
            check_positive("creep_time_constants", tau, unit="s")
        if not self.voltage_max > self.voltage_min:
            raise ParameterError("voltage_max", self.voltage_max,
                                 f"> voltage_min = {self.voltage_min:g} V", unit="V")
        check_range("bw_play", self.bw_play, 0.0, 0.1 * (self.voltage_max - self.voltage_min),
                    unit="V")
        if self.voltage_max > self.amplifier_gain * self.dac_range:
            raise ParameterError("voltage_max", self.voltage_max,
                                 f"<= amplifier_gain * dac_range = "
                                 f"{self.amplifier_gain * self.dac_range:g} V", unit="V")
        if len(self.plant_den) < 2 or len(self.plant_num) >= len(self.plant_den):
            raise ParameterError("plant_num", self.plant_num,
                                 "a strictly proper transfer function (len(num) < len(den))")
        if self.plant_den[0] == 0:
            raise ParameterError("plant_den", self.plant_den, "a non-zero leading coefficient")

    def replace(self, **changes: object) -> StageParameters:
        """Return a copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            New values of fields, by name, in the fields' units (numbers are converted to
            the field's type; an unknown name is refused with the closest valid one).

        Returns
        -------
        StageParameters
            The copy.

        Examples
        --------
        >>> from piezostage.stage import StageParameters
        >>> StageParameters().replace(noise_rms=0.2e-6, dac_bits=18).dac_bits
        18
        """
        return dataclasses.replace(self, **_coerce(changes))

    @classmethod
    def from_toml(cls, path: str | Path) -> StageParameters:
        """Read the defaults overridden by the ``[stage]`` table of a TOML file.

        Parameters
        ----------
        path : str or Path
            The TOML file.

        Returns
        -------
        StageParameters
            As :func:`load_stage_parameters`.
        """
        return load_stage_parameters(path)


def _coerce(changes: dict) -> dict:
    out = {}
    fields = {f.name: f for f in dataclasses.fields(StageParameters)}
    for key, value in changes.items():
        if key not in fields:
            raise ParameterError(f"stage.{key}", value, "one of: " + ", ".join(fields)
                                 + closest(key, fields))
        if key in ("plant_num", "plant_den", "creep_time_constants"):
            value = tuple(float(v) for v in value)
        elif key in ("dac_bits", "adc_bits"):
            value = check_integer(key, value)
        else:
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ParameterError(f"stage.{key}", value, "a number") from None
        out[key] = value
    return out


def load_stage_parameters(path: str | Path | None = None) -> StageParameters:
    """Read stage parameters: defaults, overridden by ``[stage]`` in the TOML file ``path``.

    Parameters
    ----------
    path : str or Path, optional
        The TOML file; None gives the defaults.

    Returns
    -------
    StageParameters
        Validated.

    Raises
    ------
    ParameterError
        An unknown key (with the closest valid one) or an invalid value.
    """
    if path is None:
        return StageParameters()
    doc = read_toml(path, name="config", tables=("stage",))
    table = doc.get("stage", {})
    if not isinstance(table, dict):
        raise ParameterError("config: stage", table, "a TOML table [stage]")
    check_keys(f"{path}: [stage]", table, [f.name for f in dataclasses.fields(StageParameters)])
    return StageParameters().replace(**table)
