"""Parametric plane layout of the bridge amplifier for the finite-element model (thesis 2.5-2.8).

The design variables (R, t, b, alpha, l_a) come from :class:`piezostage.design.BridgeGeometry`;
what the PRBM does not need (block sizes, clearances) is in :class:`FemLayout`, with defaults.
:func:`bridge_layout` places every part of one quarter (x >= 0, y >= 0; the stack axis is x,
the output motion is along y) and refuses bad geometry *before* any meshing, naming the
parameter.

Quarter, from the centre outwards::

    y ^        output block          arm (strip h = t + 2R, centre line H2 -> H1)
      |   +-------------+ H2 .                                      +--+
      |   |             |)(    ' - . _                              |  | upright
      |   +-------------+              ' - . _                 H1 (|  | of the
      |                                        ' - . _           )( |  | input
      |   +----------+----------------------------------------------+  | block
      |   |  stack   |  tongue of the input block                      |
      +---+----------+-------------------------------------------------+--> x

Each hinge (H1 on the input block, H2 on the output block) is cut from the strip by two circular
notches of radius R centred on the strip edges, leaving a neck of thickness t (the notches cut
the strip only). A block face is vertical, at a horizontal distance ``R + (h/2) sin(alpha) + land``
from the hinge centre, so the notches never reach a block. The hinges sit just high enough that
the arm clears the tongue by ``gap``.
"""

from __future__ import annotations

import math

from .._errors import ParameterError
from .._frozen import frozen
from .._validate import check_positive
from ..design import BridgeGeometry, StackActuator

__all__ = ["BridgeLayout", "FemLayout", "bridge_layout"]


@frozen
class FemLayout:
    """Sizes of the parts the PRBM treats as rigid, SI units (m).

    Attributes
    ----------
    output_half_length : float
        Half length (along x) of each output block, from the symmetry axis to its hinge face.
        Default 5 mm.
    upright_length : float
        Length along x of the upright of each input block (the part the arm joins). Default
        10 mm: the upright carries the arm force at the hinge height, and its bending loses input
        motion (a 5 mm upright loses 6 % of the ratio of this one, see docs/fem.md).
    tongue_half_height : float or None
        Half height of the input block's tongue that carries the stack end; ``None`` (default)
        takes half the stack width, so the stack face is fully supported.
    land : float
        Full-thickness strip between a notch and the block face. Default 0.5 mm.
    margin : float
        Block material beyond the strip edges where the strip enters a block. Default 1 mm.
    gap : float
        Smallest clearance between parts that are not joined (arm to tongue, output block to
        stack), e.g. the EDM wire-cut slot. Default 0.5 mm.
    """

    output_half_length: float = 5e-3
    upright_length: float = 10e-3
    tongue_half_height: float | None = None
    land: float = 0.5e-3
    margin: float = 1e-3
    gap: float = 0.5e-3

    def __post_init__(self) -> None:
        check_positive("output_half_length", self.output_half_length, unit="m")
        check_positive("upright_length", self.upright_length, unit="m")
        if self.tongue_half_height is not None:
            check_positive("tongue_half_height", self.tongue_half_height, unit="m")
        check_positive("land", self.land, unit="m", allow_zero=False)
        check_positive("margin", self.margin, unit="m")
        check_positive("gap", self.gap, unit="m")


@frozen
class BridgeLayout:
    """Coordinates of one quarter of the bridge (x >= 0, y >= 0), m.

    Attributes
    ----------
    geometry : BridgeGeometry
    layout : FemLayout
    hinge_input, hinge_output : tuple of float
        Centres H1 (on the input block) and H2 (on the output block) of the two hinges.
    strip : tuple of (x, y) points
        Quadrilateral of the arm strip (before the notches are cut), overlapping both blocks.
    notches : tuple of (x, y) centres
        Centres of the four notch circles of radius R.
    output_block, upright, tongue, stack : tuple of float
        Rectangles ``(x0, y0, x1, y1)``.
    output_face_y : float
        y of the outer face of the output block (where the output motion is measured).
    stack_face_x : float
        x of the stack end face (bonded to the tongue; where the input motion is measured).
    """

    geometry: BridgeGeometry
    layout: FemLayout
    hinge_input: tuple[float, float]
    hinge_output: tuple[float, float]
    strip: tuple[tuple[float, float], ...]
    notches: tuple[tuple[float, float], ...]
    output_block: tuple[float, float, float, float]
    upright: tuple[float, float, float, float]
    tongue: tuple[float, float, float, float]
    stack: tuple[float, float, float, float]
    output_face_y: float
    stack_face_x: float

    @property
    def hinges(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """(input hinge centre, output hinge centre)."""
        return (self.hinge_input, self.hinge_output)

    @property
    def extent(self) -> tuple[float, float]:
        """(largest x, largest y) of the quarter, m."""
        return (self.upright[2], max(self.output_block[3], self.upright[3]))


def bridge_layout(geometry: BridgeGeometry, stack: StackActuator,
                  layout: FemLayout | None = None) -> BridgeLayout:
    """Place the parts of one quarter and refuse geometry that cannot be built.

    Parameters
    ----------
    geometry : BridgeGeometry
        Design variables R, t, b, alpha, l_a (SI).
    stack : StackActuator
        Its ``length`` and ``width`` set the cavity between the input blocks.
    layout : FemLayout, optional
        Block sizes and clearances; defaults to ``FemLayout()``.

    Returns
    -------
    BridgeLayout

    Raises
    ------
    ParameterError
        When the notches overlap or reach a block, ``t >= 2 R``, the output block would hit the
        stack or the tongue (alpha or l_a too small), or the stack is longer than the mechanism.
    """
    lay = layout if layout is not None else FemLayout()
    R, t = geometry.notch_radius, geometry.neck_thickness
    alpha, la = geometry.alpha, geometry.arm_length
    # BridgeGeometry checks these on construction; repeated here because dataclasses.replace
    # is not the only way to build one (object.__setattr__ on a frozen copy is).
    if t >= 2.0 * R:
        raise ParameterError("neck_thickness", t, f"< 2 R = {2 * R:.6g} m (t >= 2R leaves no notch)",
                             unit="m")
    if la <= 2.0 * R + lay.land:
        raise ParameterError("arm_length", la, f"> 2 R + land = {2 * R + lay.land:.6g} m (the two "
                             "notches of an arm would overlap)", unit="m")
    h = t + 2.0 * R
    ca, sa, ta = math.cos(alpha), math.sin(alpha), math.tan(alpha)
    yt = lay.tongue_half_height if lay.tongue_half_height is not None else stack.width / 2.0
    if yt < stack.width / 2.0:
        raise ParameterError("tongue_half_height", yt, f">= half the stack width "
                             f"{stack.width / 2:.6g} m (the stack face must be supported)", unit="m")
    face = R + 0.5 * h * sa + lay.land       # hinge centre to block face, along x
    ext = 0.5 * lay.margin                     # strip overlap into a block, along x
    half_v = 0.5 * h / ca                      # vertical half-thickness of the strip

    x2 = lay.output_half_length + face
    x1 = x2 + la * ca
    x_fi = x1 + face
    # lowest strip point outside the upright is its lower edge at the upright face
    y1 = yt + lay.gap + face * ta + half_v
    y2 = y1 + la * sa

    if x_fi <= stack.length / 2.0 + lay.gap:
        raise ParameterError("arm_length", la, f"long enough that the input blocks clear the stack "
                             f"(stack length {stack.length:.6g} m)", unit="m")
    strip_left = lay.output_half_length - ext
    if strip_left - 0.5 * h * sa <= 0.0:
        raise ParameterError("output_half_length", lay.output_half_length,
                             f"> {(0.5 * h * sa + ext):.6g} m (the arm strip must end inside the "
                             "output block)", unit="m")

    def centre_y(x: float) -> float:
        return y2 - (x - x2) * ta

    strip_right = x_fi + ext
    strip = (
        (strip_left, centre_y(strip_left) - half_v),
        (strip_right, centre_y(strip_right) - half_v),
        (strip_right, centre_y(strip_right) + half_v),
        (strip_left, centre_y(strip_left) + half_v),
    )
    x_fo = lay.output_half_length
    ob_bottom = centre_y(x_fo) - half_v - lay.margin
    ob_top = centre_y(strip_left) + half_v + lay.margin
    up_top = centre_y(x_fi) + half_v + lay.margin

    clear_below = max(yt, stack.width / 2.0)
    if ob_bottom < clear_below + lay.gap:
        raise ParameterError("alpha", alpha, f"large enough that the output block clears the stack "
                             f"and tongue by gap = {lay.gap:.3g} m (bottom at {ob_bottom:.4g} m, "
                             f"needs >= {clear_below + lay.gap:.4g} m; raise alpha or arm_length, or "
                             "lower margin/gap)", unit="rad")
    nx, ny = 0.5 * h * sa, 0.5 * h * ca
    notches = ((x1 + nx, y1 + ny), (x1 - nx, y1 - ny), (x2 + nx, y2 + ny), (x2 - nx, y2 - ny))
    # the notches are cut from the strip only; the cut part of the strip (|s| <= R along the arm)
    # must end before each block face
    reach = R * ca + nx
    if x1 + reach >= x_fi or x2 - reach <= x_fo:
        raise ParameterError("land", lay.land, "> 0 (a notch would cut into a block)", unit="m")

    return BridgeLayout(
        geometry=geometry,
        layout=lay,
        hinge_input=(x1, y1),
        hinge_output=(x2, y2),
        strip=strip,
        notches=notches,
        output_block=(0.0, ob_bottom, x_fo, ob_top),
        upright=(x_fi, 0.0, x_fi + lay.upright_length, up_top),
        tongue=(stack.length / 2.0, 0.0, x_fi, yt),
        stack=(0.0, 0.0, stack.length / 2.0, stack.width / 2.0),
        output_face_y=ob_top,
        stack_face_x=stack.length / 2.0,
    )
