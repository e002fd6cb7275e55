"""Superellipse geometry: mass properties, support function, exact rotated AABB, bounding radius.

A shape is a row ``(A, B, n1, n2)`` of a ``(N, 4) float64`` array: semi-axes ``A, B`` [m] along the
particle's local x and y axes and exponents ``n1, n2 > 1`` (``n1 != n2`` allowed), with boundary

.. math::  F(x, y) = |x/A|^{n_1} + |y/B|^{n_2} - 1 = 0

in local coordinates; ``F < 0`` inside.  A pose is ``(x [m], y [m], theta [rad])``; world = c + R(theta)·local.

Terms used here and in ``solver.contact`` / ``solver.walls``:

- *support function* ``h(d) = max_{p in shape} d·p`` for a unit direction ``d`` (centre at the origin) and the
  *support point* ``p(d)`` that attains it. For ``n1 == n2 = n`` both are closed form (``q = n/(n-1)``):
  ``h = (|A d_x|^q + |B d_y|^q)^{1/q}``, ``p = (A sgn d_x (|A d_x|/h)^{q-1}, B sgn d_y (|B d_y|/h)^{q-1})``.
  For ``n1 != n2`` the Lagrange condition reduces to one convex increasing equation in ``s = ln mu``
  (research/superellipse-dem.md §5), solved by a bracketed Halley iteration on table-driven
  ``exp``/``log`` (``solver.fastpow``).
- *exact AABB* half-widths ``hx = h(R^T e_x)``, ``hy = h(R^T e_y)`` of the rotated shape (the paper's
  bounding rectangle, axis-aligned as DESIGN.md §3 asks).
- *bounding radius*: ``max |p|`` over the boundary (exact, not a safe over-estimate).
- *parametric form*: ``x = A sgn(cos t)|cos t|^{2/n1}``, ``y = B sgn(sin t)|sin t|^{2/n2}``.

Mass properties (Dirichlet integrals, research brief §5; *not* SudoDEM2D's form, which is 4x too large):

.. math::
    \\text{area} = 4AB\\,\\Gamma(1+1/n_1)\\Gamma(1+1/n_2)/\\Gamma(1+1/n_1+1/n_2)

    \\int\\!\\!\\int x^2 dA = 4A^3B\\,\\Gamma(3/n_1)\\Gamma(1/n_2)/(n_1 n_2 \\Gamma(1+3/n_1+1/n_2))

and symmetrically for ``y``; the polar moment ``J = ∫∫(x²+y²) dA`` [m⁴], so ``I = rho·t·J``.

Public (numpy level, vectorised over ``(N, 4)`` shapes): :func:`area`, :func:`second_moments`,
:func:`polar_moment`, :func:`aabb_half`, :func:`support_point`, :func:`support_function`,
:func:`bounding_radius`, :func:`implicit`, :func:`boundary_point`, :func:`check_shapes`.

Kernels (``@njit``; scalar in, scalar tuple out, no allocation) for ``engine``, ``contact``, ``walls``:

- ``_powabs(u, n) -> |u|^n`` (``n == 2`` avoids ``pow``; so does any n with 4n integer, via ``_pow_pos``)
- ``_pow_pos(a, e) -> a^e`` for ``a >= 0``: repeated squaring and square roots when ``4e`` is an integer
  ``<= POW_FAST_MAX`` (integer and half-integer n, and the exponents n - 1, 1/n, n/(n-1) that derive from
  them where they are quarter-integers), else ``solver.fastpow._fast_pow`` (table-driven, short
  latency, a few ulp). Used by every kernel below.
- ``_F_local(lx, ly, A, B, n1, n2) -> F``; ``_F(x, y, xc, yc, th, A, B, n1, n2) -> F`` (world point)
- ``_inside(x, y, xc, yc, th, A, B, n1, n2) -> bool`` (``F < 0``)
- ``_grad_local(lx, ly, A, B, n1, n2) -> (F, Fx, Fy)`` (local gradient); ``_grad_local_inv`` takes 1/A, 1/B
- ``_to_local(x, y, xc, yc, c, s) -> (lx, ly)`` with ``c, s = cos th, sin th``
- ``_support_local(A, B, n1, n2, dx, dy) -> (px, py, h)`` for a local unit direction
- ``_support(xc, yc, th, A, B, n1, n2, dx, dy) -> (px, py, h)``: world support point and ``h`` about the centre
- ``_aabb_half(th, A, B, n1, n2) -> (hx, hy)``; ``_aabb_half_cs(c, s, A, B, n1, n2)`` from cos/sin
- ``_bounding_radius(A, B, n1, n2) -> r``
- ``_boundary_local(t, A, B, n1, n2) -> (lx, ly)`` parametric point
- ``_area(A, B, n1, n2)``, ``_polar_moment(A, B, n1, n2)``
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from solver._jit import CACHE, FASTMATH
from solver.fastpow import _fast_exp, _fast_log, _fast_pow

__all__ = [
    "area",
    "second_moments",
    "polar_moment",
    "aabb_half",
    "support_point",
    "support_function",
    "bounding_radius",
    "implicit",
    "boundary_point",
    "check_shapes",
    "SUPPORT_MAX_ITER",
    "SUPPORT_TOL",
    "SUPPORT_HALLEY_STEP",
    "POW_FAST_MAX",
]

#: Iterations allowed for the n1 != n2 support point (bracketed Halley; ~3-4 suffice for n <= 25).
SUPPORT_MAX_ITER = 60
#: Tolerance on a Newton step in t = ln(mu a) of the n1 != n2 support solve (relative error in p).
SUPPORT_TOL = 1e-14
#: A Halley step in t at most this ends the n1 != n2 support solve (remaining error ~step³ << 1e-16).
SUPPORT_HALLEY_STEP = 1e-6
_LN2 = math.log(2.0)
#: Samples of the quarter boundary scanned before the golden-section refinement of the bounding radius.
_RADIUS_SCAN = 128
#: Largest 4·exponent taken by the multiplication fast path of ``_pow_pos`` (exponents up to 16).
POW_FAST_MAX = 64.0
_ONE_THIRD = 1.0 / 3.0
_TWO_THIRDS = 2.0 / 3.0
_FOUR_THIRDS = 4.0 / 3.0


# ----------------------------------------------------------------------------------------------- kernels
@njit(cache=CACHE, fastmath=FASTMATH)
def _ipow(a, k):
    """a^k for an integer k >= 0 by repeated squaring (<= 2 log2(k) multiplications, no ``pow``)."""
    r = 1.0
    while k > 0:
        if k & 1:
            r *= a
        a *= a
        k >>= 1
    return r


@njit(cache=CACHE, fastmath=FASTMATH)
def _pow_quarter(a, k):
    """a^(k/4) for an integer k >= 0: a^(k // 4) by squaring times sqrt(a) and/or sqrt(sqrt(a))."""
    r = _ipow(a, k >> 2)
    j = k & 3
    if j != 0:
        sq = math.sqrt(a)
        if j == 2:
            r *= sq
        else:
            q = math.sqrt(sq)
            r *= q if j == 1 else sq * q
    return r


@njit(cache=CACHE, fastmath=FASTMATH)
def _pow_pos(a, e):
    """a^e for a >= 0 and a real exponent e, without ``pow`` when 4e is an integer in [0, POW_FAST_MAX].

    e = k + j/4 (integer n: n, n - 1; half-integers; the 1/2, 1/4, 3/4 roots of n = 2, 4): a^k by
    squaring times sqrt(a) and/or sqrt(sqrt(a)); e = 1/3, 2/3 (the roots of n = 3) and 4/3 (the
    support exponent q of n = 4): ``cbrt``.
    Agrees with ``a ** e`` to a few ulp (tests/test_fastpaths.py). Any other exponent:
    ``solver.fastpow._fast_pow`` (a few ulp, about half the latency of libm's ``pow``; it falls back
    to ``pow`` itself for a = 0, subnormal or non-finite a, |e| > 64; tests/test_fastpow.py).
    """
    if e == 2.0:  # the common n - 1 of n = 3 (and n of discs), without the quarter dispatch
        return a * a
    if e == 1.0:
        return a
    if e == 3.0:
        return a * a * a
    if e == _ONE_THIRD:  # the chart's 1/n of n = 3 (maize): a cube root, several times cheaper than pow
        return np.cbrt(a)
    if e == _TWO_THIRDS:  # 1/q of the n = 3 support function (q = 3/2)
        c = np.cbrt(a)
        return c * c
    if e == _FOUR_THIRDS:  # q of the n = 4 support function (maize and wheat seeds' blocks)
        return a * np.cbrt(a)
    t = 4.0 * e
    if 0.0 <= t <= POW_FAST_MAX:
        k = int(t)
        if k == t:
            return _pow_quarter(a, k)
    return _fast_pow(a, e)


@njit(cache=CACHE, fastmath=FASTMATH)
def _powabs(u, n):
    """|u|^n; exact square for n == 2, repeated multiplication for 4n integer (``_pow_pos``)."""
    if n == 2.0:
        return u * u
    au = abs(u)
    if au == 0.0:
        return 0.0
    return _pow_pos(au, n)


@njit(cache=CACHE, fastmath=FASTMATH)
def _to_local(x, y, xc, yc, c, s):
    """World point -> local frame of a particle at (xc, yc) with cos/sin of its angle (c, s)."""
    dx = x - xc
    dy = y - yc
    return c * dx + s * dy, -s * dx + c * dy


@njit(cache=CACHE, fastmath=FASTMATH)
def _F_local(lx, ly, A, B, n1, n2):
    """Implicit function F = |x/A|^n1 + |y/B|^n2 - 1 at a local point (negative inside)."""
    return _powabs(lx / A, n1) + _powabs(ly / B, n2) - 1.0


@njit(cache=CACHE, fastmath=FASTMATH)
def _F(x, y, xc, yc, th, A, B, n1, n2):
    """Implicit function of a posed particle at a world point [m]."""
    lx, ly = _to_local(x, y, xc, yc, math.cos(th), math.sin(th))
    return _F_local(lx, ly, A, B, n1, n2)


@njit(cache=CACHE, fastmath=FASTMATH)
def _inside(x, y, xc, yc, th, A, B, n1, n2):
    """True where the world point is strictly inside the posed particle."""
    return _F(x, y, xc, yc, th, A, B, n1, n2) < 0.0


@njit(cache=CACHE, fastmath=FASTMATH)
def _grad_local(lx, ly, A, B, n1, n2):
    """(F, dF/dx, dF/dy) at a local point."""
    return _grad_local_inv(lx, ly, 1.0 / A, 1.0 / B, n1, n2)


@njit(cache=CACHE, fastmath=FASTMATH)
def _powabs_d2(u, n):
    """|u|^n and its first and second derivatives in u, from one ``pow`` (``_pow_pos``): the
    second is n (n - 1) |u|^(n-1) / |u|, 0 at u = 0 for n > 2, 2 for n = 2, infinite for n < 2."""
    if n == 2.0:
        return u * u, 2.0 * u, 2.0
    au = abs(u)
    if au == 0.0:
        return 0.0, 0.0, (0.0 if n > 2.0 else math.inf)
    p = _pow_pos(au, n - 1.0)
    # 1 / |u| divides while the pow runs
    return p * au, (n * p if u > 0.0 else -n * p), (n * (n - 1.0) * (1.0 / au)) * p


@njit(cache=CACHE, fastmath=FASTMATH)
def _dir_derivs_inv(lx, ly, dx, dy, iA, iB, n1, n2):
    """F at a local point and its first and second derivatives along the local direction (dx, dy):
    (F, dF/ds, d2F/ds2), from the same one ``pow`` per term as ``_grad_local_inv``
    (``_powabs_d2``). For Halley's method along a ray."""
    du = dx * iA
    dv = dy * iB
    fu, g1, h1 = _powabs_d2(lx * iA, n1)
    fv, g2, h2 = _powabs_d2(ly * iB, n2)
    return fu + fv - 1.0, g1 * du + g2 * dv, h1 * du * du + h2 * dv * dv


@njit(cache=CACHE, fastmath=FASTMATH)
def _grad_local_inv(lx, ly, iA, iB, n1, n2):
    """``_grad_local`` from the reciprocal semi-axes iA = 1/A, iB = 1/B [1/m] (hot loops keep them)."""
    u = lx * iA
    v = ly * iB
    if n1 == 2.0:
        fu = u * u
        gx = 2.0 * u * iA
    else:
        au = abs(u)
        if au == 0.0:
            fu = 0.0
            gx = 0.0
        else:
            p = _pow_pos(au, n1 - 1.0)
            fu = p * au
            gx = n1 * p * iA * (1.0 if u > 0.0 else -1.0)
    if n2 == 2.0:
        fv = v * v
        gy = 2.0 * v * iB
    else:
        av = abs(v)
        if av == 0.0:
            fv = 0.0
            gy = 0.0
        else:
            p = _pow_pos(av, n2 - 1.0)
            fv = p * av
            gy = n2 * p * iB * (1.0 if v > 0.0 else -1.0)
    return fu + fv - 1.0, gx, gy


@njit(cache=CACHE, fastmath=FASTMATH)
def _boundary_local(t, A, B, n1, n2):
    """Parametric boundary point x = A sgn(cos t)|cos t|^(2/n1), y = B sgn(sin t)|sin t|^(2/n2)."""
    c = math.cos(t)
    s = math.sin(t)
    if n1 == 2.0:
        x = A * c
    elif c == 0.0:
        x = 0.0
    else:
        x = A * math.copysign(_pow_pos(abs(c), 2.0 / n1), c)
    if n2 == 2.0:
        y = B * s
    elif s == 0.0:
        y = 0.0
    else:
        y = B * math.copysign(_pow_pos(abs(s), 2.0 / n2), s)
    return x, y


@njit(cache=CACHE, fastmath=FASTMATH)
def _support_dual(A, B, n, ax, by, dx, dy):
    """Closed-form support point and value for n1 == n2 = n != 2, ax = |A dx| > 0, by = |B dy| > 0,
    and the point's two boundary terms |x/A|^n, |y/B|^n (free: 1/S and T/S below).

    Scaled by the larger term so the powers cannot overflow/underflow for large q = n/(n-1): with
    m = max(ax, by), T = (min/m)^q, S = 1 + T, h = m S^(1/q); and (ax/h)^(q-1) = (ax/m)^q h / (S ax)
    (same for by), so the point needs no further pow: two in all (T and S^(1/q)), none for
    quarter-integer q. (A separate kernel keeps ``_support_local`` small enough to inline.)
    Returns (px, py, h, wx, wy).
    """
    q = n / (n - 1.0)
    if ax >= by:
        T = _pow_pos(by / ax, q)
        S = 1.0 + T
        h = ax * _pow_pos(S, 1.0 / q)
        r = h / S
        px = A * math.copysign(r / ax, dx)
        py = B * math.copysign(T * r / by, dy)
        wx = 1.0 / S
        wy = T * wx
    else:
        T = _pow_pos(ax / by, q)
        S = 1.0 + T
        h = by * _pow_pos(S, 1.0 / q)
        r = h / S
        px = A * math.copysign(T * r / ax, dx)
        py = B * math.copysign(r / by, dy)
        wy = 1.0 / S
        wx = T * wy
    return px, py, px * dx + py * dy, wx, wy


@njit(cache=CACHE, fastmath=FASTMATH)
def _support_local(A, B, n1, n2, dx, dy):
    """Support point (px, py) [m] and value h [m] of the centred shape for a local unit direction.

    n1 == n2: closed form (dual norm). n1 != n2: ``_support_mixed``.
    """
    px, py, h, _, _ = _support_local_w(A, B, n1, n2, dx, dy)
    return px, py, h


@njit(cache=CACHE, fastmath=FASTMATH)
def _support_local_w(A, B, n1, n2, dx, dy):
    """``_support_local`` plus the support point's boundary terms wx = |px/A|^n1, wy = |py/B|^n2
    (wx + wy = 1 to rounding), from what the support solve computes anyway (no further ``pow``):
    (px, py, h, wx, wy). The seed of the cold ``intersection`` solve takes the chart derivatives
    there from them (``solver.contact._seed_derivs``)."""
    ax = abs(A * dx)
    by = abs(B * dy)
    if ax == 0.0:
        py = B if dy >= 0.0 else -B
        return 0.0, py, by, 0.0, 1.0
    if by == 0.0:
        px = A if dx >= 0.0 else -A
        return px, 0.0, ax, 1.0, 0.0
    if n1 == n2:
        n = n1
        if n == 2.0:
            h = math.sqrt(ax * ax + by * by)
            ux = ax / h
            uy = by / h
            return A * A * dx / h, B * B * dy / h, h, ux * ux, uy * uy
        return _support_dual(A, B, n, ax, by, dx, dy)
    return _support_mixed(A, B, n1, n2, ax, by, dx, dy)


@njit(cache=CACHE, fastmath=FASTMATH)
def _support_mixed(A, B, n1, n2, ax, by, dx, dy):
    """Support point and value for n1 != n2, ax = |A dx| > 0, by = |B dy| > 0, and the point's
    boundary terms (px, py, h, wx, wy) (``_support_local_w``).

    With a = ax/n1, b = by/n2, p_i = n_i/(n_i - 1) and t = ln(mu a) (mu the Lagrange factor),
    |x/A| = exp(t/(n1 - 1)), |y/B| = exp((t + dl)/(n2 - 1)), dl = ln(b/a) (one ``log`` of the ratio,
    so neither point coordinate suffers a cancellation), and t is the root of the convex increasing
    g(t) = e1 + e2 - 1, e1 = exp(p1 t), e2 = exp(p2 (t + dl)). The root lies in [t_lo, t_hi],
    t_hi = min(0, -dl) (one term is 1, g >= 0), t_lo = min(-ln2/p1, -dl - ln2/p2) (both terms <= 1/2).
    Halley's method from t_hi (g' and g'' come with g, no further ``exp``; one division:
    2 g g' / (2 g'² - g g''); Newton's g/g' where Halley's denominator is below g'²), kept in the
    bracket (a step leaving it is replaced by Newton's, else by bisection), until a Halley step
    <= ``SUPPORT_HALLEY_STEP`` (remaining error ~step³ < 1e-17) or any step <= ``SUPPORT_TOL``
    (~3 iterations for n in [1.3, 25]). ``exp`` and ``log`` are ``solver.fastpow._fast_exp`` /
    ``_fast_log`` (an ulp or two, shorter latency than libm's).
    """
    ratio = (by * n1) / (ax * n2)
    if 1e-300 < ratio < 1e300:
        dl = _fast_log(ratio)
    else:  # a direction within ~1e-300 of an axis: the ratio over- or underflows
        dl = math.log(by / n2) - math.log(ax / n1)
    p1 = n1 / (n1 - 1.0)
    p2 = n2 / (n2 - 1.0)
    hi = min(0.0, -dl)
    lo = min(-_LN2 / p1, -dl - _LN2 / p2)
    t = hi
    for _ in range(SUPPORT_MAX_ITER):
        e1 = _fast_exp(p1 * t)
        e2 = _fast_exp(p2 * (t + dl))
        g = e1 + e2 - 1.0
        g1 = p1 * e1 + p2 * e2
        g2 = p1 * p1 * e1 + p2 * p2 * e2
        if g > 0.0:
            hi = t
        elif g < 0.0:
            lo = t
        else:
            break
        gg = g1 * g1
        den = 2.0 * gg - g * g2
        cubic = den > gg
        st = (2.0 * g * g1) / den if cubic else g / g1
        tn = t - st
        if not (lo <= tn <= hi):
            tn = t - g / g1
            cubic = False
            if not (lo <= tn <= hi):
                tn = 0.5 * (lo + hi)
        st = t - tn
        t = tn
        if abs(st) <= (SUPPORT_HALLEY_STEP if cubic else SUPPORT_TOL):
            break
    ex = _fast_exp(t / (n1 - 1.0))
    ey = _fast_exp((t + dl) / (n2 - 1.0))
    px = A * math.copysign(ex, dx)
    py = B * math.copysign(ey, dy)
    # |x/A|^n1 = |x/A| |x/A|^(n1 - 1) = ex e^t, |y/B|^n2 = ey e^(t + dl)
    et = _fast_exp(t)
    return px, py, px * dx + py * dy, ex * et, ey * _fast_exp(t + dl)


@njit(cache=CACHE, fastmath=FASTMATH)
def _support(xc, yc, th, A, B, n1, n2, dx, dy):
    """World support point (px, py) [m] of a posed particle along unit world direction (dx, dy),
    and h = (p - c)·d [m], the support value about the centre."""
    c = math.cos(th)
    s = math.sin(th)
    lx, ly, h = _support_local(A, B, n1, n2, c * dx + s * dy, -s * dx + c * dy)
    return xc + c * lx - s * ly, yc + s * lx + c * ly, h


@njit(cache=CACHE, fastmath=FASTMATH)
def _aabb_half(th, A, B, n1, n2):
    """Exact half-widths (hx, hy) [m] of the axis-aligned box of the shape rotated by th [rad]."""
    c = math.cos(th)
    s = math.sin(th)
    # world e_x in the local frame is (c, -s); world e_y is (s, c)
    hx = _support_local(A, B, n1, n2, c, -s)[2]
    hy = _support_local(A, B, n1, n2, s, c)[2]
    return hx, hy


@njit(cache=CACHE, fastmath=FASTMATH)
def _aabb_half_cs(c, s, A, B, n1, n2):
    """``_aabb_half`` from the cosine c and sine s of the angle (callers that already have them)."""
    return _support_local(A, B, n1, n2, c, -s)[2], _support_local(A, B, n1, n2, s, c)[2]


@njit(cache=CACHE, fastmath=FASTMATH)
def _radius2_at(t, A, B, n1, n2):
    x, y = _boundary_local(t, A, B, n1, n2)
    return x * x + y * y


@njit(cache=CACHE, fastmath=FASTMATH)
def _bounding_radius(A, B, n1, n2):
    """Exact circumradius max |p| [m] over the boundary about the centre.

    n1, n2 <= 2: the shape lies inside its ellipse, so max(A, B). n1 == n2 = n > 2, A == B:
    A 2^(1/2 - 1/n). Otherwise a scan of the quarter boundary plus golden-section refinement.
    """
    if n1 <= 2.0 and n2 <= 2.0:
        return max(A, B)
    if n1 == n2 and A == B:
        return A * 2.0 ** (0.5 - 1.0 / n1)
    half_pi = 0.5 * math.pi
    best = max(A * A, B * B)
    ibest = -1
    for k in range(1, _RADIUS_SCAN):
        r2 = _radius2_at(half_pi * k / _RADIUS_SCAN, A, B, n1, n2)
        if r2 > best:
            best = r2
            ibest = k
    if ibest > 0:
        lo = half_pi * (ibest - 1) / _RADIUS_SCAN
        hi = half_pi * (ibest + 1) / _RADIUS_SCAN
        gr = 0.5 * (math.sqrt(5.0) - 1.0)
        x1 = hi - gr * (hi - lo)
        x2 = lo + gr * (hi - lo)
        f1 = _radius2_at(x1, A, B, n1, n2)
        f2 = _radius2_at(x2, A, B, n1, n2)
        for _ in range(80):
            if f1 > f2:
                hi = x2
                x2 = x1
                f2 = f1
                x1 = hi - gr * (hi - lo)
                f1 = _radius2_at(x1, A, B, n1, n2)
            else:
                lo = x1
                x1 = x2
                f1 = f2
                x2 = lo + gr * (hi - lo)
                f2 = _radius2_at(x2, A, B, n1, n2)
            if hi - lo < 1e-12:
                break
        best = max(best, f1, f2)
    return math.sqrt(best)


@njit(cache=CACHE, fastmath=FASTMATH)
def _area(A, B, n1, n2):
    """Area [m²] of one superellipse."""
    return 4.0 * A * B * math.exp(
        math.lgamma(1.0 + 1.0 / n1) + math.lgamma(1.0 + 1.0 / n2) - math.lgamma(1.0 + 1.0 / n1 + 1.0 / n2)
    )


@njit(cache=CACHE, fastmath=FASTMATH)
def _polar_moment(A, B, n1, n2):
    """Polar second moment J = ∫∫(x² + y²) dA [m⁴] of one superellipse about its centre."""
    jx = 4.0 * A**3 * B / (n1 * n2) * math.exp(
        math.lgamma(3.0 / n1) + math.lgamma(1.0 / n2) - math.lgamma(1.0 + 3.0 / n1 + 1.0 / n2)
    )
    jy = 4.0 * A * B**3 / (n1 * n2) * math.exp(
        math.lgamma(1.0 / n1) + math.lgamma(3.0 / n2) - math.lgamma(1.0 + 1.0 / n1 + 3.0 / n2)
    )
    return jx + jy


@njit(cache=CACHE, fastmath=FASTMATH)
def _aabb_half_many(theta, shape, out):
    for k in range(shape.shape[0]):
        hx, hy = _aabb_half(theta[k], shape[k, 0], shape[k, 1], shape[k, 2], shape[k, 3])
        out[k, 0] = hx
        out[k, 1] = hy


@njit(cache=CACHE, fastmath=FASTMATH)
def _support_many(theta, shape, d, out):
    for k in range(shape.shape[0]):
        nrm = math.sqrt(d[k, 0] ** 2 + d[k, 1] ** 2)
        px, py, h = _support(
            0.0, 0.0, theta[k], shape[k, 0], shape[k, 1], shape[k, 2], shape[k, 3], d[k, 0] / nrm, d[k, 1] / nrm
        )
        out[k, 0] = px
        out[k, 1] = py
        out[k, 2] = h


@njit(cache=CACHE, fastmath=FASTMATH)
def _radius_many(shape, out):
    for k in range(shape.shape[0]):
        out[k] = _bounding_radius(shape[k, 0], shape[k, 1], shape[k, 2], shape[k, 3])


# ----------------------------------------------------------------------------------------------- numpy API
def check_shapes(shape, name: str = "shape") -> np.ndarray:
    """Validate and return shapes as a C-contiguous ``(N, 4) float64`` array.

    Args:
        shape: ``(4,)`` or ``(N, 4)`` array-like ``[A m, B m, n1, n2]``.
        name: what to call the argument in the error message.

    Raises:
        ValueError: wrong shape, non-finite values, ``A, B <= 0`` or ``n1, n2 <= 1`` (message names the row).
    """
    arr = np.ascontiguousarray(np.asarray(shape, dtype=np.float64))
    if arr.ndim == 1:
        arr = arr.reshape(1, -1)
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise ValueError(f"{name}: expected (N, 4) [A m, B m, n1, n2], got shape {np.shape(shape)}")
    bad = ~np.isfinite(arr).all(axis=1) | (arr[:, 0] <= 0) | (arr[:, 1] <= 0) | (arr[:, 2] <= 1) | (arr[:, 3] <= 1)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{name}[{k}] = {arr[k].tolist()}: expected A > 0, B > 0 [m] and exponents n1, n2 > 1")
    return arr


def _broadcast_theta(theta, n: int) -> np.ndarray:
    th = np.asarray(theta, dtype=np.float64)
    if th.ndim == 0:
        th = np.full(n, float(th))
    th = np.ascontiguousarray(th.reshape(-1))
    if th.shape[0] != n:
        raise ValueError(f"theta: expected a scalar or ({n},) angles [rad], got shape {np.shape(theta)}")
    return th


def _squeeze(x, scalar: bool):
    return x[0] if scalar else x


def area(shape):
    """Area of superellipses.

    Args:
        shape: ``(N, 4)`` or ``(4,)`` float64 ``[A m, B m, n1, n2]``.

    Returns:
        ``(N,)`` float64 [m²] (a float for a single ``(4,)`` shape).
    """
    scalar = np.ndim(shape) == 1
    s = check_shapes(shape)
    out = np.array([_area_py(*row) for row in s], dtype=np.float64)
    return _squeeze(out, scalar)


def _area_py(A, B, n1, n2):
    lg = math.lgamma
    return 4.0 * A * B * math.exp(lg(1.0 + 1.0 / n1) + lg(1.0 + 1.0 / n2) - lg(1.0 + 1.0 / n1 + 1.0 / n2))


def second_moments(shape):
    """Second moments of area about the local axes.

    Args:
        shape: ``(N, 4)`` or ``(4,)`` float64 ``[A m, B m, n1, n2]``.

    Returns:
        ``(jxx, jyy)``: ``∫∫x² dA`` and ``∫∫y² dA``, each ``(N,)`` float64 [m⁴] (floats for one shape).
    """
    scalar = np.ndim(shape) == 1
    s = check_shapes(shape)
    lg = math.lgamma
    jxx = np.empty(len(s))
    jyy = np.empty(len(s))
    for k, (A, B, n1, n2) in enumerate(s):
        jxx[k] = 4.0 * A**3 * B / (n1 * n2) * math.exp(lg(3.0 / n1) + lg(1.0 / n2) - lg(1.0 + 3.0 / n1 + 1.0 / n2))
        jyy[k] = 4.0 * A * B**3 / (n1 * n2) * math.exp(lg(1.0 / n1) + lg(3.0 / n2) - lg(1.0 + 1.0 / n1 + 3.0 / n2))
    return _squeeze(jxx, scalar), _squeeze(jyy, scalar)


def polar_moment(shape):
    """Polar second moment of area ``J = ∫∫(x² + y²) dA`` about the centre (``I_z = rho·t·J``).

    Args:
        shape: ``(N, 4)`` or ``(4,)`` float64 ``[A m, B m, n1, n2]``.

    Returns:
        ``(N,)`` float64 [m⁴] (a float for one shape).
    """
    jxx, jyy = second_moments(shape)
    return jxx + jyy


def aabb_half(shape, theta):
    """Exact half-widths of the axis-aligned bounding box of rotated superellipses.

    Args:
        shape: ``(N, 4)`` float64 ``[A m, B m, n1, n2]`` (or ``(4,)``).
        theta: ``(N,)`` or scalar float64 [rad] orientation.

    Returns:
        ``(hx, hy)``: each ``(N,)`` float64 [m] (floats for one shape).
    """
    scalar = np.ndim(shape) == 1
    s = check_shapes(shape)
    th = _broadcast_theta(theta, len(s))
    out = np.empty((len(s), 2))
    _aabb_half_many(th, s, out)
    return _squeeze(out[:, 0], scalar), _squeeze(out[:, 1], scalar)


def _support_arrays(shape, theta, d):
    scalar = np.ndim(shape) == 1
    s = check_shapes(shape)
    th = _broadcast_theta(theta, len(s))
    dd = np.ascontiguousarray(np.broadcast_to(np.asarray(d, dtype=np.float64), (len(s), 2)))
    if not (np.isfinite(dd).all() and (np.hypot(dd[:, 0], dd[:, 1]) > 0).all()):
        raise ValueError("d: expected finite non-zero (N, 2) directions")
    out = np.empty((len(s), 3))
    _support_many(th, s, dd, out)
    return out, scalar


def support_point(shape, theta, d):
    """Farthest boundary point of rotated superellipses along world directions.

    Args:
        shape: ``(N, 4)`` float64 ``[A m, B m, n1, n2]`` (or ``(4,)``).
        theta: ``(N,)`` or scalar float64 [rad] orientation.
        d: ``(N, 2)`` or ``(2,)`` float64 world direction (need not be unit).

    Returns:
        ``(N, 2)`` float64 [m] support point relative to the particle centre (``(2,)`` for one shape).
    """
    out, scalar = _support_arrays(shape, theta, d)
    return _squeeze(out[:, :2], scalar)


def support_function(shape, theta, d):
    """Support function ``h(d) = max_p d·p`` (unit ``d``) of rotated superellipses about their centres.

    Args: as :func:`support_point`.

    Returns:
        ``(N,)`` float64 [m] (a float for one shape).
    """
    out, scalar = _support_arrays(shape, theta, d)
    return _squeeze(out[:, 2], scalar)


def bounding_radius(shape):
    """Exact circumradius (largest distance from the centre to the boundary).

    Args:
        shape: ``(N, 4)`` float64 ``[A m, B m, n1, n2]`` (or ``(4,)``).

    Returns:
        ``(N,)`` float64 [m] (a float for one shape).
    """
    scalar = np.ndim(shape) == 1
    s = check_shapes(shape)
    out = np.empty(len(s))
    _radius_many(s, out)
    return _squeeze(out, scalar)


def implicit(shape, pose, pts):
    """Implicit function ``F`` of one posed superellipse at world points (negative inside).

    Args:
        shape: ``(4,)`` float64 ``[A m, B m, n1, n2]``.
        pose: ``(3,)`` float64 ``[x m, y m, theta rad]``.
        pts: ``(M, 2)`` float64 [m] world points.

    Returns:
        ``(M,)`` float64 (dimensionless).
    """
    A, B, n1, n2 = check_shapes(shape)[0]
    x0, y0, th = (float(v) for v in np.asarray(pose, dtype=np.float64).reshape(3))
    p = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
    c, s = math.cos(th), math.sin(th)
    lx = c * (p[:, 0] - x0) + s * (p[:, 1] - y0)
    ly = -s * (p[:, 0] - x0) + c * (p[:, 1] - y0)
    return np.abs(lx / A) ** n1 + np.abs(ly / B) ** n2 - 1.0


def boundary_point(shape, t):
    """Parametric boundary points in the local frame.

    Args:
        shape: ``(4,)`` float64 ``[A m, B m, n1, n2]``.
        t: ``(M,)`` float64 parameter [rad] (not the polar angle).

    Returns:
        ``(M, 2)`` float64 [m], ``x = A sgn(cos t)|cos t|^(2/n1)``, ``y = B sgn(sin t)|sin t|^(2/n2)``.
    """
    A, B, n1, n2 = check_shapes(shape)[0]
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    c, s = np.cos(t), np.sin(t)
    return np.column_stack([A * np.sign(c) * np.abs(c) ** (2.0 / n1), B * np.sign(s) * np.abs(s) ** (2.0 / n2)])
