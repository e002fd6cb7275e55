"""The crossings of a disc or ellipse with any particle, walking the ellipse by a rational parameter.

The cold ``intersection`` solve of a pair in which the walked particle (`solver.contact._walk_rank`:
the cheaper boundary) is a disc or an ellipse — every pair with a soybean or wheat seed, and any pair
with a disc — finds the crossing points A, B here instead of by the general chart walk
(`solver.contact._intersection_cold` calls it; C, D and the overlap then follow as for any pair).

Walk particle w's boundary in its own scaled frame, where it is the unit circle, by the rational
parameter t = tan((theta - theta_u) / 2), theta_u the direction of the other particle's centre:

    q(t) = ((1 - t²) u + 2 t v) / (1 + t²),     v = u turned by +90°,

so that t = 0 is w's boundary point on the centre line towards o, t -> ±inf the point opposite,
and t increasing runs w's boundary counter-clockwise. The point in o's scaled frame is
s(t) = e + N q(t) (e: w's centre there, N = diag(1/A_o, 1/B_o) R_o^T R_w diag(A_w, B_w)), and
o's implicit function on it is f(t) = |s_x|^n1 + |s_y|^n2 - 1, negative where w is inside o.

- **o a disc or ellipse** (n1 = n2 = 2, ``_KIND_QUARTIC``): (1 + t²)² f is the quartic

      P(t) = |p0 + p1 t + p2 t²|² - (1 + t²)²,     p0 = e + N u, p1 = 2 N v, p2 = e - N u,

  with no square root, power or trigonometric function in it: each evaluation with three
  derivatives is a few Horner steps.
- **o any superellipse** (``_KIND_POWER``): f itself, its three derivatives from the derivatives of
  q (q' = w Jq, w = 2 / (1 + t²); J the quarter turn) and of |x|^n, all from one ``pow`` per axis
  (`solver.shapes._pow_pos`; none for n = 3, 4).

The solve: a seed with f < 0 (t = 0, else Halley steps on f' = 0 from there, at most
``SEED_STEPS``; a minimum found positive ends it: status 0, below), then on each side the root
next to the seed, started from the seed's cubic model, every move bounded by ``STEP_MAX`` until a
point outside o is seen, and polished by safeguarded Halley steps until the residual predicted
after a step, the general walks' prediction (``_root_side``), is below ``ROOT_FRAC`` x tol (the step
is applied). A is the root below the seed (w's boundary, counter-clockwise, enters o there), B the
one above. On the bench's disc and ellipse pairs that is about 3.7 evaluations of P per pair,
against about 10 chart and F evaluations (with square roots) of the general walk.

Anything else — no seed found, a region reaching past the opposite point (|t| > ``T_MAX``), a
bracket not closing within ``ROOT_ITERS``, a non-finite value — returns status -1, and the general
path solves the pair. A pair just apart returns status 0 with o's normal at the point where the
search stopped (the least f, or for the quartic the least P = (1 + t²)² f) as a candidate
separating axis; the caller keeps it only if support values separate the pair, else the general
path decides. With four crossings the search returns the two next to the seed, unless an arc of w
outside o shorter than ``STEP_MAX`` lies between (deep overlaps only: half a semi-minor axis and
more).
"""

from __future__ import annotations

import math

from numba import njit

from solver._jit import CACHE, FASTMATH
from solver.shapes import _pow_pos

__all__ = ["SEED_STEPS", "SEED_MIN_STEP", "ROOT_FRAC", "T_MAX", "ROOT_ITERS", "STEP_MAX"]

#: Halley steps on f' = 0 towards a point of w inside o before the general path is asked
SEED_STEPS = 16
#: a seed search whose Halley step on f' = 0 is below this [t units] while f > 0 is at a positive
#: minimum of f: the pair is likely apart, and its axis is offered for the separation test
SEED_MIN_STEP = 1e-5
#: a root's polish stops when the residual f predicted after its step is below this fraction of
#: ``tol`` (the general walks' ``EXIT_PRED_FRAC``); the step is applied
ROOT_FRAC = 1e-3
#: |t| beyond which the region inside o reaches round to the point opposite o (general path)
T_MAX = 1e3
#: Halley, bracket and bisection steps per root
ROOT_ITERS = 60
#: largest move [t units] of a root search before it has seen a point of w outside o (so that it
#: does not step over a short arc outside o to a farther crossing)
STEP_MAX = 0.3

_KIND_QUARTIC = 0
_KIND_POWER = 1


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _phi3(u, n):
    """|u|^n and its first three derivatives in u, from one ``pow`` of |u|."""
    if n == 2.0:
        return u * u, 2.0 * u, 2.0, 0.0
    au = abs(u)
    if au == 0.0:
        return 0.0, 0.0, (0.0 if n > 2.0 else math.inf), 0.0
    p = _pow_pos(au, n - 1.0)
    iu = 1.0 / au  # divides while the pow runs
    d1 = n * p
    d2 = (n - 1.0) * d1 * iu
    d3 = (n - 2.0) * d2 * iu
    if u < 0.0:
        d1 = -d1
        d3 = -d3
    return p * au, d1, d2, d3


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _eval(kind, t, par):
    """(f, f', f'', f''', scale) at t: ``_KIND_QUARTIC`` P(t) with par[0:5] = its coefficients and
    scale (1 + t²)² (P / scale is f); ``_KIND_POWER`` f(t) with par = (ex, ey, n00, n01, n10, n11, ux,
    uy, n1, n2) and scale 1."""
    if kind == _KIND_QUARTIC:
        c0, c1, c2, c3, c4 = par[0], par[1], par[2], par[3], par[4]
        p = (((c4 * t + c3) * t + c2) * t + c1) * t + c0
        d = ((4.0 * c4 * t + 3.0 * c3) * t + 2.0 * c2) * t + c1
        d2 = (12.0 * c4 * t + 6.0 * c3) * t + 2.0 * c2
        w = 1.0 + t * t
        return p, d, d2, 24.0 * c4 * t + 6.0 * c3, w * w
    ex, ey, n00, n01, n10, n11, ux, uy, n1, n2 = par
    tt = t * t
    ic = 1.0 / (1.0 + tt)
    w = 2.0 * ic
    w1 = -t * w * w
    w2 = w * w * (2.0 * tt * w - 1.0)
    qx = ((1.0 - tt) * ux - 2.0 * t * uy) * ic
    qy = ((1.0 - tt) * uy + 2.0 * t * ux) * ic
    nqx = n00 * qx + n01 * qy
    nqy = n10 * qx + n11 * qy
    njx = -n00 * qy + n01 * qx  # N J q
    njy = -n10 * qy + n11 * qx
    a1x = w * njx
    a1y = w * njy
    ww = w * w
    a2x = w1 * njx - ww * nqx
    a2y = w1 * njy - ww * nqy
    k3 = w2 - ww * w
    k3b = -3.0 * w * w1
    a3x = k3 * njx + k3b * nqx
    a3y = k3 * njy + k3b * nqy
    px, px1, px2, px3 = _phi3(ex + nqx, n1)
    py, py1, py2, py3 = _phi3(ey + nqy, n2)
    f = px + py - 1.0
    d = px1 * a1x + py1 * a1y
    d2 = px2 * a1x * a1x + px1 * a2x + py2 * a1y * a1y + py1 * a2y
    d3 = (px3 * a1x * a1x * a1x + 3.0 * px2 * a1x * a2x + px1 * a3x
          + py3 * a1y * a1y * a1y + 3.0 * py2 * a1y * a2y + py1 * a3y)
    return f, d, d2, d3, 1.0


@njit(cache=CACHE, fastmath=FASTMATH)
def _root_side(kind, par, s, dirn, guess, ftol):
    """The root of f nearest the seed s (f(s) < 0) on the side ``dirn`` (+1 / -1), from ``guess``
    (a point on that side, e.g. the seed's cubic model's root). Returns (t, ok).

    Until a point outside o (f >= 0) is seen, every move away from the seed is at most ``STEP_MAX``:
    Halley's step where f grows outwards, else the distance from the seed doubled. Then Halley steps
    are kept inside the bracket (lo, hi), else bisection. Stops when the residual predicted after a
    Halley step is below ``ftol`` (times the quartic's scale): |f| a², a = f f'' / (2 f'²), the
    quadratic model's remainder at the step, plus |f'''| |step|³ / 6, as the general walks'
    ``_exit_root`` predicts it; the step is applied. An outside arc of w shorter than ``STEP_MAX``
    can still be stepped over (as the general walks' steps can)."""
    lo = s  # f(lo) < 0
    x = guess
    hi = math.nan  # f(hi) >= 0, once found
    for _ in range(ROOT_ITERS):
        if not (abs(x) <= T_MAX):
            return x, False
        f, df, d2, d3, sc = _eval(kind, x, par)
        if f == 0.0:
            return x, True
        if f < 0.0:
            lo = x
            if math.isnan(hi) and not (df * dirn > 0.0):
                x += dirn * min(abs(x - s), STEP_MAX)  # inside o, f not growing outwards: march on
                continue
        elif f > 0.0:
            hi = x
        else:
            return x, False  # NaN
        den = 2.0 * df * df - f * d2
        st = 2.0 * f * df / den if den > 0.0 else f / df
        if abs(st) <= 4e-16 * (1.0 + abs(x)):
            # a step at rounding: as close as double precision gets, if this is a root at all
            return x, (not math.isnan(hi)) or abs(f) <= ftol * sc
        xn = x - st
        if math.isnan(hi):
            if abs(xn - x) > STEP_MAX:  # no point outside o seen yet: a bounded step
                xn = x + dirn * STEP_MAX
            if not ((xn - lo) * dirn > 0.0):
                x += dirn * min(abs(x - s), STEP_MAX)
                continue
        elif not ((xn - lo) * dirn > 0.0 and (hi - xn) * dirn > 0.0):
            x = 0.5 * (lo + hi)  # bisection: no error prediction from it
            continue
        a = f * d2 / (2.0 * df * df)
        ast = abs(st)
        if abs(f) * a * a + abs(d3) * ast * ast * ast / 6.0 <= ftol * sc:
            return xn, True
        x = xn
    return x, False


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _cubic_fix(h, f, df, d2, d3):
    """One Newton step on the cubic model f + df h + d2 h²/2 + d3 h³/6 from its quadratic part's
    root h, kept if it moves h by at most half and stays on its side."""
    m = f + h * (df + h * (0.5 * d2 + h * d3 / 6.0))
    dm = df + h * (d2 + 0.5 * h * d3)
    if dm == 0.0:
        return h
    hn = h - m / dm
    if hn * h > 0.0 and abs(hn - h) <= 0.5 * abs(h):
        return hn
    return h


@njit(cache=CACHE, fastmath=FASTMATH)
def _crossing_params(kind, par, ftol):
    """(status, t_A, t_B): 1 the crossings' parameters; 0 no seed, w's boundary at a positive
    minimum of f at t_A (the pair is likely apart); -1 not decided. The seed, then the root on
    each side of it."""
    s = 0.0
    f, df, d2, d3, _ = _eval(kind, s, par)
    k = 0
    while not (f < 0.0):
        if not (d2 > 0.0):
            return -1, 0.0, 0.0
        den = 2.0 * d2 * d2 - df * d3
        st = df / d2
        if den > 0.0:
            st = 2.0 * df * d2 / den  # Halley's step on f' = 0
        if f > 0.0 and abs(st) <= SEED_MIN_STEP:
            return 0, s, 0.0
        if k == SEED_STEPS:
            return -1, 0.0, 0.0
        s -= st
        if not (abs(s) <= T_MAX):
            return -1, 0.0, 0.0
        f, df, d2, d3, _ = _eval(kind, s, par)
        k += 1
    # first guesses from the quadratic model f + df h + d2 h² / 2 at the seed, then its cubic one
    ga = s - 0.25
    gb = s + 0.25
    if d2 > 0.0:
        r = math.sqrt(df * df - 2.0 * d2 * f)  # f < 0: real, r > |df|
        gb = s + (-df + r) / d2 if df <= 0.0 else s - 2.0 * f / (df + r)
        ga = s - (df + r) / d2 if df >= 0.0 else s - 2.0 * f / (df - r)
    elif df > 0.0:
        gb = s - f / df
    elif df < 0.0:
        ga = s - f / df
    ga = s + max(_cubic_fix(ga - s, f, df, d2, d3), -STEP_MAX)
    gb = s + min(_cubic_fix(gb - s, f, df, d2, d3), STEP_MAX)
    ta, oka = _root_side(kind, par, s, -1.0, ga, ftol)
    if not oka:
        return -1, 0.0, 0.0
    tb, okb = _root_side(kind, par, s, 1.0, gb, ftol)
    return (1 if okb else -1), ta, tb


@njit(cache=CACHE, fastmath=FASTMATH)
def _ellipse_crossings(xw, yw, cw, sw, Aw, Bw, xo, yo, co, so, Ao, Bo, n1o, n2o, tol):
    """Crossings A, B [m] (world) of the disc or ellipse w (centre, cos/sin of its angle, semi-axes
    [m]) with particle o (its exponents n1o, n2o), w's boundary counter-clockwise entering o at A;
    ``tol`` the residual tolerance of ``_pp_contact``. Returns (status, ax, ay, bx, by): status 1
    the crossings; 0 no point of w inside o found, and (ax, ay) a unit world axis from w towards o
    that likely separates them (o's normal where the seed search stopped at a minimum of f, or of
    P for the quartic: the caller tests it by support values); -1 not decided here (the caller
    solves the pair by the general path)."""
    dx = xo - xw
    dy = yo - yw
    # e: w's centre in o's scaled frame
    ex = -(co * dx + so * dy) / Ao
    ey = -(-so * dx + co * dy) / Bo
    # N = diag(1/Ao, 1/Bo) R(theta_w - theta_o) diag(Aw, Bw)
    cr = cw * co + sw * so
    sr = sw * co - cw * so
    n00 = cr * Aw / Ao
    n01 = -sr * Bw / Ao
    n10 = sr * Aw / Bo
    n11 = cr * Bw / Bo
    # u: o's centre seen from w's centre in w's scaled frame (a ray from the centre stays a ray)
    lx = (cw * dx + sw * dy) / Aw
    ly = (-sw * dx + cw * dy) / Bw
    L = math.sqrt(lx * lx + ly * ly)
    if not (L > 0.0):
        return -1, 0.0, 0.0, 0.0, 0.0
    ux = lx / L
    uy = ly / L
    if n1o == 2.0 and n2o == 2.0:
        au = n00 * ux + n01 * uy
        av = n10 * ux + n11 * uy
        p1x = 2.0 * (-n00 * uy + n01 * ux)
        p1y = 2.0 * (-n10 * uy + n11 * ux)
        p0x = ex + au
        p0y = ey + av
        p2x = ex - au
        p2y = ey - av
        par = (p0x * p0x + p0y * p0y - 1.0,
               2.0 * (p0x * p1x + p0y * p1y),
               p1x * p1x + p1y * p1y + 2.0 * (p0x * p2x + p0y * p2y) - 2.0,
               2.0 * (p1x * p2x + p1y * p2y),
               p2x * p2x + p2y * p2y - 1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        st, ta, tb = _crossing_params(_KIND_QUARTIC, par, ROOT_FRAC * tol)
    else:
        par = (ex, ey, n00, n01, n10, n11, ux, uy, n1o, n2o)
        st, ta, tb = _crossing_params(_KIND_POWER, par, ROOT_FRAC * tol)
    if st < 0:
        return -1, 0.0, 0.0, 0.0, 0.0
    if st == 0:
        # o's outward normal at w's point q(ta): grad F_o in o's scaled frame, to o's frame, to the world
        ia = 1.0 / (1.0 + ta * ta)
        qx = ((1.0 - ta * ta) * ux - 2.0 * ta * uy) * ia
        qy = ((1.0 - ta * ta) * uy + 2.0 * ta * ux) * ia
        gx = _phi3(ex + n00 * qx + n01 * qy, n1o)[1] / Ao
        gy = _phi3(ey + n10 * qx + n11 * qy, n2o)[1] / Bo
        wx = co * gx - so * gy
        wy = so * gx + co * gy
        g = math.sqrt(wx * wx + wy * wy)
        if not (g > 0.0):
            return -1, 0.0, 0.0, 0.0, 0.0
        return 0, -wx / g, -wy / g, 0.0, 0.0
    # back to the world: q(t) on w's unit circle, then w's semi-axes and pose
    ia = 1.0 / (1.0 + ta * ta)
    qax = ((1.0 - ta * ta) * ux - 2.0 * ta * uy) * ia
    qay = ((1.0 - ta * ta) * uy + 2.0 * ta * ux) * ia
    ib = 1.0 / (1.0 + tb * tb)
    qbx = ((1.0 - tb * tb) * ux - 2.0 * tb * uy) * ib
    qby = ((1.0 - tb * tb) * uy + 2.0 * tb * ux) * ib
    ax = xw + cw * Aw * qax - sw * Bw * qay
    ay = yw + sw * Aw * qax + cw * Bw * qay
    bx = xw + cw * Aw * qbx - sw * Bw * qby
    by = yw + sw * Aw * qbx + cw * Bw * qby
    return 1, ax, ay, bx, by
