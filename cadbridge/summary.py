"""Per-layer summary of a loaded drawing: the JSON of `seedsim inspect --json` and its table.

`summarize(drawing)` returns exactly

    {"units": "m", "source_units": "mm",
     "layers": {"<layer as written>": {"segments": int, "arcs": int, "elliptic_arcs": int,
                                       "length": float, "bbox": [xmin, ymin, xmax, ymax],
                                       "closed_loops": int}, ...},
     "skipped": {"TEXT": int, ...},
     "hidden_layers": {"<layer>": "frozen" | "off", ...},
     "warnings": ["<one line>", ...]}

Lengths [m] and boxes [m] are of the true curves in world coordinates (an arc's box includes its
axis extremes inside the span); full circles count as arcs. `format_table(summary)` renders it for
a terminal. ``warnings`` are the drawing's own (near gaps, a damaged file read by recovery, a
units override, ...), as `seedsim inspect` prints them. ``hidden_layers`` are the layers with
geometry that CAD does not show (frozen or off): it is read all the same, and the table marks them.
"""

from __future__ import annotations

import unicodedata

__all__ = ["summarize", "format_table"]


def summarize(drawing) -> dict:
    """JSON-serialisable summary of a `Drawing` (see module docstring); layers in file order."""
    layers = {}
    for name, layer in drawing.layers.items():
        bbox = layer.bbox()
        layers[name] = {
            "segments": len(layer.segments),
            "arcs": len(layer.arcs),
            "elliptic_arcs": len(layer.elliptic_arcs),
            "length": float(layer.length),
            "bbox": [float(v) for v in bbox] if bbox is not None else None,
            "closed_loops": len(layer.loops),
        }
    return {
        "units": "m",
        "source_units": drawing.source_units,
        "layers": layers,
        "skipped": {str(k): int(v) for k, v in drawing.skipped.items()},
        "hidden_layers": {str(k): str(v) for k, v in getattr(drawing, "hidden_layers", {}).items()},
        "warnings": [str(w) for w in getattr(drawing, "warnings", ())],
    }


def _width(text: str) -> int:
    """Columns `text` takes on a terminal: two for wide East Asian characters (a layer named 种子轮
    takes six), none for combining marks."""
    return sum(0 if unicodedata.combining(c) else 2 if unicodedata.east_asian_width(c) in "WF" else 1
               for c in text)


def format_table(summary: dict) -> str:
    """A readable per-layer table of a `summarize` result: counts, length [mm] and box [mm]."""
    head = ("layer", "segments", "arcs", "ellipses", "loops", "length [mm]",
            "xmin [mm]", "ymin [mm]", "xmax [mm]", "ymax [mm]")
    rows = []
    hidden = summary.get("hidden_layers") or {}
    for name, d in summary["layers"].items():
        box = d["bbox"] or [float("nan")] * 4
        rows.append((
            f"{name} ({hidden[name]})" if name in hidden else name,
            str(d["segments"]), str(d["arcs"]), str(d["elliptic_arcs"]),
            str(d["closed_loops"]), f"{d['length'] * 1e3:.3f}",
            *(f"{v * 1e3:.3f}" for v in box),
        ))
    widths = [max(_width(h), *(_width(r[i]) for r in rows)) if rows else _width(h)
              for i, h in enumerate(head)]

    def fmt(r):
        return "  ".join(c + " " * (w - _width(c)) if i == 0 else " " * (w - _width(c)) + c
                         for i, (c, w) in enumerate(zip(r, widths)))

    lines = [
        f"drawing units: {summary['source_units']}; lengths below in mm "
        f"(--json in {summary['units']})",
        fmt(head),
        "  ".join("-" * w for w in widths),
    ]
    lines.extend(fmt(r) for r in rows)
    skipped = summary.get("skipped") or {}
    if skipped:
        lines.append("skipped: " + ", ".join(f"{k} {v}" for k, v in skipped.items()))
    else:
        lines.append("skipped: none")
    if hidden:
        lines.append("hidden in CAD (read all the same; a scene that maps one is warned): "
                     + ", ".join(f"{k} {v}" for k, v in hidden.items()))
    return "\n".join(lines)
