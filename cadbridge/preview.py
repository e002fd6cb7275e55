"""PNG preview of a loaded drawing: layers coloured, a legend, equal aspect, axes in mm.

`write_png(drawing, path, *, dpi=150)`. Arcs and elliptic arcs are drawn as the true curves, densely
sampled (chord error <= 1e-3 of the drawing size), never as their chords. matplotlib is imported
inside the function (Agg canvas, no pyplot state), so importing cadbridge stays fast.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["write_png"]


def write_png(drawing, path, *, dpi: int = 150, title: str | None = None) -> Path:
    """Draw `drawing` to a PNG file.

    Args:
        drawing: a `cadbridge.Drawing` (metres).
        path: output .png file.
        dpi: resolution [dots per inch].
        title: figure title (default: the drawing's file name).

    Returns:
        The written path.
    """
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

    out = Path(path)
    fig = Figure(figsize=(9, 7))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    box = drawing.bbox() or (0.0, 0.0, 1.0, 1.0)
    size = max(box[2] - box[0], box[3] - box[1], 1e-9)
    chord = size * 1e-4
    cmap = [
        "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
        "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f",
    ]
    for k, (name, layer) in enumerate(drawing.layers.items()):
        color = cmap[k % len(cmap)]
        lines = [p.sample(chord) * 1e3 for p in layer.primitives]
        if lines:
            ax.add_collection(LineCollection(lines, colors=color, linewidths=1.0,
                                             label=f"{name} ({len(lines)})"))
        for poly in layer.loops:
            xy = np.asarray(poly.exterior.coords) * 1e3
            ax.fill(xy[:, 0], xy[:, 1], color=color, alpha=0.08, linewidth=0)
        for g in layer.near_gaps:
            ax.plot([g.location[0] * 1e3], [g.location[1] * 1e3], "x", color="red", ms=8)
    margin = 0.05 * size * 1e3
    ax.set_xlim(box[0] * 1e3 - margin, box[2] * 1e3 + margin)
    ax.set_ylim(box[1] * 1e3 - margin, box[3] * 1e3 + margin)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title(title if title is not None else Path(drawing.path).name)
    ax.grid(True, linewidth=0.3, alpha=0.5)
    if drawing.layers:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, title="layers")
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    return out
