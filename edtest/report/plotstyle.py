"""One plot style for every report figure: print-readable at A4 width, SVG, no global state.

Figures are built with :class:`matplotlib.figure.Figure` (the object API, Agg/SVG canvases, no
pyplot state), sized 17 cm wide = the report's text width, fonts >= 8 pt at that size, lines
>= 0.8 pt. Text stays SVG text in DejaVu Sans (``svg.fonttype = none``): WeasyPrint draws the
ten figures of a depletion run into the PDF in half the time it takes for text as glyph paths,
and the SVGs are a fifth smaller. Free text (an EDS name with ``$``) goes through
:func:`edtest.report.formatting.mpl_text` so that it prints as written, not as mathtext.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np

matplotlib.use("Agg")

import matplotlib as mpl  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from edtest.constants import S_PER_H, S_PER_MIN  # noqa: E402
from edtest.fsutil import atomic_path  # noqa: E402

#: Text width of the report page, cm (A4 210 mm minus 2 x 16 mm margins is 178 mm).
FIG_WIDTH_CM = 17.0
CM_PER_IN = 2.54
FIG_WIDTH_IN = FIG_WIDTH_CM / CM_PER_IN

#: Colour-blind-safe palette (Okabe-Ito).
BLACK, BLUE, ORANGE, GREEN, VERMILION, SKY, PURPLE, YELLOW = (
    "#000000", "#0072B2", "#E69F00", "#009E73", "#D55E00", "#56B4E9", "#CC79A7", "#F0E442")
DEMAND_COLOR = "#444444"

#: Resolution of the rasterized data inside the SVGs, dpi: at the 17 cm figure width 1000 px, a
#: 0.8 pt line 1.7 px wide; 56 % of the pixels of 200 dpi to draw, encode, embed and
#: re-encode into the PDF (WeasyPrint), with no visible difference in print.
RASTER_DPI = 150

STYLE: dict[str, object] = {
    "font.family": "DejaVu Sans",
    "font.size": 9.0,
    "axes.titlesize": 9.0,
    "axes.labelsize": 9.0,
    "xtick.labelsize": 8.5,
    "ytick.labelsize": 8.5,
    "legend.fontsize": 8.0,
    "legend.framealpha": 0.9,
    "lines.linewidth": 1.0,
    "axes.linewidth": 0.8,
    "xtick.major.width": 0.8,
    "ytick.major.width": 0.8,
    "axes.grid": True,
    "grid.linewidth": 0.5,
    "grid.color": "#c8c8c8",
    "axes.prop_cycle": mpl.cycler(color=[BLUE, ORANGE, GREEN, VERMILION, SKY, PURPLE, BLACK]),
    "svg.fonttype": "none",
    "svg.hashsalt": "edtest-report",
    "figure.dpi": 100,
    "savefig.dpi": RASTER_DPI,
    "savefig.bbox": "standard",
    "figure.constrained_layout.use": True,
}


@contextmanager
def style() -> Iterator[None]:
    """The report's rc settings, for building and saving figures."""
    with mpl.rc_context(STYLE):
        yield


def new_figure(height_cm: float, nrows: int = 1, ncols: int = 1, **kwargs: object):
    """A full-width figure ``height_cm`` tall with a grid of axes: returns (fig, axes)."""
    fig = Figure(figsize=(FIG_WIDTH_IN, height_cm / CM_PER_IN))
    axes = fig.subplots(nrows, ncols, squeeze=False, **kwargs)
    return fig, axes


#: Traces with more points than this are drawn as an embedded :data:`RASTER_DPI` image inside
#: the SVG: axes, ticks and text stay vector (sharp at any zoom), the dense data cost a fraction to
#: write, to read and to draw into the PDF (WeasyPrint draws SVG paths point by point).
RASTER_POINTS = 400
#: Markers are one SVG element each (and costlier to draw than a path's points): more than this
#: many on one artist and it is rasterized too.
RASTER_MARKERS = 20


def rasterize_dense(fig: Figure) -> None:
    """Mark the dense data artists of ``fig`` for rasterization (see :data:`RASTER_POINTS`)."""
    from matplotlib.collections import Collection
    from matplotlib.lines import Line2D

    # The data artists live in the axes (a figure-wide findobj would also build every tick).
    artists = [a for ax in fig.axes for a in (*ax.lines, *ax.collections)]
    artists += [a for a in (*fig.lines, *fig.artists) if isinstance(a, (Line2D, Collection))]
    for artist in artists:
        n: int
        markers: int
        if isinstance(artist, Line2D):
            n = len(artist.get_xdata(orig=False))
            markers = n if artist.get_marker() not in (None, "None", "", " ") else 0
        else:
            markers = len(artist.get_offsets())
            vertices = 0
            for path in artist.get_paths():
                vertices += len(path.vertices)
            n = max(markers, vertices)
        if n > RASTER_POINTS or markers > RASTER_MARKERS:
            artist.set_rasterized(True)


def save_svg(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as SVG (no timestamp, stable ids; dense traces rasterized)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    rasterize_dense(fig)
    with atomic_path(path, durable=False) as tmp:  # figures are redrawn from the data
        fig.savefig(tmp, format="svg", metadata={"Date": None, "Creator": "edtest report"})
    if CHECK_LAYOUT:
        LAYOUT_PROBLEMS[path.name] = layout_problems(fig)
    # No fig.clear(): it clears every axes (builds their ticks anew) only to drop them. A figure
    # of the object API is in no registry, but it is a reference cycle (figure <-> canvas, axes):
    # the garbage collector frees it (RunPlots.all collects once after the run's figures).
    return path


@dataclass(frozen=True)
class FigureSpec:
    """A figure written to disk: file name (relative to the run folder), title, caption."""

    file: str
    title: str
    caption: str


@dataclass(frozen=True)
class TimeAxis:
    """How run time is shown: seconds, minutes or hours, whichever reads best."""

    scale_s: float
    unit: str

    def __call__(self, time_s):  # noqa: ANN001 - numpy arrays or floats
        return time_s / self.scale_s

    @property
    def label(self) -> str:
        return f"Run time ({self.unit})"


def time_axis(duration_s: float) -> TimeAxis:
    """Hours above 3 h, minutes above 20 min, else seconds."""
    if duration_s > 3 * S_PER_H:
        return TimeAxis(S_PER_H, "h")
    if duration_s > 20 * S_PER_MIN:
        return TimeAxis(S_PER_MIN, "min")
    return TimeAxis(1.0, "s")


def legend_above(ax: Any, ncols: int = 3, **kwargs: Any) -> Any:
    """The axes' legend in rows above it, outside the data area (never over a trace).

    An axes title becomes the legend's title (left-aligned, above the entries), so that the
    two never overlap.
    """
    title = ax.get_title(loc="left")
    if title:
        ax.set_title("", loc="left")
        kwargs.setdefault("title", title)
        kwargs.setdefault("title_fontsize", 9.0)
    legend = ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.01, 1.0, 0.0), ncols=ncols,
                       borderaxespad=0.0, frameon=False, fontsize=8.0, **kwargs)
    legend._legend_box.align = "left"  # the title flush left, as the axes titles are
    return legend


def pad_ylim(ax: Any, frac: float = 0.06, ref_span: float = 5.0) -> None:
    """Y limits that hold every finite point of the axes' data lines inside the visible x range.

    Horizontal reference lines (limits drawn with ``axhline``) are brought into view when that
    keeps the data at least 1/``ref_span`` of the axis height; otherwise their legend entry
    says where they are ("above" the axis), so a limit is never silently missing.
    """
    lo, hi = np.inf, -np.inf
    x0, x1 = sorted(ax.get_xlim())
    refs = []
    for line in ax.get_lines():
        xy = np.asarray(line.get_xydata(), dtype=float)
        if xy.size == 0:
            continue
        if line.get_transform() != ax.transData:  # axhline: x in axes units, y in data
            refs.append(line)
            continue
        sel = (xy[:, 0] >= x0) & (xy[:, 0] <= x1) & np.isfinite(xy[:, 1])
        if sel.any():
            lo, hi = min(lo, xy[sel, 1].min()), max(hi, xy[sel, 1].max())
    if not np.isfinite(lo):
        return
    span = hi - lo if hi > lo else max(abs(hi), 1.0)
    for line in refs:
        y = float(np.asarray(line.get_ydata(), dtype=float)[0])
        new_lo, new_hi = min(lo, y), max(hi, y)
        if new_hi - new_lo <= ref_span * span:
            lo, hi = new_lo, new_hi
        elif not line.get_label().startswith("_"):
            line.set_label(f"{line.get_label()} ({'above' if y > hi else 'below'})")
    span = hi - lo if hi > lo else max(abs(hi), 1.0)
    ax.set_ylim(lo - frac * span, hi + frac * span)


#: Set by the tests: :func:`save_svg` then records each figure's layout defects here.
CHECK_LAYOUT = False
LAYOUT_PROBLEMS: dict[str, list[str]] = {}


def layout_problems(fig: Figure) -> list[str]:
    """What a reader would see as a layout defect in ``fig`` (drawn with Agg):

    text outside the figure, a legend over plotted data, data of a line outside its axes' y
    limits within the visible x range, and labels of an axes covered by markers drawn above
    them.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import PathCollection
    from matplotlib.text import Text

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    page = fig.bbox
    out: list[str] = []

    def outside(bb: Any) -> bool:
        return bool(bb.x0 < page.x0 - 1 or bb.y0 < page.y0 - 1 or bb.x1 > page.x1 + 1
                    or bb.y1 > page.y1 + 1)

    ticks: set[int] = set()
    for ax in fig.axes:  # tick labels: only the drawn ones count (the axis' tight box)
        for axis in (ax.xaxis, ax.yaxis):
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                ticks.update((id(tick.label1), id(tick.label2)))
            bb = axis.get_tightbbox(renderer) if ax.get_visible() else None
            if bb is not None and outside(bb):
                out.append(f"tick labels of axes {fig.axes.index(ax)} outside the figure")
    for text in fig.findobj(Text):
        if id(text) in ticks or not text.get_visible() or not text.get_text().strip():
            continue
        if outside(text.get_window_extent(renderer)):
            out.append(f"text {text.get_text()!r} outside the figure")
    for k, ax in enumerate(fig.axes):
        if not ax.get_visible() or not ax.get_lines() and not ax.collections:
            continue
        y0, y1 = sorted(ax.get_ylim())
        x0, x1 = sorted(ax.get_xlim())
        legend = ax.get_legend()
        lbb = legend.get_window_extent(renderer) if legend is not None else None
        if legend is not None and lbb is not None:
            own = {id(t) for t in legend.get_texts()} | {id(legend.get_title())}
            for text in fig.findobj(Text):
                if id(text) in own or not text.get_visible() or not text.get_text().strip():
                    continue
                bb = text.get_window_extent(renderer)
                if bb.overlaps(lbb) and (id(text) not in ticks or ax.bbox.overlaps(bb)):
                    out.append(f"axes {k}: the legend overlaps the text {text.get_text()!r}")
        for line in ax.get_lines():
            xy = np.asarray(line.get_xydata(), dtype=float)
            if xy.size == 0 or line.get_transform() != ax.transData or not line.get_visible():
                continue
            sel = (xy[:, 0] >= x0) & (xy[:, 0] <= x1) & np.isfinite(xy[:, 1])
            span = (y1 - y0) * 1e-3
            if sel.any() and (xy[sel, 1].min() < y0 - span or xy[sel, 1].max() > y1 + span):
                out.append(f"axes {k}: line {line.get_label()!r} runs outside the y limits")
            if lbb is not None and sel.any():
                pts = ax.transData.transform(xy[sel])
                inside = ((pts[:, 0] > lbb.x0) & (pts[:, 0] < lbb.x1) & (pts[:, 1] > lbb.y0)
                          & (pts[:, 1] < lbb.y1))
                if inside.any():
                    out.append(f"axes {k}: the legend covers line {line.get_label()!r}")
        for text in ax.texts:
            if not text.get_visible() or not text.get_text().strip():
                continue
            bb = text.get_window_extent(renderer)
            for coll in ax.collections:
                if not isinstance(coll, PathCollection) or coll.get_zorder() <= text.get_zorder():
                    continue
                pts = coll.get_offset_transform().transform(coll.get_offsets())
                if ((pts[:, 0] > bb.x0) & (pts[:, 0] < bb.x1) & (pts[:, 1] > bb.y0)
                        & (pts[:, 1] < bb.y1)).any():
                    out.append(f"axes {k}: label {text.get_text()!r} covered by markers")
                    break
    return out
