"""cadbridge.load: every entity kind, OCS (extrusion (0,0,-1)), blocks (nested, rotated, scaled,
mirrored, MINSERT), layer-0 inheritance, bulges, ellipses and splines — each checked against the
geometry the fixture was constructed with."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cadbridge
from cad_fixtures import (
    arc_points,
    box_of,
    bulge_arc_ref,
    bulge_polygon_area,
    ellipse_points,
    ezdxf_path_points,
    hausdorff,
    new_doc,
    polyline_length,
    save,
    xform,
)
from cadbridge import Arc, CadError, EllipticArc, Segment

MM = 1e-3


def _only(layer, kind):
    prims = layer.primitives
    assert len(prims) == 1, prims
    assert isinstance(prims[0], kind)
    return prims[0]


def _arc_set(a: Arc):
    return {tuple(np.round(a.start_point / MM, 9)), tuple(np.round(a.end_point / MM, 9))}


# ------------------------------------------------------------------ plain entities


def test_line_arc_circle_in_metres(tmp_path):
    doc = new_doc(4)
    msp = doc.modelspace()
    msp.add_line((1, 2), (4, 6), dxfattribs={"layer": "L"})
    msp.add_arc((10, 0), 5, 30, 120, dxfattribs={"layer": "A"})
    msp.add_circle((-3, 4), 2.5, dxfattribs={"layer": "C"})
    d = cadbridge.load(save(doc, tmp_path))
    seg = _only(d.layer("L"), Segment)
    np.testing.assert_allclose(seg.p0, [1e-3, 2e-3])
    np.testing.assert_allclose(seg.p1, [4e-3, 6e-3])
    assert seg.length == pytest.approx(5e-3)
    assert seg.source.entity == "LINE" and seg.source.layer == "L"
    arc = _only(d.layer("A"), Arc)
    np.testing.assert_allclose(arc.center, [10e-3, 0])
    assert arc.radius == pytest.approx(5e-3)
    assert arc.start == pytest.approx(math.radians(30))
    assert arc.end == pytest.approx(math.radians(120))
    circ = _only(d.layer("C"), Arc)
    assert circ.start == 0.0 and circ.end == pytest.approx(2 * math.pi)
    np.testing.assert_allclose(circ.center, [-3e-3, 4e-3])
    assert circ.source.entity == "CIRCLE"
    assert d.source_units == "mm"


def test_arc_crossing_zero_degrees_is_normalised(tmp_path):
    doc = new_doc(4)
    doc.modelspace().add_arc((0, 0), 1, 300, 60, dxfattribs={"layer": "A"})
    arc = _only(cadbridge.load(save(doc, tmp_path)).layer("A"), Arc)
    assert arc.start == pytest.approx(math.radians(300))
    assert arc.end == pytest.approx(math.radians(420))
    assert arc.bbox() == pytest.approx((0.5e-3, -math.sin(math.pi / 3) * 1e-3, 1e-3,
                                        math.sin(math.pi / 3) * 1e-3))


def test_constant_elevation_is_projected(tmp_path):
    doc = new_doc(4)
    msp = doc.modelspace()
    msp.add_line((0, 0, 7), (3, 4, 7), dxfattribs={"layer": "L"})
    msp.add_circle((1, 1, 5), 2, dxfattribs={"layer": "C"})
    msp.add_lwpolyline([(0, 0), (5, 0)], dxfattribs={"layer": "P", "elevation": 3.0})
    d = cadbridge.load(save(doc, tmp_path))
    assert d.layer("L").length == pytest.approx(5e-3)
    np.testing.assert_allclose(d.layer("C").arcs[0].center, [1e-3, 1e-3])
    assert d.layer("P").length == pytest.approx(5e-3)


# ------------------------------------------------------------------ OCS


def test_mirrored_arc_extrusion_minus_z(tmp_path):
    """The arc a mirror command writes: OCS centre (5, 0), extrusion (0,0,-1), 0° → 90°.
    World: centre (-5, 0); ezdxf's WCS end points (-10, 0) and (-5, 5)."""
    doc = new_doc(4)
    e = doc.modelspace().add_arc((5, 0), 5, 0, 90,
                                 dxfattribs={"layer": "M", "extrusion": (0, 0, -1)})
    wcs = {tuple(np.round([v.x, v.y], 9)) for v in (e.start_point, e.end_point)}
    ref = ezdxf_path_points(e)
    arc = _only(cadbridge.load(save(doc, tmp_path)).layer("M"), Arc)
    np.testing.assert_allclose(arc.center, [-5e-3, 0.0], atol=1e-15)
    assert arc.radius == pytest.approx(5e-3)
    assert arc.start == pytest.approx(math.pi / 2) and arc.end == pytest.approx(math.pi)
    assert _arc_set(arc) == wcs == {(-10.0, 0.0), (-5.0, 5.0)}
    assert hausdorff(arc.sample(1e-8) / MM, ref) < 2e-5
    assert arc.bbox() == pytest.approx((-10e-3, 0, -5e-3, 5e-3), abs=1e-15)


@pytest.mark.parametrize("a0,a1", [(0, 90), (30, 300), (300, 45), (170, 190)])
def test_mirrored_arcs_match_ezdxf_wcs(tmp_path, a0, a1):
    doc = new_doc(4)
    e = doc.modelspace().add_arc((3, -2, 1.5), 4, a0, a1,
                                 dxfattribs={"layer": "M", "extrusion": (0, 0, -1)})
    ref = ezdxf_path_points(e)
    arc = _only(cadbridge.load(save(doc, tmp_path)).layer("M"), Arc)
    np.testing.assert_allclose(arc.center, [-3e-3, -2e-3], atol=1e-15)
    wcs = {tuple(np.round([v.x, v.y], 9)) for v in (e.start_point, e.end_point)}
    assert _arc_set(arc) == wcs
    assert arc.length == pytest.approx(4e-3 * math.radians((a1 - a0) % 360))
    assert hausdorff(arc.sample(1e-8) / MM, ref) < 2e-5
    # the reference is flattened at 1e-5 mm: its box is inside the true one by <= 1e-8 m
    np.testing.assert_allclose(arc.bbox(), box_of(ref) * MM, atol=1.1e-8)


@settings(max_examples=30, deadline=None)
@given(cx=st.floats(-100, 100), cy=st.floats(-100, 100), r=st.floats(0.5, 50),
       a0=st.floats(0, 359.9), a1=st.floats(0, 359.9), z=st.sampled_from([1, -1]))
def test_random_ocs_arcs_match_ezdxf_flattening(tmp_path_factory, cx, cy, r, a0, a1, z):
    if abs(a1 - a0) < 0.1:
        a1 = a0 + 1.0
    doc = new_doc(4)
    e = doc.modelspace().add_arc((cx, cy), r, a0, a1,
                                 dxfattribs={"layer": "M", "extrusion": (0, 0, z)})
    ref = ezdxf_path_points(e, tol=1e-4)  # ezdxf's own OCS → WCS, vertices on the true arc
    arc = _only(cadbridge.load(save(doc, tmp_path_factory.mktemp("o"))).layer("M"), Arc)
    assert hausdorff(arc.sample(1e-7) / MM, ref) < 2e-4
    assert arc.length / MM == pytest.approx(r * math.radians((a1 - a0) % 360), rel=1e-9)
    np.testing.assert_allclose(np.array(arc.bbox()) / MM, box_of(ref), atol=1.1e-4)


def test_mirrored_circle(tmp_path):
    doc = new_doc(4)
    doc.modelspace().add_circle((7, 3), 2, dxfattribs={"layer": "M", "extrusion": (0, 0, -1)})
    arc = _only(cadbridge.load(save(doc, tmp_path)).layer("M"), Arc)
    np.testing.assert_allclose(arc.center, [-7e-3, 3e-3])
    assert arc.is_closed
    assert arc.bbox() == pytest.approx((-9e-3, 1e-3, -5e-3, 5e-3))


def test_mirrored_lwpolyline_with_bulges(tmp_path):
    """OCS points with extrusion -Z: world x = -x_ocs (ezdxf issue #1400), bulges flip."""
    doc = new_doc(4)
    pts = [(1000, 0, 0.5), (1010, 0, 0), (1010, 5, -1.0), (1000, 5, 0.2)]
    e = doc.modelspace().add_lwpolyline(pts, format="xyb", close=True,
                                        dxfattribs={"layer": "P", "extrusion": (0, 0, -1)})
    wcs = np.array([(v.x, v.y) for v in e.vertices_in_wcs()])
    ref = ezdxf_path_points(e)
    layer = cadbridge.load(save(doc, tmp_path)).layer("P")
    assert len(layer.segments) == 1 and len(layer.arcs) == 3
    assert wcs[:, 0].max() < 0  # x sign flipped in world
    for p in layer.primitives:  # every end point is one of ezdxf's WCS vertices
        for q in (p.start_point, p.end_point):
            assert np.min(np.hypot(*(wcs - q / MM).T)) < 1e-9
    poly = layer.loops[0]
    assert hausdorff(np.asarray(poly.exterior.coords) / MM, ref) < 1.01e-3  # loop chord tol 1e-6 m
    # the loop polygon's chords are within 1e-6 m of the curve: area within perimeter · 1e-6
    assert poly.area == pytest.approx(bulge_polygon_area(pts) * MM**2, abs=layer.length * 1e-6)


def test_mirrored_ellipse_extrusion_minus_z(tmp_path):
    doc = new_doc(4)
    e = doc.modelspace().add_ellipse((10, 5), (6, 2), 0.5, 0.4, 2.2,
                                     dxfattribs={"layer": "E", "extrusion": (0, 0, -1)})
    ref = np.array([(v.x, v.y) for v in e.vertices(np.linspace(0.4, 2.2, 2001))])
    ea = _only(cadbridge.load(save(doc, tmp_path)).layer("E"), EllipticArc)
    ours = ea.point(np.linspace(ea.start, ea.end, 2001)) / MM
    assert hausdorff(ours, ref) < 1e-6
    ends = {tuple(np.round(ea.start_point / MM, 9)), tuple(np.round(ea.end_point / MM, 9))}
    assert ends == {tuple(np.round(ref[0], 9)), tuple(np.round(ref[-1], 9))}
    assert ea.length == pytest.approx(polyline_length(ellipse_points(
        (0, 0), (6, 2), 0.5, 0.4, 2.2, n=200001)) * MM, rel=1e-8)


def test_extrusion_not_parallel_to_z_is_refused(tmp_path):
    doc = new_doc(4)
    e = doc.modelspace().add_arc((0, 0), 1, 0, 90, dxfattribs={"extrusion": (1, 0, 0)})
    path = save(doc, tmp_path)
    with pytest.raises(CadError, match=rf"drawing\.dxf: ARC handle {e.dxf.handle}: not parallel"):
        cadbridge.load(path)


def test_line_out_of_plane_is_refused(tmp_path):
    doc = new_doc(4)
    e = doc.modelspace().add_line((0, 0, 0), (1, 0, 2))
    path = save(doc, tmp_path)
    with pytest.raises(CadError, match=rf"{e.dxf.handle}: out of the xy-plane") as exc:
        cadbridge.load(path)
    assert path in str(exc.value) and "\n" not in str(exc.value)


def test_3d_polyline_flat_ok_and_varying_z_refused(tmp_path):
    doc = new_doc(4)
    doc.modelspace().add_polyline3d([(0, 0, 2), (3, 0, 2), (3, 4, 2)], dxfattribs={"layer": "F"})
    assert cadbridge.load(save(doc, tmp_path, "flat.dxf")).layer("F").length == pytest.approx(7e-3)
    doc = new_doc(4)
    e = doc.modelspace().add_polyline3d([(0, 0, 0), (3, 0, 1)])
    with pytest.raises(CadError, match=rf"POLYLINE handle {e.dxf.handle}: out of the xy-plane"):
        cadbridge.load(save(doc, tmp_path, "bent.dxf"))


# ------------------------------------------------------------------ bulges


def test_bulge_signs_semicircle_and_small(tmp_path):
    doc = new_doc(4)
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0, 1.0), (10, 0)], format="xyb", dxfattribs={"layer": "CCW"})
    msp.add_lwpolyline([(0, 0, -1.0), (10, 0)], format="xyb", dxfattribs={"layer": "CW"})
    msp.add_lwpolyline([(0, 0, 0.01), (10, 0)], format="xyb", dxfattribs={"layer": "SMALL"})
    d = cadbridge.load(save(doc, tmp_path))
    ccw = _only(d.layer("CCW"), Arc)  # CCW from (0,0) to (10,0): below the chord
    np.testing.assert_allclose(ccw.center, [5e-3, 0], atol=1e-15)
    assert ccw.radius == pytest.approx(5e-3)
    assert ccw.start == pytest.approx(math.pi) and ccw.end == pytest.approx(2 * math.pi)
    assert ccw.bbox() == pytest.approx((0, -5e-3, 10e-3, 0), abs=1e-15)
    cw = _only(d.layer("CW"), Arc)  # CW: above the chord
    assert cw.start == pytest.approx(0) and cw.end == pytest.approx(math.pi)
    assert cw.bbox() == pytest.approx((0, 0, 10e-3, 5e-3), abs=1e-15)
    small = _only(d.layer("SMALL"), Arc)
    theta = 4 * math.atan(0.01)
    r = 5e-3 / math.sin(theta / 2)
    assert small.radius == pytest.approx(r, rel=1e-12)
    assert small.length == pytest.approx(r * theta, rel=1e-12)
    sag = r * (1 - math.cos(theta / 2))
    assert small.bbox() == pytest.approx((0, -sag, 10e-3, 0), abs=1e-15)


@settings(max_examples=40, deadline=None)
@given(
    cx=st.floats(-50, 50), cy=st.floats(-50, 50), r=st.floats(0.5, 40),
    a0=st.floats(0, 2 * math.pi), span=st.floats(0.02, 2 * math.pi - 0.02),
    cw=st.booleans(), mirror=st.booleans(),
)
def test_random_bulges_length_and_box(tmp_path_factory, cx, cy, r, a0, span, cw, mirror):
    """A piece whose WORLD arc is known (centre, radius, CCW a0 → a0 + span) written as an
    LWPOLYLINE with the bulge of either sign, optionally as a mirrored (-Z) entity."""
    ref = arc_points((cx, cy), r, a0, a0 + span)
    p_start, p_end = ref[0], ref[-1]
    bulge = math.tan(span / 4)
    verts = [(*p_start, bulge), (*p_end, 0.0)] if not cw else [(*p_end, -bulge), (*p_start, 0.0)]
    attribs = {"layer": "B"}
    if mirror:  # OCS of the world polyline: x -> -x, bulge -> -bulge
        verts = [(-x, y, -b) for x, y, b in verts]
        attribs["extrusion"] = (0, 0, -1)
    doc = new_doc(4)
    doc.modelspace().add_lwpolyline(verts, format="xyb", dxfattribs=attribs)
    arc = _only(cadbridge.load(save(doc, tmp_path_factory.mktemp("b"))).layer("B"), Arc)
    np.testing.assert_allclose(arc.center / MM, [cx, cy], atol=1e-8 * (1 + r))
    assert arc.radius / MM == pytest.approx(r, rel=1e-9)
    assert arc.length / MM == pytest.approx(polyline_length(ref), rel=1e-6)
    np.testing.assert_allclose(np.array(arc.bbox()) / MM, box_of(ref),
                               atol=r * (span / 20000) ** 2 + 1e-9 * (1 + r))


def test_polyline_duplicate_points_dropped_with_warning(tmp_path):
    doc = new_doc(4)
    e = doc.modelspace().add_lwpolyline([(0, 0), (5, 0), (5, 0), (5, 5)], dxfattribs={"layer": "P"})
    d = cadbridge.load(save(doc, tmp_path))
    assert len(d.layer("P").segments) == 2
    assert d.layer("P").length == pytest.approx(10e-3)
    assert any(f"LWPOLYLINE handle {e.dxf.handle}" in w and "zero-length" in w for w in d.warnings)


def test_2d_polyline_with_bulges_and_closed_flag(tmp_path):
    doc = new_doc(4)
    # A 20 x 10 slot: two straight sides and two semicircular ends (radius 5).
    pl = doc.modelspace().add_polyline2d([(0, 0), (20, 0), (20, 10), (0, 10)], close=True,
                                         dxfattribs={"layer": "S"})
    for v, b in zip(pl.vertices, [0.0, 1.0, 0.0, 1.0]):
        v.dxf.bulge = b
    layer = cadbridge.load(save(doc, tmp_path)).layer("S")
    assert len(layer.segments) == 2 and len(layer.arcs) == 2
    assert layer.length == pytest.approx((40 + 10 * math.pi) * MM)
    assert layer.bbox() == pytest.approx((-5e-3, 0, 25e-3, 10e-3), abs=1e-15)
    assert len(layer.loops) == 1
    assert layer.loops[0].area == pytest.approx((200 + 25 * math.pi) * MM**2,
                                                abs=layer.length * 1e-6)


def test_mirrored_2d_polyline(tmp_path):
    doc = new_doc(4)
    pl = doc.modelspace().add_polyline2d([(10, 0), (20, 0)],
                                         dxfattribs={"layer": "S", "extrusion": (0, 0, -1)})
    pl.vertices[0].dxf.bulge = 1.0
    ref = ezdxf_path_points(pl)
    arc = _only(cadbridge.load(save(doc, tmp_path)).layer("S"), Arc)
    np.testing.assert_allclose(arc.center, [-15e-3, 0], atol=1e-15)
    assert hausdorff(arc.sample(1e-8) / MM, ref) < 2e-5


# ------------------------------------------------------------------ ellipses


def test_partial_ellipse_params_are_eccentric_anomalies(tmp_path):
    """Params 0 → π/2 of a rotated ellipse end at the minor vertex, whatever the polar angle."""
    doc = new_doc(4)
    major = (30 * math.cos(0.5), 30 * math.sin(0.5))
    doc.modelspace().add_ellipse((5, -5), major, 0.25, 0.0, math.pi / 2, dxfattribs={"layer": "E"})
    ea = _only(cadbridge.load(save(doc, tmp_path)).layer("E"), EllipticArc)
    assert ea.start == pytest.approx(0) and ea.end == pytest.approx(math.pi / 2)
    minor_vertex = np.array([5, -5]) + 0.25 * np.array([-major[1], major[0]])
    np.testing.assert_allclose(ea.end_point / MM, minor_vertex, atol=1e-9)
    np.testing.assert_allclose(ea.start_point / MM, np.array([5, -5]) + major, atol=1e-9)
    ref = ellipse_points((5, -5), major, 0.25, 0.0, math.pi / 2, n=100001)
    assert ea.length / MM == pytest.approx(polyline_length(ref), rel=1e-8)
    np.testing.assert_allclose(np.array(ea.bbox()) / MM, box_of(ref), atol=1e-6)


def test_full_ellipse_and_wrapping_params(tmp_path):
    doc = new_doc(4)
    msp = doc.modelspace()
    msp.add_ellipse((0, 0), (0, 20), 0.5, 0, 2 * math.pi, dxfattribs={"layer": "FULL"})
    msp.add_ellipse((0, 0), (20, 0), 0.5, 5.5, 1.0, dxfattribs={"layer": "WRAP"})
    d = cadbridge.load(save(doc, tmp_path))
    full = _only(d.layer("FULL"), EllipticArc)
    assert full.is_closed and len(d.layer("FULL").loops) == 1
    assert full.bbox() == pytest.approx((-10e-3, -20e-3, 10e-3, 20e-3))
    assert d.layer("FULL").loops[0].area == pytest.approx(math.pi * 20 * 10 * MM**2,
                                                          abs=full.length * 1e-6)
    wrap = _only(d.layer("WRAP"), EllipticArc)
    assert wrap.end - wrap.start == pytest.approx(1.0 + 2 * math.pi - 5.5)
    ref = ellipse_points((0, 0), (20, 0), 0.5, 5.5, 2 * math.pi + 1.0, n=100001)
    np.testing.assert_allclose(np.array(wrap.bbox()) / MM, box_of(ref), atol=1e-6)
    assert wrap.bbox()[2] == pytest.approx(20e-3)  # passes t = 0 (the major vertex)


# ------------------------------------------------------------------ splines


def test_spline_on_a_known_circle_within_tolerance(tmp_path):
    """A rational quadratic B-spline that IS a circular arc (r = 20 mm, 0° → 270°): every
    flattened vertex is on the circle and every chord's sagitta is <= spline_tol."""
    from ezdxf.math import rational_bspline_from_arc

    doc = new_doc(4)
    sp = doc.modelspace().add_spline(dxfattribs={"layer": "S"})
    sp.apply_construction_tool(rational_bspline_from_arc(center=(0, 0), radius=20,
                                                         start_angle=0, end_angle=270))
    path = save(doc, tmp_path)
    for tol in (1e-5, 1e-6):
        layer = cadbridge.load(path, spline_tol=tol).layer("S")
        pts = np.array([layer.segments[0].p0] + [s.p1 for s in layer.segments])
        r = 20e-3
        np.testing.assert_allclose(np.hypot(*pts.T), r, atol=1e-12)
        chord = np.hypot(*np.diff(pts, axis=0).T)
        sag = r - np.sqrt(r * r - chord**2 / 4)
        assert sag.max() <= tol
        assert layer.length == pytest.approx(r * 1.5 * math.pi, rel=1e-3)
        # not absurdly over-sampled: at most ~4x the segments an ideal flattening needs
        ideal = 1.5 * math.pi / (2 * math.acos(1 - tol / r))
        assert len(layer.segments) <= 4 * ideal + 8


def test_fit_point_spline_max_deviation_vs_dense_evaluation(tmp_path):
    import shapely

    doc = new_doc(4)
    fit = [(0, 0), (10, 8), (25, -3), (40, 6), (55, 0)]
    sp = doc.modelspace().add_spline(fit, dxfattribs={"layer": "S"})
    dense = np.array([(v.x, v.y) for v in sp.construction_tool().points(np.linspace(
        0, sp.construction_tool().max_t, 20001))]) * MM
    layer = cadbridge.load(save(doc, tmp_path)).layer("S")  # default tol 1e-5 m
    pts = np.array([layer.segments[0].p0] + [s.p1 for s in layer.segments])
    d = shapely.distance(shapely.points(dense), shapely.LineString(pts))
    assert d.max() <= 1e-5
    assert layer.length == pytest.approx(polyline_length(dense), rel=1e-3)
    np.testing.assert_allclose(pts[0], np.array(fit[0]) * MM, atol=1e-12)
    np.testing.assert_allclose(pts[-1], np.array(fit[-1]) * MM, atol=1e-12)


def test_closed_spline_is_closed(tmp_path):
    """AutoCAD-style closed spline (ends meet) and a LibreCAD-style one (closed flag on open data,
    ezdxf issue #851): both become loops; the second gets a closing segment and a warning."""
    from ezdxf.math import rational_bspline_from_arc

    doc = new_doc(4)
    msp = doc.modelspace()
    sp = msp.add_spline(dxfattribs={"layer": "CIRCLE"})
    sp.apply_construction_tool(rational_bspline_from_arc(center=(0, 0), radius=10,
                                                         start_angle=0, end_angle=360))
    sp.closed = True
    sp2 = msp.add_spline([(0, 0), (10, 10), (20, 0), (10, -5)], dxfattribs={"layer": "OPEN"})
    sp2.closed = True
    d = cadbridge.load(save(doc, tmp_path))
    assert len(d.layer("CIRCLE").loops) == 1
    # spline vertices are on the circle, chords within spline_tol (1e-5 m)
    assert d.layer("CIRCLE").loops[0].area == pytest.approx(
        math.pi * 100 * MM**2, abs=d.layer("CIRCLE").length * 1e-5)
    assert len(d.layer("OPEN").loops) == 1 and not d.layer("OPEN").chains
    assert any(f"SPLINE handle {sp2.dxf.handle}" in w and "closed" in w for w in d.warnings)


# ------------------------------------------------------------------ blocks


def _block(doc, name, build):
    blk = doc.blocks.new(name)
    build(blk)
    return blk


def test_insert_rotated_uniform_scale_and_layer0_inheritance(tmp_path):
    doc = new_doc(4)
    _block(doc, "B", lambda b: (b.add_line((0, 0), (4, 0)),
                                b.add_arc((0, 0), 3, 0, 90),
                                b.add_circle((5, 5), 1, dxfattribs={"layer": "OWN"})))
    ins = doc.modelspace().add_blockref("B", (10, 20), dxfattribs={
        "layer": "PART", "rotation": 30, "xscale": 2, "yscale": 2})
    d = cadbridge.load(save(doc, tmp_path))
    part = d.layer("PART")
    seg = part.segments[0]
    np.testing.assert_allclose(seg.p0 / MM, xform([(0, 0)], (10, 20), 2, 2, 30)[0], atol=1e-9)
    np.testing.assert_allclose(seg.p1 / MM, xform([(4, 0)], (10, 20), 2, 2, 30)[0], atol=1e-9)
    arc = part.arcs[0]
    assert arc.radius == pytest.approx(6e-3)
    assert arc.start == pytest.approx(math.radians(30))
    assert arc.end == pytest.approx(math.radians(120))
    assert arc.source.handle.startswith(ins.dxf.handle + "/")
    own = _only(d.layer("own"), Arc)  # not on layer 0: keeps its layer
    np.testing.assert_allclose(own.center / MM, xform([(5, 5)], (10, 20), 2, 2, 30)[0], atol=1e-9)
    assert own.radius == pytest.approx(2e-3)


@pytest.mark.parametrize("sx,sy,rot_deg", [(2, 1, 30), (-2, 1, 30), (1.5, -0.5, -70)],
                         ids=["plain", "mirrored-x", "mirrored-y"])
def test_insert_non_uniform_scale_turns_circle_and_arc_into_ellipses(tmp_path, sx, sy, rot_deg):
    doc = new_doc(4)
    _block(doc, "B", lambda b: (b.add_circle((1, 0), 1), b.add_arc((0, 0), 2, 0, 90),
                                b.add_lwpolyline([(0, 0, 1), (0, 4)], format="xyb")))
    doc.modelspace().add_blockref("B", (40, 0), dxfattribs={
        "layer": "NU", "xscale": sx, "yscale": sy, "rotation": rot_deg})
    layer = cadbridge.load(save(doc, tmp_path)).layer("NU")
    assert len(layer.arcs) == 0 and len(layer.elliptic_arcs) == 3
    t = ((40, 0), sx, sy, rot_deg)
    refs = {  # block-space curves, sampled, then transformed like the INSERT
        "circle": xform(arc_points((1, 0), 1, 0, 2 * math.pi), *t),
        "arc": xform(arc_points((0, 0), 2, 0, math.pi / 2), *t),
        # bulge 1 from (0,0) to (0,4): CCW semicircle centre (0,2) through (2,2)
        "bulge": xform(arc_points((0, 2), 2, -math.pi / 2, math.pi / 2), *t),
    }
    used = set()
    for ea in layer.elliptic_arcs:
        ours = ea.point(np.linspace(ea.start, ea.end, 801)) / MM
        name = min(refs, key=lambda k: hausdorff(ours[::20], refs[k][::500]))
        # both polylines have their vertices on their curve and chords sagging < 3e-5 mm
        assert hausdorff(ours, refs[name][::10]) < 3e-5
        assert ea.length / MM == pytest.approx(polyline_length(refs[name]), rel=1e-6)
        np.testing.assert_allclose(np.array(ea.bbox()) / MM, box_of(refs[name]), atol=1e-6)
        used.add(name)
    assert used == set(refs)
    assert len(layer.loops) == 1  # the scaled circle


def test_mirrored_insert_gives_ccw_world_arcs(tmp_path):
    doc = new_doc(4)
    _block(doc, "B", lambda b: (b.add_arc((3, 0), 1, 0, 90), b.add_circle((0, 2), 0.5),
                                b.add_lwpolyline([(0, 0, 0.5), (2, 0)], format="xyb")))
    doc.modelspace().add_blockref("B", (20, 5), dxfattribs={"layer": "MIR", "xscale": -1})
    layer = cadbridge.load(save(doc, tmp_path)).layer("MIR")
    arcs = sorted(layer.arcs, key=lambda a: a.radius)
    circle, bulge_arc, arc = arcs[0], None, None
    rest = [a for a in arcs[1:]]
    arc = min(rest, key=lambda a: abs(a.radius - 1e-3))
    bulge_arc = [a for a in rest if a is not arc][0]
    np.testing.assert_allclose(circle.center / MM, [20, 7], atol=1e-9)
    # block arc (3,0) r1 0°→90° mirrored about x: centre (17, 5), 90° → 180°
    np.testing.assert_allclose(arc.center / MM, [17, 5], atol=1e-9)
    assert arc.start == pytest.approx(math.pi / 2) and arc.end == pytest.approx(math.pi)
    ref = xform(arc_points(*bulge_arc_ref((0, 0), (2, 0), 0.5)), (20, 5), -1, 1, 0)
    assert hausdorff(bulge_arc.sample(1e-8) / MM, ref) < 2e-5


@pytest.mark.parametrize("sx,sy,rot_deg", [(-1, 1, 40), (1, -1, 0), (-1.5, -1.5, 10)])
def test_mirrored_rotated_insert_of_ellipse_and_arc(tmp_path, sx, sy, rot_deg):
    doc = new_doc(4)
    _block(doc, "B", lambda b: (b.add_ellipse((3, 1), (4, 1), 0.5, 0.2, 2.0),
                                b.add_arc((-2, 0), 1.5, 20, 200)))
    doc.modelspace().add_blockref("B", (10, -5), dxfattribs={
        "layer": "M", "xscale": sx, "yscale": sy, "rotation": rot_deg})
    layer = cadbridge.load(save(doc, tmp_path)).layer("M")
    t = ((10, -5), sx, sy, rot_deg)
    ea = _only_kind(layer.elliptic_arcs)
    ref = xform(ellipse_points((3, 1), (4, 1), 0.5, 0.2, 2.0, n=20001), *t)
    assert hausdorff(ea.point(np.linspace(ea.start, ea.end, 801)) / MM, ref[::10]) < 3e-5
    assert ea.length / MM == pytest.approx(polyline_length(ref), rel=1e-6)
    arc = _only_kind(layer.arcs)
    ref = xform(arc_points((-2, 0), 1.5, math.radians(20), math.radians(200)), *t)
    assert hausdorff(arc.sample(1e-8) / MM, ref) < 2e-5
    np.testing.assert_allclose(np.array(arc.bbox()) / MM, box_of(ref), atol=1e-6)


def _only_kind(items):
    assert len(items) == 1
    return items[0]


def test_nested_inserts_compose_and_inherit_layers_recursively(tmp_path):
    doc = new_doc(4)
    _block(doc, "INNER", lambda b: (b.add_line((0, 0), (1, 0)), b.add_circle((0, 0), 0.25)))
    outer = doc.blocks.new("OUTER")
    outer.add_blockref("INNER", (5, 0), dxfattribs={"rotation": 90, "xscale": 2, "yscale": 2})
    outer.add_blockref("INNER", (0, 5), dxfattribs={"layer": "KEEP"})
    outer.add_line((0, 0), (0, 1))
    ins = doc.modelspace().add_blockref("OUTER", (100, 0), dxfattribs={
        "layer": "TOP", "rotation": 90})
    d = cadbridge.load(save(doc, tmp_path))
    top = d.layer("TOP")
    # INNER line: INNER xform (rot 90, scale 2, at (5,0)), then OUTER (rot 90 at (100,0))
    inner_line = xform(xform([(0, 0), (1, 0)], (5, 0), 2, 2, 90), (100, 0), 1, 1, 90)
    segs = {tuple(np.round(np.r_[s.p0, s.p1] / MM, 9)) for s in top.segments}
    assert tuple(np.round(inner_line.ravel(), 9)) in segs
    assert tuple(np.round(xform([(0, 0), (0, 1)], (100, 0), 1, 1, 90).ravel(), 9)) in segs
    assert len(top.arcs) == 1 and top.arcs[0].radius == pytest.approx(0.5e-3)
    keep = d.layer("KEEP")  # an INSERT on a named layer passes that layer to its layer-0 content
    assert len(keep.segments) == 1 and len(keep.arcs) == 1
    np.testing.assert_allclose(keep.arcs[0].center / MM, xform([(0, 5)], (100, 0), 1, 1, 90)[0],
                               atol=1e-9)
    assert all(s.source.handle.startswith(ins.dxf.handle + "/") for s in top.segments)


def test_block_base_point_maps_to_the_insert_point(tmp_path):
    doc = new_doc(4)
    blk = doc.blocks.new("BP", base_point=(5, 5))
    blk.add_arc((6, 5), 2, 0, 90)
    doc.modelspace().add_blockref("BP", (100, 50), dxfattribs={"layer": "B", "rotation": 90,
                                                              "xscale": -1})
    arc = _only(cadbridge.load(save(doc, tmp_path)).layer("B"), Arc)
    # world = insert + R(90°)·diag(-1, 1)·(p - base): centre (6,5)-(5,5) = (1,0) -> (-1,0) -> (0,-1)
    np.testing.assert_allclose(arc.center / MM, [100, 49], atol=1e-9)
    ref = xform(arc_points((1, 0), 2, 0, math.pi / 2), (100, 50), -1, 1, 90)
    assert hausdorff(arc.sample(1e-8) / MM, ref) < 2e-5


def test_minsert_grid(tmp_path):
    doc = new_doc(4)
    _block(doc, "CELL", lambda b: b.add_circle((0, 0), 1))
    ins = doc.modelspace().add_blockref("CELL", (0, 0), dxfattribs={"layer": "G", "rotation": 90})
    ins.grid(size=(2, 3), spacing=(10, 20))  # 2 rows x 3 columns, in the rotated frame
    layer = cadbridge.load(save(doc, tmp_path)).layer("G")
    assert len(layer.arcs) == 6 and len(layer.loops) == 6
    centres = {tuple(np.round(a.center / MM, 6)) for a in layer.arcs}
    expect = {tuple(np.round(xform([(c * 20, r * 10)], (0, 0), 1, 1, 90)[0], 6))
              for r in range(2) for c in range(3)}
    assert centres == expect
    # each copy is named by its row and column, so that a warning about one can be found
    h = ins.dxf.handle
    named = {a.source.handle.split("/")[0]: tuple(np.round(a.center / MM, 6)) for a in layer.arcs}
    assert named == {f"{h}[{r},{c}]": tuple(np.round(xform([(c * 20, r * 10)], (0, 0), 1, 1, 90)[0], 6))
                     for r in range(2) for c in range(3)}


def test_layer_lookup_is_case_insensitive_and_names_known_layers(tmp_path):
    doc = new_doc(4)
    doc.layers.add("Wheel")
    doc.modelspace().add_circle((0, 0), 10, dxfattribs={"layer": "WHEEL"})
    d = cadbridge.load(save(doc, tmp_path))
    assert list(d.layers) == ["Wheel"]  # as written in the layer table
    assert d.layer("wheel") is d.layer("WHEEL")
    with pytest.raises(CadError, match=r"drawing\.dxf: no layer 'hopper'.*layers: Wheel"):
        d.layer("hopper")


def test_annotations_skipped_and_counted_once(tmp_path):
    doc = new_doc(4)
    msp = doc.modelspace()
    msp.add_line((0, 0), (30, 0), dxfattribs={"layer": "L"})
    msp.add_text("label")
    msp.add_mtext("multi\\Pline")
    msp.add_point((1, 1))
    dim = msp.add_linear_dim(base=(0, -10), p1=(0, 0), p2=(30, 0))
    dim.render()
    hatch = msp.add_hatch()
    hatch.paths.add_polyline_path([(0, 0), (1, 0), (1, 1)])
    msp.add_leader([(0, 0), (5, 5)])
    _block(doc, "TAG", lambda b: (b.add_text("in block"), b.add_line((0, 0), (1, 0))))
    msp.add_blockref("TAG", (50, 0), dxfattribs={"layer": "L"})
    d = cadbridge.load(save(doc, tmp_path))
    assert d.skipped == {"DIMENSION": 1, "HATCH": 1, "LEADER": 1, "MTEXT": 1, "POINT": 1,
                         "TEXT": 2}
    assert len(d.layer("L").segments) == 2
