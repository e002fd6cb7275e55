"""The crossings of two ellipses (or an ellipse and a disc) as the roots of one quartic.

The cold ``intersection`` solve of a pair whose exponents are all 2 (discs, ellipses: the soybean
and wheat presets) finds the crossing points A, B here instead of by the general chart walk
(`solver.contact._intersection_cold` calls it; C, D and the overlap then follow as for any pair,
in closed form for n = 2).

Walk particle w's boundary in its own scaled frame, where it is the unit circle, by the rational
parameter t = tan((theta - theta_u) / 2), theta_u the direction of the other particle's centre:

    q(t) = ((1 - t²) u + 2 t v) / (1 + t²),     v = u turned by +90°,

so that t = 0 is w's boundary point on the centre line towards o, t -> ±inf the point opposite,
and t increasing runs w's boundary counter-clockwise. o's implicit function on that point is
F_o = |e + N q|² - 1 (e: w's centre in o's scaled frame, N = diag(1/A_o, 1/B_o) R_o^T R_w
diag(A_w, B_w)), and (1 + t²)² F_o is the quartic

    P(t) = |p0 + p1 t + p2 t²|² - (1 + t²)²,     p0 = e + N u, p1 = 2 N v, p2 = e - N u,

with no square root, power or trigonometric function in it; each evaluation with P' and P'' is a
few fused Horner steps. P < 0 where w's boundary is inside o.

The solve: a seed with P < 0 (t = 0, else Halley steps on P' = 0 from there, at most
``SEED_STEPS``), then on each side the nearest root, started from the seed's cubic model and
polished by safeguarded Halley steps until the residual F_o predicted after a step is below
``ROOT_FRAC`` x tol (the step is applied), as the general walks stop. A is the root below the seed
(w's boundary, counter-clockwise, enters o there), B the one above. About 3.7 evaluations of P
per pair on the bench's disc and ellipse pairs, against about 10 chart and F evaluations (with
square roots) of the general walk.

Anything else — no seed found (the pair may be apart: the general path then finds the separating
axis the warm start caches), a region reaching past the opposite point (|t| > ``T_MAX``), a
bracket not closing — returns ``ok = False``, and the general path solves the pair. Four crossings
(two elongated ellipses crossing like a plus) give the two around the seed, as the general path
does.
"""

from __future__ import annotations

import math

from numba import njit

from solver._jit import CACHE, FASTMATH

__all__ = ["SEED_STEPS", "ROOT_FRAC", "T_MAX"]

#: Halley steps on P' = 0 towards a point of w inside o before the general path is asked
SEED_STEPS = 8
#: a root's polish stops when the residual F_o predicted after its step is below this fraction of
#: ``tol`` (the general walks' ``EXIT_PRED_FRAC``); the step is applied
ROOT_FRAC = 1e-3
#: |t| beyond which the region inside o reaches round to the point opposite o (general path)
T_MAX = 1e3
#: Newton steps per root, bracket steps included
ROOT_ITERS = 60


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _quartic(t, c0, c1, c2, c3, c4):
    """P(t), P'(t), P''(t) of c0 + c1 t + c2 t² + c3 t³ + c4 t⁴."""
    p = (((c4 * t + c3) * t + c2) * t + c1) * t + c0
    d = ((4.0 * c4 * t + 3.0 * c3) * t + 2.0 * c2) * t + c1
    d2 = (12.0 * c4 * t + 6.0 * c3) * t + 2.0 * c2
    return p, d, d2


@njit(cache=CACHE, fastmath=FASTMATH)
def _root_side(s, dirn, guess, c0, c1, c2, c3, c4, ftol):
    """The root of P nearest the seed s (P(s) < 0) on the side ``dirn`` (+1 / -1), from ``guess``
    (a point on that side, e.g. the quadratic model's root). Returns (t, ok).

    Halley steps, kept inside the bracket (lo, hi) once P >= 0 has been seen (else bisection); from a
    point still inside o where P does not grow outwards, the distance from the seed doubles instead.
    Stops when the error predicted after the step, (P'' step / 2 P')^2 |step| (Halley's error term
    without the P''' part), times |P'| / (1 + t²)², the residual F_o it leaves, is below ``ftol``;
    the step is applied."""
    lo = s  # P(lo) < 0
    x = guess
    hi = math.nan  # P(hi) >= 0, once found
    for _ in range(ROOT_ITERS):
        if abs(x) > T_MAX:
            return x, False
        f, df, d2 = _quartic(x, c0, c1, c2, c3, c4)
        if f == 0.0:
            return x, True
        if f < 0.0:
            lo = x
            if math.isnan(hi) and not (df * dirn > 0.0):
                x = s + 2.0 * (x - s)  # inside o and P not growing outwards: march on
                continue
        else:
            hi = x
        den = 2.0 * df * df - f * d2
        st = 2.0 * f * df / den if den > 0.0 else f / df
        if abs(st) <= 4e-16 * (1.0 + abs(x)):
            return x, True  # a step at rounding: as close as double precision gets
        xn = x - st
        if not ((xn - lo) * dirn > 0.0 and (math.isnan(hi) or (hi - xn) * dirn > 0.0)):
            if math.isnan(hi):
                x = s + 2.0 * (x - s)
            else:
                x = 0.5 * (lo + hi)  # bisection: no error prediction from it
            continue
        q = d2 * st
        w = 1.0 + xn * xn
        if q * q * abs(st) <= 4.0 * ftol * w * w * abs(df):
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
def _ellipse_crossings(xw, yw, cw, sw, Aw, Bw, xo, yo, co, so, Ao, Bo, tol):
    """Crossings A, B [m] (world) of ellipse w (centre, cos/sin of its angle, semi-axes [m]) with
    ellipse o, w's boundary counter-clockwise entering o at A; ``tol`` the residual tolerance of
    ``_pp_contact``. Returns (ok, ax, ay, bx, by); ok False: not decided here (the caller solves
    the pair by the general path)."""
    ftol = ROOT_FRAC * tol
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
        return False, 0.0, 0.0, 0.0, 0.0
    ux = lx / L
    uy = ly / L
    au = n00 * ux + n01 * uy
    av = n10 * ux + n11 * uy
    p1x = 2.0 * (-n00 * uy + n01 * ux)
    p1y = 2.0 * (-n10 * uy + n11 * ux)
    p0x = ex + au
    p0y = ey + av
    p2x = ex - au
    p2y = ey - av
    c0 = p0x * p0x + p0y * p0y - 1.0
    c1 = 2.0 * (p0x * p1x + p0y * p1y)
    c2 = p1x * p1x + p1y * p1y + 2.0 * (p0x * p2x + p0y * p2y) - 2.0
    c3 = 2.0 * (p1x * p2x + p1y * p2y)
    c4 = p2x * p2x + p2y * p2y - 1.0
    # the seed: P(s) < 0
    s = 0.0
    f, df, d2 = c0, c1, 2.0 * c2
    k = 0
    while f >= 0.0:
        if k == SEED_STEPS or not (d2 > 0.0):
            return False, 0.0, 0.0, 0.0, 0.0
        d3 = 24.0 * c4 * s + 6.0 * c3
        den = 2.0 * d2 * d2 - df * d3
        st = df / d2
        if den > 0.0:
            st = 2.0 * df * d2 / den  # Halley's step on P' = 0 (P''' is known)
        s -= st
        if abs(s) > T_MAX:
            return False, 0.0, 0.0, 0.0, 0.0
        f, df, d2 = _quartic(s, c0, c1, c2, c3, c4)
        k += 1
    # first guesses from the quadratic model f + df h + d2 h² / 2 at the seed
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
    d3 = 24.0 * c4 * s + 6.0 * c3
    ga = s + _cubic_fix(ga - s, f, df, d2, d3)
    gb = s + _cubic_fix(gb - s, f, df, d2, d3)
    ta, oka = _root_side(s, -1.0, ga, c0, c1, c2, c3, c4, ftol)
    if not oka:
        return False, 0.0, 0.0, 0.0, 0.0
    tb, okb = _root_side(s, 1.0, gb, c0, c1, c2, c3, c4, ftol)
    if not okb:
        return False, 0.0, 0.0, 0.0, 0.0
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
    return True, ax, ay, bx, by
