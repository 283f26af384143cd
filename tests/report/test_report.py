"""The report: results.json against the pipeline's objects, the page against results.json,
determinism, and a real browser (headless Chromium) loading the page."""

import html
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from piezostage import signals
from piezostage.experiments import STEPS, reproduce
from piezostage.hysteresis import loop_width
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


def test_virtual_stage_numbers_match_an_independent_run(quick_run):
    _, doc = quick_run
    v = _section(doc, "virtual_stage")["values"]
    stage = VirtualStage()
    step = stage.simulate(signals.step(amplitude=150.0, step_time=0.1, duration=1.1).values,
                          seed=0)
    tri = stage.simulate(signals.triangle(duration=4.0, cycles=2).values, seed=1)
    last = tri.t >= 2.0
    # same seeds, same code path: equal to the last bit
    assert v["stroke"] == float(np.mean(step.y[-1000:]) - np.mean(step.y[:1000]))
    assert v["loop_width"] == loop_width(tri.u[last], tri.y[last])
    assert v["bouc_wen_d"] == stage.hysteresis.d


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
