"""The figures' SVG: dense data as embedded images at RASTER_DPI, everything else vector."""

from __future__ import annotations

import base64
import io
import re
from pathlib import Path

import numpy as np
from PIL import Image

from edtest.report import plotstyle as ps


def test_dense_artists_become_images_at_the_raster_resolution(tmp_path: Path) -> None:
    with ps.style():
        fig, axes = ps.new_figure(6.0, 1, 2)
        a, b = axes[0]
        x = np.linspace(0.0, 1.0, ps.RASTER_POINTS + 1)
        dense = a.plot(x, np.sin(40 * x), label="dense")[0]
        sparse = a.plot([0.0, 1.0], [0.0, 1.0], label="sparse")[0]
        limit = a.axhline(0.5, ls="--")
        band = a.fill_between(x, -1.0, np.sin(x))
        few = b.scatter([0.0, 1.0], [0.0, 1.0])
        many = b.scatter(np.arange(ps.RASTER_MARKERS + 1.0), np.zeros(ps.RASTER_MARKERS + 1))
        ps.legend_above(a, ncols=2)
        path = ps.save_svg(fig, tmp_path / "f.svg")
    assert [art.get_rasterized() for art in (dense, band, many)] == [True, True, True]
    assert [art.get_rasterized() for art in (sparse, limit, few)] == [False, False, False]
    svg = path.read_text(encoding="utf-8")
    assert "<text" in svg  # text stays text (svg.fonttype none)
    images = re.findall(r'<image xlink:href="data:image/png;base64,\s*([^"]+)"[^>]*'
                        r'width="([\d.]+)"', svg)
    assert images  # one per axes with dense data (consecutive rasterized artists merge)
    for data, width_pt in images:
        png = Image.open(io.BytesIO(base64.b64decode(data)))
        assert abs(png.width / (float(width_pt) / 72.0) - ps.RASTER_DPI) < 2.0
