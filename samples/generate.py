"""Parametric DXF drawings of precision seed meters: the project's sample geometry.

Run ``python -m samples.generate`` (or ``make samples``) to rewrite the committed drawings in
``samples/``; ``--previews`` also renders ``samples/previews/*.png``. Sweeps call the generators
directly (``seedsim.sweep`` looks up ``make_<generator>`` in this module)::

    make_outer_cell_wheel("wheel_80.dxf", wheel_diameter=80.0, n_cells=12)

Every length is in millimetres (the files say ``$INSUNITS = 4``), every angle in degrees, the
wheel centre is the origin, +y is up (gravity is -y) and the wheels are meant to turn
clockwise as drawn. The layer convention — the contract with `cadbridge` and the scenes — is in
``samples/README.md``:

    WHEEL     the moving wheel with its cells (all points within wheel_diameter / 2)
    HOUSING   the fixed casing around the wheel and the outlet chute
    HOPPER    the fixed walls that hold the seed mass
    FILL      one closed LWPOLYLINE: where the initial seed mass is placed
    SENSOR    one horizontal LINE below the outlet where seeds are counted
    BRUSH     (outer-fill meters) the fixed wiper strip at the downstream edge of the throat
    NOTES, DIMENSIONS   annotations only (a TEXT and a DIMENSION), never geometry

The drawings are written the way CAD programs export them: LWPOLYLINEs with +/- bulges for
rounded cells and fillets, one block per repeated cell inserted ``n_cells`` times with rotation
(nested inside a wheel block for the inner-cell meter), symmetric parts drawn once and inserted
a second time mirrored (x scale -1, so their children carry OCS extrusion (0, 0, -1)), an
ELLIPSE and a SPLINE, block content on layer "0" inheriting the INSERT's layer. Output is
byte-for-byte deterministic (ezdxf's fixed-metadata mode freezes $TDCREATE, $TDUPDATE,
$FINGERPRINTGUID, $VERSIONGUID and the ezdxf marker).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = [
    "LAYERS",
    "GEOMETRY_LAYERS",
    "ANNOTATION_LAYERS",
    "CELL_BLOCK",
    "SOYBEAN_SEED_AREA_MM2",
    "FILL_PACKING",
    "MeterSummary",
    "make_inner_cell_meter",
    "make_outer_cell_wheel",
    "SAMPLES",
    "generate_all",
    "write_preview",
    "main",
]

SAMPLES_DIR = Path(__file__).resolve().parent

# Layer name -> ACI colour. The names are the contract; the colours are only for viewers.
LAYERS = {
    "WHEEL": 1,       # red
    "HOUSING": 5,     # blue
    "HOPPER": 3,      # green
    "FILL": 8,        # grey
    "SENSOR": 6,      # magenta
    "BRUSH": 30,      # orange
    "NOTES": 7,
    "DIMENSIONS": 7,
}
GEOMETRY_LAYERS = ("WHEEL", "HOUSING", "HOPPER", "FILL", "SENSOR", "BRUSH")
ANNOTATION_LAYERS = ("NOTES", "DIMENSIONS")

CELL_BLOCK = "CELL"                 # the repeated cell, inserted n_cells times
WHEEL_BLOCK = "INNER_WHEEL"         # inner-cell meter: wheel block holding the nested CELL inserts
HOPPER_HALF_BLOCK = "HOPPER_HALF"   # right half of a symmetric hopper (inserted twice, mirrored)
HOUSING_HALF_BLOCK = "HOUSING_HALF"  # right half of a symmetric casing (inserted twice, mirrored)

# Capacity rule of the brief: 500 soybean seeds of ~60 mm² outline at 0.6 packing.
SOYBEAN_SEED_AREA_MM2 = 60.0
FILL_PACKING = 0.6
MIN_FILL_SEEDS = 500

# Geometric tolerance for validating parameter combinations [mm].
LEN_TOL = 1e-9
MIN_LAND_MM = 1.0   # the smallest rim land left between two cells [mm]


@dataclass(frozen=True)
class MeterSummary:
    """What a generator drew, for sweeps and reports (all lengths in mm, angles in degrees).

    Attributes:
        path: the DXF file written.
        kind: "inner_cell" or "outer_cell".
        wheel_radius: outer radius of the wheel [mm] (= wheel_diameter / 2).
        n_cells: cells per revolution.
        rotation: intended sense of rotation as drawn ("cw").
        fill_area: area of the FILL loop [mm²].
        fill_capacity: seeds the FILL loop holds at FILL_PACKING (area · packing / 60 mm²).
        sensor_y: height of the SENSOR line [mm].
        release_angle: polar angle of the outlet centre [deg] (-90 = bottom).
    """

    path: str
    kind: str
    wheel_radius: float
    n_cells: int
    rotation: str
    fill_area: float
    fill_capacity: int
    sensor_y: float
    release_angle: float


# --------------------------------------------------------------------------------------------
# small plane geometry (all in mm, points as (2,) float64 arrays)


def _v(x, y) -> np.ndarray:
    return np.array([float(x), float(y)])


def _e(deg: float) -> np.ndarray:
    """Unit vector at polar angle `deg` [deg]."""
    a = math.radians(deg)
    return _v(math.cos(a), math.sin(a))


def _rot(p: np.ndarray, deg: float) -> np.ndarray:
    """Rotate point p (2,) [mm] about the origin by `deg` [deg] counter-clockwise."""
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return _v(c * p[0] - s * p[1], s * p[0] + c * p[1])


def _flip_y(p: np.ndarray) -> np.ndarray:
    return _v(p[0], -p[1])


def _unit(p: np.ndarray) -> np.ndarray:
    return p / math.hypot(p[0], p[1])


def _angle(p: np.ndarray) -> float:
    """Polar angle of p [rad] in (-π, π]."""
    return math.atan2(p[1], p[0])


def _bulge(p: np.ndarray, q: np.ndarray, c: np.ndarray, via: np.ndarray) -> float:
    """LWPOLYLINE bulge of the arc around centre c from p to q that passes through `via`.

    bulge = tan(sweep / 4) with the sweep signed (counter-clockwise positive), so the same
    helper gives the + bulges of convex corners and the - bulges of concave ones.
    """
    a0, a1, av = _angle(p - c), _angle(q - c), _angle(via - c)
    ccw = (a1 - a0) % (2 * math.pi)          # CCW sweep p -> q in [0, 2π)
    on_ccw = (av - a0) % (2 * math.pi) <= ccw
    sweep = ccw if on_ccw else ccw - 2 * math.pi
    return math.tan(sweep / 4.0)


def _line_circle(p0: np.ndarray, u: np.ndarray, radius: float) -> float:
    """Parameter t (largest x) where p0 + u t meets the origin-centred circle `radius`."""
    b = float(p0 @ u)
    disc = b * b - (float(p0 @ p0) - radius * radius)
    if disc < 0:
        raise ValueError("line misses circle")
    ts = (-b - math.sqrt(disc), -b + math.sqrt(disc))
    return max(ts, key=lambda t: (p0 + u * t)[0])


@dataclass(frozen=True)
class _Fillet:
    center: np.ndarray   # fillet centre
    wall: np.ndarray     # tangent point on the straight wall
    rim: np.ndarray      # tangent point on the circle
    via: np.ndarray      # a point on the fillet arc (towards the sharp corner it replaces)


def _fillet(p0, u, m, radius: float, rf: float, material_inside: bool) -> _Fillet:
    """Fillet of radius rf between the wall line (p0, direction u) and the circle `radius`.

    m is the unit normal of the wall pointing into the material; `material_inside` says whether
    the material lies inside the circle (an outer rim) or outside it (an inner rim).
    """
    q = p0 + m * rf
    r_c = radius - rf if material_inside else radius + rf
    t = _line_circle(q, u, r_c)
    f = q + u * t
    wall = p0 + u * t
    rim = f * (radius / math.hypot(f[0], f[1]))
    corner = p0 + u * _line_circle(p0, u, radius)
    via = f + rf * _unit(corner - f)
    return _Fillet(f, wall, rim, via)


def _bezier(ctrl: np.ndarray, t: np.ndarray):
    """Cubic Bézier points and tangents. ctrl: (4, 2) [mm]; t: (K,) -> ((K, 2), (K, 2)).

    A clamped cubic B-spline with four control points (knots 0,0,0,0,1,1,1,1) is exactly this
    Bézier, which is how the SPLINE entities are written.
    """
    t = t[:, None]
    p0, p1, p2, p3 = ctrl
    pts = (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t**2 * p2 + t**3 * p3
    der = 3 * (1 - t) ** 2 * (p1 - p0) + 6 * (1 - t) * t * (p2 - p1) + 3 * t**2 * (p3 - p2)
    return pts, der


def _polygon_area(pts) -> float:
    """Shoelace area of a closed polygon given as (K, 2) vertices [mm²] (positive if CCW)."""
    x, y = np.asarray(pts, dtype=float).T
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _fmt(x: float) -> str:
    return f"{x:g}"


# --------------------------------------------------------------------------------------------
# validation


def _require(ok: bool, fn: str, name: str, value, expected: str) -> None:
    """Raise ValueError naming the generator, the parameter and what was expected."""
    if not ok:
        raise ValueError(f"{fn}: {name}={value!r}: expected {expected}")


def _positive(fn: str, **values) -> None:
    for name, value in values.items():
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0
        _require(ok and math.isfinite(value), fn, name, value, "a positive number [mm]")


def _cell_count(fn: str, n_cells) -> int:
    ok = isinstance(n_cells, (int, np.integer)) and not isinstance(n_cells, bool) and n_cells >= 3
    _require(ok, fn, "n_cells", n_cells, "an integer >= 3")
    return int(n_cells)


# --------------------------------------------------------------------------------------------
# DXF document helpers (ezdxf is imported lazily so that `import samples.generate` is cheap)


def _new_doc():
    import ezdxf
    from ezdxf import units

    old = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True   # fixed CREATED_BY_EZDXF marker
    try:
        doc = ezdxf.new("R2010", setup=True)
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = old
    doc.units = units.MM
    doc.header["$MEASUREMENT"] = 1          # metric
    doc.header["$LUNITS"] = 2               # decimal
    doc.header["$TDINDWG"] = 0.0            # editing time: fixed for reproducible files
    doc.header["$TDUSRTIMER"] = 0.0
    for name, colour in LAYERS.items():
        doc.layers.add(name, color=colour)
    return doc


def _save(doc, path: Path) -> None:
    """Write `doc` to `path` reproducibly (same parameters -> byte-identical file)."""
    import ezdxf

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # ezdxf registers the CLASS entries of the entity types in use from a set (hash order);
    # registering them first in sorted order makes the CLASSES section reproducible
    for dxftype in sorted(doc.entitydb.dxf_types_in_use()):
        doc.classes.add_class(dxftype)
    old = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True
    try:
        doc.saveas(path)
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = old


def _add_polyline(layout, verts, *, closed: bool, layer: str = "0"):
    """verts: list of (point (2,), bulge) with the bulge of the segment leaving that point."""
    pts = [(float(p[0]), float(p[1]), 0.0, 0.0, float(b)) for p, b in verts]
    return layout.add_lwpolyline(pts, format="xyseb", close=closed, dxfattribs={"layer": layer})


def _add_fill(msp, pts: np.ndarray) -> float:
    """FILL: one closed LWPOLYLINE (coordinates rounded to 1e-4 mm for stable files)."""
    pts = np.round(np.asarray(pts, dtype=float), 4)
    area = abs(_polygon_area(pts))
    msp.add_lwpolyline([tuple(p) for p in pts], format="xy", close=True,
                       dxfattribs={"layer": "FILL"})
    return area


def _add_sensor(msp, y: float, half_width: float) -> None:
    msp.add_line((-half_width, y), (half_width, y), dxfattribs={"layer": "SENSOR"})


def _add_annotations(msp, title: str, radius: float, text_at) -> None:
    """A TEXT on NOTES and a diameter DIMENSION of the wheel on DIMENSIONS."""
    msp.add_text(title, height=4.0, dxfattribs={"layer": "NOTES"}).set_placement(text_at)
    dim = msp.add_diameter_dim(center=(0.0, 0.0), radius=radius, angle=-35.0,
                               dimstyle="EZ_RADIUS", override={"dimtxt": 4.0, "dimasz": 3.0},
                               dxfattribs={"layer": "DIMENSIONS"})
    dim.render()
    # The rendered dimension block: keep every piece on the annotation layer.
    block = dim.dimension.get_geometry_block()
    if block is not None:
        for ent in block:
            ent.dxf.layer = "DIMENSIONS"


def _casing_half(block, *, rc: float, top_angle: float, x_outlet: float, chute_length: float,
                 chute_taper: float, thickness: float, use_spline: bool) -> tuple[float, float]:
    """Right half of a casing (x >= 0) into `block`; returns (chute exit y, exit half-width).

    Inner face: arc of radius rc from polar angle `top_angle` [deg] clockwise down to the
    outlet edge (x = x_outlet), then the chute wall down by `chute_length`, narrowing by
    `chute_taper` (a SPLINE when use_spline, else a straight segment). The profile is closed
    through the casing's outer face (radius rc + thickness) and an end cap at `top_angle` (none
    at 90: there the mirrored half closes it).
    """
    y_edge = -math.sqrt(rc * rc - x_outlet * x_outlet)
    v0 = rc * _e(top_angle) if top_angle != 90.0 else _v(0.0, rc)
    v1 = _v(x_outlet, y_edge)
    y_exit = y_edge - chute_length
    x_exit = x_outlet - chute_taper
    v2 = _v(x_exit, y_exit)
    v3 = _v(x_exit + thickness, y_exit)
    ro = rc + thickness
    x4 = x_exit + thickness
    v4 = _v(x4, -math.sqrt(ro * ro - x4 * x4))
    v5 = ro * _e(top_angle) if top_angle != 90.0 else _v(0.0, ro)
    mid_in = rc * _e(0.5 * (top_angle + math.degrees(_angle(v1))))
    mid_out = ro * _e(0.5 * (top_angle + math.degrees(_angle(v4))))
    origin = _v(0.0, 0.0)
    if use_spline:
        # inner arc, then the chute wall as a SPLINE, then the rest of the closed outline
        length = chute_length
        ctrl = [v1, v1 + _v(0.0, -length / 3), v2 + _v(0.0, length / 3), v2]
        block.add_open_spline([(float(p[0]), float(p[1]), 0.0) for p in ctrl], degree=3)
        if top_angle != 90.0:
            _add_polyline(block, [(v2, 0.0), (v3, 0.0), (v4, _bulge(v4, v5, origin, mid_out)),
                                  (v5, 0.0), (v0, _bulge(v0, v1, origin, mid_in)), (v1, 0.0)],
                          closed=False)
        else:  # no cap on the axis, which the mirrored half closes (see below)
            _add_polyline(block, [(v2, 0.0), (v3, 0.0), (v4, _bulge(v4, v5, origin, mid_out)),
                                  (v5, 0.0)], closed=False)
            _add_polyline(block, [(v0, _bulge(v0, v1, origin, mid_in)), (v1, 0.0)], closed=False)
    else:
        # closed through the end cap v5 -> v0, except where the cap lies on the axis (top_angle
        # 90): the mirrored half meets this one there, and both would draw that cap (one wall
        # drawn twice)
        _add_polyline(block, [(v0, _bulge(v0, v1, origin, mid_in)), (v1, 0.0), (v2, 0.0),
                              (v3, 0.0), (v4, _bulge(v4, v5, origin, mid_out)), (v5, 0.0)],
                      closed=top_angle != 90.0)
    return y_exit, x_exit


# --------------------------------------------------------------------------------------------
# outer-fill cell wheel


def _outer_cell_profile(fn: str, radius: float, width: float, depth: float, fillet: float,
                        shape: str, corner: float | None = None):
    """Vertices (point, bulge) of one pocket cut into an outer rim of radius `radius`.

    Local frame: pocket axis on +x, from the rim point at angle -ψ to the one at +ψ (ψ returned).
    """
    hw = 0.5 * width
    f_up = _fillet(_v(0.0, hw), _v(1.0, 0.0), _v(0.0, 1.0), radius, fillet, True)
    f_dn = _Fillet(*(_flip_y(p) for p in (f_up.center, f_up.wall, f_up.rim, f_up.via)))
    x_bottom = radius - depth
    verts = [(f_dn.rim, _bulge(f_dn.rim, f_dn.wall, f_dn.center, f_dn.via))]
    if shape == "round":
        xb = x_bottom + hw      # centre of the semicircular bottom
        _require(f_up.wall[0] > xb + LEN_TOL, fn, "cell_depth", depth,
                 f"> cell_width / 2 + the fillet's run-out = {radius - f_up.wall[0] + hw:.3g} mm "
                 "for a round cell")
        b0, b1 = _v(xb, -hw), _v(xb, hw)
        verts += [(f_dn.wall, 0.0), (b0, _bulge(b0, b1, _v(xb, 0.0), _v(x_bottom, 0.0))),
                  (b1, 0.0)]
    elif shape == "oblong":
        rc = 0.5 * min(depth, hw) if corner is None else corner
        _require(0.0 < rc < hw, fn, "cell_corner", corner,
                 f"a positive number [mm] below cell_width / 2 = {hw:.3g} mm")
        xc = x_bottom + rc
        _require(f_up.wall[0] > xc + LEN_TOL, fn, "cell_depth", depth,
                 "deeper than the rim fillet for an oblong cell")
        c0, c1 = _v(xc, -hw + rc), _v(xc, hw - rc)
        p0, p1 = _v(xc, -hw), _v(x_bottom, -hw + rc)
        p2, p3 = _v(x_bottom, hw - rc), _v(xc, hw)
        verts += [(f_dn.wall, 0.0),
                  (p0, _bulge(p0, p1, c0, c0 + rc * _unit(_v(x_bottom, -hw) - c0))),
                  (p1, 0.0),
                  (p2, _bulge(p2, p3, c1, c1 + rc * _unit(_v(x_bottom, hw) - c1))),
                  (p3, 0.0)]
    else:
        _require(False, fn, "cell_shape", shape, '"round" or "oblong"')
    verts += [(f_up.wall, _bulge(f_up.wall, f_up.rim, f_up.center, f_up.via)), (f_up.rim, 0.0)]
    return verts, math.degrees(_angle(f_up.rim))


def make_outer_cell_wheel(
    path,
    *,
    wheel_diameter: float = 100.0,
    n_cells: int = 16,
    cell_shape: str = "round",
    cell_depth: float = 7.5,
    cell_width: float = 9.0,
    cell_fillet: float = 1.0,
    cell_corner: float | None = None,
    housing_clearance: float = 1.0,
    hopper_width: float = 260.0,
    hopper_height: float = 330.0,
    hopper_slope: float = 55.0,
    throat_width: float = 40.0,
    throat_height: float = 10.0,
    outlet_width: float = 20.0,
    chute_length: float = 45.0,
    casing_thickness: float = 6.0,
    bore_diameter: float = 20.0,
    brush: bool = True,
    brush_clearance: float = 1.5,
    fill_margin: float = 5.0,
    sensor_gap: float = 5.0,
    phase: float = 0.0,
) -> MeterSummary:
    """Draw an outer-fill cell-wheel meter (paper fig. 13) and write it to `path` (DXF, mm).

    A wheel with `n_cells` pockets on its outer rim turns clockwise under a hopper; seeds fill the
    pockets in the throat, the BRUSH wipes off the extra ones at the throat's downstream edge, the
    casing wraps both sides of the wheel with a radial clearance, and at the bottom the seeds drop
    out of the pockets into the outlet chute and cross the SENSOR line below it.

    Args:
        path: output DXF file.
        wheel_diameter: outer (rim) diameter of the wheel [mm]; WHEEL lies within this circle.
        n_cells: number of pockets (cells per revolution), equally spaced; cell 0 at `phase`.
        cell_shape: "round" (U pocket: parallel walls and a semicircular bottom of diameter
            cell_width) or "oblong" (flat bottom, corner radius `cell_corner`).
        cell_depth: pocket depth [mm], rim to the deepest point, measured on the pocket axis.
        cell_width: pocket width [mm] between its parallel walls.
        cell_fillet: radius of the rounded rim edges of each pocket [mm].
        cell_corner: radius of an oblong pocket's bottom corners [mm], below cell_width / 2;
            None (the default) gives min(cell_depth, cell_width / 2) / 2. Ignored for "round".
        housing_clearance: radial gap between the rim and the casing's inner face [mm].
        hopper_width: inner width of the hopper's vertical part [mm].
        hopper_height: height of the hopper top above the throat top [mm].
        hopper_slope: slope of the hopper's funnel walls (chord) from horizontal [deg].
        throat_width: width of the throat where the hopper meets the wheel [mm].
        throat_height: height of the throat's vertical walls [mm].
        outlet_width: width of the casing's opening at the bottom [mm].
        chute_length: length of the outlet chute below the outlet edge [mm].
        casing_thickness: wall thickness of the casing [mm].
        bore_diameter: diameter of the wheel's shaft bore (a full CIRCLE on WHEEL) [mm].
        brush: draw the BRUSH wiper strip.
        brush_clearance: gap between the brush tip and the rim [mm] (less than a seed).
        fill_margin: distance of the FILL loop from the hopper walls [mm].
        sensor_gap: distance of the SENSOR line below the chute exit [mm].
        phase: polar angle of cell 0's axis [deg].

    Returns:
        MeterSummary of the drawing.

    Raises:
        ValueError: a parameter is out of range or the combination does not fit; the message
            names the parameter and what was expected.
    """
    fn = "make_outer_cell_wheel"
    n = _cell_count(fn, n_cells)
    _positive(fn, wheel_diameter=wheel_diameter, cell_depth=cell_depth, cell_width=cell_width,
              cell_fillet=cell_fillet, housing_clearance=housing_clearance,
              hopper_width=hopper_width, hopper_height=hopper_height, throat_width=throat_width,
              throat_height=throat_height, outlet_width=outlet_width, chute_length=chute_length,
              casing_thickness=casing_thickness, bore_diameter=bore_diameter,
              brush_clearance=brush_clearance, fill_margin=fill_margin, sensor_gap=sensor_gap)
    _require(20.0 < hopper_slope < 85.0, fn, "hopper_slope", hopper_slope, "in (20, 85) degrees")
    r = 0.5 * wheel_diameter
    _require(bore_diameter < wheel_diameter - 2 * cell_depth - 2.0, fn, "bore_diameter",
             bore_diameter, f"< wheel_diameter - 2 cell_depth - 2 = "
             f"{wheel_diameter - 2 * cell_depth - 2:.3g} mm")
    _require(cell_depth < 0.4 * r, fn, "cell_depth", cell_depth,
             f"< 0.4 × wheel radius = {0.4 * r:.3g} mm")
    rc = r + housing_clearance
    x_t = 0.5 * throat_width
    _require(cell_width < throat_width < 1.6 * rc, fn, "throat_width", throat_width,
             f"between cell_width and 1.6 × (wheel radius + clearance) = {1.6 * rc:.3g} mm")
    _require(cell_width < outlet_width < 1.2 * rc, fn, "outlet_width", outlet_width,
             f"between cell_width and {1.2 * rc:.3g} mm")
    _require(hopper_width > throat_width + 2 * 30.0, fn, "hopper_width", hopper_width,
             f"> throat_width + 60 = {throat_width + 60:.3g} mm")

    verts, psi = _outer_cell_profile(fn, r, cell_width, cell_depth, cell_fillet, cell_shape,
                                     cell_corner)
    pitch = 360.0 / n
    land = math.radians(pitch - 2 * psi) * r
    _require(land > MIN_LAND_MM, fn, "cell_width", cell_width,
             f"a rim land of at least {MIN_LAND_MM} mm between cells; the cell pitch is "
             f"{math.radians(pitch) * r:.3g} mm (wheel_diameter={wheel_diameter:g}, n_cells={n})")

    doc = _new_doc()
    msp = doc.modelspace()

    # WHEEL: the cell block (pocket + the rim land to the next cell), inserted n times
    cell = doc.blocks.new(CELL_BLOCK)
    _add_polyline(cell, verts, closed=False)
    cell.add_arc((0.0, 0.0), r, psi, pitch - psi)
    for k in range(n):
        msp.add_blockref(CELL_BLOCK, (0.0, 0.0), dxfattribs={"layer": "WHEEL",
                                                             "rotation": phase + k * pitch})
    msp.add_circle((0.0, 0.0), 0.5 * bore_diameter, dxfattribs={"layer": "WHEEL"})

    # HOUSING: right half drawn once, the left half is its mirror image
    y_t = math.sqrt(rc * rc - x_t * x_t)
    top_angle = math.degrees(math.atan2(y_t, x_t))
    housing = doc.blocks.new(HOUSING_HALF_BLOCK)
    y_exit, x_exit = _casing_half(housing, rc=rc, top_angle=top_angle, x_outlet=0.5 * outlet_width,
                                  chute_length=chute_length, chute_taper=0.0,
                                  thickness=casing_thickness, use_spline=False)
    msp.add_blockref(HOUSING_HALF_BLOCK, (0.0, 0.0), dxfattribs={"layer": "HOUSING"})
    msp.add_blockref(HOUSING_HALF_BLOCK, (0.0, 0.0), dxfattribs={"layer": "HOUSING",
                                                                  "xscale": -1.0})

    # HOPPER: throat wall (LINE), funnel wall (SPLINE), elliptic fillet (ELLIPSE), side wall, lip
    hw = 0.5 * hopper_width
    t0, t1 = _v(x_t, y_t), _v(x_t, y_t + throat_height)
    y_e = t1[1] + (hw - x_t) * math.tan(math.radians(hopper_slope))
    y_top = t1[1] + hopper_height
    ea, eb = 0.2 * (hw - x_t), 0.2 * (y_e - t1[1])      # fillet semi-axes [mm]
    _require(y_top > y_e + 2 * fill_margin + 20.0, fn, "hopper_height", hopper_height,
             f"> {y_e - t1[1] + 2 * fill_margin + 20:.3g} mm for hopper_slope={hopper_slope:g}")
    slope_end = math.radians(hopper_slope - 12.0)
    slope_start = math.radians(min(hopper_slope + 12.0, 88.0))
    te = -math.atan((eb / ea) / math.tan(slope_end))    # ellipse parameter where the slope matches
    ec = _v(hw - ea, y_e)
    e0 = ec + _v(ea * math.cos(te), eb * math.sin(te))
    chord = math.hypot(*(e0 - t1))
    ctrl = np.array([t1, t1 + chord / 3 * _v(math.cos(slope_start), math.sin(slope_start)),
                     e0 - chord / 3 * _v(math.cos(slope_end), math.sin(slope_end)), e0])
    hopper = doc.blocks.new(HOPPER_HALF_BLOCK)
    hopper.add_line(tuple(t0), tuple(t1))
    hopper.add_open_spline([(float(p[0]), float(p[1]), 0.0) for p in ctrl], degree=3)
    # point(t) = ec + (ea cos t, eb sin t), t from te to 0; DXF wants the major axis and the
    # parameter of point(t') = c + M cos t' + ratio rot90(M) sin t'
    centre = (float(ec[0]), float(ec[1]), 0.0)
    if ea >= eb:
        hopper.add_ellipse(centre, major_axis=(ea, 0.0, 0.0), ratio=eb / ea,
                           start_param=te % (2 * math.pi), end_param=2 * math.pi)
    else:   # M = (0, eb): t' = t - π/2
        hopper.add_ellipse(centre, major_axis=(0.0, eb, 0.0), ratio=ea / eb,
                           start_param=(te - 0.5 * math.pi) % (2 * math.pi),
                           end_param=1.5 * math.pi)
    hopper.add_line((hw, y_e), (hw, y_top))
    hopper.add_line((hw, y_top), (hw + 15.0, y_top))
    msp.add_blockref(HOPPER_HALF_BLOCK, (0.0, 0.0), dxfattribs={"layer": "HOPPER"})
    msp.add_blockref(HOPPER_HALF_BLOCK, (0.0, 0.0), dxfattribs={"layer": "HOPPER",
                                                                 "xscale": -1.0})

    # BRUSH: a slightly curved wiper strip hanging from the downstream (right) throat wall
    if brush:
        tip_angle = top_angle + 0.35 * (90.0 - top_angle)
        tip = (r + brush_clearance) * _e(tip_angle)
        root = _v(x_t, y_t + 0.8 * throat_height)
        _require(tip[0] < x_t - 2.0, fn, "throat_width", throat_width,
                 "wide enough for the brush tip to sit inside the throat")
        mid = 0.5 * (root + tip) + 0.08 * math.hypot(*(root - tip)) * _unit(_v(-1.0, 1.0))
        # bulge through three points: centre of the circle through root, mid, tip
        _add_polyline(msp, [(root, _bulge3(root, mid, tip)), (tip, 0.0)], closed=False,
                      layer="BRUSH")

    # FILL: the hopper's inner outline offset by fill_margin, from above the throat to the top
    right = _hopper_offset(ctrl, ec, ea, eb, te, hw, y_e, y_top, fill_margin)
    y_lo, y_hi = t1[1] + fill_margin + 10.0, y_top - 2 * fill_margin
    try:
        fill = _band_polygon(right, y_lo, y_hi)
    except ValueError:
        _require(False, fn, "hopper_slope", hopper_slope,
                 "a slope whose hopper outline rises monotonically (try 40-70 degrees)")
    fill_area = _add_fill(msp, fill)

    y_sensor = y_exit - sensor_gap
    _add_sensor(msp, y_sensor, x_exit + casing_thickness + 10.0)
    title = (f"seedsim sample: outer-fill cell wheel D={_fmt(wheel_diameter)} mm, {n} "
             f"{cell_shape} cells {_fmt(cell_width)}x{_fmt(cell_depth)} mm, turns clockwise")
    _add_annotations(msp, title, r, (-hw, y_top + 15.0))
    _save(doc, path)
    return MeterSummary(str(path), "outer_cell", r, n, "cw", fill_area,
                        int(fill_area * FILL_PACKING / SOYBEAN_SEED_AREA_MM2), y_sensor, -90.0)


def _bulge3(p: np.ndarray, m: np.ndarray, q: np.ndarray) -> float:
    """Bulge of the circular arc from p through m to q."""
    ax, ay = p
    bx, by = m
    cx, cy = q
    d = 2 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    ux = ((ax * ax + ay * ay) * (by - cy) + (bx * bx + by * by) * (cy - ay)
          + (cx * cx + cy * cy) * (ay - by)) / d
    uy = ((ax * ax + ay * ay) * (cx - bx) + (bx * bx + by * by) * (ax - cx)
          + (cx * cx + cy * cy) * (bx - ax)) / d
    return _bulge(p, q, _v(ux, uy), m)


def _hopper_offset(ctrl, ec, ea, eb, te, hw, y_e, y_top, margin) -> np.ndarray:
    """The right hopper wall chain (spline, elliptic fillet, side wall) offset inwards.

    Returns (K, 2) points [mm] ordered upwards; the inward normal of an upward chain is its
    tangent turned +90°.
    """
    pts, der = _bezier(ctrl, np.linspace(0.0, 1.0, 25))
    tt = np.linspace(te, 0.0, 9)[1:]
    e_pts = np.column_stack([ec[0] + ea * np.cos(tt), ec[1] + eb * np.sin(tt)])
    e_der = np.column_stack([-ea * np.sin(tt), eb * np.cos(tt)])
    w_pts = np.array([[hw, y_e + 0.5 * (y_top - y_e)], [hw, y_top]])
    w_der = np.array([[0.0, 1.0], [0.0, 1.0]])
    p = np.vstack([pts, e_pts, w_pts])
    d = np.vstack([der, e_der, w_der])
    nrm = np.column_stack([-d[:, 1], d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None]
    return p + margin * nrm


def _band_polygon(right: np.ndarray, y_lo: float, y_hi: float) -> np.ndarray:
    """Closed polygon between the chain `right` (x >= 0, y increasing) and its mirror image,
    cut to y_lo <= y <= y_hi. Returns (K, 2) vertices, counter-clockwise, not repeated."""
    ys, xs = right[:, 1], right[:, 0]
    if np.any(np.diff(ys) <= 0):
        raise ValueError("the hopper outline is not monotonic in y")
    keep = (ys > y_lo) & (ys < y_hi)
    x_lo, x_hi = np.interp(y_lo, ys, xs), np.interp(y_hi, ys, xs)
    side = np.vstack([[x_lo, y_lo], right[keep], [x_hi, y_hi]])
    left = side[::-1] * np.array([-1.0, 1.0])
    return np.vstack([side, left])


# --------------------------------------------------------------------------------------------
# combination inner-cell meter


def _inner_cell_profile(fn: str, r_in: float, r_out: float, width: float, fillet: float,
                        shape: str, pitch: float):
    """Closed outline (point, bulge) of one rim tooth between the slots at 0° and at `pitch`.

    A slot is a radial through-opening of the rim, its axis on +x in the local frame; "slot" has
    parallel walls, "funnel" widens towards the inner face to 1.5 × width (a filling aid).
    """
    hw = 0.5 * width
    if shape == "slot":
        p_in, p_out = _v(r_in, hw), _v(r_out, hw)
    elif shape == "funnel":
        p_in, p_out = _v(r_in, 1.5 * hw), _v(r_out, hw)
    else:
        _require(False, fn, "cell_shape", shape, '"slot" or "funnel"')
    u = _unit(p_out - p_in)
    m = _v(-u[1], u[0])                         # into the tooth (the +y side of slot 0)
    fi = _fillet(p_in, u, m, r_in, fillet, material_inside=False)
    fo = _fillet(p_in, u, m, r_out, 0.5 * fillet, material_inside=True)
    _require(fi.wall[0] + LEN_TOL < fo.wall[0], fn, "cell_depth", r_out - r_in,
             "longer than the two edge fillets of a slot")

    def down(f: _Fillet) -> _Fillet:     # the -y wall of the next slot
        return _Fillet(*(_rot(_flip_y(p), pitch) for p in (f.center, f.wall, f.rim, f.via)))

    gi, go = down(fi), down(fo)
    origin = _v(0.0, 0.0)
    verts = [
        (fi.rim, _bulge(fi.rim, gi.rim, origin, r_in * _e(0.5 * pitch))),
        (gi.rim, _bulge(gi.rim, gi.wall, gi.center, gi.via)),
        (gi.wall, 0.0),
        (go.wall, _bulge(go.wall, go.rim, go.center, go.via)),
        (go.rim, _bulge(go.rim, fo.rim, origin, r_out * _e(0.5 * pitch))),
        (fo.rim, _bulge(fo.rim, fo.wall, fo.center, fo.via)),
        (fo.wall, 0.0),
        (fi.wall, _bulge(fi.wall, fi.rim, fi.center, fi.via)),
    ]
    inner_land = math.radians(pitch - 2 * math.degrees(_angle(fi.rim))) * r_in
    return verts, inner_land


def make_inner_cell_meter(
    path,
    *,
    wheel_diameter: float = 300.0,
    n_cells: int = 36,
    cell_shape: str = "slot",
    cell_depth: float = 8.0,
    cell_width: float = 8.5,
    cell_fillet: float = 0.8,
    housing_clearance: float = 1.0,
    guard_clearance: float = 1.0,
    guard_thickness: float = 4.0,
    window_start: float = 185.0,
    window_end: float = 240.0,
    nose_length: float = 8.0,
    outlet_width: float = 20.0,
    chute_length: float = 50.0,
    chute_taper: float = 2.0,
    casing_thickness: float = 6.0,
    fill_margin: float = 4.0,
    sensor_gap: float = 5.0,
    phase: float = 0.0,
) -> MeterSummary:
    """Draw a combination inner-cell meter (paper figs. 7-10) and write it to `path` (DXF, mm).

    The wheel is a drum rim of `n_cells` teeth separated by radial through-slots (the cells).
    The seed mass lies inside the drum, in the chamber formed by the fixed guard ring (HOPPER)
    that covers the rim's inner face everywhere except the fill window (window_start ..
    window_end, lower left). The drum turns clockwise: a slot passing the window takes up one
    seed from inside, the guard's elliptic nose wipes off the rest, and the seed is carried up
    and over the top between the guard (inside) and the casing (outside) until, at the bottom,
    the casing opens into the outlet chute and the seed drops out across the SENSOR line.

    Args:
        path: output DXF file.
        wheel_diameter: outer diameter of the drum rim [mm]; WHEEL lies within this circle.
        n_cells: number of slots (cells per revolution); slot 0's axis at `phase`.
        cell_shape: "slot" (parallel walls) or "funnel" (entry widened to 1.5 × cell_width).
        cell_depth: radial length of a slot = rim thickness [mm] (inner rim radius is
            wheel_diameter / 2 - cell_depth).
        cell_width: slot width between its walls (at the outer face for "funnel") [mm].
        cell_fillet: radius of the slot's inner-edge fillets [mm] (outer edges: half of it).
        housing_clearance: radial gap between the rim and the casing [mm].
        guard_clearance: radial gap between the rim's inner face and the guard [mm].
        guard_thickness: radial thickness of the guard ring [mm].
        window_start: polar angle where the fill window begins, at the guard's nose [deg].
        window_end: polar angle where the fill window ends [deg] (window_start < window_end).
        nose_length: tangential length of the guard's scraper nose into the window [mm]; its tip
            lies at the guard's outer radius (>= guard_thickness).
        outlet_width: width of the casing's opening at the bottom [mm].
        chute_length: length of the outlet chute [mm].
        chute_taper: how much each chute wall moves inwards over its length [mm].
        casing_thickness: wall thickness of the casing [mm].
        fill_margin: distance of the FILL loop from the guard [mm].
        sensor_gap: distance of the SENSOR line below the chute exit [mm].
        phase: polar angle of slot 0's axis [deg].

    Returns:
        MeterSummary of the drawing.

    Raises:
        ValueError: a parameter is out of range or the combination does not fit; the message
            names the parameter and what was expected.
    """
    fn = "make_inner_cell_meter"
    n = _cell_count(fn, n_cells)
    _positive(fn, wheel_diameter=wheel_diameter, cell_depth=cell_depth, cell_width=cell_width,
              cell_fillet=cell_fillet, housing_clearance=housing_clearance,
              guard_clearance=guard_clearance, guard_thickness=guard_thickness,
              nose_length=nose_length, outlet_width=outlet_width, chute_length=chute_length,
              casing_thickness=casing_thickness, fill_margin=fill_margin, sensor_gap=sensor_gap)
    r_out = 0.5 * wheel_diameter
    r_in = r_out - cell_depth
    _require(r_in > 0.5 * r_out, fn, "cell_depth", cell_depth,
             f"< wheel_diameter / 4 = {0.25 * wheel_diameter:.3g} mm")
    _require(180.0 < window_start < window_end < 265.0, fn, "window_start/window_end",
             (window_start, window_end), "180 < window_start < window_end < 265 degrees "
             "(the lower left quarter, before the outlet at the bottom)")
    _require(nose_length >= guard_thickness, fn, "nose_length", nose_length,
             f">= guard_thickness = {guard_thickness:.3g} mm (a wedge face at most 45 deg steep)")
    _require(0 <= chute_taper < 0.5 * outlet_width - 0.5 * cell_width, fn, "chute_taper",
             chute_taper, f"in [0, {0.5 * (outlet_width - cell_width):.3g}) mm")
    rc = r_out + housing_clearance
    _require(cell_width < outlet_width < 0.5 * rc, fn, "outlet_width", outlet_width,
             f"between cell_width and {0.5 * rc:.3g} mm")
    pitch = 360.0 / n
    verts, land = _inner_cell_profile(fn, r_in, r_out, cell_width, cell_fillet, cell_shape, pitch)
    _require(land > MIN_LAND_MM, fn, "cell_width", cell_width,
             f"a rim land of at least {MIN_LAND_MM} mm between slots; the slot pitch is "
             f"{math.radians(pitch) * r_in:.3g} mm at the inner face "
             f"(wheel_diameter={wheel_diameter:g}, n_cells={n})")
    r_go = r_in - guard_clearance                       # guard outer radius
    r_gi = r_go - guard_thickness                       # guard inner radius (chamber wall)
    r_fill = r_gi - fill_margin
    _require(r_fill > 20.0, fn, "wheel_diameter", wheel_diameter, "large enough for a chamber")

    doc = _new_doc()
    msp = doc.modelspace()

    # WHEEL: block CELL = one slot + tooth, nested n times in the wheel block, inserted once
    cell = doc.blocks.new(CELL_BLOCK)
    _add_polyline(cell, verts, closed=True)
    wheel = doc.blocks.new(WHEEL_BLOCK)
    for k in range(n):
        wheel.add_blockref(CELL_BLOCK, (0.0, 0.0), dxfattribs={"rotation": phase + k * pitch})
    msp.add_blockref(WHEEL_BLOCK, (0.0, 0.0), dxfattribs={"layer": "WHEEL"})

    # HOPPER: the guard ring around the seed chamber, open over the fill window
    a0, a1 = window_end, window_start + 360.0           # the guard spans a0 -> a1 (CCW)
    r_gm = 0.5 * (r_go + r_gi)
    origin = _v(0.0, 0.0)
    p_out0, p_out1 = r_go * _e(a0), r_go * _e(a1)
    p_in0, p_in1 = r_gi * _e(a0), r_gi * _e(a1)
    tan0 = _e(a0 + 90.0)
    mid = 0.5 * (a0 + a1)
    _add_polyline(msp, [(p_in1, _bulge(p_in1, p_in0, origin, r_gi * _e(mid))), (p_in0, 0.0)],
                  closed=False, layer="HOPPER")
    _add_polyline(msp, [(p_out0, _bulge(p_out0, p_out1, origin, r_go * _e(mid))), (p_out1, 0.0)],
                  closed=False, layer="HOPPER")
    # the cap at window_end: half an ellipse from the inner to the outer edge, bulging 1.5 x the
    # half-thickness into the window (the rim moves away from it, so it only has to be smooth)
    cap_len = 0.75 * guard_thickness
    cap_major = cap_len * (-tan0)                        # point(t) = C - L cos t e_t + T/2 sin t e_r
    cap_c = r_gm * _e(a0)
    msp.add_ellipse((float(cap_c[0]), float(cap_c[1]), 0.0),
                    major_axis=(float(cap_major[0]), float(cap_major[1]), 0.0),
                    ratio=0.5 * guard_thickness / cap_len, start_param=1.5 * math.pi,
                    end_param=0.5 * math.pi, dxfattribs={"layer": "HOPPER"})
    # the nose: a straight scraper wedge whose tip lies at the guard's OUTER radius (next to the
    # rim), nose_length ahead of the guard's end, and whose face slopes back to the inner corner.
    # A seed protruding from a passing slot meets a face whose normal points mostly into the
    # chamber (components T along the motion, L inwards), so it is wiped inwards, off the rim. A
    # nose pointed at mid-thickness, or a face that is radial near the tip, squeezes such a seed
    # against the slot's trailing wall and locks it there (the engine then stops on a deep overlap).
    e_t = _e(a1 + 90.0)                                 # into the window, against the rim's motion
    tip = p_out1 + nose_length * e_t
    _add_polyline(msp, [(p_out1, 0.0), (tip, 0.0), (p_in1, 0.0)], closed=False, layer="HOPPER")

    # HOUSING: casing halves (right half drawn, left half mirrored) with the SPLINE chute wall
    housing = doc.blocks.new(HOUSING_HALF_BLOCK)
    y_exit, x_exit = _casing_half(housing, rc=rc, top_angle=90.0, x_outlet=0.5 * outlet_width,
                                  chute_length=chute_length, chute_taper=chute_taper,
                                  thickness=casing_thickness, use_spline=True)
    msp.add_blockref(HOUSING_HALF_BLOCK, (0.0, 0.0), dxfattribs={"layer": "HOUSING"})
    msp.add_blockref(HOUSING_HALF_BLOCK, (0.0, 0.0), dxfattribs={"layer": "HOUSING",
                                                                  "xscale": -1.0})

    # FILL: the chamber fill_margin inside the guard, a polygon of 5° steps along the guard,
    # closed by a straight chord across the fill window (so it lies within the guard's hull)
    steps = max(2, int(math.ceil((a1 - a0) / 5.0)))
    ang = np.radians(np.linspace(a0, a1, steps + 1))
    fill_area = _add_fill(msp, r_fill * np.column_stack([np.cos(ang), np.sin(ang)]))

    y_sensor = y_exit - sensor_gap
    _add_sensor(msp, y_sensor, x_exit + casing_thickness + 10.0)
    title = (f"seedsim sample: combination inner-cell meter D={_fmt(wheel_diameter)} mm, {n} "
             f"cells {_fmt(cell_width)}x{_fmt(cell_depth)} mm, turns clockwise")
    _add_annotations(msp, title, r_out, (-r_out, r_out + casing_thickness + 15.0))
    _save(doc, path)
    return MeterSummary(str(path), "inner_cell", r_out, n, "cw", fill_area,
                        int(fill_area * FILL_PACKING / SOYBEAN_SEED_AREA_MM2), y_sensor, -90.0)


# --------------------------------------------------------------------------------------------
# the committed samples

# The outer-fill wheels' pockets, throat and brush for maize and wheat: one dict each, so that the
# Ø 100 and Ø 140 mm variants (the fig-12 diameter comparison) differ only in the wheel diameter.
_MAIZE_POCKETS = {"cell_shape": "oblong", "cell_width": 13.0, "cell_depth": 7.5, "cell_corner": 1.0,
                  "throat_width": 75.0, "outlet_width": 30.0}
_WHEAT_POCKETS = {"cell_shape": "oblong", "cell_width": 8.4, "cell_depth": 3.8, "cell_corner": 0.5,
                  "cell_fillet": 0.5, "throat_width": 60.0, "brush_clearance": 0.3}

SAMPLES = {
    "inner_cell_meter.dxf": (make_inner_cell_meter, {}),
    # the same drum with slots sized for maize (10.7 x 7.1 mm kernels, 0.85-1.15 x in size,
    # standing radially): 8.5 mm wide passes the widest kernel (8.1 mm) but neither two side by
    # side nor one tilted far enough to leave room for a second (9.5 mm let a tilted kernel share
    # its slot with a second one, which the nose then locked), and 12 mm deep plus the 1 mm casing
    # clearance holds the longest kernel (12.3 mm) wholly inside the slot, so a seated kernel never
    # reaches the guard's nose. The fill window reaches down to 258 deg, where the seed mass
    # presses on the rim and gravity slides kernels outwards into the slots (the scene's PMMA drum
    # lets them slide); the nose stays at 185 deg, above the seed mass (the scene feeds 180
    # kernels so that it stays well below the nose). The outlet is wide enough
    # for a kernel to drop clear of its slot before the outlet's far edge arrives (32 mm at
    # 0.47 m/s is 68 ms, a 10.7 mm fall takes 47 ms). (7.8 x 10 mm slots in a steel drum left
    # kernels half in their slots, held by friction, and the nose locked one against the slot's
    # trailing wall.)
    # FILL keeps 3.2 mm from the guard so that the wider window still leaves 50 000 mm² of it.
    "inner_cell_meter_maize.dxf": (make_inner_cell_meter, {"cell_width": 8.5, "cell_depth": 12.0,
                                                           "outlet_width": 32.0,
                                                           "window_end": 258.0,
                                                           "fill_margin": 3.2}),
    # wheat (6.9 x 3.3 mm grains standing radially): 6.2 mm deep plus the casing clearance holds a
    # grain fully, so a second one can never be more than half inside a full slot and the
    # scraper wedge wipes it inwards; 4.8 mm wide lets a grain in more easily than 4.2 mm, and two
    # do not fit side by side; the window reaches down to 258 deg as for maize, and the nose stays
    # above the seed mass (a window from 200 deg put the nose inside it, and grains pressed
    # against the nose locked there).
    # (Wheat slots a grain fills lying down, 7.6 x 3.1 mm, squeezed grains against each other.)
    "inner_cell_meter_wheat.dxf": (make_inner_cell_meter, {"cell_width": 4.8, "cell_depth": 6.2,
                                                           "window_end": 258.0}),
    "outer_cell_wheel_a.dxf": (make_outer_cell_wheel, {}),
    "outer_cell_wheel_b.dxf": (make_outer_cell_wheel, {"wheel_diameter": 140.0}),
    # the Ø 100 mm outer-fill wheel with pockets for maize (10.7 x 7.1 mm kernels, 0.85-1.15 x in
    # size), a kernel LYING in each pocket, its long axis along the rim: 13 mm along the rim holds
    # the longest kernel (12.3 mm) and not two (2 x 9.1 mm); 7.5 mm deep, about the mean width,
    # so a lying kernel stands out at most 0.6 mm (the widest, 8.1 mm), inside the 1 mm casing
    # clearance, and 7.5 + 1 mm of radial room is shorter than the shortest kernel (9.1 mm): none
    # passes the casing standing, and no second kernel fits on a seated one (2 x 6.0 mm). 1 mm
    # bottom corners, sharper than the kernel's (1.85-2.5 mm), as on the earlier standing-kernel
    # pocket (matching corners stopped the engine on a deep overlap). The throat is 75 mm wide
    # instead of 40 mm: kernels arch across a narrow throat and the pockets run empty under the
    # arch (40 mm: seed 1 counted 4 kernels in 3 s, seed 2 15; 60 mm: 13 and 15 here, but 3 with
    # seed 1 on the Ø 140 mm wheel, whose flatter top arched; 75 mm: 15 and 16, and 16 and 13 on
    # Ø 140 mm). The 30 mm outlet gives a kernel 190 ms at 0.157 m/s rim speed to drop clear of
    # its pocket (a 7.5 mm fall takes 40 ms). (Pockets 8.6 x 12.5 mm for a standing kernel
    # counted 4 and 6 kernels with seeds 1 and 2: kernels lying on the rim seldom stood up.)
    "outer_cell_wheel_maize.dxf": (make_outer_cell_wheel, dict(_MAIZE_POCKETS)),
    # the Ø 100 mm outer-fill wheel with pockets for wheat (6.9 x 3.3 mm grains, 0.85-1.15 x in
    # size), for a scene whose brush is compliant (samples/outer_cell_wheat.toml): 16 oblong pockets
    # for a grain LYING along the rim, 8.4 x 3.8 mm with 0.5 mm corners and rim fillets: 8.4 mm holds
    # the longest grain (8.0 mm) and not two (2 x 5.9 mm), 3.8 mm holds the widest (3.8 mm) wholly.
    # The casing clearance is the default 1 mm, so the 4.8 mm of radial room under the casing is
    # shorter than the shortest grain (5.9 mm) and narrower than two grains stacked (2 x 2.8 mm):
    # one grain per pocket, lying. The brush tip is 0.3 mm above the rim, so that a grain standing
    # out of its pocket bends the compliant bristles and is pressed into the pocket or wiped off.
    # The throat is 60 mm wide (the default is 40 mm), as on the Ø 140 mm wheat wheel, where 40 mm
    # exposes only 1.5 pockets of the rim and pockets left the throat empty (QFI 56 % and 60 %);
    # here 40 mm and 60 mm sowed alike (seeds 1, 2: 14 and 11 grains against 13 and 15).
    # (With a 2.5 mm casing clearance, 8.4 x 3.5 mm pockets carried grains standing or two to a
    # pocket and 18 of 500 jammed, most at the outlet's upstream edge; 8.4 x 4.0 mm with 1.5 mm
    # jammed 12. Pockets 4.4 x 8.2 mm for a standing grain counted 3 grains in 3 s.)
    "outer_cell_wheel_wheat.dxf": (make_outer_cell_wheel, dict(_WHEAT_POCKETS)),
    # variant b (Ø 140 mm) with the maize pockets of outer_cell_wheel_maize.dxf: the same 16
    # oblong pockets 13 x 7.5 mm for a lying kernel with 1 mm corners, the same 75 mm throat and
    # 30 mm outlet, only the wheel is larger. 16 pockets, as outer_cell_wheel_b keeps the 16 of
    # outer_cell_wheel_a, so that at equal rpm the theoretical spacing is the same and only the
    # rim speed (0.22 m/s at 30 r/min) and the pocket pitch (27.5 mm) differ: the paper's fig-12
    # comparison of wheel diameters. The 30 mm outlet still gives a kernel 136 ms to drop clear
    # of its pocket (a 7.5 mm fall takes 40 ms) before the outlet's far edge arrives.
    "outer_cell_wheel_b_maize.dxf": (make_outer_cell_wheel, {"wheel_diameter": 140.0, **_MAIZE_POCKETS}),
    # variant b (Ø 140 mm) with the wheat pockets and brush tip of outer_cell_wheel_wheat.dxf (for
    # a compliant brush, samples/outer_cell_b_wheat.toml): 16 oblong pockets 8.4 x 3.8 mm for a
    # lying grain with 0.5 mm corners and fillets, brush tip 0.3 mm above the rim, casing clearance
    # 1 mm, 60 mm throat (50 deg of this rim; a 40 mm throat exposed 33 deg, 1.5 pockets, and left
    # pockets empty). 16 pockets as on outer_cell_wheel_b, for the same reason as the maize variant
    # above.
    "outer_cell_wheel_b_wheat.dxf": (make_outer_cell_wheel, {"wheel_diameter": 140.0, **_WHEAT_POCKETS}),
}


def generate_all(out_dir=SAMPLES_DIR) -> list[MeterSummary]:
    """Write every sample drawing of SAMPLES into `out_dir`; returns their summaries."""
    out = Path(out_dir)
    return [make(out / name, **kwargs) for name, (make, kwargs) in SAMPLES.items()]


def write_preview(dxf_path, png_path, *, size_in: float = 6.0, dpi: int = 110) -> None:
    """Render a DXF file to a PNG with ezdxf's drawing add-on (matplotlib, headless)."""
    import ezdxf
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ezdxf.addons.drawing import Frontend, RenderContext
    from ezdxf.addons.drawing.config import BackgroundPolicy, Configuration
    from ezdxf.addons.drawing.matplotlib import MatplotlibBackend

    doc = ezdxf.readfile(dxf_path)
    fig = plt.figure(figsize=(size_in, size_in))
    ax = fig.add_axes([0, 0, 1, 1])
    cfg = Configuration(background_policy=BackgroundPolicy.WHITE)
    Frontend(RenderContext(doc), MatplotlibBackend(ax), config=cfg).draw_layout(
        doc.modelspace(), finalize=True)
    Path(png_path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png_path, dpi=dpi)
    plt.close(fig)


def main(argv=None) -> int:
    """`python -m samples.generate [--out DIR] [--previews]`."""
    parser = argparse.ArgumentParser(prog="python -m samples.generate", description=__doc__
                                     .split("\n\n")[0])
    parser.add_argument("--out", default=str(SAMPLES_DIR), help="output folder (default: samples/)")
    parser.add_argument("--previews", action="store_true",
                        help="also render previews/<name>.png next to the drawings")
    args = parser.parse_args(argv)
    for s in generate_all(args.out):
        print(f"{s.path}: {s.kind}, D={2 * s.wheel_radius:g} mm, {s.n_cells} cells, "
              f"FILL {s.fill_area:.0f} mm² (~{s.fill_capacity} soybean seeds), "
              f"SENSOR at y={s.sensor_y:.1f} mm")
        if args.previews:
            png = Path(args.out) / "previews" / (Path(s.path).stem + ".png")
            write_preview(s.path, png)
            print(f"  preview {png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
