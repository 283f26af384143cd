"""Fixtures of the C runtime tests: one design and one export per session (the export runs
the closed loop once, about 1 s), and the C compilers found on this machine."""

import shutil

import pytest

from piezostage.control import design_tracking
from piezostage.runtime import export_controller


@pytest.fixture(scope="session")
def rt_design(stage):
    return design_tracking(stage)


@pytest.fixture(scope="session")
def export_dir(tmp_path_factory, rt_design, stage):
    out = tmp_path_factory.mktemp("export")
    export_controller(rt_design, "pi+ff+zpetc", out, stage=stage, seed=0)
    return out


def compilers() -> list[str]:
    """gcc and clang when installed (``make test`` installs clang; gcc is cc on Debian)."""
    return [c for c in ("gcc", "clang") if shutil.which(c)]
