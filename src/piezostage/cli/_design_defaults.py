"""The design library's names and defaults that ``--help`` shows, written out.

So that building the command tree (every ``--help``) does not import :mod:`piezostage.design`
and numpy; ``tests/core/test_cli_startup.py`` checks each against the library's own value.
"""

from __future__ import annotations

__all__ = [
    "AXIAL_MODELS",
    "DEFAULT_AXIAL_MODEL",
    "DEFAULT_ROTATION_MODEL",
    "DEFAULT_SAFETY_FACTOR",
    "MATERIAL_NAMES",
    "ROTATION_MODELS",
    "STACK_NAMES",
    "THESIS_DESIGN_CLI",
]

#: ``design.MATERIALS`` and ``design.STACKS``: the built-in names
MATERIAL_NAMES = ("al5083", "al7075", "spring-steel")
STACK_NAMES = ("pst150-10x10-20",)
ROTATION_MODELS = ("exact", "paros-weisbord", "paros-weisbord-simplified", "schotborgh",
                   "wu-zhou")
AXIAL_MODELS = ("exact", "paros-weisbord", "paros-weisbord-simplified", "wu-zhou")
DEFAULT_ROTATION_MODEL = "schotborgh"
DEFAULT_AXIAL_MODEL = "paros-weisbord"
DEFAULT_SAFETY_FACTOR = 2.0
#: ``design.THESIS_DESIGN`` in the flags' units: R, t, b, l_a in mm, alpha in degrees
THESIS_DESIGN_CLI = {"r_mm": 3.97, "t_mm": 0.8, "b_mm": 6.6, "alpha_deg": 5.2, "la_mm": 30.0}
