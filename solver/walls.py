"""Particle–wall narrow phase: line segments, circular arcs and elliptic arcs, both faces.

The founding paper's geometry (Fu et al. 2008, §3), generalised to every wall kind of
`solver.model` (``WALL_SEGMENT``, ``WALL_ARC``, ``WALL_ELLIPSE_ARC``; `wall_params` rows as documented
there). Everything is computed in the particle's local frame (centre at the origin, A axis along x),
so the particle is ``F(x, y) = |x/A|^n1 + |y/B|^n2 - 1`` (negative inside) and the wall curve is
moved instead; results are rotated back to the wall's frame.

Terms:

- *full curve*: the infinite line through a segment, or the whole circle / ellipse of an arc.
- *crossings* ``A``, ``B``: the two points where the particle boundary cuts the full curve around the
  overlap region; *chord* ``AB``; ``E`` its midpoint; the *bisector* the line through ``E`` ⟂ ``AB``.
- *face normal* ``n_f``: unit ⟂ ``AB``, pointing from the particle toward the wall (the force on the
  particle is along ``-n``). Walls are two-sided: the side is the one the particle centre is on
  (for arcs: inside / outside the circle or ellipse).
- ``D``: the full curve's point on the bisector nearest ``E`` (``D = E`` for a line); ``C``: the
  particle boundary on the bisector beyond the wall. Face overlap ``delta = |CD|`` (paper, 图 5/6).
- *span*: the part of the full curve that is the wall (segment ``s in [0, L]``; arc ``a0 -> a1`` CCW;
  elliptic arc ``t0 -> t1`` CCW, ``t`` the eccentric anomaly).

Cases (paper §3.2.1 / §3.2.2, figures 5 and 6), decided on the full-curve chord:

1. No crossing (the full curve misses the particle) or the span does not reach into the open chord
   ``(A, B)`` (figure (a); an end exactly on a crossing, figure (b)) → apart, code 0.
2. The span contains ``D`` (both crossings on the wall, figure (d), or one end between the crossings
   at or past the midpoint, figure (c)) → *face contact*: point ``E``, normal ``n_f``, overlap ``|CD|``.
3. Otherwise a wall end ``V`` lies between the crossings short of ``D`` (figure (e)) → *vertex contact*
   at the end nearest ``D`` (also covers a wall piece lying wholly inside the particle, both ends
   inside, which the paper does not discuss). The paper casts the ray from the particle centre
   through ``V`` and takes ``|CV|`` to its boundary point ``C``. We cast it from ``O``, the particle
   centre's projection onto the bisector: for a disc ``O`` *is* the centre (the bisector of a chord
   passes through it), so this is the paper's rule exactly; for other shapes it makes the contact
   continuous: when ``V`` reaches ``D`` the ray ``O -> V`` runs along the bisector, so normal, overlap
   and point equal the face contact's. Vertex contact: normal ``(V - O)/|V - O|``, overlap = length of
   the ray from ``V`` to the particle boundary, point ``V + lam·(C - V)`` with ``lam = |ED|/|CD|``
   signed as ``E`` lies on ``DC`` (``lam = 0`` for a straight wall: the point is the wall end, as in
   the paper; for arcs this moves it by at most the overlap so the point too is continuous at ``D``).
   As the seed slides off, the vertex overlap falls continuously to 0 when ``V`` reaches a crossing.

Note on the straight face: ``|CD|`` equals the depth of the support point only when the particle is
symmetric about the bisector (discs; axis-aligned seeds). For a tilted seed the chord midpoint is not
below the deepest point and ``|CD|`` is smaller (ellipse 3:1.5 mm at 0.5 rad, support depth 0.1 B:
``|CD|`` = 0.985 of it; 1:4 ellipse: 0.947; n = 10 seed: 0.933). We return the paper's ``|CD|``; the
support point is used only for the exact apart test and the seed point.

Consequences to know: a polyline joint is shared by two walls, so on its own each wall would give a
seed straddling it a contact (a face contact and a vertex contact, or two face contacts), counting
the overlap twice; the engine's joint rule (below) keeps one. One contact per (particle, wall): if the full
curve cuts the particle in four points (a long or flat seed across a tight curve, e.g. a 4 x 1 mm
n = 10 seed in a cell of radius < ~8 mm), the region around the seed point found first is used,
unless its chord misses the span while an end or the middle of the span is inside the particle:
then the region around that point (the force then jumps where the region used changes). A chord
over more than WALL_MERGE_CHECK of the curve has D checked inside the particle: the march's
doubling steps can jump a short stretch outside between two such regions and join them, and a D
outside is both the sign and a point to march toward again.
Degenerate input, reached only by a seed deep over a curve smaller than itself (a fillet):

- a circle or ellipse lying wholly inside the particle (no crossing at all) gives code 2 with
  normal from the particle centre to the conic centre, point the conic centre and overlap = the ray
  from the conic centre to the particle boundary plus the conic's larger semi-axis. "Wholly
  inside" is checked by `_conic_probe` (a scan of the whole conic) when the march went once round
  without leaving the particle: its doubling steps can jump over a short stretch outside, and a
  phantom code 2 there, a seed-sized overlap with a span lying in the uncovered stretch, was seen
  in a sample run. When the particle's centre is outside the conic, the seed search looks for a
  boundary point of the particle inside the conic; if it finds none although the particle covers
  the conic's centre, the conic may lie wholly inside, and the probe looks for a conic point
  inside the particle to start from.
- a particle covering more than half of the conic: ``D`` is the bisector's point on the arc inside
  the particle, on the far side of the conic centre from the chord, and where the first root
  taken is not on that arc ``n_f`` is turned to keep ``D`` on its side of ``E`` (`_conic_chord`);
  continuous as that arc passes a half turn.

Algorithms. Segment: support point along ``n_f`` (closed form via `solver.shapes`) gives an exact
apart test and a point inside the particle on the line; the crossings are the two roots of the convex
``F`` along the line from that point (closed-form quadratic for n1 = n2 = 2, else safeguarded Newton
bracketed by the bounding circle). Arcs: map the conic to the unit circle (``q = K^-1 (p - c)``,
``K = [M | m]``): the particle's support function in mapped space, maximised (centre inside the conic:
farthest point) or minimised (outside: nearest point) over the direction, is an exact apart test; a
cheap bounding-circle reject (for circles also two certificates: one support value bounding
max / min |p - c|, and the angle a short arc's span lies round from the particle) and a probe at the
conic point facing the particle come first, then a
scan of the particle's cone (WALL_SCAN_CONE directions) and Brent around the two best local optima
(a flat seed along a tight curve has one optimum per end). The segment from the mapped centre to a
far-side support point crosses the unit circle inside the particle: the seed. The crossings are
bracketed by marching along the curve parameter from the seed (doubling steps) and polished by
safeguarded Newton. ``C`` by the convex 1-D root along the bisector; ``D`` in closed form (quadratic).
Disc fast paths: analytic for segments and circular arcs; a disc against an elliptic arc uses the
general path, whose ``n = 2`` branches avoid ``pow`` (circle–ellipse crossings are the roots of a
quartic, no cheap closed form). Warm start: the previous chord's midpoint is the first seed probe and
the previous crossings are the first marching trials / Newton starts.

Kernels (``@njit(cache=CACHE, fastmath=FASTMATH)``, no allocation, every loop bounded by ``max_iter``
or a module constant):

- ``_wall_contact(x, y, th, A, B, n1, n2, kind, params, tol, max_iter, warm)
  -> (code, overlap, nx, ny, px, py)`` (ARCHITECTURE.md §3; pose in the wall's own frame).
  ``warm (4,)``: ``[uA, uB, flag, uD]``, the last contact's crossing parameters and the parameter of
  ``D`` (segment: metres from the first end; arcs: radians), ``flag == 0`` cold; set to 0 when apart.
  Codes: 0 apart, 1 contact, 2 contact after the degenerate fallback above, -1 failed (a root solve
  did not converge in ``max_iter``, or a concentric circle inside a disc).
- ``_wall_bbox(kind, params) -> (xmin, ymin, xmax, ymax)`` exact box of the wall curve (its span).

Public: :func:`wall_contact_batch`, :func:`wall_bbox`, :func:`wall_endpoints`,
:func:`wall_tangents`, :func:`wall_joints`, :func:`joint_kind`.

Joints (polyline vertices, chains of arcs, CAD T-joints where three or more walls end at one
point): `wall_joints` lists, per wall end, every other wall of the same part ending there (up to
``JOINT_MAX``) with flags per pair: smooth (within ``SMOOTH_JOINT_DEG`` of a straight continuation)
and, for a sharp pair, its *wedge*: the sector under 180 deg between the two walls' tangents at
the joint, recorded as the side of each wall's full curve (`_curve_side`) the other wall leaves
into. Walls are two-sided, so whether a sharp joint is concave or convex is not a property of the
drawing but of where the seed is: a seed whose centre lies inside the wedge (on the wedge side of
both curves: a seed in a box corner, in a V-groove) sees a *concave* corner, where two face
contacts are two real contacts; a seed whose centre lies outside it sees a *convex* corner (the
nose of a guard, the lip of a pocket), whose solid, as far as that seed is concerned, is the
wedge. The engine's joint rule (``solver.forces._wall_rows``), over every neighbour of every end:

(a) convex, the centre on the wedge side of wall w's curve but beyond the neighbour's: w's contact
    at that joint (a vertex contact there, or a face whose chord reaches past it) is dropped when
    the neighbour has a contact. w's full-curve face contact would push the seed away from w's
    curve on the centre's side, i.e. into the wedge's sector: a convex seed outside a convex wedge
    touches it through one face or at the vertex, never through a face from the inside.
(b) of the survivors of (a), a vertex contact at a shared end is dropped when a neighbour at that
    end has a face contact with the same seed (its face carries the seed there: the vertex would
    count the overlap twice), and of two vertex contacts at one joint the lower wall index's is
    kept;
(c) of two face contacts whose chords both reach past the joint: at a smooth joint the deeper is
    kept (both span the same overlap); at a sharp joint with the centre beyond both curves (the
    seed leaning on the nose from outside) the shallower: each is the seed's overlap with a
    half-plane containing the wedge, so each over-estimates the overlap with the wedge and the
    smaller is the tighter bound (the separating-axis minimum over the wedge's two face normals).
(concave) two face contacts are both kept, as are face contacts elsewhere on the two walls (a
    grain touching a pocket's side and its round bottom).

So at a convex joint the one contact kept is the paper's own case (Fu et al. 2008, §3, figs 5 / 6)
for the wall the seed is actually beyond: its face when the span contains ``D`` (cases (c) / (d)),
else its vertex contact with the joint vertex (case (e)), continuous with that face as ``D``
passes the vertex; the paper treats each wall alone and does not say which wall's case applies
at a joint. For a disc the fast paths give each wall's exact closest point, and the kept contact
is the exact disc-wedge distance. Left: (a) only looks at contacts at the joint, so a seed cut
deeper than a knife edge (under ~30 deg) is wide can keep a face of the far wall; the vertex
contact's ray length (the paper's ``|CV|``) exceeds the true overlap when the ray leaves a long
seed obliquely (in tests/test_wall_joints.py-style sweeps up to ~2x for a 2.56 : 1 ellipse,
1.3x for an n = 4 seed of aspect 1.44; median 1.00).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from solver._jit import CACHE, FASTMATH
from solver.model import WALL_ARC, WALL_ELLIPSE_ARC, WALL_SEGMENT
from solver.shapes import _F_local, _dir_derivs_inv, _grad_local, _support_local, check_shapes

__all__ = ["wall_contact_batch", "wall_bbox", "wall_endpoints", "wall_tangents", "wall_joints",
           "full_curves",
           "joint_kind", "WALL_MARCH_MAX", "WALL_MERGE_CHECK", "WALL_SCAN", "WALL_SCAN_CONE", "WALL_PROBE", "JOINT_TOL",
           "SMOOTH_JOINT_DEG", "JOINT_MAX", "JointError", "JOINT_SMOOTH", "JOINT_WEDGE_SELF",
           "JOINT_WEDGE_OTHER", "JOINT_CONCAVE", "JOINT_CONVEX", "JOINT_SMOOTH_KIND"]

#: Bound on the marching steps that bracket a crossing along an arc (step doubles each time).
WALL_MARCH_MAX = 64
#: A chord spanning more than this [rad of the conic parameter] has D checked inside the particle
#: (`_conic_chord`): on a drum or a wheel chords span far less
WALL_MERGE_CHECK = math.pi / 4.0
#: Directions scanned over the whole circle (a conic centre covered by the particle) before Brent.
WALL_SCAN = 24
#: Directions scanned over the particle's cone as seen from the conic centre before Brent.
WALL_SCAN_CONE = 16
#: Conic parameters scanned (`_conic_probe`) when the march went once round without leaving the
#: particle, or the particle covers the conic centre with no boundary point inside the conic
WALL_PROBE = 64
#: First marching step along an arc, as a fraction of the particle's smaller semi-axis (arc length).
_MARCH_FRAC = 0.05
#: Relative margin on the bounding radius so bracket ends are strictly outside the particle.
_RB_MARGIN = 1.0 + 1e-6
_TWO_PI = 2.0 * math.pi

_MODE_LINE = 0
_MODE_CONIC = 1
#: Two wall ends closer than this [m] (on one part) are one joint (a polyline vertex, a chain of arcs)
JOINT_TOL = 1e-7
#: A joint whose two walls meet within this angle [deg] of a straight continuation is smooth (a
#: tangent line-arc joint, a flattened curve): there two face contacts describe one overlap
SMOOTH_JOINT_DEG = 20.0
#: Most other walls that may share one wall end (a joint of up to JOINT_MAX + 1 walls; CAD exports
#: end a line where an arc and another line end, a hub where a few spokes meet); more is an error
JOINT_MAX = 8
#: `wall_joints` flag bits per (wall end, neighbour): the two walls meet within SMOOTH_JOINT_DEG
JOINT_SMOOTH = 1
#: ... the joint's wedge ("Joints" above) lies on the + side (`_curve_side` > 0) of this wall's
#: curve
JOINT_WEDGE_SELF = 2
#: ... the wedge lies on the + side of the neighbour's curve
JOINT_WEDGE_OTHER = 4
#: `joint_kind` values: the seed centre inside the wedge (a seed in a box corner) / outside it (the
#: seed round the nose of a guard) / a smooth joint
JOINT_CONCAVE = 0
JOINT_CONVEX = 1
JOINT_SMOOTH_KIND = 2


# ----------------------------------------------------------------------------------------------- helpers
@njit(cache=CACHE, fastmath=FASTMATH)
def _rbound(A, B, n1, n2):
    """Cheap safe bounding radius [m]: max(A, B) for n <= 2 (inside the ellipse), else the box corner."""
    if n1 <= 2.0 and n2 <= 2.0:
        return max(A, B) * _RB_MARGIN
    return math.sqrt(A * A + B * B) * _RB_MARGIN


@njit(cache=CACHE, fastmath=FASTMATH)
def _curve_g(mode, t, g0, g1, g2, g3, g4, g5, A, B, n1, n2):
    """F and dF/dt along a curve in the particle frame.

    mode 0 (line): p = (g0, g1) + t (g2, g3). mode 1 (conic): p = (g0, g1) + (g2, g3) cos t + (g4, g5) sin t.
    """
    if mode == _MODE_LINE:
        px = g0 + t * g2
        py = g1 + t * g3
        tx = g2
        ty = g3
    else:
        ct = math.cos(t)
        st = math.sin(t)
        px = g0 + g2 * ct + g4 * st
        py = g1 + g3 * ct + g5 * st
        tx = -g2 * st + g4 * ct
        ty = -g3 * st + g5 * ct
    f, fx, fy = _grad_local(px, py, A, B, n1, n2)
    df = fx * tx + fy * ty
    return f, df


@njit(cache=CACHE, fastmath=FASTMATH)
def _root(mode, g0, g1, g2, g3, g4, g5, A, B, n1, n2, t_in, t_out, x0, xtol, max_iter, f0=math.nan, df0=0.0):
    """Safeguarded Newton (Newton inside the bracket, else bisection) for g(t) = 0.

    ``g(t_in) < 0 <= g(t_out)`` (either order); ``x0`` the first iterate (clipped into the bracket),
    ``f0, df0`` g and g' there if the caller has them (NaN: evaluated here).
    Returns ``(t, ok)``; ``ok`` False if ``max_iter`` steps did not shrink the step below ``xtol``.
    """
    lo = t_in
    hi = t_out
    a = min(lo, hi)
    b = max(lo, hi)
    x = min(max(x0, a), b)
    if f0 == f0 and x == x0:
        f, df = f0, df0
    else:
        f, df = _curve_g(mode, x, g0, g1, g2, g3, g4, g5, A, B, n1, n2)
    dxold = abs(hi - lo)
    dx = dxold
    for _ in range(max_iter):
        if f < 0.0:
            lo = x
        else:
            hi = x
        if abs(hi - lo) <= xtol:
            return 0.5 * (lo + hi), True
        a = min(lo, hi)
        b = max(lo, hi)
        use_bis = True
        if df != 0.0:
            xn = x - f / df
            if a < xn < b and abs(2.0 * f) <= abs(dxold * df):
                use_bis = False
        dxold = dx
        if use_bis:
            xn = 0.5 * (lo + hi)
        dx = xn - x
        x = xn
        if abs(dx) <= xtol:
            return x, True
        f, df = _curve_g(mode, x, g0, g1, g2, g3, g4, g5, A, B, n1, n2)
        if f == 0.0:
            return x, True
    return x, False


@njit(cache=CACHE, fastmath=FASTMATH)
def _ray_exit(ox, oy, dx, dy, A, B, n1, n2, rb, x0, xtol, max_iter):
    """Length s >= 0 [m] from an inside point O along unit (dx, dy) to the particle boundary.

    ``g(s) = F(O + s d)`` is convex, ``g(0) < 0``; closed form for n1 = n2 = 2, else bracketed between
    the exits from an inscribed and a circumscribed simple shape (or the bounding circle ``rb``).
    ``x0 < 0`` starts from the far end. Returns ``(s, ok)``; O on or outside the boundary gives
    ``(0, True)`` (for n1 = n2 = 2 at once; otherwise the bracketed solve closes on 0 within xtol,
    which spares the common case, O inside, a test evaluation).
    """
    if n1 == 2.0 and n2 == 2.0:
        f0 = _grad_local(ox, oy, A, B, n1, n2)[0]
        if f0 >= 0.0:
            return 0.0, True
        # ellipse: F along the ray is a quadratic with F(0) < 0, one positive root
        ia2 = 1.0 / (A * A)
        ib2 = 1.0 / (B * B)
        qa = dx * dx * ia2 + dy * dy * ib2
        qb = ox * dx * ia2 + oy * dy * ib2
        return (-qb + math.sqrt(qb * qb - qa * f0)) / qa, True
    # bracket between the exits from an inscribed and a circumscribed shape: for n >= 2 the ellipse
    # |x/A|^2 + |y/B|^2 <= 1 and the box |x| <= A, |y| <= B; for n <= 2 the rhombus
    # |x/A| + |y/B| <= 1 and the ellipse; otherwise 0 and the bounding circle
    ia2 = 1.0 / (A * A)
    ib2 = 1.0 / (B * B)
    qa = dx * dx * ia2 + dy * dy * ib2
    qb = ox * dx * ia2 + oy * dy * ib2
    qc = ox * ox * ia2 + oy * oy * ib2 - 1.0
    s_ell = (-qb + math.sqrt(max(qb * qb - qa * qc, 0.0))) / qa
    lo = 0.0
    hi = -1.0
    if n1 >= 2.0 and n2 >= 2.0:
        if qc < 0.0:
            lo = s_ell
        hi = 1e300
        if dx != 0.0:
            hi = min(hi, ((A if dx > 0.0 else -A) - ox) / dx)
        if dy != 0.0:
            hi = min(hi, ((B if dy > 0.0 else -B) - oy) / dy)
        hi *= _RB_MARGIN
    elif n1 <= 2.0 and n2 <= 2.0:
        hi = s_ell * _RB_MARGIN
        if abs(ox) / A + abs(oy) / B < 1.0:
            lo = 1e300
            for sx in (-1.0, 1.0):
                for sy in (-1.0, 1.0):
                    den = sx * dx / A + sy * dy / B
                    if den > 0.0:
                        lo = min(lo, (1.0 - sx * ox / A - sy * oy / B) / den)
            if lo >= hi:
                lo = 0.0
    if hi <= lo:
        lo = 0.0
        bb = ox * dx + oy * dy
        cc = ox * ox + oy * oy - rb * rb
        hi = -bb + math.sqrt(max(bb * bb - cc, 0.0))
    if hi <= 0.0:
        return 0.0, False
    if x0 < 0.0:
        x0 = hi
    return _line_root(ox, oy, dx, dy, A, B, n1, n2, lo, hi, x0, xtol, max_iter)


@njit(cache=CACHE, fastmath=FASTMATH)
def _line_root(ox, oy, dx, dy, A, B, n1, n2, lo, hi, x0, xtol, max_iter):
    """The root of the convex g(s) = F(O + s d) in the bracket g(lo) < 0 <= g(hi), by Halley's method
    (g' and g'' from the same ``pow`` as g, ``_dir_derivs_inv``; Newton where Halley's correction is
    not within a factor 2 of 1, far from the root) kept in the bracket (bisection for a step
    leaving it). Stops at a step below ``1e-2 sqrt(xtol s_ref)`` after a Newton step or
    ``3e-4 (xtol/s_ref)^(1/4) s_ref`` after a Halley step, s_ref = max(A, B) (the remaining error is
    ~step² or ~step³ in units of the size, far below xtol), with the step applied as a free polish,
    or when the bracket is below xtol. Returns (s, ok)."""
    size = max(A, B)
    tol = xtol / size
    small_n = 1e-2 * math.sqrt(tol) * size
    small_h = 3e-4 * math.sqrt(math.sqrt(tol)) * size
    iA = 1.0 / A
    iB = 1.0 / B
    x = min(max(x0, lo), hi)
    for _ in range(max_iter):
        g, dg, d2 = _dir_derivs_inv(ox + x * dx, oy + x * dy, dx, dy, iA, iB, n1, n2)
        if g == 0.0:
            return x, True
        if g < 0.0:
            lo = x
        else:
            hi = x
        xn = -1.0
        cubic = False
        if dg > 0.0:
            st = g / dg
            den = 1.0 - 0.5 * st * d2 / dg
            # Halley's while 0.5 < den < 1.5, else Newton (also for NaN: infinite g'' at an axis
            # point of n < 2). Far inside on the convex side (g < 0, den >= 1.5, e.g. the flat
            # middle of a blocky seed) Halley's step shrinks like 2 g'/g'' however far the root is,
            # and a small step there would pass for convergence; Newton's goes into the bracket.
            if 0.5 < den < 1.5:
                st = st / den
                cubic = True
            xn = x - st
            if abs(st) <= (small_h if cubic else small_n) and lo <= xn <= hi:
                return xn, True
        if not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
        if hi - lo <= xtol:
            return 0.5 * (lo + hi), True
        x = xn
    return x, False


@njit(cache=CACHE, fastmath=FASTMATH)
def _wrap(a):
    """Angle difference wrapped to (-pi, pi]."""
    a = a - _TWO_PI * math.floor(a / _TWO_PI)
    if a > math.pi:
        a -= _TWO_PI
    elif a <= -math.pi:
        a += _TWO_PI
    return a


@njit(cache=CACHE, fastmath=FASTMATH)
def _mod2pi(a):
    """Angle in [0, 2 pi)."""
    a = a - _TWO_PI * math.floor(a / _TWO_PI)
    if a >= _TWO_PI:
        a -= _TWO_PI
    return a


@njit(cache=CACHE, fastmath=FASTMATH)
def _pick_case(uA, uB, uD, lo, hi, periodic):
    """Decide the paper's case from the full-curve chord (uA < uD < uB) and the span.

    Line (``periodic`` False): span ``[lo, hi]``. Conic: span from ``lo`` CCW by ``hi - lo`` (<= 2 pi).
    Returns ``(case, u_end, end)``: case 0 apart, 1 face, 2 vertex at parameter ``u_end``, which is
    the span's first end (``end`` 0) or its last (``end`` 1).
    """
    if not periodic:
        if uB <= lo or uA >= hi:
            return 0, 0.0, 0
        if lo <= uD <= hi:
            return 1, 0.0, 0
        if uD < lo:
            return 2, lo, 0
        return 2, hi, 1
    span = hi - lo
    if span >= _TWO_PI * (1.0 - 1e-12):
        return 1, 0.0, 0
    if _mod2pi(uD - lo) <= span:
        return 1, 0.0, 0
    width = uB - uA
    best = 0
    u_end = 0.0
    end = 0
    dbest = 1e300
    r0 = _mod2pi(lo - uA)
    if 0.0 < r0 < width:
        best = 2
        u_end = uA + r0
        dbest = abs(u_end - uD)
    r1 = _mod2pi(hi - uA)
    if 0.0 < r1 < width:
        u1 = uA + r1
        if abs(u1 - uD) < dbest:
            best = 2
            u_end = u1
            end = 1
    return best, u_end, end


@njit(cache=CACHE, fastmath=FASTMATH)
def _vertex(vx, vy, ex, ey, nfx, nfy, tD, tC, A, B, n1, n2, rb, xtol, max_iter):
    """Vertex contact at a wall end V inside the particle (module docstring, case 3).

    Returns ``(code, overlap, nx, ny, px, py)`` in the particle frame.
    """
    tO = -(ex * nfx + ey * nfy)  # particle centre (origin) projected on the bisector E + t n_f
    ox = ex + tO * nfx
    oy = ey + tO * nfy
    mx = vx - ox
    my = vy - oy
    lm = math.sqrt(mx * mx + my * my)
    if lm <= xtol:
        mx = nfx
        my = nfy
    else:
        mx /= lm
        my /= lm
    s, ok = _ray_exit(vx, vy, mx, my, A, B, n1, n2, rb, -1.0, xtol, max_iter)
    if not ok:
        return -1, 0.0, 0.0, 0.0, 0.0, 0.0
    if s <= 0.0:
        return 0, 0.0, 0.0, 0.0, 0.0, 0.0
    dcd = tC - tD
    lam = -tD / dcd if dcd > 0.0 else 0.0
    return 1, s, mx, my, vx + lam * s * mx, vy + lam * s * my


# ----------------------------------------------------------------------------------------------- segment
@njit(cache=CACHE, fastmath=FASTMATH)
def _seg_local(A, B, n1, n2, p0x, p0y, p1x, p1y, disc, tol, max_iter, warm):
    """Segment contact in the particle frame (particle at the origin, unrotated)."""
    ddx = p1x - p0x
    ddy = p1y - p0y
    L = math.sqrt(ddx * ddx + ddy * ddy)
    if L <= 0.0:
        return 0, 0.0, 0.0, 0.0, 0.0, 0.0
    tx = ddx / L
    ty = ddy / L
    # signed distance of the centre from the line along nu = rot90(t); n_f points from the centre to it
    sig = -(p0x * -ty + p0y * tx)
    if sig >= 0.0:
        nfx, nfy = ty, -tx
    else:
        nfx, nfy = -ty, tx
    dist = abs(sig)
    size = max(A, B)
    xtol = tol * size
    sF = -(p0x * tx + p0y * ty)  # parameter of the foot of the perpendicular from the centre
    if disc:
        if dist >= A:
            warm[2] = 0.0
            return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        w = math.sqrt((A - dist) * (A + dist))
        sA = sF - w
        sB = sF + w
        sE = sF
        tC = A - dist
    else:
        sx, sy, h = _support_local(A, B, n1, n2, nfx, nfy)
        if h - dist <= 0.0:
            warm[2] = 0.0
            return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        rb = _rbound(A, B, n1, n2)
        # a point inside the particle on the line: where the centre -> support segment crosses it
        fr = dist / h
        qx = sx * fr
        qy = sy * fr
        sQ = (qx - p0x) * tx + (qy - p0y) * ty
        xa = -1.0
        xb = -1.0
        if warm[2] != 0.0:
            xa = sQ - warm[0]
            xb = warm[1] - sQ
        la, oka = _ray_exit(qx, qy, -tx, -ty, A, B, n1, n2, rb, xa, xtol, max_iter)
        lb, okb = _ray_exit(qx, qy, tx, ty, A, B, n1, n2, rb, xb, xtol, max_iter)
        if not (oka and okb):
            warm[2] = 0.0
            return -1, 0.0, 0.0, 0.0, 0.0, 0.0
        sA = sQ - la
        sB = sQ + lb
        if sB - sA <= 0.0:
            warm[2] = 0.0
            return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        sE = 0.5 * (sA + sB)
        ex = p0x + sE * tx
        ey = p0y + sE * ty
        # the support depth bounds the thickness along n_f: start Newton there (outside or on)
        tC, okc = _ray_exit(ex, ey, nfx, nfy, A, B, n1, n2, rb, h - dist, xtol, max_iter)
        if not okc:
            warm[2] = 0.0
            return -1, 0.0, 0.0, 0.0, 0.0, 0.0
    case, u_end, end = _pick_case(sA, sB, sE, 0.0, L, False)
    if case == 0:
        warm[2] = 0.0
        return 0, 0.0, 0.0, 0.0, 0.0, 0.0
    warm[0] = sA
    warm[1] = sB
    warm[2] = 1.0 if case == 1 else 2.0 + end
    warm[3] = sE
    ex = p0x + sE * tx
    ey = p0y + sE * ty
    if case == 1:
        if tC <= 0.0:
            return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        return 1, tC, nfx, nfy, ex, ey
    vx = p0x + u_end * tx
    vy = p0y + u_end * ty
    if disc:
        rv = math.sqrt(vx * vx + vy * vy)
        if rv >= A:
            return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        if rv <= 0.0:
            return 1, A, nfx, nfy, vx, vy
        return 1, A - rv, vx / rv, vy / rv, vx, vy
    return _vertex(vx, vy, ex, ey, nfx, nfy, 0.0, tC, A, B, n1, n2, _rbound(A, B, n1, n2), xtol, max_iter)


# ----------------------------------------------------------------------------------------------- arcs
@njit(cache=CACHE, fastmath=FASTMATH)
def _conic_f(psi, A, B, n1, n2, cx, cy, k00, k01, k10, k11):
    """Mapped support value h'(d) and mapped support point of the particle for the direction psi."""
    d0 = math.cos(psi)
    d1 = math.sin(psi)
    v0 = k00 * d0 + k10 * d1  # K^-T d, a (non-unit) direction in the particle frame
    v1 = k01 * d0 + k11 * d1
    nv = math.sqrt(v0 * v0 + v1 * v1)
    px, py, _ = _support_local(A, B, n1, n2, v0 / nv, v1 / nv)
    qx = k00 * (px - cx) + k01 * (py - cy)
    qy = k10 * (px - cx) + k11 * (py - cy)
    return d0 * qx + d1 * qy, qx, qy


@njit(cache=CACHE, fastmath=FASTMATH)
def _wrong_side(qx, qy, inside):
    r2 = qx * qx + qy * qy
    return r2 > 1.0 if inside else r2 < 1.0


@njit(cache=CACHE, fastmath=FASTMATH)
def _conic_seed(A, B, n1, n2, cx, cy, k00, k01, k10, k11, rho, rbm, inside, psi0, max_iter, a0, span):
    """Find a mapped support point on the far side of the unit circle (inside: |q| > 1; outside: < 1).

    The optimal direction (farthest point inside, nearest point outside) lies in the cone under which
    the particle's mapped bounding circle (radius ``rbm``, centre at distance ``rho``) is seen from the
    conic centre, around ``psi0``; scan that cone (the whole circle when the centre is covered), then
    Brent on sgn·h'(psi) around the two best local optima of the scan (a flat or long seed lying
    along a tight curve has one optimum per end). Stops at the first far-side point whose angle lies
    on the wall's span (``a0`` CCW by ``span``; the conic parameter of a mapped point is its angle);
    a far-side point off the span is kept and returned only if the scan finds none on it (a long seed
    near the centre of a small arc pokes out on both sides, and the side off the span has no wall).
    Returns ``(found, qx, qy)``; not found means apart.
    """
    sgn = -1.0 if inside else 1.0  # minimise sgn * h'
    f, qx, qy = _conic_f(psi0, A, B, n1, n2, cx, cy, k00, k01, k10, k11)
    have_off = False
    off_x = 0.0
    off_y = 0.0
    if _wrong_side(qx, qy, inside):
        if span >= _TWO_PI * (1.0 - 1e-12) or _mod2pi(math.atan2(qy, qx) - a0) <= span:
            return True, qx, qy  # the natural direction (toward / away from the conic centre) already works
        have_off = True
        off_x = qx
        off_y = qy
    periodic = rbm >= rho
    if not periodic and not have_off:
        # apart certificates from a coarse scan of the cone first (five directions, psi0 and its
        # ends and middles; the bounds of the full scan below): most wall candidates are apart
        half = min(1.05 * math.asin(rbm / rho), math.pi)
        f_max = f
        for k in (-2, -1, 1, 2):
            fk, qkx, qky = _conic_f(psi0 + 0.5 * k * half, A, B, n1, n2, cx, cy, k00, k01, k10, k11)
            if _wrong_side(qkx, qky, inside):
                break  # the full scan decides
            if not inside and fk < -1.0:
                return False, 0.0, 0.0
            f_max = max(f_max, fk)
        else:
            if inside and f_max < (1.0 - 1e-12) * (1.0 - 0.03125 * half * half):
                return False, 0.0, 0.0
    if periodic:
        nscan = WALL_SCAN
        step = _TWO_PI / nscan
        start = psi0
    else:
        nscan = WALL_SCAN_CONE
        half = min(1.05 * math.asin(rbm / rho), math.pi)
        step = 2.0 * half / (nscan - 1)
        start = psi0 - half
    f_prev2 = 1e300
    f_prev = 1e300
    f_first = 1e300
    f_second = 1e300
    b1f = 1e300
    b1 = psi0
    b2f = 1e300
    b2 = psi0
    kend = nscan + 2 if periodic else nscan + 1
    f_raw_max = -1e300
    for k in range(kend):
        psi = start + step * k
        if k < nscan:
            f, qx, qy = _conic_f(psi, A, B, n1, n2, cx, cy, k00, k01, k10, k11)
            if _wrong_side(qx, qy, inside):
                if span >= _TWO_PI * (1.0 - 1e-12) or _mod2pi(math.atan2(qy, qx) - a0) <= span:
                    return True, qx, qy
                if not have_off:
                    have_off = True
                    off_x = qx
                    off_y = qy
            if not inside and f < -1.0 and not have_off:
                # outside: every mapped particle point x has x.d <= f < -1, so |x| > 1: the particle
                # is wholly outside the conic (a separating tangent line), apart
                return False, 0.0, 0.0
            f_raw_max = max(f_raw_max, f)
            f *= sgn
        elif not periodic:
            f = 1e300
        elif k == nscan:
            f = f_first
        else:
            f = f_second
        if k == 0:
            f_first = f
        elif k == 1:
            f_second = f
        if k >= 1 and (k >= 2 or not periodic) and f_prev <= f_prev2 and f_prev <= f and f_prev < 1e299:
            pk = psi - step
            if f_prev < b1f:
                b2f = b1f
                b2 = b1
                b1f = f_prev
                b1 = pk
            elif f_prev < b2f:
                b2f = f_prev
                b2 = pk
        f_prev2 = f_prev
        f_prev = f
    if inside and not periodic and not have_off:
        # inside: the largest |x| over the mapped particle is max_psi H(psi) (H its support function
        # about the conic centre), reached at a psi* in the scanned cone, within step / 2 of a
        # sample. H + H'' = rho_c >= 0 (the radius of curvature, any convex set) gives
        # H'' >= -H >= -H(psi*), so H(psi*) <= H(sample) / (1 - (step / 2)^2 / 2): below 1, the
        # particle is wholly inside the conic, apart, with no minimisation
        if f_raw_max < (1.0 - 1e-12) * (1.0 - 0.125 * step * step):
            return False, 0.0, 0.0
    h_low = 1e300
    psi_low = 0.0
    for j in range(2):
        if j == 0:
            cen = b1
            fc = b1f
        else:
            cen = b2
            fc = b2f
        if fc >= 1e299:
            break
        found, qx, qy, psi_j, f_j = _brent_seed(A, B, n1, n2, cx, cy, k00, k01, k10, k11, inside, sgn,
                                                cen - step, cen + step, cen, fc, max_iter)
        if found:
            return True, qx, qy
        if f_j < h_low:
            h_low = f_j
            psi_low = psi_j
    if have_off:
        return True, off_x, off_y
    if not inside and -1.0 < h_low < 0.0:
        # outside, a flat side facing the conic: at the minimising direction the support line is
        # at distance -h < 1 from the centre, but the support point can be anywhere along a side
        # that is flat to rounding (n = 10 moves it by dpsi^(1/9)), so no |q| < 1 was seen. The
        # line's foot h d (at distance -h) is then the particle's nearest point (to the Brent
        # tolerance); the caller keeps it only if the conic point it leads to is inside the particle
        return True, h_low * math.cos(psi_low), h_low * math.sin(psi_low)
    return False, 0.0, 0.0


@njit(cache=CACHE, fastmath=FASTMATH)
def _brent_seed(A, B, n1, n2, cx, cy, k00, k01, k10, k11, inside, sgn, a, b, x0, f0, max_iter):
    """Brent minimisation (golden section + parabolic steps) of sgn·h' on [a, b] from x0, stopping
    at the first far-side support point. Returns ``(found, qx, qy, psi, f)``: psi [rad] and
    f = sgn·h'(psi) the least value found when no far-side point was."""
    cg = 0.5 * (3.0 - math.sqrt(5.0))
    x = w = v = x0
    fx = fw = fv = f0
    d = 0.0
    e = 0.0
    for _ in range(max_iter):
        xm = 0.5 * (a + b)
        tol1 = 1e-9 * abs(x) + 1e-11
        tol2 = 2.0 * tol1
        if abs(x - xm) <= tol2 - 0.5 * (b - a):
            break
        use_golden = True
        if abs(e) > tol1:
            r = (x - w) * (fx - fv)
            q = (x - v) * (fx - fw)
            p = (x - v) * q - (x - w) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            etemp = e
            e = d
            if abs(p) < abs(0.5 * q * etemp) and p > q * (a - x) and p < q * (b - x):
                d = p / q
                u = x + d
                if u - a < tol2 or b - u < tol2:
                    d = tol1 if xm - x >= 0.0 else -tol1
                use_golden = False
        if use_golden:
            e = (a - x) if x >= xm else (b - x)
            d = cg * e
        u = x + d if abs(d) >= tol1 else x + (tol1 if d >= 0.0 else -tol1)
        fu_raw, qx, qy = _conic_f(u, A, B, n1, n2, cx, cy, k00, k01, k10, k11)
        if _wrong_side(qx, qy, inside):
            return True, qx, qy, u, sgn * fu_raw
        fu = sgn * fu_raw
        if fu <= fx:
            if u >= x:
                a = x
            else:
                b = x
            v, w, x = w, x, u
            fv, fw, fx = fw, fx, fu
        else:
            if u < x:
                a = u
            else:
                b = u
            if fu <= fw or w == x:
                v, w = w, u
                fv, fw = fw, fu
            elif fu <= fv or v == x or v == w:
                v = u
                fv = fu
    return False, 0.0, 0.0, x, fx


@njit(cache=CACHE, fastmath=FASTMATH)
def _march(cx, cy, Mx, My, mx, my, A, B, n1, n2, u_in, sgn, lim, h0, u_first, xtol, max_iter):
    """Bracket and polish the crossing on one side of an inside parameter ``u_in`` along the conic.

    ``sgn`` = +1 / -1 the direction; the step starts at ``h0`` and doubles, up to ``lim``.
    ``u_first`` (NaN for none) is a first trial (the warm-start crossing). Returns ``(u, status)``:
    status 1 found, 0 no exit before ``lim`` (the curve stays inside), -1 root not converged.
    """
    h = h0
    if u_first == u_first and sgn * (u_first - u_in) > 0.0 and sgn * (lim - u_first) > 0.0:
        f, df = _curve_g(_MODE_CONIC, u_first, cx, cy, Mx, My, mx, my, A, B, n1, n2)
        if f >= 0.0:
            r, ok = _root(_MODE_CONIC, cx, cy, Mx, My, mx, my, A, B, n1, n2, u_in, u_first, u_first, xtol, max_iter,
                          f, df)
            return r, 1 if ok else -1
        u_in = u_first
        # the crossing moved outward since the last step: bracket it by Newton's steps from the warm
        # point, each doubled (a step's motion is tiny), instead of marching out from it by h0 (a
        # part of the seed's size) and polishing back from there
        for _ in range(3):
            if not (sgn * df > 0.0):
                break
            hn = -f / (sgn * df)
            if not (hn < 0.5 * h0):
                break
            u = u_in + sgn * 2.0 * hn
            if sgn * (lim - u) <= 0.0:
                break
            f2, df2 = _curve_g(_MODE_CONIC, u, cx, cy, Mx, My, mx, my, A, B, n1, n2)
            if f2 >= 0.0:
                r, ok = _root(_MODE_CONIC, cx, cy, Mx, My, mx, my, A, B, n1, n2, u_in, u, u_in + sgn * hn,
                              xtol, max_iter)
                return r, 1 if ok else -1
            u_in = u
            f = f2
            df = df2
    for _ in range(WALL_MARCH_MAX):
        u = u_in + sgn * h
        if sgn * (u - lim) >= 0.0:
            u = lim
        f, df = _curve_g(_MODE_CONIC, u, cx, cy, Mx, My, mx, my, A, B, n1, n2)
        if f >= 0.0:
            r, ok = _root(_MODE_CONIC, cx, cy, Mx, My, mx, my, A, B, n1, n2, u_in, u, u, xtol, max_iter, f, df)
            return r, 1 if ok else -1
        if u == lim:
            return u, 0
        u_in = u
        h *= 2.0
    return u_in, 0


@njit(cache=CACHE, fastmath=FASTMATH)
def _conic_probe(want_out, cx, cy, Mx, My, mx, my, A, B, n1, n2, u0, width, max_iter):
    """A conic parameter outside (``want_out``) or inside the particle, near ``[u0, u0 + width]``.

    Scans ``WALL_PROBE`` evenly spaced parameters over that range (ends included: for a whole turn
    the last repeats the first) and stops at the first that qualifies; failing that,
    golden-section search for the extreme of F (largest when ``want_out``, else smallest) within
    a step of the best sample (so up to a step beyond the range). Used only where the cheap paths have nothing to go on: the
    march went once round the conic without leaving the particle (a short stretch outside could lie
    between two of its doubling steps), and a particle that covers the conic's centre without any
    boundary point inside the conic. Returns ``(found, u)``.
    """
    sg = 1.0 if want_out else -1.0
    step = width / (WALL_PROBE - 1)
    best = -1e300
    ub = u0
    for k in range(WALL_PROBE):
        u = u0 + step * k
        f = _curve_g(_MODE_CONIC, u, cx, cy, Mx, My, mx, my, A, B, n1, n2)[0]
        if (f >= 0.0) if want_out else (f < 0.0):
            return True, u
        if sg * f > best:
            best = sg * f
            ub = u
    cg = 0.5 * (3.0 - math.sqrt(5.0))
    a = ub - step
    b = ub + step
    x1 = a + cg * (b - a)
    x2 = b - cg * (b - a)
    f1 = sg * _curve_g(_MODE_CONIC, x1, cx, cy, Mx, My, mx, my, A, B, n1, n2)[0]
    f2 = sg * _curve_g(_MODE_CONIC, x2, cx, cy, Mx, My, mx, my, A, B, n1, n2)[0]
    for _ in range(max_iter):
        if f1 >= 0.0 if want_out else f1 > 0.0:
            return True, x1
        if f2 >= 0.0 if want_out else f2 > 0.0:
            return True, x2
        if f1 > f2:
            b = x2
            x2 = x1
            f2 = f1
            x1 = a + cg * (b - a)
            f1 = sg * _curve_g(_MODE_CONIC, x1, cx, cy, Mx, My, mx, my, A, B, n1, n2)[0]
        else:
            a = x1
            x1 = x2
            f1 = f2
            x2 = b - cg * (b - a)
            f2 = sg * _curve_g(_MODE_CONIC, x2, cx, cy, Mx, My, mx, my, A, B, n1, n2)[0]
    return False, ub


@njit(cache=CACHE, fastmath=FASTMATH)
def _span_point_inside(cx, cy, Mx, My, mx, my, A, B, n1, n2, rb, a0, span, uA, uB):
    """The first of the span's start, end and middle that lies inside the particle (bounding radius
    ``rb``) and off the chord region ``(uA, uB)``; NaN if none."""
    for e in range(3):
        ue = a0 if e == 0 else (a0 + span if e == 1 else a0 + 0.5 * span)
        if _mod2pi(ue - uA) < uB - uA:
            continue
        c = math.cos(ue)
        s = math.sin(ue)
        px = cx + Mx * c + mx * s
        py = cy + My * c + my * s
        if px * px + py * py < rb * rb and _F_local(px, py, A, B, n1, n2) < 0.0:
            return ue
    return math.nan


@njit(cache=CACHE, fastmath=FASTMATH)
def _chord_d(cx, cy, Mx, My, mx, my, k00, k01, k10, k11, inside, uA, uB):
    """E, n_f and D of the chord between the conic parameters uA < uB (`_conic_chord`).
    Returns ``(ok, ex, ey, nfx, nfy, tD, uD)``; not ok for a zero-length chord."""
    ax_, ay_ = cx + Mx * math.cos(uA) + mx * math.sin(uA), cy + My * math.cos(uA) + my * math.sin(uA)
    bx_, by_ = cx + Mx * math.cos(uB) + mx * math.sin(uB), cy + My * math.cos(uB) + my * math.sin(uB)
    ex = 0.5 * (ax_ + bx_)
    ey = 0.5 * (ay_ + by_)
    chx = bx_ - ax_
    chy = by_ - ay_
    lch = math.sqrt(chx * chx + chy * chy)
    if lch <= 0.0:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    nfx = chy / lch
    nfy = -chx / lch
    if inside:
        if nfx * (ex - cx) + nfy * (ey - cy) < 0.0:
            nfx, nfy = -nfx, -nfy
    elif nfx * ex + nfy * ey < 0.0:
        nfx, nfy = -nfx, -nfy
    # D: the bisector E + t n_f meets the conic: |q(t)| = 1 in mapped space (E is inside the conic)
    qex = k00 * (ex - cx) + k01 * (ey - cy)
    qey = k10 * (ex - cx) + k11 * (ey - cy)
    qnx = k00 * nfx + k01 * nfy
    qny = k10 * nfx + k11 * nfy
    qa = qnx * qnx + qny * qny
    qb = qex * qnx + qey * qny
    qc = qex * qex + qey * qey - 1.0
    sq = math.sqrt(max(qb * qb - qa * qc, 0.0))
    tD = (-qb + sq) / qa if inside else (-qb - sq) / qa
    rD = _mod2pi(math.atan2(qey + tD * qny, qex + tD * qnx) - uA)
    if rD >= uB - uA:
        # that root lies off the arc inside the particle (it covers more than half the conic):
        # D is the other root, and n_f turns round so that D keeps its side of E
        tD = (-qb - sq) / qa if inside else (-qb + sq) / qa
        rD = _mod2pi(math.atan2(qey + tD * qny, qex + tD * qnx) - uA)
        nfx, nfy = -nfx, -nfy
        tD = -tD
    uD = uA + rD
    return True, ex, ey, nfx, nfy, tD, uD


@njit(cache=CACHE, fastmath=FASTMATH)
def _conic_chord(A, B, n1, n2, cx, cy, Mx, My, mx, my, k00, k01, k10, k11, inside, us, h0, ua0, ub0, rb,
                 xtol, xtol_len, max_iter):
    """The crossings around a conic parameter ``us`` inside the particle, then D and C.

    ``ua0``, ``ub0``: warm-start trials for the crossings (NaN for none). Returns
    ``(status, uA, uB, uD, tD, tC, ex, ey, nfx, nfy)``: status 1 found, 2 the whole conic is
    inside the particle (no crossing anywhere: checked by `_conic_probe`, not only by the march;
    or outside it only to rounding),
    0 a zero-length chord (tangency to round-off), -1 a root solve failed.

    ``D`` is the conic's point on the bisector that lies on the arc inside the particle, and
    ``n_f`` is oriented by it: from ``E`` toward ``D`` when the centre is inside the conic, from
    ``D`` toward ``E`` when outside. While that arc is the shorter one this is the chord's own
    side (away from the conic centre / the particle centre); a particle covering more than half of
    a small circle gets the far root, continuous as the arc passes a half turn (then ``E`` is the
    conic centre and only ``D`` says which way), instead of a D outside the particle and no overlap.
    """
    nan = math.nan
    uA, sa = _march(cx, cy, Mx, My, mx, my, A, B, n1, n2, us, -1.0, us - _TWO_PI, h0, ua0, xtol, max_iter)
    sb = 0
    uB = us
    if sa == 1:
        uB, sb = _march(cx, cy, Mx, My, mx, my, A, B, n1, n2, us, 1.0, uA + _TWO_PI, h0, ub0, xtol, max_iter)
    if sa < 0 or sb < 0:
        return -1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if sa == 0 or sb == 0 or uB - uA >= _TWO_PI:
        # no exit seen once round: a short stretch outside can hide between two doubling steps
        found, u_out = _conic_probe(True, cx, cy, Mx, My, mx, my, A, B, n1, n2, us, _TWO_PI, max_iter)
        if not found:
            return 2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        u_out = us + _mod2pi(u_out - us)
        uA, sa = _march(cx, cy, Mx, My, mx, my, A, B, n1, n2, us, -1.0, u_out - _TWO_PI, h0, nan, xtol, max_iter)
        uB, sb = _march(cx, cy, Mx, My, mx, my, A, B, n1, n2, us, 1.0, u_out, h0, nan, xtol, max_iter)
        if sa < 0 or sb < 0:
            return -1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        if sa == 0 or sb == 0:  # the probe's point was outside by rounding only: a grazing contact
            return 2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    ok, ex, ey, nfx, nfy, tD, uD = _chord_d(cx, cy, Mx, My, mx, my, k00, k01, k10, k11, inside, uA, uB)
    if not ok:
        return 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if uB - uA > WALL_MERGE_CHECK:
        # a chord over a large part of a small curve: the march may have jumped a short stretch
        # outside the particle between two inside regions (four crossings) and joined them. D
        # outside the particle shows it, and is itself a point outside: march again from the
        # seed point toward it, with it as the limit, and take that side's crossing
        c = math.cos(uD)
        sn = math.sin(uD)
        if _F_local(cx + Mx * c + mx * sn, cy + My * c + my * sn, A, B, n1, n2) >= 0.0:
            if uD < us:
                uA, sa = _march(cx, cy, Mx, My, mx, my, A, B, n1, n2, us, -1.0, uD, h0, nan, xtol, max_iter)
            else:
                uB, sa = _march(cx, cy, Mx, My, mx, my, A, B, n1, n2, us, 1.0, uD, h0, nan, xtol, max_iter)
            if sa != 1:
                return -1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
            ok, ex, ey, nfx, nfy, tD, uD = _chord_d(cx, cy, Mx, My, mx, my, k00, k01, k10, k11, inside, uA, uB)
            if not ok:
                return 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    tC, okc = _ray_exit(ex, ey, nfx, nfy, A, B, n1, n2, rb, -1.0, xtol_len, max_iter)
    if not okc:
        return -1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    return 1, uA, uB, uD, tD, tC, ex, ey, nfx, nfy


@njit(cache=CACHE, fastmath=FASTMATH)
def _beyond_arc_ends(A, B, n1, n2, cx, cy, Mx, My, mx, my, a0, a1):
    """True if the particle (at the origin, unrotated) lies wholly beyond one end of a circular arc
    c + M cos u + m sin u, u in [a0, a1], a1 - a0 < pi: past the line through the centre and the
    end, on the side away from the arc (a separating line, one support value per end). The arc
    lies where (x - c).t0 >= 0, t0 = dx/du at a0 ((x - c).t0 = r^2 sin(u - a0)), and where
    (x - c).t1 <= 0 at a1; a particle with max (x - c).t0 < 0 or min (x - c).t1 > 0 misses it.
    Catches a seed beside a short arc (a rim arc between two cells) whose circle it overlaps, which
    the angular test with the bounding circle leaves open."""
    for end in range(2):
        a = a0 if end == 0 else a1
        ca = math.cos(a)
        sa = math.sin(a)
        tx = -Mx * sa + mx * ca
        ty = -My * sa + my * ca
        tl = math.sqrt(tx * tx + ty * ty)
        if tl <= 0.0:
            return False
        ct = -(cx * tx + cy * ty)  # (0 - c).t
        if end == 0:
            if ct + tl * _support_local(A, B, n1, n2, tx / tl, ty / tl)[2] < 0.0:
                return True
        elif ct - tl * _support_local(A, B, n1, n2, -tx / tl, -ty / tl)[2] > 0.0:
            return True
    return False


@njit(cache=CACHE, fastmath=FASTMATH)
def _conic_local(A, B, n1, n2, cx, cy, Mx, My, mx, my, a0, a1, disc, circle, tol, max_iter, warm):
    """Arc contact in the particle frame: conic c + M cos u + m sin u, span a0 -> a1 CCW."""
    det = Mx * my - mx * My
    if det == 0.0:
        return 0, 0.0, 0.0, 0.0, 0.0, 0.0
    k00 = my / det
    k01 = -mx / det
    k10 = -My / det
    k11 = Mx / det
    # mapped particle centre (the particle centre is the local origin)
    qcx = -(k00 * cx + k01 * cy)
    qcy = -(k10 * cx + k11 * cy)
    rho = math.sqrt(qcx * qcx + qcy * qcy)
    inside = rho < 1.0
    size = max(A, B)
    xtol_len = tol * size
    big = max(math.sqrt(Mx * Mx + My * My), math.sqrt(mx * mx + my * my))
    xtol = xtol_len / big  # parameter tolerance (|dW/du| <= larger semi-axis)
    rb = _rbound(A, B, n1, n2)
    # ------------------------------------------------------------------ crossings on the full conic
    if disc and circle:
        r = math.sqrt(abs(det))
        dcen = math.sqrt(cx * cx + cy * cy)
        if dcen == 0.0:
            warm[2] = 0.0
            if r < A:
                return -1, 0.0, 0.0, 0.0, 0.0, 0.0  # concentric circle inside the disc: no direction
            return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        if inside:
            if dcen + A <= r:
                warm[2] = 0.0
                return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        elif dcen >= r + A:
            warm[2] = 0.0
            return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        if dcen + r <= A:
            # degenerate: the circle wholly inside the disc; the same fallback as the general path
            warm[2] = 0.0
            return 2, A - dcen + r, cx / dcen, cy / dcen, cx, cy
        ux = cx / dcen
        uy = cy / dcen
        aa = (dcen * dcen + A * A - r * r) / (2.0 * dcen)  # radical line, from the disc centre toward c
        ww = math.sqrt(max(A * A - aa * aa, 0.0))
        ex = aa * ux
        ey = aa * uy
        ax_ = ex + ww * uy
        ay_ = ey - ww * ux
        bx_ = ex - ww * uy
        by_ = ey + ww * ux
        # mapped angles of A, B about the centre (circle: K = r R(-th), the angle is the wall's angle)
        phA = math.atan2(k10 * (ax_ - cx) + k11 * (ay_ - cy), k00 * (ax_ - cx) + k01 * (ay_ - cy))
        phB = math.atan2(k10 * (bx_ - cx) + k11 * (by_ - cy), k00 * (bx_ - cx) + k01 * (by_ - cy))
        if inside:
            nfx, nfy = -ux, -uy
            tD = aa - (dcen - r)  # D = (dcen - r) u, E = aa u, along n_f = -u
            tC = A + aa
        else:
            nfx, nfy = ux, uy
            tD = (dcen - r) - aa
            tC = A - aa
        phD = math.atan2(k10 * (ex + tD * nfx - cx) + k11 * (ey + tD * nfy - cy),
                         k00 * (ex + tD * nfx - cx) + k01 * (ey + tD * nfy - cy))
        phB = phD + abs(_wrap(phB - phD))
        phA = phD - abs(_wrap(phA - phD))
        uA = phA
        uB = phB
        uD = phD
        case, u_end, end = _pick_case(uA, uB, uD, a0, a1, True)
    else:
        # bounding-circle reject: the particle's circle (radius rb) maps inside a circle of rb / b_min
        b_min = abs(det) / big
        if (inside and rho + rb / b_min < 1.0) or (not inside and rho - rb / b_min > 1.0):
            warm[2] = 0.0
            return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        if circle:
            # support-function certificate, one support value: with d = centre - circle centre and
            # q = p - centre, |p - c|^2 = |d|^2 + 2 d.q + |q|^2, d.q <= |d| h(u) (u = d / |d|) and
            # |q| <= rb: inside, max |p - c| <= sqrt(|d|^2 + 2 |d| h(u) + rb^2) < r means apart
            # (error ~ rb^2 / 2|d| for a seed in a large drum; `_conic_seed`'s scan bound is
            # tighter); outside, every p has (p - c).u >= |d| - h(-u), so |d| - h(-u) > r means
            # apart (the separating axis along the centre line: exact when the nearest point lies
            # on it).
            dcen = math.sqrt(cx * cx + cy * cy)
            r2 = abs(det)
            if dcen > 0.0:
                if inside:
                    h = _support_local(A, B, n1, n2, -cx / dcen, -cy / dcen)[2]
                    if dcen * dcen + 2.0 * dcen * h + rb * rb < r2:
                        warm[2] = 0.0
                        return 0, 0.0, 0.0, 0.0, 0.0, 0.0
                else:
                    h = _support_local(A, B, n1, n2, cx / dcen, cy / dcen)[2]
                    if dcen - h > math.sqrt(r2):
                        warm[2] = 0.0
                        return 0, 0.0, 0.0, 0.0, 0.0, 0.0
            # angular certificate for a short arc (a cell's rounded edge): seen from the circle's
            # centre the particle lies within asin(rb / |d|) of its centre's angle; if the span is
            # farther round than that, no particle point is on the arc (and D, a particle point
            # between the crossings, cannot be either)
            span = a1 - a0
            if dcen > rb and span < _TWO_PI * (1.0 - 1e-12):
                phi = math.atan2(-cy, -cx) - math.atan2(My, Mx)  # wall-frame angle of the centre
                rel = _mod2pi(phi - a0)
                if rel > span:
                    gap = min(rel - span, _TWO_PI - rel)
                    if gap > math.asin(rb / dcen) * (1.0 + 1e-9) + 1e-12:
                        warm[2] = 0.0
                        return 0, 0.0, 0.0, 0.0, 0.0, 0.0
                    if span < math.pi and _beyond_arc_ends(A, B, n1, n2, cx, cy, Mx, My, mx, my, a0, a1):
                        warm[2] = 0.0
                        return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        found = False
        us = 0.0
        if warm[2] != 0.0:
            us = 0.5 * (warm[0] + warm[1])
            found = _curve_g(_MODE_CONIC, us, cx, cy, Mx, My, mx, my, A, B, n1, n2)[0] < 0.0
        if not found:
            us = math.atan2(qcy, qcx)
            found = _curve_g(_MODE_CONIC, us, cx, cy, Mx, My, mx, my, A, B, n1, n2)[0] < 0.0
            # a probe off the span is no seed when the particle may also cross the span elsewhere
            if found and (a1 - a0) < _TWO_PI * (1.0 - 1e-12) and _mod2pi(us - a0) > a1 - a0 and rb / b_min >= rho:
                found = False
        if not found:
            psi0 = math.atan2(qcy, qcx) if inside else math.atan2(-qcy, -qcx)
            ok, px_, py_ = _conic_seed(A, B, n1, n2, cx, cy, k00, k01, k10, k11, rho, rb / b_min, inside, psi0,
                                       max_iter, a0, a1 - a0)
            if not ok:
                warm[2] = 0.0
                if inside or cx * cx + cy * cy > rb * rb or _F_local(cx, cy, A, B, n1, n2) >= 0.0:
                    return 0, 0.0, 0.0, 0.0, 0.0, 0.0
                # outside, yet the particle covers the conic's centre: no boundary point of it lies
                # inside the conic (the support search found none), so the whole conic may lie
                # inside the particle (an elongated seed over a small fillet's circle). Any conic
                # point inside is a seed; the chord below decides the rest
                found, us = _conic_probe(False, cx, cy, Mx, My, mx, my, A, B, n1, n2, 0.0, _TWO_PI, max_iter)
                if not found:
                    return 0, 0.0, 0.0, 0.0, 0.0, 0.0
            else:
                # the segment (mapped centre -> far support point) crosses the unit circle inside the
                # particle
                ddx = px_ - qcx
                ddy = py_ - qcy
                qa = ddx * ddx + ddy * ddy
                qb = qcx * ddx + qcy * ddy
                qc = qcx * qcx + qcy * qcy - 1.0
                disc_q = max(qb * qb - qa * qc, 0.0)
                if inside:
                    tau = (-qb + math.sqrt(disc_q)) / qa
                else:
                    tau = (-qb - math.sqrt(disc_q)) / qa
                us = math.atan2(qcy + tau * ddy, qcx + tau * ddx)
                if _curve_g(_MODE_CONIC, us, cx, cy, Mx, My, mx, my, A, B, n1, n2)[0] >= 0.0:
                    warm[2] = 0.0
                    return 0, 0.0, 0.0, 0.0, 0.0, 0.0  # tangency to round-off: zero overlap
        h0 = _MARCH_FRAC * min(A, B) / big
        ua0 = math.nan
        ub0 = math.nan
        if warm[2] != 0.0:
            ua0 = us + _wrap(warm[0] - us)
            ub0 = us + _wrap(warm[1] - us)
        span = a1 - a0
        st, uA, uB, uD, tD, tC, ex, ey, nfx, nfy = _conic_chord(
            A, B, n1, n2, cx, cy, Mx, My, mx, my, k00, k01, k10, k11, inside, us, h0, ua0, ub0, rb,
            xtol, xtol_len, max_iter)
        case = 0
        u_end = 0.0
        end = 0
        if st == 1:
            case, u_end, end = _pick_case(uA, uB, uD, a0, a1, True)
            if case == 0 and span < _TWO_PI * (1.0 - 1e-12):
                # the chord around this seed misses the span, but the conic may cut the particle
                # twice (four crossings: a long seed across a small circle) with the span in the
                # other piece: a span end or its middle inside the particle is a seed there
                ue = _span_point_inside(cx, cy, Mx, My, mx, my, A, B, n1, n2, rb, a0, span, uA, uB)
                if ue == ue:
                    st2, uA2, uB2, uD2, tD2, tC2, ex2, ey2, nfx2, nfy2 = _conic_chord(
                        A, B, n1, n2, cx, cy, Mx, My, mx, my, k00, k01, k10, k11, inside, ue, h0, math.nan,
                        math.nan, rb, xtol, xtol_len, max_iter)
                    if st2 == 1:  # else the first chord's answer (apart) stands: it has crossings
                        uA, uB, uD, tD, tC, ex, ey, nfx, nfy = uA2, uB2, uD2, tD2, tC2, ex2, ey2, nfx2, nfy2
                        case, u_end, end = _pick_case(uA, uB, uD, a0, a1, True)
        if st != 1:
            warm[2] = 0.0
            if st == -1:
                return -1, 0.0, 0.0, 0.0, 0.0, 0.0
            if st == 0:
                return 0, 0.0, 0.0, 0.0, 0.0, 0.0  # tangency to round-off: zero overlap
            # st == 2: the whole conic stays inside the particle: degenerate fallback, code 2
            dd = math.sqrt(cx * cx + cy * cy)
            if dd == 0.0:
                return -1, 0.0, 0.0, 0.0, 0.0, 0.0
            s_out, ok = _ray_exit(cx, cy, cx / dd, cy / dd, A, B, n1, n2, rb, -1.0, xtol_len, max_iter)
            return 2, s_out + big, cx / dd, cy / dd, cx, cy
    if case == 0:
        warm[2] = 0.0
        return 0, 0.0, 0.0, 0.0, 0.0, 0.0
    warm[0] = uA
    warm[1] = uB
    warm[2] = 1.0 if case == 1 else 2.0 + end
    warm[3] = uD
    delta = tC - tD
    if case == 1:
        if delta <= 0.0:
            return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        return 1, delta, nfx, nfy, ex, ey
    vx = cx + Mx * math.cos(u_end) + mx * math.sin(u_end)
    vy = cy + My * math.cos(u_end) + my * math.sin(u_end)
    if disc and circle:
        rv = math.sqrt(vx * vx + vy * vy)
        if rv >= A:
            return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        s = A - rv
        if rv <= 0.0:
            return 1, s, nfx, nfy, vx, vy
        lam = -tD / delta if delta > 0.0 else 0.0
        mxx = vx / rv
        myy = vy / rv
        return 1, s, mxx, myy, vx + lam * s * mxx, vy + lam * s * myy
    return _vertex(vx, vy, ex, ey, nfx, nfy, tD, tC, A, B, n1, n2, rb, xtol_len, max_iter)


# ----------------------------------------------------------------------------------------------- kernels
@njit(cache=CACHE, fastmath=FASTMATH)
def _wall_contact(x, y, th, A, B, n1, n2, kind, params, tol, max_iter, warm):
    """Contact of one posed particle with one wall, both in the wall's own frame.

    Args:
        x, y: particle centre [m]; th: orientation [rad]; A, B [m], n1, n2: shape.
        kind: one of ``WALL_*``; params: (8,) float64 row (solver.model).
        tol: tolerance relative to the particle size max(A, B); max_iter: bound on every solve.
        warm: (4,) float64 in/out ``[uA, uB, flag, uD]``: flag 0 cold (or apart); after a contact 1 for
            a face contact, 2 / 3 for a vertex contact at the wall's first / last end (``wall_joints``).

    Returns:
        ``(code, overlap [m], nx, ny, px [m], py [m])``: normal from the particle to the wall, point
        in the wall frame; code 0 apart, 1 contact, 2 contact after a fallback, -1 failed.
    """
    c = math.cos(th)
    s = math.sin(th)
    disc = A == B and n1 == 2.0 and n2 == 2.0
    if kind == WALL_SEGMENT:
        p0x = c * (params[0] - x) + s * (params[1] - y)
        p0y = -s * (params[0] - x) + c * (params[1] - y)
        p1x = c * (params[2] - x) + s * (params[3] - y)
        p1y = -s * (params[2] - x) + c * (params[3] - y)
        code, ov, nx, ny, px, py = _seg_local(A, B, n1, n2, p0x, p0y, p1x, p1y, disc, tol, max_iter, warm)
    elif kind == WALL_ARC or kind == WALL_ELLIPSE_ARC:
        ccx = c * (params[0] - x) + s * (params[1] - y)
        ccy = -s * (params[0] - x) + c * (params[1] - y)
        if kind == WALL_ARC:
            r = params[2]
            wMx, wMy = r, 0.0
            a0 = params[3]
            a1 = params[4]
            circle = True
        else:
            wMx, wMy = params[2], params[3]
            a0 = params[5]
            a1 = params[6]
            circle = False
        if kind == WALL_ARC:
            wmx, wmy = 0.0, params[2]
        else:
            wmx, wmy = -params[4] * wMy, params[4] * wMx
        Mx = c * wMx + s * wMy
        My = -s * wMx + c * wMy
        mx = c * wmx + s * wmy
        my = -s * wmx + c * wmy
        code, ov, nx, ny, px, py = _conic_local(
            A, B, n1, n2, ccx, ccy, Mx, My, mx, my, a0, a1, disc, circle, tol, max_iter, warm
        )
    else:
        return -1, 0.0, 0.0, 0.0, 0.0, 0.0
    if code == 0 or code == -1:
        return code, 0.0, 0.0, 0.0, 0.0, 0.0
    return code, ov, c * nx - s * ny, s * nx + c * ny, x + c * px - s * py, y + s * px + c * py


@njit(cache=CACHE, fastmath=FASTMATH)
def _wall_bbox(kind, params):
    """Exact axis-aligned box ``(xmin, ymin, xmax, ymax)`` [m] of one wall curve (its span only)."""
    if kind == WALL_SEGMENT:
        return (min(params[0], params[2]), min(params[1], params[3]),
                max(params[0], params[2]), max(params[1], params[3]))
    cx = params[0]
    cy = params[1]
    if kind == WALL_ARC:
        Mx, My, mx, my = params[2], 0.0, 0.0, params[2]
        a0, a1 = params[3], params[4]
    else:
        Mx, My = params[2], params[3]
        mx, my = -params[4] * My, params[4] * Mx
        a0, a1 = params[5], params[6]
    span = a1 - a0
    xmin = ymin = 1e300
    xmax = ymax = -1e300
    # end points, then the stationary parameters of x(u) and y(u) that lie on the span
    for k in range(6):
        if k == 0:
            u = a0
        elif k == 1:
            u = a1
        elif k == 2:
            u = math.atan2(mx, Mx)
        elif k == 3:
            u = math.atan2(mx, Mx) + math.pi
        elif k == 4:
            u = math.atan2(my, My)
        else:
            u = math.atan2(my, My) + math.pi
        if k >= 2 and _mod2pi(u - a0) > span:
            continue
        px = cx + Mx * math.cos(u) + mx * math.sin(u)
        py = cy + My * math.cos(u) + my * math.sin(u)
        xmin = min(xmin, px)
        xmax = max(xmax, px)
        ymin = min(ymin, py)
        ymax = max(ymax, py)
    return xmin, ymin, xmax, ymax


@njit(cache=CACHE, fastmath=FASTMATH)
def _wall_contact_many(pose, shape, kind, params, tol, max_iter, warm, out, code):
    for k in range(pose.shape[0]):
        cd, ov, nx, ny, px, py = _wall_contact(
            pose[k, 0], pose[k, 1], pose[k, 2], shape[k, 0], shape[k, 1], shape[k, 2], shape[k, 3],
            kind[k], params[k], tol, max_iter, warm[k],
        )
        code[k] = cd
        out[k, 0] = ov
        out[k, 1] = nx
        out[k, 2] = ny
        out[k, 3] = px
        out[k, 4] = py


@njit(cache=CACHE, fastmath=FASTMATH)
def _wall_bbox_many(kind, params, out):
    for k in range(kind.shape[0]):
        b = _wall_bbox(kind[k], params[k])
        for j in range(4):
            out[k, j] = b[j]


@njit(cache=CACHE, fastmath=FASTMATH)
def _curve_side(kind, params, x, y):
    """Signed side of a point [m] relative to a wall's *full* curve (no span test), > 0 on + side:
    segment: (p1 - p0) x (q - p0) [m^2] (+ on the left of the direction first -> last end);
    circle: |q - c|^2 - R^2 [m^2] (+ outside); ellipse: (u/a)^2 + (v/b)^2 - 1 [-] (+ outside).
    The same side the narrow phase puts the seed on (walls are two-sided)."""
    if kind == WALL_SEGMENT:
        return ((params[2] - params[0]) * (y - params[1])
                - (params[3] - params[1]) * (x - params[0]))
    dx = x - params[0]
    dy = y - params[1]
    if kind == WALL_ARC:
        return dx * dx + dy * dy - params[2] * params[2]
    a = math.sqrt(params[2] * params[2] + params[3] * params[3])
    b = params[4] * a
    if a <= 0.0 or b <= 0.0:
        return 0.0
    u = (params[2] * dx + params[3] * dy) / a
    v = (-params[3] * dx + params[2] * dy) / a
    return (u / a) ** 2 + (v / b) ** 2 - 1.0


@njit(cache=CACHE, fastmath=FASTMATH)
def _curve_point(kind, params, t):
    """(x, y) [m] of a circular (angle t [rad]) or elliptic (parameter t) arc's curve."""
    ct = math.cos(t)
    st = math.sin(t)
    if kind == WALL_ARC:
        return params[0] + params[2] * ct, params[1] + params[2] * st
    return (params[0] + params[2] * ct - params[4] * params[3] * st,
            params[1] + params[3] * ct + params[4] * params[2] * st)


@njit(cache=CACHE, fastmath=FASTMATH)
def _wall_end(kind, params, end):
    """(x, y) [m] of a wall's first (end 0) or last (end 1) end (`wall_endpoints`)."""
    if kind == WALL_SEGMENT:
        return params[2 * end], params[2 * end + 1]
    return _curve_point(kind, params, params[(3 if kind == WALL_ARC else 5) + end])


#: `_joint_zone` results: smooth joint / seed centre in the wedge (concave, both faces real) /
#: outside the wedge beyond both walls' curves / outside it on the wedge side of this wall only
#: (this wall's face would push from the wrong side) / on the wedge side of the neighbour only
ZONE_SMOOTH = -1
ZONE_CONCAVE = 0
ZONE_BEYOND_BOTH = 1
ZONE_WRONG_SELF = 2
ZONE_WRONG_OTHER = 3


@njit(cache=CACHE, fastmath=FASTMATH)
def _joint_zone(kind, params, kind2, params2, flags, x, y):
    """Where a seed centre (x, y) [m] lies relative to the joint of a wall (kind, params) and one
    neighbour (kind2, params2), flags the `wall_joints` bits of that pair: one of ZONE_*."""
    if flags & JOINT_SMOOTH:
        return ZONE_SMOOTH
    in1 = (_curve_side(kind, params, x, y) > 0.0) == ((flags & JOINT_WEDGE_SELF) != 0)
    in2 = (_curve_side(kind2, params2, x, y) > 0.0) == ((flags & JOINT_WEDGE_OTHER) != 0)
    if in1 and in2:
        return ZONE_CONCAVE
    if in1:
        return ZONE_WRONG_SELF
    if in2:
        return ZONE_WRONG_OTHER
    return ZONE_BEYOND_BOTH


# ----------------------------------------------------------------------------------------------- numpy API
def _check_walls(wall_kind, wall_params, n: int | None = None):
    kind = np.asarray(wall_kind, dtype=np.int64).reshape(-1)
    params = np.asarray(wall_params, dtype=np.float64)
    if params.ndim == 1:
        params = params.reshape(1, -1)
    if params.ndim != 2 or params.shape[1] != 8:
        raise ValueError(f"wall_params: expected (N, 8) float64 rows (solver.model), got shape {np.shape(wall_params)}")
    if n is None:
        n = max(len(kind), len(params))
    if len(kind) == 1 and n > 1:
        kind = np.full(n, kind[0], dtype=np.int64)
    if len(params) == 1 and n > 1:
        params = np.repeat(params, n, axis=0)
    if len(kind) != n or len(params) != n:
        raise ValueError(f"wall_kind / wall_params: expected {n} rows, got {len(kind)} and {len(params)}")
    bad = ~np.isin(kind, (WALL_SEGMENT, WALL_ARC, WALL_ELLIPSE_ARC))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ValueError(f"wall_kind[{k}] = {kind[k]}: expected 0 (segment), 1 (arc) or 2 (elliptic arc)")
    if not np.isfinite(params).all():
        k = int(np.flatnonzero(~np.isfinite(params).all(axis=1))[0])
        raise ValueError(f"wall_params[{k}] = {params[k].tolist()}: expected finite values")
    return np.ascontiguousarray(kind), np.ascontiguousarray(params)


def wall_contact_batch(pose, shape, wall_kind, wall_params, *, tol=1e-10, max_iter=50, warm=None):
    """Particle–wall contacts, one wall per particle (rows broadcast when one of them has one row).

    Args:
        pose: (N, 3) float64 ``[x m, y m, theta rad]`` in the wall's own frame (or (3,)).
        shape: (N, 4) float64 ``[A m, B m, n1, n2]`` (or (4,)).
        wall_kind: (N,) int64 (or scalar), one of ``solver.model.WALL_*``.
        wall_params: (N, 8) float64 rows as in ``solver.model`` (or (8,)).
        tol: solve tolerance relative to the particle size ``max(A, B)``.
        max_iter: bound on every iterative solve.
        warm: optional (N, 4) float64 warm-start storage, updated in place (zeros: cold).

    Returns:
        ``(overlap (N,) [m], normal (N, 2), point (N, 2) [m], ok (N,) bool)``: overlap 0 where apart;
        unit normal from the particle toward the wall (force on the particle along -normal); contact
        point in the wall frame; ``ok`` False where the solve failed (kernel code -1).
    """
    p = np.asarray(pose, dtype=np.float64)
    if p.ndim == 1:
        p = p.reshape(1, -1)
    if p.ndim != 2 or p.shape[1] != 3 or not np.isfinite(p).all():
        raise ValueError(f"pose: expected finite (N, 3) [x m, y m, theta rad], got shape {np.shape(pose)}")
    s = check_shapes(shape)
    n = max(len(p), len(s), np.size(wall_kind), len(np.atleast_2d(np.asarray(wall_params))))
    if len(p) == 1 and n > 1:
        p = np.repeat(p, n, axis=0)
    if len(s) == 1 and n > 1:
        s = np.repeat(s, n, axis=0)
    if len(p) != n or len(s) != n:
        raise ValueError(f"pose / shape: expected {n} rows, got {len(p)} and {len(s)}")
    kind, params = _check_walls(wall_kind, wall_params, n)
    if warm is None:
        warm = np.zeros((n, 4))
    elif warm.shape != (n, 4) or warm.dtype != np.float64 or not warm.flags.c_contiguous:
        raise ValueError(f"warm: expected a C-contiguous ({n}, 4) float64 array")
    out = np.zeros((n, 5))
    code = np.zeros(n, dtype=np.int64)
    _wall_contact_many(np.ascontiguousarray(p), s, kind, params, float(tol), int(max_iter), warm, out, code)
    return out[:, 0].copy(), out[:, 1:3].copy(), out[:, 3:5].copy(), code >= 0


def wall_bbox(wall_kind, wall_params):
    """Exact axis-aligned boxes of wall curves.

    Args:
        wall_kind: (W,) int64 (or scalar); wall_params: (W, 8) float64 (or (8,)), as in ``solver.model``.

    Returns:
        (W, 4) float64 [m] ``[xmin, ymin, xmax, ymax]``.
    """
    kind, params = _check_walls(wall_kind, wall_params)
    out = np.empty((len(kind), 4))
    _wall_bbox_many(kind, params, out)
    return out


def wall_endpoints(wall_kind, wall_params):
    """First and last end of every wall curve (segment ends; arc ends at a0 and a1, CCW).

    Returns:
        (W, 2, 2) float64 [m]: ``[w, end, (x, y)]``, end 0 first, 1 last (the span's order).
    """
    kind, p = _check_walls(wall_kind, wall_params)
    out = np.zeros((len(kind), 2, 2))
    for w, k in enumerate(kind):
        for e in range(2):
            out[w, e] = _wall_end(int(k), p[w], e)
    return out


def wall_tangents(wall_kind, wall_params):
    """Unit tangent of every wall at its two ends, pointing along the span (first to last end).

    Returns:
        (W, 2, 2) float64: ``[w, end, (tx, ty)]``.
    """
    kind, p = _check_walls(wall_kind, wall_params)
    out = np.zeros((len(kind), 2, 2))
    for w, k in enumerate(kind):
        if k == WALL_SEGMENT:
            d = p[w, 2:4] - p[w, 0:2]
            nrm = float(np.hypot(*d))
            out[w, :] = d / nrm if nrm > 0.0 else (1.0, 0.0)
        elif k == WALL_ARC:
            for e, a in enumerate((p[w, 3], p[w, 4])):
                out[w, e] = (-math.sin(a), math.cos(a))
        else:
            mx, my, ratio = p[w, 2], p[w, 3], p[w, 4]
            for e, t in enumerate((p[w, 5], p[w, 6])):
                v = np.array((-mx * math.sin(t) - ratio * my * math.cos(t),
                              -my * math.sin(t) + ratio * mx * math.cos(t)))
                out[w, e] = v / np.hypot(*v)
    return out


def _side_grad(kind, p, x, y):
    """Gradient of `_curve_side` at (x, y) (numpy level, setup only): the + side's normal."""
    if kind == WALL_SEGMENT:
        return np.array((-(p[3] - p[1]), p[2] - p[0]))
    if kind == WALL_ARC:
        return 2.0 * np.array((x - p[0], y - p[1]))
    a = math.hypot(p[2], p[3])
    b = p[4] * a
    c, s = p[2] / a, p[3] / a
    u = c * (x - p[0]) + s * (y - p[1])
    v = -s * (x - p[0]) + c * (y - p[1])
    return 2.0 * u / (a * a) * np.array((c, s)) + 2.0 * v / (b * b) * np.array((-s, c))


def _span_mid(kind, p):
    """A point [m] in the middle of a wall's span (setup only)."""
    if kind == WALL_SEGMENT:
        return 0.5 * (p[0:2] + p[2:4])
    j = 3 if kind == WALL_ARC else 5
    return np.array(_curve_point(int(kind), p, 0.5 * (p[j] + p[j + 1])))


class JointError(ValueError):
    """More than ``JOINT_MAX + 1`` walls of one part end at one point (``wall_joints``).

    Attributes: walls (list of wall indices), part (part index), point ((x, y) [m]), so that a
    caller that knows the walls' layers can name them."""

    def __init__(self, walls, part, point):
        self.walls = list(walls)
        self.part = part
        self.point = point
        names = ", ".join(str(w) for w in self.walls)
        super().__init__(f"walls {names} (part {part}) all end at ({point[0]:.9g}, {point[1]:.9g}) m: "
                         f"at most {JOINT_MAX + 1} walls may meet at one joint")


def full_curves(wall_kind, wall_params) -> np.ndarray:
    """(W,) bool: the walls that are a whole circle or ellipse (a span of 2 pi): they have no
    ends. wall_kind (W,), wall_params (W, 8): as in ``solver.model``."""
    kind = np.asarray(wall_kind)
    p = np.asarray(wall_params, dtype=np.float64).reshape(-1, 8)
    span = np.where(kind == WALL_ARC, p[:, 4] - p[:, 3], p[:, 6] - p[:, 5])
    return (kind != WALL_SEGMENT) & (span >= _TWO_PI * (1.0 - 1e-12))


def wall_joints(wall_kind, wall_params, wall_part=None, tol=JOINT_TOL):
    """Every other wall sharing each wall end (on the same part), for the engine's joint rule.

    Args:
        wall_kind (W,), wall_params (W, 8): as in ``solver.model``; wall_part (W,) int64 (default: one
        part); tol [m]: ends closer than this are one joint.

    Returns:
        ``(joint, end, flags)``, each (W, 2, JOINT_MAX) int64, ``[w, e, j]`` for the j-th
        neighbour of wall w's end e (ascending wall index, padded with -1; a closed full circle or
        ellipse has no ends): ``joint`` the neighbour wall, ``end`` which of its ends lies at the
        joint (0 / 1, -1 as padding), ``flags`` the bits JOINT_SMOOTH (the two meet within
        ``SMOOTH_JOINT_DEG`` of a straight continuation), JOINT_WEDGE_SELF / JOINT_WEDGE_OTHER
        (the pair's wedge, the sector under 180 deg between the two walls' tangents at the joint,
        lies on the + side of wall w's / the neighbour's full curve, `_curve_side`; see "Joints"
        in the module docstring).

    Raises:
        JointError (a ValueError): more than JOINT_MAX + 1 walls meet at one point (names the walls
            and the point).
    """
    kind, p = _check_walls(wall_kind, wall_params)
    W = len(kind)
    part = np.zeros(W, dtype=np.int64) if wall_part is None else np.asarray(wall_part, dtype=np.int64)
    ends = wall_endpoints(kind, p).reshape(-1, 2)
    closed = full_curves(kind, p)
    joint = np.full((W, 2, JOINT_MAX), -1, dtype=np.int64)
    jend = np.full((W, 2, JOINT_MAX), -1, dtype=np.int64)
    flags = np.zeros((W, 2, JOINT_MAX), dtype=np.int64)
    if W < 2:
        return joint, jend, flags
    owner = np.repeat(np.arange(W), 2)
    tan = wall_tangents(kind, p)
    cos_smooth = math.cos(math.radians(SMOOTH_JOINT_DEG))
    # sort the 2W ends along x to compare only neighbours within tol
    order = np.argsort(ends[:, 0], kind="stable")
    xs = ends[order, 0]
    for a_pos, a in enumerate(order):
        wa = owner[a]
        ea = int(a % 2)
        if closed[wa]:
            continue
        b_pos = a_pos + 1
        while b_pos < len(order) and xs[b_pos] - xs[a_pos] <= tol:
            b_pos += 1
        lo = a_pos - 1
        while lo >= 0 and xs[a_pos] - xs[lo] <= tol:
            lo -= 1
        near: dict[int, tuple[float, int]] = {}  # neighbour wall -> (distance, its end)
        for c in order[lo + 1:b_pos]:
            wc = int(owner[c])
            if wc == wa or closed[wc] or part[wc] != part[wa]:
                continue
            d = float(np.hypot(*(ends[c] - ends[a])))
            if d <= tol and (wc not in near or d < near[wc][0]):
                near[wc] = (d, int(c % 2))
        if len(near) > JOINT_MAX:
            raise JointError(sorted([int(wa), *near]), int(part[wa]),
                             (float(ends[a, 0]), float(ends[a, 1])))
        away = tan[wa, ea] * (1.0 if ea == 0 else -1.0)  # leaves the joint along wall wa
        V = ends[a]
        na = _side_grad(kind[wa], p[wa], V[0], V[1])
        for j, wc in enumerate(sorted(near)):
            ec = near[wc][1]
            away2 = tan[wc, ec] * (1.0 if ec == 0 else -1.0)
            nc = _side_grad(kind[wc], p[wc], V[0], V[1])
            f = JOINT_SMOOTH if float(away @ away2) <= -cos_smooth else 0
            # the wedge is the side of wa's curve that wc leaves into (and vice versa); at a cusp
            # (tangents parallel) the side the other wall's middle lies on
            d_self = float(na @ away2)
            if abs(d_self) <= 1e-9 * float(np.hypot(*na)):
                d_self = float(na @ (_span_mid(kind[wc], p[wc]) - V))
            d_other = float(nc @ away)
            if abs(d_other) <= 1e-9 * float(np.hypot(*nc)):
                d_other = float(nc @ (_span_mid(kind[wa], p[wa]) - V))
            if d_self > 0.0:
                f |= JOINT_WEDGE_SELF
            if d_other > 0.0:
                f |= JOINT_WEDGE_OTHER
            joint[wa, ea, j] = wc
            jend[wa, ea, j] = ec
            flags[wa, ea, j] = f
    return joint, jend, flags


def joint_kind(wall_kind, wall_params, w, w2, flags, points):
    """What the joint of walls w and w2 is as seen from seed centres at `points`.

    Args:
        wall_kind (W,), wall_params (W, 8): as in ``solver.model``; w, w2: the two walls; flags: the
        `wall_joints` flags of the pair (``flags[w, e, j]`` with ``joint[w, e, j] == w2``);
        points: (N, 2) float64 [m] seed centres (or (2,)).

    Returns:
        (N,) int64: JOINT_SMOOTH_KIND, JOINT_CONCAVE (the centre inside the wedge between the two
        walls: both face contacts are real) or JOINT_CONVEX (outside it: the walls' corner points at
        the seed, at most one contact counts).
    """
    kind, p = _check_walls(wall_kind, wall_params)
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    out = np.empty(len(pts), dtype=np.int64)
    for k, (x, y) in enumerate(pts):
        z = _joint_zone(kind[w], p[w], kind[w2], p[w2], int(flags), float(x), float(y))
        out[k] = (JOINT_SMOOTH_KIND if z == ZONE_SMOOTH else JOINT_CONCAVE if z == ZONE_CONCAVE
                  else JOINT_CONVEX)
    return out
