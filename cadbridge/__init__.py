"""CAD bridge: DXF drawings of seed meters to exact wall primitives per layer, in metres."""
