"""Chains, loops and near-gaps, on drawings whose topology and areas are known by construction."""

import math
import random

import numpy as np
import pytest

import cadbridge
from cad_fixtures import new_doc, save
from cadbridge.chains import build_chains
from cadbridge.primitives import Segment, Source, make_arc

MM = 1e-3
SRC = Source("L", "0", "TEST")


def _square(msp, x0, y0, s, layer, gap=0.0, reverse=(), order=(0, 1, 2, 3)):
    """Four LINEs of a square; edge k reversed if k in `reverse`; the last corner opened by
    `gap` (the fourth line ends short of the start)."""
    p = [(x0, y0), (x0 + s, y0), (x0 + s, y0 + s), (x0, y0 + s)]
    edges = [(p[0], p[1]), (p[1], p[2]), (p[2], p[3]), (p[3], (x0, y0 + gap))]
    for k in order:
        a, b = edges[k]
        if k in reverse:
            a, b = b, a
        msp.add_line(a, b, dxfattribs={"layer": layer})


def test_square_in_any_order_and_direction_is_one_loop(tmp_path):
    doc = new_doc(4)
    _square(doc.modelspace(), 0, 0, 10, "SQ", reverse=(1, 3), order=(2, 0, 3, 1))
    layer = cadbridge.load(save(doc, tmp_path)).layer("SQ")
    assert len(layer.loops) == 1 and not layer.chains and not layer.near_gaps
    assert layer.loops[0].area == pytest.approx(100 * MM**2, rel=1e-12)
    c = layer.closed_chains[0]
    assert c.closed and len(c.primitives) == 4 and c.length == pytest.approx(40 * MM)


def test_stadium_of_lines_and_reversed_arcs(tmp_path):
    """Two lines and two ARCs (always CCW in DXF, so one of them runs against the chain): area
    π r² + 2 r L, within the polygon's chord tolerance."""
    doc = new_doc(4)
    msp = doc.modelspace()
    r, L = 5.0, 20.0
    msp.add_line((0, -r), (L, -r), dxfattribs={"layer": "ST"})
    msp.add_line((L, r), (0, r), dxfattribs={"layer": "ST"})
    msp.add_arc((L, 0), r, -90, 90, dxfattribs={"layer": "ST"})
    msp.add_arc((0, 0), r, 90, 270, dxfattribs={"layer": "ST"})
    layer = cadbridge.load(save(doc, tmp_path)).layer("ST")
    assert len(layer.loops) == 1
    exact = (math.pi * r * r + 2 * r * L) * MM**2
    assert layer.loops[0].area == pytest.approx(exact, abs=layer.length * 1e-6)
    assert layer.loops[0].area < exact  # inscribed chords
    assert layer.loops[0].is_valid


def test_nested_loops_and_circle(tmp_path):
    doc = new_doc(4)
    msp = doc.modelspace()
    _square(msp, 0, 0, 30, "N")
    _square(msp, 10, 10, 10, "N")
    msp.add_circle((15, 15), 2, dxfattribs={"layer": "N"})
    layer = cadbridge.load(save(doc, tmp_path)).layer("N")
    areas = sorted(p.area / MM**2 for p in layer.loops)
    assert areas[1:] == pytest.approx([100, 900], rel=1e-12)
    assert areas[0] == pytest.approx(4 * math.pi, abs=4 * math.pi * 1e-3)  # perimeter · chord tol


def test_near_gap_reported_with_location_and_size(tmp_path):
    doc = new_doc(4)
    _square(doc.modelspace(), 0, 0, 10, "G", gap=0.2)
    path = save(doc, tmp_path)
    d = cadbridge.load(path)
    layer = d.layer("G")
    assert not layer.loops and len(layer.chains) == 1
    assert len(layer.near_gaps) == 1
    g = layer.near_gaps[0]
    assert g.size == pytest.approx(0.2 * MM)
    np.testing.assert_allclose(g.location, [0, 0.1 * MM], atol=1e-12)
    assert any("layer G: gap of 0.2 mm at (0, 0.1) mm" in w and path in w for w in d.warnings)


def test_gap_within_tolerance_closes_and_large_gap_is_not_near(tmp_path):
    doc = new_doc(4)
    msp = doc.modelspace()
    _square(msp, 0, 0, 10, "TINY", gap=1e-4)  # 0.1 µm < gap_tol 1 µm
    _square(msp, 0, 0, 10, "WIDE", gap=2.0)  # 2 mm > near_gap_tol 0.5 mm
    d = cadbridge.load(save(doc, tmp_path))
    assert len(d.layer("TINY").loops) == 1 and not d.layer("TINY").near_gaps
    assert not d.layer("WIDE").loops and not d.layer("WIDE").near_gaps
    # the tolerances are parameters
    d2 = cadbridge.load(save(doc, tmp_path, "b.dxf"), gap_tol=1e-8, near_gap_tol=3e-3)
    assert not d2.layer("TINY").loops and len(d2.layer("TINY").near_gaps) == 1
    assert len(d2.layer("WIDE").near_gaps) == 1


def test_gap_between_two_chains(tmp_path):
    doc = new_doc(4)
    msp = doc.modelspace()
    msp.add_line((0, 0), (10, 0), dxfattribs={"layer": "T"})
    msp.add_line((10.3, 0), (20, 5), dxfattribs={"layer": "T"})
    layer = cadbridge.load(save(doc, tmp_path)).layer("T")
    assert len(layer.chains) == 2 and len(layer.near_gaps) == 1
    assert layer.near_gaps[0].size == pytest.approx(0.3 * MM)


def test_figure_eight_and_square_with_tail():
    """Junctions: two squares sharing a corner are two loops; a square with a tail at a
    corner is one loop and one open chain."""
    def seg(a, b):
        return Segment(np.array(a) * MM, np.array(b) * MM, SRC)

    eight = [seg((0, 0), (1, 0)), seg((1, 0), (1, 1)), seg((1, 1), (0, 1)), seg((0, 1), (0, 0)),
             seg((0, 0), (-1, 0)), seg((-1, -1), (-1, 0)), seg((0, -1), (-1, -1)),
             seg((0, 0), (0, -1))]
    random.Random(1).shuffle(eight)
    closed, open_chains, _ = build_chains(eight, "L")
    assert len(closed) == 2 and not open_chains
    assert sorted(len(c.primitives) for c in closed) == [4, 4]
    from cadbridge.chains import chain_polygon

    for c in closed:  # each loop is walked continuously: a valid unit square
        poly, valid = chain_polygon(c)
        assert valid and poly.area == pytest.approx(MM**2, rel=1e-12)
        pts = c.points()
        assert np.hypot(*np.diff(pts, axis=0).T).max() == pytest.approx(MM)
    tail = [seg((0, 0), (1, 0)), seg((1, 0), (1, 1)), seg((1, 1), (0, 1)), seg((0, 1), (0, 0)),
            seg((1, 1), (3, 2))]
    for order in ([0, 1, 2, 3, 4], [4, 2, 0, 3, 1]):
        closed, open_chains, _ = build_chains([tail[k] for k in order], "L")
        assert len(closed) == 1 and len(closed[0].primitives) == 4
        assert len(open_chains) == 1 and open_chains[0].primitives == (tail[4],)


def test_layers_never_chain_together(tmp_path):
    doc = new_doc(4)
    msp = doc.modelspace()
    msp.add_line((0, 0), (10, 0), dxfattribs={"layer": "A"})
    msp.add_line((10, 0), (0, 5), dxfattribs={"layer": "B"})
    msp.add_line((0, 5), (0, 0), dxfattribs={"layer": "B"})
    d = cadbridge.load(save(doc, tmp_path))
    assert not d.layer("A").loops and not d.layer("B").loops


def test_random_polygon_pieces_shuffled_and_flipped():
    """A regular 12-gon whose edges alternate lines and arcs, shuffled and randomly reversed:
    one loop whose area is that of the construction."""
    rng = random.Random(7)
    n, R = 12, 0.02
    pts = [np.array([R * math.cos(2 * math.pi * k / n), R * math.sin(2 * math.pi * k / n)])
           for k in range(n)]
    prims = []
    exact = 0.5 * n * R * R * math.sin(2 * math.pi / n)
    for k in range(n):
        a, b = pts[k], pts[(k + 1) % n]
        if k % 2:
            prims.append(Segment(a, b, SRC) if rng.random() < 0.5 else Segment(b, a, SRC))
        else:  # outward arc through the chord: centre at the origin side, span 2·asin(c/2ρ)
            rho = 0.03
            chord = np.linalg.norm(b - a)
            mid = 0.5 * (a + b)
            h = math.sqrt(rho * rho - chord * chord / 4)
            c = mid - h * mid / np.linalg.norm(mid)
            a0 = math.atan2(*(a - c)[::-1])
            half = math.asin(chord / 2 / rho)
            prims.append(make_arc(c, rho, a0, a0 + 2 * half, SRC))
            exact += rho * rho / 2 * (2 * half - math.sin(2 * half))
    rng.shuffle(prims)
    closed, open_chains, gaps = build_chains(prims, "L")
    assert len(closed) == 1 and not open_chains and not gaps
    from cadbridge.chains import chain_polygon

    poly, valid = chain_polygon(closed[0])
    assert valid
    assert poly.area == pytest.approx(exact, abs=closed[0].length * 1e-6)
