"""Design models identified on the twin (no oracle by default): the disk cache (keyed by
seed, stage parameters and version, atomic, relocatable, disabled on request), the sources
every design states, and the twin variations of the ranking report."""

import itertools
import json
import os

import control as ct
import numpy as np
import pytest

from piezostage import ParameterError
from piezostage.control import (
    CACHE_ENV,
    cache_directory,
    design_models,
    design_tracking,
)
from piezostage.experiments import ranking_spread, twin_variation
from piezostage.stage import StageParameters, VirtualStage


def test_default_design_is_identified_and_says_so(stage, design):
    info = design.info()
    assert info["design_from"] == "identified"
    assert info["plant_source"].startswith("identified on the virtual stage: log chirp")
    assert info["hysteresis_source"].startswith("identified on the virtual stage: triangle")
    # the design plant is the fit, not the twin's nominal model (which no user has)
    assert not np.allclose(ct.poles(design.plant), ct.poles(stage.nominal_model), rtol=1e-6)
    # but it is a good one: its DC gain within 10 % of the large-signal 153 um / 150 V
    # (measured -6.7 %: the chirp's small-signal slope, which the hysteresis lowers)
    assert float(ct.dcgain(design.plant)) == pytest.approx(153e-6 / 150, rel=0.1)
    truth = design_tracking(stage, design_from="truth", shaper="none")
    assert truth.info()["design_from"] == "truth"
    assert "true parameters" in truth.plant_source and "true parameters" in truth.hysteresis_source
    with pytest.raises(ParameterError, match="design_from"):
        design_tracking(stage, design_from="oracle")


def test_cache_entries_are_model_files_keyed_by_seed_and_stage(design_model_cache, stage):
    m = design_models(stage, seed=0)  # the session's default design made these
    assert len(m.cache_files) == 2
    for f in m.cache_files:
        assert os.path.dirname(f) == str(design_model_cache)
        doc = json.loads(open(f, encoding="utf-8").read())
        assert doc["kind"] in ("transfer_function", "bouc_wen")
        assert doc["source"].startswith("identified on the virtual stage")
    # no temporary files left behind (atomic writes)
    assert not [p for p in design_model_cache.iterdir() if p.name.startswith(".")]
    again = design_models(stage, seed=0)
    assert again.cache_files == m.cache_files
    np.testing.assert_array_equal(again.plant.tf.num[0][0], m.plant.tf.num[0][0])
    assert again.hysteresis == m.hysteresis
    # another stage (or seed) is another entry: nothing stale is reused
    other = VirtualStage(StageParameters(noise_rms=0.4e-6))
    from piezostage.control._identified import _hysteresis_settings, _key, _plant_settings

    assert _key("plant", other, 0, _plant_settings(False)) != _key("plant", stage, 0,
                                                                   _plant_settings(False))
    assert _key("plant", stage, 1, _plant_settings(False)) != _key("plant", stage, 0,
                                                                   _plant_settings(False))
    assert _key("hysteresis", stage, 0, _hysteresis_settings(True)) != _key(
        "hysteresis", stage, 0, _hysteresis_settings(False))


def test_cache_location_and_off_switch(monkeypatch, tmp_path):
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "c"))
    assert cache_directory() == tmp_path / "c"
    monkeypatch.setenv(CACHE_ENV, "off")
    assert cache_directory() is None
    monkeypatch.delenv(CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_directory() == tmp_path / "xdg" / "piezostage"
    assert cache_directory(False) is None
    assert cache_directory(tmp_path / "d") == tmp_path / "d"


def test_corrupt_cache_entry_is_recomputed(tmp_path, stage):
    from piezostage.control._identified import _key, _plant_settings

    path = tmp_path / f"{_key('plant', stage, 0, _plant_settings(True))}.json"
    path.write_text("{not json", encoding="utf-8")
    m = design_models(stage, seed=0, hysteresis=False, quick=True, cache=tmp_path)
    assert m.cache_files == (str(path),)
    # recomputed and overwritten with a valid model file, which the next call reads back
    assert json.loads(path.read_text(encoding="utf-8"))["kind"] == "transfer_function"
    m2 = design_models(stage, seed=0, hysteresis=False, quick=True, cache=tmp_path)
    np.testing.assert_array_equal(m2.plant.tf.den[0][0], m.plant.tf.den[0][0])
    with pytest.raises(ParameterError, match="seed"):
        design_models(stage, seed=-1)


def test_twin_variations_change_what_they_say():
    p = StageParameters()
    for name, f in (("resonance -10 %", 0.9), ("resonance +10 %", 1.1)):
        q = twin_variation(name)
        old, new = np.roots(p.plant_den), np.roots(q.plant_den)
        pair_old = old[np.abs(old.imag) > 0][0]
        pair_new = new[np.abs(new.imag) > 0]
        pair_new = pair_new[np.argmin(np.abs(pair_new - pair_old * f))]
        # the pole pair scaled by f (natural frequency x f, damping kept), the real pole kept
        assert pair_new == pytest.approx(pair_old * f, rel=1e-9)
        assert np.sort(old[old.imag == 0].real) == pytest.approx(np.sort(new[new.imag == 0].real),
                                                                  rel=1e-9)
        assert q.plant_num == p.plant_num
    q = twin_variation("hysteresis +20 %")
    assert (q.bw_alpha, q.bw_beta, q.bw_gamma) == pytest.approx((0.72, 0.024, 0.06))
    # the twin recalibrates d so that the stroke stays 153 um at 150 V after 1 s
    u = np.full(12000, 150.0)
    assert VirtualStage(q).simulate(u, seed=0).y_true[10000] == pytest.approx(153e-6, rel=2e-3)
    assert twin_variation("no play").bw_play == 0.0
    with pytest.raises(ParameterError, match="variation"):
        twin_variation("stiffer")


def test_ranking_spread_reports_margins():
    r = ranking_spread(seeds=(0,), variations=("nominal",), references=("sine",))
    (s,) = r.summary
    assert s["seeds"] == 1 and len(r.runs) == 4
    # recomputed here from the runs: the margin is the smallest VAF gap along Table 3.4's
    # order (worst to best: PI, PI+ZPETC, PI+FF, PI+FF+ZPETC), the ratios PI's RMS error
    # over each other's (exact: the same floats)
    vaf = {run["controller"]: run["vaf_percent"] for run in r.runs}
    rms = {run["controller"]: run["rms_error"] for run in r.runs}
    table_3_4 = ("pi", "pi+zpetc", "pi+ff", "pi+ff+zpetc")
    margin = min(vaf[b] - vaf[a] for a, b in itertools.pairwise(table_3_4))
    assert s["thesis_order_margin"] == margin
    assert s["thesis_order_seeds"] == int(margin > 0)
    assert s["best"] == [max(vaf, key=vaf.get)]
    for c in ("pi+ff", "pi+zpetc", "pi+ff+zpetc"):
        assert s["rms_ratio_min"][c] == rms["pi"] / rms[c]
        assert s["rms_ratio_min"][c] > 3  # the robust fact the tests assert


def test_ranking_spread_reidentifies_an_unphysical_quick_model(monkeypatch, stage):
    # the quick GA (60 x 10) can stop in a loop no inverse can follow (seen: resonance -10 %,
    # seed 2: alpha 0.35, beta 0.69, gamma -0.65); the spread must then use the full
    # experiments for that design and say so, not crash in the runtime's parameter check
    import dataclasses

    import piezostage.control as control

    real = control.design_models
    calls = []

    def fake(stage_, *, seed, quick=False, cache=None, **kw):
        calls.append(quick)
        m = real(stage_, seed=seed, **kw)  # the session's cached default (full) models
        if quick:
            bad = dataclasses.replace(m.hysteresis, alpha=0.354, beta=0.693, gamma=-0.647)
            assert bad.hysteresis.physical_problem() is not None  # the case under test
            return dataclasses.replace(m, hysteresis=bad)
        return m

    monkeypatch.setattr(control, "design_models", fake)
    r = ranking_spread(seeds=(0,), variations=("nominal",), references=("sine",), quick=True)
    assert calls == [True, False]
    assert {run["identification"] for run in r.runs} == {
        "full (the quick GA gave an unphysical loop)"}


def test_cache_key_holds_the_code_digest(monkeypatch, stage):
    # a model identified by other code (another GA, another twin) may differ in its last
    # digits: an entry written by an earlier version of the source must not be read back
    import piezostage._digest
    from piezostage.control._identified import _key

    here = _key("hysteresis", stage, 0, {"play": "fit"})
    assert here == _key("hysteresis", stage, 0, {"play": "fit"})
    monkeypatch.setattr(piezostage._digest, "source_digest", lambda: "0" * 64)
    assert _key("hysteresis", stage, 0, {"play": "fit"}) != here
