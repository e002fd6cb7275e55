"""Slow, obviously-correct references for the solver's geometry (numpy + shapely, no numba).

Other test modules may import these; the API below is kept stable.

Conventions: ``shape = (A [m], B [m], n1, n2)``, ``pose = (x [m], y [m], theta [rad])``, world =
centre + R(theta)·local. Nothing here calls ``solver`` code, so the references are independent of it.

- :func:`boundary_local` ``(shape, t) -> (M, 2)``: parametric boundary ``x = A sgn(cos t)|cos t|^(2/n1)`` …
- :func:`polygon_points` ``(shape, pose, n=8192) -> (n, 2)`` world vertices (CCW), inscribed polygon.
- :func:`polygon` ``(shape, pose, n=8192) -> shapely.Polygon``.
- :func:`polygon_area_moment` ``(pts) -> (area [m²], J [m⁴])``: shoelace area and polar second moment about
  the origin of a closed polygon.
- :func:`implicit` ``(shape, pose, pts) -> (M,)``: ``F`` at world points (negative inside).
- :func:`dense_support` ``(shape, theta, d) -> (h, p)``: support value and point by dense sampling of the
  boundary parameter then golden-section refinement (≈1e-13 relative).
- :func:`dense_aabb_half` ``(shape, theta) -> (hx, hy)``.
- :func:`dense_radius` ``(shape) -> r``: circumradius by dense sampling + golden refinement.
- :func:`boundary_dense` ``(shape, m) -> (pts (K, 2), polar angle (K,))``: exact boundary points, dense on
  flat faces and at corners too (graph forms), sorted by polar angle.
- :func:`chord_contact` ``(pose_i, shape_i, pose_j, shape_j, m=1<<14) -> dict | None``: the paper's chord
  geometry to ~machine precision. The crossings are found along **j's** boundary (the solver walks along
  i's) by sign changes of ``F_i`` on :func:`boundary_dense` points, refined by numpy bisection in j's
  polar angle (the radius itself by bisection); C and D by bisection along the bisector. Keys
  ``overlap, normal (2,), point (2,), A (2,), B (2,), crossings (int), chord``. ``None`` if no
  crossing is found. With 4 crossings the pair is chosen as in ``solver.contact`` (the arc of i inside j
  that contains i's deepest point, ``min F_j``); the caller should not rely on that case.
- :func:`polygon_chord_contact` ``(pose_i, shape_i, pose_j, shape_j, n=8192) -> dict | None``: the same
  geometry computed on dense shapely polygons (intersection of the two exteriors, bisector, C, D).
- :func:`overlap_area` ``(pose_i, shape_i, pose_j, shape_j, n=8192) -> float``: shapely intersection area.
- :func:`touch_distance` ``(shape_i, th_i, shape_j, th_j, u, n=8192) -> s``: centre distance along the unit
  direction ``u`` at which the dense polygons just touch (bisection on ``intersects``).
- :func:`mtd_reference` ``(pose_i, shape_i, pose_j, shape_j) -> (depth, normal (2,))``: the minimum
  translational distance ``min_phi h_i(n) + h_j(-n) - d·n`` by a dense angle scan of :func:`dense_support`.
- :func:`random_shape` ``(rng, family) -> (4,)`` for ``FAMILIES`` (disc, ellipse, super, mixed) and
  :func:`place_pair` ``(rng, shape_i, shape_j, gap) -> (pose_i, pose_j)``: seeded random test pairs at a
  chosen gap (negative: penetration along the approach direction).
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

__all__ = [
    "boundary_local",
    "polygon_points",
    "polygon",
    "polygon_area_moment",
    "implicit",
    "dense_support",
    "dense_aabb_half",
    "dense_radius",
    "boundary_dense",
    "chord_contact",
    "polygon_chord_contact",
    "overlap_area",
    "touch_distance",
    "mtd_reference",
    "FAMILIES",
    "random_shape",
    "place_pair",
]

_GR = 0.5 * (math.sqrt(5.0) - 1.0)


def _rot(th):
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s], [s, c]])


def boundary_local(shape, t):
    """Parametric boundary points, local frame. ``t (M,) [rad] -> (M, 2) [m]``."""
    A, B, n1, n2 = (float(v) for v in shape)
    t = np.asarray(t, dtype=np.float64)
    c, s = np.cos(t), np.sin(t)
    return np.stack([A * np.sign(c) * np.abs(c) ** (2.0 / n1), B * np.sign(s) * np.abs(s) ** (2.0 / n2)], axis=-1)


def polygon_points(shape, pose, n=8192):
    """World vertices ``(n, 2) [m]`` of the inscribed polygon, CCW, uniform in the boundary parameter."""
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    loc = boundary_local(shape, t)
    return loc @ _rot(pose[2]).T + np.asarray(pose[:2], dtype=np.float64)


def polygon(shape, pose, n=8192):
    """shapely Polygon of the dense inscribed polygon."""
    return Polygon(polygon_points(shape, pose, n))


def polygon_area_moment(pts):
    """Area [m²] and polar second moment about the origin [m⁴] of the closed polygon ``pts (n, 2)``."""
    x, y = pts[:, 0], pts[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cr = x * y1 - x1 * y
    area = 0.5 * cr.sum()
    ixx = (cr * (y * y + y * y1 + y1 * y1)).sum() / 12.0  # ∫∫ y²
    iyy = (cr * (x * x + x * x1 + x1 * x1)).sum() / 12.0  # ∫∫ x²
    return area, ixx + iyy


def implicit(shape, pose, pts):
    """``F`` of a posed shape at world points ``pts (M, 2)`` (negative inside)."""
    A, B, n1, n2 = (float(v) for v in shape)
    p = (np.asarray(pts, dtype=np.float64) - np.asarray(pose[:2], dtype=np.float64)) @ _rot(pose[2])
    return np.abs(p[..., 0] / A) ** n1 + np.abs(p[..., 1] / B) ** n2 - 1.0


def _golden_max(f, lo, hi, iters=100):
    x1 = hi - _GR * (hi - lo)
    x2 = lo + _GR * (hi - lo)
    f1, f2 = f(x1), f(x2)
    for _ in range(iters):
        if f1 > f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - _GR * (hi - lo)
            f1 = f(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + _GR * (hi - lo)
            f2 = f(x2)
        if hi - lo < 1e-15:
            break
    return 0.5 * (lo + hi)


def dense_support(shape, theta, d, m=8192):
    """Support value ``h [m]`` and point ``p (2,) [m]`` (about the centre) along world direction ``d``."""
    d = np.asarray(d, dtype=np.float64)
    d = d / np.hypot(d[0], d[1])
    dl = _rot(theta).T @ d
    t = np.linspace(0.0, 2.0 * np.pi, m, endpoint=False)
    vals = boundary_local(shape, t) @ dl
    k = int(np.argmax(vals))
    dt = 2.0 * np.pi / m

    def f(tt):
        return float(boundary_local(shape, np.array([tt]))[0] @ dl)

    tb = _golden_max(f, t[k] - dt, t[k] + dt)
    cand = [(f(tb), tb), (vals[k], t[k])]
    # axis points are where the parametric form is least smooth: include them exactly
    for ta in (0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi):
        cand.append((f(ta), ta))
    h, tt = max(cand)
    p = _rot(theta) @ boundary_local(shape, np.array([tt]))[0]
    return h, p


def dense_aabb_half(shape, theta):
    """Half-widths ``(hx, hy) [m]`` of the rotated shape's axis-aligned box by dense support."""
    return dense_support(shape, theta, (1.0, 0.0))[0], dense_support(shape, theta, (0.0, 1.0))[0]


def dense_radius(shape, m=8192):
    """Circumradius [m] by dense sampling of the boundary plus golden refinement."""
    t = np.linspace(0.0, 2.0 * np.pi, m, endpoint=False)
    r = np.hypot(*boundary_local(shape, t).T)
    k = int(np.argmax(r))
    dt = 2.0 * np.pi / m

    def f(tt):
        return float(np.hypot(*boundary_local(shape, np.array([tt]))[0]))

    tb = _golden_max(f, t[k] - dt, t[k] + dt)
    return max(f(tb), r[k])


def _bisect_vec(f, lo, hi, iters=120):
    """Vectorised bisection for roots with f(lo) and f(hi) of opposite signs."""
    flo = f(lo)
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        same = np.sign(fm) == np.sign(flo)
        lo = np.where(same, mid, lo)
        flo = np.where(same, fm, flo)
        hi = np.where(same, hi, mid)
        if np.all(np.abs(hi - lo) <= 4.0 * np.spacing(np.maximum(np.abs(lo), np.abs(hi)))):
            break
    return 0.5 * (lo + hi)


def _ray_exit(shape, pose, m, u, smax):
    """Distance s > 0 with m + s u on the boundary of a posed convex shape (m inside)."""

    def f(s):
        s = np.atleast_1d(s)
        return implicit(shape, pose, m[None, :] + s[:, None] * u[None, :])

    if f(0.0)[0] >= 0.0:  # m on the boundary (e.g. a chord along a flat face)
        return 0.0
    return float(_bisect_vec(f, np.array([0.0]), np.array([smax]))[0])


def boundary_dense(shape, m=1 << 14):
    """Local boundary points ``(K, 2) [m]`` sorted by polar angle, dense everywhere.

    Union of the graph forms ``y = B·eta, x = ±A (1 - eta^n2)^(1/n1)`` and
    ``x = A·xi, y = ±B (1 - xi^n1)^(1/n2)`` for ``eta, xi`` uniform in [-1, 1] (every point is exactly on
    the boundary; the trigonometric form would leave flat faces almost unsampled).
    """
    A, B, n1, n2 = (float(v) for v in shape)
    u = np.linspace(-1.0, 1.0, m)
    xs = A * (1.0 - np.abs(u) ** n2) ** (1.0 / n1)
    ys = B * (1.0 - np.abs(u) ** n1) ** (1.0 / n2)
    pts = np.concatenate([
        np.column_stack([xs, B * u]), np.column_stack([-xs, B * u]),
        np.column_stack([A * u, ys]), np.column_stack([A * u, -ys]),
    ])
    ang = np.arctan2(pts[:, 1], pts[:, 0])
    order = np.argsort(ang)
    return pts[order], ang[order]


def _polar_radius(shape, psi):
    """Boundary radius [m] along local polar angles ``psi (K,)``.

    Newton on the convex increasing ``g(r) = |r c/A|^n1 + |r s/B|^n2 - 1`` from
    ``r0 = min(A/|c|, B/|s|)`` where ``g >= 0``, so the iterates decrease monotonically to the root.
    """
    A, B, n1, n2 = (float(v) for v in shape)
    c, s = np.abs(np.cos(psi)), np.abs(np.sin(psi))
    with np.errstate(divide="ignore"):
        r = np.minimum(A / c, B / s)
    for _ in range(200):
        u, v = r * c / A, r * s / B
        g = u**n1 + v**n2 - 1.0
        dg = (n1 * u**n1 + n2 * v**n2) / r
        rn = r - g / dg
        if np.all(rn >= r):
            break
        r = np.minimum(rn, r)
    return r


def chord_contact(pose_i, shape_i, pose_j, shape_j, m=1 << 14):
    """Paper chord geometry by dense search along j's boundary + bisection (see module docstring)."""
    pose_i = np.asarray(pose_i, dtype=np.float64)
    pose_j = np.asarray(pose_j, dtype=np.float64)
    Rj = _rot(pose_j[2])
    loc, ang = boundary_dense(shape_j, m)
    ft = implicit(shape_i, pose_i, loc @ Rj.T + pose_j[:2])
    inside = ft < 0.0
    change = np.flatnonzero(inside != np.roll(inside, -1))
    if len(change) < 2:
        return None
    lo = ang[change]
    hi = ang[(change + 1) % len(ang)]
    hi = np.where(hi < lo, hi + 2.0 * np.pi, hi)

    def world(psi):
        r = _polar_radius(shape_j, psi)
        return np.column_stack([r * np.cos(psi), r * np.sin(psi)]) @ Rj.T + pose_j[:2]

    roots = _bisect_vec(lambda p: implicit(shape_i, pose_i, world(p)), lo, hi)
    pts = world(roots)
    k = len(roots)
    if k == 2:
        pair = (0, 1)
    else:
        # the arc of i inside j containing i's deepest point (min F_j), bounded by the crossings just
        # before and after it in polar angle about c_i
        li, _ = boundary_dense(shape_i, m)
        wi = li @ _rot(pose_i[2]).T + pose_i[:2]
        deep = wi[int(np.argmin(implicit(shape_j, pose_j, wi)))]
        loc_i = (pts - pose_i[:2]) @ _rot(pose_i[2])
        dl = (deep - pose_i[:2]) @ _rot(pose_i[2])
        rel = np.mod(np.arctan2(loc_i[:, 1], loc_i[:, 0]) - math.atan2(dl[1], dl[0]), 2.0 * np.pi)
        pair = (int(np.argmax(rel)), int(np.argmin(rel)))
    a, b = pts[pair[0]], pts[pair[1]]
    mid = 0.5 * (a + b)
    chord = b - a
    L = float(np.hypot(*chord))
    nrm = np.array([chord[1], -chord[0]]) / L
    # orient: of the two senses of the bisector, the lens is the thinner one (the other spans both
    # particles); C is i's boundary point on the +n side, D is j's on the -n side
    smax = 4.0 * (max(shape_i[0], shape_i[1]) + max(shape_j[0], shape_j[1]))
    best = None
    for sgn in (1.0, -1.0):
        sc = _ray_exit(shape_i, pose_i, mid, sgn * nrm, smax)
        sd = _ray_exit(shape_j, pose_j, mid, -sgn * nrm, smax)
        if best is None or sc + sd < best[0]:
            best = (sc + sd, sgn * nrm)
    return dict(overlap=best[0], normal=best[1], point=mid, A=a, B=b, crossings=k, chord=L)


def polygon_chord_contact(pose_i, shape_i, pose_j, shape_j, n=8192):
    """Paper chord geometry on dense shapely polygons (see module docstring)."""
    pi = polygon(shape_i, pose_i, n)
    pj = polygon(shape_j, pose_j, n)
    inter = pi.exterior.intersection(pj.exterior)
    pts = np.array([[g.x, g.y] for g in getattr(inter, "geoms", [inter]) if not g.is_empty and g.geom_type == "Point"])
    if len(pts) < 2:
        return None
    if len(pts) > 2:  # keep the two farthest apart (2-crossing cases only are meaningful here)
        dd = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
        a_, b_ = np.unravel_index(np.argmax(dd), dd.shape)
        pts = pts[[a_, b_]]
    a, b = pts
    mid = 0.5 * (a + b)
    chord = b - a
    nrm = np.array([chord[1], -chord[0]]) / np.hypot(*chord)
    big = 4.0 * (max(shape_i[0], shape_i[1]) + max(shape_j[0], shape_j[1]))
    line = LineString([mid - big * nrm, mid + big * nrm])

    def hits(poly):
        g = poly.exterior.intersection(line)
        return np.array([[p.x, p.y] for p in getattr(g, "geoms", [g])])

    hi_, hj_ = hits(pi), hits(pj)
    c = hi_[[pj.contains(shapely.Point(*p)) for p in hi_]]
    d = hj_[[pi.contains(shapely.Point(*p)) for p in hj_]]
    if len(c) != 1 or len(d) != 1:
        return None
    c, d = c[0], d[0]
    if (c - d) @ nrm < 0:
        nrm = -nrm
    return dict(overlap=float(np.hypot(*(c - d))), normal=nrm, point=mid, A=a, B=b, C=c, D=d)


def overlap_area(pose_i, shape_i, pose_j, shape_j, n=8192):
    """Intersection area [m²] of the two dense polygons."""
    return polygon(shape_i, pose_i, n).intersection(polygon(shape_j, pose_j, n)).area


def touch_distance(shape_i, th_i, shape_j, th_j, u, n=8192, iters=60):
    """Centre distance [m] along unit ``u`` at which j (centre ``s·u``) just touches i (centre 0)."""
    u = np.asarray(u, dtype=np.float64)
    pi = polygon(shape_i, (0.0, 0.0, th_i), n)
    shapely.prepare(pi)
    pj0 = polygon_points(shape_j, (0.0, 0.0, th_j), n)
    lo, hi = 0.0, 2.0 * (max(shape_i[0], shape_i[1]) + max(shape_j[0], shape_j[1]))
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        if pi.intersects(Polygon(pj0 + mid * u)):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def mtd_reference(pose_i, shape_i, pose_j, shape_j, scan=720):
    """Minimum translational distance ``min_phi h_i(n) + h_j(-n) - (c_j - c_i)·n`` [m] and its normal."""
    d = np.asarray(pose_j[:2], dtype=np.float64) - np.asarray(pose_i[:2], dtype=np.float64)
    m = 4096
    t = np.linspace(0.0, 2.0 * np.pi, m, endpoint=False)
    vi = boundary_local(shape_i, t) @ _rot(pose_i[2]).T
    vj = boundary_local(shape_j, t) @ _rot(pose_j[2]).T

    def g_poly(ph):
        nn = np.stack([np.cos(ph), np.sin(ph)])
        return (vi @ nn).max(axis=0) + (-(vj @ nn)).max(axis=0) - d @ nn

    ph = np.linspace(-np.pi, np.pi, scan, endpoint=False)
    k = int(np.argmin(g_poly(ph)))

    def g(p):
        nn = np.array([math.cos(p), math.sin(p)])
        return dense_support(shape_i, pose_i[2], nn)[0] + dense_support(shape_j, pose_j[2], -nn)[0] - d @ nn

    step = 2.0 * np.pi / scan
    best = _golden_max(lambda p: -g(p), ph[k] - step, ph[k] + step, iters=60)
    return g(best), np.array([math.cos(best), math.sin(best)])


FAMILIES = ("disc", "ellipse", "super", "mixed")


def random_shape(rng, family, size=1.0):
    """A random ``(4,)`` shape of a family: ``disc``, ``ellipse`` (aspect to 1:5), ``super`` (n1 == n2 in
    [1.3, 25], aspect to 1:5) or ``mixed`` (n1 != n2)."""
    a = size * rng.uniform(0.5, 1.0)
    if family == "disc":
        return np.array([a, a, 2.0, 2.0])
    b = a / rng.uniform(1.0, 5.0)
    if family == "ellipse":
        return np.array([a, b, 2.0, 2.0])
    n1 = float(np.exp(rng.uniform(np.log(1.3), np.log(25.0))))
    if family == "super":
        return np.array([a, b, n1, n1])
    n2 = float(np.exp(rng.uniform(np.log(1.3), np.log(25.0))))
    return np.array([a, b, n1, n2])


def place_pair(rng, shape_i, shape_j, gap, n=2048):
    """Poses ``(pose_i, pose_j)`` with random orientations, i at a random point and j displaced along a
    random direction ``u`` to the dense-polygon touching distance plus ``gap`` [m] (negative: overlap)."""
    th_i, th_j, ang = rng.uniform(-np.pi, np.pi, 3)
    u = np.array([math.cos(ang), math.sin(ang)])
    s = touch_distance(shape_i, th_i, shape_j, th_j, u, n=n, iters=40)
    ci = rng.uniform(-1.0, 1.0, 2)
    cj = ci + (s + gap) * u
    return np.array([ci[0], ci[1], th_i]), np.array([cj[0], cj[1], th_j])


def overlapping_pairs(rng, combos, count, size=1.0):
    """``count`` seeded random overlapping pairs, the (family_i, family_j) of ``combos`` taken in
    turn (``random_shape``), overlaps 1e-5 .. 20 % of the smaller semi-minor axis (``place_pair``),
    each with its high-precision chord reference; only pairs whose boundaries cross twice are kept.
    Returns a list of ``(pose_i, shape_i, pose_j, shape_j, ref, depth / size)``."""
    out = []
    while len(out) < count:
        fi, fj = combos[len(out) % len(combos)]
        si = random_shape(rng, fi, size=size)
        sj = random_shape(rng, fj, size=size)
        smin = min(si[1], sj[1])
        depth = smin * 10 ** rng.uniform(-5, math.log10(0.2))
        pi, pj = place_pair(rng, si, sj, -depth)
        ref = chord_contact(pi, si, pj, sj)
        if ref is None or ref["crossings"] != 2:
            continue
        out.append((pi, si, pj, sj, ref, depth / smin))
    return out

