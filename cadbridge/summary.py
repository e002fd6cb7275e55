"""Per-layer summary of a loaded drawing: the JSON of `seedsim inspect --json` and its table.

`summarize(drawing)` returns exactly

    {"units": "m", "source_units": "mm",
     "layers": {"<layer as written>": {"segments": int, "arcs": int, "elliptic_arcs": int,
                                       "length": float, "bbox": [xmin, ymin, xmax, ymax],
                                       "closed_loops": int}, ...},
     "skipped": {"TEXT": int, ...},
     "warnings": ["<one line>", ...]}

Lengths [m] and boxes [m] are of the true curves in world coordinates (an arc's box includes its
axis extremes inside the span); full circles count as arcs. `format_table(summary)` renders it for
a terminal. ``warnings`` are the drawing's own (near gaps, a damaged file read by recovery, a
units override, ...), as `seedsim inspect` prints them.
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
    for name, d in summary["layers"].items():
        box = d["bbox"] or [float("nan")] * 4
        rows.append((
            name, str(d["segments"]), str(d["arcs"]), str(d["elliptic_arcs"]),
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
    return "\n".join(lines)
