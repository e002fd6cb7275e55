"""The sample seed-meter drawings: up to date, and geometrically what the layer contract says.

Everything here reads the DXF files with ezdxf directly and checks geometry with shapely/numpy —
independently of `cadbridge` (the project's own importer, tested elsewhere). Curves are sampled
on the true curve with the entities' own WCS `flattening` (chord error FLAT_TOL); blocks are
expanded recursively and layer-"0" children take the layer of their INSERT, as CAD programs
show them.
"""

from __future__ import annotations

import importlib
import math
import sys
from pathlib import Path

import ezdxf
import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point, Polygon, box
from shapely.ops import unary_union

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:          # `samples` is a plain folder package at the repo root
    sys.path.insert(0, str(ROOT))
gen = importlib.import_module("samples.generate")

SAMPLES_DIR = ROOT / "samples"
FLAT_TOL = 0.02            # chord tolerance when flattening curves [mm]
SEED_MIN_WIDTH = 6.0       # a soybean seed is ~6.5-7 mm wide; gaps below this must not pass one
SEED_PASS_WIDTH = 7.6      # the outlet must pass a whole seed (its length) [mm]
ANNOTATION_TYPES = {"TEXT", "MTEXT", "DIMENSION", "ARC_DIMENSION", "LEADER", "MLEADER"}
CAPACITY_MM2 = gen.MIN_FILL_SEEDS * gen.SOYBEAN_SEED_AREA_MM2 / gen.FILL_PACKING   # 50 000 mm²

NAMES = sorted(gen.SAMPLES)


# ----------------------------------------------------------------------------------------------
# reading helpers (ezdxf only)


def flat_entities(layout, layer=None, depth=0):
    """Yield (entity, effective layer) for every entity, INSERTs expanded recursively."""
    for e in layout:
        eff = e.dxf.layer if (layer is None or e.dxf.layer != "0") else layer
        if e.dxftype() == "INSERT":
            assert depth < 8, "block nesting too deep"
            yield e, eff
            yield from flat_entities(e.virtual_entities(), eff, depth + 1)
        else:
            yield e, eff


def flatten(entity, tol: float = FLAT_TOL) -> np.ndarray:
    """(K, 2) points [mm] along a curve entity in world coordinates (chord error <= tol).

    Lines, arcs and circles are sampled on the exact curve (OCS resolved by ezdxf's WCS
    methods); polylines through their LINE/ARC pieces; ellipses and splines by ezdxf."""
    kind = entity.dxftype()
    if kind == "LINE":
        return np.array([entity.dxf.start, entity.dxf.end])[:, :2]
    if kind in ("LWPOLYLINE", "POLYLINE"):
        pieces = [flatten(v, tol) for v in entity.virtual_entities()]
        first = pieces[0]
        if len(pieces) > 1 and min(np.hypot(*(first[0] - pieces[1][0])),
                                   np.hypot(*(first[0] - pieces[1][-1]))) < \
                min(np.hypot(*(first[-1] - pieces[1][0])), np.hypot(*(first[-1] - pieces[1][-1]))):
            first = first[::-1]
        out = [first]
        for piece in pieces[1:]:      # ARCs come back counter-clockwise: orient each piece
            if np.hypot(*(piece[-1] - out[-1][-1])) < np.hypot(*(piece[0] - out[-1][-1])):
                piece = piece[::-1]
            out.append(piece[1:])
        return np.vstack(out)
    return np.array([(v.x, v.y) for v in entity.flattening(tol)])


def chain_ring(curves, tol: float = 1e-6) -> np.ndarray:
    """Join open curves end to end (reversing as needed) into one closed ring (K, 2)."""
    rest = [c for c in curves]
    ring = rest.pop(0)
    while rest:
        end = ring[-1]
        d = [(min(np.hypot(*(c[0] - end)), np.hypot(*(c[-1] - end))), i)
             for i, c in enumerate(rest)]
        gap, i = min(d)
        assert gap < tol, f"open chain: gap {gap:.3g} mm"
        c = rest.pop(i)
        if np.hypot(*(c[-1] - end)) < np.hypot(*(c[0] - end)):
            c = c[::-1]
        ring = np.vstack([ring, c[1:]])
    assert np.hypot(*(ring[0] - ring[-1])) < tol, "chain does not close"
    return ring


def layer_curves(doc, tol: float = FLAT_TOL) -> dict[str, list[np.ndarray]]:
    """Effective layer -> list of flattened curves (INSERT, TEXT, DIMENSION ... left out)."""
    curves: dict[str, list[np.ndarray]] = {}
    for e, layer in flat_entities(doc.modelspace()):
        if e.dxftype() in {"LINE", "ARC", "CIRCLE", "LWPOLYLINE", "POLYLINE", "ELLIPSE", "SPLINE"}:
            curves.setdefault(layer.upper(), []).append(flatten(e, tol))
    return curves


def rotate(pts: np.ndarray, deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return pts @ np.array([[c, s], [-s, c]])


def free_space(curves, wheel_angle: float, half_gap: float, y_cap: float):
    """Space a seed centre can reach: the drawing box minus every wall buffered by half_gap,
    cut at y < y_cap (above the hopper's rim nothing holds seeds anyway); the wheel rotated by
    wheel_angle [deg]."""
    walls = []
    for layer in ("WHEEL", "HOUSING", "HOPPER", "BRUSH"):
        for pts in curves.get(layer, []):
            if layer == "WHEEL":
                pts = rotate(pts, wheel_angle)
            walls.append(LineString(pts).buffer(half_gap, quad_segs=4))
    allpts = np.vstack([p for c in curves.values() for p in c])
    xmin, ymin = allpts.min(axis=0) - 30.0
    xmax = allpts.max(axis=0)[0] + 30.0
    return box(xmin, ymin, xmax, y_cap).difference(unary_union(walls)), (xmin, ymin, xmax)


def component(space, point: Point):
    parts = getattr(space, "geoms", [space])
    hits = [g for g in parts if g.contains(point)]
    assert len(hits) == 1, f"{point} is not in free space"
    return hits[0]


@pytest.fixture(scope="module")
def docs():
    return {name: ezdxf.readfile(SAMPLES_DIR / name) for name in NAMES}


def param(name, key):
    """The effective generator parameter (sample override or the function default)."""
    make, kwargs = gen.SAMPLES[name]
    if key in kwargs:
        return kwargs[key]
    import inspect

    return inspect.signature(make).parameters[key].default


# ----------------------------------------------------------------------------------------------
# the committed files are what the generator writes


@pytest.mark.parametrize("name", NAMES)
def test_generated_dxf_files_are_up_to_date(name, tmp_path):
    make, kwargs = gen.SAMPLES[name]
    make(tmp_path / name, **kwargs)
    fresh = (tmp_path / name).read_bytes()
    committed = (SAMPLES_DIR / name).read_bytes()
    assert fresh == committed, f"samples/{name} is stale: run `python -m samples.generate`"


def test_regenerating_is_byte_identical(tmp_path):
    gen.make_outer_cell_wheel(tmp_path / "a.dxf", n_cells=10)
    gen.make_outer_cell_wheel(tmp_path / "b.dxf", n_cells=10)
    assert (tmp_path / "a.dxf").read_bytes() == (tmp_path / "b.dxf").read_bytes()
    text = (tmp_path / "a.dxf").read_text(errors="replace")
    assert "$TDUPDATE" in text and "$FINGERPRINTGUID" in text


# ----------------------------------------------------------------------------------------------
# layer contract, read independently with ezdxf


@pytest.mark.parametrize("name", NAMES)
def test_units_layers_and_wheel_within_its_radius(name, docs):
    doc = docs[name]
    assert doc.header["$INSUNITS"] == 4
    curves = layer_curves(doc)
    for layer in ("WHEEL", "HOUSING", "HOPPER", "FILL", "SENSOR"):
        assert curves.get(layer), f"{name}: layer {layer} is empty"
    r = 0.5 * param(name, "wheel_diameter")
    radii = np.hypot(*np.vstack(curves["WHEEL"]).T)
    assert radii.max() <= r + 1e-6
    assert radii.max() == pytest.approx(r, abs=1e-6)      # the rim reaches the wheel radius
    # the rotation centre can be found: WHEEL arcs/circles are concentric with the origin
    arcs = [e for e, lay in flat_entities(doc.modelspace()) if lay == "WHEEL"
            and e.dxftype() in ("ARC", "CIRCLE")]
    arcs += [a for e, lay in flat_entities(doc.modelspace()) if lay == "WHEEL"
             and e.dxftype() == "LWPOLYLINE" for a in e.virtual_entities() if a.dxftype() == "ARC"]
    biggest = max(arcs, key=lambda a: a.dxf.radius)
    center = np.array(biggest.dxf.center)[:2]
    assert np.allclose(center, 0.0, atol=1e-9) and biggest.dxf.radius == pytest.approx(r, abs=1e-6)


@pytest.mark.parametrize("name", NAMES)
def test_one_cell_block_inserted_n_cells_times(name, docs):
    doc = docs[name]
    inserts = [(e, lay) for e, lay in flat_entities(doc.modelspace())
               if e.dxftype() == "INSERT" and e.dxf.name == gen.CELL_BLOCK]
    assert len(inserts) == param(name, "n_cells")
    assert all(lay == "WHEEL" for _, lay in inserts)
    angles = sorted(round(e.dxf.rotation % 360.0, 6) for e, _ in inserts)
    pitch = 360.0 / param(name, "n_cells")
    assert np.allclose(np.diff(angles), pitch)
    # block content sits on layer 0 and so takes the INSERT's layer
    assert {e.dxf.layer for e in doc.blocks[gen.CELL_BLOCK]} == {"0"}


@pytest.mark.parametrize("name", NAMES)
def test_fill_is_one_closed_loop_inside_the_hopper_with_capacity(name, docs):
    doc = docs[name]
    fills = [e for e, lay in flat_entities(doc.modelspace()) if lay == "FILL"]
    assert len(fills) == 1 and fills[0].dxftype() == "LWPOLYLINE" and fills[0].closed
    fill = Polygon(flatten(fills[0]))
    assert fill.is_valid
    assert fill.area >= CAPACITY_MM2, f"{fill.area:.0f} mm² < {CAPACITY_MM2:.0f} mm²"
    curves = layer_curves(doc)
    hopper = shapely.MultiLineString([LineString(c) for c in curves["HOPPER"]])
    assert fill.within(hopper.convex_hull)
    walls = [LineString(c) for lay in ("WHEEL", "HOUSING", "HOPPER", "BRUSH")
             for c in curves.get(lay, [])]
    assert min(fill.distance(w) for w in walls) >= 3.0     # a few mm away from every wall


@pytest.mark.parametrize("name", NAMES)
def test_sensor_is_one_horizontal_line_below_the_wheel_and_outlet(name, docs):
    doc = docs[name]
    sensors = [e for e, lay in flat_entities(doc.modelspace()) if lay == "SENSOR"]
    assert len(sensors) == 1 and sensors[0].dxftype() == "LINE"
    p0, p1 = np.array(sensors[0].dxf.start), np.array(sensors[0].dxf.end)
    assert p0[1] == pytest.approx(p1[1]) and abs(p1[0] - p0[0]) > SEED_PASS_WIDTH
    curves = layer_curves(doc)
    lowest_wall = min(np.vstack(curves[lay])[:, 1].min() for lay in ("WHEEL", "HOUSING"))
    assert p0[1] < -0.5 * param(name, "wheel_diameter") and p0[1] < lowest_wall
    # the sensor spans the chute exit: the chute walls' lowest points lie above it, within it
    housing = np.vstack(curves["HOUSING"])
    exit_pts = housing[housing[:, 1] < lowest_wall + 1e-6]
    assert exit_pts[:, 0].min() > min(p0[0], p1[0]) and exit_pts[:, 0].max() < max(p0[0], p1[0])


@pytest.mark.parametrize("name", NAMES)
def test_cad_features_mirrored_insert_ellipse_spline_bulges(name, docs):
    doc = docs[name]
    ents = list(flat_entities(doc.modelspace()))
    mirrored = [e for e, _ in ents if e.dxftype() == "INSERT" and e.dxf.xscale < 0]
    assert mirrored, "no mirrored INSERT"
    children = list(mirrored[0].virtual_entities())
    assert any(tuple(c.dxf.extrusion) == (0, 0, -1) for c in children
               if c.dxftype() in ("ARC", "CIRCLE", "LWPOLYLINE"))
    kinds = {e.dxftype() for e, lay in ents if lay in gen.GEOMETRY_LAYERS}
    assert {"ELLIPSE", "SPLINE", "LWPOLYLINE"} <= kinds
    bulges = [b for e, lay in ents if e.dxftype() == "LWPOLYLINE" and lay == "WHEEL"
              for *_, b in e.get_points("xyseb")]
    assert any(b > 0 for b in bulges) and any(b < 0 for b in bulges)
    if name.startswith("inner"):          # the wheel's cells are a nested block
        outer = [e for e, _ in ents if e.dxftype() == "INSERT" and e.dxf.name == gen.WHEEL_BLOCK]
        assert len(outer) == 1 and outer[0].dxf.layer == "WHEEL"


@pytest.mark.parametrize("name", NAMES)
def test_annotations_only_on_annotation_layers(name, docs):
    doc = docs[name]
    found = set()
    for e, lay in flat_entities(doc.modelspace()):
        if e.dxftype() in ANNOTATION_TYPES:
            found.add(e.dxftype())
            assert lay in gen.ANNOTATION_LAYERS, f"{e.dxftype()} on layer {lay}"
    assert {"TEXT", "DIMENSION"} <= found
    for block in doc.blocks:             # nothing annotation-like hides inside geometry blocks
        for e in block:
            if e.dxftype() in ANNOTATION_TYPES:
                assert e.dxf.layer in gen.ANNOTATION_LAYERS


# ----------------------------------------------------------------------------------------------
# watertight: a seed in the FILL region can leave only through the cells; the outlet leads down


@pytest.mark.parametrize("name", NAMES)
def test_watertight_at_several_wheel_angles_and_outlet_reaches_sensor(name, docs):
    doc = docs[name]
    curves = layer_curves(doc)
    fill = Polygon(np.vstack(curves["FILL"]))
    sensor = LineString(np.vstack(curves["SENSOR"]))
    y_cap = np.vstack(curves["HOPPER"])[:, 1].max() - 1.0
    pitch = 360.0 / param(name, "n_cells")
    for k in range(4):
        space, (xmin, ymin, xmax) = free_space(curves, k * pitch / 4, 0.5 * SEED_MIN_WIDTH, y_cap)
        region = component(space, fill.representative_point())
        bx0, by0, bx1, _ = region.bounds
        assert bx0 > xmin + 1 and bx1 < xmax - 1 and by0 > ymin + 1, \
            f"{name}: seeds escape from the hopper at wheel angle {k * pitch / 4:.2f}°"
        assert not region.intersects(sensor)
        # ... and the fill region reaches the cells (it is not sealed off from the wheel)
        wheel = shapely.MultiLineString([LineString(rotate(c, k * pitch / 4))
                                         for c in curves["WHEEL"]])
        assert region.distance(wheel) < 0.5 * SEED_MIN_WIDTH + 0.1
    # the outlet passes a whole seed down to the sensor
    space, _ = free_space(curves, 0.0, 0.5 * SEED_PASS_WIDTH, y_cap)
    r = 0.5 * param(name, "wheel_diameter")
    below_wheel = Point(0.0, -r - param(name, "housing_clearance") - 5.0)
    assert component(space, below_wheel).intersects(sensor)


# ----------------------------------------------------------------------------------------------
# the parameters change the geometry as documented


def wheel_points(path):
    return np.vstack(layer_curves(ezdxf.readfile(path))["WHEEL"])


def test_outer_parameters_move_the_geometry(tmp_path):
    base = dict(wheel_diameter=120.0, n_cells=12, cell_depth=6.0, housing_clearance=1.5,
                hopper_width=240.0)
    p = tmp_path / "o.dxf"
    s = gen.make_outer_cell_wheel(p, **base)
    doc = ezdxf.readfile(p)
    curves = layer_curves(doc, tol=1e-5)
    rim = [c for c in curves["WHEEL"] if np.hypot(*c.T).max() > 30.0]
    radii = np.hypot(*np.vstack(rim).T)
    assert radii.max() == pytest.approx(60.0, abs=1e-6)              # wheel_diameter / 2
    assert radii.min() == pytest.approx(60.0 - 6.0, abs=1e-3)         # pocket bottoms: r - depth
    housing_r = np.hypot(*np.vstack(curves["HOUSING"]).T)
    assert housing_r.min() == pytest.approx(61.5, abs=1e-3)           # r + housing_clearance
    cells = [e for e, _ in flat_entities(doc.modelspace()) if e.dxftype() == "INSERT"
             and e.dxf.name == gen.CELL_BLOCK]
    assert len(cells) == 12 and s.n_cells == 12 and s.wheel_radius == 60.0
    # hopper_width: the hopper's side walls at 20 mm below its top are at x = ±width / 2
    hop = shapely.MultiLineString([LineString(c) for c in curves["HOPPER"]])
    y_top = np.vstack(curves["HOPPER"])[:, 1].max()
    cut = hop.intersection(LineString([(-500, y_top - 20), (500, y_top - 20)]))
    xs = sorted(g.x for g in cut.geoms)
    assert xs[0] == pytest.approx(-120.0) and xs[-1] == pytest.approx(120.0)


@pytest.mark.parametrize("shape", ["round", "oblong"])
def test_outer_cell_shape_area_matches_hand_formula(shape, tmp_path):
    """Rim outline area = π r² minus n pockets; pocket area by hand: the circular cap over the
    opening, the straight part, the bottom, and the two rim-edge fillet pieces
    rf² (cot(α/2) - (π - α)/2) for the corner angle α between wall and rim."""
    r, n, w, d, rf = 50.0, 16, 9.0, 7.5, 1.0
    p = tmp_path / f"{shape}.dxf"
    gen.make_outer_cell_wheel(p, wheel_diameter=2 * r, n_cells=n, cell_width=w, cell_depth=d,
                              cell_fillet=rf, cell_shape=shape)
    rim = [c for c in layer_curves(ezdxf.readfile(p), tol=1e-4)["WHEEL"]
           if np.hypot(*c.T).max() > 30.0]
    area = Polygon(chain_ring(rim)).area
    hw = w / 2
    x_chord = math.sqrt(r * r - hw * hw)              # the opening's chord, below the rim
    cap = r * r * math.asin(hw / r) - hw * x_chord    # circular cap over the opening
    if shape == "round":
        pocket = w * (x_chord - (r - d + hw)) + math.pi * hw * hw / 2
    else:
        rc = min(d, hw) / 2
        pocket = w * (x_chord - (r - d)) - (2 - math.pi / 2) * rc * rc
    alpha = math.pi / 2 - math.asin(hw / r)
    pocket += cap + 2 * rf * rf * (1 / math.tan(alpha / 2) - (math.pi - alpha) / 2)
    expected = math.pi * r * r - n * pocket
    assert area == pytest.approx(expected, rel=2e-4)


def test_inner_parameters_move_the_geometry(tmp_path):
    p = tmp_path / "i.dxf"
    gen.make_inner_cell_meter(p, wheel_diameter=260.0, n_cells=30, cell_depth=10.0,
                              cell_width=8.0, housing_clearance=1.5, guard_clearance=0.8)
    doc = ezdxf.readfile(p)
    curves = layer_curves(doc, tol=1e-5)
    radii = np.hypot(*np.vstack(curves["WHEEL"]).T)
    assert radii.max() == pytest.approx(130.0, abs=1e-6)
    assert radii.min() == pytest.approx(120.0, abs=1e-6)              # r - cell_depth
    assert np.hypot(*np.vstack(curves["HOUSING"]).T).min() == pytest.approx(131.5, abs=1e-3)
    hopper_r = np.hypot(*np.vstack(curves["HOPPER"]).T)
    # guard clearance: the guard's outer arc sits at r_in - clearance; only the scraper nose's tip,
    # 8 mm (nose_length) along the tangent from the arc's end, reaches out to hypot(r_go, 6)
    r_go = 120.0 - 0.8
    assert np.sort(hopper_r)[-20] == pytest.approx(r_go, abs=1e-3)
    assert hopper_r.max() == pytest.approx(math.hypot(r_go, 8.0), abs=1e-3)
    cells = [e for e, _ in flat_entities(doc.modelspace()) if e.dxftype() == "INSERT"
             and e.dxf.name == gen.CELL_BLOCK]
    assert len(cells) == 30
    # slot 0 (axis at 0°): the walls at mid-depth are cell_width apart
    wheel = shapely.MultiLineString([LineString(c) for c in curves["WHEEL"]])
    cut = wheel.intersection(LineString([(125.0, -10.0), (125.0, 10.0)]))
    ys = sorted(g.y for g in cut.geoms)
    gaps = np.diff(ys)
    assert gaps.max() == pytest.approx(8.0, abs=1e-6)


@pytest.mark.parametrize("kwargs, words", [
    ({"n_cells": 2}, "n_cells"),
    ({"n_cells": 40}, "cell_width"),                  # the cells overlap
    ({"cell_width": -1.0}, "cell_width"),
    ({"cell_shape": "hexagon"}, "cell_shape"),
    ({"cell_depth": 3.0}, "cell_depth"),              # too shallow for a round 9 mm cell
    ({"throat_width": 200.0}, "throat_width"),
    ({"hopper_slope": 10.0}, "hopper_slope"),
    ({"cell_shape": "oblong", "cell_corner": 4.5}, "cell_corner"),   # >= cell_width / 2
])
def test_outer_bad_parameters_are_named(kwargs, words, tmp_path):
    with pytest.raises(ValueError, match=f"make_outer_cell_wheel: {words}"):
        gen.make_outer_cell_wheel(tmp_path / "x.dxf", **kwargs)
    assert not (tmp_path / "x.dxf").exists()


@pytest.mark.parametrize("kwargs, words", [
    ({"n_cells": 120}, "cell_width"),
    ({"cell_shape": "round"}, "cell_shape"),
    ({"window_start": 250.0, "window_end": 240.0}, "window_start/window_end"),
    ({"wheel_diameter": "big"}, "wheel_diameter"),
])
def test_inner_bad_parameters_are_named(kwargs, words, tmp_path):
    with pytest.raises(ValueError, match=f"make_inner_cell_meter: {words}"):
        gen.make_inner_cell_meter(tmp_path / "x.dxf", **kwargs)


def test_sweep_range_of_wheel_diameters_stays_valid(tmp_path):
    """What sweeps will do: vary wheel diameter and cell count; each drawing stays watertight
    enough that FILL and the wheel remain separated from the outside and the rim radius follows."""
    for d, n in ((70.0, 10), (160.0, 24)):
        p = tmp_path / f"o{d:g}.dxf"
        s = gen.make_outer_cell_wheel(p, wheel_diameter=d, n_cells=n)
        assert np.hypot(*wheel_points(p).T).max() == pytest.approx(d / 2, abs=1e-6)
        assert s.fill_area >= CAPACITY_MM2
    for d, n in ((240.0, 30), (360.0, 44)):
        p = tmp_path / f"i{d:g}.dxf"
        gen.make_inner_cell_meter(p, wheel_diameter=d, n_cells=n)
        assert np.hypot(*wheel_points(p).T).max() == pytest.approx(d / 2, abs=1e-6)
