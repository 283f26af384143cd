"""Fixtures of the control tests: the default tracking design (spec PI, both ZPETC filters,
ZVD shaper, series inverse), designed like every default from models identified on the
virtual stage (chirp -> 3rd-order fit, triangle -> Bouc-Wen GA, seed 0), and the thesis's
literal structure (no shaper, the inverse's voltage added in parallel); built once per
session (the identification and the PI search take seconds)."""

import pytest

from piezostage.control import design_tracking


@pytest.fixture(scope="session")
def design(stage):
    d = design_tracking(stage)
    assert d.design_from == "identified"
    return d


@pytest.fixture(scope="session")
def literal_design(stage):
    return design_tracking(stage, shaper="none", feedforward_structure="parallel")
