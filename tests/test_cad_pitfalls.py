"""cadbridge.load on what real CAD exports hold and ezdxf alone gets wrong: periodic splines, the
spline tolerance, CAD round-off in bulges and closing points, non-ASCII layer names of R12-R2004
files, and block references nested in ways ezdxf's expansion misplaces (refused, not distorted).

References are independent of cadbridge: the uniform cubic B-spline's own basis, ezdxf's B-spline
evaluator sampled densely (the curve, not its flattening), shapely lengths and areas, and hand
placed geometry. Found by an acceptance walk with drawings written as CAD programs write them."""

import math

import ezdxf
import numpy as np
import pytest
import shapely

import cadbridge
from cadbridge import CadError

MM = 1e-3


def _doc(version="R2018"):
    doc = ezdxf.new(version)
    doc.header["$INSUNITS"] = 4  # mm
    return doc


def _points(layer) -> np.ndarray:
    return np.vstack([s.sample(1e-7) for s in layer.primitives])


def test_a_periodic_spline_is_its_closed_curve(tmp_path):
    """ezdxf's Spline.set_closed() (and LibreCAD) write wrapped control points and an unclamped
    knot vector; flattened over the whole knot vector that gave a 644 mm scribble for a 58 mm
    curve. Reference: the uniform cubic B-spline's basis on each of the four spans."""
    square = [(10, 10), (-10, 10), (-10, -10), (10, -10)]
    doc = _doc()
    sp = doc.modelspace().add_spline(dxfattribs={"layer": "S"})
    sp.set_closed([(x, y, 0) for x, y in square])
    path = tmp_path / "periodic.dxf"
    doc.saveas(path)
    drawing = cadbridge.load(path)
    assert not [w for w in drawing.warnings if "SPLINE" in w], drawing.warnings
    layer = drawing.layer("S")
    assert len(layer.loops) == 1
    u = np.linspace(0.0, 1.0, 2001)
    basis = np.stack([(1 - u) ** 3, 3 * u ** 3 - 6 * u ** 2 + 4, -3 * u ** 3 + 3 * u ** 2 + 3 * u + 1,
                      u ** 3]) / 6.0
    P = np.array(square, dtype=float) * MM
    ref = np.vstack([basis.T @ P[[(i + k) % 4 for k in range(4)]] for i in range(4)])
    ring = shapely.Polygon(ref)
    assert layer.length == pytest.approx(ring.length, rel=1e-3)
    assert layer.loops[0].area == pytest.approx(ring.area, rel=2e-3)
    assert np.allclose(layer.bbox(), ring.bounds, atol=0.011 * MM)
    assert shapely.hausdorff_distance(shapely.LineString(_points(layer)), ring.exterior) < 0.011 * MM


def test_a_spline_is_flattened_within_its_tolerance(tmp_path):
    """ezdxf tests only each chord's midpoint: on this cubic its flattening missed the curve by
    0.30 mm for a tolerance of 0.01 mm. Reference: the curve itself, 200 001 points of ezdxf's
    B-spline evaluator."""
    ctrl = [(2.363, -12.142), (-0.167, -22.083), (-4.16, -21.131), (-29.776, -17.527),
            (-15.629, -19.501)]
    doc = _doc()
    sp = doc.modelspace().add_open_spline([(x, y, 0) for x, y in ctrl], degree=3,
                                          dxfattribs={"layer": "S"})
    path = tmp_path / "spline.dxf"
    doc.saveas(path)
    bs = sp.construction_tool()
    curve = np.array([(q.x, q.y) for q in bs.points(np.linspace(0, bs.max_t, 200001))]) * MM
    for tol in (1e-5, 1e-6):
        layer = cadbridge.load(path, spline_tol=tol).layer("S")
        flat = shapely.LineString(_points(layer))
        worst = float(shapely.distance(shapely.points(curve), flat).max())
        assert worst <= tol * (1 + 1e-6), (tol, worst)


def test_cad_round_off_does_not_open_or_spike_a_loop(tmp_path):
    """A bulge of 2e-12 is a straight piece (it was an arc of radius 1.25e10 m whose ends missed
    the vertices, and the loop fell open); an end overshooting the loop's start by a nanometre is
    not a self-crossing outline."""
    doc = _doc()
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0, 0, 0, 2e-12), (100, 0), (100, 50), (0, 50)], format="xyseb",
                       close=True, dxfattribs={"layer": "BULGE"})
    for a, b in (((0, 0), (100, 0)), ((100, 0), (100, 50)), ((100, 50), (0, 50)),
                 ((0, 50), (0, -0.000001))):
        msp.add_line(a, b, dxfattribs={"layer": "SPIKE"})
    path = tmp_path / "roundoff.dxf"
    doc.saveas(path)
    drawing = cadbridge.load(path)
    assert drawing.warnings == []
    for name in ("BULGE", "SPIKE"):
        layer = drawing.layer(name)
        assert len(layer.loops) == 1 and layer.loops[0].is_valid, name
        assert layer.loops[0].area == pytest.approx(100 * 50 * MM * MM, rel=1e-9), name
    assert len(drawing.layer("BULGE").segments) == 4 and not drawing.layer("BULGE").arcs


@pytest.mark.parametrize("version", ["R12", "R2000", "R2018"])
def test_a_layer_named_in_chinese_keeps_its_name(tmp_path, version):
    """R12 to R2004 store characters beyond the code page as \\U+XXXX."""
    doc = _doc(version)
    doc.modelspace().add_circle((0, 0), 10, dxfattribs={"layer": "种子轮"})
    path = tmp_path / f"u_{version}.dxf"
    doc.saveas(path)
    drawing = cadbridge.load(path, units="mm")  # R12 has no $INSUNITS
    assert list(drawing.layers) == ["种子轮"]
    assert drawing.layer("种子轮").arcs[0].radius == pytest.approx(10 * MM)


def test_layer_names_compare_as_cad_compares_them(tmp_path):
    """Case-insensitive as ezdxf's layer table (str.lower): "Hopper" and "HOPPER" are one layer,
    "Straße" and "STRASSE" two (casefold would merge them), and the scene finds each."""
    from modeler.checks import find_layer

    doc = _doc()
    msp = doc.modelspace()
    msp.add_circle((0, 0), 10, dxfattribs={"layer": "Straße"})
    msp.add_circle((50, 0), 20, dxfattribs={"layer": "STRASSE"})
    msp.add_circle((100, 0), 5, dxfattribs={"layer": "Hopper"})
    msp.add_line((0, 50), (30, 50), dxfattribs={"layer": "HOPPER"})
    path = tmp_path / "names.dxf"
    doc.saveas(path)
    drawing = cadbridge.load(path)
    assert sorted(drawing.layers) == ["Hopper", "STRASSE", "Straße"]
    assert drawing.layer("straße").arcs[0].radius == pytest.approx(10 * MM)
    assert drawing.layer("strasse").arcs[0].radius == pytest.approx(20 * MM)
    hopper = drawing.layer("HOPPER")
    assert len(hopper.arcs) == 1 and len(hopper.segments) == 1
    assert find_layer(drawing, "STRASSE") is drawing.layer("Strasse")
    assert find_layer(drawing, "STRAßE") is drawing.layer("Straße")
    assert find_layer(drawing, "Strand") is None


def _nested(tmp_path, outer_scale, inner):
    doc = _doc()
    cell = doc.blocks.new("CELL")
    cell.add_line((0, 0), (10, 0))
    outer = doc.blocks.new("OUTER")
    ref = outer.add_blockref("CELL", (0, 0), dxfattribs={"rotation": inner.get("rotation", 0)})
    if "grid" in inner:
        ref.grid(size=(2, 2), spacing=inner["grid"])
    sx, sy = outer_scale
    doc.modelspace().add_blockref("OUTER", (100, 0), dxfattribs={
        "layer": "W", "xscale": sx, "yscale": sy, "rotation": inner.get("outer_rotation", 0)})
    path = tmp_path / "nested.dxf"
    doc.saveas(path)
    return path


@pytest.mark.parametrize("outer_scale, inner, why", [
    ((2, 1), {"rotation": 30}, "turned 30 degrees inside a block scaled non-uniformly (2, 1)"),
    ((2, 1), {"rotation": 90}, "turned 90 degrees inside a block scaled non-uniformly (2, 1)"),
    ((2, 2), {"grid": (30, 20)}, "an array (MINSERT) inside a block scaled or mirrored (2, 2)"),
    ((-1, 1), {"grid": (30, 20)}, "an array (MINSERT) inside a block scaled or mirrored (-1, 1)"),
])
def test_nested_references_ezdxf_would_misplace_are_refused(tmp_path, outer_scale, inner, why):
    path = _nested(tmp_path, outer_scale, inner)
    with pytest.raises(CadError) as exc:
        cadbridge.load(path)
    msg = str(exc.value)
    assert msg.startswith(f"{path}: INSERT handle ") and "block 'OUTER' holds block 'CELL'" in msg
    assert why in msg and "explode the outer block" in msg


def test_nested_references_it_places_exactly(tmp_path):
    """A half turn inside a non-uniform scale, and an array inside a turned block: placed by
    hand."""
    path = _nested(tmp_path, (2, 1), {"rotation": 180})
    seg = cadbridge.load(path).layer("W").segments[0]
    got = {tuple(np.round(p / MM, 9)) for p in (seg.start_point, seg.end_point)}
    assert got == {(100.0, 0.0), (80.0, 0.0)}  # (10, 0) turned to (-10, 0), then x scaled by 2
    path = _nested(tmp_path, (1, 1), {"grid": (30, 20), "outer_rotation": 90})
    starts = {tuple(np.round(s.start_point / MM, 9)) for s in cadbridge.load(path).layer("W").segments}
    # columns 20 apart along x, rows 30 along y, then the whole array turned 90 degrees about (100, 0)
    assert starts == {(100.0, 0.0), (100.0, 20.0), (70.0, 0.0), (70.0, 20.0)}


def test_a_nested_block_without_walls_is_not_refused(tmp_path):
    """A turned symbol (text only) inside a stretched title block places no wall: the drawing
    loads, and the walls beside it are read."""
    doc = _doc()
    sym = doc.blocks.new("SYMBOL")
    sym.add_text("N")
    title = doc.blocks.new("TITLE")
    title.add_blockref("SYMBOL", (5, 5), dxfattribs={"rotation": 30})
    msp = doc.modelspace()
    msp.add_blockref("TITLE", (0, 0), dxfattribs={"xscale": 2, "yscale": 1})
    msp.add_line((0, 0), (10, 0), dxfattribs={"layer": "W"})
    path = tmp_path / "title.dxf"
    doc.saveas(path)
    drawing = cadbridge.load(path)
    assert list(drawing.layers) == ["W"] and drawing.skipped == {"TEXT": 1}


@pytest.mark.parametrize("scale", [(1, 1), (2, 1), (-1, 3)])
def test_degenerate_round_entities_in_a_block_are_skipped_at_any_scale(tmp_path, scale):
    """ezdxf turns a zero-span ARC of a non-uniformly scaled block into a whole ellipse and drops a
    zero-radius CIRCLE silently; both are skipped with a warning, as at scale 1."""
    doc = _doc()
    block = doc.blocks.new("B")
    block.add_arc((0, 0), 5, 10, 10, dxfattribs={"layer": "W"})
    block.add_circle((3, 0), 0, dxfattribs={"layer": "W"})
    block.add_arc((0, 0), 5, 0, 90, dxfattribs={"layer": "W"})
    block.add_line((0, 0), (10, 0), dxfattribs={"layer": "W"})
    doc.modelspace().add_blockref("B", (0, 0), dxfattribs={"xscale": scale[0], "yscale": scale[1]})
    doc.modelspace().add_blockref("B", (100, 0))  # the same block at scale 1 after it
    path = tmp_path / "degenerate.dxf"
    doc.saveas(path)
    drawing = cadbridge.load(path)
    warnings = "\n".join(drawing.warnings)
    assert "zero-radius circle skipped" in warnings and "arc with zero span" in warnings
    layer = drawing.layer("W")
    # each insert: the quarter arc (an ellipse when scaled unevenly) and the line, nothing else
    assert len(layer.primitives) == 4
    sx, sy = abs(scale[0]), abs(scale[1])
    curved = sorted(p.length for p in layer.primitives if not hasattr(p, "p0"))
    quarter = shapely.LineString([(5 * sx * math.cos(t), 5 * sy * math.sin(t))
                                  for t in np.linspace(0, math.pi / 2, 20001)]).length
    assert curved == pytest.approx(sorted([quarter * MM, 5 * math.pi / 2 * MM]), rel=1e-7)


@pytest.mark.parametrize("crlf", [False, True])
def test_a_dxf_with_a_byte_order_mark_is_read(tmp_path, crlf):
    """Notepad and some converters save a UTF-8 byte-order mark; ezdxf then calls the file no DXF."""
    doc = _doc()
    doc.modelspace().add_circle((0, 0), 10, dxfattribs={"layer": "种子轮"})
    plain = tmp_path / "plain.dxf"
    doc.saveas(plain, encoding="utf-8")
    text = plain.read_bytes()
    if crlf:
        text = text.replace(b"\r\n", b"\n").replace(b"\n", b"\r\n")
    bom = tmp_path / "bom.dxf"
    bom.write_bytes(b"\xef\xbb\xbf" + text)
    drawing = cadbridge.load(bom)
    assert drawing.layer("种子轮").arcs[0].radius == pytest.approx(10 * MM)
    assert any("byte-order mark" in w for w in drawing.warnings)


def test_an_xref_and_a_hatch_are_named_not_dropped_silently(tmp_path):
    """An external reference (its geometry is in another file) and a HATCH (a filled area a designer
    may mean as a guard) are skipped with a warning naming them."""
    doc = _doc()
    doc.add_xref_def("wheel.dxf", "WHEELX")
    msp = doc.modelspace()
    ref = msp.add_blockref("WHEELX", (0, 0), dxfattribs={"layer": "WHEEL"})
    msp.add_line((0, 0), (10, 0), dxfattribs={"layer": "HOPPER"})
    hatch = msp.add_hatch(dxfattribs={"layer": "SHIELD"})
    hatch.paths.add_polyline_path([(0, 0), (5, 0), (5, 5)])
    path = tmp_path / "xref.dxf"
    doc.saveas(path)
    drawing = cadbridge.load(path)
    assert list(drawing.layers) == ["HOPPER"]
    assert any(f"INSERT handle {ref.dxf.handle}: block 'WHEELX' is an external reference to wheel.dxf"
               in w and "bind it in CAD" in w for w in drawing.warnings)
    assert any(f"1 HATCH entity (handle {hatch.dxf.handle}) skipped" in w for w in drawing.warnings)


def test_a_polyline_width_is_named_as_ignored(tmp_path):
    """A 4 mm wide hopper line is drawn thick but read as its centre line: say so."""
    doc = _doc()
    msp = doc.modelspace()
    wide = msp.add_lwpolyline([(0, 0), (50, 0)], dxfattribs={"layer": "HOPPER", "const_width": 4.0})
    taper = msp.add_lwpolyline([(0, 10, 3.0, 6.0), (50, 10, 6.0, 0.0)], format="xyse", dxfattribs={"layer": "HOPPER"})
    msp.add_lwpolyline([(0, 20), (50, 20)], dxfattribs={"layer": "HOPPER"})
    path = tmp_path / "wide.dxf"
    doc.saveas(path)
    drawing = cadbridge.load(path)
    ignored = [w for w in drawing.warnings if "ignored: the wall is the centre line" in w]
    assert len(ignored) == 2
    assert f"LWPOLYLINE handle {wide.dxf.handle}: width 4 mm" in ignored[0]
    assert f"LWPOLYLINE handle {taper.dxf.handle}: width 6 mm" in ignored[1]
    assert len(drawing.layer("HOPPER").segments) == 3


def test_an_old_style_polyline_width_is_named_too(tmp_path):
    """R12 files (LibreCAD, FreeCAD) have only POLYLINE: its default width and its vertices'
    widths were dropped without the word an LWPOLYLINE gets."""
    doc = _doc("R12")
    msp = doc.modelspace()
    wide = msp.add_polyline2d([(0, 0), (50, 0)], dxfattribs={"layer": "HOPPER",
                                                             "default_start_width": 1.5,
                                                             "default_end_width": 1.5})
    taper = msp.add_polyline2d([(0, 10), (50, 10)], dxfattribs={"layer": "HOPPER"})
    taper.vertices[0].dxf.start_width = 2.0
    taper.vertices[0].dxf.end_width = 0.5
    msp.add_polyline2d([(0, 20), (50, 20)], dxfattribs={"layer": "HOPPER"})
    path = tmp_path / "wide12.dxf"
    doc.saveas(path)
    drawing = cadbridge.load(path, units="mm")
    ignored = [w for w in drawing.warnings if "ignored: the wall is the centre line" in w]
    assert len(ignored) == 2, drawing.warnings
    assert f"POLYLINE handle {wide.dxf.handle}: width 1.5 mm" in ignored[0]
    assert f"POLYLINE handle {taper.dxf.handle}: width 2 mm" in ignored[1]
    assert len(drawing.layer("HOPPER").segments) == 3


def test_hidden_geometry_and_harmless_closing_points(tmp_path):
    """An invisible circle on the wheel layer became a second wheel; frozen / off layers were
    listed as any other; a closed polyline whose last vertex repeats its first got a "zero-length
    piece dropped" warning; a drawing only in paper space was called empty."""
    doc = _doc()
    doc.layers.add("CONSTR").freeze()
    doc.layers.add("OLD").off()
    msp = doc.modelspace()
    msp.add_circle((0, 0), 50, dxfattribs={"layer": "WHEEL"})
    ghost = msp.add_circle((0, 0), 40, dxfattribs={"layer": "WHEEL", "invisible": 1})
    msp.add_line((0, 0), (10, 0), dxfattribs={"layer": "CONSTR"})
    msp.add_line((0, 5), (10, 5), dxfattribs={"layer": "OLD"})
    msp.add_lwpolyline([(0, 0), (10, 0), (10, 10), (0, 0)], close=True, dxfattribs={"layer": "FILL"})
    path = tmp_path / "hidden.dxf"
    doc.saveas(path)
    drawing = cadbridge.load(path)
    assert [a.radius for a in drawing.layer("WHEEL").arcs] == [pytest.approx(50 * MM)]
    text = "\n".join(drawing.warnings)
    assert f"CIRCLE handle {ghost.dxf.handle}: invisible in the drawing; skipped" in text
    assert drawing.hidden_layers == {"CONSTR": "frozen", "OLD": "off"} and "CONSTR" not in text
    assert "zero-length" not in text
    fill = drawing.layer("FILL")
    assert len(fill.segments) == 3 and len(fill.loops) == 1
    assert fill.loops[0].area == pytest.approx(50 * MM * MM, rel=1e-12)

    paper = _doc()
    paper.layouts.get("Layout1").add_line((0, 0), (10, 0), dxfattribs={"layer": "HOPPER"})
    ppath = tmp_path / "paper.dxf"
    paper.saveas(ppath)
    with pytest.raises(CadError, match=r"1 such entities are in paper space \(a layout\): cadbridge reads "
                                       r"model space, move them there in CAD"):
        cadbridge.load(ppath)


@pytest.mark.parametrize("order", ["before", "after", "reversed"])
def test_an_edge_drawn_twice_leaves_the_outline_closed_and_is_named(tmp_path, order):
    """A 10 mm square on HOUSING with its bottom edge drawn twice (a LINE copied in place, before
    or after the polyline, or drawn the other way round): the copy paired with its original as a
    loop of two pieces that enclosed nothing, the other three edges were left open, and inspect
    said 0 loops without a word; on a fill layer the run then stopped with "0 closed loops". The
    copy is now left out, named, and the square is one loop of 100 mm^2. A real 0.01 mm gap
    beside the copy is still reported (the copy hid it)."""
    for gap in (0.0, 0.01):
        doc = _doc()
        msp = doc.modelspace()
        a, b = ((0, 0), (10, 0)) if order != "reversed" else ((10, 0), (0, 0))
        if order == "before":
            line = msp.add_line(a, b, dxfattribs={"layer": "HOUSING"})
        pl = msp.add_lwpolyline([(0, 0), (10, 0), (10, 10), (0, 10), (0, gap)],
                                dxfattribs={"layer": "HOUSING"})
        if order != "before":
            line = msp.add_line(a, b, dxfattribs={"layer": "HOUSING"})
        path = tmp_path / f"dup_{order}_{gap}.dxf"
        doc.saveas(path)
        d = cadbridge.load(path)
        layer = d.layer("HOUSING")
        told = [w for w in d.warnings if "draws the same" in w]
        assert len(told) == 1, d.warnings
        copy, first = (line, pl) if order != "before" else (pl, line)
        assert (f"layer HOUSING: handle {copy.dxf.handle}" in told[0]
                and f"as handle {first.dxf.handle}" in told[0]), told[0]
        gaps = [w for w in d.warnings if "nearly closes" in w]
        if gap == 0.0:
            assert len(layer.loops) == 1 and not gaps, d.warnings
            assert layer.loops[0].area == pytest.approx(100 * MM**2, rel=1e-12)
        else:
            assert len(gaps) == 1 and "gap of 0.01 mm at (0, 0.005) mm" in gaps[0], d.warnings


def test_an_outline_copied_onto_itself_is_one_loop(tmp_path):
    """A fill outline copied in place (Ctrl-C Ctrl-V at the same point) gave "2 closed loops"
    without saying they were the same outline: now one loop, and the copy named with its pieces."""
    doc = _doc()
    msp = doc.modelspace()
    pts = [(0, 0), (30, 0), (30, 20), (0, 20)]
    first = msp.add_lwpolyline(pts, close=True, dxfattribs={"layer": "FILL"})
    again = msp.add_lwpolyline(pts, close=True, dxfattribs={"layer": "FILL"})
    path = tmp_path / "copied.dxf"
    doc.saveas(path)
    d = cadbridge.load(path)
    assert len(d.layer("FILL").loops) == 1
    assert d.layer("FILL").loops[0].area == pytest.approx(600 * MM**2, rel=1e-12)
    told = [w for w in d.warnings if "draws the same" in w]
    assert told == [f"{d.path}: layer FILL: handle {again.dxf.handle} draws the same LWPOLYLINE as "
                    f"handle {first.dxf.handle} (4 pieces); the copy is left out (of the layer's "
                    f"outlines, and of its walls: a wall drawn twice would push seeds with twice "
                    f"its stiffness)"]


def test_a_block_placed_on_a_frozen_layer_is_left_out(tmp_path):
    """An old wheel kept as a block reference on a frozen layer (a 60 mm circle and a line, both
    on WHEEL inside the block) became part of the wheel, though CAD shows none of it: freezing
    the reference's layer hides the whole reference, whatever layers its content is on. It is
    now skipped and named; a reference on a layer that is only off keeps its content on other
    layers (CAD shows that), and one nested in a block on a thawed layer is hidden the same way."""
    doc = _doc()
    doc.layers.add("OLD_VARIANT").freeze()
    doc.layers.add("SPARE").off()
    old = doc.blocks.new("OLD_WHEEL")
    old.add_circle((0, 0), 30, dxfattribs={"layer": "WHEEL"})
    old.add_line((0, 0), (30, 0), dxfattribs={"layer": "WHEEL"})
    outer = doc.blocks.new("OUTER")
    nested = outer.add_blockref("OLD_WHEEL", (0, 0), dxfattribs={"layer": "OLD_VARIANT"})
    msp = doc.modelspace()
    msp.add_circle((0, 0), 50, dxfattribs={"layer": "WHEEL"})
    frozen = msp.add_blockref("OLD_WHEEL", (100, 0), dxfattribs={"layer": "OLD_VARIANT"})
    msp.add_blockref("OLD_WHEEL", (200, 0), dxfattribs={"layer": "SPARE"})
    msp.add_blockref("OUTER", (300, 0), dxfattribs={"layer": "HOUSING"})
    path = tmp_path / "frozen_insert.dxf"
    doc.saveas(path)
    d = cadbridge.load(path)
    wheel = d.layer("WHEEL")
    # the 50 mm wheel, and the block's content placed at x = 200 mm by the reference on SPARE
    assert sorted(round(a.radius / MM, 9) for a in wheel.arcs) == [30.0, 50.0]
    assert [round(a.center[0] / MM, 9) for a in wheel.arcs if a.radius < 40 * MM] == [200.0]
    assert len(wheel.segments) == 1 and wheel.segments[0].p0[0] == pytest.approx(200 * MM)
    told = [w for w in d.warnings if "frozen layer" in w]
    assert told == [
        f"{path}: INSERT handle {frozen.dxf.handle}: block 'OLD_WHEEL' is placed on frozen layer "
        f"OLD_VARIANT, so CAD shows none of it; skipped (thaw the layer in CAD if it is part of "
        f"the meter)",
        f"{path}: INSERT handle {msp.query('INSERT')[-1].dxf.handle}/{nested.dxf.handle}: block "
        f"'OLD_WHEEL' is placed on frozen layer OLD_VARIANT, so CAD shows none of it; skipped "
        f"(thaw the layer in CAD if it is part of the meter)"], d.warnings
    assert d.skipped["INSERT"] == 2


def test_a_layer_drawn_in_paper_space_is_told_where_it_is(tmp_path):
    """The meter drawn in a layout, with only a border and a note in model space: the scene's
    wheel layer "holds no wall geometry (nothing)", though it held 3 pieces in Layout1. The
    message now says they are in paper space and what to do; a layer with a note in model space
    and lines in paper space says both."""
    from modeler.checks import _missing_layer
    from modeler.errors import SceneError

    doc = _doc()
    doc.layers.add("WHEEL")
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (300, 0), (300, 200), (0, 200)], close=True,
                       dxfattribs={"layer": "BORDER"})
    msp.add_text("note", dxfattribs={"layer": "HOPPER"})
    paper = doc.layouts.get("Layout1")
    paper.add_circle((0, 0), 50, dxfattribs={"layer": "WHEEL"})
    paper.add_line((0, 0), (10, 0), dxfattribs={"layer": "WHEEL"})
    paper.add_arc((0, 0), 40, 0, 90, dxfattribs={"layer": "WHEEL"})
    paper.add_line((0, 0), (10, 0), dxfattribs={"layer": "HOPPER"})
    path = tmp_path / "paper.dxf"
    doc.saveas(path)
    d = cadbridge.load(path)
    assert list(d.layers) == ["BORDER"]
    assert d.empty_layers["WHEEL"] == ("nothing in model space; 3 entities in paper space (layout "
                                       "Layout1), which cadbridge does not read: move them to model "
                                       "space in CAD")
    assert d.empty_layers["HOPPER"].startswith("1 TEXT in model space; 1 entity in paper space ")
    with pytest.raises(SceneError) as err:
        _missing_layer("s.toml", "parts.wheel.layers", "wheel", d, path)
    assert "3 entities in paper space (layout Layout1)" in str(err.value)


def test_an_associative_hatch_is_counted_without_advice(tmp_path):
    """A hatch tied to a housing outline that is drawn (an associative hatch) got the advice to
    explode it into lines, which would draw the outline twice; a hatch with no outline of its
    own keeps the warning."""
    doc = _doc()
    msp = doc.modelspace()
    pts = [(0, 0), (30, 0), (30, 20), (0, 20)]
    msp.add_lwpolyline(pts, close=True, dxfattribs={"layer": "HOUSING"})
    tied = msp.add_hatch(dxfattribs={"layer": "HOUSING"})
    tied.paths.add_polyline_path(pts, is_closed=True)
    tied.dxf.associative = 1
    loose = msp.add_hatch(dxfattribs={"layer": "HOUSING"})
    loose.paths.add_polyline_path([(50, 0), (60, 0), (60, 10)], is_closed=True)
    path = tmp_path / "hatch.dxf"
    doc.saveas(path)
    d = cadbridge.load(path)
    told = [w for w in d.warnings if "HATCH" in w]
    assert len(told) == 1 and f"1 HATCH entity (handle {loose.dxf.handle}) skipped" in told[0], told
    assert d.skipped["HATCH"] == 2 and len(d.layer("HOUSING").loops) == 1
