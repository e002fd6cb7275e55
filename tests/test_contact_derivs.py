"""The second derivatives the narrow phase's Halley and Newton steps use, against central
differences of the first derivatives, and the Halley ray solve against bisection: on random shapes
with real exponents (n 1.3-25, n1 != n2), ellipses and discs; the crossing walks' cubic first step
against the roots of cubics, and the cold crossings' residuals in long double."""

import math

import numpy as np
import pytest

from tests import naive
from solver import contact
from solver.contact import _cross_eval, _cross_eval2, _cross_eval_t, _kk, _ray_root
from solver.shapes import _dir_derivs_inv, _grad_local


def _random_shape(rng, k):
    A, B = rng.uniform(1.0, 3.0, 2)
    n1, n2 = np.exp(rng.uniform(np.log(1.3), np.log(25.0), 2))
    if k % 3 == 0:
        n1 = n2 = 2.0
    elif k % 3 == 1:
        n2 = n1
    return A, B, n1, n2


def test_chart_walk_second_derivative_matches_differences():
    rng = np.random.default_rng(11)
    checked = 0
    for k in range(600):
        Ai, Bi, n1i, n2i = _random_shape(rng, k)
        Aj, Bj, n1j, n2j = _random_shape(rng, k // 3)
        xi, yi, xj, yj = rng.normal(0.0, 1.0, 4)
        ti, tj = rng.uniform(-3.0, 3.0, 2)
        ci, si, cj, sj = math.cos(ti), math.sin(ti), math.cos(tj), math.sin(tj)
        k1, k2 = _kk(n1i, n2i)
        tau = rng.uniform(0.0, 4.0)
        if abs(tau - round(2.0 * tau) / 2.0) < 1e-3:
            continue  # the chart's pieces join at the half units: differences straddle them
        args = (xi, yi, ci, si, Ai, Bi, n1i, n2i, k1, k2, xj, yj, cj, sj, Aj, Bj, n1j, n2j)
        f, df, d2, wx, wy, wdx, wdy, wddx, wddy, deg = _cross_eval2(tau, *args)
        f0, df0, wx0, wy0 = _cross_eval(tau, *args)
        assert (f, wx, wy) == (f0, wx0, wy0) and math.isclose(df, df0, rel_tol=1e-12, abs_tol=1e-12)
        h = 1e-6
        fd = (_cross_eval(tau + h, *args)[1] - _cross_eval(tau - h, *args)[1]) / (2.0 * h)
        assert abs(d2 - fd) <= 1e-5 * (1.0 + abs(fd))
        # the point's second derivative
        t_plus, t_minus = _cross_eval_t(tau + h, *args)[4:], _cross_eval_t(tau - h, *args)[4:]
        ddx = (t_plus[0] - t_minus[0]) / (2.0 * h)
        ddy = (t_plus[1] - t_minus[1]) / (2.0 * h)
        assert abs(wddx - ddx) <= 1e-5 * (1.0 + abs(ddx)) and abs(wddy - ddy) <= 1e-5 * (1.0 + abs(ddy))
        # the local degree of F_j + 1 = |u|^n1 + |v|^n2 is its Euler ratio (x . grad F) / (F + 1)
        lx, ly = cj * (wx - xj) + sj * (wy - yj), -sj * (wx - xj) + cj * (wy - yj)
        fu, fv = abs(lx / Aj) ** n1j, abs(ly / Bj) ** n2j
        assert math.isclose(deg, (n1j * fu + n2j * fv) / (fu + fv), rel_tol=1e-10)
        checked += 1
    assert checked > 500


def test_directional_derivatives_match_differences():
    rng = np.random.default_rng(12)
    for k in range(400):
        A, B, n1, n2 = _random_shape(rng, k)
        lx, ly = rng.uniform(-1.2, 1.2, 2) * (A, B)
        a = rng.uniform(0.0, 2.0 * math.pi)
        dx, dy = math.cos(a), math.sin(a)
        F, d1, d2 = _dir_derivs_inv(lx, ly, dx, dy, 1.0 / A, 1.0 / B, n1, n2)
        h = 1e-6
        g = lambda s: _grad_local(lx + s * dx, ly + s * dy, A, B, n1, n2)  # noqa: E731
        F0, gx, gy = g(0.0)
        assert F == F0 and math.isclose(d1, gx * dx + gy * dy, rel_tol=1e-12, abs_tol=1e-14)
        fp, fm = g(h), g(-h)
        fd = ((fp[1] - fm[1]) * dx + (fp[2] - fm[2]) * dy) / (2.0 * h)
        assert abs(d2 - fd) <= 1e-5 * (1.0 + abs(fd))


def test_halley_ray_root_against_bisection():
    """m inside, the ray's boundary point by Halley, against 200 bisections of F along the ray;
    from a good and a bad start, and s0 = 0 (from m); m outside gives 0."""
    rng = np.random.default_rng(13)
    for k in range(300):
        A, B, n1, n2 = _random_shape(rng, k)
        th = rng.uniform(-3.0, 3.0)
        c, s = math.cos(th), math.sin(th)
        xc, yc = rng.normal(0.0, 1.0, 2)
        lm = rng.uniform(-0.7, 0.7, 2) * (A, B)  # inside (|u|, |v| < 0.7 and n > 1)
        mx, my = xc + c * lm[0] - s * lm[1], yc + s * lm[0] + c * lm[1]
        a = rng.uniform(0.0, 2.0 * math.pi)
        ux, uy = math.cos(a), math.sin(a)

        def F(t):
            lx, ly = c * (mx + t * ux - xc) + s * (my + t * uy - yc), -s * (mx + t * ux - xc) + c * (my + t * uy - yc)
            return abs(lx / A) ** n1 + abs(ly / B) ** n2 - 1.0

        lo, hi = 0.0, 2.0 * (A + B)
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if F(mid) < 0.0 else (lo, mid)
        for s0 in (0.0, 0.9 * lo, 3.0 * lo):
            r, ok = _ray_root(mx, my, ux, uy, xc, yc, c, s, A, B, n1, n2, s0, 1e-12, 50)
            assert ok and abs(r - lo) <= 1e-9 * (A + B), (k, s0, r, lo)
    # m outside (past the boundary): 0, as a tangency within the tolerance
    r, ok = _ray_root(3.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 2.0, 2.0, 0.0, 1e-12, 50)
    assert ok and r == 0.0


@pytest.mark.parametrize("n1", [4.0, 10.0, 19.67, 25.0])
def test_ray_root_from_the_flat_middle_of_a_blocky_seed(n1):
    """From near the centre line of a blocky seed along its long axis F hardly changes at first
    (F' ~ |u|^(n-1)): Halley's step there is ~2|u|A/(n - 1) however far the boundary is, and must
    not be taken for convergence (it put D next to the chord of deep contacts). The root is the
    end of the seed, |u|^n1 = 1 - |v|^n2, in closed form."""
    A, B, n2 = 0.648, 0.136, 2.06
    for u0 in (0.0, 1e-9, 1e-6, 1e-3, 0.05):
        for v0 in (0.0, 0.3, -0.6):
            end = A * (1.0 - abs(v0) ** n2) ** (1.0 / n1)
            for sign in (1.0, -1.0):
                r, ok = _ray_root(u0 * A, v0 * B, sign, 0.0, 0.0, 0.0, 1.0, 0.0, A, B, n1, n2, 0.0, 1e-10, 50)
                assert ok and r == pytest.approx(end - sign * u0 * A, rel=1e-9), (u0, v0, sign, r)


def test_cubic_first_step_against_the_roots_of_cubics():
    """``_cubic_first``: on f(d) = f0 + f' d + f'' d²/2 + f''' d³/6 with f0 < 0 (the seed inside j),
    the quadratic model's root moved by its one cubic Newton step is far closer to the cubic's root
    (bisection in long double) than the quadratic root itself, in both directions; a NaN f''' or a correction
    beyond 50 % leaves the step as it was."""
    rng = np.random.default_rng(17)
    gained = 0
    for _ in range(400):
        f0 = -(10.0 ** rng.uniform(-6.0, -1.0))
        df0 = rng.normal(0.0, 1.0)
        c2 = 10.0 ** rng.uniform(-1.0, 1.0)
        f3 = rng.normal(0.0, 1.0) * c2
        for sigma in (1.0, -1.0):
            disc = math.sqrt(df0 * df0 - 2.0 * c2 * f0)
            q = (-sigma * df0 + disc) / c2  # the quadratic model's root along sigma
            if abs(f3) * q > 0.1 * c2:
                continue  # outside the regime the correction is for (a small third derivative)
            ld = np.longdouble

            def cubic(x):  # along sigma, x = |d|
                return ld(f0) + ld(sigma * df0) * x + ld(c2) / 2 * x * x + ld(sigma * f3) / 6 * x ** 3

            lo, hi = ld(0.5 * q), ld(1.5 * q)
            if not (cubic(lo) < 0.0 < cubic(hi)):
                continue
            for _ in range(80):  # the cubic's root by bisection in long double
                mid = (lo + hi) / 2
                lo, hi = (mid, hi) if cubic(mid) < 0.0 else (lo, mid)
            root = float((lo + hi) / 2)
            qc = contact._cubic_first(q, sigma, df0, c2, f3)
            floor = 1e-15 * (abs(df0) + disc) / c2  # q's own rounding (its formula cancels)
            assert abs(qc - root) <= 0.2 * abs(q - root) + floor, (f0, df0, c2, f3, sigma)
            gained += 1
    assert gained > 200
    assert contact._cubic_first(0.3, 1.0, 0.1, 1.0, math.nan) == 0.3
    assert contact._cubic_first(0.3, 1.0, 0.1, 1.0, -8.0) == 0.3  # corrected to 1.2: beyond 50 %
    assert contact._cubic_first(0.3, 1.0, 0.1, 1.0, -10.0) == 0.3  # no root of the model near q


def test_cold_crossings_satisfy_both_implicit_functions_to_the_tolerance():
    """The crossings A, B of the cold solve (``_intersection_core``) lie on both boundaries to
    ``tol``: |F_i| and |F_j| at them, in long double, <= tol on random real-exponent pairs, both at
    1e-10 and at 1e-6 (the walk stops on a predicted residual of ``EXIT_PRED_FRAC`` tol, on a small
    step or at |f| <= tol with a polish; each must leave the crossing within tol)."""
    rng = np.random.default_rng(19)
    combos = [("mixed", "mixed"), ("super", "mixed"), ("super", "super"), ("ellipse", "super")]
    pairs = naive.overlapping_pairs(rng, combos, 48, size=1e-3)
    ld = np.longdouble

    def F(px, py, pose, shape):
        c, s = np.cos(ld(pose[2])), np.sin(ld(pose[2]))
        dx, dy = ld(px) - ld(pose[0]), ld(py) - ld(pose[1])
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        return abs(lx / ld(shape[0])) ** ld(shape[2]) + abs(ly / ld(shape[1])) ** ld(shape[3]) - 1

    for tol in (1e-10, 1e-6):
        worst = 0.0
        for pi, si, pj, sj, _, _ in pairs:
            r = contact._intersection_core(pi[0], pi[1], math.cos(pi[2]), math.sin(pi[2]), *si,
                                           pj[0], pj[1], math.cos(pj[2]), math.sin(pj[2]), *sj, tol, 50,
                                           math.nan)
            assert r[0] == 1, (si, sj)
            for px, py in ((r[8], r[9]), (r[10], r[11])):
                worst = max(worst, float(abs(F(px, py, pi, si))), float(abs(F(px, py, pj, sj))))
        assert worst <= tol, (tol, worst)
