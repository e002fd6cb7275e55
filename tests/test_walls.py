"""Particle–wall narrow phase (`solver.walls`) against dense-polygon references.

Reference (independent of the solver): the particle is a dense shapely polygon (tests/naive.py), the
wall a dense polyline of its exact curve. shapely gives the crossings of the full curve and decides
the paper's case (which crossings lie on the wall's span, whether the span reaches D, which wall end
lies inside the particle); each shapely point is then polished to ~1e-15 by numpy bisection on the
exact curves (a polygon alone is only ~1e-7 accurate, too coarse for a 1e-6 relative overlap check).
The contact geometry follows solver/walls.py's module docstring (paper §3, figures 5 and 6, with the
vertex ray cast from the centre's projection on the bisector — the paper's centre for a disc).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point

from naive import dense_support, implicit, polygon, polygon_points
from solver.model import WALL_ARC, WALL_ELLIPSE_ARC, WALL_SEGMENT
from solver.walls import _wall_bbox, _wall_contact, wall_bbox, wall_contact_batch

NPOLY = 4096  # particle polygon vertices
NCURVE = 8192  # conic polyline vertices
OV_REL = 1e-6  # relative overlap tolerance, smooth and vertex cases alike (after polishing)
NORMAL_RAD = 1e-5
POLY_RES = 5e-6  # relative overlap below which the 4096-gon cannot tell touching from apart (pointed/blocky tips)

SHAPES = [
    (2.0e-3, 2.0e-3, 2.0, 2.0),  # disc (analytic fast path)
    (3.0e-3, 1.5e-3, 2.0, 2.0),  # ellipse 2:1
    (4.0e-3, 1.0e-3, 2.0, 2.0),  # ellipse 1:4
    (2.5e-3, 1.8e-3, 4.0, 4.0),  # superellipse n = 4
    (2.0e-3, 1.6e-3, 10.0, 10.0),  # blocky n = 10
    (4.0e-3, 1.0e-3, 10.0, 10.0),  # blocky, aspect 1:4
    (3.0e-3, 1.5e-3, 3.0, 6.0),  # n1 != n2
    (2.0e-3, 1.2e-3, 1.5, 1.5),  # pointed n < 2
]


_POLY_CACHE: dict = {}


def _polygon(shape, pose):
    """Dense particle polygon (memoised: every check builds the same one several times)."""
    key = (tuple(float(v) for v in shape), tuple(float(v) for v in pose))
    if key not in _POLY_CACHE:
        if len(_POLY_CACHE) > 64:
            _POLY_CACHE.clear()
        _POLY_CACHE[key] = polygon(shape, pose, NPOLY)
    return _POLY_CACHE[key]


def _rot(th):
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s], [s, c]])


# ----------------------------------------------------------------------------------------------- curves
class Line:
    """Infinite line b + u t (u [m]); a wall is the span [u0, u1]."""

    periodic = False

    def __init__(self, b, t):
        self.b = np.asarray(b, float)
        self.t = np.asarray(t, float) / np.hypot(*t)

    def W(self, u):
        u = np.asarray(u, float)
        return self.b + u[..., None] * self.t

    def param(self, p):
        return float((np.asarray(p) - self.b) @ self.t)

    def polyline(self, u0, u1):
        return LineString(self.W(np.array([u0, u1])))

    def kind_params(self, u0, u1):
        p0, p1 = self.W(np.array([u0, u1]))
        return WALL_SEGMENT, [p0[0], p0[1], p1[0], p1[1], 0, 0, 0, 0]

    def inside_of(self, x):
        return None  # side by the particle centre

    def bisector_D(self, E, n):
        return 0.0


class Conic:
    """c + M cos u + m sin u (a circle when M ⟂ m, |M| = |m|); a wall is u in [a0, a1] CCW."""

    periodic = True

    def __init__(self, c, M, ratio=1.0, circle=False):
        self.c = np.asarray(c, float)
        self.M = np.asarray(M, float)
        self.m = ratio * np.array([-self.M[1], self.M[0]])
        self.circle = circle
        self.Ki = np.linalg.inv(np.column_stack([self.M, self.m]))

    def W(self, u):
        u = np.asarray(u, float)
        return self.c + np.cos(u)[..., None] * self.M + np.sin(u)[..., None] * self.m

    def dW(self, u):
        return -math.sin(u) * self.M + math.cos(u) * self.m

    def param(self, p):
        q = self.Ki @ (np.asarray(p) - self.c)
        return math.atan2(q[1], q[0])

    def polyline(self, u0, u1, n=NCURVE):
        full = (u0, u1) == (0.0, 2 * math.pi)
        if full and getattr(self, "_ring", None) is not None:
            return self._ring
        k = max(16, int(n * (u1 - u0) / (2 * math.pi)))
        line = LineString(self.W(np.linspace(u0, u1, k)))
        if full:
            self._ring = line
        return line

    def kind_params(self, u0, u1):
        a0 = u0 % (2 * math.pi)
        a1 = a0 + (u1 - u0)
        if self.circle:
            r = float(np.hypot(*self.M))
            ang = math.atan2(self.M[1], self.M[0])  # circle params are measured from the x axis
            a0 = (a0 + ang) % (2 * math.pi)
            a1 = a0 + (u1 - u0)
            return WALL_ARC, [self.c[0], self.c[1], r, a0, a1, 0, 0, 0]
        ratio = float(np.hypot(*self.m) / np.hypot(*self.M))
        return WALL_ELLIPSE_ARC, [self.c[0], self.c[1], self.M[0], self.M[1], ratio, a0, a1, 0]

    def inside_of(self, x):
        q = self.Ki @ (np.asarray(x) - self.c)
        return bool(q @ q < 1.0)

    def bisector_D(self, E, n):
        """t of the conic point on E + t n nearest the chord, on the wall side (closed form)."""
        qe = self.Ki @ (E - self.c)
        qn = self.Ki @ n
        a, b, c = qn @ qn, qe @ qn, qe @ qe - 1.0
        sq = math.sqrt(b * b - a * c)
        return (-b + sq) / a, (-b - sq) / a


def _bisect(f, lo, hi, iters=200):
    flo = f(lo)
    fhi = f(hi)
    assert flo * fhi <= 0.0, (flo, fhi)
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        if (fm < 0) == (flo < 0):
            lo, flo = mid, fm
        else:
            hi = mid
        if abs(hi - lo) <= 4e-16 * max(1.0, abs(lo)):
            break
    return 0.5 * (lo + hi)


def _F(shape, pose, p):
    return float(implicit(shape, pose, np.asarray(p, float)[None, :])[0])


def _ray_exit(shape, pose, o, d):
    big = 3.0 * math.hypot(shape[0], shape[1])
    return _bisect(lambda s: _F(shape, pose, o + s * d), 0.0, big)


def _points(geom):
    if geom.is_empty:
        return []
    return [np.array(g.coords[0]) for g in getattr(geom, "geoms", [geom])]


def n_crossings(pose, shape, curve):
    """Number of crossings of the particle polygon with the full curve."""
    return len(_points(_polygon(shape, pose).exterior.intersection(curve.polyline(0.0, 2 * math.pi))))


def full_chord(pose, shape, curve):
    """Crossings (uA, uB) of the particle with the full curve, polished; uA < uB, inside between."""
    poly = _polygon(shape, pose)
    size = max(shape[:2])
    if curve.periodic:
        full = curve.polyline(0.0, 2 * math.pi)
    else:
        u0 = curve.param(pose[:2])
        full = curve.polyline(u0 - 10 * size, u0 + 10 * size)
    pts = _points(poly.exterior.intersection(full))
    if len(pts) == 0:
        return None
    assert len(pts) == 2, f"expected 2 crossings, got {len(pts)}"
    g = lambda u: _F(shape, pose, curve.W(u))  # noqa: E731
    u1, u2 = sorted(curve.param(p) for p in pts)
    if curve.periodic and g(0.5 * (u1 + u2)) > 0:
        u1, u2 = u2, u1 + 2 * math.pi
    um = 0.5 * (u1 + u2)
    if g(um) >= 0:
        return None  # tangent to round-off: touching, zero overlap
    scale = (1.0 / max(np.hypot(*curve.M), 1e-300)) if curve.periodic else 1.0
    out = []
    for u, sgn in ((u1, -1.0), (u2, 1.0)):
        h = 1e-9 * size * scale
        while g(u + sgn * h) <= 0:
            h *= 2.0
        out.append(_bisect(g, um, u + sgn * h))
    uA, uB = out
    return uA, uB


def ref_contact(pose, shape, curve, span):
    """Reference (case, overlap, normal, point) for a particle and the wall curve[span]."""
    pose = np.asarray(pose, float)
    ch = full_chord(pose, shape, curve)
    if ch is None:
        return "apart", 0.0, None, None
    uA, uB = ch
    Ap, Bp = curve.W(uA), curve.W(uB)
    E = 0.5 * (Ap + Bp)
    t = (Bp - Ap) / np.hypot(*(Bp - Ap))
    n = np.array([t[1], -t[0]])
    inside = curve.inside_of(pose[:2])
    ref = (E - curve.c) if inside else (E - pose[:2])
    if n @ ref < 0:
        n = -n
    if curve.periodic:
        r1, r2 = curve.bisector_D(E, n)
        tD = r1 if inside else r2
    else:
        tD = 0.0
    D = E + tD * n
    tC = _ray_exit(shape, pose, E, n)
    poly = _polygon(shape, pose)
    wall = curve.polyline(*span)
    on_wall = _points(poly.exterior.intersection(wall))
    size = max(shape[:2])
    ends = [curve.W(span[0]), curve.W(span[1])]
    ends_in = [e for e in ends if poly.contains(Point(e))]
    if not on_wall and not ends_in:
        return "apart", 0.0, None, None
    if wall.distance(Point(D)) < 1e-9 * size or (curve.periodic and _on_span(curve.param(D), span)):
        return "face", tC - tD, n, E
    assert ends_in, "a crossing on the wall but no wall end inside the particle"
    V = min(ends_in, key=lambda e: np.hypot(*(e - D)))
    O = E + ((pose[:2] - E) @ n) * n
    m = (V - O) / np.hypot(*(V - O))
    s = _ray_exit(shape, pose, V, m)
    lam = -tD / (tC - tD)
    return "vertex", s, m, V + lam * s * m


def _on_span(u, span):
    a0, a1 = span
    return (u - a0) % (2 * math.pi) <= (a1 - a0)


def run_kernel(pose, shape, curve, span, tol=1e-10):
    kind, params = curve.kind_params(*span)
    ov, nrm, pt, ok = wall_contact_batch(np.asarray(pose, float), np.asarray(shape, float), kind, params, tol=tol)
    assert ok[0]
    return ov[0], nrm[0], pt[0]


def check(pose, shape, curve, span, expect=None):
    case, ov_r, n_r, p_r = ref_contact(pose, shape, curve, span)
    ov, n, p = run_kernel(pose, shape, curve, span)
    if expect is not None:
        assert case == expect, (case, expect)
    size = max(shape[:2])
    if case == "apart":
        # the inscribed polygon decides; a wall end within its resolution of the boundary may touch
        assert ov <= POLY_RES * size, f"reference apart, kernel overlap {ov}"
        return case, ov_r
    if ov_r <= POLY_RES * size and ov == 0.0:
        return case, ov_r
    assert ov > 0.0, f"reference {case} overlap {ov_r}, kernel apart"
    assert abs(ov - ov_r) <= OV_REL * ov_r + 1e-13 * size, (case, ov, ov_r, (ov - ov_r) / ov_r)
    ang = abs(math.atan2(n_r[0] * n[1] - n_r[1] * n[0], n_r @ n))
    assert ang <= NORMAL_RAD, (case, ang)
    assert np.hypot(*(p - p_r)) <= 1e-6 * size, (case, p, p_r)
    return case, ov_r


# ----------------------------------------------------------------------------------------------- placement
def place_line(shape, th_rel, depth, below, beta, xi):
    """Pose of a particle overlapping the line through the origin at angle beta by support depth."""
    t = np.array([math.cos(beta), math.sin(beta)])
    nu = np.array([-t[1], t[0]])
    th = th_rel + beta
    side = -1.0 if below else 1.0
    h, _ = dense_support(shape, th, -side * nu)
    c = xi * t + side * (h - depth) * nu
    return np.array([c[0], c[1], th])


def place_conic(shape, th, depth, curve, u, inside):
    """Pose near the conic point W(u), along its normal, with approximate overlap depth."""
    w = curve.W(u)
    d = curve.dW(u)
    nout = np.array([d[1], -d[0]]) / np.hypot(*d)
    # put the support point (its normal is the curve's) depth beyond the curve at W(u)
    if inside:
        _, p = dense_support(shape, th, nout)
        c = w + depth * nout - p
    else:
        _, p = dense_support(shape, th, -nout)
        c = w - depth * nout - p
    return np.array([c[0], c[1], th])


DEPTHS = (1e-4, 1e-2, 0.1)


def _curves():
    return {
        "segment": Line((0.0, 0.0), (math.cos(0.3), math.sin(0.3))),
        "arc": Conic((1e-3, -2e-3), (25e-3, 0.0), circle=True),
        "small_arc": Conic((0.0, 0.0), (6e-3, 0.0), circle=True),
        "ellipse": Conic((2e-3, 1e-3), (30e-3 * math.cos(0.4), 30e-3 * math.sin(0.4)), ratio=0.5),
    }


# ----------------------------------------------------------------------------------------------- tests
@pytest.mark.parametrize("shape", SHAPES)
def test_segment_face_both_sides(shape):
    rng = np.random.default_rng(1)
    curve = _curves()["segment"]
    size = max(shape[:2])
    for depth in DEPTHS:
        for _ in range(3):
            th = rng.uniform(0, 2 * np.pi)
            xi = rng.uniform(-1, 1) * size
            dep = depth * min(shape[:2])
            pose = place_line(shape, th, dep, False, 0.3, xi)
            span = (xi - 20 * size, xi + 20 * size)
            check(pose, shape, curve, span, "face")
            # mirror across the wall: same overlap, mirrored normal and point
            ref = np.diag([1.0, -1.0])
            R = _rot(0.3)
            Mr = R @ ref @ R.T
            mp = Mr @ pose[:2]
            mpose = np.array([mp[0], mp[1], 2 * 0.3 - pose[2]])
            # a mirrored superellipse is the same shape at angle 2 beta - theta (it is symmetric)
            ov, n, p = run_kernel(pose, shape, curve, span)
            ovm, nm, pm = run_kernel(mpose, shape, curve, span)
            assert abs(ovm - ov) <= 1e-9 * ov
            assert np.allclose(nm, Mr @ n, atol=1e-9)
            assert np.allclose(pm, Mr @ p, atol=1e-9 * size)


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("which", ["arc", "small_arc", "ellipse"])
@pytest.mark.parametrize("inside", [True, False], ids=["concave", "convex"])
def test_arc_face(shape, which, inside):
    rng = np.random.default_rng(2)
    curve = _curves()[which]
    done = 0
    for depth in DEPTHS:
        for _ in range(2):
            u = rng.uniform(0, 2 * np.pi)
            th = rng.uniform(0, 2 * np.pi)
            pose = place_conic(shape, th, depth * min(shape[:2]), curve, u, inside)
            if n_crossings(pose, shape, curve) != 2:
                continue  # a long / flat seed cutting a tight curve 4 times (documented limit)
            done += 1
            span = (u - 2.0, u + 2.0)
            check(pose, shape, curve, span, "face")
            check(pose, shape, curve, (0.0, 2 * math.pi), "face")
    assert done >= 3


@pytest.mark.parametrize("shape", [SHAPES[2], SHAPES[5], SHAPES[6]])
@pytest.mark.parametrize("which", ["arc", "ellipse"])
def test_arc_mirror_symmetry(shape, which):
    """Mirror the whole configuration across the conic's axis (u -> -u): mirrored normal and point."""
    rng = np.random.default_rng(9)
    curve = _curves()[which]
    al = math.atan2(curve.M[1], curve.M[0])
    Mr = _rot(al) @ np.diag([1.0, -1.0]) @ _rot(-al)
    for inside in (True, False):
        for _ in range(3):
            u = rng.uniform(0, 2 * np.pi)
            pose = place_conic(shape, rng.uniform(0, 6), 0.05 * min(shape[:2]), curve, u, inside)
            uA, uB = full_chord(pose, shape, curve) or (u - 0.1, u + 0.1)
            span = (uA + 0.3 * (uB - uA), uB + 1.0)  # one end inside the particle: a vertex contact
            mp = curve.c + Mr @ (pose[:2] - curve.c)
            mpose = np.array([mp[0], mp[1], 2 * al - pose[2]])
            ov, n, p = run_kernel(pose, shape, curve, span)
            ovm, nm, pm = run_kernel(mpose, shape, curve, (-span[1], -span[0]))
            assert ov > 0 and abs(ovm - ov) <= 1e-8 * ov
            assert np.allclose(nm, Mr @ n, atol=1e-8)
            assert np.allclose(pm, curve.c + Mr @ (p - curve.c), atol=1e-9 * max(shape[:2]))


def test_random_configurations():
    """Seeded random shapes, walls, sides, depths (gaps too) and spans against the reference."""
    rng = np.random.default_rng(10)
    curves = _curves()
    seen = {}
    for _ in range(160):
        A = rng.uniform(1e-3, 4e-3)
        B = A / rng.uniform(1, 4)
        n1 = float(rng.choice([1.3, 2, 3, 4, 7, 10]))
        n2 = n1 if rng.random() < 0.6 else float(rng.choice([1.5, 2, 4, 10]))
        if rng.random() < 0.2:
            B, n1, n2 = A, 2.0, 2.0
        shape = (A, B, n1, n2)
        which = str(rng.choice(["segment", "arc", "small_arc", "ellipse"]))
        curve = curves[which]
        depth = 10 ** rng.uniform(-6, -0.5) * min(A, B) * (1 if rng.random() < 0.7 else -1)
        th = rng.uniform(0, 2 * np.pi)
        if which == "segment":
            pose = place_line(shape, th, depth, bool(rng.integers(2)), 0.3, rng.uniform(-1, 1) * A)
        else:
            pose = place_conic(shape, th, depth, curve, rng.uniform(0, 2 * np.pi), bool(rng.integers(2)))
            if n_crossings(pose, shape, curve) > 2:
                continue
        ch = full_chord(pose, shape, curve)
        if ch is None:
            span = (-0.5, 0.5) if which == "segment" else (0.0, 2 * math.pi)
        else:
            uA, uB = ch
            lo, hi = sorted(uA + rng.uniform(-0.3, 1.3, 2) * (uB - uA))
            if rng.random() < 0.5:
                lo = uA - (0.5 if curve.periodic else 10 * A)
            if hi - lo < 1e-3 * (uB - uA):
                continue
            span = (lo, hi)
        case, _ = check(pose, shape, curve, span)
        seen[case] = seen.get(case, 0) + 1
    assert min(seen.get(k, 0) for k in ("apart", "face", "vertex")) >= 15, seen


def _chord_for(pose, shape, curve):
    ch = full_chord(pose, shape, curve)
    assert ch is not None
    return ch


# fractions of the chord where the wall end sits: < 0 apart (fig. a), ~0 just apart (fig. b),
# (0, ~0.5) short of the midpoint: vertex (fig. e), >= 0.5: face (figs. c, d)
END_FRACTIONS = [(-0.3, "apart"), (-1e-6, "apart"), (0.15, "vertex"), (0.4, "vertex"),
                 (0.6, "face"), (0.9, "face")]


@pytest.mark.parametrize("shape", SHAPES)
def test_segment_end_cases(shape):
    rng = np.random.default_rng(3)
    curve = _curves()["segment"]
    size = max(shape[:2])
    for depth in (1e-2, 0.1, 0.3):
        th = rng.uniform(0, 2 * np.pi)
        pose = place_line(shape, th, depth * min(shape[:2]), bool(rng.integers(2)), 0.3, 0.0)
        uA, uB = _chord_for(pose, shape, curve)
        for f, expect in END_FRACTIONS:
            end = uA + f * (uB - uA)
            # wall ending inside the chord from the B side, and (mirror) from the A side
            for span in ((uA - 10 * size, end), (uB - f * (uB - uA), uB + 10 * size)):
                case, _ = check(pose, shape, curve, span)
                if shape[0] == shape[1] and shape[2] == 2.0:
                    assert case == expect  # disc: the midpoint fraction is exactly 0.5
        # a short wall piece wholly inside the particle: vertex at the end nearer D (or face over D)
        check(pose, shape, curve, (uA + 0.1 * (uB - uA), uA + 0.3 * (uB - uA)), "vertex")
        check(pose, shape, curve, (uA + 0.3 * (uB - uA), uA + 0.7 * (uB - uA)))


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("which", ["arc", "ellipse"])
@pytest.mark.parametrize("inside", [True, False], ids=["concave", "convex"])
def test_arc_end_cases(shape, which, inside):
    rng = np.random.default_rng(4)
    curve = _curves()[which]
    for depth in (1e-2, 0.2):
        u = rng.uniform(0, 2 * np.pi)
        th = rng.uniform(0, 2 * np.pi)
        pose = place_conic(shape, th, depth * min(shape[:2]), curve, u, inside)
        if n_crossings(pose, shape, curve) != 2:
            continue  # documented limit: 4 crossings
        uA, uB = _chord_for(pose, shape, curve)
        for f, expect in END_FRACTIONS:
            end = uA + f * (uB - uA)
            for span in ((uA - 0.5, end), (uB - f * (uB - uA), uB + 0.5)):
                case, _ = check(pose, shape, curve, span)
                if shape[0] == shape[1] and shape[2] == 2.0 or expect == "apart":
                    assert case == expect
        check(pose, shape, curve, (uA + 0.1 * (uB - uA), uA + 0.3 * (uB - uA)), "vertex")


@pytest.mark.parametrize("shape", SHAPES)
def test_just_apart_and_far(shape):
    """A gap of 1e-6 of the size (and far away) is no contact for every wall kind and side."""
    rng = np.random.default_rng(5)
    size = max(shape[:2])
    curves = _curves()
    napart = 0
    for _ in range(4):
        th = rng.uniform(0, 2 * np.pi)
        for gap in (1e-6 * size, 0.5 * size):
            pose = place_line(shape, th, -gap, bool(rng.integers(2)), 0.3, 0.0)
            ov, _, _ = run_kernel(pose, shape, curves["segment"], (-5 * size, 5 * size))
            assert ov == 0.0
            for which in ("arc", "ellipse"):
                for inside in (True, False):
                    u = rng.uniform(0, 2 * np.pi)
                    pose = place_conic(shape, th, -gap, curves[which], u, inside)
                    # a flat seed can still cut a tighter concave curve elsewhere: the reference decides
                    if n_crossings(pose, shape, curves[which]) > 2:
                        continue
                    case, _ = check(pose, shape, curves[which], (u - 1.0, u + 1.0))
                    napart += case == "apart"
    assert napart >= 12


def test_disc_fast_paths_analytic():
    """Disc against a segment and a circle: hand-worked numbers."""
    r = 2e-3
    disc = (r, r, 2.0, 2.0)
    # segment y = 0, disc centre at (0, 1.5 mm): overlap 0.5 mm, normal -y, point (0, 0)
    ov, n, p, ok = wall_contact_batch([0.0, 1.5e-3, 0.7], disc, WALL_SEGMENT, [-1, 0, 1, 0, 0, 0, 0, 0])
    assert ok[0] and abs(ov[0] - 0.5e-3) < 1e-15 and np.allclose(n[0], [0, -1]) and np.allclose(p[0], [0, 0])
    # vertex: segment ending at x = 1 mm; centre (2 mm, 1 mm): end (1, 0) at distance sqrt(2) mm
    ov, n, p, ok = wall_contact_batch([2e-3, 1e-3, 0.0], disc, WALL_SEGMENT, [-1, 0, 1e-3, 0, 0, 0, 0, 0])
    assert abs(ov[0] - (r - math.sqrt(2) * 1e-3)) < 1e-15
    assert np.allclose(n[0], [-1 / math.sqrt(2), -1 / math.sqrt(2)]) and np.allclose(p[0], [1e-3, 0])
    # drum (concave) radius 10 mm, disc centre at 8.5 mm: overlap 0.5 mm, normal outward
    R = 10e-3
    ov, n, p, ok = wall_contact_batch([0.0, 8.5e-3, 0.0], disc, WALL_ARC, [0, 0, R, 0, np.pi, 0, 0, 0])
    assert abs(ov[0] - 0.5e-3) < 1e-15 and np.allclose(n[0], [0, 1])
    a = (8.5e-3**2 + r**2 - R**2) / (2 * 8.5e-3)  # radical line from the disc centre toward c (down)
    assert np.allclose(p[0], [0, 8.5e-3 - a], atol=1e-15)
    # wheel (convex) radius 10 mm, disc centre at 11.5 mm: overlap 0.5 mm, normal toward the centre
    ov, n, p, ok = wall_contact_batch([0.0, 11.5e-3, 0.0], disc, WALL_ARC, [0, 0, R, 0, np.pi, 0, 0, 0])
    assert abs(ov[0] - 0.5e-3) < 1e-15 and np.allclose(n[0], [0, -1])
    # the arc ends before the contact: apart
    ov, *_ = wall_contact_batch([0.0, 11.5e-3, 0.0], disc, WALL_ARC, [0, 0, R, np.pi, 1.5 * np.pi, 0, 0, 0])
    assert ov[0] == 0.0


def test_disc_fast_path_matches_general():
    """The analytic disc paths agree with the general superellipse path at n = 2 + 1e-9."""
    rng = np.random.default_rng(6)
    curves = _curves()
    for _ in range(20):
        r = 2e-3
        for which, kind_inside in (("segment", None), ("arc", True), ("arc", False)):
            curve = curves[which]
            if which == "segment":
                pose = place_line((r, r, 2, 2), 0.0, rng.uniform(1e-3, 0.3) * r, bool(rng.integers(2)), 0.3, 0.0)
                uA, uB = _chord_for(pose, (r, r, 2, 2), curve)
            else:
                u = rng.uniform(0, 2 * np.pi)
                pose = place_conic((r, r, 2, 2), 0.0, rng.uniform(1e-3, 0.3) * r, curve, u, kind_inside)
                uA, uB = _chord_for(pose, (r, r, 2, 2), curve)
            f = rng.uniform(-0.2, 1.2)
            span = (uA + f * (uB - uA), uB + (10 * r if which == "segment" else 0.5))
            o1, n1, p1 = run_kernel(pose, (r, r, 2.0, 2.0), curve, span)
            o2, n2, p2 = run_kernel(pose, (r, r, 2.0 + 1e-9, 2.0 + 1e-9), curve, span)
            assert abs(o1 - o2) <= 1e-7 * r
            if o1 > 1e-6 * r:
                assert np.allclose(n1, n2, atol=1e-6) and np.allclose(p1, p2, atol=1e-8 * r)


def _batch(poses, shape, curve, span):
    kind, params = curve.kind_params(*span)
    ov, n, _, ok = wall_contact_batch(np.asarray(poses), np.asarray(shape, float), kind, params)
    assert ok.all()
    return ov, n


def _turn(n):
    """Angle [rad] between consecutive unit normals."""
    return np.abs(np.arctan2(n[1:, 0] * n[:-1, 1] - n[1:, 1] * n[:-1, 0], np.sum(n[1:] * n[:-1], axis=1)))


@pytest.mark.parametrize("shape", [SHAPES[0], SHAPES[2], SHAPES[4], SHAPES[6]])
def test_continuity_off_segment_end(shape):
    """Slide a seed off a segment end: overlap Lipschitz, normal turns smoothly (bound below)."""
    size = max(shape[:2])
    curve = Line((0.0, 0.0), (1.0, 0.0))
    span = (-20 * size, 0.0)
    th = 0.6
    dx = 2e-3 * size
    xs = np.arange(-1.5 * size, 2.5 * size, dx)
    h, _ = dense_support(shape, th, (0.0, -1.0))
    depth = 0.05 * min(shape[:2])
    poses = np.column_stack([xs, np.full_like(xs, h - depth), np.full_like(xs, th)])
    ovs, nrm = _batch(poses, shape, curve, span)
    assert ovs[0] > 0 and ovs[-1] == 0.0
    # overlap changes by at most the distance moved (plus a small curvature allowance)
    assert np.max(np.abs(np.diff(ovs))) <= 1.5 * dx
    on = ovs > 1e-3 * depth
    both = on[1:] & on[:-1]
    # documented bound: the normal turns by at most 3 dx / |V - O| per step, and |V - O| is at least
    # the centre's distance behind the wall, h - depth
    assert np.max(_turn(nrm)[both]) <= 3 * dx / (h - depth)
    # the face -> vertex switch happened inside the sampled path (the test is not vacuous)
    assert np.max(_turn(nrm)[both]) > 0.0


@pytest.mark.parametrize("shape", [SHAPES[1], SHAPES[4]])
def test_continuity_polyline_corner(shape):
    """Seed sliding over a convex polyline corner (15° bend): each contact and their sum continuous."""
    size = max(shape[:2])
    bend = math.radians(15)
    c1 = Line((0.0, 0.0), (1.0, 0.0))
    c2 = Line((0.0, 0.0), (math.cos(-bend), math.sin(-bend)))
    walls = [(c1, (-30 * size, 0.0)), (c2, (0.0, 30 * size))]
    th = 0.3
    depth = 0.05 * min(shape[:2])
    dx = 2e-3 * size
    ss = np.arange(-2 * size, 2 * size, dx)
    poses = np.empty((len(ss), 3))
    for beta in (0.0, -bend):
        # the seed rides on wall 1 (beta = 0) for s < 0 and on wall 2 after the corner
        sel = (ss < 0) if beta == 0.0 else (ss >= 0)
        t = np.array([math.cos(beta), math.sin(beta)])
        nu = np.array([-t[1], t[0]])
        h, _ = dense_support(shape, th + beta, -nu)
        poses[sel, :2] = ss[sel, None] * t + (h - depth) * nu
        poses[sel, 2] = th + beta
    per = [_batch(poses, shape, c, sp) for c, sp in walls]
    tot = sum(ov[:, None] * n for ov, n in per)
    # the path itself jumps at s = 0 (the seed turns with the wall); skip the steps around it
    k0 = int(np.searchsorted(ss, 0.0))
    keep = np.ones(len(ss) - 1, bool)
    keep[max(k0 - 2, 0):k0 + 1] = False
    assert np.max(np.hypot(*np.diff(tot, axis=0).T)[keep]) <= 3 * dx
    for ov, n in per:
        assert np.max(np.abs(np.diff(ov))[keep]) <= 3 * dx
    # both walls touch the seed somewhere along the path, and at once near the corner
    assert (per[0][0] > 0).any() and (per[1][0] > 0).any() and ((per[0][0] > 0) & (per[1][0] > 0)).any()


def test_wall_bbox_against_dense_polyline():
    rng = np.random.default_rng(7)
    for _ in range(12):
        kind = int(rng.integers(3))
        a0 = rng.uniform(0, 2 * np.pi)
        a1 = a0 + rng.uniform(0.1, 2 * np.pi)
        if kind == 0:
            p = np.r_[rng.normal(size=4), np.zeros(4)]
            pts = p[:4].reshape(2, 2)
        elif kind == 1:
            p = np.array([*rng.normal(size=2), rng.uniform(0.1, 2), a0, a1, 0, 0, 0])
            u = np.linspace(a0, a1, 200001)
            pts = np.column_stack([p[0] + p[2] * np.cos(u), p[1] + p[2] * np.sin(u)])
        else:
            M = rng.normal(size=2)
            ratio = rng.uniform(0.1, 1)
            p = np.array([*rng.normal(size=2), *M, ratio, a0, a1, 0])
            u = np.linspace(a0, a1, 200001)
            m = ratio * np.array([-M[1], M[0]])
            pts = p[:2] + np.cos(u)[:, None] * M + np.sin(u)[:, None] * m
        box = wall_bbox(kind, p)[0]
        ref = np.r_[pts.min(axis=0), pts.max(axis=0)]
        assert np.allclose(box, ref, atol=1e-9), (kind, box, ref)
        assert np.allclose(_wall_bbox(kind, p), box)


def test_warm_start_matches_cold():
    rng = np.random.default_rng(8)
    curves = _curves()
    for shape in SHAPES:
        for which in ("segment", "arc", "ellipse"):
            curve = curves[which]
            if which == "segment":
                pose = place_line(shape, rng.uniform(0, 6), 0.02 * min(shape[:2]), False, 0.3, 0.0)
                span = (-0.1, 0.1)
            else:
                u = rng.uniform(0, 6)
                pose = place_conic(shape, rng.uniform(0, 6), 0.02 * min(shape[:2]), curve, u, bool(rng.integers(2)))
                span = (u - 1, u + 1)
            kind, params = curve.kind_params(*span)
            warm = np.zeros((1, 4))
            path = [pose + k * np.array([1e-6, -2e-7, 1e-3]) for k in range(5)]
            for p in path:
                o_w, n_w, p_w, _ = wall_contact_batch(p, shape, kind, params, warm=warm)
                o_c, n_c, p_c, _ = wall_contact_batch(p, shape, kind, params)
                assert warm[0, 2] == 1.0
                assert abs(o_w[0] - o_c[0]) <= 1e-9 * o_c[0]
                assert np.allclose(n_w, n_c, atol=1e-8) and np.allclose(p_w, p_c, atol=1e-12)


def test_enclosed_circle_fallback():
    """A pin wholly inside a seed (no crossing at all): code 2, normal centre -> pin centre,
    overlap = ray from the pin centre to the seed boundary + pin radius (documented fallback)."""
    pin = np.array([1e-3, 0.2e-3, 0.3e-3, 0.0, 2 * np.pi, 0, 0, 0])
    u = pin[:2] / np.hypot(*pin[:2])
    for shape in ((2e-3, 2e-3, 2.0, 2.0), (3e-3, 2e-3, 2.0, 2.0), (3e-3, 2e-3, 4.0, 4.0)):
        pose = np.array([0.0, 0.0, 0.2])
        code, ov, nx, ny, px, py = _wall_contact(*pose, *shape, WALL_ARC, pin, 1e-10, 50, np.zeros(4))
        assert code == 2
        assert np.allclose([nx, ny], u, atol=1e-12) and np.allclose([px, py], pin[:2])
        exit_len = _ray_exit(shape, pose, pin[:2], u)
        assert abs(ov - (exit_len + pin[2])) <= 1e-9 * exit_len


def test_bad_input_messages():
    with pytest.raises(ValueError, match="wall_kind"):
        wall_contact_batch([0, 0, 0], (1, 1, 2, 2), 7, np.zeros(8))
    with pytest.raises(ValueError, match="wall_params"):
        wall_contact_batch([0, 0, 0], (1, 1, 2, 2), 0, np.zeros(5))
    with pytest.raises(ValueError, match="shape"):
        wall_contact_batch([0, 0, 0], (1, 1, 0.5, 2), 0, np.zeros(8))
    with pytest.raises(ValueError, match="pose"):
        wall_contact_batch([0, 0], (1, 1, 2, 2), 0, np.zeros(8))


def test_long_seed_near_a_small_arcs_centre_finds_the_region_on_the_span():
    """A long seed near the centre of a small arc (a grain in a round pocket) pokes out of the full
    circle on two sides; only one lies on the arc's span. The contact must come from that side,
    continuously as the seed moves (it used to vanish, overlap 0.4 mm -> 0, when the search met
    the side off the span first)."""
    params = np.zeros(8)
    params[:5] = (0.0, 0.002, 0.002, math.pi, 2.0 * math.pi)  # the round bottom of a U pocket
    for n, x in ((2.0, -0.000107), (3.0, -0.000031)):
        shape = np.array([0.00245, 0.0006, n, n])
        ys = np.linspace(0.00190, 0.00200, 21)
        pose = np.column_stack([np.full(ys.size, x), ys, np.full(ys.size, -0.7)])
        ov, nrm, pt, ok = wall_contact_batch(pose, shape, np.full(ys.size, WALL_ARC), np.tile(params, (ys.size, 1)))
        assert ok.all() and (ov > 3e-4).all(), ov
        assert np.all(np.abs(np.diff(ov)) < 0.02 * ov[1:]), ov
        assert (pt[:, 0] > 0.0).all()  # the lower-right side, on the span


def _check_decision(decided, overlap, gap, clear, deep, where):
    """The kernel's contact / no contact where the dense reference is clear: apart when the gap
    exceeds ``clear`` [m], in contact when a point of the wall lies inside the seed by the margin
    (``deep``); counts each decided case in ``decided``."""
    if gap > clear:
        assert overlap == 0.0, (*where, gap)
        decided["apart"] += 1
    elif deep:
        assert overlap > 0.0, where
        decided["contact"] += 1


def _arc_gap(poly, R, a0, span):
    """Distance [m] between a polygon and the arc of radius R about the origin, CCW from a0 by span,
    that it does not cross: the least of its vertices' distances to the arc, the arc's ends'
    distances to its edges, and the edges' distances to the circle where their nearest point to the
    centre is on the span (every pair of closest points is one of these)."""
    v = np.asarray(poly.exterior.coords)[:-1]
    w = np.roll(v, -1, axis=0)

    def on_span(p):
        return np.mod(np.arctan2(p[:, 1], p[:, 0]) - a0, 2 * np.pi) <= span

    def to_arc(p):
        ends = np.array([[R * np.cos(a0), R * np.sin(a0)], [R * np.cos(a0 + span), R * np.sin(a0 + span)]])
        d_end = np.min(np.linalg.norm(p[:, None, :] - ends[None], axis=2), axis=1)
        return np.where(on_span(p), np.abs(np.linalg.norm(p, axis=1) - R), d_end)

    e = w - v
    t = np.clip(-np.sum(v * e, axis=1) / np.sum(e * e, axis=1), 0.0, 1.0)
    foot = v + t[:, None] * e  # each edge's nearest point to the centre
    edge = np.where(on_span(foot), np.abs(np.linalg.norm(foot, axis=1) - R), np.inf)
    ends = shapely.points([[R * np.cos(a0), R * np.sin(a0)], [R * np.cos(a0 + span), R * np.sin(a0 + span)]])
    return float(min(to_arc(v).min(), edge.min(), shapely.distance(poly.exterior, ends).min()))


def test_apart_certificates_never_hide_a_contact():
    """The cheap apart tests of circular arcs (the support value along the centre line, the scanned
    cone's bound, a separating line through an end of a short arc) decide most wall candidates of a
    seed meter; none may call a real contact apart. Seeded random seeds by a drum (inside), a wheel
    (outside) and a 0.8 mm fillet, on whole circles and short spans placed round the seed, gaps
    and overlaps up to a third of the size: the kernel's contact / no contact against the dense
    polygon and arc polyline (decided where the reference is clear by 1e-6 of the size)."""
    rng = np.random.default_rng(11)
    decided = {"apart": 0, "contact": 0}
    for k in range(360):
        shape = SHAPES[k % len(SHAPES)]
        A, B = shape[:2]
        size = max(A, B)
        R, inside = [(60e-3, True), (40e-3, False), (0.8e-3, False)][(k // len(SHAPES)) % 3]
        th = rng.uniform(0, 2 * np.pi)
        phi = rng.uniform(0, 2 * np.pi)
        # the seed moved along the radius until its farthest (inside) or nearest (outside) point
        # is delta past the circle: shallow contacts and near misses, tips off the centre line
        delta = 10 ** rng.uniform(-5, -1) * size * (1 if rng.random() < 0.5 else -1)
        d = R + (-1 if inside else 1) * size
        for _ in range(6):
            r = np.linalg.norm(polygon_points(shape, (d * math.cos(phi), d * math.sin(phi), th), 1024), axis=1)
            d += (R + delta - r.max()) if inside else (R - delta - r.min())
        pose = np.array([d * math.cos(phi), d * math.sin(phi), th])
        span = [2 * math.pi, 0.3, 0.05][k % 3] if R > 1e-3 else [2 * math.pi, 1.5, 0.5][k % 3]
        a0 = phi + rng.uniform(-1.5, 0.5) * min(span, 0.6)
        params = np.array([0.0, 0.0, R, a0, a0 + span, 0, 0, 0])
        ov, _, _, ok = wall_contact_batch(pose, np.asarray(shape, float), WALL_ARC, params)
        assert ok.all()
        u = np.linspace(a0, a0 + span, 4001 if span < 1 else 16001)
        x, y = R * np.cos(u), R * np.sin(u)
        poly = _polygon(shape, pose)
        deep = shapely.contains_xy(poly.buffer(-1e-6 * size), x, y).any()  # the arc enters by more
        gap = 0.0 if poly.intersects(LineString(np.column_stack([x, y]))) else _arc_gap(poly, R, a0, span)
        _check_decision(decided, ov[0], gap, 1e-6 * size, deep, (k, shape, R, inside, span))
    assert min(decided.values()) >= 60, decided


def _ellipse_point(a, ratio, t):
    """Points (K, 2) [m] and outward unit normals (K, 2) of the axis-aligned ellipse of semi-axes a,
    ratio a about the origin, at parameters t (K,) [rad]."""
    b = ratio * a
    p = np.column_stack([a * np.cos(t), b * np.sin(t)])
    n = np.column_stack([b * np.cos(t), a * np.sin(t)])
    return p, n / np.linalg.norm(n, axis=1)[:, None]


@pytest.mark.parametrize("kind", [WALL_ELLIPSE_ARC, WALL_ARC])
def test_conic_apart_tests_never_hide_a_contact_off_the_centre_line(kind):
    """An elliptic arc's apart tests share the circular arc's bounds (``_conic_seed``); none may call
    a real contact apart. Seeded random seeds inside a drum, outside a cam and by a small fillet
    (ellipses, or circles of the same major radius), on whole curves and short spans round the
    seed, touching at a point of the curve off the seed's centre line (the seed moved along the
    curve's normal there), shallow overlaps and near misses from 1e-5 to 0.1 of the size: the
    kernel's contact / no contact against the dense seed polygon and a dense polyline of the curve
    (apart decided where the polyline is clear by 1e-6 of the size plus its chords' sagitta,
    contact where a point of the curve lies 1e-6 of the size inside the polygon). A blocky seed
    (n = 10) with a flat side on a small fillet was reported apart at overlaps to 0.7 % of its size:
    the support point of a flat side is anywhere along it, none inside the curve."""
    rng = np.random.default_rng(12)
    decided = {"apart": 0, "contact": 0}
    shapes = SHAPES + [(4.0e-3, 1.0e-3, 25.0, 25.0)]  # and a near rectangle
    for k in range(270):
        shape = shapes[k % len(shapes)]
        size = max(shape[:2])
        a, ratio, inside = [(60e-3, 0.6, True), (40e-3, 0.5, False), (1.2e-3, 0.5, False)][(k // len(shapes)) % 3]
        if kind == WALL_ARC:
            ratio = 1.0
        rot = rng.uniform(0, 2 * np.pi)
        R = _rot(rot)
        t0 = rng.uniform(0, 2 * np.pi)
        (p,), (nrm,) = _ellipse_point(a, ratio, np.array([t0]))
        side = -1.0 if inside else 1.0
        th = rng.uniform(0, 2 * np.pi)
        near = np.linspace(t0 - 0.4, t0 + 0.4, 4001) if a > 2e-3 else np.linspace(0, 2 * np.pi, 4001)
        ring = LineString((R @ _ellipse_point(a, ratio, near)[0].T).T)  # where the seed touches

        def pose_at(s):
            c = R @ (p + side * s * nrm)
            return np.array([c[0], c[1], th])

        lo, hi = 0.0, 2.0 * size  # touching distance along the normal: bisection on crossing the ring
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if polygon(shape, pose_at(mid), 1024).intersects(ring):
                lo = mid
            else:
                hi = mid
        delta = 10 ** rng.uniform(-5, -1) * size * (1 if rng.random() < 0.5 else -1)
        pose = pose_at(hi + delta)
        span = [2 * math.pi, 0.3, 0.05][k % 3] if a > 2e-3 else [2 * math.pi, 1.5, 0.5][k % 3]
        s0 = t0 + rng.uniform(-1.5, 0.5) * min(span, 0.6)
        major = R @ np.array([a, 0.0])
        if kind == WALL_ARC:
            params = np.array([0.0, 0.0, a, s0 + rot, s0 + rot + span, 0.0, 0.0, 0.0])
        else:
            params = np.array([0.0, 0.0, major[0], major[1], ratio, s0, s0 + span, 0.0])
        ov, _, _, ok = wall_contact_batch(pose, np.asarray(shape, float), kind, params)
        assert ok.all()
        u = np.linspace(s0, s0 + span, 4001 if span < 1 or a < 2e-3 else 20001)
        pts = (R @ _ellipse_point(a, ratio, u)[0].T).T
        poly = _polygon(shape, pose)
        chord = np.max(np.linalg.norm(np.diff(pts, axis=0), axis=1))
        sagitta = (a / (ratio * a) ** 2) * chord * chord / 8.0  # largest curvature a / b²
        deep = shapely.contains_xy(poly.buffer(-1e-6 * size), pts[:, 0], pts[:, 1]).any()
        # the gap from the polyline's vertices within pad of the seed's box (and their neighbours);
        # with none there, every chord is farther than pad - chord
        pad = 0.02 * size
        x0, y0, x1, y1 = poly.bounds
        close = np.nonzero((pts[:, 0] > x0 - pad) & (pts[:, 0] < x1 + pad) & (pts[:, 1] > y0 - pad)
                           & (pts[:, 1] < y1 + pad))[0]
        if close.size and poly.intersects(LineString(pts)):
            gap = 0.0
        elif close.size:
            near_pts = pts[max(close[0] - 1, 0):close[-1] + 2]
            gap = poly.distance(LineString(near_pts) if len(near_pts) > 1 else Point(near_pts[0]))
        else:
            gap = pad - chord
        _check_decision(decided, ov[0], gap, 1e-6 * size + sagitta, deep, (k, shape, a, inside, span))
    assert min(decided.values()) >= 40, decided


@pytest.mark.parametrize("kind", [WALL_ARC, WALL_ELLIPSE_ARC], ids=["circle", "ellipse"])
def test_small_curves_inside_or_across_a_seed_are_decided_like_the_dense_polygon(kind):
    """Small fillets (circles, or ellipses of ratio 0.4–1, of 0.8–3 mm: smaller than the seed) with
    the seed's centre anywhere within 1.2 seed sizes of the curve: the curve wholly inside the seed,
    most of it inside with the centre in or out of it, the span in the uncovered part. Seeds get
    there only by a deep overlap, but a seed must never pass through a wall for want of a contact.
    The kernel's contact / no contact against the dense seed polygon and a dense polyline of the
    span; code 2 (the whole-curve fallback) only where every point of the whole curve lies inside
    the seed; no failure, and every overlap finite.

    Before, ~3 % of such configurations were wrong: a curve wholly inside an elongated seed whose
    centre lies outside it was reported apart (no boundary point of the seed inside the curve for
    the support search to find); a seed covering more than half of it from the inside put D off the
    seed, so no overlap; and the march's doubling steps jumped over a short stretch outside the
    seed and called the whole curve inside (code 2, a seed-sized phantom overlap when the span lay
    in that stretch)."""
    rng = np.random.default_rng(13 + kind)
    decided = {"apart": 0, "contact": 0}
    whole = 0
    for k in range(160):
        shape = SHAPES[k % len(SHAPES)]
        size = max(shape[:2])
        a = [0.8e-3, 1.5e-3, 3e-3][k % 3]
        ratio = 1.0 if kind == WALL_ARC else rng.uniform(0.4, 1.0)
        span = [2 * math.pi, 1.0, 0.2][(k // 3) % 3]
        t0 = rng.uniform(0, 2 * np.pi)
        rot = rng.uniform(0, 2 * np.pi)
        t = t0 + rng.uniform(0, 1) * span
        (p,), (nrm,) = _ellipse_point(a, ratio, np.array([t]))
        c = _rot(rot) @ (p + rng.uniform(-1.2, 1.2) * size * nrm)
        pose = np.array([c[0], c[1], rng.uniform(0, 2 * np.pi)])
        major = _rot(rot) @ np.array([a, 0.0])
        if kind == WALL_ARC:
            params = np.array([0.0, 0.0, a, t0 + rot, t0 + rot + span, 0.0, 0.0, 0.0])
        else:
            params = np.array([0.0, 0.0, major[0], major[1], ratio, t0, t0 + span, 0.0])
        code, ov, nx, ny, px, py = _wall_contact(*pose, *shape, kind, params, 1e-10, 50, np.zeros(4))
        where = (k, shape, a, ratio, span, pose)
        assert code >= 0 and math.isfinite(ov), where
        poly = _polygon(shape, pose)
        pts = (_rot(rot) @ _ellipse_point(a, ratio, np.linspace(t0, t0 + span, 4001))[0].T).T
        deep = shapely.contains_xy(poly.buffer(-1e-6 * size), pts[:, 0], pts[:, 1]).any()
        gap = 0.0 if poly.intersects(LineString(pts)) else poly.distance(LineString(pts))
        _check_decision(decided, ov, gap, 2e-6 * size, deep, where)
        ring = (_rot(rot) @ _ellipse_point(a, ratio, np.linspace(0, 2 * np.pi, 4001))[0].T).T
        inside_all = shapely.contains_xy(poly.buffer(1e-6 * size), ring[:, 0], ring[:, 1]).all()
        if code == 2:
            assert inside_all, where
        whole += inside_all
    assert min(decided.values()) >= 30 and whole >= 15, (decided, whole)


def test_small_circles_deep_in_a_disc_match_the_analytic_disc_path():
    """The general arc path against the disc's closed form (the same disc given as a 1 + 1e-12
    ellipse goes the general way) where a small circle lies deep in the disc: more than half of it
    covered, from the inside or the outside of the circle, whole circles and short spans, the
    circle wholly inside (code 2). Contact code, overlap and normal must agree: this holds the
    far-side D and the turned normal of a particle covering more than half of the curve, which a
    decision test alone would not (its first version had the right decisions and the old D)."""
    rng = np.random.default_rng(21)
    A = 2e-3
    flipped = 0
    for k in range(300):
        R = [0.8e-3, 1.5e-3, 3e-3][k % 3]
        span = [2 * math.pi, 1.0, 0.2][(k // 3) % 3]
        a0 = rng.uniform(0, 2 * np.pi)
        phi = a0 + rng.uniform(0, 1) * span
        r = R + rng.uniform(-1.2, 1.2) * A
        pose = (r * math.cos(phi), r * math.sin(phi), rng.uniform(0, 2 * np.pi))
        params = np.array([0.0, 0.0, R, a0, a0 + span, 0.0, 0.0, 0.0])
        exact = _wall_contact(*pose, A, A, 2.0, 2.0, WALL_ARC, params, 1e-10, 50, np.zeros(4))
        general = _wall_contact(*pose, A, A * (1 + 1e-12), 2.0, 2.0, WALL_ARC, params, 1e-10, 50, np.zeros(4))
        where = (k, R, span, pose)
        assert general[0] == exact[0], (where, exact, general)
        assert general[1] == pytest.approx(exact[1], rel=1e-7, abs=1e-9 * A), (where, exact, general)
        if exact[1] > 0.0:
            assert np.allclose(general[2:4], exact[2:4], atol=1e-5), (where, exact, general)
            # more than half of the circle inside the disc, not all of it: the far-side D
            t = np.linspace(0, 2 * np.pi, 721)[:-1]
            covered = np.mean(np.hypot(R * np.cos(t) - pose[0], R * np.sin(t) - pose[1]) < A)
            flipped += 0.5 < covered < 1.0
    assert flipped >= 20, flipped


@pytest.mark.parametrize("kind, shape, pose, params", [
    (WALL_ARC, (4e-3, 1e-3, 10.0, 10.0), (-0.0007877348449606945, -0.0018184691957673672, 2.774150390032923),
     (0.0, 0.0, 0.003, 4.138751245155677, 5.138751245155677, 0.0, 0.0, 0.0)),
    (WALL_ELLIPSE_ARC, (2.5e-3, 1.8e-3, 4.0, 4.0), (-0.00023236688964007807, -0.00036948313955594133, 4.39196635289592),
     (0.0, 0.0, -0.0012701417781839734, -0.0027178557473331168, 0.6333529479796779, 4.716529200303031,
      10.999714507482617, 0.0)),
    (WALL_ELLIPSE_ARC, (3e-3, 1.5e-3, 3.0, 6.0), (0.00011713646222684179, -3.4843523688574607e-05, 4.741173696530748),
     (0.0, 0.0, 0.000353427270918882, -0.002979108786897657, 0.832668531401191, 3.1451196094854605,
      9.428304916665047, 0.0)),
], ids=["blocky-on-circle", "n4-on-ellipse", "mixed-on-ellipse"])
def test_a_short_stretch_outside_between_two_regions_is_not_jumped(kind, shape, pose, params):
    """A small curve cut four times by a seed lying across it: the march's doubling steps jumped the
    short stretch outside the seed between the two inside pieces, the chord joined them, and D fell
    in that stretch, outside the seed: no overlap, reported apart although the span lies inside the
    seed (configurations from a random search). D outside is now the sign; the march is redone
    toward it. Reference: the dense polygon (a span point 1e-3 of the size inside the seed); the
    contact point must lie in the seed."""
    code, ov, nx, ny, px, py = _wall_contact(*pose, *shape, kind, np.array(params), 1e-10, 50, np.zeros(4))
    size = max(shape[:2])
    poly = _polygon(shape, pose)
    if kind == WALL_ARC:
        u = np.linspace(params[3], params[4], 4001)
        pts = np.column_stack([params[2] * np.cos(u), params[2] * np.sin(u)])
    else:
        u = np.linspace(params[5], params[6], 4001)
        M = np.array(params[2:4])
        m = params[4] * np.array([-M[1], M[0]])
        pts = np.outer(np.cos(u), M) + np.outer(np.sin(u), m)
    assert shapely.contains_xy(poly.buffer(-1e-3 * size), pts[:, 0], pts[:, 1]).any()
    assert code == 1 and 0.0 < ov < size
    assert shapely.contains_xy(poly, px, py)  # the contact point lies in the overlap


@pytest.mark.parametrize("n1", [4.0, 10.0, 19.67, 25.0])
def test_line_root_from_the_flat_middle_of_a_blocky_seed(n1):
    """The ray root of the wall solves (`_line_root`) started near the centre line of a blocky seed,
    along its long axis, where F hardly changes (F' ~ |u|^(n-1)): Halley's step there is tiny however
    far the end is, and must not pass for convergence. The end of the seed is in closed form."""
    from solver.walls import _line_root

    A, B, n2 = 0.648, 0.136, 2.06
    for u0 in (0.0, 1e-9, 1e-6, 1e-3, 0.05):
        for v0 in (0.0, 0.3, -0.6):
            end = A * (1.0 - abs(v0) ** n2) ** (1.0 / n1)
            for sign in (1.0, -1.0):
                for x0 in (0.0, 0.5 * A):
                    r, ok = _line_root(u0 * A, v0 * B, sign, 0.0, A, B, n1, n2, 0.0, 2.0 * A, x0, 1e-12, 60)
                    assert ok and r == pytest.approx(end - sign * u0 * A, rel=1e-9), (u0, v0, sign, x0, r)
