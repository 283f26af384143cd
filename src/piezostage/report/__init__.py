"""The reproduction report: every result of the thesis pipeline as one HTML page.

The page is self-contained (figures embedded) and comes with ``results.json``; it is rendered
from ``results.json`` alone.
"""

from ._html import format_number, render_html

__all__ = ["format_number", "render_html"]
