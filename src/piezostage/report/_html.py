"""Render the reproduction report: a self-contained HTML page built from ``results.json`` alone.

The renderer takes the results document (as written to ``results.json``) and the figure files;
every number on the page comes from that document (the renderer only formats, never computes).
Figures are embedded as base64 PNG so the page opens from disk with no network.
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Mapping
from typing import Any

__all__ = ["format_number", "render_html"]

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1100px;margin:2em auto;
padding:0 1em;color:#1d2329;line-height:1.45}
h1{font-size:1.7em;margin-bottom:.2em} h2{border-bottom:2px solid #d0d7de;padding-bottom:.2em;margin-top:2em}
.banner{background:#fff8c5;border:1px solid #d4a72c;padding:.6em 1em;border-radius:6px}
table{border-collapse:collapse;margin:.8em 0;font-size:.93em}
th,td{border:1px solid #d0d7de;padding:.3em .6em;text-align:left;vertical-align:top}
th{background:#f6f8fa} td.num{text-align:right;font-variant-numeric:tabular-nums}
figure{margin:1em 0} figure img{max-width:100%;height:auto;border:1px solid #eaeef2}
.scroll{overflow-x:auto;max-width:100%;-webkit-overflow-scrolling:touch}
@media (max-width:600px){body{margin:1em auto} nav ol{columns:1}}
figcaption{font-size:.9em;color:#57606a} .ref{color:#57606a;font-size:.9em}
nav ol{columns:2} .notes li{margin:.2em 0}
"""


def format_number(value: Any, scale: float = 1.0, digits: int = 4) -> str:
    """Format a results value for display: ``value * scale`` to ``digits`` significant digits.

    Parameters
    ----------
    value : float, int, bool, None or any
        The value (SI); None, NaN and inf show as ``-``, booleans as yes/no, an int unscaled
        as itself, anything else as ``str``.
    scale : float, optional
        Factor from the SI unit to the displayed one (1e6 for um).
    digits : int, optional
        Significant digits.

    Returns
    -------
    str
        The text.

    Examples
    --------
    >>> from piezostage.report import format_number
    >>> format_number(153.48e-6, 1e6), format_number(None), format_number(True), format_number(7)
    ('153.5', '-', 'yes', '7')
    """
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int) and scale == 1.0:
        return str(value)
    if isinstance(value, int | float):
        v = float(value) * scale
        if not math.isfinite(v):
            return "-"
        if v == 0:
            return "0"
        return f"{v:.{digits}g}"
    return str(value)


def _esc(s: Any) -> str:
    return html.escape(str(s), quote=True)


def _comparisons(rows: list[Mapping[str, Any]]) -> str:
    # each table in its own horizontal scroller: wide tables never widen a narrow page
    out = ["<div class='scroll'><table class='comparison'><thead><tr><th>quantity</th><th>piezostage</th>"
           "<th>thesis</th><th>unit</th><th>difference</th><th>why</th></tr></thead><tbody>"]
    for r in rows:
        scale = float(r.get("display_scale", 1.0))
        diff = r.get("difference_percent")
        out.append(
            "<tr>"
            f"<td>{_esc(r['quantity'])}</td>"
            f"<td class='num'>{_esc(format_number(r.get('ours'), scale))}</td>"
            f"<td class='num'>{_esc(format_number(r.get('thesis'), scale))}</td>"
            f"<td>{_esc(r.get('display_unit', r.get('unit', '')))}</td>"
            f"<td class='num'>{_esc(format_number(diff, 1.0, 3) + ' %' if diff is not None else '-')}</td>"
            f"<td>{_esc(r.get('note', ''))}</td>"
            "</tr>")
    out.append("</tbody></table></div>")
    return "".join(out)


def _table(t: Mapping[str, Any]) -> str:
    scales = t.get("scales") or [1.0] * len(t["columns"])
    out = [f"<div class='scroll'><table class='data'><caption>{_esc(t.get('caption', ''))}</caption><thead><tr>"]
    out += [f"<th>{_esc(c)}</th>" for c in t["columns"]]
    out.append("</tr></thead><tbody>")
    for row in t["rows"]:
        out.append("<tr>")
        for v, sc in zip(row, scales, strict=True):
            cls = " class='num'" if isinstance(v, int | float) and not isinstance(v, bool) else ""
            out.append(f"<td{cls}>{_esc(format_number(v, float(sc)))}</td>")
        out.append("</tr>")
    out.append("</tbody></table></div>")
    return "".join(out)


def render_html(results: Mapping[str, Any], figures: Mapping[str, bytes]) -> str:
    """Render the report page.

    Parameters
    ----------
    results : mapping
        The results document (``results.json``): ``meta`` and a list of ``sections``, each with
        ``key``, ``title``, ``thesis_ref``, ``summary``, ``comparisons``, ``tables``, ``notes``
        and ``figures`` (``name``, ``caption``).
    figures : mapping
        PNG bytes of each figure by name.

    Returns
    -------
    str
        The self-contained HTML page (figures embedded as data URIs).
    """
    meta = results["meta"]
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        "<meta name='viewport' content='width=device-width, initial-scale=1'>",
        f"<title>{_esc(meta['title'])}</title><style>{_CSS}</style></head><body>",
        f"<h1>{_esc(meta['title'])}</h1>",
        f"<p class='ref'>piezostage {_esc(meta['version'])}, seed {_esc(meta['seed'])}, "
        f"{'quick run' if meta['quick'] else 'full run'}</p>",
        f"<p class='banner' id='provenance'>{_esc(meta['provenance'])}</p>",
        "<nav><ol>",
    ]
    for sec in results["sections"]:
        parts.append(f"<li><a href='#sec-{_esc(sec['key'])}'>{_esc(sec['title'])}</a></li>")
    parts.append("</ol></nav>")
    for sec in results["sections"]:
        parts.append(f"<section class='report-section' id='sec-{_esc(sec['key'])}'>")
        parts.append(f"<h2>{_esc(sec['title'])} <span class='ref'>({_esc(sec['thesis_ref'])})"
                     "</span></h2>")
        if sec.get("summary"):
            parts.append(f"<p>{_esc(sec['summary'])}</p>")
        if sec.get("comparisons"):
            parts.append(_comparisons(sec["comparisons"]))
        for t in sec.get("tables", []):
            parts.append(_table(t))
        if sec.get("notes"):
            parts.append("<ul class='notes'>" + "".join(f"<li>{_esc(n)}</li>" for n in sec["notes"])
                         + "</ul>")
        for fig in sec.get("figures", []):
            png = figures[fig["name"]]
            data = base64.b64encode(png).decode("ascii")
            svg = (f" (also <a href='figures/{_esc(fig['name'])}.svg'>SVG</a>)"
                   if "svg" in meta.get("figure_formats", ("png", "svg")) else "")
            parts.append(
                f"<figure class='report-figure' data-name='{_esc(fig['name'])}'>"
                f"<img alt='{_esc(fig['caption'])}' src='data:image/png;base64,{data}'>"
                f"<figcaption>{_esc(fig['caption'])}{svg}</figcaption></figure>")
        parts.append("</section>")
    parts.append("</body></html>")
    return "\n".join(parts)
