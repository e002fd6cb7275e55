"""Helpers for the cadbridge tests: DXF fixtures built with ezdxf, and independent references.

The references never call cadbridge: curves are sampled from their construction (centre, radius,
angles, block transforms) with plain numpy, so a test compares the importer against geometry known
from how the drawing was made.
"""

from __future__ import annotations

import math

import ezdxf
import numpy as np

__all__ = [
    "new_doc",
    "save",
    "arc_points",
    "ellipse_points",
    "polyline_length",
    "box_of",
    "xform",
    "rot",
    "ezdxf_path_points",
    "bulge_polygon_area",
    "bulge_arc_ref",
    "hausdorff",
]


def new_doc(units: int | None = 4):
    """A new R2018 document with `$INSUNITS` = units (None: leave the header variable out)."""
    doc = ezdxf.new("R2018")
    if units is None:
        if "$INSUNITS" in doc.header:
            del doc.header["$INSUNITS"]
    else:
        doc.units = units
    return doc


def save(doc, tmp_path, name: str = "drawing.dxf") -> str:
    path = tmp_path / name
    doc.saveas(path)
    return str(path)


def arc_points(c, r, a0, a1, n=20001) -> np.ndarray:
    """(n, 2) points of the CCW circular arc from angle a0 to a1 [rad] (a1 > a0)."""
    t = np.linspace(a0, a1, n)
    return np.column_stack([c[0] + r * np.cos(t), c[1] + r * np.sin(t)])


def ellipse_points(c, major, ratio, t0, t1, n=20001, minor=None) -> np.ndarray:
    """(n, 2) points c + major cos t + minor sin t, t in [t0, t1]; minor defaults to
    ratio·rot90(major)."""
    major = np.asarray(major, float)
    if minor is None:
        minor = ratio * np.array([-major[1], major[0]])
    t = np.linspace(t0, t1, n)[:, None]
    return np.asarray(c, float) + np.cos(t) * major + np.sin(t) * np.asarray(minor, float)


def polyline_length(pts) -> float:
    pts = np.asarray(pts)
    return float(np.hypot(*np.diff(pts, axis=0).T).sum())


def box_of(*arrays) -> np.ndarray:
    p = np.vstack(arrays)
    return np.array([p[:, 0].min(), p[:, 1].min(), p[:, 0].max(), p[:, 1].max()])


def rot(deg: float) -> np.ndarray:
    a = math.radians(deg)
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def xform(pts, insert=(0.0, 0.0), sx=1.0, sy=1.0, rotation=0.0) -> np.ndarray:
    """Apply a DXF INSERT transform (scale, then rotate [deg], then move) to (K, 2) points."""
    pts = np.asarray(pts, float) * np.array([sx, sy])
    return pts @ rot(rotation).T + np.asarray(insert, float)


def ezdxf_path_points(entity, tol=1e-5) -> np.ndarray:
    """(K, 2) WCS points on the true curve of an ARC, CIRCLE, ELLIPSE (ezdxf's own `flattening`,
    which applies the OCS itself) or, for LWPOLYLINE / POLYLINE, of its pieces in order (ezdxf's
    `virtual_entities`, each ARC piece flattened and oriented to follow the polyline): an
    independent reference for the importer's OCS conversion."""
    t = entity.dxftype()
    if t in ("ARC", "CIRCLE", "ELLIPSE"):
        return np.array([(v.x, v.y) for v in entity.flattening(tol)])
    if t == "LWPOLYLINE":
        verts = [(v.x, v.y) for v in entity.vertices_in_wcs()]
    else:
        verts = [(v.x, v.y) for v in entity.points_in_wcs()]
    out = []
    for k, piece in enumerate(entity.virtual_entities()):
        if piece.dxftype() == "LINE":
            pts = np.array([(piece.dxf.start.x, piece.dxf.start.y),
                            (piece.dxf.end.x, piece.dxf.end.y)])
        else:
            pts = np.array([(v.x, v.y) for v in piece.flattening(tol)])
        if np.hypot(*(pts[-1] - verts[k])) < np.hypot(*(pts[0] - verts[k])):
            pts = pts[::-1]  # ezdxf returns CW bulge arcs reversed
        out.append(pts)
    return np.vstack(out)


def bulge_arc_ref(p0, p1, b):
    """(centre, r, a0, a1) of the CCW circle arc of a polyline piece p0 → p1 with bulge b > 0,
    worked by hand: included angle θ = 4·atan(b), r = (c/2)/sin(θ/2), the centre on the left of
    the chord at distance r·cos(θ/2). (For b < 0 use bulge_arc_ref(p1, p0, -b).)"""
    assert b > 0
    theta = 4 * math.atan(b)
    chord = math.dist(p0, p1)
    r = chord / 2 / math.sin(theta / 2)
    mid = np.add(p0, p1) / 2
    d = np.subtract(p1, p0) / chord
    c = mid + r * math.cos(theta / 2) * np.array([-d[1], d[0]])
    a0 = math.atan2(p0[1] - c[1], p0[0] - c[0])
    return c, r, a0, a0 + theta


def bulge_polygon_area(verts) -> float:
    """Area of a closed polyline [(x, y, bulge)] worked by hand: shoelace of the vertices plus,
    per bulged piece, the circular segment r²/2·(θ - sin θ) (θ = 4·atan|b|), added where the arc
    bulges outward (bulge sign equal to the polygon's orientation) and subtracted otherwise."""
    xy = np.array([(x, y) for x, y, _ in verts], float)
    x, y = xy[:, 0], xy[:, 1]
    signed = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    orient = 1.0 if signed > 0 else -1.0
    area = abs(signed)
    n = len(verts)
    for i, (_, _, b) in enumerate(verts):
        if b == 0:
            continue
        chord = float(np.hypot(*(xy[(i + 1) % n] - xy[i])))
        theta = 4 * math.atan(abs(b))
        r = chord / 2 / math.sin(theta / 2)
        seg = r * r / 2 * (theta - math.sin(theta))
        # a CCW piece (b > 0) of a CCW polygon runs on the right of its chord: outside
        area += seg if (b > 0) == (orient > 0) else -seg
    return area


def hausdorff(a, b) -> float:
    """Symmetric Hausdorff distance between two polylines (K, 2) / (L, 2): the largest distance
    of a vertex of one to the other polyline (vertex-to-segment, not vertex-to-vertex)."""
    import shapely

    a, b = np.asarray(a, float), np.asarray(b, float)
    la, lb = shapely.LineString(a), shapely.LineString(b)
    return float(max(shapely.distance(shapely.points(a), lb).max(),
                     shapely.distance(shapely.points(b), la).max()))
