"""Acceptance (issue #2, CAD part): a drawing made the way CAD programs export a seed meter —
blocks on layer 0, bulged polylines, mirrored arcs and polylines (extrusion -Z), nested and mirrored
inserts, a non-uniformly scaled block, ellipses, a spline, annotations — gives, per layer, the
length (1e-6 relative; 1e-3 for the spline layer) and the box (1e-6 m) computed independently from
the construction, in millimetres AND the same drawing in inches."""

import math

import numpy as np
import pytest

import cadbridge
from cad_fixtures import (
    arc_points,
    box_of,
    bulge_arc_ref,
    ellipse_points,
    new_doc,
    polyline_length,
    save,
    xform,
)

N_CELLS = 6
HOPPER = [((-30, 50), 0.25), ((30, 50), 0.0), ((40, 100), -0.15), ((-40, 100), 0.0)]


def build(s: float, units: int):
    """The meter drawing with every coordinate (and block content) multiplied by s; returns
    (doc, reference) where reference[layer] = list of (points (K,2) [mm], exact length [mm] or
    None to use the dense polyline)."""
    doc = new_doc(units)
    msp = doc.modelspace()
    ref: dict[str, list] = {k: [] for k in
                            ("WHEEL", "HOUSING", "HOPPER", "GUIDE", "BRUSH", "FILL", "SENSOR")}
    for name in ref:
        doc.layers.add(name)

    # WHEEL: rim circle + cell pockets (a block on layer 0, bulged LWPOLYLINE + a label)
    msp.add_circle((0, 0), 40 * s, dxfattribs={"layer": "WHEEL"})
    ref["WHEEL"].append((arc_points((0, 0), 40, 0, 2 * math.pi), 2 * math.pi * 40))
    cell = doc.blocks.new("CELL")
    cell.add_lwpolyline([(0, -3 * s, 1.0), (0, 3 * s, 0.0)], format="xyb")
    cell.add_text("c", dxfattribs={"height": 1 * s})
    for k in range(N_CELLS):
        phi = 360.0 * k / N_CELLS
        at = (40 * math.cos(math.radians(phi)), 40 * math.sin(math.radians(phi)))
        msp.add_blockref("CELL", (at[0] * s, at[1] * s),
                         dxfattribs={"layer": "WHEEL", "rotation": phi + 180})
        pts = xform(arc_points((0, 0), 3, -math.pi / 2, math.pi / 2), at, 1, 1, phi + 180)
        ref["WHEEL"].append((pts, 3 * math.pi))

    # HOUSING: half outline (block on layer 0 with a nested BOLT block), inserted plain and
    # mirrored; plus a mirrored ARC written with extrusion -Z as CAD exports it
    bolt = doc.blocks.new("BOLT")
    bolt.add_circle((0, 0), 2 * s)
    half = doc.blocks.new("HALF")
    half.add_line((50 * s, 0), (50 * s, 30 * s))
    half.add_arc((0, 30 * s), 50 * s, 0, 90)
    half.add_blockref("BOLT", (45 * s, -10 * s))
    for sx in (1, -1):
        msp.add_blockref("HALF", (0, 0), dxfattribs={"layer": "HOUSING", "xscale": sx})
        ref["HOUSING"].append((xform([(50, 0), (50, 30)], sx=sx), 30.0))
        ref["HOUSING"].append((xform(arc_points((0, 30), 50, 0, math.pi / 2), sx=sx), 25 * math.pi))
        ref["HOUSING"].append((xform(arc_points((45, -10), 2, 0, 2 * math.pi), sx=sx), 4 * math.pi))
    msp.add_arc((10 * s, -20 * s), 60 * s, 200, 340,
                dxfattribs={"layer": "HOUSING", "extrusion": (0, 0, -1)})
    # world: centre (-10, -20), CCW from 180°-340° to 180°-200°
    ref["HOUSING"].append((arc_points((-10, -20), 60, math.radians(-160), math.radians(-20)),
                           60 * math.radians(140)))

    # HOPPER: closed bulged LWPOLYLINE written mirrored (OCS x = -world x, bulges negated)
    ocs = [(-x * s, y * s, -b) for (x, y), b in HOPPER]
    msp.add_lwpolyline(ocs, format="xyb", close=True,
                       dxfattribs={"layer": "HOPPER", "extrusion": (0, 0, -1)})
    for k, ((p, b)) in enumerate(HOPPER):
        q = HOPPER[(k + 1) % len(HOPPER)][0]
        if b == 0:
            ref["HOPPER"].append((np.array([p, q], float), math.dist(p, q)))
        else:
            c, r, a0, a1 = bulge_arc_ref(p, q, b) if b > 0 else bulge_arc_ref(q, p, -b)
            ref["HOPPER"].append((arc_points(c, r, a0, a1), r * (a1 - a0)))

    # GUIDE: a partial ellipse + a ring block scaled 2:1 and rotated (becomes an ellipse)
    msp.add_ellipse((0, -60 * s), (30 * s, 10 * s), 0.4, 0.3, 2.5, dxfattribs={"layer": "GUIDE"})
    ref["GUIDE"].append((ellipse_points((0, -60), (30, 10), 0.4, 0.3, 2.5, n=200001), None))
    ring = doc.blocks.new("RING")
    ring.add_circle((0, 0), 5 * s)
    msp.add_blockref("RING", (70 * s, 0), dxfattribs={
        "layer": "GUIDE", "xscale": 2, "yscale": 1, "rotation": 20})
    ref["GUIDE"].append((xform(arc_points((0, 0), 5, 0, 2 * math.pi, n=200001), (70, 0), 2, 1, 20),
                         None))

    # BRUSH: a fit-point spline; reference = ezdxf's construction tool evaluated densely
    sp = msp.add_spline([(-60 * s, 0), (-70 * s, 20 * s), (-60 * s, 40 * s), (-75 * s, 60 * s)],
                        dxfattribs={"layer": "BRUSH"})
    bs = sp.construction_tool()
    dense = np.array([(v.x, v.y) for v in bs.points(np.linspace(0, bs.max_t, 40001))]) / s
    ref["BRUSH"].append((dense, None))

    # FILL: half disc from an unordered LINE + ARC (the ARC runs against the line)
    msp.add_line((-20 * s, 10 * s), (20 * s, 10 * s), dxfattribs={"layer": "FILL"})
    msp.add_arc((0, 10 * s), 20 * s, 0, 180, dxfattribs={"layer": "FILL"})
    ref["FILL"] += [(np.array([(-20, 10), (20, 10)], float), 40.0),
                    (arc_points((0, 10), 20, 0, math.pi), 20 * math.pi)]

    # SENSOR line
    msp.add_line((-10 * s, -50 * s), (10 * s, -50 * s), dxfattribs={"layer": "SENSOR"})
    ref["SENSOR"].append((np.array([(-10, -50), (10, -50)], float), 20.0))

    # annotations
    msp.add_text("seed meter", dxfattribs={"height": 3 * s})
    msp.add_mtext("notes")
    msp.add_point((0, 0))
    dim = msp.add_linear_dim(base=(0, -70 * s), p1=(-40 * s, -60 * s), p2=(40 * s, -60 * s))
    dim.render()
    hatch = msp.add_hatch()
    hatch.paths.add_polyline_path([(0, 0), (5 * s, 0), (5 * s, 5 * s)])
    return doc, ref


EXPECT = {  # counts and closed loops known from the construction
    "WHEEL": dict(segments=0, arcs=1 + N_CELLS, elliptic_arcs=0, closed_loops=1),
    "HOUSING": dict(segments=2, arcs=5, elliptic_arcs=0, closed_loops=2),
    "HOPPER": dict(segments=2, arcs=2, elliptic_arcs=0, closed_loops=1),
    "GUIDE": dict(segments=0, arcs=0, elliptic_arcs=2, closed_loops=1),
    "FILL": dict(segments=1, arcs=1, elliptic_arcs=0, closed_loops=1),
    "SENSOR": dict(segments=1, arcs=0, elliptic_arcs=0, closed_loops=0),
}
SKIPPED = {"DIMENSION": 1, "HATCH": 1, "MTEXT": 1, "POINT": 1, "TEXT": 1 + N_CELLS}


@pytest.mark.parametrize("units,s", [(4, 1.0), (1, 1 / 25.4)], ids=["mm", "inch"])
def test_summary_matches_construction(tmp_path, units, s):
    doc, ref = build(s, units)
    d = cadbridge.load(save(doc, tmp_path, f"meter_{units}.dxf"))
    summary = cadbridge.summarize(d)
    assert summary["units"] == "m"
    assert summary["source_units"] == ("mm" if units == 4 else "in")
    assert summary["skipped"] == SKIPPED
    assert list(summary["layers"]) == list(ref)
    for name, curves in ref.items():
        got = summary["layers"][name]
        length = sum(exact if exact is not None else polyline_length(p) for p, exact in curves)
        box = box_of(*(p for p, _ in curves))
        spline = name == "BRUSH"
        assert got["length"] == pytest.approx(length * 1e-3, rel=1e-3 if spline else 1e-6), name
        # a flattened spline's vertices lie on the curve: its box may be inside the true one by
        # at most the flattening tolerance (1e-5 m); everything else is exact
        np.testing.assert_allclose(got["bbox"], box * 1e-3, atol=1e-5 if spline else 1e-6,
                                   rtol=0, err_msg=name)
        if name in EXPECT:
            assert {k: got[k] for k in EXPECT[name]} == EXPECT[name], name
        else:
            assert got["arcs"] == 0 and got["elliptic_arcs"] == 0 and got["segments"] > 10
    assert not d.layer("WHEEL").near_gaps
    # the open housing chain: 2 lines + 2 arcs joined at the apex (0, 80)
    chains = d.layer("HOUSING").chains
    assert sorted(len(c.primitives) for c in chains) == [1, 4]
    # FILL is a half disc
    fill = d.layer("FILL").loops[0]
    assert fill.area == pytest.approx(0.5 * math.pi * 20**2 * 1e-6,
                                      abs=d.layer("FILL").length * 1e-6)


def test_mm_and_inch_drawings_agree(tmp_path):
    a = cadbridge.summarize(cadbridge.load(save(build(1.0, 4)[0], tmp_path, "a.dxf")))
    b = cadbridge.summarize(cadbridge.load(save(build(1 / 25.4, 1)[0], tmp_path, "b.dxf")))
    for name in a["layers"]:
        la, lb = a["layers"][name], b["layers"][name]
        assert lb["length"] == pytest.approx(la["length"], rel=1e-3 if name == "BRUSH" else 1e-9)
        np.testing.assert_allclose(lb["bbox"], la["bbox"], atol=1e-5 if name == "BRUSH" else 1e-9)
