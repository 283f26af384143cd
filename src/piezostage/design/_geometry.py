"""Geometry of the bridge-type amplifier with circular notch hinges (thesis 2.5, 2.6, Fig. 2.17).

One quarter of the bridge is a straight arm of length ``arm_length`` (l_a, between the two hinge
centres) at angle ``alpha`` to the stack axis, with a circular notch hinge (radius R, neck
thickness t, out-of-plane width b) at each end. The thesis's optimised design (Table 2.2) is
:data:`THESIS_DESIGN`.
"""

from __future__ import annotations

import dataclasses
import math

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_positive, check_range

__all__ = ["THESIS_DESIGN", "BridgeGeometry"]


@frozen
class BridgeGeometry:
    """Design variables of the bridge amplifier, SI units.

    Attributes
    ----------
    notch_radius : float
        R, radius of the circular notches, m.
    neck_thickness : float
        t, minimum thickness of the hinge, m; ``0 < t < 2 R`` is not enough for a solid arm,
        the arm strip is ``t + 2 R`` thick.
    width : float
        b, out-of-plane thickness of the mechanism, m.
    alpha : float
        Angle of the arm (line between the hinge centres) to the stack axis, rad, in (0, pi/2).
    arm_length : float
        l_a, distance between the two hinge centres of one arm, m.
    """

    notch_radius: float
    neck_thickness: float
    width: float
    alpha: float
    arm_length: float

    def __post_init__(self) -> None:
        check_positive("notch_radius", self.notch_radius, unit="m")
        check_positive("neck_thickness", self.neck_thickness, unit="m")
        check_positive("width", self.width, unit="m")
        check_positive("arm_length", self.arm_length, unit="m")
        check_range("alpha", self.alpha, 0.0, math.pi / 2, unit="rad", low_open=True,
                    high_open=True)
        if self.neck_thickness >= 2.0 * self.notch_radius:
            raise ParameterError("neck_thickness", self.neck_thickness,
                                 f"< 2 R = {2 * self.notch_radius:.6g} m (t >= 2R leaves no notch)",
                                 unit="m")
        if self.arm_length <= 2.0 * self.notch_radius:
            raise ParameterError("arm_length", self.arm_length,
                                 f"> 2 R = {2 * self.notch_radius:.6g} m (the two notches of an arm "
                                 "would overlap)", unit="m")

    @property
    def t_over_r(self) -> float:
        """Ratio t / R, which sets each hinge model's validity."""
        return self.neck_thickness / self.notch_radius

    @property
    def strip_thickness(self) -> float:
        """Thickness h = t + 2 R of the arm strip that the notches are cut from, m."""
        return self.neck_thickness + 2.0 * self.notch_radius

    def replace(self, **changes: float) -> BridgeGeometry:
        """Return a copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            New values of fields, by name (SI units); validated again.

        Returns
        -------
        BridgeGeometry
            A new object; this one is unchanged.
        """
        return dataclasses.replace(self, **changes)


THESIS_DESIGN = BridgeGeometry(
    notch_radius=3.97e-3,
    neck_thickness=0.8e-3,
    width=6.6e-3,
    alpha=math.radians(5.2),
    arm_length=30e-3,
)
"""Table 2.2: R = 3.97 mm, t = 0.8 mm, b = 6.6 mm, alpha = 5.2 deg, l_a = 30 mm."""
