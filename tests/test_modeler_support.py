"""Helpers for the modeler tests: a small cell-wheel meter drawn with ezdxf, and scene text.

No tests here (pytest collects nothing); the modeler tests import these builders.

The meter (mm, $INSUNITS = 4), wheel centred at `CENTER` (off the origin on purpose):
    WHEEL    one closed LWPOLYLINE: rim arcs (radius R_RIM) between `n_cells` rectangular cell
             notches (depth CELL_DEPTH, bottom arc concentric), plus a hub CIRCLE (radius R_HUB).
    HOUSING  an ARC below the wheel and an ELLIPSE quarter.
    HOPPER   two LINEs (a V above the wheel).
    BAFFLE   one LINE crossing the fill region (a wall the feed must avoid).
    FILL     one closed LWPOLYLINE with a bulge: a half disc (radius R_FILL) above the wheel.
    SENSOR   one LINE below the wheel.
"""

from __future__ import annotations

import math
from pathlib import Path

import ezdxf

CENTER = (30.0, 20.0)  # mm
R_RIM = 60.0
R_HUB = 15.0
CELL_DEPTH = 6.0
FILL_CENTER = (30.0, 90.0)
R_FILL = 50.0


def _bulge(span_rad: float) -> float:
    return math.tan(span_rad / 4.0)


def write_meter(path: Path, *, n_cells: int = 8, center=CENTER, units: int = 4,
                baffle: bool = True, cell_half_deg: float = 5.0, hub_center=None) -> Path:
    """Write the test meter DXF and return its path."""
    doc = ezdxf.new("R2010")
    doc.header["$INSUNITS"] = units
    msp = doc.modelspace()
    cx, cy = center
    pts = []
    step = 2 * math.pi / n_cells
    half = math.radians(cell_half_deg)
    r_in = R_RIM - CELL_DEPTH
    for k in range(n_cells):
        a0 = k * step + half  # rim arc start
        a1 = (k + 1) * step - half  # rim arc end (cell notch follows)
        pts.append((cx + R_RIM * math.cos(a0), cy + R_RIM * math.sin(a0), _bulge(a1 - a0)))
        pts.append((cx + R_RIM * math.cos(a1), cy + R_RIM * math.sin(a1), 0.0))
        pts.append((cx + r_in * math.cos(a1), cy + r_in * math.sin(a1), _bulge(2 * half)))
        pts.append((cx + r_in * math.cos(a1 + 2 * half), cy + r_in * math.sin(a1 + 2 * half), 0.0))
    msp.add_lwpolyline(pts, format="xyb", close=True, dxfattribs={"layer": "WHEEL"})
    msp.add_circle(hub_center if hub_center is not None else (cx, cy), R_HUB, dxfattribs={"layer": "WHEEL"})
    msp.add_arc((cx, cy), R_RIM + 8.0, 190.0, 350.0, dxfattribs={"layer": "HOUSING"})
    msp.add_ellipse((cx, cy), major_axis=(R_RIM + 12.0, 0.0), ratio=0.8, start_param=math.pi,
                    end_param=1.2 * math.pi, dxfattribs={"layer": "HOUSING"})
    msp.add_line((cx - 70, cy + 130), (cx - 25, cy + 62), dxfattribs={"layer": "HOPPER"})
    msp.add_line((cx + 25, cy + 62), (cx + 70, cy + 130), dxfattribs={"layer": "HOPPER"})
    fx, fy = FILL_CENTER
    if baffle:
        msp.add_line((fx, fy + 5.0), (fx, fy + 30.0), dxfattribs={"layer": "BAFFLE"})
    msp.add_lwpolyline([(fx - R_FILL, fy, 0.0), (fx + R_FILL, fy, 1.0)], format="xyb",
                       close=True, dxfattribs={"layer": "FILL"})
    msp.add_line((cx - 30, cy - 90), (cx + 30, cy - 90), dxfattribs={"layer": "SENSOR"})
    msp.add_text("test meter", dxfattribs={"layer": "NOTES"})
    doc.saveas(path)
    return Path(path)


SOY = 'shape = { a = 3.8e-3, b = 3.4e-3, n = 2.2 }\nthickness = 6.0e-3\n'

BASE = """\
[drawing]
file = "meter.dxf"

[materials.steel]
density = 7850.0
[materials.soy]
density = 1200.0

[interactions."soy-soy"]
restitution = 0.6
friction = 0.45
rolling_friction = 0.05
[interactions."soy-steel"]
restitution = 0.6
friction = 0.30
rolling_friction = 0.05

[parts.wheel]
layers = ["WHEEL"]
material = "steel"
motion = { kind = "rotate", center = "auto", rpm = 30.0 }
[parts.housing]
layers = ["HOUSING", "hopper", "BAFFLE"]
material = "steel"

[seeds.soy]
material = "soy"
shape = { a = 3.8e-3, b = 3.4e-3, n = 2.2 }
size_cv = 0.05
thickness = 6.0e-3

[[feeds]]
seeds = "soy"
region = "FILL"
count = 20

[[sensors]]
name = "outlet"
layer = "SENSOR"
remove = true

[run]
duration = 0.5
dt = "auto"
output_interval = 0.01
seed = 7

[report]
forward_speed_kmh = 8.0
cells = "auto"
formats = ["mp4"]
"""


def make_scene(tmp_path: Path, text: str = BASE, *, name: str = "scene.toml", **meter) -> Path:
    """Write meter.dxf and the scene text into tmp_path; return the scene path."""
    write_meter(tmp_path / "meter.dxf", **meter)
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def edit(text: str, old: str, new: str) -> str:
    """Replace exactly one occurrence of `old` (fails loudly if the base text changed)."""
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times"
    return text.replace(old, new)
