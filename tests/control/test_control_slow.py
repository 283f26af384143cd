"""Longer closed-loop checks (marked slow): the findings hold for other noise seeds, and with
Bouc-Wen parameters identified on the stage instead of the twin's own."""

import pytest

from piezostage.control import (
    CONTROLLERS,
    design_tracking,
    identified_hysteresis,
    thesis_reference,
    track,
)
from piezostage.stage import StageParameters, VirtualStage

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("seed", [2, 3, 4, 5])
def test_sine_findings_for_other_seeds(stage, design, seed):
    ref = thesis_reference("sine", duration=10.0)
    v = {c: track(ref, c, design=design, stage=stage, seed=seed).metrics.vaf_percent
         for c in CONTROLLERS}
    assert v["pi"] < 99.5
    assert min(v["pi+ff"], v["pi+zpetc"], v["pi+ff+zpetc"]) > 99.9
    # Table 3.4's order, with the default sensor noise: PI < PI+ZPETC < PI+FF < PI+FF+ZPETC
    # (measured for these seeds: 99.14 < 99.961 < 99.9885 < 99.9886)
    assert v["pi"] < v["pi+zpetc"] < v["pi+ff"] < v["pi+ff+zpetc"]


def test_identified_feedforward_keeps_the_thesis_ranking_without_noise(stage):
    quiet = VirtualStage(StageParameters(noise_rms=0.0))
    hyst, source = identified_hysteresis(stage, seed=0)
    assert source.startswith("identified on the virtual stage")
    # the GA recovers the twin's shape parameters closely (alpha 0.6, beta 0.02, gamma 0.05)
    assert hyst.alpha == pytest.approx(0.6, abs=0.05)
    assert hyst.beta + hyst.gamma == pytest.approx(0.07, rel=0.15)
    d = design_tracking(quiet, hysteresis=hyst, hysteresis_source=source)
    ref = thesis_reference("sine")
    v = {c: track(ref, c, design=d, stage=quiet, seed=0).metrics.vaf_percent for c in CONTROLLERS}
    assert v["pi"] < v["pi+zpetc"] < v["pi+ff"]
    assert v["pi+ff+zpetc"] >= v["pi+ff"] - 0.005
