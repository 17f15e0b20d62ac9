"""Look at a report as a reader would: report.html in headless Chromium, report.pdf as PNG pages.

- :func:`browser_layout` copies ``report.html`` beside itself with a small probe script, loads it
  in headless Chromium (Debian package ``chromium``) at a given window width and returns what the
  probe measured: page width and scroll width, every image (loaded or not), every table's right
  edge, the lines each file name takes, each interactive figure (drawn or not), script errors.
- :func:`pdf_pages` renders the PDF with pdftoppm (poppler-utils) and returns, per page, the
  share of the body height that holds ink and where the ink ends, with the page's text lines
  (pdftotext).
"""

from __future__ import annotations

import html
import json
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run",
                  "--hide-scrollbars", "--virtual-time-budget=20000")

_HEAD_PROBE = """<script>window.__errors = [];
window.addEventListener("error", function (e) { window.__errors.push(String(e.message)); });
</script>"""

_PROBE = """<script>
window.addEventListener("load", function () { setTimeout(function () {
  var doc = document.documentElement, body = document.body.getBoundingClientRect();
  var res = {viewport: doc.clientWidth, scrollWidth: doc.scrollWidth, bodyRight: body.right,
             errors: window.__errors};
  res.images = Array.from(document.images).map(function (i) {
    return {src: i.getAttribute("src"), ok: i.complete && i.naturalWidth > 0,
            right: i.getBoundingClientRect().right}; });
  res.tables = Array.from(document.querySelectorAll("table")).map(function (t) {
    return {right: t.getBoundingClientRect().right, overflow: t.scrollWidth - t.clientWidth}; });
  res.filenames = Array.from(document.querySelectorAll("td.filename")).map(function (td) {
    var r = document.createRange(); r.selectNodeContents(td);
    var tops = new Set(Array.from(r.getClientRects()).map(function (x) { return Math.round(x.top); }));
    return {name: td.textContent, lines: tops.size}; });
  res.plots = Array.from(document.querySelectorAll(".iv")).map(function (d) {
    return {id: d.id, drawn: d.classList.contains("js-plotly-plot") &&
            d.querySelector("svg.main-svg") !== null, height: d.getBoundingClientRect().height}; });
  var pre = document.createElement("pre"); pre.id = "probe-result";
  pre.textContent = JSON.stringify(res); document.body.appendChild(pre);
}, 1000); });
</script>"""


def chromium() -> str | None:
    """The Chromium executable, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def browser_layout(folder: Path, width_px: int, timeout_s: float = 120.0) -> dict:
    """What the probe measured in ``folder/report.html`` at ``width_px`` (see module doc)."""
    exe = chromium()
    assert exe is not None, "chromium is not installed"
    page = (folder / "report.html").read_text(encoding="utf-8")
    page = page.replace("</head>", _HEAD_PROBE + "</head>", 1)
    head, end, tail = page.rpartition("</body>")
    page = head + _PROBE + end + tail
    probe = folder / "report-probe.html"
    probe.write_text(page, encoding="utf-8")
    with tempfile.TemporaryDirectory(prefix="edtest-chromium-") as profile:
        out = subprocess.run(
            [exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--window-size={width_px},1200",
             "--dump-dom", probe.resolve().as_uri()],
            capture_output=True, text=True, timeout=timeout_s, check=False)
    probe.unlink()
    m = re.search(r'<pre id="probe-result">(.*?)</pre>', out.stdout, flags=re.S)
    assert m, f"the probe did not report (chromium exit {out.returncode}): {out.stderr[-2000:]}"
    return json.loads(html.unescape(m.group(1)))


@dataclass(frozen=True)
class PdfPage:
    """One rendered page: ink share of the body, where the ink ends (0 top … 1 bottom of the
    body), and the text lines of the body (without running header and footer)."""

    number: int
    ink_share: float
    ink_end: float
    lines: list[str]


#: The body of an A4 page between the running header and footer (fractions of the height):
#: the @page margins are 18 mm top and 20 mm bottom of 297 mm.
BODY = (18.0 / 297.0, 1.0 - 20.0 / 297.0)


def pdf_pages(pdf: Path, dpi: int = 30) -> list[PdfPage]:
    """Every page of ``pdf`` rendered (pdftoppm, greyscale) and its text (pdftotext)."""
    from PIL import Image

    with tempfile.TemporaryDirectory(prefix="edtest-pdftoppm-") as tmp:
        subprocess.run(["pdftoppm", "-r", str(dpi), "-gray", "-png", str(pdf), f"{tmp}/p"],
                       check=True, capture_output=True)
        images = sorted(Path(tmp).glob("p-*.png"))
        arrays = [np.asarray(Image.open(p).convert("L"), dtype=np.uint8) for p in images]
    text = subprocess.run(["pdftotext", "-layout", str(pdf), "-"], check=True,
                          capture_output=True, text=True).stdout.split("\f")
    out = []
    for k, a in enumerate(arrays):
        h = a.shape[0]
        top, bottom = int(BODY[0] * h), int(BODY[1] * h)
        rows = (a[top:bottom] < 200).any(axis=1)
        ink = np.flatnonzero(rows)
        lines = [ln for ln in text[k].splitlines() if ln.strip()][1:-1]  # header, footer
        out.append(PdfPage(k + 1, float(rows.mean()),
                           float((ink[-1] + 1) / rows.size) if ink.size else 0.0, lines))
    return out
