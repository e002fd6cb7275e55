"""Particle–particle narrow phase for 2D superellipses: the founding paper's chord geometry and the MTD.

Geometry (Fu Hong et al. 2008 §2.2, DESIGN.md §3): where the boundaries of particles i and j cross at
two points A, B, the contact point is the midpoint m of AB, the normal n is perpendicular to AB and
points from i to j, and the overlap is |CD|, where C is i's boundary point on the perpendicular
bisector of AB inside j and D is j's boundary point on it inside i. No crossing: apart; a tangent
(A == B): zero overlap. The MTD geometry instead uses the minimum translational distance
``delta = min_phi h_i(n) + h_j(-n) - (c_j - c_i)·n`` over the closed-form support function ``h``
(``solver.shapes``), normal ``n(phi*)`` and the midpoint of the two support points. Both definitions
agree as ``delta -> 0`` (research/superellipse-dem.md §1.2).

Methods (``METHODS``, ids in ``METHOD_IDS``):

- ``"paper"`` (0): exactly as published. Reject by bounding circles and the exact bounding rectangles
  (axis-aligned boxes of the rotated shapes); start Newton's method with a downhill factor λ
  (牛顿下山法: the full step is halved until ``|(F_i, F_j)|`` decreases) on ``F_i = F_j = 0`` from two
  corners of the rectangles' overlap region where the two rectangle outlines cross (the paper's
  "intersection points of the two bounding rectangles"; if the outlines do not cross twice, two
  opposite corners of the overlap region). C and D by a safeguarded 1-D Newton along the bisector;
  the normal's sign is the paper's local x axis, ``n·(c_j - c_i) > 0``. Both starts failing: apart
  (the paper's "no root"); one root, or both starts on the same root: **failure** (code -1). It never
  falls back and has no disc fast path, because it is the baseline being measured.
- ``"intersection"`` (1): the same geometry solved robustly. i's boundary is walked in a smooth
  two-chart parameter ``tau`` (below). **The cheaper boundary is walked** (``_intersection_cold``):
  when j's boundary is cheaper to walk than i's (``_walk_rank``: disc/ellipse < integer or
  half-integer n1 == n2 < any other; ties keep i), the cold solve is that of (j, i), mapped back
  (same overlap and point bit for bit, normal negated; warm data stored in (i, j) terms, below), so
  an n = 3 seed against an ellipse costs what the ellipse against the n = 3 seed costs. **A disc or
  ellipse walked** is walked by its rational half-angle parameter instead (``solver.ellipse_pair``:
  against a disc or ellipse the crossings are the roots of a quartic, against any other shape of
  F_j with one ``pow`` per axis; a pair just apart is settled there when the axis it offers, the
  other particle's normal where the search stopped at a minimum of its F along the walked boundary,
  separates them by support values); what it does not settle goes on
  as below. The MTD fallback and its chord retry walk i as given. Seed: i's support point towards c_j (the unit
  centre line, no trigonometry), after a separating-axis test
  along the centre line (``h_i(u) + h_j(-u) < |c_j - c_i|``: apart, two support evaluations; the
  exact h_j only when h_i plus a lower bound of h_j, ``_support_lower`` (an inscribed octagon or
  ellipse, no ``pow``), leaves it open); if it is
  not inside j, i's support point along j's inward gradient there (one step of the common-normal fixed
  point, ``NORMAL_SEED_ITERS``) replaces it when F_j is lower; if that is still not inside j,
  ``f(tau) = F_j(x_i(tau))`` is minimised along i's boundary from there (Newton steps on a
  transform of f that grows like the squared distance, else a first step towards j's boundary and
  secant steps on f'/(f + 1), until the minimiser is bracketed, then Illinois on f'/(f + 1)) until
  a point inside j appears (``_descend``); the seed's chart parameter is a first guess
  (``_seed_tau``), every "inside" is an exactly evaluated f < 0 at a boundary point of i: the
  support point itself at the start (its f, f', f'' along the chart come without an evaluation,
  from the support solve's boundary terms and F_j's gradient there, ``_seed_derivs``), else a
  chart point. Every chart evaluation gives f, f' and the
  analytic f'' (``_cross_eval2``: the chart's second derivative and j's diagonal Hessian come from
  the same ``pow`` as f). From the seed each crossing is found by walking out (``_exit_root``): a
  first step from the quadratic model of f (the second walk's from the cubic model, with f'''
  estimated by the first walk, which takes the shorter side), then Halley's method (Newton where
  Halley's denominator is small) kept inside the [inside, outside] bracket, to ``|f| <= tol`` plus
  one free polish, or a step below ``_ray_small`` (remaining error ~step³, ~step² after a Newton
  step), or a step whose predicted residual (the quadratic model's remainder plus f''' step³/6,
  f''' from the last two points) is below ``EXIT_PRED_FRAC`` tol; the world points
  A, B are the last evaluated points moved along their second-order Taylor polynomial by that final
  step (no further chart evaluation). C and D: Halley's method along the bisector (``_ray_root``,
  safeguarded by a bracket; F' and F'' along the ray from the same ``pow`` as F), started from the
  middles of the two arcs estimated from what the crossing solves left (``_bisector_starts``: i's
  by the cubic Hermite midpoint of its chart between A and B, j's by the quadratic Bezier of its
  tangent lines there; no chart or F_j evaluation), D from the chord midpoint when j's tangents
  are near parallel. Chart points
  of n1 == n2 = 2, 3, 4 get their derivatives with one division (``_chart_g2``) and F_j of n = 3, 4
  its derivatives by multiplication (``_powabs_d2_int``). Warm start (``_warm_chord``,
  tried first by the dispatcher when the pair was in contact at the last call): the last A and B,
  kept in i's local frame so that they ride along with i, are polished by a plain 2x2 Newton on
  (F_i, F_j) = 0 in world coordinates (no chart, so no ``pow`` for integer n), accepted only if both
  converge within ``WARM_ITERS`` with their crossing directions (grad F_i × grad F_j < 0 at A, > 0 at
  B); C and D by Newton along the new bisector from the last step's distances. Anything else goes
  cold, uncounted (it is not a fallback: the cold path is the method). A pair found apart keeps its
  separating axis and tests it first at the next call (two support values); it is a certificate, so
  a stale axis can only fail, never give a wrong "apart".
  **Four crossings** (deep crossing overlaps of elongated seeds):
  A, B are the two crossings that bound the arc of i inside j containing the seed, which is i's point
  deepest into j in the sense of F_j whenever the descent was needed (the naive reference picks the
  arc with the global minimum of F_j; the two agree when the support point towards c_j lies in it;
  on X-shaped overlaps of 1:4-1:6 seeds, where the descent is always needed, they pick the same
  arc in ~85 % of cases, ``tests/test_contact.py::test_four_crossings_against_the_reference``).
  With ``fallback`` (default) a failure (no convergence, the whole boundary inside the other particle)
  or a missed seed is handed to the MTD: apart if it finds a separating axis, else the chord geometry
  is retried from i's support point along the MTD normal, else the MTD answer is returned (code 2).
- ``"mtd"`` (2): the minimum translational distance. Cold: 16 angles around ``atan2(c_j - c_i)``; any
  negative value is a separating axis (apart). The minimum sample's derivative sign picks the bracket,
  then Illinois regula falsi on ``g'(phi) = (p_i - p_j)·n_perp`` (the support points give the derivative
  exactly, envelope theorem), with a bisection step whenever a step did not halve the bracket (the
  minimum is a sharp kink at flat faces), until the bracket or ``|g'|`` meets ``tol``. Warm: bracket
  ``warm[3] ± WARM_DPHI`` if ``g'`` changes sign there. Fallback: the intersection method (code 2).
  Measured (``seedsim.bench_contact``): robust but 2–4× slower than ``intersection`` here, because each
  evaluation needs two support points (2 ``pow`` each for n1 == n2, a Newton for n1 != n2) against one
  chart point and one F (4 ``pow``) for the walk, and the cold scan alone is 16 evaluations.

Cheap rejection before any iteration: bounding circles (``max(A, B)`` for n <= 2, else ``sqrt(A²+B²)``),
then the bounding rectangles: exact boxes for ``paper``; for the other methods the closed-form box of
the enclosing shape with both exponents ``max(n1, n2)`` (exact when n1 == n2; avoids the support Newton
when n1 != n2), computed only when the boxes of inscribed ellipses (``_support_lower``, no ``pow``)
do not already overlap, so the same pairs are rejected. A pair with warm data (in contact at the
last step) skips the box test.

Fast paths: disc–disc (A == B, n1 == n2 == 2 on both) is analytic in every method except ``paper``;
exponents equal to 2 never call ``pow``, and integer, half- and quarter-integer exponents (n, n - 1, 1/n)
use repeated squaring and square roots (``solver.shapes._powabs`` / ``_pow_pos``; tests/test_fastpaths.py
checks them against the ``pow`` path). The n1 == n2 support point costs two ``pow`` (none for
quarter-integer n/(n-1)).

Two-chart boundary parameter ``tau`` in [0, 4) (one unit per quadrant, CCW from (A, 0)): in the first
quadrant, for ``r = tau in [0, 1/2]`` ``y = B·eta, eta = 2 r 2^(-1/n2)``, ``x = A (1 - eta^n2)^(1/n1)``; for
``r in [1/2, 1]`` ``x = A·xi, xi = 2 (1 - r) 2^(-1/n1)``, ``y = B (1 - xi^n1)^(1/n2)``; mirrored into the
other quadrants. Unlike the trigonometric form it has bounded derivatives for every n > 1 (the usual
``cos^(2/n)`` form crowds the central half of a flat n = 25 face into |t| < 2e-4).

Kernel contract (ARCHITECTURE.md §3)::

    _pp_contact(xi, yi, thi, Ai, Bi, n1i, n2i, xj, yj, thj, Aj, Bj, n1j, n2j,
                method_id, tol, max_iter, warm) -> (code, overlap [m], nx, ny, px [m], py [m])

code 0 apart, 1 contact, 2 contact after a fallback, -1 every method failed. ``method_id`` is
``METHOD_IDS[name]``, optionally ``| NO_FALLBACK``. ``tol`` is dimensionless: implicit-function residuals
``|F| <= tol`` (F ≈ n·distance/size near a boundary) and MTD angle brackets ``<= tol`` [rad].
``warm`` (WARM_SIZE,) = (22,) float64, in/out: ``warm[2]`` is a bit mask, 0 = cold; ``W_TAU`` (1):
``warm[0:2]`` hold tau_A, tau_B (i's chart) of the last cold solve when it walked i by the chart (not
set after a swapped solve or a disc or ellipse walked by ``solver.ellipse_pair``; no kernel reads
them at present); ``W_MTD`` (2): ``warm[3]`` holds the MTD
angle [rad]; ``W_CHORD`` (4): ``warm[4:8]`` = A, B in i's local frame [m] (i's boundary, CCW,
enters j at A), ``warm[8:10]`` = the distances [m] from the chord midpoint to C and D, the same
meaning whichever boundary the cold solve walked; ``W_AXIS`` (8): ``warm[4:6]`` = a unit world
axis that separated the pair at the last call; ``W_GAP`` (16, with ``W_AXIS``): ``warm[3]`` = the gap
[m] along that axis at the last exact test, ``warm[6:8]`` = c_j - c_i then [m], ``warm[8:10]`` and
``warm[0:2]`` = (cos, sin) of i's and j's angles then: while the motion since cannot have closed
the gap, the pair is apart without a support evaluation (``_pp_warm``); ``W_HIST1`` (32) and
``W_HIST2`` (64, with ``W_CHORD``): ``warm[10:16]`` and ``warm[16:22]`` = ``warm[4:10]`` of the
one and two warm solves before the last, consecutive calls (each engine step): the next warm start
extrapolates A, B, s_C and s_D from them (quadratically, else linearly), so that in a settled pile
one Newton step lands within its acceptance bound instead of two (``_warm_chord``). A cold solve
clears them. Every loop is bounded; no allocation.

Other kernels: ``_overlap_area(<same 14 pose/shape args>, tol, max_iter, warm) -> (code, area [m²], L [m])``: the lens area from A, B and the two
boundary arcs (16-point Gauss–Legendre per chart piece) and the chord length L, for an area-based
normal force (research brief §0.1: dA/dx = L·n).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from solver._jit import CACHE, FASTMATH
from solver.ellipse_pair import _ellipse_crossings
from solver.fastpow import _fast_exp, _sincos
from solver.shapes import (
    _aabb_half,
    _aabb_half_cs,
    _grad_local,
    _powabs_d2,
    _grad_local_inv,
    _pow_pos,
    _powabs,
    _support_local,
    _support_local_w,
    _to_local,
    check_shapes,
)

__all__ = [
    "METHODS",
    "METHOD_IDS",
    "NO_FALLBACK",
    "ContactResult",
    "contact_batch",
    "overlap_area_batch",
    "DEFAULT_MAX_ITER",
    "WARM_ITERS",
    "WARM_DPHI",
    "WARM_SIZE",
]

METHOD_IDS: dict[str, int] = {"paper": 0, "intersection": 1, "mtd": 2}
METHODS: tuple[str, ...] = tuple(METHOD_IDS)
#: bit OR-ed into a method id to forbid the fallback to the other robust method
NO_FALLBACK = 8
#: columns of a warm-start row (``warm (WARM_SIZE,)``, layout in the module docstring)
WARM_SIZE = 22
#: flag bits of warm[2]
W_TAU = 1     # warm[0:2] = tau_A, tau_B of the last cold solve
W_MTD = 2     # warm[3] = MTD angle [rad]
W_CHORD = 4   # warm[4:8] = A, B in i's local frame [m]; warm[8:10] = s_C, s_D along the bisector [m]
W_AXIS = 8    # warm[4:6] = a separating world axis (unit) that held at the last call (pair apart)
W_GAP = 16    # with W_AXIS: warm[3] = the gap along it [m] at the last exact test, warm[6:8] = c_j - c_i
              # then [m], warm[8:10] = (cos, sin) of i's angle then, warm[0:2] the same of j's
W_HIST1 = 32  # with W_CHORD: warm[10:16] = warm[4:10] of the warm solve before the last
W_HIST2 = 64  # with W_HIST1: warm[16:22] = warm[4:10] of the one before that
#: code of ``_pp_warm`` when the warm start did not decide the pair (never returned by ``_pp_contact``)
NOT_HANDLED = 99
#: default iteration bound of every 1-D / 2-D solve
DEFAULT_MAX_ITER = 50
#: Newton iterations allowed per crossing in a warm start before going cold
WARM_ITERS = 8
#: half-width [rad] of the warm MTD bracket
WARM_DPHI = 0.05
#: paper method: halvings of the downhill factor before a start is declared failed
PAPER_HALVINGS = 30
#: samples of the cold MTD scan and of the cold intersection's seed scan
N_SCAN = 16
#: pi / 2: a turn by |a| <= pi moves (cos, sin) by a chord >= |a| / (pi / 2)
HALF_PI = 0.5 * math.pi
#: damped support fixed-point iterations for the intersection seed
SEED_ITERS = 24
#: support points of i along j's inward normal tried before the descent (seed refinement)
NORMAL_SEED_ITERS = 1
#: a crossing walk also stops when the residual predicted after its next step is below this
#: fraction of ``tol`` (``_exit_root``)
EXIT_PRED_FRAC = 0.001
#: two roots closer than this fraction of the smaller size are "the same root"
SAME_ROOT = 1e-7

_PAPER, _INTERSECTION, _MTD = 0, 1, 2
_LN2 = math.log(2.0)
_GL_X, _GL_W = (tuple(float(v) for v in a) for a in np.polynomial.legendre.leggauss(16))


class ContactResult(NamedTuple):
    """Result of :func:`contact_batch`: unpacks as ``overlap, normal, point, ok``.

    Attributes:
        overlap: (N,) float64 [m], 0 where apart.
        normal: (N, 2) float64 unit normal from i to j (0 where apart).
        point: (N, 2) float64 [m] contact point (0 where apart).
        ok: (N,) bool, False where every method failed.
        code: (N,) int64 kernel code (0 apart, 1 contact, 2 after a fallback, -1 failed); an attribute
            of the returned object, not a tuple field.
    """

    overlap: np.ndarray
    normal: np.ndarray
    point: np.ndarray
    ok: np.ndarray


class _CodedResult(ContactResult):
    """A :class:`ContactResult` that also carries ``code`` (tuple length stays 4)."""

    code: np.ndarray


# ------------------------------------------------------------------------------------- chart parameter
@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _chart_g_derivs(t, m, n, S, g, w, om):
    """S g'(t) and S g''(t) of the chart's half-quadrant curve g(t) = (1 - t^m)^(1/n) at t > 0,
    from g, w = t^m and om = 1 - w: g' = -(m/n) g w / (t (1 - w)) and
    g'' = (g'/t) ((m - 1) + (1 - 1/n) m w / (1 - w)). ``_chart_g``, ``_chart_g2`` and the seed's
    derivatives without an evaluation (``_seed_derivs``) all take them from here; w / (t (1 - w))
    needs no g, so it divides while g's ``pow`` runs, and g is the last factor."""
    q = w / (t * om)
    d = (-S * (m / n)) * q * g
    return d, d * ((m - 1.0) / t + (1.0 - 1.0 / n) * m * q)


@njit(cache=CACHE, fastmath=FASTMATH)
def _chart_g(t, m, n, S):
    """The chart's half-quadrant curve g(t) = (1 - t^m)^(1/n) from one ``pow``, and S g'(t)
    (``_chart_g_derivs``; 0 at t = 0): (g, S g', w, 1 - w), w = t^m. The two halves of the
    quadrant swap the axes (m, n) and the scale S (A or B)."""
    w = _powabs(t, m)
    om = 1.0 - w
    g = math.sqrt(om) if n == 2.0 else _pow_pos(om, 1.0 / n)
    d = 0.0
    if t > 0.0:
        d = _chart_g_derivs(t, m, n, S, g, w, om)[0]
    return g, d, w, om


@njit(cache=CACHE, fastmath=FASTMATH)
def _chart_q0(r, A, B, n1, n2, k1, k2):
    """First-quadrant chart point (x, y) and derivative (dx/dr, dy/dr), r in [0, 1]."""
    if r <= 0.5:
        eta = 2.0 * r * k2
        g, dxde, _, _ = _chart_g(eta, n2, n1, A)
        return A * g, B * eta, dxde * 2.0 * k2, 2.0 * B * k2
    xi = 2.0 * (1.0 - r) * k1
    g, dydx, _, _ = _chart_g(xi, n1, n2, B)
    return A * xi, B * g, -2.0 * k1 * A, -2.0 * k1 * dydx


@njit(cache=CACHE, fastmath=FASTMATH)
def _chart(tau, A, B, n1, n2, k1, k2):
    """Local boundary point and tangent d/dtau at chart parameter tau (any real, period 4)."""
    fl = math.floor(tau)
    r = tau - fl
    q = int(fl) % 4
    if q == 0:
        x, y, dx, dy = _chart_q0(r, A, B, n1, n2, k1, k2)
        return x, y, dx, dy
    if q == 1:
        x, y, dx, dy = _chart_q0(1.0 - r, A, B, n1, n2, k1, k2)
        return -x, y, dx, -dy
    if q == 2:
        x, y, dx, dy = _chart_q0(r, A, B, n1, n2, k1, k2)
        return -x, -y, -dx, -dy
    x, y, dx, dy = _chart_q0(1.0 - r, A, B, n1, n2, k1, k2)
    return x, -y, -dx, dy


@njit(cache=CACHE, fastmath=FASTMATH)
def _chart_g2(t, m, n, S):
    """``_chart_g``'s (g, S g') plus S g''(t), g'' = (g'/t) ((m - 1) + (1 - 1/n) m w / (1 - w)), from
    the same ``pow``. For m == n == 2 (an ellipse's chart) the closed forms g = sqrt(1 - t²),
    g' = -t/g, g'' = -1/g³ with one division (1 - t² >= 1/2 on the chart's half quadrant); for
    m == n = 3, 4 likewise one division."""
    if m == 2.0 and n == 2.0:
        g = math.sqrt(1.0 - t * t)
        ig = 1.0 / g
        d = -S * t * ig
        return g, d, -S * ig * ig * ig
    if m == n and (m == 3.0 or m == 4.0):
        # n1 == n2 = 3, 4 (the seed presets): g' = -g t^(m-1) / (1 - w), g'' = -(m - 1) g t^(m-2) /
        # (1 - w)² with m == n; w and g bit for bit as ``_chart_g`` (so the points agree with ``_chart``)
        t2 = t * t
        if m == 3.0:
            tm2 = t
            tm1 = t2
            w = t2 * t
            g = np.cbrt(1.0 - w)
        else:
            tm2 = t2
            tm1 = t2 * t
            w = t2 * t2
            g = math.sqrt(math.sqrt(1.0 - w))
        iom = 1.0 / (1.0 - w)
        sg = S * g * iom
        return g, -sg * tm1, -sg * (m - 1.0) * tm2 * iom
    w = _powabs(t, m)
    om = 1.0 - w
    g = math.sqrt(om) if n == 2.0 else _pow_pos(om, 1.0 / n)
    if not (t > 0.0):
        return g, 0.0, 0.0
    d, dd = _chart_g_derivs(t, m, n, S, g, w, om)
    return g, d, dd


@njit(cache=CACHE, fastmath=FASTMATH)
def _chart_q0_2(r, A, B, n1, n2, k1, k2):
    """``_chart_q0`` plus the second derivative (d2x/dr2, d2y/dr2), from the same ``pow``
    (``_chart_g2``)."""
    if r <= 0.5:
        eta = 2.0 * r * k2
        g, d, dd = _chart_g2(eta, n2, n1, A)
        c = 2.0 * k2
        return A * g, B * eta, d * c, B * c, dd * c * c, 0.0
    xi = 2.0 * (1.0 - r) * k1
    g, d, dd = _chart_g2(xi, n1, n2, B)
    c = 2.0 * k1
    return A * xi, B * g, -c * A, -c * d, 0.0, dd * c * c


@njit(cache=CACHE, fastmath=FASTMATH)
def _chart2(tau, A, B, n1, n2, k1, k2):
    """``_chart`` plus the second derivative: (x, y, dx, dy, ddx, ddy) at chart parameter tau."""
    fl = math.floor(tau)
    r = tau - fl
    q = int(fl) % 4
    if q == 0:
        return _chart_q0_2(r, A, B, n1, n2, k1, k2)
    if q == 1:
        x, y, dx, dy, ddx, ddy = _chart_q0_2(1.0 - r, A, B, n1, n2, k1, k2)
        return -x, y, dx, -dy, -ddx, ddy
    if q == 2:
        x, y, dx, dy, ddx, ddy = _chart_q0_2(r, A, B, n1, n2, k1, k2)
        return -x, -y, -dx, -dy, -ddx, -ddy
    x, y, dx, dy, ddx, ddy = _chart_q0_2(1.0 - r, A, B, n1, n2, k1, k2)
    return x, -y, -dx, dy, ddx, -ddy


@njit(cache=CACHE, fastmath=FASTMATH)
def _chart_inv(lx, ly, A, B, n1, n2, k1, k2):
    """Chart parameter tau in [0, 4) of a local point on (or near) the boundary."""
    ax = abs(lx) / A
    ay = abs(ly) / B
    return _tau_in_half(lx, ly, ax, ay, _powabs(ay, n2) <= _powabs(ax, n1), k1, k2)


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _tau_in_half(lx, ly, ax, ay, y_half, k1, k2):
    """tau in [0, 4) of the local point (lx, ly), ax = |lx| / A, ay = |ly| / B, in the chart half
    chosen by the caller (y_half: the half parametrised by y, near the x axis; else by x)."""
    if y_half:
        r0 = 0.5 * ay / k2
    else:
        r0 = 1.0 - 0.5 * ax / k1
    r0 = min(max(r0, 0.0), 1.0)
    if ly >= 0.0:
        if lx > 0.0 or (lx == 0.0 and ly == 0.0):
            return r0
        return 2.0 - r0
    if lx <= 0.0:
        return 2.0 + r0
    return 4.0 - r0 if r0 > 0.0 else 0.0


@njit(cache=CACHE, fastmath=FASTMATH)
def _kk(n1, n2):
    """Chart constants 2^(-1/n1), 2^(-1/n2): a square root for n = 2, else e^(-ln2 / n) by the
    table ``exp`` (within an ulp or two; the chart's halves meet at |x/A|^n1 = 1/2 to that
    rounding, as with ``pow``); one evaluation when n1 == n2."""
    k1 = math.sqrt(0.5) if n1 == 2.0 else _fast_exp(-_LN2 / n1)
    if n2 == n1:
        return k1, k1
    k2 = math.sqrt(0.5) if n2 == 2.0 else _fast_exp(-_LN2 / n2)
    return k1, k2


@njit(cache=CACHE, fastmath=FASTMATH)
def _world_grad(wx, wy, xc, yc, c, s, A, B, n1, n2):
    """F of a posed shape at a world point and its world gradient (F, Gx, Gy)."""
    lx, ly = _to_local(wx, wy, xc, yc, c, s)
    F, gx, gy = _grad_local(lx, ly, A, B, n1, n2)
    return F, c * gx - s * gy, s * gx + c * gy


@njit(cache=CACHE, fastmath=FASTMATH)
def _cross_eval(tau, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j):
    """f = F_j at i's boundary point tau, df/dtau, and the world point."""
    F, dF, wx, wy, _, _ = _cross_eval_t(tau, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i,
                                        xj, yj, cj, sj, Aj, Bj, n1j, n2j)
    return F, dF, wx, wy


@njit(cache=CACHE, fastmath=FASTMATH)
def _cross_eval_t(tau, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j):
    """As ``_cross_eval``, plus the world tangent d(wx, wy)/dtau: (f, df, wx, wy, wdx, wdy)."""
    lx, ly, dlx, dly = _chart(tau, Ai, Bi, n1i, n2i, k1i, k2i)
    wx = xi + ci * lx - si * ly
    wy = yi + si * lx + ci * ly
    wdx = ci * dlx - si * dly
    wdy = si * dlx + ci * dly
    F, Gx, Gy = _world_grad(wx, wy, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
    return F, Gx * wdx + Gy * wdy, wx, wy, wdx, wdy


@njit(cache=CACHE, fastmath=FASTMATH)
def _powabs_d2_int(u, n):
    """``solver.shapes._powabs_d2`` (|u|^n and its first two derivatives) with the exponents of the
    seed presets written out: n = 3, 4 from |u| by multiplication, no division (the second
    derivative n (n - 1) |u|^(n-2) directly; |u|^n and the first derivative bit for bit as
    ``_powabs_d2``); any other n: ``_powabs_d2``."""
    if n == 3.0:
        au = abs(u)
        p = au * au
        return p * au, (3.0 * p if u > 0.0 else -3.0 * p), 6.0 * au
    if n == 4.0:
        au = abs(u)
        q = au * au
        p = q * au
        return p * au, (4.0 * p if u > 0.0 else -4.0 * p), 12.0 * q
    return _powabs_d2(u, n)


@njit(cache=CACHE, fastmath=FASTMATH)
def _cross_eval2(tau, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j):
    """f = F_j(x_i(tau)), f' and f'' = x'^T H_j x' + grad F_j . x'' (H_j diagonal in j's frame; no
    ``pow`` beyond ``_cross_eval``'s), the world point, tangent and second derivative, and the local
    degree m of F_j + 1 = |u|^n1 + |v|^n2 (its Euler ratio x . grad F_j / (F_j + 1), exactly n when
    n1 = n2 = n): (f, df, d2f, wx, wy, wdx, wdy, wddx, wddy, m)."""
    f, df, d2f, wx, wy, wdx, wdy, wddx, wddy, deg, _, _ = _cross_eval2g(
        tau, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
    return f, df, d2f, wx, wy, wdx, wdy, wddx, wddy, deg


@njit(cache=CACHE, fastmath=FASTMATH)
def _cross_eval2g(tau, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j):
    """``_cross_eval2`` plus j's world gradient (Gx, Gy) [1/m] at the point, for the descent's
    separating-axis tests (``_grad_separates``) without a second evaluation of F_j:
    (f, df, d2f, wx, wy, wdx, wdy, wddx, wddy, m, Gx, Gy). ``_cross_eval2`` is this without the
    gradient (its callers do not need it; the compiler drops the unused products)."""
    lx, ly, dlx, dly, ddlx, ddly = _chart2(tau, Ai, Bi, n1i, n2i, k1i, k2i)
    wx = xi + ci * lx - si * ly
    wy = yi + si * lx + ci * ly
    wdx = ci * dlx - si * dly
    wdy = si * dlx + ci * dly
    wddx = ci * ddlx - si * ddly
    wddy = si * ddlx + ci * ddly
    # in j's frame: the point, the tangent and the second derivative
    px, py = _to_local(wx, wy, xj, yj, cj, sj)
    tx = cj * wdx + sj * wdy
    ty = -sj * wdx + cj * wdy
    ax = cj * wddx + sj * wddy
    ay = -sj * wddx + cj * wddy
    iA = 1.0 / Aj
    iB = 1.0 / Bj
    fu, gu, hu = _powabs_d2_int(px * iA, n1j)  # derivatives in u = x / A: scaled by 1/A below
    fv, gv, hv = _powabs_d2_int(py * iB, n2j)
    gu *= iA
    gv *= iB
    hu *= iA * iA
    hv *= iB * iB
    df = gu * tx + gv * ty
    d2f = hu * tx * tx + hv * ty * ty + gu * ax + gv * ay
    tot = fu + fv
    if n1j == n2j:
        deg = n1j
    else:
        deg = (n1j * fu + n2j * fv) / tot if tot > 0.0 else 0.5 * (n1j + n2j)
    return tot - 1.0, df, d2f, wx, wy, wdx, wdy, wddx, wddy, deg, cj * gu - sj * gv, sj * gu + cj * gv


@njit(cache=CACHE, fastmath=FASTMATH)
def _chart_world(tau, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i):
    """World point of i's boundary at chart parameter tau."""
    lx, ly, _, _ = _chart(tau, Ai, Bi, n1i, n2i, k1i, k2i)
    return xi + ci * lx - si * ly, yi + si * lx + ci * ly


# ------------------------------------------------------------------------------------- 1-D solvers
@njit(cache=CACHE, fastmath=FASTMATH)
def _halley_step(F, df, d2):
    """Step to subtract along a ray: Halley's F/F' / (1 - F F'' / (2 F'^2)) while its denominator
    is > 1/2 (near the root), else Newton's F/F'. Returns (step, cubic): cubic when Halley's.
    Written with one division on the iteration's dependency chain, 2 F F' / (2 F'^2 - F F''),
    and the test 2 F'^2 - F F'' > F'^2 (the same for either sign of F'). An infinite F'' (an n < 2
    axis point) gives Newton's step for F > 0 or F = 0 (the test is False, also for NaN) and a
    zero Halley step for F < 0, as the quotient form does. Far from the root on the convex side
    (F < 0 < F'', |F| F'' >= F'^2) Halley's step shrinks like 2 F'/F'' however far the root is:
    a caller that stops on small steps must not stop on one of these (``_ray_root``)."""
    gg = df * df
    den = 2.0 * gg - F * d2
    if den > gg:
        return (2.0 * F * df) / den, True
    return F / df, False


@njit(cache=CACHE, fastmath=FASTMATH)
def _ray_small(tol, scale):
    """Steps below which a ray solve stops, (Newton, Halley) [m]: the remaining error is ~step² or
    ~step³ in units of the size, far below tol (1e-2 sqrt(tol) and 3e-4 tol^(1/4) of the size)."""
    return 1e-2 * math.sqrt(tol) * scale, 3e-4 * math.sqrt(math.sqrt(tol)) * scale


@njit(cache=CACHE, fastmath=FASTMATH)
def _ray_root(mx, my, ux, uy, xc, yc, c, s, A, B, n1, n2, s0, tol, max_iter):
    """Distance s >= 0 with m + s·u on the boundary of a posed convex shape, m inside.

    Halley's method on the convex f(s) = F(m + s u) (F' and F'' along u from the same ``pow`` as F,
    as ``_dir_derivs_inv`` with ``_powabs_d2_int``), safeguarded by the bracket [0, 2(A + B)] (the
    far end is outside because |m - c| <= A + B), from s0 (s0 <= 0: from m itself). Stops at
    |f| <= tol or a step below ``_ray_small`` (the step is applied as a free polish). Returns
    (s, ok); m outside (tangency round-off) gives 0.
    """
    lmx, lmy = _to_local(mx, my, xc, yc, c, s)
    lux = c * ux + s * uy
    luy = -s * ux + c * uy
    iA = 1.0 / A
    iB = 1.0 / B
    if n1 == 2.0 and n2 == 2.0:
        # an ellipse or disc: F(m + s u) = a s² + 2 b s + k is quadratic, its root in closed form
        # (the cancellation-free one of the two forms; m inside gives k < 0, one positive root)
        pu = lmx * iA
        pv = lmy * iB
        du = lux * iA
        dv = luy * iB
        k = pu * pu + pv * pv - 1.0
        if k >= 0.0:
            return 0.0, True
        qa = du * du + dv * dv
        qb = pu * du + pv * dv
        root = math.sqrt(qb * qb - qa * k)
        return (-k / (qb + root) if qb > 0.0 else (root - qb) / qa), True
    small_n, small_h = _ray_small(tol, A + B)
    lo = 0.0
    hi = 2.0 * (A + B)
    x = min(max(s0, 0.0), hi)
    at_m = False  # F(m) < 0 checked
    for _ in range(max_iter):
        fu, g1, h1 = _powabs_d2_int((lmx + x * lux) * iA, n1)  # ``_dir_derivs_inv``, n = 3, 4 written out
        fv, g2, h2 = _powabs_d2_int((lmy + x * luy) * iB, n2)
        du = lux * iA
        dv = luy * iB
        F = fu + fv - 1.0
        df = g1 * du + g2 * dv
        d2 = h1 * du * du + h2 * dv * dv
        if x == 0.0:
            if F >= 0.0:
                return 0.0, True
            at_m = True
        if F < 0.0:
            lo = x
        else:
            hi = x
        xn = -1.0
        if df > 0.0:
            st, cubic = _halley_step(F, df, d2)
            if cubic and -F * d2 >= df * df:
                # far inside where F hardly changes yet (the flat middle of a blocky seed): Halley's
                # step is small however far the boundary is, no sign of convergence; Newton's
                # overshoots into the bracket instead
                st = F / df
                cubic = False
            if abs(F) <= tol or abs(st) <= (small_h if cubic else small_n):
                xp = x - st
                return (xp if xp > 0.0 else 0.0), True  # a root within the step of m: m itself
            xn = x - st
        if not (lo < xn < hi):
            if xn <= lo and lo == 0.0 and not at_m:
                xn = 0.0  # the root seems behind the start: test m itself first
            else:
                xn = 0.5 * (lo + hi)
        if abs(xn - x) <= 1e-15 * (1.0 + abs(x)):
            return xn, True
        x = xn
    return x, False


# ------------------------------------------------------------------------------------- disc fast path
@njit(cache=CACHE, fastmath=FASTMATH)
def _disc_disc(xi, yi, ri, xj, yj, rj, chord_point):
    dx = xj - xi
    dy = yj - yi
    d2 = dx * dx + dy * dy
    rs = ri + rj
    if d2 >= rs * rs:
        return 0, 0.0, 0.0, 0.0, 0.0, 0.0
    d = math.sqrt(d2)
    if d > 0.0:
        nx = dx / d
        ny = dy / d
    else:
        nx = 1.0
        ny = 0.0
    ov = rs - d
    a = ri - 0.5 * ov  # midpoint of the support points (MTD)
    if chord_point and d > abs(ri - rj):
        a = (d2 + ri * ri - rj * rj) / (2.0 * d)  # foot of the common chord
    return 1, ov, nx, ny, xi + a * nx, yi + a * ny


# ------------------------------------------------------------------------------------- chord geometry
@njit(cache=CACHE, fastmath=FASTMATH)
def _chord_finish(ax, ay, bx, by, gx, gy, orient_by_point, xi, yi, ci, si, Ai, Bi, n1i, n2i,
                  xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter):
    """``_chord_finish_s`` without s_C: (code, overlap, nx, ny, px, py)."""
    r = _chord_finish_s(ax, ay, bx, by, gx, gy, 0.0, 0.0, False, orient_by_point, xi, yi, ci, si, Ai, Bi,
                        n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter)
    return r[0], r[1], r[2], r[3], r[4], r[5]


@njit(cache=CACHE, fastmath=FASTMATH)
def _chord_finish_s(ax, ay, bx, by, gx, gy, hx, hy, have_h, orient_by_point, xi, yi, ci, si, Ai, Bi, n1i,
                    n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter):
    """C, D and the overlap from the crossings A, B.

    Normal: right normal of A -> B if ``orient_by_point`` (the arc A -> B of i, CCW, is inside j, so it
    bulges to the right), else oriented by the centres (the paper's rule). With ``orient_by_point``,
    (gx, gy) [m] is an estimate of the middle of i's arc A -> B, whose sagitta starts C's solve, and,
    if have_h, (hx, hy) [m] one of the middle of j's arc, which starts D's (else D's solve starts
    from the chord midpoint m itself, where the bracket starts known). The starts are only guesses:
    both solves run to the tolerance from any start.
    Returns (code, overlap, nx, ny, px, py, s_C), s_C [m] the distance from the chord midpoint to C
    along n.
    """
    cx = bx - ax
    cy = by - ay
    L = math.sqrt(cx * cx + cy * cy)
    scale = min(Ai, Bi, Aj, Bj)
    if L <= 1e-13 * scale:
        return 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0  # tangent: zero overlap
    nx = cy / L
    ny = -cx / L
    mx = 0.5 * (ax + bx)
    my = 0.5 * (ay + by)
    if not orient_by_point:
        if nx * (xj - xi) + ny * (yj - yi) < 0.0:
            nx = -nx
            ny = -ny
    s0 = 0.1 * L
    sd0 = 0.0
    if orient_by_point:
        s0 = (gx - mx) * nx + (gy - my) * ny  # sagitta of i's arc at its middle
        if not (s0 > 0.0):  # also a NaN estimate
            s0 = 0.1 * L
        if have_h:
            sd0 = (mx - hx) * nx + (my - hy) * ny
            if not (sd0 > 0.0):
                sd0 = 0.0
    sc, okc = _ray_root(mx, my, nx, ny, xi, yi, ci, si, Ai, Bi, n1i, n2i, s0, tol, max_iter)
    sd, okd = _ray_root(mx, my, -nx, -ny, xj, yj, cj, sj, Aj, Bj, n1j, n2j, sd0, tol, max_iter)
    if not (okc and okd):
        return -1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if sc + sd <= 0.0:
        return 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0  # chord midpoint outside both: tangent within the tolerance
    return 1, sc + sd, nx, ny, mx, my, sc


@njit(cache=CACHE, fastmath=FASTMATH)
def _bisector_starts(ax, ay, bx, by, dtau, tax, tay, tbx, tby, gax, gay, gbx, gby):
    """Estimates of the middles of the two arcs between the crossings, from what the crossing
    solves left: i's by the cubic Hermite midpoint (A + B)/2 + dtau/8 (T_A - T_B) of its chart
    (T = d/dtau [m per chart unit], dtau = tau_B - tau_A); j's by the quadratic Bezier midpoint
    (A + 2P + B)/4, P where j's tangent lines at A and B (normal to its gradients G [1/m]) meet.
    Returns (gx, gy, hx, hy, have_h) [m]; have_h False when the tangent lines are near parallel
    (j's arc is then nearly straight, and D's solve starts from the chord midpoint)."""
    gx = 0.5 * (ax + bx) + 0.125 * dtau * (tax - tbx)
    gy = 0.5 * (ay + by) + 0.125 * dtau * (tay - tby)
    # j's tangents (-G_y, G_x); A + s tA = B + u tB
    uax = -gay
    uay = gax
    ubx = -gby
    uby = gbx
    den = uax * uby - uay * ubx
    na = math.sqrt(uax * uax + uay * uay)
    nb = math.sqrt(ubx * ubx + uby * uby)
    if not (abs(den) > 1e-6 * na * nb):
        return gx, gy, 0.0, 0.0, False
    sa = ((bx - ax) * uby - (by - ay) * ubx) / den
    px = ax + sa * uax
    py = ay + sa * uay
    return gx, gy, 0.25 * (ax + bx) + 0.5 * px, 0.25 * (ay + by) + 0.5 * py, True


@njit(cache=CACHE, fastmath=FASTMATH)
def _seed_eval(ux, uy, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j):
    """i's support point along the unit world direction u: F_j there, world grad F_j, local point, h_i
    and the point's boundary terms |x/A_i|^n1i, |y/B_i|^n2i (``_support_local_w``)."""
    lx, ly, h, wx, wy = _support_local_w(Ai, Bi, n1i, n2i, ci * ux + si * uy, -si * ux + ci * uy)
    F, Gx, Gy = _world_grad(xi + ci * lx - si * ly, yi + si * lx + ci * ly, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
    return F, Gx, Gy, lx, ly, h, wx, wy


@njit(cache=CACHE, fastmath=FASTMATH)
def _seed_derivs(t, lx, ly, wx, wy, F, Gx, Gy, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i,
                 xj, yj, cj, sj, Aj, Bj, n1j, n2j):
    """``_cross_eval2``'s (f, f', f'', m) at the seed, i's support point (lx, ly) at chart parameter
    t = ``_seed_tau``, with no ``pow``: the chart's g, g', g'' follow from the point and its boundary
    terms wx = |lx/A_i|^n1i, wy = |ly/B_i|^n2i (on the half parametrised by y, g = |lx|/A_i,
    t^m = wy, 1 - t^m = wx; ``_chart_g2``'s formulas), and F_j's second derivatives from its first,
    d²|u|^n/du² = (n - 1) (d|u|^n/du) / u, with F_j and its gradient (F, Gx, Gy) [1/m] already
    known there (``_seed_eval``). Returns (f, df, d2f, m, ok); ok False (values unset) where a
    coordinate is 0 (those formulas divide by it) or ``_chart2`` would take the other chart half at
    t: then the caller evaluates."""
    ax = abs(lx) / Ai
    ay = abs(ly) / Bi
    fl = math.floor(t)
    q = int(fl) % 4
    r = t - fl
    if q == 1 or q == 3:
        r = 1.0 - r
    yhalf = ay <= k2i
    if (r <= 0.5) != yhalf or not (ax > 0.0 and ay > 0.0 and wx > 0.0 and wy > 0.0):
        return 0.0, 0.0, 0.0, 0.0, False
    if yhalf:  # _chart_g2(ay, n2i, n1i, A_i): g = ax, w = wy, 1 - w = wx
        d, dd = _chart_g_derivs(ay, n2i, n1i, Ai, ax, wy, wx)
        c = 2.0 * k2i
        dlx, dly, ddlx, ddly = d * c, Bi * c, dd * c * c, 0.0
    else:  # _chart_g2(ax, n1i, n2i, B_i): g = ay, w = wx, 1 - w = wy
        d, dd = _chart_g_derivs(ax, n1i, n2i, Bi, ay, wx, wy)
        c = 2.0 * k1i
        dlx, dly, ddlx, ddly = -c * Ai, -c * d, 0.0, dd * c * c
    if q == 1:  # the quadrant signs of _chart2
        dly, ddlx = -dly, -ddlx
    elif q == 2:
        dlx, dly, ddlx, ddly = -dlx, -dly, -ddlx, -ddly
    elif q == 3:
        dlx, ddly = -dlx, -ddly
    wdx = ci * dlx - si * dly
    wdy = si * dlx + ci * dly
    wddx = ci * ddlx - si * ddly
    wddy = si * ddlx + ci * ddly
    px, py = _to_local(xi + ci * lx - si * ly, yi + si * lx + ci * ly, xj, yj, cj, sj)
    if px == 0.0 or py == 0.0:
        return 0.0, 0.0, 0.0, 0.0, False
    tx = cj * wdx + sj * wdy
    ty = -sj * wdx + cj * wdy
    aax = cj * wddx + sj * wddy
    aay = -sj * wddx + cj * wddy
    gu = cj * Gx + sj * Gy  # j's local gradient
    gv = -sj * Gx + cj * Gy
    hu = (n1j - 1.0) * gu / px
    hv = (n2j - 1.0) * gv / py
    df = gu * tx + gv * ty
    d2f = hu * tx * tx + hv * ty * ty + gu * aax + gv * aay
    if n1j == n2j:
        deg = n1j
    else:
        tot = F + 1.0
        deg = (px * gu + py * gv) / tot if tot > 0.0 else 0.5 * (n1j + n2j)
    return F, df, d2f, deg, True


@njit(cache=CACHE, fastmath=FASTMATH)
def _support_lower(A, B, n1, n2, dx, dy):
    """A lower bound [m] of the support value h(d) of the centred shape, local direction (dx, dy),
    no ``pow``: the support value of a convex polygon or ellipse inside the shape. The octagon of
    the vertices (±A, 0), (0, ±B) and the corners (±A k1, ±B k2), k_i = 1 - ln2/n_i <= 2^(-1/n_i)
    (|k1|^n1 + |k2|^n2 <= 1/2 + 1/2: inside), h >= max(|A dx|, |B dy|, k1 |A dx| + k2 |B dy|); for
    n1, n2 >= 2 also the inscribed ellipse, h >= sqrt((A dx)² + (B dy)²) (|u|^n <= u² for
    |u| <= 1), which is ``_support_local``'s h (same expression) for an ellipse, where it is the
    larger (k = 0.653 < 0.707). Worst ratio to the exact h over all directions (A = B): 0.977
    for n = 25, 0.95 for n = 10, 0.92 for n = 4, 0.85 for n = 1.3 (the inscribed ellipse alone:
    0.73 for n = 25)."""
    ax = abs(A * dx)
    by = abs(B * dy)
    lb = max(max(ax, by), (1.0 - _LN2 / n1) * ax + (1.0 - _LN2 / n2) * by)
    if n1 >= 2.0 and n2 >= 2.0:
        return max(math.sqrt(ax * ax + by * by), lb)
    return lb


@njit(cache=CACHE, fastmath=FASTMATH)
def _seed_tau(lx, ly, A, B, k1, k2):
    """Chart parameter tau in [0, 4) of a local point on (or next to) the boundary, for the seed:
    ``_chart_inv`` with its choice of chart half (|y/B|^n2 <= |x/A|^n1, two ``pow``) replaced by
    |y/B| <= k2 = 2^(-1/n2) (the same choice on the boundary, where the halves meet at
    |y/B|^n2 = 1/2; either half is valid next to the seam). The seed point is only a start: the
    chart point at tau is evaluated exactly before any decision."""
    ax = abs(lx) / A
    ay = abs(ly) / B
    return _tau_in_half(lx, ly, ax, ay, ay <= k2, k1, k2)


@njit(cache=CACHE, fastmath=FASTMATH)
def _intersection_seed(alpha, check_axis, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i,
                       xj, yj, cj, sj, Aj, Bj, n1j, n2j):
    """``_intersection_seed_u`` along the world angle alpha [rad]: (cos alpha, sin alpha)."""
    return _intersection_seed_u(math.cos(alpha), math.sin(alpha), check_axis, xi, yi, ci, si, Ai, Bi, n1i, n2i,
                                k1i, k2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)


@njit(cache=CACHE, fastmath=FASTMATH)
def _intersection_seed_u(ux, uy, check_axis, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i,
                         xj, yj, cj, sj, Aj, Bj, n1j, n2j):
    """A chart parameter of i's boundary inside j, from i's support point along the unit world
    direction u = (ux, uy) (no trigonometry: the cold solve passes the unit centre line).

    If that support point is not inside j, f(tau) = F_j(x_i(tau)) is minimised along i's boundary from
    it (``_descend``) until a point inside j appears; the minimiser is i's boundary point deepest into j
    in the sense of F_j. With ``check_axis`` the first
    direction is also tried as a separating axis (h_i(u) + h_j(-u) < d·u: apart, cheaply).
    Returns (tau, f, df, d2f, status, ux, uy): status 1 found, 0 separated by the world axis
    (ux, uy), 3 not found; f, df, d2f = f and its derivatives at tau.
    """
    F, Gx, Gy, lx, ly, h, wx, wy = _seed_eval(ux, uy, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
    if check_axis and F >= 0.0:
        vx = -(cj * ux + sj * uy)
        vy = -(-sj * ux + cj * uy)
        dn = (xj - xi) * ux + (yj - yi) * uy
        # h_j >= its lower bound: the exact h_j (a cube root or a pow for n = 3, 4) only when the
        # bound leaves the separation open
        if h + _support_lower(Aj, Bj, n1j, n2j, vx, vy) < dn:
            hj = _support_local(Aj, Bj, n1j, n2j, vx, vy)[2]
            if h + hj < dn:
                return 0.0, 0.0, 0.0, 0.0, 0, ux, uy
    # outside j: i's support point along j's inward gradient direction there is usually far closer to
    # i's deepest point into j (the common-normal fixed point); keep it while F_j decreases
    for _ in range(NORMAL_SEED_ITERS):
        if F < 0.0:
            break
        gn = math.sqrt(Gx * Gx + Gy * Gy)
        if gn == 0.0:
            break
        ux = -Gx / gn
        uy = -Gy / gn
        lx2, ly2, _, wx2, wy2 = _support_local_w(Ai, Bi, n1i, n2i, ci * ux + si * uy, -si * ux + ci * uy)
        F2, Gx2, Gy2 = _world_grad(xi + ci * lx2 - si * ly2, yi + si * lx2 + ci * ly2, xj, yj, cj, sj,
                                   Aj, Bj, n1j, n2j)
        if not (F2 < F):
            break
        F, Gx, Gy, lx, ly, wx, wy = F2, Gx2, Gy2, lx2, ly2, wx2, wy2
    # the seed's f and its derivatives along i's chart, from what is known there (no evaluation)
    t = _seed_tau(lx, ly, Ai, Bi, k1i, k2i)
    f, df, d2, deg, known = _seed_derivs(t, lx, ly, wx, wy, F, Gx, Gy, xi, yi, ci, si, Ai, Bi, n1i, n2i,
                                         k1i, k2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
    if not known:
        f, df, d2, _, _, _, _, _, _, deg = _cross_eval2(t, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i, xj, yj,
                                                        cj, sj, Aj, Bj, n1j, n2j)
    if f < 0.0:
        return t, f, df, d2, 1, 0.0, 0.0
    return _descend(t, f, df, d2, deg, Gx, Gy, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i,
                    xj, yj, cj, sj, Aj, Bj, n1j, n2j)


@njit(cache=CACHE, fastmath=FASTMATH)
def _descent_newton(f, df, d2, deg, dirn):
    """Newton step towards the minimiser of f along the chart, or 0 where it does not go downhill
    (direction dirn) or its curvature is not positive. The step is Newton's on the derivative of
    (F_j + 1)^(2/m), m the local degree of F_j + 1: a monotone transform of f with the same
    minimiser that grows like the squared distance for any n (as F_j itself does for an ellipse),
    so that flat-sided j (n = 25) converge about as fast as ellipses; no ``pow``, the factor
    (F_j + 1)^(2/m - 1) cancels. At most 0.5 chart units."""
    den = d2 - (1.0 - 2.0 / deg) * df * df / (f + 1.0) if deg > 2.0 else d2
    if not (den > 0.0):
        return 0.0
    dx = -df / den
    if dx * dirn <= 0.0:
        return 0.0
    return math.copysign(min(abs(dx), 0.5), dx)


@njit(cache=CACHE, fastmath=FASTMATH)
def _descent_root_step(f, df, deg, dirn, step):
    """First descent step where Newton's on the minimiser does not apply: Newton's on the root of
    phi = (F_j + 1)^(1/m) - 1, m the local degree (phi grows like the distance outside j, so the
    step is where i's boundary, extrapolated linearly, would meet j's): -phi/phi' =
    -phi m (f + 1)^(1 - 1/m) / f' = -m (f + 1) (1 - (f + 1)^(-1/m)) / f', kept in [step, 0.5]
    chart units downhill (a guess: the point it gives is evaluated exactly)."""
    if df == 0.0 or not (deg > 0.0):
        return dirn * step
    g = f + 1.0
    d = deg * g * (1.0 - _pow_pos(g, -1.0 / deg)) / abs(df)
    return dirn * min(max(d, step), 0.5)


@njit(cache=CACHE, fastmath=FASTMATH)
def _descend(t, f, df, d2, deg, Gx, Gy, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i, xj, yj, cj, sj, Aj,
             Bj, n1j, n2j):
    """Minimise f(tau) = F_j(x_i(tau)) from t (f >= 0 there, with its derivatives df, d2, F_j's local
    degree deg as ``_cross_eval2`` gives them and j's world gradient (Gx, Gy) [1/m]) until f < 0.
    A start at the minimiser already (f' = 0, or a Newton step below 1e-5: the seed's common-normal
    step often lands there) first tries j's normal there as the separating axis. Then: Newton steps
    (``_descent_newton``) where they go on downhill, else a 0.02 step downhill, then secant steps
    (1x to 4x the last step), until the minimum is bracketed, then Illinois regula falsi; every third
    Illinois point, and the last, also tries j's normal there as a separating axis
    (``_grad_separates``, j's gradient from the evaluation, ``_cross_eval2g``). Where Newton's step
    does not apply at the start, the first step is ``_descent_root_step``'s instead of 0.02.
    Evaluations by ``_cross_eval2``, so that the point found comes with its analytic f''. The secant
    and regula falsi steps interpolate q = f'/(f + 1) = (ln(F_j + 1))', which has the sign of f' (so
    the same minimiser and bracket) but grows like 1/distance instead of distance^(n-1): on f' itself
    a steep n = 17 side of the bracket pinned the regula falsi point to the other end.
    Returns (tau, f, df, d2f, status 1 found / 0 separated / 3 not found, ux, uy), (ux, uy) the
    separating world axis when status is 0."""
    dirn = -1.0 if df > 0.0 else 1.0
    step = 0.02
    a = t
    fa = f
    dfa = df
    qa = df / (f + 1.0)
    bracketed = False
    b = t
    dfb = df
    qb = qa
    nw = _descent_newton(f, df, d2, deg, dirn)
    if df == 0.0 or (nw != 0.0 and abs(nw) <= 1e-5):
        sep, ux, uy = _grad_separates(Gx, Gy, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj,
                                      n1j, n2j)
        if sep:
            return t, f, df, d2, 0, ux, uy
    if nw == 0.0:
        nw = _descent_root_step(f, df, deg, dirn, step)
    tn = a + nw
    for _ in range(SEED_ITERS):
        fn, dfn, d2n, _, _, _, _, _, _, degn, gxn, gyn = _cross_eval2g(
            tn, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
        if fn < 0.0:
            return tn, fn, dfn, d2n, 1, 0.0, 0.0
        if dirn * dfn > 0.0:
            b = tn
            dfb = dfn
            qb = dfn / (fn + 1.0)
            bracketed = True
            f = fn
            d2 = d2n
            deg = degn
            break
        # the Newton step of the transformed f' where it goes on downhill; else the secant on q
        # predicts the minimiser, at least 1x and at most 4x the last step; <= 0.5
        last = tn - a
        nxt = _descent_newton(fn, dfn, d2n, degn, dirn)
        if (nxt != 0.0 and abs(nxt) <= 1e-5) or dfn == 0.0:
            # Newton from one side has closed on the minimiser without crossing it (so no bracket),
            # or landed on it (f' = 0 exactly), and f >= 0 there: j's normal at i's deepest point
            # is the separating axis, if any
            sep, ux, uy = _grad_separates(gxn, gyn, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj,
                                          Aj, Bj, n1j, n2j)
            if sep:
                return tn, fn, dfn, d2n, 0, ux, uy
            nxt = 0.0
        if nxt == 0.0:
            qn = dfn / (fn + 1.0)
            den = qn - qa
            grow = 2.0
            if den * last > 0.0:
                grow = min(max((-qn * last / den) / last, 1.0), 4.0)
            nxt = grow * last
            if abs(nxt) > 0.5:
                nxt = math.copysign(0.5, nxt)
        a = tn
        fa = fn
        dfa = dfn
        qa = dfn / (fn + 1.0)
        tn = a + nxt
    if not bracketed:
        return t, f, df, d2, 3, 0.0, 0.0
    # order the bracket so that q(lo) < 0 < q(hi)
    if a < b:
        lo, glo, hi, ghi = a, qa, b, qb
    else:
        lo, glo, hi, ghi = b, qb, a, qa
    if not (glo < 0.0 < ghi):
        return t, f, df, d2, 3, 0.0, 0.0
    side = 0
    # the latest point (b) and its values: a Newton step from it is taken when it stays inside the
    # bracket and is at most half the step before (so it cannot ping-pong), else the Illinois point
    xl = b
    gl = dfb
    last = abs(b - a)
    width = hi - lo
    for it in range(3 * SEED_ITERS):
        x = (lo * ghi - hi * glo) / (ghi - glo)
        nw = _descent_newton(f, gl, d2, deg, 1.0 if gl < 0.0 else -1.0)
        if nw != 0.0 and lo < xl + nw < hi and abs(nw) <= 0.5 * last:
            x = xl + nw
        elif it % 3 == 2:
            if hi - lo > 0.5 * width:
                x = 0.5 * (lo + hi)  # three steps did not halve the bracket: bisect
            width = hi - lo
        last = abs(x - xl)
        fx, gx, hx, _, _, _, _, _, _, dgx, Gjx, Gjy = _cross_eval2g(
            x, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
        if fx < 0.0:
            return x, fx, gx, hx, 1, 0.0, 0.0
        xl = x
        gl = gx
        f = fx
        d2 = hx
        deg = dgx
        qx = gx / (fx + 1.0)
        if qx < 0.0:
            lo = x
            glo = qx
            if side == -1:
                ghi *= 0.5
            side = -1
        else:
            hi = x
            ghi = qx
            if side == 1:
                glo *= 0.5
            side = 1
        done = hi - lo <= 1e-13 or it == 3 * SEED_ITERS - 1
        # the axis test at every third point and before giving up (from the second point on would
        # save 0.15 tests per overlapping descent but cost near misses 0.33 evaluations)
        if it % 3 == 0 or done:
            sep, ux, uy = _grad_separates(Gjx, Gjy, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj,
                                          Aj, Bj, n1j, n2j)
            if sep:
                return x, fx, gx, hx, 0, ux, uy
        if done:
            break
    return t, f, df, d2, 3, 0.0, 0.0


@njit(cache=CACHE, fastmath=FASTMATH)
def _axis_separates(wx, wy, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j):
    """True if j's outward normal at the world point (wx, wy) near j separates the two particles:
    h_i(u) + h_j(-u) < (c_j - c_i)·u with u = -grad F_j / |grad F_j| (a certificate of separation).
    Returns (separates, ux, uy)."""
    _, Gx, Gy = _world_grad(wx, wy, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
    return _grad_separates(Gx, Gy, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)


@njit(cache=CACHE, fastmath=FASTMATH)
def _grad_separates(Gx, Gy, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j):
    """``_axis_separates`` from j's world gradient (Gx, Gy) at the point: the axis u = -G/|G|.
    Returns (separates, ux, uy)."""
    gn = math.sqrt(Gx * Gx + Gy * Gy)
    if gn == 0.0:
        return False, 0.0, 0.0
    ux = -Gx / gn
    uy = -Gy / gn
    return _separates(ux, uy, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j), ux, uy


@njit(cache=CACHE, fastmath=FASTMATH)
def _separates(ux, uy, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j):
    """True if the unit world direction u separates the particles: h_i(u) + h_j(-u) < (c_j - c_i)·u.
    The exact support values only when their lower bounds (``_support_lower``) leave it open."""
    dn = (xj - xi) * ux + (yj - yi) * uy
    vix = ci * ux + si * uy
    viy = -si * ux + ci * uy
    vjx = -(cj * ux + sj * uy)
    vjy = -(-sj * ux + cj * uy)
    if _support_lower(Ai, Bi, n1i, n2i, vix, viy) + _support_lower(Aj, Bj, n1j, n2j, vjx, vjy) >= dn:
        return False
    hi = _support_local(Ai, Bi, n1i, n2i, vix, viy)[2]
    hj = _support_local(Aj, Bj, n1j, n2j, vjx, vjy)[2]
    return hi + hj < dn


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _third_derivative(t0, d0, t1, d1):
    """The third derivative estimated from the second at two chart points, (d1 - d0) / (t1 - t0);
    NaN when they coincide."""
    return (d1 - d0) / (t1 - t0) if t1 != t0 else math.nan


@njit(cache=CACHE, fastmath=FASTMATH)
def _exit_root(t0, f0, df0, d2f0, direction, first, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i,
               xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter):
    """The first crossing met walking from t0 (inside j) along ``direction`` (+1/-1).

    First step ``first`` (> 0) if given, then Halley's method on f(tau) (f'' analytic,
    ``_cross_eval2``; Newton where Halley's denominator is small) while f rises that way (else
    doubling steps from 0.05), steps clamped to half a chart unit; once a point outside j is seen
    the root is kept in the bracket [last inside, first outside] and a step leaving it is replaced by
    bisection. Stops at |f| <= tol plus one free polish, or at a step below ``_ray_small`` in chart
    units (then the remaining error is ~step³, or ~step² after a Newton step), or at a step whose
    predicted residual is below ``EXIT_PRED_FRAC`` tol: for Halley's step f a², a = f f''/(2 f'²)
    (the remainder of the quadratic Taylor model at the step, to leading order), for Newton's
    f'' step²/2, plus |f'''| step³/6 with f''' from the f'' of the last two points (at 1e-3 tol the
    overlap errors of the bench pairs stay those of the step test alone: 3.2e-9 against 2.6e-9 at
    most at tol 1e-10; 1e-2 tol gave 9e-9). Returns
    (tau, ok, px, py, tx, ty, gx, gy, have_t, f3): the world point of the root is the last evaluated
    point moved along its second-order Taylor polynomial by the final (unevaluated) step instead of
    a further chart evaluation; (tx, ty) [m per chart unit] the world tangent d/dtau there (the
    same Taylor step) and (gx, gy) [1/m] j's world gradient at the last evaluated point, for the
    starts of C and D (``_bisector_starts``); have_t False when no point was evaluated here (then
    they are 0); f3 an estimate of f''' between t0 and the root (``_third_derivative``; NaN when
    no point was evaluated here), for the other walk's first step.
    """
    x = t0
    f = f0
    df = df0
    d2 = d2f0
    lo = t0
    hi = t0
    have_hi = False
    step = 0.05
    small_n, small_h = _ray_small(tol, 1.0)
    have_pt = False  # point, tangent and second derivative at x, once x has been evaluated here
    wx = 0.0
    wy = 0.0
    wdx = 0.0
    wdy = 0.0
    wddx = 0.0
    wddy = 0.0
    Gjx = 0.0
    Gjy = 0.0
    xprev = t0  # the point before x and its f'' (for the f''' of the predicted residual)
    d2prev = d2f0
    for it in range(max_iter + 40):
        if it == 0 and first > 0.0:
            xn = x + direction * first  # the caller's quadratic-model prediction
        elif direction * df > 0.0:
            st, cubic = _halley_step(f, df, d2)
            xn = x - st
            # a small Halley step far inside on the convex side (f < 0 < f'', |f| f'' >= f'²) only
            # says f is flat there, not that the root is near (``_halley_step``): no stop on it
            small = abs(st) <= (small_h if cubic else small_n) and not (f < 0.0 and -f * d2 >= df * df)
            if not small and have_pt and x != xprev:
                # the residual after the step, predicted: the quadratic model's remainder (f a² for
                # Halley's step, a = f f''/(2 f'²); f'' st²/2 for Newton's) plus f''' st³/6, f'''
                # from the last two f''
                a2 = f * d2 / (2.0 * df * df)
                r2 = abs(f * a2 * a2) if cubic else 0.5 * abs(d2) * st * st
                pred = r2 + abs((d2 - d2prev) / (x - xprev)) * abs(st * st * st) / 6.0
                small = pred <= EXIT_PRED_FRAC * tol
            if small and (not have_hi or min(lo, hi) <= xn <= max(lo, hi)):
                # converged: the remaining error is ~step³ (Halley) or ~step² (Newton), << tol,
                # or predicted below EXIT_PRED_FRAC tol
                if have_pt:
                    return (xn, True, wx + (wdx + 0.5 * wddx * (-st)) * (-st),
                            wy + (wdy + 0.5 * wddy * (-st)) * (-st), wdx - wddx * st, wdy - wddy * st,
                            Gjx, Gjy, True, _third_derivative(t0, d2f0, x, d2))
                px, py = _chart_world(xn, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i)
                return xn, True, px, py, 0.0, 0.0, 0.0, 0.0, False, math.nan
        else:
            xn = x + direction * step
            step = min(2.0 * step, 1.0)
        if have_hi:
            if not (min(lo, hi) < xn < max(lo, hi)):
                xn = 0.5 * (lo + hi)
        else:
            if direction * (xn - x) > 0.5:
                xn = x + 0.5 * direction
            elif direction * (xn - x) <= 0.0:
                xn = x + direction * step
            if direction * (xn - t0) >= 4.0:
                return x, False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False, math.nan
        fn, dfn, d2n, wx, wy, wdx, wdy, wddx, wddy, _, Gjx, Gjy = _cross_eval2g(
            xn, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
        have_pt = True
        if abs(fn) <= tol:
            if dfn != 0.0:
                st, _ = _halley_step(fn, dfn, d2n)
                xp = xn - st
                if abs(xp - xn) <= abs(hi - lo) or not have_hi:
                    d = xp - xn
                    return (xp, True, wx + (wdx + 0.5 * wddx * d) * d, wy + (wdy + 0.5 * wddy * d) * d,
                            wdx + wddx * d, wdy + wddy * d, Gjx, Gjy, True,
                            _third_derivative(t0, d2f0, xn, d2n))
            return xn, True, wx, wy, wdx, wdy, Gjx, Gjy, True, _third_derivative(t0, d2f0, xn, d2n)
        if fn < 0.0:
            lo = xn
        else:
            hi = xn
            have_hi = True
        if have_hi and abs(hi - lo) <= 1e-15 * (1.0 + abs(lo)):
            xm = 0.5 * (lo + hi)
            return (xm, True, wx + wdx * (xm - xn), wy + wdy * (xm - xn), wdx, wdy, Gjx, Gjy, True,
                    _third_derivative(t0, d2f0, xn, d2n))
        xprev = x
        d2prev = d2
        x = xn
        f = fn
        df = dfn
        d2 = d2n
    return x, False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False, math.nan


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _cubic_first(q, sigma, df0, c2, f3):
    """A walk's first step q > 0 (direction sigma = +1/-1) from the quadratic model's root, moved by
    one Newton step on the cubic model f0 + f' d + f'' d²/2 + f3 d³/6 (d = sigma q; its quadratic
    part vanishes at q) when f3 is finite and the step stays within 50 % of q; else q itself."""
    if not (q > 0.0) or not math.isfinite(f3):
        return q
    dp = sigma * df0 + c2 * q + sigma * 0.5 * f3 * q * q
    if not (dp > 0.0):
        return q
    qn = q - sigma * (f3 * q * q * q / 6.0) / dp
    return qn if 0.5 * q <= qn <= 1.5 * q else q


@njit(cache=CACHE, fastmath=FASTMATH)
def _crossings_from_seed(t0, f0, df0, d2f0, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i,
                         xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter):
    """Both crossings around a seed inside j, tau_A < t0 < tau_B.

    The first step on each side comes from the quadratic model f0 + f'·d + f''·d²/2 = 0, with the
    analytic f'' of the seed (d2f0; NaN: evaluated here). Near the deepest point f' ~ 0, and Newton
    alone would overshoot the tiny arc of a shallow contact by orders of magnitude. The side with
    the shorter step walks first; the other's step then comes from the cubic model with f'''
    estimated by that walk (``_cubic_first``).
    Returns (ta, tb, ok, ax, ay, bx, by, tax, tay, gax, gay, tbx, tby, gbx, gby, have_t): the world
    points A, B [m], and at each i's world tangent d/dtau and j's world gradient (``_exit_root``;
    have_t False when either walk evaluated no point)."""
    c2 = d2f0
    if not math.isfinite(c2):
        c2 = _cross_eval2(t0, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i, xj, yj, cj, sj, Aj, Bj, n1j,
                          n2j)[2]
    first_a = 0.0
    first_b = 0.0
    if c2 > 0.0:
        disc = math.sqrt(df0 * df0 - 2.0 * c2 * f0)
        first_b = (-df0 + disc) / c2
        first_a = (df0 + disc) / c2
    # the side with the shorter first step walks first; its walk's third derivative corrects the other
    # (the quadratic model's error grows as the step cubed)
    b_first = first_b < first_a
    d1 = 1.0 if b_first else -1.0
    t1, ok1, p1x, p1y, t1x, t1y, g1x, g1y, h1, f3 = _exit_root(
        t0, f0, df0, c2, d1, first_b if b_first else first_a, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i,
        xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter)
    if not ok1:
        return 0.0, 0.0, False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False
    first2 = _cubic_first(first_a if b_first else first_b, -d1, df0, c2, f3)
    t2, ok2, p2x, p2y, t2x, t2y, g2x, g2y, h2, _ = _exit_root(
        t0, f0, df0, c2, -d1, first2, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i, xj, yj, cj, sj, Aj, Bj,
        n1j, n2j, tol, max_iter)
    if b_first:
        ta, ax, ay, tax, tay, gax, gay = t2, p2x, p2y, t2x, t2y, g2x, g2y
        tb, bx, by, tbx, tby, gbx, gby = t1, p1x, p1y, t1x, t1y, g1x, g1y
    else:
        ta, ax, ay, tax, tay, gax, gay = t1, p1x, p1y, t1x, t1y, g1x, g1y
        tb, bx, by, tbx, tby, gbx, gby = t2, p2x, p2y, t2x, t2y, g2x, g2y
    if not ok2 or not (ta < t0 < tb) or tb - ta >= 4.0:
        return 0.0, 0.0, False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False
    return ta, tb, True, ax, ay, bx, by, tax, tay, gax, gay, tbx, tby, gbx, gby, h1 and h2


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _newton_cross(px, py, xi, yi, ci, si, iAi, iBi, n1i, n2i, xj, yj, cj, sj, iAj, iBj, n1j, n2j, tol, scale):
    """Plain 2x2 Newton on (F_i, F_j) = 0 in world coordinates from a previous crossing (warm start).

    Converged when both |F| <= tol (the last step is applied as a free polish) or a step is below
    ``1e-3 sqrt(tol) scale`` (quadratic convergence: the remaining error is ~step²). Fails after
    ``WARM_ITERS`` iterations, on a singular Jacobian or when the point wanders by more than a
    quarter of ``scale``. Returns (ok, px, py, det) with det = grad F_i × grad F_j at the root: < 0
    where i's boundary (CCW) enters j (crossing A), > 0 where it leaves (B). Semi-axes are given as
    reciprocals (iA = 1/A, iB = 1/B [1/m]).
    """
    x0 = px
    y0 = py
    small2 = (1e-3 * math.sqrt(tol) * scale) ** 2
    far2 = (0.25 * scale) ** 2
    for _ in range(WARM_ITERS):
        lx, ly = _to_local(px, py, xi, yi, ci, si)
        Fi, gx, gy = _grad_local_inv(lx, ly, iAi, iBi, n1i, n2i)
        gix = ci * gx - si * gy
        giy = si * gx + ci * gy
        lx, ly = _to_local(px, py, xj, yj, cj, sj)
        Fj, gx, gy = _grad_local_inv(lx, ly, iAj, iBj, n1j, n2j)
        gjx = cj * gx - sj * gy
        gjy = sj * gx + cj * gy
        det = gix * gjy - giy * gjx
        if det == 0.0 or not math.isfinite(det):
            return False, px, py, 0.0
        idet = 1.0 / det
        dx = (Fi * gjy - Fj * giy) * idet
        dy = (gix * Fj - gjx * Fi) * idet
        px -= dx
        py -= dy
        if (abs(Fi) <= tol and abs(Fj) <= tol) or dx * dx + dy * dy <= small2:
            return True, px, py, det
        if (px - x0) ** 2 + (py - y0) ** 2 > far2:
            return False, px, py, det
    return False, px, py, 0.0


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _ray_newton(mx, my, ux, uy, xc, yc, c, s, iA, iB, n1, n2, s0, tol, scale):
    """Warm ``_ray_root``: plain Newton on f(s) = F(m + s u) from the last step's s0, no bracket and
    no test of m first (from a start this close Halley's extra terms cost more than they save:
    measured, 178 against 168 ns per warm engine contact). Accepted at |f| <= tol with a free
    polish, or a step below ``1e-2 sqrt(tol) scale`` (remaining error ~step²), with s > 0 (m
    inside); anything else fails, and the caller goes cold. iA, iB: reciprocal semi-axes [1/m].
    Returns (s, ok)."""
    x = s0
    small = 1e-2 * math.sqrt(tol) * scale
    for _ in range(WARM_ITERS):
        lx, ly = _to_local(mx + x * ux, my + x * uy, xc, yc, c, s)
        F, gx, gy = _grad_local_inv(lx, ly, iA, iB, n1, n2)
        df = gx * (c * ux + s * uy) + gy * (-s * ux + c * uy)
        if not (df > 0.0):
            return x, False
        step = F / df
        x -= step
        if abs(F) <= tol or abs(step) <= small:
            return x, x > 0.0
        if abs(x - s0) > 0.25 * scale:
            return x, False
    return x, False


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _warm_chord(xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter, warm):
    """The chord geometry from the last step's crossings (``W_CHORD`` data), no chart, no trig.

    A and B (kept in i's local frame, so they ride along with i) are polished by ``_newton_cross``
    and must keep their crossing directions (A entering j, B leaving); C and D start from the last
    step's distances along the bisector. Returns (code, overlap, nx, ny, px, py): 1 contact, -1 the
    warm start did not hold (the caller goes cold; nothing is reported).
    """
    scale = min(Ai, Bi, Aj, Bj)
    iAi = 1.0 / Ai
    iBi = 1.0 / Bi
    iAj = 1.0 / Aj
    iBj = 1.0 / Bj
    flags = int(warm[2])
    lax, lay, lbx, lby, sc0, sd0 = _warm_predict(warm, flags)
    ax = xi + ci * lax - si * lay
    ay = yi + si * lax + ci * lay
    ok, ax, ay, det = _newton_cross(ax, ay, xi, yi, ci, si, iAi, iBi, n1i, n2i, xj, yj, cj, sj, iAj, iBj, n1j,
                                    n2j, tol, scale)
    if not ok or det >= 0.0:
        return -1, 0.0, 0.0, 0.0, 0.0, 0.0
    bx = xi + ci * lbx - si * lby
    by = yi + si * lbx + ci * lby
    ok, bx, by, det = _newton_cross(bx, by, xi, yi, ci, si, iAi, iBi, n1i, n2i, xj, yj, cj, sj, iAj, iBj, n1j,
                                    n2j, tol, scale)
    if not ok or det <= 0.0:
        return -1, 0.0, 0.0, 0.0, 0.0, 0.0
    cx = bx - ax
    cy = by - ay
    L = math.sqrt(cx * cx + cy * cy)
    if L <= 1e-9 * scale:
        return -1, 0.0, 0.0, 0.0, 0.0, 0.0  # nearly tangent: the cold path decides
    nx = cy / L
    ny = -cx / L
    mx = 0.5 * (ax + bx)
    my = 0.5 * (ay + by)
    sc, okc = _ray_newton(mx, my, nx, ny, xi, yi, ci, si, iAi, iBi, n1i, n2i, sc0, tol, scale)
    if not okc:
        return -1, 0.0, 0.0, 0.0, 0.0, 0.0
    sd, okd = _ray_newton(mx, my, -nx, -ny, xj, yj, cj, sj, iAj, iBj, n1j, n2j, sd0, tol, scale)
    if not okd or sc + sd <= 0.0:
        return -1, 0.0, 0.0, 0.0, 0.0, 0.0
    _store_chord(warm, ax, ay, bx, by, sc, sd, xi, yi, ci, si, True)
    return 1, sc + sd, nx, ny, mx, my


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _warm_predict(warm, flags):
    """The warm start's A, B (i's local frame) [m] and s_C, s_D [m] for this call: the last solve's
    (``warm[4:10]``), extrapolated through the two before it when they are kept (``W_HIST2``:
    quadratically, 3 x0 - 3 x1 + x2; ``W_HIST1``: linearly, 2 x0 - x1). Only a start: the Newton
    solves decide. Returns (lax, lay, lbx, lby, s_C, s_D)."""
    if (flags & W_HIST2) != 0:
        return (3.0 * (warm[4] - warm[10]) + warm[16], 3.0 * (warm[5] - warm[11]) + warm[17],
                3.0 * (warm[6] - warm[12]) + warm[18], 3.0 * (warm[7] - warm[13]) + warm[19],
                3.0 * (warm[8] - warm[14]) + warm[20], 3.0 * (warm[9] - warm[15]) + warm[21])
    if (flags & W_HIST1) != 0:
        return (2.0 * warm[4] - warm[10], 2.0 * warm[5] - warm[11], 2.0 * warm[6] - warm[12],
                2.0 * warm[7] - warm[13], 2.0 * warm[8] - warm[14], 2.0 * warm[9] - warm[15])
    return warm[4], warm[5], warm[6], warm[7], warm[8], warm[9]


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _store_chord(warm, ax, ay, bx, by, sc, sd, xi, yi, ci, si, keep_history):
    """Keep the crossings (in i's local frame) and the bisector distances for the next warm start.
    keep_history (a warm solve): the chord it replaces, and the one before, move to the history
    columns (``W_HIST1``, ``W_HIST2``); else (a cold solve) the history is dropped."""
    flags = int(warm[2])
    hist = 0
    if keep_history and (flags & W_CHORD) != 0:
        if (flags & W_HIST1) != 0:
            for k in range(6):
                warm[16 + k] = warm[10 + k]
            hist = W_HIST2
        for k in range(6):
            warm[10 + k] = warm[4 + k]
        hist |= W_HIST1
    lx, ly = _to_local(ax, ay, xi, yi, ci, si)
    warm[4] = lx
    warm[5] = ly
    lx, ly = _to_local(bx, by, xi, yi, ci, si)
    warm[6] = lx
    warm[7] = ly
    warm[8] = sc
    warm[9] = sd
    warm[2] = float((flags & (W_TAU | W_MTD)) | W_CHORD | hist)


@njit(cache=CACHE, fastmath=FASTMATH)
def _store_axis(warm, ux, uy):
    """The pair is apart, separated by the world axis (ux, uy): test it first next time."""
    warm[4] = ux
    warm[5] = uy
    warm[2] = float(W_AXIS)


@njit(cache=CACHE, fastmath=FASTMATH)
def _intersection_core(xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter,
                       seed_alpha):
    """The cold chord solve walking i's boundary, without touching any warm data.

    Returns (code, overlap, nx, ny, px, py, ta, tb, ax, ay, bx, by, s_C, ux, uy): code 0 apart with
    the separating world axis (ux, uy), 1 contact with the crossings' chart parameters ta < tb and
    world points A, B [m] and the distance s_C [m] from the chord midpoint to C, 3 no seed inside j
    found, -1 failure (unused fields 0)."""
    k1i, k2i = _kk(n1i, n2i)
    cold_axis = math.isnan(seed_alpha)
    if cold_axis:  # the unit centre line, without atan2 / cos / sin
        dx = xj - xi
        dy = yj - yi
        d = math.sqrt(dx * dx + dy * dy)
        ux = dx / d if d > 0.0 else 1.0
        uy = dy / d if d > 0.0 else 0.0
    else:
        ux = math.cos(seed_alpha)
        uy = math.sin(seed_alpha)
    t0, f0, df0, d2f0, status, ux, uy = _intersection_seed_u(ux, uy, cold_axis, xi, yi, ci, si, Ai, Bi, n1i, n2i,
                                                             k1i, k2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
    if status != 1:
        return status, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, ux, uy
    (ta, tb, ok, ax, ay, bx, by, tax, tay, gax, gay, tbx, tby, gbx, gby,
     have_t) = _crossings_from_seed(t0, f0, df0, d2f0, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i,
                                    xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter)
    if not ok:
        return -1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if have_t:  # the arcs' middles from the crossings' tangents: no chart or F_j evaluation
        gx, gy, hx, hy, have_h = _bisector_starts(ax, ay, bx, by, tb - ta, tax, tay, tbx, tby, gax, gay,
                                                  gbx, gby)
    else:
        gx, gy = _chart_world(0.5 * (ta + tb), xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i)
        hx, hy, have_h = 0.0, 0.0, False
    res = _chord_finish_s(ax, ay, bx, by, gx, gy, hx, hy, have_h, True,
                          xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter)
    return res[0], res[1], res[2], res[3], res[4], res[5], ta, tb, ax, ay, bx, by, res[6], 0.0, 0.0


@njit(cache=CACHE, fastmath=FASTMATH)
def _intersection(xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter, warm,
                  seed_alpha):
    """Robust chord geometry walking i's boundary. Returns (code, overlap, nx, ny, px, py): 0 apart
    (separating axis), 1 contact, 3 no seed inside j found (the caller may ask the MTD), -1 failure.
    ``seed_alpha``: world angle of the first seed direction (NaN: towards c_j). Always cold: the warm
    start (``_warm_chord``) is tried by the dispatcher."""
    r = _intersection_core(xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter,
                           seed_alpha)
    code = r[0]
    if code == 0 and r[13] * r[13] + r[14] * r[14] > 0.0:
        _store_axis(warm, r[13], r[14])
    elif code == 1:
        _store_walk(warm, r[6], r[7], r[8], r[9], r[10], r[11], r[12], r[1], xi, yi, ci, si)
    else:
        warm[2] = float(int(warm[2]) & W_MTD)
    return code, r[1], r[2], r[3], r[4], r[5]


@njit(cache=CACHE, fastmath=FASTMATH)
def _store_walk(warm, ta, tb, ax, ay, bx, by, s_c, overlap, xi, yi, ci, si):
    """Warm data of a cold solve that walked i: the crossings' chart parameters (``W_TAU``), then
    the chord (``_store_chord``: A, B [m], s_C and s_D = overlap - s_C [m])."""
    f4 = math.floor(ta / 4.0) * 4.0
    warm[0] = ta - f4
    warm[1] = tb - f4
    warm[2] = float(int(warm[2]) | W_TAU)
    _store_chord(warm, ax, ay, bx, by, s_c, overlap - s_c, xi, yi, ci, si, False)


@njit(cache=CACHE, fastmath=FASTMATH)
def _walk_rank(n1, n2):
    """Cost rank of walking a boundary with exponents (n1, n2): 0 ellipse or disc (n1 == n2 == 2, the
    chart needs one sqrt, F_j at its points no ``pow``), 1 integer or half-integer n1 == n2
    (cube-root / square-root chains), 2 any other shape (a ``pow`` per chart point)."""
    if n1 == 2.0 and n2 == 2.0:
        return 0
    if n1 == n2 and 2.0 * n1 == math.floor(2.0 * n1):
        return 1
    return 2


@njit(cache=CACHE, fastmath=FASTMATH)
def _intersection_cold(xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter, warm):
    """The cold ``intersection`` solve of the dispatcher, walking the cheaper boundary.

    When j's boundary is cheaper to walk (``_walk_rank``; ties keep i) the pair (j, i) is solved and
    mapped back: the same overlap and point as the cold solve of (j, i) bit for bit, the normal
    negated. The warm data are stored in (i, j) terms, as an unswapped solve would: A is (j, i)'s B and
    B its A (i's boundary, CCW, enters j at A), both in i's local frame; s_C is (j, i)'s s_D and s_D its
    s_C; a separating axis is negated; ``W_TAU`` is cleared (the taus would be j's chart parameters).
    A walked disc or ellipse goes by ``solver.ellipse_pair`` first (no ``W_TAU`` either); then
    ``_intersection`` of (j, i), which walks it by the chart, agrees only to the tolerance.
    Returns (code, overlap, nx, ny, px, py) as ``_intersection``."""
    swap = _walk_rank(n1j, n2j) < _walk_rank(n1i, n2i)
    # the walked particle w and the other o; one call site of the solve for both orders
    xw, yw, cw, sw, Aw, Bw, n1w, n2w = xi, yi, ci, si, Ai, Bi, n1i, n2i
    xo, yo, co, so, Ao, Bo, n1o, n2o = xj, yj, cj, sj, Aj, Bj, n1j, n2j
    if swap:
        xw, yw, cw, sw, Aw, Bw, n1w, n2w = xj, yj, cj, sj, Aj, Bj, n1j, n2j
        xo, yo, co, so, Ao, Bo, n1o, n2o = xi, yi, ci, si, Ai, Bi, n1i, n2i
    sg = -1.0 if swap else 1.0
    if n1w == 2.0 and n2w == 2.0:
        # a disc or ellipse walked: the crossings by its rational parameter (``solver.ellipse_pair``)
        st, ax, ay, bx, by = _ellipse_crossings(xw, yw, cw, sw, Aw, Bw, xo, yo, co, so, Ao, Bo, n1o, n2o, tol)
        if st == 0:
            # no point of w inside o: apart if the axis offered separates them by support values
            hw = _support_local(Aw, Bw, 2.0, 2.0, cw * ax + sw * ay, -sw * ax + cw * ay)[2]
            ho = _support_local(Ao, Bo, n1o, n2o, -(co * ax + so * ay), -(-so * ax + co * ay))[2]
            if (xo - xw) * ax + (yo - yw) * ay - (hw + ho) > 0.0:
                _store_axis(warm, sg * ax, sg * ay)
                return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        elif st == 1:
            res = _chord_finish_s(ax, ay, bx, by, 0.0, 0.0, 0.0, 0.0, False, True, xw, yw, cw, sw, Aw, Bw,
                                  2.0, 2.0, xo, yo, co, so, Ao, Bo, n1o, n2o, tol, max_iter)
            if res[0] == 1:
                warm[2] = float(int(warm[2]) & W_MTD)  # no chart parameters (W_TAU) from this solve
                if swap:
                    _store_chord(warm, bx, by, ax, ay, res[1] - res[6], res[6], xi, yi, ci, si, False)
                else:
                    _store_chord(warm, ax, ay, bx, by, res[6], res[1] - res[6], xi, yi, ci, si, False)
                return 1, res[1], sg * res[2], sg * res[3], res[4], res[5]
    r = _intersection_core(xw, yw, cw, sw, Aw, Bw, n1w, n2w, xo, yo, co, so, Ao, Bo, n1o, n2o, tol, max_iter,
                           math.nan)
    code = r[0]
    if code == 0 and r[13] * r[13] + r[14] * r[14] > 0.0:
        _store_axis(warm, sg * r[13], sg * r[14])
    elif code == 1:
        if swap:
            warm[2] = float(int(warm[2]) & W_MTD)
            _store_chord(warm, r[10], r[11], r[8], r[9], r[1] - r[12], r[12], xi, yi, ci, si, False)
        else:
            _store_walk(warm, r[6], r[7], r[8], r[9], r[10], r[11], r[12], r[1], xi, yi, ci, si)
    else:
        warm[2] = float(int(warm[2]) & W_MTD)
    return code, r[1], sg * r[2], sg * r[3], r[4], r[5]


# ------------------------------------------------------------------------------------- MTD
@njit(cache=CACHE, fastmath=FASTMATH)
def _mtd_eval(phi, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j):
    """g(phi) = h_i(n) + h_j(-n) - d·n [m], g'(phi) [m/rad] and the world support points."""
    nx = math.cos(phi)
    ny = math.sin(phi)
    lx, ly, hi = _support_local(Ai, Bi, n1i, n2i, ci * nx + si * ny, -si * nx + ci * ny)
    pix = xi + ci * lx - si * ly
    piy = yi + si * lx + ci * ly
    lx, ly, hj = _support_local(Aj, Bj, n1j, n2j, -(cj * nx + sj * ny), -(-sj * nx + cj * ny))
    pjx = xj + cj * lx - sj * ly
    pjy = yj + sj * lx + cj * ly
    g = hi + hj - ((xj - xi) * nx + (yj - yi) * ny)
    # d/dphi: (p_i - c_i - (p_j - c_j) - d)·n_perp = (p_i - p_j)·n_perp
    gp = -(pix - pjx) * ny + (piy - pjy) * nx
    return g, gp, pix, piy, pjx, pjy


@njit(cache=CACHE, fastmath=FASTMATH)
def _mtd(xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter, warm):
    """Minimum translational distance. Returns (code, depth, nx, ny, px, py), code -1 on failure."""
    scale = min(Ai, Bi, Aj, Bj)
    a = 0.0
    b = 0.0
    ga = 0.0
    gb = 0.0
    bracketed = False
    if (int(warm[2]) & W_MTD) != 0:
        a = warm[3] - WARM_DPHI
        b = warm[3] + WARM_DPHI
        va, ga, _, _, _, _ = _mtd_eval(a, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
        if va < 0.0:
            _store_axis(warm, math.cos(a), math.sin(a))
            return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        if ga < 0.0:
            vb, gb, _, _, _, _ = _mtd_eval(b, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
            if vb < 0.0:
                _store_axis(warm, math.cos(b), math.sin(b))
                return 0, 0.0, 0.0, 0.0, 0.0, 0.0
            bracketed = gb > 0.0
    if not bracketed:
        phi0 = math.atan2(yj - yi, xj - xi)
        step = 2.0 * math.pi / N_SCAN
        vbest = np.inf
        pbest = phi0
        gbest = 0.0
        for k in range(N_SCAN):
            ph = phi0 + step * k
            v, gp, _, _, _, _ = _mtd_eval(ph, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
            if v < 0.0:
                _store_axis(warm, math.cos(ph), math.sin(ph))
                return 0, 0.0, 0.0, 0.0, 0.0, 0.0
            if v < vbest:
                vbest = v
                pbest = ph
                gbest = gp
        if gbest > 0.0:
            b = pbest
            gb = gbest
            a = pbest - step
            va, ga, _, _, _, _ = _mtd_eval(a, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
            bracketed = ga < 0.0
        else:
            a = pbest
            ga = gbest
            b = pbest + step
            vb, gb, _, _, _, _ = _mtd_eval(b, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
            bracketed = gb > 0.0
        if not bracketed:
            warm[2] = float(int(warm[2]) & (W_TAU | W_CHORD))
            return -1, 0.0, 0.0, 0.0, 0.0, 0.0
    # Illinois regula falsi on g'(phi) = 0 in [a, b], g'(a) < 0 < g'(b)
    side = 0
    x = 0.5 * (a + b)
    g = 0.0
    pix = 0.0
    piy = 0.0
    pjx = 0.0
    pjy = 0.0
    conv = False
    gtol = tol * scale
    xprev = a
    width = 4.0 * (b - a)
    for _ in range(3 * max_iter):
        # Illinois step, or bisection when the last step did not halve the bracket (sharp kinks of g at
        # flat faces make regula falsi crawl)
        if b - a > 0.5 * width:
            x = 0.5 * (a + b)
        else:
            x = (a * gb - b * ga) / (gb - ga)
        width = b - a
        g, gp, pix, piy, pjx, pjy = _mtd_eval(x, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
        # converged: g' small, or the iterate stalls at round-off (a kink of g on a flat face has no
        # root of g', only a sign change)
        if abs(gp) <= gtol or abs(x - xprev) <= 4e-16 * (1.0 + abs(x)):
            conv = True
            break
        xprev = x
        if gp < 0.0:
            a = x
            ga = gp
            if side == -1:
                gb *= 0.5
            side = -1
        else:
            b = x
            gb = gp
            if side == 1:
                ga *= 0.5
            side = 1
        if b - a <= max(tol, 4e-16 * (1.0 + abs(a) + abs(b))):
            x = 0.5 * (a + b)
            g, gp, pix, piy, pjx, pjy = _mtd_eval(x, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
            conv = True
            break
    if not conv:
        warm[2] = float(int(warm[2]) & (W_TAU | W_CHORD))
        return -1, 0.0, 0.0, 0.0, 0.0, 0.0
    if g < 0.0:
        _store_axis(warm, math.cos(x), math.sin(x))
        return 0, 0.0, 0.0, 0.0, 0.0, 0.0
    warm[3] = x
    warm[2] = float((int(warm[2]) & (W_TAU | W_CHORD)) | W_MTD)
    if g <= 0.0:
        return 0, 0.0, 0.0, 0.0, 0.0, 0.0
    return 1, g, math.cos(x), math.sin(x), 0.5 * (pix + pjx), 0.5 * (piy + pjy)


# ------------------------------------------------------------------------------------- paper
@njit(cache=CACHE, fastmath=FASTMATH)
def _newton_downhill(x, y, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter):
    """Newton's method with a downhill factor on (F_i, F_j) = 0 from (x, y). Returns (x, y, ok)."""
    F1, a11, a12 = _world_grad(x, y, xi, yi, ci, si, Ai, Bi, n1i, n2i)
    F2, a21, a22 = _world_grad(x, y, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
    nrm = math.sqrt(F1 * F1 + F2 * F2)
    for _ in range(max_iter):
        if nrm <= tol:
            return x, y, True
        det = a11 * a22 - a12 * a21
        if det == 0.0 or not math.isfinite(det):
            return x, y, False
        dx = -(F1 * a22 - F2 * a12) / det
        dy = -(a11 * F2 - a21 * F1) / det
        lam = 1.0
        accepted = False
        for _h in range(PAPER_HALVINGS):
            xn = x + lam * dx
            yn = y + lam * dy
            G1, b11, b12 = _world_grad(xn, yn, xi, yi, ci, si, Ai, Bi, n1i, n2i)
            G2, b21, b22 = _world_grad(xn, yn, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
            nn = math.sqrt(G1 * G1 + G2 * G2)
            if nn < nrm:
                x, y, F1, F2, a11, a12, a21, a22, nrm = xn, yn, G1, G2, b11, b12, b21, b22, nn
                accepted = True
                break
            lam *= 0.5
        if not accepted:
            return x, y, nrm <= tol
    return x, y, nrm <= tol


@njit(cache=CACHE, fastmath=FASTMATH)
def _paper(xi, yi, thi, Ai, Bi, n1i, n2i, xj, yj, thj, Aj, Bj, n1j, n2j, tol, max_iter,
           hxi, hyi, hxj, hyj):
    """The published method (see the module docstring). Returns (code, overlap, nx, ny, px, py)."""
    ci = math.cos(thi)
    si = math.sin(thi)
    cj = math.cos(thj)
    sj = math.sin(thj)
    # overlap rectangle of the two bounding rectangles; an edge comes from box 0 (i) or 1 (j)
    if xi - hxi >= xj - hxj:
        x_lo, bxl = xi - hxi, 0
    else:
        x_lo, bxl = xj - hxj, 1
    if xi + hxi <= xj + hxj:
        x_hi, bxh = xi + hxi, 0
    else:
        x_hi, bxh = xj + hxj, 1
    if yi - hyi >= yj - hyj:
        y_lo, byl = yi - hyi, 0
    else:
        y_lo, byl = yj - hyj, 1
    if yi + hyi <= yj + hyj:
        y_hi, byh = yi + hyi, 0
    else:
        y_hi, byh = yj + hyj, 1
    # corners (lo,lo), (hi,lo), (hi,hi), (lo,hi): the outlines cross there if the edges differ in origin
    sx0 = x_lo
    sy0 = y_lo
    sx1 = x_hi
    sy1 = y_hi
    nfound = 0
    for k in range(4):
        cx = x_lo if (k == 0 or k == 3) else x_hi
        cy = y_lo if k < 2 else y_hi
        ex = bxl if (k == 0 or k == 3) else bxh
        ey = byl if k < 2 else byh
        if ex != ey:
            if nfound == 0:
                sx0, sy0 = cx, cy
            elif nfound == 1:
                sx1, sy1 = cx, cy
            nfound += 1
    if nfound != 2:  # nested or cross-shaped rectangles: two opposite corners of the overlap region
        sx0, sy0, sx1, sy1 = x_lo, y_lo, x_hi, y_hi
    ax, ay, oka = _newton_downhill(sx0, sy0, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j,
                                   tol, max_iter)
    bx, by, okb = _newton_downhill(sx1, sy1, xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j,
                                   tol, max_iter)
    if not oka and not okb:
        return 0, 0.0, 0.0, 0.0, 0.0, 0.0  # "no root": apart, as published
    scale = min(Ai, Bi, Aj, Bj)
    if not (oka and okb) or math.hypot(bx - ax, by - ay) <= SAME_ROOT * scale:
        return -1, 0.0, 0.0, 0.0, 0.0, 0.0
    return _chord_finish(ax, ay, bx, by, 0.0, 0.0, False, xi, yi, ci, si, Ai, Bi, n1i, n2i,
                         xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter)


# ------------------------------------------------------------------------------------- dispatcher
@njit(cache=CACHE, fastmath=FASTMATH)
def _safe_radius(A, B, n1, n2):
    """Cheap upper bound of the circumradius [m] (exact for n1, n2 <= 2)."""
    if n1 <= 2.0 and n2 <= 2.0:
        return max(A, B)
    return math.sqrt(A * A + B * B)


@njit(cache=CACHE, fastmath=FASTMATH)
def _pp_contact(xi, yi, thi, Ai, Bi, n1i, n2i, xj, yj, thj, Aj, Bj, n1j, n2j, method_id, tol, max_iter, warm):
    """Particle–particle narrow phase (ARCHITECTURE.md §3).

    Args:
        xi, yi, thi, xj, yj, thj: poses [m, m, rad].
        Ai, Bi, n1i, n2i, Aj, Bj, n1j, n2j: shapes [m, m, -, -].
        method_id: ``METHOD_IDS[name]``, optionally ``| NO_FALLBACK``.
        tol: dimensionless residual tolerance; max_iter: iteration bound of each solve.
        warm: (WARM_SIZE,) float64 in/out warm-start data (``warm[2] == 0``: cold).

    Returns:
        (code, overlap [m], nx, ny, px [m], py [m]); code 0 apart, 1 contact, 2 contact after a
        fallback, -1 every method failed. The normal points from i to j.
    """
    si, ci = _sincos(thi)
    sj, cj = _sincos(thj)
    if warm[2] != 0.0:
        res = _pp_warm(xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, method_id, tol,
                       max_iter, warm)
        if res[0] != NOT_HANDLED:
            return res
    return _pp_contact_cs(xi, yi, thi, ci, si, Ai, Bi, n1i, n2i, xj, yj, thj, cj, sj, Aj, Bj, n1j, n2j,
                          method_id, tol, max_iter, warm)


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _pp_warm(xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, method_id, tol, max_iter,
             warm):
    """The warm-start part of ``_pp_contact_cs`` on its own (a small kernel: the engine calls it
    first, so the frequent case does not pay the large dispatcher's entry).

    ``intersection`` with ``W_CHORD`` data: the warm chord (code 1 when it held). Any method with
    ``W_AXIS`` data: the cached separating axis (code 0 when it still separates, by the gap it left
    at its last exact test when the motion since cannot have closed it (``W_GAP``), else by two
    support values; else the flag is cleared). Otherwise, or when the warm start did not hold: code ``NOT_HANDLED``, and the caller
    runs ``_pp_contact_cs``. No bounding-circle test here (the caller has done it).
    """
    flags = int(warm[2])
    method = method_id & 7
    if method == _INTERSECTION and (flags & W_CHORD) != 0:
        res = _warm_chord(xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter,
                          warm)
        if res[0] == 1:
            return res
        warm[2] = float(flags & ~W_CHORD)  # it did not hold: the cold path decides (and is not retried)
    elif method != _PAPER and (flags & W_AXIS) != 0:
        # apart at the last call: the axis that separated them then usually still does. Since its
        # last exact test (gap g along it), translating the pair changes the gap by at most the
        # change of c_j - c_i, and turning a seed by a changes its support value by at most its
        # circumradius x |a| <= r (pi/2) |(cos, sin) - (cos0, sin0)| (|a| <= pi the short way round),
        # so while the sum stays below g they are apart with no support value computed
        dx = xj - xi
        dy = yj - yi
        if (flags & W_GAP) != 0:
            moved = abs(dx - warm[6]) + abs(dy - warm[7])
            turned = (_safe_radius(Ai, Bi, n1i, n2i) * (abs(ci - warm[8]) + abs(si - warm[9]))
                      + _safe_radius(Aj, Bj, n1j, n2j) * (abs(cj - warm[0]) + abs(sj - warm[1])))
            if moved + HALF_PI * turned < warm[3]:
                return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        ux = warm[4]
        uy = warm[5]
        hi = _support_local(Ai, Bi, n1i, n2i, ci * ux + si * uy, -si * ux + ci * uy)[2]
        hj = _support_local(Aj, Bj, n1j, n2j, -(cj * ux + sj * uy), -(-sj * ux + cj * uy))[2]
        gap = dx * ux + dy * uy - (hi + hj)
        if gap > 0.0:
            warm[3] = gap
            warm[6] = dx
            warm[7] = dy
            warm[8] = ci
            warm[9] = si
            warm[0] = cj
            warm[1] = sj
            warm[2] = float(W_AXIS | W_GAP)
            return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        warm[2] = 0.0
    return NOT_HANDLED, 0.0, 0.0, 0.0, 0.0, 0.0


@njit(cache=CACHE, fastmath=FASTMATH)
def _pp_contact_cs(xi, yi, thi, ci, si, Ai, Bi, n1i, n2i, xj, yj, thj, cj, sj, Aj, Bj, n1j, n2j,
                   method_id, tol, max_iter, warm):
    """``_pp_contact`` with the cosines and sines of both angles given (the engine keeps them per
    particle and step, so a pair pays no trigonometry)."""
    method = method_id & 7
    allow_fb = (method_id & NO_FALLBACK) == 0 and method != _PAPER
    dx = xj - xi
    dy = yj - yi
    d2 = dx * dx + dy * dy
    if method != _PAPER and Ai == Bi and Aj == Bj and n1i == 2.0 and n2i == 2.0 and n1j == 2.0 and n2j == 2.0:
        return _disc_disc(xi, yi, Ai, xj, yj, Aj, method != _MTD)
    rs = _safe_radius(Ai, Bi, n1i, n2i) + _safe_radius(Aj, Bj, n1j, n2j)
    if d2 >= rs * rs:
        warm[2] = 0.0
        return 0, 0.0, 0.0, 0.0, 0.0, 0.0
    if method != _PAPER:
        res = _pp_warm(xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, method_id, tol,
                       max_iter, warm)
        if res[0] != NOT_HANDLED:
            return res
    # the paper's bounding rectangles: exact axis-aligned boxes. For n1 != n2 outside the paper method,
    # the closed-form box of the enclosing shape with both exponents max(n1, n2) (|u|^n decreases with n,
    # so that shape contains this one) avoids the support Newton; it is exact whenever n1 == n2.
    # A pair in contact at the last step (warm data present) skips the box test: the warm solve itself
    # detects a separation (and then the cold path's separating-axis test rejects it).
    hxi = 0.0
    hyi = 0.0
    hxj = 0.0
    hyj = 0.0
    if method == _PAPER or warm[2] == 0.0:
        if method == _PAPER:
            hxi, hyi = _aabb_half(thi, Ai, Bi, n1i, n2i)
            hxj, hyj = _aabb_half(thj, Aj, Bj, n1j, n2j)
        else:
            mi = max(n1i, n2i)
            mj = max(n1j, n2j)
            # lower bounds of the half-widths first (``_support_lower``: no pow, exact for an
            # ellipse); the exact ones (a cube root or a pow each for n = 3, 4) only when the bounds
            # leave a separation open, so that the test rejects exactly the pairs it rejected before
            hxi = _support_lower(Ai, Bi, mi, mi, ci, -si)
            hyi = _support_lower(Ai, Bi, mi, mi, si, ci)
            hxj = _support_lower(Aj, Bj, mj, mj, cj, -sj)
            hyj = _support_lower(Aj, Bj, mj, mj, sj, cj)
            if not (abs(dx) < hxi + hxj and abs(dy) < hyi + hyj):
                hxi, hyi = _aabb_half_cs(ci, si, Ai, Bi, mi, mi)
                hxj, hyj = _aabb_half_cs(cj, sj, Aj, Bj, mj, mj)
        if abs(dx) >= hxi + hxj or abs(dy) >= hyi + hyj:
            warm[2] = 0.0
            return 0, 0.0, 0.0, 0.0, 0.0, 0.0
    if method == _PAPER:
        return _paper(xi, yi, thi, Ai, Bi, n1i, n2i, xj, yj, thj, Aj, Bj, n1j, n2j, tol, max_iter,
                      hxi, hyi, hxj, hyj)
    nan = math.nan
    if method == _MTD:
        res = _mtd(xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter, warm)
        if res[0] >= 0 or not allow_fb:
            return res
        r2 = _intersection(xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter,
                           warm, nan)
        if r2[0] == 1:
            return 2, r2[1], r2[2], r2[3], r2[4], r2[5]
        if r2[0] == 0 or r2[0] == 3:
            return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        return r2
    res = _intersection_cold(xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter,
                             warm)
    if res[0] == 0 or res[0] == 1:
        return res
    if not allow_fb:
        if res[0] == 3:
            return 0, 0.0, 0.0, 0.0, 0.0, 0.0
        return res
    # no seed, or the chord solve failed: the MTD decides whether they overlap and where i is deepest
    r2 = _mtd(xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter, warm)
    if r2[0] == 0:
        return r2
    if r2[0] < 0:
        return -1, 0.0, 0.0, 0.0, 0.0, 0.0
    r3 = _intersection(xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter,
                       warm, warm[3])
    if r3[0] == 1:
        return 2, r3[1], r3[2], r3[3], r3[4], r3[5]
    return 2, r2[1], r2[2], r2[3], r2[4], r2[5]


# ------------------------------------------------------------------------------------- overlap area
@njit(cache=CACHE, fastmath=FASTMATH)
def _sector(ta, tb, A, B, n1, n2, k1, k2):
    """∫ ½ (x y' - y x') dtau over tau in [ta, tb] (local frame) by Gauss–Legendre per chart piece."""
    total = 0.0
    a = ta
    while a < tb:
        b = min(tb, (math.floor(a * 2.0) + 1.0) * 0.5)
        if b <= a:  # round-off at a piece boundary
            b = min(tb, a + 0.5)
        h = 0.5 * (b - a)
        mid = 0.5 * (a + b)
        acc = 0.0
        for k in range(16):
            x, y, dx, dy = _chart(mid + h * _GL_X[k], A, B, n1, n2, k1, k2)
            acc += _GL_W[k] * (x * dy - y * dx)
        total += 0.5 * h * acc
        a = b
    return total


@njit(cache=CACHE, fastmath=FASTMATH)
def _overlap_area(xi, yi, thi, Ai, Bi, n1i, n2i, xj, yj, thj, Aj, Bj, n1j, n2j, tol, max_iter, warm):
    """Lens (overlap) area [m²] and chord length L = |AB| [m] of two posed superellipses.

    The crossings A, B come from the cold intersection solve; the lens boundary is i's arc A -> B (CCW)
    followed by j's arc B -> A (CCW), and its area is the sum over the two arcs of
    ∫ ½ (r - m) × dr = ½∫(x y' - y x') dtau (local) + ½ (c - m) × (end - start).
    ``warm`` (4,) float64 is only used (as in ``_pp_contact``, the same array may be passed) when the
    seed needs the MTD. Returns (code, area, L): code 0 apart, 1 ok, -1 failure (then area = L = 0).
    """
    ci = math.cos(thi)
    si = math.sin(thi)
    cj = math.cos(thj)
    sj = math.sin(thj)
    if Ai == Bi and Aj == Bj and n1i == 2.0 and n2i == 2.0 and n1j == 2.0 and n2j == 2.0:
        d = math.hypot(xj - xi, yj - yi)
        if d >= Ai + Aj:
            return 0, 0.0, 0.0
        rmin = min(Ai, Aj)
        if d <= abs(Ai - Aj):
            return 1, math.pi * rmin * rmin, 0.0
    k1i, k2i = _kk(n1i, n2i)
    k1j, k2j = _kk(n1j, n2j)
    t0, f0, df0, d2f0, status, _, _ = _intersection_seed(math.atan2(yj - yi, xj - xi), True, xi, yi, ci, si,
                                                   Ai, Bi, n1i, n2i, k1i, k2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
    if status == 0:
        return 0, 0.0, 0.0
    if status != 1:
        # no seed by the fixed point: ask the MTD for the deepest direction
        r = _mtd(xi, yi, ci, si, Ai, Bi, n1i, n2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter, warm)
        if r[0] == 0:
            return 0, 0.0, 0.0
        if r[0] < 0:
            return -1, 0.0, 0.0
        t0, f0, df0, d2f0, status, _, _ = _intersection_seed(warm[3], False, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i,
                                                       k2i, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
        if status != 1:
            return -1, 0.0, 0.0
    ta, tb, ok = _crossings_from_seed(t0, f0, df0, d2f0, xi, yi, ci, si, Ai, Bi, n1i, n2i, k1i, k2i,
                                      xj, yj, cj, sj, Aj, Bj, n1j, n2j, tol, max_iter)[:3]
    if not ok:
        return -1, 0.0, 0.0
    lax, lay, _, _ = _chart(ta, Ai, Bi, n1i, n2i, k1i, k2i)
    lbx, lby, _, _ = _chart(tb, Ai, Bi, n1i, n2i, k1i, k2i)
    ax = xi + ci * lax - si * lay
    ay = yi + si * lax + ci * lay
    bx = xi + ci * lbx - si * lby
    by = yi + si * lbx + ci * lby
    mx = 0.5 * (ax + bx)
    my = 0.5 * (ay + by)
    area_i = _sector(ta, tb, Ai, Bi, n1i, n2i, k1i, k2i) + 0.5 * ((xi - mx) * (by - ay) - (yi - my) * (bx - ax))
    # j's parameters of B (start) and A (end)
    jbx, jby = _to_local(bx, by, xj, yj, cj, sj)
    jax, jay = _to_local(ax, ay, xj, yj, cj, sj)
    tjb = _chart_inv(jbx, jby, Aj, Bj, n1j, n2j, k1j, k2j)
    tja = _chart_inv(jax, jay, Aj, Bj, n1j, n2j, k1j, k2j)
    while tja <= tjb:
        tja += 4.0
    area_j = _sector(tjb, tja, Aj, Bj, n1j, n2j, k1j, k2j) + 0.5 * ((xj - mx) * (ay - by) - (yj - my) * (ax - bx))
    return 1, area_i + area_j, math.hypot(bx - ax, by - ay)


# ------------------------------------------------------------------------------------- batch wrappers
@njit(cache=CACHE, fastmath=FASTMATH)
def _contact_many(pi, si_, pj, sj_, method_id, tol, max_iter, warm, code, overlap, normal, point):
    for k in range(pi.shape[0]):
        c, ov, nx, ny, px, py = _pp_contact(
            pi[k, 0], pi[k, 1], pi[k, 2], si_[k, 0], si_[k, 1], si_[k, 2], si_[k, 3],
            pj[k, 0], pj[k, 1], pj[k, 2], sj_[k, 0], sj_[k, 1], sj_[k, 2], sj_[k, 3],
            method_id, tol, max_iter, warm[k],
        )
        code[k] = c
        overlap[k] = ov
        normal[k, 0] = nx
        normal[k, 1] = ny
        point[k, 0] = px
        point[k, 1] = py


@njit(cache=CACHE, fastmath=FASTMATH)
def _area_many(pi, si_, pj, sj_, tol, max_iter, code, area, chord):
    warm = np.zeros(WARM_SIZE)
    for k in range(pi.shape[0]):
        c, a, L = _overlap_area(
            pi[k, 0], pi[k, 1], pi[k, 2], si_[k, 0], si_[k, 1], si_[k, 2], si_[k, 3],
            pj[k, 0], pj[k, 1], pj[k, 2], sj_[k, 0], sj_[k, 1], sj_[k, 2], sj_[k, 3], tol, max_iter, warm,
        )
        warm[2] = 0.0
        code[k] = c
        area[k] = a
        chord[k] = L


def _check_poses(pose, n, name):
    arr = np.ascontiguousarray(np.asarray(pose, dtype=np.float64))
    if arr.ndim == 1:
        arr = arr.reshape(1, -1)
    if arr.shape != (n, 3) or not np.isfinite(arr).all():
        raise ValueError(f"{name}: expected finite ({n}, 3) [x m, y m, theta rad], got shape {np.shape(pose)}")
    return arr


def _prepare(pose_i, shape_i, pose_j, shape_j):
    si = check_shapes(shape_i, "shape_i")
    sj = check_shapes(shape_j, "shape_j")
    n = max(len(si), len(sj))
    if len(si) == 1 and n > 1:
        si = np.ascontiguousarray(np.repeat(si, n, axis=0))
    if len(sj) == 1 and n > 1:
        sj = np.ascontiguousarray(np.repeat(sj, n, axis=0))
    if len(si) != n or len(sj) != n:
        raise ValueError(f"shape_i/shape_j: expected the same number of rows, got {len(si)} and {len(sj)}")
    return _check_poses(pose_i, n, "pose_i"), si, _check_poses(pose_j, n, "pose_j"), sj, n


def contact_batch(pose_i, shape_i, pose_j, shape_j, *, method="intersection", tol=1e-10,
                  max_iter=DEFAULT_MAX_ITER, fallback=True, warm=None) -> ContactResult:
    """Narrow phase for N particle pairs.

    Args:
        pose_i, pose_j: (N, 3) float64 ``[x m, y m, theta rad]``.
        shape_i, shape_j: (N, 4) float64 ``[A m, B m, n1, n2]`` (a single (4,) row is broadcast).
        method: one of ``METHODS``.
        tol: dimensionless residual tolerance (see the module docstring).
        max_iter: iteration bound of each solve.
        fallback: allow the fallback to the other robust method (ignored for ``"paper"``, which never
            falls back).
        warm: optional (N, WARM_SIZE) float64 warm-start array, updated in place (zeros = cold).

    Returns:
        :class:`ContactResult` ``(overlap (N,) [m], normal (N, 2), point (N, 2) [m], ok (N,) bool)``,
        plus the attribute ``code`` (N,) int64 with the kernel codes.
    """
    if method not in METHOD_IDS:
        raise ValueError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    if not (tol > 0.0):
        raise ValueError(f"tol: expected a positive tolerance, got {tol!r}")
    pi, si, pj, sj, n = _prepare(pose_i, shape_i, pose_j, shape_j)
    if warm is None:
        warm = np.zeros((n, WARM_SIZE))
    elif not (isinstance(warm, np.ndarray) and warm.dtype == np.float64 and warm.shape == (n, WARM_SIZE)
              and warm.flags.c_contiguous):
        raise ValueError(f"warm: expected a C-contiguous ({n}, {WARM_SIZE}) float64 array")
    mid = METHOD_IDS[method] | (0 if fallback else NO_FALLBACK)
    code = np.zeros(n, dtype=np.int64)
    overlap = np.zeros(n)
    normal = np.zeros((n, 2))
    point = np.zeros((n, 2))
    _contact_many(pi, si, pj, sj, mid, float(tol), int(max_iter), warm, code, overlap, normal, point)
    res = _CodedResult(overlap, normal, point, code >= 0)
    res.code = code
    return res


def overlap_area_batch(pose_i, shape_i, pose_j, shape_j, *, tol=1e-12, max_iter=DEFAULT_MAX_ITER):
    """Overlap (lens) area and chord length for N pairs (see ``_overlap_area``).

    Args: as :func:`contact_batch`.

    Returns:
        ``(area (N,) [m²], chord (N,) [m], ok (N,) bool)``; area 0 where apart.
    """
    pi, si, pj, sj, n = _prepare(pose_i, shape_i, pose_j, shape_j)
    code = np.zeros(n, dtype=np.int64)
    area = np.zeros(n)
    chord = np.zeros(n)
    _area_many(pi, si, pj, sj, float(tol), int(max_iter), code, area, chord)
    return area, chord, code >= 0
