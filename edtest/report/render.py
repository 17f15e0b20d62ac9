"""HTML from the jinja2 templates (autoescape on), and the PDF from the same HTML (WeasyPrint)."""

from __future__ import annotations

import base64
import logging
from pathlib import Path
from typing import Any

from jinja2 import Environment, PackageLoader, StrictUndefined
from markupsafe import Markup

from edtest.fsutil import atomic_path, atomic_write_text
from edtest.report.formatting import fmt_bytes, fmt_fixed, fmt_num, fmt_qty, fmt_unit

_ENV: Environment | None = None


def environment() -> Environment:
    """The report's jinja2 environment: package templates, autoescape, strict undefined."""
    global _ENV
    if _ENV is None:
        env = Environment(
            loader=PackageLoader("edtest.report", "templates"),
            autoescape=True,
            undefined=StrictUndefined,
            trim_blocks=True,
            lstrip_blocks=True,
        )
        env.filters.update(num=fmt_num, fixed=fmt_fixed, unit=fmt_unit, qty=fmt_qty,
                           size=fmt_bytes)
        _ENV = env
    return _ENV


def stylesheet() -> str:
    """The one stylesheet, inlined into every page so ``report.html`` stands alone."""
    return (Path(__file__).parent / "templates" / "report.css").read_text(encoding="utf-8")


def render_text(template: str, context: dict[str, Any]) -> str:
    """``template`` rendered with ``context`` (plus the stylesheet)."""
    # The stylesheet is our own file: inserted as is (escaping would break its quotes).
    return environment().get_template(template).render(css=Markup(stylesheet()), **context)


def render_html(template: str, context: dict[str, Any], path: Path) -> Path:
    """Render ``template`` with ``context`` (plus the stylesheet) to ``path`` (UTF-8)."""
    atomic_write_text(path, render_text(template, context))
    return path


def render_pdf(html_path: Path, pdf_path: Path, html_text: str | None = None) -> int:
    """Render ``html_path`` (or ``html_text``, the same template's print version, placed as if
    it were ``html_path``) to ``pdf_path`` with WeasyPrint; return the number of pages.

    Relative links (``figures/*.svg``) resolve against the HTML file's folder.
    """
    from weasyprint import HTML

    _quiet_weasyprint()
    if html_text is not None:
        document = HTML(string=html_text, base_url=str(html_path.parent) + "/").render()
    else:
        document = HTML(filename=str(html_path), base_url=str(html_path.parent)).render()
    with atomic_path(pdf_path) as tmp:
        document.write_pdf(str(tmp))
    return len(document.pages)


def _quiet_weasyprint() -> None:
    """WeasyPrint's and fontTools' per-glyph chatter off, unless a user set a level."""
    for name in ("weasyprint", "fontTools"):
        logger = logging.getLogger(name)
        if logger.level == logging.NOTSET:
            logger.setLevel(logging.ERROR)


#: A figure in the style of the report's matplotlib SVGs: a clipped path,
#: a text, an embedded semi-transparent PNG; for :func:`warm_up_pdf`.
_WARM_UP_SVG = (
    '<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" '
    'width="40pt" height="20pt" viewBox="0 0 40 20" stroke-linecap="butt">'
    '<defs><clipPath id="c"><rect width="40" height="20"/></clipPath></defs>'
    '<path d="M 0 0 L 40 20" clip-path="url(#c)" fill="none" stroke="#0072b2" '
    'stroke-width="0.8"/><image width="4" height="4" xlink:href="data:image/png;base64,'
    'iVBORw0KGgoAAAANSUhEUgAAAAIAAAACCAYAAABytg0kAAAAFElEQVR4nGNkKNrUwMDAwMDEAAUAGMQBqKtdPr8'
    'AAAAASUVORK5CYII="/><text x="20" y="15" font-size="8.5px" font-family="\'DejaVu Sans\'" '
    'text-anchor="middle">0.5</text></svg>')


def warm_up_pdf() -> None:
    """Import WeasyPrint and have it load the report's fonts, draw an SVG figure and write a
    PDF (a few lines in the report's style), so that :func:`render_pdf` starts at once.

    The run folder calls it while the data files are still being written: the PDF waits for
    their sizes and SHA-256 (its file table), and this part of its cost (the imports of the
    SVG, image and PDF code, the fonts; about half a second) then no longer follows them.
    """
    from weasyprint import HTML

    _quiet_weasyprint()
    figure = base64.b64encode(_WARM_UP_SVG.encode("utf-8")).decode("ascii")
    HTML(string=f"<html><head><style>{stylesheet()}</style></head><body><h1>edtest</h1><p>"
                "report <b>PASS</b> <span class=\"mono\">0123456789abcdef</span></p>"
                "<table><tr><th>a</th><td class=\"num\">1.5</td></tr></table>"
                f"<figure><img src=\"data:image/svg+xml;base64,{figure}\"></figure>"
                "</body></html>").write_pdf()
