"""Fast paths of the narrow phase agree with the general paths they replace.

- ``solver.shapes._pow_pos``: repeated squaring / square roots for quarter-integer exponents against
  Python's ``math.pow``;
- ``_grad_local`` with integer and half-integer exponents against the numpy formula and against the
  ``pow`` path (the same shape with ``n`` moved one ulp off the integer, which takes ``pow``);
- the two-``pow`` closed-form support point against the textbook dual-norm formula and dense sampling;
- whole contacts (``_pp_contact``, ``_wall_contact``) with integer-n shapes against the pow path;
- the normal-direction seed refinement: the bench's pairs need no fallback any more.
"""

import math

import numpy as np
import pytest

from solver.contact import contact_batch
from solver.model import WALL_ARC, WALL_SEGMENT
from solver.shapes import POW_FAST_MAX, _grad_local, _pow_pos, _support_local, implicit, support_function
from solver.walls import wall_contact_batch
from tests import naive

RNG_SEED = 20261213
FAST_N = (2.5, 3.0, 3.5, 4.0, 4.75, 5.0, 6.0, 8.0, 12.0)


def _off(n):
    """The next float above n: the same shape to 1e-16, but not a quarter-integer (takes ``pow``)."""
    return float(np.nextafter(n, np.inf))


def test_pow_pos_quarter_exponents_match_math_pow():
    rng = np.random.default_rng(RNG_SEED)
    a = np.concatenate([10.0 ** rng.uniform(-30, 3, 60), rng.uniform(0.0, 1.0, 60), [0.0, 1.0]])
    worst = 0.0
    for k in range(int(POW_FAST_MAX) + 1):
        e = k / 4.0
        for x in a:
            ref = math.pow(x, e)
            got = _pow_pos(x, e)
            if ref == 0.0:
                assert got == 0.0
            else:
                worst = max(worst, abs(got - ref) / ref)
    assert worst <= 1e-14


def test_pow_pos_cube_roots_match_the_exact_power():
    """1/3 and 2/3 (the chart and support roots of n = 3) and 4/3 (n = 4's support exponent) go
    through cbrt. Against the exact a^(p/3) (decimal arithmetic, 60 digits) they are within 1e-15
    (measured: 3.8e-16, 7.7e-16, 4.6e-16), closer than pow, which raises to the float nearest p/3
    and so drifts from the true power by that error times |ln a| (5e-15 at a = 1e-30 for 4/3)."""
    from decimal import Decimal, getcontext

    getcontext().prec = 60
    rng = np.random.default_rng(RNG_SEED + 2)
    for p in (1, 2, 4):
        e = p / 3.0
        for x in np.concatenate([10.0 ** rng.uniform(-30, 3, 60), rng.uniform(0.0, 1.0, 60), [0.0, 1.0]]):
            exact = Decimal(float(x)) ** (Decimal(p) / 3)
            got = Decimal(_pow_pos(float(x), e))
            assert abs(got - exact) <= Decimal("1e-15") * exact


def test_pow_pos_other_exponents_are_pow():
    rng = np.random.default_rng(RNG_SEED + 1)
    for e in (0.3, _off(1.0 / 3.0), _off(4.0 / 3.0), 2.3, _off(3.0), 17.0, 16.5, 40.0):
        for x in 10.0 ** rng.uniform(-5, 2, 20):
            assert _pow_pos(x, e) == pytest.approx(math.pow(x, e), rel=1e-15, abs=0.0)


@pytest.mark.parametrize("n", FAST_N)
def test_grad_local_fast_path_matches_numpy_and_pow_path(n):
    rng = np.random.default_rng(RNG_SEED + int(4 * n))
    A, B = 2e-3, 0.7e-3
    n2 = 3.0 if n != 3.0 else 4.0  # a mixed pair too
    for n1, m2 in ((n, n), (n, n2)):
        for _ in range(200):
            lx = rng.uniform(-1.5, 1.5) * A
            ly = rng.uniform(-1.5, 1.5) * B
            F, gx, gy = _grad_local(lx, ly, A, B, n1, m2)
            u, v = abs(lx / A), abs(ly / B)
            Fr = u**n1 + v**m2 - 1.0
            gxr = n1 * u ** (n1 - 1.0) / A * np.sign(lx)
            gyr = m2 * v ** (m2 - 1.0) / B * np.sign(ly)
            scale_g = abs(gxr) + abs(gyr)
            assert abs(F - Fr) <= 1e-12 * (1.0 + abs(Fr))
            assert abs(gx - gxr) <= 1e-12 * scale_g and abs(gy - gyr) <= 1e-12 * scale_g
            Fp, gxp, gyp = _grad_local(lx, ly, A, B, _off(n1), _off(m2))  # the pow path
            assert abs(F - Fp) <= 1e-12 * (1.0 + abs(Fp))
            assert abs(gx - gxp) <= 1e-12 * scale_g and abs(gy - gyp) <= 1e-12 * scale_g


def test_support_closed_form_matches_dual_norm_and_dense_sampling():
    rng = np.random.default_rng(RNG_SEED + 7)
    exps = [2.5, 3.0, 4.0, 6.0, 8.0] + list(np.exp(rng.uniform(np.log(1.2), np.log(25.0), 10)))
    for n in exps:
        A, B = rng.uniform(1e-3, 3e-3), rng.uniform(0.4e-3, 3e-3)
        q = n / (n - 1.0)
        for _ in range(40):
            a = rng.uniform(-np.pi, np.pi)
            dx, dy = math.cos(a), math.sin(a)
            px, py, h = _support_local(A, B, n, n, dx, dy)
            # the textbook formula (research brief §5), evaluated directly with pow
            ax, by = abs(A * dx), abs(B * dy)
            hr = (ax**q + by**q) ** (1.0 / q)
            pxr = A * math.copysign((ax / hr) ** (q - 1.0), dx)
            pyr = B * math.copysign((by / hr) ** (q - 1.0), dy)
            assert abs(h - hr) <= 1e-13 * hr
            assert abs(px - pxr) <= 1e-13 * max(A, B) and abs(py - pyr) <= 1e-13 * max(A, B)
            # on the boundary
            assert abs(implicit([A, B, n, n], [0.0, 0.0, 0.0], [[px, py]])[0]) <= 1e-12
        # optimal against the dense polygon (independent of the closed form)
        th = rng.uniform(-np.pi, np.pi)
        d = rng.normal(size=2)
        hd, _ = naive.dense_support(np.array([A, B, n, n]), th, d)
        assert support_function(np.array([A, B, n, n]), th, d) == pytest.approx(hd, rel=1e-9)


def _int_pairs(rng, count):
    out = []
    ints = (3.0, 4.0, 6.0, 8.0, 2.5, 3.5)
    for k in range(count):
        a = rng.uniform(0.5, 1.0)
        si = np.array([a, a / rng.uniform(1.0, 3.0), ints[k % 6], ints[k % 6]])
        m = ints[(k // 6) % 6]
        sj = np.array([a, a / rng.uniform(1.0, 3.0), m, ints[(k + 1) % 6] if k % 3 == 0 else m])
        depth = min(si[1], sj[1]) * 10 ** rng.uniform(-3, math.log10(0.2))
        pi, pj = naive.place_pair(rng, si, sj, -depth, n=512)
        out.append((pi, si, pj, sj))
    return [np.array(c) for c in zip(*out)]


@pytest.mark.parametrize("method", ["intersection", "mtd"])
def test_contact_integer_n_fast_path_matches_pow_path(method):
    rng = np.random.default_rng(RNG_SEED + 11)
    pi, si, pj, sj = _int_pairs(rng, 36)
    off = np.vectorize(_off)
    si_p = si.copy()
    sj_p = sj.copy()
    si_p[:, 2:] = off(si[:, 2:])
    sj_p[:, 2:] = off(sj[:, 2:])
    fast = contact_batch(pi, si, pj, sj, method=method, tol=1e-13)
    slow = contact_batch(pi, si_p, pj, sj_p, method=method, tol=1e-13)
    assert (fast.code == 1).all() and (slow.code == 1).all()
    assert np.allclose(fast.overlap, slow.overlap, rtol=1e-8, atol=0.0)
    assert np.abs(fast.normal - slow.normal).max() <= 1e-8
    # the MTD point is the midpoint of two support points, which slide fast along a flat (n = 8) face
    # when the angle changes (dp/dphi = radius of curvature, ~1e3 sizes near a face centre)
    ptol = 1e-8 if method == "intersection" else 1e-4
    assert np.abs(fast.point - slow.point).max() <= ptol * si[:, 0].max()


@pytest.mark.parametrize("kind", [WALL_SEGMENT, WALL_ARC])
def test_wall_integer_n_fast_path_matches_pow_path(kind):
    rng = np.random.default_rng(RNG_SEED + 13 + kind)
    n = 30
    ints = np.array([3.0, 4.0, 6.0, 8.0, 2.5, 3.5])[np.arange(n) % 6]
    a = rng.uniform(1e-3, 2e-3, n)
    shape = np.column_stack([a, a / rng.uniform(1.0, 3.0, n), ints, ints])
    th = rng.uniform(-np.pi, np.pi, n)
    depth = shape[:, 1] * 10 ** rng.uniform(-3, -1, n)
    if kind == WALL_SEGMENT:
        params = np.array([-0.05, 0.0, 0.05, 0.0, 0, 0, 0, 0], dtype=float)
        d = np.column_stack([np.zeros(n), -np.ones(n)])
        pose = np.column_stack([rng.uniform(-0.01, 0.01, n), support_function(shape, th, d) - depth, th])
    else:
        R = 0.02
        params = np.array([0.0, 0.0, R, -np.pi, 0.0, 0, 0, 0], dtype=float)
        ang = rng.uniform(-0.5, 0.5, n) - 0.5 * np.pi
        u = np.column_stack([np.cos(ang), np.sin(ang)])
        r = R - support_function(shape, th, u) + depth
        pose = np.column_stack([r * u[:, 0], r * u[:, 1], th])
    slow_shape = shape.copy()
    slow_shape[:, 2:] = np.vectorize(_off)(shape[:, 2:])
    ov_f, nrm_f, pt_f, ok_f = wall_contact_batch(pose, shape, kind, params, tol=1e-13)
    ov_s, nrm_s, pt_s, ok_s = wall_contact_batch(pose, slow_shape, kind, params, tol=1e-13)
    assert ok_f.all() and ok_s.all() and (ov_f > 0).all()
    assert np.allclose(ov_f, ov_s, rtol=1e-8, atol=0.0)
    assert np.abs(nrm_f - nrm_s).max() <= 1e-8
    assert np.abs(pt_f - pt_s).max() <= 1e-8 * a.max()


def test_bench_pairs_need_no_fallback():
    """make_pairs(1000) holds a pair whose support point towards c_j is outside j and whose descent
    used to miss the overlap (code 2 with the fallback, apart without it); the normal-direction seed
    refinement finds it. Every bench pair overlaps by construction."""
    from seedsim.bench_contact import make_pairs

    pi, si, pj, sj, _ = make_pairs(1000, seed=0)
    nofb = contact_batch(pi, si, pj, sj, tol=1e-10, fallback=False)
    assert (nofb.code == 1).all() and (nofb.overlap > 0).all()
    ref = contact_batch(pi, si, pj, sj, tol=1e-14)
    assert (ref.code == 1).all()
    assert np.allclose(nofb.overlap, ref.overlap, rtol=1e-6, atol=0.0)


def test_bench_pairs_need_no_fallback_cold_and_apart():
    """The cold path on 20 000 bench pairs and on the same pairs moved just apart finds every
    answer itself: each overlap's seed inside j (no MTD fallback), and for every near miss a
    separating axis (status 0), never "not found" (status 3, which costs an MTD solve). Two
    pairs of the first set once lost their seed to a Newton descent that ping-ponged in its
    bracket, and one near miss (gap 2 % of the size) to a descent that landed exactly on the
    minimiser (f' = 0), where no bracket forms."""
    import math

    from seedsim.bench_contact import _near_misses, make_pairs
    from solver.contact import _intersection_seed, _kk

    pi, si, pj, sj, frac = make_pairs(20000, seed=0)
    nofb = contact_batch(pi, si, pj, sj, tol=1e-10, fallback=False)
    assert (nofb.code == 1).all()
    pa = _near_misses(pi, si, pj, sj, frac, np.random.default_rng(1))
    status = []
    for k in range(1500):
        (xi, yi, ti), (Ai, Bi, n1i, n2i) = pi[k], si[k]
        (xj, yj, tj), (Aj, Bj, n1j, n2j) = pa[k], sj[k]
        k1, k2 = _kk(n1i, n2i)
        r = _intersection_seed(math.atan2(yj - yi, xj - xi), True, xi, yi, math.cos(ti), math.sin(ti),
                               Ai, Bi, n1i, n2i, k1, k2, xj, yj, math.cos(tj), math.sin(tj), Aj, Bj,
                               n1j, n2j)
        status.append(r[4])
    assert set(status) == {0}


def test_ray_root_of_an_ellipse_is_the_closed_form_root():
    """The bisector rays (C and D) on a disc or ellipse solve the quadratic F(m + s u) = 0 in closed
    form instead of iterating: the boundary point found satisfies F = 0 to rounding (checked in long
    double), on the far side of m along u; from a point outside, 0. The same rays on n = 2 + 1e-9
    (the iterated path) agree to its tolerance."""
    from solver.contact import _ray_root

    rng = np.random.default_rng(3)
    for _ in range(2000):
        A = rng.uniform(1e-3, 4e-3)
        B = A if rng.random() < 0.3 else A / rng.uniform(1.0, 5.0)
        xc, yc, th = rng.uniform(-5e-3, 5e-3), rng.uniform(-5e-3, 5e-3), rng.uniform(-np.pi, np.pi)
        c, s = math.cos(th), math.sin(th)
        r = math.sqrt(rng.uniform(0.0, 0.999))  # m inside: a point of the scaled ellipse
        phi = rng.uniform(0, 2 * np.pi)
        lx, ly = r * A * math.cos(phi), r * B * math.sin(phi)
        mx, my = xc + c * lx - s * ly, yc + s * lx + c * ly
        ang = rng.uniform(0, 2 * np.pi)
        ux, uy = math.cos(ang), math.sin(ang)
        dist, ok = _ray_root(mx, my, ux, uy, xc, yc, c, s, A, B, 2.0, 2.0, 0.0, 1e-10, 50)
        assert ok and dist > 0.0
        px, py = np.longdouble(mx) + np.longdouble(dist) * ux, np.longdouble(my) + np.longdouble(dist) * uy
        qx = (np.longdouble(c) * (px - xc) + np.longdouble(s) * (py - yc)) / A
        qy = (-np.longdouble(s) * (px - xc) + np.longdouble(c) * (py - yc)) / B
        assert abs(float(qx * qx + qy * qy - 1)) < 1e-14
        near, ok2 = _ray_root(mx, my, ux, uy, xc, yc, c, s, A, B, 2.0 + 1e-9, 2.0 + 1e-9, 0.0, 1e-14, 50)
        assert ok2 and near == pytest.approx(dist, rel=1e-7, abs=1e-12)
        # from outside (the boundary point pushed out along u): no distance
        out, ok3 = _ray_root(mx + 1.01 * dist * ux, my + 1.01 * dist * uy, ux, uy, xc, yc, c, s, A, B, 2.0, 2.0,
                             0.0, 1e-10, 50)
        assert ok3 and out == 0.0
