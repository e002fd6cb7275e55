"""CAD bridge: DXF drawings of seed meters to exact wall primitives per layer, in metres.

    drawing = cadbridge.load("meter.dxf")            # units from $INSUNITS
    drawing = cadbridge.load("meter.dxf", units="mm")  # unitless drawing
    wheel = drawing.layer("wheel")                    # case-insensitive
    wheel.arcs, wheel.segments, wheel.elliptic_arcs, wheel.loops

ezdxf is imported only inside `cadbridge.dxf_import` / `cadbridge.units` functions, matplotlib only
inside `cadbridge.preview.write_png`, so `import cadbridge` is fast.
"""

from cadbridge.dxf_import import load
from cadbridge.errors import CadError
from cadbridge.primitives import Arc, Chain, Drawing, EllipticArc, Gap, Layer, Segment, Source
from cadbridge.summary import format_table, summarize

__all__ = [
    "load",
    "CadError",
    "Drawing",
    "Layer",
    "Segment",
    "Arc",
    "EllipticArc",
    "Chain",
    "Gap",
    "Source",
    "summarize",
    "format_table",
]
