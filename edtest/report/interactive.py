"""The interactive view of ``report.html``: zoomable figures of the measured data (Plotly).

Plotly writes self-contained figures: the figure data travel as JSON (numpy arrays as typed
binary), and plotly.js, inlined *once* into ``report.html``, draws them in the browser with
zoom, pan and hover read-outs, no server and no network. The PDF keeps the static matplotlib
figures: this part of the page is for the screen only (``@media print`` hides it, and the PDF is
rendered from the same template without it).

Why Plotly: it is well kept, writes one HTML file with everything inside (Bokeh needs its
resources beside the page or from a CDN for the same), its WebGL traces (``scattergl``) hold the
tens of thousands of points of a 15-hour run smoothly, and it reads numpy arrays directly.

The data are the reductions the static figures share: the per-cycle statistics, the whole-run
min/max envelope (at the resolution it was computed, six times finer than the static figures
draw it, so zooming in shows detail) and the zoom window at full rate.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from markupsafe import Markup

from edtest.constants import PCT_PER_UNIT
from edtest.report.decimate import minmax_envelope
from edtest.signals import (
    COL_DC_CURRENT_A,
    COL_DEMAND_SPEED_KMH,
    COL_DEMAND_TORQUE_NM,
    COL_INVERTER_TEMP_C,
    COL_MEAS_SPEED_KMH,
    COL_MEAS_TORQUE_NM,
    COL_SOC,
    COL_WINDING_TEMP_C,
)

if TYPE_CHECKING:
    from edtest.report.figures import RunPlots

#: Buckets of a zoom window (300 s at 10 ms is 30 000 samples: every sample).
WINDOW_BUCKETS = 20000

_WHOLE = ((COL_DEMAND_SPEED_KMH, "demand speed", "km/h", 1, "#444444"),
          (COL_MEAS_SPEED_KMH, "measured speed", "km/h", 1, "#0072B2"),
          (COL_DEMAND_TORQUE_NM, "demand torque", "N·m", 2, "#444444"),
          (COL_MEAS_TORQUE_NM, "measured torque", "N·m", 2, "#0072B2"),
          (COL_SOC, "SOC", "%", 3, "#0072B2"),
          (COL_DC_CURRENT_A, "DC current", "A", 4, "#009E73"),
          (COL_WINDING_TEMP_C, "winding temperature", "°C", 5, "#D55E00"),
          (COL_INVERTER_TEMP_C, "inverter temperature", "°C", 5, "#56B4E9"))
_ROW_TITLES = ("Vehicle speed (km/h)", "Motor torque (N·m)", "SOC (%)", "DC current (A)",
               "Temperature (°C)")


def plotly_js() -> Markup:
    """plotly.js (minified), to be inlined once into the page."""
    from plotly.offline import get_plotlyjs

    return Markup(get_plotlyjs().replace("</script", "<\\/script"))


def _f32(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float32)


def _layout(title: str, rows: int, height: int, **extra: Any) -> dict[str, Any]:
    layout: dict[str, Any] = {
        "title": {"text": title, "x": 0.0, "font": {"size": 14}}, "height": height,
        "margin": {"l": 70, "r": 20, "t": 60, "b": 50}, "hovermode": "x unified",
        "legend": {"orientation": "h", "y": 1.02, "yanchor": "bottom", "x": 0},
        "template": "plotly_white",
    }
    layout.update(extra)
    return layout


def whole_run(plots: RunPlots) -> Any:
    """Speed, torque, SOC, current and temperatures over the whole run, shared time axis."""
    from plotly.subplots import make_subplots

    rec = plots.record
    if rec.n_steps < 2:
        return None
    fig = make_subplots(rows=5, cols=1, shared_xaxes=True, vertical_spacing=0.03,
                        subplot_titles=_ROW_TITLES)
    scale = plots.ax.scale_s
    for c, name, unit, row, color in _WHOLE:
        i = plots.fine_idx[c]  # the envelope the static figures were coarsened from
        i = i[np.concatenate([[True], np.diff(i) > 0])]
        y = rec.data[i, c] * (PCT_PER_UNIT if c == COL_SOC else 1.0)
        fig.add_scattergl(x=_f32(plots.t[i] / scale), y=_f32(y), name=name, row=row, col=1,
                          line={"color": color, "width": 1}, hovertemplate=f"%{{y:.4g}} {unit}")
    fig.update_layout(**_layout("Whole run (zoom with the mouse; double-click to reset)", 5, 1100))
    fig.update_xaxes(title_text=plots.ax.label, row=5, col=1)
    return fig


def window(plots: RunPlots) -> Any:
    """The first zoom window at full rate: speed and torque, limited stretches shaded."""
    from plotly.subplots import make_subplots

    if not plots.windows:
        return None
    from edtest.report.cyclestats import limited_spans

    w = plots.windows[0]
    sl = plots.window_slice(w)
    t = plots.t[sl]
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.06,
                        subplot_titles=("Vehicle speed (km/h)", "Motor torque (N·m)"))
    for c, name, row, color in ((COL_DEMAND_SPEED_KMH, "demand speed", 1, "#444444"),
                                (COL_MEAS_SPEED_KMH, "measured speed", 1, "#0072B2"),
                                (COL_DEMAND_TORQUE_NM, "demand torque", 2, "#444444"),
                                (COL_MEAS_TORQUE_NM, "measured torque", 2, "#0072B2")):
        tt, y = minmax_envelope(t, plots.col(c, sl), WINDOW_BUCKETS)
        fig.add_scattergl(x=_f32(tt), y=_f32(y), name=name, row=row, col=1,
                          line={"color": color, "width": 1})
    for sp in limited_spans(plots.record, sl, t):
        fig.add_vrect(x0=sp.t0_s, x1=sp.t1_s, fillcolor=sp.color, opacity=0.25, line_width=0,
                      row="all", col=1)
    fig.update_layout(**_layout(f"Cycle {w.cycle_index + 1}, run time {w.t0_s:.0f}–{w.t1_s:.0f}"
                                " s, every sample (shaded: limited stretches)", 2, 650))
    fig.update_xaxes(title_text="Run time (s)", row=2, col=1)
    return fig


def per_cycle(plots: RunPlots) -> Any:
    """The per-cycle results with hover read-outs."""
    from plotly.subplots import make_subplots

    st = plots.stats
    if len(st) < 2:
        return None
    rows = (("consumption_kwh_per_100km", "Consumption, DC (kWh/100 km)"),
            ("regen_share_pct", "Regenerated share (%)"), ("soc_end_pct", "SOC at cycle end (%)"),
            ("speed_rms_kmh", "Speed error RMS (km/h)"),
            ("band_share_pct", "In tolerance band (%)"),
            ("peak_winding_c", "Peak winding temperature (°C)"))
    fig = make_subplots(rows=3, cols=2, shared_xaxes=True, subplot_titles=[r[1] for r in rows],
                        vertical_spacing=0.08)
    for k, (key, title) in enumerate(rows):
        fig.add_scatter(x=st.number.astype(float), y=np.asarray(getattr(st, key), float),
                        mode="lines+markers", name=title, row=k // 2 + 1, col=k % 2 + 1,
                        showlegend=False, hovertemplate="cycle %{x}: %{y:.4g}")
    fig.update_layout(**_layout("Per-cycle results", 3, 700, hovermode="closest"))
    fig.update_xaxes(title_text="Cycle number", row=3)
    return fig


def interactive_figures(plots: RunPlots) -> list[dict[str, Any]]:
    """The interactive figures: ``{"id", "title", "json"}`` each (``json`` safe in a script)."""
    out = []
    for key, title, maker in (("iv-cycles", "Per-cycle results", per_cycle),
                              ("iv-window", "Zoom window, every sample", window),
                              ("iv-run", "Whole run", whole_run)):
        fig = maker(plots)
        if fig is None:
            continue
        text = fig.to_json()  # numpy arrays as typed binary
        out.append({"id": key, "title": title,
                    "json": Markup(text.replace("</", "<\\/").replace("<!--", "<\\!--"))})
    return out
