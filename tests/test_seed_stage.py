"""The cold ``intersection`` seed stage and the kernels it leans on, against independent references.

- ``solver.fastpow._fast_exp`` / ``_fast_log`` against long-double ``expl`` / ``logl`` (numpy
  ``longdouble``, a 64-bit mantissa on x86-64) and libm outside their fast domains;
- ``solver.shapes._support_local`` for ``n1 != n2`` (bracketed Halley on the fast kernels) against a
  long-double bisection of the Lagrange condition and against the parametric golden-section support of
  ``tests/naive.py``;
- ``solver.contact._support_lower`` (the no-``pow`` octagon / inscribed-ellipse bound) against the
  long-double support values: a lower bound everywhere, exact for ellipses, tight for flat faces;
- ``solver.contact._seed_tau`` (the seed's chart inverse without ``pow``) against exact boundary points
  of the parametric form;
- ``solver.contact._separates`` (exact support values only where the lower bounds leave it open)
  against the dense support of ``tests/naive.py``;
- ``solver.shapes._support_local_w``'s boundary terms |x/A|^n1, |y/B|^n2 at the support point
  against long-double powers of the long-double support point, and ``solver.contact._seed_derivs``
  (the seed's f, f', f'' along i's chart without ``pow``) against long-double central differences of
  F_j along a long-double form of the chart;
- the cold ``intersection`` on real-exponent pairs (``n1 != n2``, n1 == n2 real) against the
  high-precision chord reference of ``tests/naive.py``, shallow and deep, and just-apart pairs.
"""

import math

import numpy as np
import pytest
from numba import njit

from solver import contact
from solver.contact import METHOD_IDS, NO_FALLBACK, WARM_SIZE, _pp_contact
from solver.fastpow import FAST_EXP_ARG_MAX, _fast_exp, _fast_log
from solver.shapes import _support_local, _support_local_w
from tests import naive

RNG_SEED = 20261213
LD = np.longdouble
LONG_DOUBLE_OK = np.finfo(LD).nmant >= 63
needs_ld = pytest.mark.skipif(not LONG_DOUBLE_OK, reason="needs an 80-bit long double")


@njit(cache=False)
def _exp_many(x, out):
    for k in range(x.size):
        out[k] = _fast_exp(x[k])


@njit(cache=False)
def _log_many(a, out):
    for k in range(a.size):
        out[k] = _fast_log(a[k])


@njit(cache=False)
def _libm_exp(x):
    return math.exp(x)


@njit(cache=False)
def _libm_log(a):
    return math.log(a)


@njit(cache=False)
def _support_many(s, d, out):
    for k in range(s.shape[0]):
        px, py, h = _support_local(s[k, 0], s[k, 1], s[k, 2], s[k, 3], d[k, 0], d[k, 1])
        out[k, 0] = px
        out[k, 1] = py
        out[k, 2] = h


@njit(cache=False)
def _support_w_many(s, d, out):
    for k in range(s.shape[0]):
        px, py, h, wx, wy = _support_local_w(s[k, 0], s[k, 1], s[k, 2], s[k, 3], d[k, 0], d[k, 1])
        out[k, 0] = px
        out[k, 1] = py
        out[k, 2] = h
        out[k, 3] = wx
        out[k, 4] = wy


@njit(cache=False)
def _lower_many(s, d, out):
    for k in range(s.shape[0]):
        out[k] = contact._support_lower(s[k, 0], s[k, 1], s[k, 2], s[k, 3], d[k, 0], d[k, 1])


def _ld_support(s, d):
    """Long-double support point and value of centred shapes (rows A, B, n1, n2) along local unit
    directions: n1 == n2 by the closed dual norm, n1 != n2 by 200 bisections of the Lagrange condition
    (|A dx| mu / n1)^(n1/(n1-1)) + (|B dy| mu / n2)^(n2/(n2-1)) = 1 in ln mu."""
    A, B, n1, n2 = (s[:, k].astype(LD) for k in range(4))
    dx = d[:, 0].astype(LD)
    dy = d[:, 1].astype(LD)
    ax = np.abs(A * dx)
    by = np.abs(B * dy)
    la = np.log(ax / n1)
    lb = np.log(by / n2)
    p1 = n1 / (n1 - 1)
    p2 = n2 / (n2 - 1)
    lo = np.full(len(s), LD(-800))
    hi = np.full(len(s), LD(800))
    for _ in range(200):
        m = 0.5 * (lo + hi)
        g = np.exp(p1 * (m + la)) + np.exp(p2 * (m + lb)) - 1
        hi = np.where(g > 0, m, hi)
        lo = np.where(g > 0, lo, m)
    m = 0.5 * (lo + hi)
    px = A * np.exp((m + la) / (n1 - 1)) * np.sign(dx)
    py = B * np.exp((m + lb) / (n2 - 1)) * np.sign(dy)
    return px, py, px * dx + py * dy


def _random_shapes(rng, n, mixed=True):
    A = rng.uniform(0.5e-3, 3e-3, n)
    B = A / rng.uniform(1.0, 5.0, n)
    n1 = np.exp(rng.uniform(np.log(1.3), np.log(25.0), n))
    n2 = np.exp(rng.uniform(np.log(1.3), np.log(25.0), n)) if mixed else n1
    return np.column_stack([A, B, n1, n2])


def _directions(rng, n):
    ang = rng.uniform(0.0, 2.0 * np.pi, n)
    q = n // 8
    ang[:q] = rng.uniform(-1e-9, 1e-9, q)  # next to the axes, where one term of g is tiny
    ang[q:2 * q] = 0.5 * np.pi + rng.uniform(-1e-7, 1e-7, q)
    return np.column_stack([np.cos(ang), np.sin(ang)])


# ----------------------------------------------------------------------------------- exp and log
@needs_ld
def test_fast_exp_matches_long_double_expl():
    rng = np.random.default_rng(RNG_SEED)
    x = np.concatenate([rng.uniform(-FAST_EXP_ARG_MAX, FAST_EXP_ARG_MAX, 100000), rng.uniform(-2, 2, 50000),
                        rng.uniform(-1e-3, 1e-3, 5000), np.linspace(-30, 5, 4001)])
    got = np.empty_like(x)
    _exp_many(x, got)
    ref = np.exp(x.astype(LD))
    err = float(np.max(np.abs((got.astype(LD) - ref) / ref)))
    assert err < 4e-16, err  # measured 1.1e-16: an ulp


@needs_ld
def test_fast_log_matches_long_double_logl():
    rng = np.random.default_rng(RNG_SEED + 1)
    a = np.concatenate([10.0 ** rng.uniform(-307, 307, 100000), rng.uniform(0.5, 2.0, 50000),
                        1.0 + rng.uniform(-1e-6, 1e-6, 5000), rng.uniform(1e-4, 30.0, 20000)])
    got = np.empty_like(a)
    _log_many(a, got)
    ref = np.log(a.astype(LD))
    rel = float(np.max(np.abs((got.astype(LD) - ref) / ref)))
    assert rel < 5e-16, rel  # measured 2.4e-16 (largest next to a = 1, where ln a -> 0)


def test_exp_log_exact_values_and_libm_outside_the_fast_domain():
    assert _fast_exp(0.0) == 1.0
    assert _fast_log(1.0) == 0.0
    assert _fast_log(2.0) == math.log(2.0)
    for x in (709.5, -709.5, -800.0, 800.0, math.inf, -math.inf):
        assert _fast_exp(x) == _libm_exp(x)
    assert math.isnan(_fast_exp(math.nan))
    for a in (0.0, 5e-324, 1e-310, math.inf):
        assert _fast_log(a) == _libm_log(a)
    assert math.isnan(_fast_log(-1.0)) and math.isnan(_fast_log(math.nan))


# ------------------------------------------------------------------------------- n1 != n2 support
@needs_ld
def test_mixed_support_matches_long_double_bisection():
    rng = np.random.default_rng(RNG_SEED + 2)
    s = _random_shapes(rng, 4000)
    d = _directions(rng, len(s))
    got = np.empty((len(s), 3))
    _support_many(s, d, got)
    px, py, h = _ld_support(s, d)
    for k, ref in enumerate((px, py, h)):
        err = float(np.max(np.abs(got[:, k].astype(LD) - ref) / h))
        assert err < 5e-15, (k, err)  # measured 1.7e-15 (the libm Newton it replaced: 3.3e-15)
    # the point is on the boundary
    F = (np.abs(got[:, 0] / s[:, 0]) ** s[:, 2] + np.abs(got[:, 1] / s[:, 1]) ** s[:, 3] - 1.0)
    assert np.max(np.abs(F)) < 2e-14


@needs_ld
def test_mixed_support_next_to_the_axes():
    """Directions within 5e-324 .. 1e-12 of an axis (the ratio of the two terms of the Lagrange
    condition over- or underflows in double): finite, and the long-double bisection's point (to
    5e-15 of h where |A dx| and |B dy| are normal numbers; the libm Newton it replaced had the same
    1.5e-14 where one is subnormal)."""
    rows = []
    dirs = []
    for shape in ((2e-3, 1e-3, 1.3, 25.0), (1e-3, 0.3e-3, 17.0, 1.5), (1e-3, 1e-3, 4.5, 2.2)):
        for eps in (5e-324, 1e-310, 1e-300, 1e-200, 1e-30, 1e-12):
            for sx, sy in ((1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)):
                rows += [shape, shape]
                dirs += [(sx, sy * eps), (sx * eps, sy)]
    s = np.array(rows)
    d = np.array(dirs)
    got = np.empty((len(s), 3))
    _support_many(s, d, got)
    assert np.isfinite(got).all()
    px, py, h = _ld_support(s, d)
    # with a subnormal |B dy| the input itself carries few bits (the reference takes B dy exactly)
    normal = np.minimum(np.abs(s[:, 0] * d[:, 0]), np.abs(s[:, 1] * d[:, 1])) > 1e-307
    assert normal.sum() >= 48
    for k, ref in enumerate((px, py, h)):
        err = np.abs(got[:, k].astype(LD) - ref) / h
        assert float(err[normal].max()) < 5e-15, (k, float(err[normal].max()))
        assert float(err.max()) < 1e-13, (k, float(err.max()))


def test_mixed_support_matches_parametric_golden_section():
    """h against ``naive.dense_support`` (dense parametric scan + golden section), which shares
    nothing with the Lagrange formulation."""
    rng = np.random.default_rng(RNG_SEED + 3)
    s = _random_shapes(rng, 40)
    d = _directions(rng, len(s))
    got = np.empty((len(s), 3))
    _support_many(s, d, got)
    for k in range(len(s)):
        h_ref, p_ref = naive.dense_support(s[k], 0.0, d[k])
        assert got[k, 2] == pytest.approx(h_ref, rel=1e-12), (s[k], d[k])
        assert got[k, 2] >= h_ref * (1.0 - 1e-15)  # the reference samples the boundary: a lower bound


# ------------------------------------------------------------------------------- lower bound
@needs_ld
def test_support_lower_is_a_lower_bound_for_every_family():
    rng = np.random.default_rng(RNG_SEED + 4)
    s = np.concatenate([_random_shapes(rng, 3000), _random_shapes(rng, 2000, mixed=False)])
    s[-500:, 2:] = 2.0  # ellipses
    d = _directions(rng, len(s))
    low = np.empty(len(s))
    _lower_many(s, d, low)
    _, _, h_mixed = _ld_support(s, d)
    # n1 == n2: the closed form, q = n/(n-1)
    A, B, n = s[:, 0].astype(LD), s[:, 1].astype(LD), s[:, 2].astype(LD)
    q = n / (n - 1)
    h_dual = (np.abs(A * d[:, 0]) ** q + np.abs(B * d[:, 1]) ** q) ** (1 / q)
    h = np.where(s[:, 2] == s[:, 3], h_dual, h_mixed)
    assert np.all(low.astype(LD) <= h * (1 + LD(1e-15)))
    # not vacuous: the octagon of a flat n = 25 face, the inscribed ellipse for smooth ones
    ratio = low.astype(LD) / h
    assert float(ratio.min()) > 0.5
    ell = (s[:, 2] == 2.0) & (s[:, 3] == 2.0)
    assert float(np.max(np.abs(ratio[ell] - 1))) < 1e-15


def test_support_lower_exact_for_ellipses_and_tight_for_flat_faces():
    rng = np.random.default_rng(RNG_SEED + 5)
    ang = rng.uniform(0.0, 2.0 * np.pi, 2000)
    d = np.column_stack([np.cos(ang), np.sin(ang)])
    ell = np.tile([2e-3, 0.7e-3, 2.0, 2.0], (len(d), 1))
    low = np.empty(len(d))
    _lower_many(ell, d, low)
    exact = np.empty((len(d), 3))
    _support_many(ell, d, exact)
    np.testing.assert_array_equal(low, exact[:, 2])  # same expression as _support_local's ellipse
    flat = np.tile([2e-3, 1e-3, 25.0, 25.0], (len(d), 1))
    _lower_many(flat, d, low)
    ref = np.array([naive.dense_support(flat[0], 0.0, dd)[0] for dd in d[:200]])
    ratio = low[:200] / ref
    assert ratio.max() <= 1.0 + 1e-15
    assert ratio.min() > 0.97  # the octagon's gap to an n = 25 face: < 3 % of h


# ------------------------------------------------------------------------- seed boundary terms
@needs_ld
@pytest.mark.parametrize("mixed", [True, False])
def test_support_boundary_terms_match_long_double_powers(mixed):
    """wx = |px/A|^n1 and wy = |py/B|^n2 of the support point, which the support solve gives without a
    further ``pow``, against long-double powers of the long-double support point (n1 == n2 real and
    n1 != n2, ellipses, directions next to the axes and on them), and the point itself against the
    long-double one."""
    rng = np.random.default_rng(RNG_SEED + 11)
    s = _random_shapes(rng, 4000, mixed=mixed)
    s[:200, 2:] = 2.0  # ellipses
    d = _directions(rng, 4000)
    d[-2:] = [[1.0, 0.0], [0.0, -1.0]]
    out = np.zeros((4000, 5))
    _support_w_many(s, d, out)
    px, py, _ = _ld_support(s[:-2], d[:-2])
    assert np.max(np.abs(out[:-2, 0] - px.astype(float)) / s[:-2, 0]) < 1e-13
    assert np.max(np.abs(out[:-2, 1] - py.astype(float)) / s[:-2, 1]) < 1e-13
    wx = np.r_[np.abs(px / s[:-2, 0].astype(LD)) ** s[:-2, 2].astype(LD), 1, 0]
    wy = np.r_[np.abs(py / s[:-2, 1].astype(LD)) ** s[:-2, 3].astype(LD), 0, 1]
    assert np.max(np.abs(out[:, 3] - wx.astype(float))) < 1e-12
    assert np.max(np.abs(out[:, 4] - wy.astype(float))) < 1e-12
    assert np.max(np.abs(out[:, 3] + out[:, 4] - 1.0)) < 1e-12


def _ld_chart_f(tau, si, pose_i, sj, pose_j):
    """f(tau) = F_j(x_i(tau)) in long double, i's chart written out from its definition (period 4;
    on [0, 1] the half r <= 1/2 is parametrised by y = 2 r 2^(-1/n2) B, the other by
    x = 2 (1 - r) 2^(-1/n1) A; quadrants 1-3 by reflection)."""
    A, B, n1, n2 = (LD(v) for v in si)
    k1 = LD(2) ** (-1 / n1)
    k2 = LD(2) ** (-1 / n2)
    q = np.floor(tau).astype(int) % 4
    r = tau - np.floor(tau)
    r = np.where(q % 2 == 1, 1 - r, r)
    eta = 2 * r * k2
    xi = 2 * (1 - r) * k1
    yh = r <= 0.5
    with np.errstate(invalid="ignore"):
        x = np.where(yh, A * np.abs(1 - eta ** n2) ** (1 / n1), A * xi)
        y = np.where(yh, B * eta, B * np.abs(1 - xi ** n1) ** (1 / n2))
    x = np.where((q == 1) | (q == 2), -x, x)
    y = np.where(q >= 2, -y, y)
    ci, s_i = np.cos(LD(pose_i[2])), np.sin(LD(pose_i[2]))
    cj, s_j = np.cos(LD(pose_j[2])), np.sin(LD(pose_j[2]))
    wx = LD(pose_i[0]) + ci * x - s_i * y - LD(pose_j[0])
    wy = LD(pose_i[1]) + s_i * x + ci * y - LD(pose_j[1])
    u = (cj * wx + s_j * wy) / LD(sj[0])
    v = (-s_j * wx + cj * wy) / LD(sj[1])
    return np.abs(u) ** LD(sj[2]) + np.abs(v) ** LD(sj[3]) - 1


@needs_ld
def test_seed_derivatives_match_long_double_differences_of_the_chart():
    """At i's support point along the centre line (the cold seed), ``_seed_derivs``'s f, f', f'' (from
    the point, its boundary terms and F_j's gradient: no ``pow``) against a long-double evaluation and
    central differences of F_j along i's chart (steps 1e-4 and 2e-4 chart units, extrapolated) where
    both shapes are C2 (n >= 2), and against the ``pow``-based evaluation ``_cross_eval2`` there on
    every pair; real-exponent pairs, n1 != n2 included. The chart half it takes is the one ``_chart2``
    takes at that parameter, or it declines (ok False) and the caller evaluates."""
    rng = np.random.default_rng(RNG_SEED + 12)
    h = LD(1e-4)
    checked = 0
    smooth = 0
    for k in range(240):
        si = naive.random_shape(rng, ("mixed", "super", "ellipse")[k % 3], size=1e-3)
        sj = naive.random_shape(rng, naive.FAMILIES[k % 4], size=1e-3)
        gap = -min(si[1], sj[1]) * 10 ** rng.uniform(-4, -0.7)
        pi, pj = naive.place_pair(rng, si, sj, gap)
        ci, s_i, cj, s_j = math.cos(pi[2]), math.sin(pi[2]), math.cos(pj[2]), math.sin(pj[2])
        k1, k2 = contact._kk(si[2], si[3])
        d = math.hypot(pj[0] - pi[0], pj[1] - pi[1])
        ux, uy = (pj[0] - pi[0]) / d, (pj[1] - pi[1]) / d
        F, Gx, Gy, lx, ly, _, wx, wy = contact._seed_eval(ux, uy, pi[0], pi[1], ci, s_i, *si, pj[0], pj[1],
                                                          cj, s_j, *sj)
        t = contact._seed_tau(lx, ly, si[0], si[1], k1, k2)
        f, df, d2f, deg, ok = contact._seed_derivs(t, lx, ly, wx, wy, F, Gx, Gy, pi[0], pi[1], ci, s_i, *si,
                                                   k1, k2, pj[0], pj[1], cj, s_j, *sj)
        if not ok:
            continue
        checked += 1
        # the same values as evaluating the chart and F_j there (``pow``-based), every pair
        ev = contact._cross_eval2(t, pi[0], pi[1], ci, s_i, *si, k1, k2, pj[0], pj[1], cj, s_j, *sj)
        for a, b in zip((f, df, d2f, deg), (ev[0], ev[1], ev[2], ev[9])):
            assert abs(a - b) <= 1e-9 * (abs(b) + abs(ev[1]) + abs(ev[0]) + 1.0), (si, sj)
        if min(si[2], si[3], sj[2], sj[3]) < 2.0:
            continue  # |u|^n, n < 2, has no second derivative on the axes: differences do not converge
        smooth += 1
        fmm, fm, f0, fp, fpp = _ld_chart_f(LD(t) + h * np.array([-2, -1, 0, 1, 2], dtype=LD), si, pi, sj, pj)
        scale = abs(float(f0)) + 1.0
        assert abs(f - float(f0)) < 1e-10 * scale, (si, sj)  # the support point is on the boundary to rounding
        # central differences with steps h and 2h, Richardson-extrapolated (truncation ~h^4)
        d1 = float((4 * (fp - fm) / (2 * h) - (fpp - fmm) / (4 * h)) / 3)
        d2 = float((4 * (fp - 2 * f0 + fm) / (h * h) - (fpp - 2 * f0 + fmm) / (4 * h * h)) / 3)
        assert abs(df - d1) < 1e-6 * (abs(d1) + scale), (si, sj, df, d1)
        assert abs(d2f - d2) < 1e-4 * (abs(d2) + abs(d1) + scale), (si, sj, d2f, d2)
        if sj[2] == sj[3]:
            assert deg == sj[2]
        else:
            assert min(sj[2], sj[3]) * (1 - 1e-12) <= deg <= max(sj[2], sj[3]) * (1 + 1e-12)
    assert checked >= 200 and smooth >= 60


# ------------------------------------------------------------------------------- seed chart inverse
@pytest.mark.parametrize("shape", [(2e-3, 1e-3, 2.0, 2.0), (2e-3, 0.4e-3, 25.0, 25.0),
                                   (1e-3, 1e-3, 1.3, 1.3), (2e-3, 0.5e-3, 1.4, 17.0),
                                   (1.5e-3, 1e-3, 9.0, 2.5), (2e-3, 1e-3, 3.0, 3.0)])
def test_seed_tau_inverts_the_chart_at_exact_boundary_points(shape):
    A, B, n1, n2 = shape
    k1, k2 = contact._kk(n1, n2)
    t = np.concatenate([np.linspace(0.0, 2.0 * np.pi, 721, endpoint=False),
                        np.pi / 4 + np.linspace(-1e-3, 1e-3, 41)])
    pts = naive.boundary_local(np.array(shape), t)
    # the seam of the two chart halves, |y/B|^n2 = 1/2, and points next to it on both sides
    seam_y = B * 0.5 ** (1.0 / n2)
    for dy in (-1e-12, 0.0, 1e-12):
        y = seam_y * (1.0 + dy)
        pts = np.vstack([pts, [A * (1.0 - (y / B) ** n2) ** (1.0 / n1), y]])
    for lx, ly in pts:
        tau = contact._seed_tau(lx, ly, A, B, k1, k2)
        assert 0.0 <= tau < 4.0
        x, y, _, _ = contact._chart(tau, A, B, n1, n2, k1, k2)
        assert math.hypot(x - lx, y - ly) < 1e-9 * min(A, B), (lx, ly, tau)


# ------------------------------------------------------------------------------- separating axes
def test_separates_agrees_with_dense_support_values():
    rng = np.random.default_rng(RNG_SEED + 6)
    n_true = n_false = 0
    for k in range(160):
        si = naive.random_shape(rng, naive.FAMILIES[k % 4])
        sj = naive.random_shape(rng, naive.FAMILIES[(k // 4) % 4])
        thi, thj, ang = rng.uniform(-np.pi, np.pi, 3)
        c = np.array([math.cos(ang), math.sin(ang)])
        dist = (max(si[0], si[1]) + max(sj[0], sj[1])) * rng.uniform(0.3, 1.3)
        pi = np.array([0.1, -0.2, thi])
        pj = np.array([0.1 + dist * c[0], -0.2 + dist * c[1], thj])
        wa = ang + rng.normal(0.0, 0.3)
        u = np.array([math.cos(wa), math.sin(wa)])
        hi_ref = naive.dense_support(si, thi, u)[0]
        hj_ref = naive.dense_support(sj, thj, -u)[0]
        margin = float((pj[:2] - pi[:2]) @ u) - (hi_ref + hj_ref)
        if abs(margin) < 1e-9:
            continue
        got = contact._separates(u[0], u[1], pi[0], pi[1], math.cos(thi), math.sin(thi), *si,
                                 pj[0], pj[1], math.cos(thj), math.sin(thj), *sj)
        assert got == (margin > 0.0), (k, si, sj, margin)
        n_true += got
        n_false += not got
    assert n_true >= 20 and n_false >= 20


# ------------------------------------------------------------------------------- cold intersection
def _cold(pi, si, pj, sj, method_id):
    warm = np.zeros(WARM_SIZE)
    return _pp_contact(pi[0], pi[1], pi[2], *si, pj[0], pj[1], pj[2], *sj, method_id, 1e-10, 50, warm)


@pytest.fixture(scope="module")
def real_exponent_pairs():
    """Overlapping pairs of real-exponent shapes (mixed x mixed, super x mixed, disc/ellipse x mixed),
    overlaps 1e-5 .. 20 % of the smaller size, with the high-precision chord reference."""
    combos = [("mixed", "mixed"), ("super", "mixed"), ("mixed", "super"), ("ellipse", "mixed"),
              ("disc", "mixed"), ("super", "super")]
    pairs = naive.overlapping_pairs(np.random.default_rng(RNG_SEED + 7), combos, 36, size=1e-3)
    return [p[:5] for p in pairs]


def test_cold_intersection_on_real_exponents_matches_the_chord_reference(real_exponent_pairs):
    mid = METHOD_IDS["intersection"] | NO_FALLBACK
    for pi, si, pj, sj, ref in real_exponent_pairs:
        code, ov, nx, ny, px, py = _cold(pi, si, pj, sj, mid)
        assert code == 1, (si, sj)
        assert ov == pytest.approx(ref["overlap"], rel=1e-6), (si, sj)
        assert math.degrees(math.acos(min(1.0, nx * ref["normal"][0] + ny * ref["normal"][1]))) < 1e-5
        assert math.hypot(px - ref["point"][0], py - ref["point"][1]) < 1e-8 * min(si[1], sj[1])


def test_cold_intersection_just_apart_real_exponent_pairs_are_apart():
    rng = np.random.default_rng(RNG_SEED + 8)
    mid = METHOD_IDS["intersection"] | NO_FALLBACK
    for k in range(36):
        si = naive.random_shape(rng, ("mixed", "super")[k % 2], size=1e-3)
        sj = naive.random_shape(rng, naive.FAMILIES[k % 4], size=1e-3)
        gap = min(si[1], sj[1]) * 10 ** rng.uniform(-4, -1)
        pi, pj = naive.place_pair(rng, si, sj, gap)
        assert _cold(pi, si, pj, sj, mid)[0] == 0, (si, sj, gap)


@pytest.mark.parametrize("phi", [1e-3, 0.05, 0.3])
def test_bisector_starts_locate_both_arc_middles(phi):
    """``_bisector_starts`` on two crossing circles (i's chart: the angle about its centre): the
    Hermite midpoint of i's arc and the Bezier midpoint of j's are the arcs' middles to within
    their worked errors, R phi^4 / 24 (phi^2 / 12 of i's sagitta, phi its half-angle) and
    (1 + cos phi_j) / (2 cos phi_j) - 1 ~ phi_j^2 / 4 of j's, and a straight j (parallel tangents)
    asks for D's solve from the chord midpoint."""
    rng = np.random.default_rng(RNG_SEED)
    checked = 0
    for _ in range(12):
        ri, rj = rng.uniform(0.5, 2.0, 2)
        rot = rng.uniform(0, 2 * np.pi)
        # crossings at angles rot -/+ phi on i (centre 0); j's centre on the bisector beyond them
        a = ri * np.array([math.cos(rot - phi), math.sin(rot - phi)])
        b = ri * np.array([math.cos(rot + phi), math.sin(rot + phi)])
        m = 0.5 * (a + b)
        u = np.array([math.cos(rot), math.sin(rot)])
        half = ri * math.sin(phi)
        if half >= 0.5 * rj:
            continue
        phj = math.asin(half / rj)
        cj = m + u * math.sqrt(rj * rj - half * half)
        ta = ri * np.array([-math.sin(rot - phi), math.cos(rot - phi)])  # d/dangle
        tb = ri * np.array([-math.sin(rot + phi), math.cos(rot + phi)])
        ga = 2 * (a - cj) / rj**2  # grad of |p - cj|^2 / rj^2 - 1
        gb = 2 * (b - cj) / rj**2
        gx, gy, hx, hy, have_h = contact._bisector_starts(*a, *b, 2 * phi, *ta, *tb, *ga, *gb)
        mid_i = ri * u
        mid_j = cj - rj * u
        sag_i = ri * (1 - math.cos(phi))
        sag_j = float(np.hypot(*(mid_j - m)))
        assert have_h
        assert math.hypot(gx - mid_i[0], gy - mid_i[1]) <= phi**2 / 10 * sag_i + 1e-12
        assert math.hypot(hx - mid_j[0], hy - mid_j[1]) <= phj**2 / 3 * sag_j + 1e-12
        checked += 1
    assert checked >= 4
    # a straight j: its gradient is the same at A and B
    _, _, _, _, have_h = contact._bisector_starts(0.0, 0.0, 1.0, 0.0, 0.5, 1.0, 0.1, 1.0, -0.1,
                                                  0.0, 1.0, 0.0, 1.0)
    assert not have_h
