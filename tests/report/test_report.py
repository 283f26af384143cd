"""The report: results.json against the pipeline's objects, the page against results.json,
determinism, and a real browser (headless Chromium) loading the page."""

import html
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from piezostage.experiments import STEPS, reproduce
from piezostage.report import format_number
from piezostage.stage import VirtualStage


def _section(doc, key):
    return next(s for s in doc["sections"] if s["key"] == key)


def test_every_step_is_a_section(quick_run):
    res, doc = quick_run
    assert [s["key"] for s in doc["sections"]] == [s.key for s in STEPS]
    # a quick run writes PNG only (embedded in the page), a full run PNG and SVG
    assert doc["meta"]["figure_formats"] == (["png"] if doc["meta"]["quick"] else ["png", "svg"])
    for sec in doc["sections"]:
        for fig in sec["figures"]:
            for fmt in doc["meta"]["figure_formats"]:
                assert (res.figure_dir / f"{fig['name']}.{fmt}").stat().st_size > 1000


def test_virtual_stage_numbers_against_thesis_and_closed_form(quick_run):
    # (this replaced a re-run of the same simulation on the same code path, which could only
    # check the plumbing) the section's numbers against the thesis and a second derivation
    _, doc = quick_run
    v = _section(doc, "virtual_stage")["values"]
    p = VirtualStage().params
    # stroke: thesis 3.8 measures 153 um at 150 V; the tolerance is 5 % (measured:
    # 152.97 um, the twin being calibrated to 153 um 1 s after the step)
    assert v["stroke"] == pytest.approx(153e-6, rel=0.05)
    # loop width: the 5 to 20 % band of the thesis's triangle test (measured 13.6 %)
    assert 0.05 < v["loop_width"] < 0.20
    # d in closed form: for n = 1 a monotonic branch of Eq. (3.3) is a linear ODE in u on each
    # side of h = 0. At rest (exercised, back at 0 V) h0 = -h_sat, h_sat = alpha d / (beta +
    # gamma); rising, dh/du = alpha d + (gamma - beta) h while h < 0 (h reaches 0 at u1), then
    # alpha d - (beta + gamma) h. The play output lags the voltage by bw_play, so the state
    # rises to u_max - bw_play. The twin calibrates d so that d (u_max - (h_top - h0)) times
    # the creep step response at 1 s is 153 um.
    a, b, g = p.bw_alpha, p.bw_beta, p.bw_gamma  # per unit d: h in V
    h_sat = a / (b + g)
    u1 = np.log((a / (g - b)) / (a / (g - b) - h_sat)) / (g - b)
    h_top = h_sat * (1 - np.exp(-(b + g) * (p.voltage_max - p.bw_play - u1)))
    tau = np.asarray(p.creep_time_constants)
    creep = 1 + np.sum(p.creep_per_decade * (1 - np.exp(-p.stroke_reference_time / tau)))
    d = p.stroke_at_max_voltage / ((p.voltage_max - p.voltage_min - (h_top + h_sat)) * creep)
    # 1e-4: the neglected exp(-(beta + gamma) 130 V) tails of the exercise cycle and the Heun
    # sub-step error are both below 1e-5 (measured difference 7e-6)
    assert v["bouc_wen_d"] == pytest.approx(d, rel=1e-4)


def _cells(page: str) -> list[list[str]]:
    rows = re.findall(r"<tr>(.*?)</tr>", page, flags=re.S)
    return [[html.unescape(c) for c in re.findall(r"<td[^>]*>(.*?)</td>", r, flags=re.S)]
            for r in rows]


def test_page_numbers_come_from_results_json(quick_run):
    res, doc = quick_run
    page = res.report.read_text()
    cells = _cells(page)
    for sec in doc["sections"]:
        part = page.split(f"id='sec-{sec['key']}'>", 1)[1].split("</section>", 1)[0]
        sec_cells = _cells(part)
        for row in sec["comparisons"]:
            match = [c for c in sec_cells if c and c[0] == row["quantity"]]
            assert match, row["quantity"]
            c = match[0]
            assert c[1] == format_number(row["ours"], row["display_scale"])
            assert c[2] == format_number(row["thesis"], row["display_scale"])
        for note in sec["notes"]:
            assert html.escape(note, quote=True) in page
    # and the page holds no number that results.json cannot account for: every number in a
    # table cell is one of the formatted values of the document
    allowed = set()

    def collect(obj):
        if isinstance(obj, dict):
            for k, val in obj.items():
                collect(val)
                if k in ("ours", "thesis") and "display_scale" in obj:
                    allowed.add(format_number(val, obj["display_scale"]))
                if k == "difference_percent":
                    allowed.add(format_number(val, 1.0, 3))  # the renderer's 3 digits
        elif isinstance(obj, list):
            for val in obj:
                collect(val)
        elif isinstance(obj, int | float) and not isinstance(obj, bool):
            allowed.add(format_number(obj))

    collect(doc)
    for t in (t for s in doc["sections"] for t in s["tables"]):
        for row in t["rows"]:
            for val, sc in zip(row, t.get("scales") or [1.0] * len(row), strict=True):
                allowed.add(format_number(val, sc))
    for c in cells:
        for text in c[1:]:
            if re.fullmatch(r"-?[\d.]+(e[+-]?\d+)?( %)?", text):
                assert text.removesuffix(" %") in allowed, text


@pytest.mark.slow
def test_same_seed_same_results_json(quick_run, tmp_path):
    res, _ = quick_run
    again = reproduce(tmp_path, seed=0, quick=True)
    assert again.results_file.read_bytes() == res.results_file.read_bytes()


def test_two_processes_compute_the_same_report(quick_run, tmp_path):
    # jobs=2 (the command's default on Linux): the design, FEM, hysteresis and ranking steps
    # in a forked child, their figures drawn here from its pickles, beside a forked figure
    # process; the same numbers and the same figures as one process doing all in order. In a
    # fresh process: this one has run the GA's OpenMP loops (quick_run), after which a forked
    # child may not (can_fork() is then False and reproduce computes in one process)
    import subprocess
    import sys

    if not sys.platform.startswith("linux"):
        pytest.skip("forked children on Linux only")
    res, _ = quick_run
    code = ("import sys; from piezostage.experiments import reproduce; "
            "from piezostage.experiments._beside import can_fork; assert can_fork(); "
            "reproduce(sys.argv[1], seed=0, quick=True, jobs=2, workers=1)")
    subprocess.run([sys.executable, "-c", code, str(tmp_path)], check=True)
    assert (tmp_path / "results.json").read_bytes() == res.results_file.read_bytes()
    names = sorted(p.name for p in res.figure_dir.glob("*.png"))
    assert names and sorted(p.name for p in (tmp_path / "figures").glob("*.png")) == names
    for name in names:
        assert (tmp_path / "figures" / name).read_bytes() == \
            (res.figure_dir / name).read_bytes(), name


@pytest.mark.slow
def test_reused_results_are_the_computed_ones(quick_run, tmp_path, monkeypatch):
    # --reuse: the first run fills the cache, the second reads every result and figure back;
    # both must be the computed report, byte for byte (results.json) and figure for figure
    res, _ = quick_run
    monkeypatch.setenv("PIEZOSTAGE_CACHE_DIR", str(tmp_path / "cache"))
    first = reproduce(tmp_path / "a", seed=0, quick=True, reuse=True)
    assert any((tmp_path / "cache" / "reproduce").rglob("*.pickle"))
    second = reproduce(tmp_path / "b", seed=0, quick=True, reuse=True)
    for run in (first, second):
        assert run.results_file.read_bytes() == res.results_file.read_bytes()
    for png in sorted(first.figure_dir.glob("*.png")):
        assert (second.figure_dir / png.name).read_bytes() == png.read_bytes(), png.name


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.mark.browser
def test_report_in_headless_chromium(quick_run):
    if os.environ.get("PIEZOSTAGE_SKIP_BROWSER") == "1":
        pytest.skip("PIEZOSTAGE_SKIP_BROWSER=1")
    exe = _chromium()
    assert exe, "Debian's chromium is needed: `make test` installs it (apt-get install chromium)"
    from playwright.sync_api import sync_playwright

    res, doc = quick_run
    errors = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, args=[
            "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync"])
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("request", lambda r: errors.append(f"network request {r.url}")
                    if not r.url.startswith(("file:", "data:")) else None)
            page.goto(res.report.resolve().as_uri())
            page.wait_for_load_state("load")
            for sec in doc["sections"]:
                loc = page.locator(f"section#sec-{sec['key']}")
                assert loc.count() == 1, sec["key"]
                assert sec["title"] in loc.locator("h2").inner_text()
                for fig in sec["figures"]:
                    img = loc.locator(f"figure[data-name='{fig['name']}'] img")
                    assert img.count() == 1
                    ok = img.evaluate("i => i.complete && i.naturalWidth > 100")
                    assert ok, fig["name"]
            shot = Path(res.report).with_name("screenshot.png")
            page.screenshot(path=str(shot), full_page=True)
            # a 375 px phone screen: the page never scrolls sideways; wide tables scroll in
            # their own container and figures shrink to the width
            page.set_viewport_size({"width": 375, "height": 800})
            widths = page.evaluate("""() => ({
                page: document.documentElement.scrollWidth,
                view: document.documentElement.clientWidth,
                loose: [...document.querySelectorAll('table, figure img')]
                    .filter(e => !e.closest('.scroll') && e.tagName === 'TABLE').length,
                over: [...document.querySelectorAll('.scroll, figure, p, h2, ul')]
                    .filter(e => e.getBoundingClientRect().right > 375 + 0.5).length,
                wide: [...document.querySelectorAll('.scroll')]
                    .filter(e => e.scrollWidth > e.clientWidth).length})""")
            assert widths["view"] == 375
            assert widths["page"] <= 375, widths
            assert widths["loose"] == 0 and widths["over"] == 0, widths
            # the check is not vacuous: some tables are wider than the phone and scroll
            assert widths["wide"] > 0, widths
        finally:
            browser.close()
    assert errors == []
    assert shot.stat().st_size > 20_000


def test_fits_table_in_hz_and_table_3_5_errors(quick_run):
    _, doc = quick_run
    ident = _section(doc, "identification")
    fits = ident["tables"][0]
    assert "Hz" in fits["caption"]
    # the table's natural frequencies are the fits' |p| (rad/s in values) over 2 pi
    for row, fit in zip(fits["rows"], ident["values"]["fits"], strict=True):
        shown = [float(x) for x in row[2].split(", ")]
        np.testing.assert_allclose(shown, np.asarray(fit["natural_frequencies"]) / (2 * np.pi),
                                   atol=0.051)  # shown to 0.1 Hz
    ver = _section(doc, "design_verification")
    t35 = ver["tables"][0]
    assert t35["columns"][:3] == ["source", "ratio", "error [%]"]
    v = ver["values"]
    errs = {r[0]: r[2] for r in t35["rows"]}
    assert errs["FEM"] == pytest.approx(100 * (v["fem_ratio"] / v["stage_ratio"] - 1), rel=1e-12)
    assert errs["analytic (PRBM)"] == pytest.approx(
        100 * (v["analytic_ratio"] / v["stage_ratio"] - 1), rel=1e-12)


def test_sine_table_has_no_settling_time(quick_run):
    _, doc = quick_run
    tables = {t["caption"].split(":")[0]: t for t in _section(doc, "tracking")["tables"]}
    assert not any("settling" in c for c in tables["Table 3.4"]["columns"])
    assert "settling time [s]" in tables["Table 3.3"]["columns"]


def test_report_figures_text_inside_and_clear(quick_run):
    from piezostage.plotting._layout import text_layout_problems

    # every figure of the report as rendered (its margin layout fitted and kept): each text
    # inside the figure, clear of the other axes' text and frames
    res, _ = quick_run
    figures = [fig for sec in res.sections for _, _, fig in sec.figures]
    assert len(figures) >= 15
    problems = [p for fig in figures for p in text_layout_problems(fig, dpi=120)]
    assert not problems, problems
