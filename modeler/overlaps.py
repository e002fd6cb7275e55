"""Walls of one part drawn over each other: the second drawing of a stretch is cut out.

Two walls in one place push a seed with twice the stiffness (and twice the friction), with no sign
in the drawing. `modeler.compile` drops exact copies first (same ends, same arc); this module takes
the rest: a line drawn over part of another collinear line, a short line lying on a long one, an
arc over part of another arc of the same circle (or an elliptic arc of the same ellipse). The first
primitive in the part's order (its layers as the scene lists them; within a layer, segments, then
arcs, then elliptic arcs, each in drawing order) keeps the stretch; a later one keeps only what no
earlier one covers, as 0, 1 or 2 pieces with the later primitive's own source.

Tolerances [m]: ``LINE_TOL`` = 1e-7 (a segment's ends within this of another's line are on it;
the cut ends are snapped to the earlier segment's ends, so the joints are exact), ``CURVE_TOL`` =
2.5e-8 (centres, radii and axes of two arcs equal to this; the cut ends then lie within
``solver.walls.JOINT_TOL`` = 1e-7 of the earlier arc's ends, which the engine joins). A piece
shorter than ``LINE_TOL`` is dropped.
"""

from __future__ import annotations

import math

import numpy as np

from cadbridge.primitives import TWO_PI, Segment, make_arc, make_elliptic_arc

__all__ = ["trim_overlaps", "LINE_TOL", "CURVE_TOL"]

LINE_TOL = 1e-7
CURVE_TOL = 2.5e-8


def _subtract(intervals, lo, hi, min_len):
    """``intervals`` (sorted, disjoint [a, b] lists with tags) minus [lo, hi]; returns
    (new intervals, length removed). Each interval is (a, b, a_point, b_point): the points are the
    snapped world ends or None (then the piece's own parametrisation gives them)."""
    out, removed = [], 0.0
    for a, b, pa, pb in intervals:
        cut_lo, cut_hi = max(a, lo[0]), min(b, hi[0])
        if cut_hi - cut_lo <= min_len:
            out.append((a, b, pa, pb))
            continue
        removed += cut_hi - cut_lo
        if cut_lo - a > min_len:
            out.append((a, cut_lo, pa, lo[1] if cut_lo == lo[0] else None))
        if b - cut_hi > min_len:
            out.append((cut_hi, b, hi[1] if cut_hi == hi[0] else None, pb))
    return out, removed


def _segment_cover(seg, other):
    """The stretch [lo, hi] [m along seg from p0] of segment ``seg`` that ``other`` covers, each
    end with the world point to snap to; None if they are not collinear or do not meet."""
    d = seg.p1 - seg.p0
    length = float(math.hypot(d[0], d[1]))
    u = d / length
    out = []
    for p in (other.p0, other.p1):
        r = p - seg.p0
        if abs(u[0] * r[1] - u[1] * r[0]) > LINE_TOL:
            return None
        out.append((float(u @ r), p))
    (s0, p0), (s1, p1) = sorted(out, key=lambda e: e[0])
    if s1 <= LINE_TOL or s0 >= length - LINE_TOL:
        return None
    lo = (s0, p0) if s0 > 0.0 else (0.0, None)
    hi = (s1, p1) if s1 < length else (length, None)
    return lo, hi


def _same_carrier(a, b) -> tuple[bool, float]:
    """Whether arcs / elliptic arcs ``a`` and ``b`` lie on one circle or ellipse, and the shift to
    add to b's angles to express them in a's parametrisation (π for an ellipse whose major vector
    points the other way)."""
    if type(a) is not type(b) or float(np.hypot(*(a.center - b.center))) > CURVE_TOL:
        return False, 0.0
    if type(a).__name__ == "Arc":
        return abs(a.radius - b.radius) <= CURVE_TOL, 0.0
    if abs(a.b - b.b) > CURVE_TOL:
        return False, 0.0
    if float(np.hypot(*(a.major - b.major))) <= CURVE_TOL:
        return True, 0.0
    if float(np.hypot(*(a.major + b.major))) <= CURVE_TOL:
        return True, math.pi
    return False, 0.0


def _curve_covers(arc, other, shift):
    """The stretches [lo, hi] of ``arc``'s span (angle offsets from arc.start [rad]) that ``other``
    covers: up to two, since other's span may wrap past arc's start."""
    a = math.fmod(other.start + shift - arc.start, TWO_PI)
    if a < 0.0:
        a += TWO_PI
    span_o = other.end - other.start
    out = []
    for off in (a, a - TWO_PI):
        lo, hi = max(off, 0.0), min(off + span_o, arc.end - arc.start)
        if hi > lo:
            out.append(((lo, None), (hi, None)))
    return out


def _pieces(prim, intervals):
    """The primitives left of ``prim`` on the parameter intervals (see ``_subtract``)."""
    out = []
    if isinstance(prim, Segment):
        length = prim.length
        for a, b, pa, pb in intervals:
            p0 = pa if pa is not None else prim.point_at(a / length)
            p1 = pb if pb is not None else prim.point_at(b / length)
            out.append(Segment(p0, p1, prim.source))
        return out
    for a, b, _, _ in intervals:
        if type(prim).__name__ == "Arc":
            piece = make_arc(prim.center, prim.radius, prim.start + a, prim.start + b, prim.source)
        else:
            piece = make_elliptic_arc(prim.center, prim.major, prim.ratio, prim.start + a, prim.start + b,
                                      prim.source)
        if piece is not None:
            out.append(piece)
    return out


def _metres(prim, intervals) -> float:
    """Length [m] of ``prim`` over its parameter intervals (``_subtract``'s)."""
    if isinstance(prim, Segment):
        return sum(b - a for a, b, _, _ in intervals)
    if type(prim).__name__ == "Arc":
        return prim.radius * sum(b - a for a, b, _, _ in intervals)
    return sum(prim.length_between(prim.start + a, prim.start + b) for a, b, _, _ in intervals)


def trim_overlaps(prims, layers):
    """Cut out of each primitive what earlier primitives of the same part already cover.

    Args:
        prims: the part's primitives in drawing order (exact copies already dropped).
        layers: the layer name of each.

    Returns:
        (kept primitives, their layers, overlaps): ``overlaps`` maps (layer, handle, entity, earlier
        handle, earlier layer) to the metres of wall cut out.
        A primitive untouched is returned as the same object.
    """
    import shapely

    n = len(prims)
    if n < 2:
        return list(prims), list(layers), {}
    boxes = np.array([p.bbox() for p in prims])
    pad = LINE_TOL
    tree = shapely.STRtree(shapely.box(boxes[:, 0] - pad, boxes[:, 1] - pad, boxes[:, 2] + pad,
                                       boxes[:, 3] + pad))
    q = tree.query(shapely.box(boxes[:, 0], boxes[:, 1], boxes[:, 2], boxes[:, 3]), predicate="intersects")
    earlier = [[] for _ in range(n)]
    for j, i in zip(q[0], q[1]):
        if i < j:
            earlier[int(j)].append(int(i))
    kept = [[p] for p in prims]  # the pieces left of each primitive
    overlaps = {}
    for j, prim in enumerate(prims):
        if not earlier[j]:
            continue
        is_seg = isinstance(prim, Segment)
        if is_seg:
            full = prim.length
            scale = 1.0
        else:  # the parameter tolerance from the larger radius (the least length per radian)
            full = prim.end - prim.start
            scale = prim.radius if type(prim).__name__ == "Arc" else prim.a
        intervals = [(0.0, full, None, None)]
        min_len = LINE_TOL / scale
        for i in sorted(earlier[j]):
            removed = 0.0
            before = intervals
            for piece in kept[i]:
                if is_seg != isinstance(piece, Segment):
                    continue
                if is_seg:
                    cover = _segment_cover(prim, piece)
                    covers = [] if cover is None else [cover]
                else:
                    same, shift = _same_carrier(prim, piece)
                    covers = _curve_covers(prim, piece, shift) if same else []
                for lo, hi in covers:
                    intervals, cut = _subtract(intervals, lo, hi, min_len)
                    removed += cut
            if removed > 0.0:
                src, other = prim.source, prims[i].source
                key = (layers[j], src.handle, src.entity, other.handle, layers[i])
                overlaps[key] = overlaps.get(key, 0.0) + _metres(prim, before) - _metres(prim, intervals)
        if len(intervals) == 1 and intervals[0][:2] == (0.0, full):
            continue
        kept[j] = _pieces(prim, intervals)
    out_prims, out_layers = [], []
    for j in range(n):
        out_prims.extend(kept[j])
        out_layers.extend([layers[j]] * len(kept[j]))
    return out_prims, out_layers, overlaps
