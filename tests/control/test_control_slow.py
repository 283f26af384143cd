"""Longer closed-loop checks (marked slow): the findings hold for other noise seeds, and for
a design identified with another seed on a twin without sensor noise."""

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
    m = {c: track(ref, c, design=design, stage=stage, seed=seed).metrics for c in CONTROLLERS}
    assert m["pi"].vaf_percent < 99.5
    for c in ("pi+ff", "pi+zpetc", "pi+ff+zpetc"):
        # robust facts (the order of the three is decided by 0.002 %: reported, not tested)
        assert m[c].vaf_percent > 99.9
        assert m[c].rms_error < m["pi"].rms_error / 3


def test_identified_feedforward_without_noise(stage):
    quiet = VirtualStage(StageParameters(noise_rms=0.0))
    hyst, source = identified_hysteresis(stage, seed=1)
    assert source.startswith("identified on the virtual stage")
    # the GA recovers the twin's shape parameters closely (alpha 0.6, beta + gamma 0.07)
    assert hyst.alpha == pytest.approx(0.6, abs=0.06)
    assert hyst.beta + hyst.gamma == pytest.approx(0.07, rel=0.2)
    d = design_tracking(quiet, hysteresis=hyst, hysteresis_source=source, design_seed=1)
    ref = thesis_reference("sine")
    m = {c: track(ref, c, design=d, stage=quiet, seed=0).metrics for c in CONTROLLERS}
    for c in ("pi+ff", "pi+ff+zpetc"):
        assert m[c].rms_error < m["pi"].rms_error / 3
