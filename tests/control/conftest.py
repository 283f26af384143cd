"""Fixtures of the control tests: the default tracking design (spec PI, both ZPETC filters,
ZVD shaper, series inverse) and the thesis's literal structure (no shaper, the inverse's
voltage added in parallel), built once per session because the PI search takes seconds."""

import pytest

from piezostage.control import design_tracking


@pytest.fixture(scope="session")
def design(stage):
    return design_tracking(stage)


@pytest.fixture(scope="session")
def literal_design(stage):
    return design_tracking(stage, shaper="none", feedforward_structure="parallel")
