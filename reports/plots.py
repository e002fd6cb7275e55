"""Report plots (PNG, Agg, headless) drawn from a statistics dict (`reports.stats`).

    spacing_hist.png      histogram of spacings in units of Xr, with the multiple (≤ 0.5 Xr),
                          single (0.5–1.5 Xr) and miss (> 1.5 Xr) bands shaded
    discharge.png         cumulative seeds crossing the sensor against time, with the ideal
                          one-seed-per-cell line
    cell_fill.png         share of cells carrying 0, 1, 2, ≥ 3 seeds
    flow.png              seed flow [seeds/s] per time window, with its mean and CV

matplotlib is imported inside the functions and used through `Figure` + `FigureCanvasAgg`
(no pyplot state), so plotting is safe in worker processes and never needs a display.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = [
    "plot_spacing_histogram",
    "spacing_counts",
    "HIST_TOP",
    "plot_discharge",
    "plot_cell_fill",
    "plot_flow",
    "write_plots",
    "new_figure",
    "save_figure",
    "PLOT_FILES",
]

PLOT_FILES = {
    "spacing_hist": "spacing_hist.png",
    "discharge": "discharge.png",
    "cell_fill": "cell_fill.png",
    "flow": "flow.png",
}
BAND_COLORS = {"multiple": "#d62728", "single": "#2ca02c", "miss": "#ff7f0e"}


def new_figure(width_in: float = 6.4, height_in: float = 3.6, dpi: int = 100):
    """A pyplot-free matplotlib Figure with an Agg canvas attached."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path) -> Path:
    """Save a figure as PNG and return the path."""
    path = Path(path)
    fig.savefig(path, format="png")
    return path


def _no_data(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, wrap=True)
    ax.set_xticks([])
    ax.set_yticks([])


#: the spacing histograms' last bin [Xr]: longer spacings are drawn in it (one 10 Xr gap would
#: otherwise squeeze every other bar to a line)
HIST_TOP = 5.0


def spacing_counts(ratio, bin_width: float, top: float) -> tuple[np.ndarray, np.ndarray]:
    """Bins of the spacing histograms: (edges (K + 1,) [Xr], counts (K,)) over [0, top], each bin
    closed on the right as the classes are (`stats.classify_spacings`, with its BOUNDARY_TOL): a
    spacing of exactly 0.5 Xr is a multiple and sits left of the 0.5 line, 1.5 Xr a single.
    Spacings above `top` are counted in the last bin. ratio: (N,) spacings [Xr]."""
    from reports.stats import BOUNDARY_TOL

    k = int(round(top / bin_width))
    edges = np.arange(k + 1) * bin_width
    r = np.minimum(np.asarray(ratio, dtype=np.float64), top)
    idx = np.searchsorted(edges * (1.0 + BOUNDARY_TOL), r, side="left") - 1
    counts = np.bincount(np.clip(idx, 0, k - 1), minlength=k)
    return edges, counts


def plot_spacing_histogram(stats: dict, path, *, bin_width: float = 0.1) -> Path:
    """Spacing histogram in units of Xr with the 0.5 / 1.5 Xr class boundaries.

    Args:
        stats: `compute_stats` dict (uses spacings [m], xr_m and the indices).
        path: output PNG; bin_width: bin width [Xr].
    """
    fig = new_figure()
    ax = fig.add_subplot(1, 1, 1)
    xr = stats.get("xr_m")
    spacings = np.asarray(stats.get("spacings") or [], dtype=np.float64)
    if spacings.size == 0 or not xr:
        _no_data(ax, stats.get("status", "no spacings"))
    else:
        r = spacings / xr
        top = min(HIST_TOP, max(3.5, float(np.ceil(r.max() / 0.5) * 0.5)))
        edges, counts = spacing_counts(r, bin_width, top)
        ax.axvspan(0.0, 0.5, color=BAND_COLORS["multiple"], alpha=0.12, lw=0)
        ax.axvspan(0.5, 1.5, color=BAND_COLORS["single"], alpha=0.12, lw=0)
        ax.axvspan(1.5, top, color=BAND_COLORS["miss"], alpha=0.12, lw=0)
        ax.bar(edges[:-1], counts, width=bin_width, align="edge", color="#1f77b4",
               edgecolor="white", linewidth=0.5)
        for b in (0.5, 1.5):
            ax.axvline(b, color="black", lw=1.0, ls="--")
        ymax = ax.get_ylim()[1] * 1.25  # head room for the labels
        ax.set_ylim(0.0, ymax)
        fmt = lambda v: "—" if v is None else f"{v:.1f} %"  # noqa: E731
        for x, label, key in (
            (0.25, "multiples", "multiples_index"),
            (1.0, "singles", "quality_of_feed_index"),
            (min(2.5, (1.5 + top) / 2), "misses", "miss_index"),
        ):
            ax.text(x, ymax * 0.95, f"{label}\n{fmt(stats.get(key))}", ha="center", va="top",
                    fontsize=8)
        ax.set_xlim(0.0, top)
        over = int(np.sum(r > top))
        ax.set_xlabel(f"spacing / Xr  (Xr = {xr * 100:.2f} cm)"
                      + (f"; {over} above {top:g} Xr in the last bin" if over else ""))
        ax.set_ylabel("spacings")
    ax.set_title("Seed spacing")
    fig.tight_layout()
    return save_figure(fig, path)


def plot_discharge(stats: dict, path) -> Path:
    """Cumulative seeds crossing the sensor against time [s], with the ideal line (one seed
    per cell period from the first arrival)."""
    fig = new_figure()
    ax = fig.add_subplot(1, 1, 1)
    t = np.asarray(stats.get("event_times") or [], dtype=np.float64)
    if t.size == 0:
        _no_data(ax, "no seeds crossed the sensor")
    else:
        ax.step(t, np.arange(1, t.size + 1), where="post", label="simulated")
        period = stats.get("cell_period_s")
        if period:
            tt = np.array([t[0], t[-1]])
            ax.plot(tt, 1 + (tt - t[0]) / period, "k--", lw=1, label="one seed per cell")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("seeds crossed")
        ax.legend(loc="upper left", fontsize=8)
    ax.set_title("Discharge")
    fig.tight_layout()
    return save_figure(fig, path)


def plot_cell_fill(stats: dict, path) -> Path:
    """Bars of the share of cells carrying 0, 1, 2, ≥ 3 seeds [%]."""
    fig = new_figure(5.0, 3.6)
    ax = fig.add_subplot(1, 1, 1)
    cells = stats.get("cells") or {}
    pct = cells.get("percent") or {}
    keys = ["0", "1", "2", "3+"]
    if not cells.get("n_windows"):
        _no_data(ax, "no cell windows")
    else:
        vals = [pct.get(k) or 0.0 for k in keys]
        colors = [BAND_COLORS["miss"], BAND_COLORS["single"], BAND_COLORS["multiple"], "#8c0000"]
        bars = ax.bar(["0", "1", "2", "≥3"], vals, color=colors)
        for b, v, k in zip(bars, vals, keys):
            ax.text(b.get_x() + b.get_width() / 2, v, f"{v:.1f} %\n({cells['counts'][k]})",
                    ha="center", va="bottom", fontsize=8)
        ax.set_ylim(0, max(vals) * 1.25 + 1)
        ax.set_xlabel("seeds per cell")
        ax.set_ylabel("cells [%]")
    ax.set_title(f"Cell fill ({cells.get('n_windows', 0)} cells)")
    fig.tight_layout()
    return save_figure(fig, path)


def plot_flow(stats: dict, path) -> Path:
    """Seed flow [seeds/s] per window against the window start time [s]."""
    fig = new_figure()
    ax = fig.add_subplot(1, 1, 1)
    flow = stats.get("flow") or {}
    t = np.asarray(flow.get("t") or [], dtype=np.float64)
    rate = np.asarray(flow.get("rate") or [], dtype=np.float64)
    if t.size == 0:
        _no_data(ax, "fewer than one whole flow window")
    else:
        w = flow["window_s"]
        ax.bar(t, rate, width=w, align="edge", color="#1f77b4", edgecolor="white")
        if flow.get("mean_rate") is not None:
            ax.axhline(flow["mean_rate"], color="k", ls="--", lw=1,
                       label=f"mean {flow['mean_rate']:.1f} seeds/s")
            ax.legend(loc="lower right", fontsize=8)
        cv = flow.get("cv")
        ax.set_title(f"Seed flow (window {w:.3g} s, CV "
                     + ("—" if cv is None else f"{cv:.1f} %") + ")")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("seeds/s")
    if t.size == 0:
        ax.set_title("Seed flow")
    fig.tight_layout()
    return save_figure(fig, path)


def write_plots(stats: dict, out_dir) -> dict[str, Path]:
    """All report plots into `out_dir`; returns {name: path} (names as in PLOT_FILES)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    funcs = {
        "spacing_hist": plot_spacing_histogram,
        "discharge": plot_discharge,
        "cell_fill": plot_cell_fill,
        "flow": plot_flow,
    }
    return {name: funcs[name](stats, out_dir / fname) for name, fname in PLOT_FILES.items()}
