"""The cold ``intersection`` solve walks the cheaper boundary (solver.contact ``_intersection_cold``).

When j's boundary is cheaper to walk than i's (disc/ellipse < integer or half-integer n1 == n2 < any
other shape; ties keep i) the pair (j, i) is solved and mapped back. Checked here on seeded random
pairs of every family pair of both bench mixes (``seedsim.bench_contact.make_pairs``):

- (i, j) and (j, i) give bit-identical overlap and point and exactly opposite normals where the walker
  is swapped (the swapped solve *is* the (j, i) solve), and the swapped result matches the dense
  high-precision reference (tests/naive.py);
- the warm data of a swapped cold solve mean what they mean after an unswapped one (A, B in i's frame
  with the (i, j) crossing orientation, s_C / s_D with the (i, j) meanings, no ``W_TAU``): they agree
  with the unswapped walker's warm data, and a warm call after a small motion gives the cold answer
  at the moved pose within 1e-9 relative;
- the area law is untouched: ``overlap_area_batch`` with or without the contact's warm row, its
  chord against |AB|, its gradient along the swapped normal (dA/ds = -L) and the dense lens area;
- the per-evaluation shortcuts of the walk for the presets' exponents n = 2, 3, 4 (``_chart_g2``,
  ``_powabs_d2_int``) against central differences and closed forms, and the support lower bound
  (``_support_lower``, which gates the exact box and axis tests) against the dense support.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from seedsim.bench_contact import make_pairs
from solver.contact import (W_CHORD, W_TAU, WARM_SIZE, _cross_eval, _cross_eval2, _cross_eval_t,
                            _intersection, _kk, _overlap_area, _powabs_d2_int, _support_lower,
                            _warm_chord, contact_batch, overlap_area_batch)
from solver.shapes import _powabs_d2
from tests import naive

N_PAIRS = 320  # 20 per family pair
TOL = 1e-10


def _rank(shape):
    """The brief's walking-cost rank, written out independently of the kernel: 0 disc or ellipse
    (n1 == n2 == 2), 1 integer or half-integer n1 == n2, 2 any other shape."""
    n1, n2 = shape[:, 2], shape[:, 3]
    half = (n1 == n2) & (2.0 * n1 == np.floor(2.0 * n1))
    return np.where((n1 == 2.0) & (n2 == 2.0), 0, np.where(half, 1, 2))


def _cs(pose):
    return pose[0], pose[1], math.cos(pose[2]), math.sin(pose[2])


def _implicit(shape, pose, p):
    return float(naive.implicit(shape, pose, np.asarray(p, dtype=np.float64)[None, :])[0])


@pytest.fixture(scope="module", params=["seeds", "full"])
def mix_pairs(request):
    pi, si, pj, sj, frac = make_pairs(N_PAIRS, 7, request.param)
    swapped = _rank(sj) < _rank(si)
    return request.param, pi, si, pj, sj, frac, swapped


def test_every_family_pair_is_present_and_swaps_follow_the_rank(mix_pairs):
    mix, pi, si, pj, sj, frac, swapped = mix_pairs
    fam = np.arange(len(pi)) % 16
    for f in range(16):
        assert (fam == f).sum() >= 15
    # the swapped cells are exactly the (expensive i, cheap j) ones: n = 3, 4 against discs and
    # ellipses on the seeds mix; real-n and n1 != n2 shapes against them on the full mix
    fi, fj = fam % 4, fam // 4
    assert np.array_equal(swapped, (fi >= 2) & (fj <= 1))


def test_swapped_walker_gives_bit_identical_results(mix_pairs):
    mix, pi, si, pj, sj, frac, swapped = mix_pairs
    a = contact_batch(pi, si, pj, sj, tol=TOL)
    b = contact_batch(pj, sj, pi, si, tol=TOL)
    assert (a.code == 1).all() and (b.code == 1).all()  # no failure, no fallback
    s = swapped
    assert s.sum() >= 60
    assert np.array_equal(a.overlap[s], b.overlap[s])
    assert np.array_equal(a.point[s], b.point[s])
    assert np.array_equal(a.normal[s], -b.normal[s])
    # the unswapped pairs of different families agree only to the tolerance (different walks), as
    # the geometry's symmetry demands
    other = ~s & (_rank(si) != _rank(sj))
    assert other.sum() >= 60
    np.testing.assert_allclose(a.overlap[other], b.overlap[other], rtol=1e-6)
    np.testing.assert_allclose(a.normal[other], -b.normal[other], atol=1e-8)


def test_swapped_results_match_the_dense_reference(mix_pairs):
    mix, pi, si, pj, sj, frac, swapped = mix_pairs
    r = contact_batch(pi, si, pj, sj, tol=TOL)
    checked = 0
    for k in np.flatnonzero(swapped)[:40]:
        ref = naive.chord_contact(pi[k], si[k], pj[k], sj[k])
        if ref is None or ref["crossings"] != 2:
            continue
        assert r.overlap[k] == pytest.approx(ref["overlap"], rel=1e-6), (k, si[k], sj[k], frac[k])
        assert float(np.dot(r.normal[k], ref["normal"])) > math.cos(1e-7)  # normal from i to j
        scale = min(si[k, 1], sj[k, 1])
        assert np.hypot(*(r.point[k] - ref["point"])) < 1e-8 * scale
        checked += 1
    assert checked >= 30


def test_swapped_warm_data_have_the_unswapped_meaning(mix_pairs):
    mix, pi, si, pj, sj, frac, swapped = mix_pairs
    n = len(pi)
    warm = np.zeros((n, WARM_SIZE))
    r = contact_batch(pi, si, pj, sj, tol=TOL, warm=warm)
    flags = warm[:, 2].astype(int)
    disc = (si[:, 0] == si[:, 1]) & (sj[:, 0] == sj[:, 1]) & (si[:, 2:] == 2).all(1) & (sj[:, 2:] == 2).all(1)
    # a pair with a disc or ellipse walks it by its rational parameter (``solver.ellipse_pair``),
    # which has no chart parameters either; their chord data must mean the same
    rational = ((si[:, 2:] == 2).all(1) | (sj[:, 2:] == 2).all(1)) & ~disc
    assert (rational & ~swapped).sum() >= 20
    assert ((flags[swapped | rational] & W_CHORD) != 0).all()
    assert ((flags[swapped] & W_TAU) == 0).all()  # the taus would be j's chart parameters
    # (the few whose seed it does not find go to the general walk, which leaves its taus)
    assert ((flags[rational] & W_TAU) == 0).mean() > 0.9
    assert ((flags[~swapped & ~disc & ~rational] & W_TAU) != 0).all()
    for k in np.flatnonzero(swapped | rational):
        xi, yi, ci, s_i = _cs(pi[k])
        size = min(si[k, 1], sj[k, 1])
        rot = np.array([[ci, -s_i], [s_i, ci]])
        A = np.array([xi, yi]) + rot @ warm[k, 4:6]
        B = np.array([xi, yi]) + rot @ warm[k, 6:8]
        for p in (A, B):  # both crossings on both boundaries
            assert abs(_implicit(si[k], pi[k], p)) < 1e-8 and abs(_implicit(sj[k], pj[k], p)) < 1e-8
        # (i, j) orientation: the normal from i to j is the right normal of A -> B
        L = np.hypot(*(B - A))
        nrm = np.array([B[1] - A[1], A[0] - B[0]]) / L
        assert np.abs(nrm - r.normal[k]).max() < 1e-9
        m = 0.5 * (A + B)
        assert np.hypot(*(m - r.point[k])) < 1e-12 * size
        # C = m + s_C n on i's boundary, D = m - s_D n on j's
        sc, sd = warm[k, 8], warm[k, 9]
        assert abs(_implicit(si[k], pi[k], m + sc * nrm)) < 1e-8
        assert abs(_implicit(sj[k], pj[k], m - sd * nrm)) < 1e-8
        assert sc + sd == pytest.approx(r.overlap[k], rel=1e-12)
        # the same data as the unswapped walker (i's boundary) stores, to the tolerance
        wu = np.zeros(WARM_SIZE)
        ru = _intersection(*_cs(pi[k]), *si[k], *_cs(pj[k]), *sj[k], TOL, 50, wu, math.nan)
        assert ru[0] == 1
        assert np.abs(wu[4:10] - warm[k, 4:10]).max() < 1e-9 * size
        assert int(wu[2]) == flags[k] | W_TAU


def test_warm_call_after_a_swapped_cold_solve_matches_cold(mix_pairs):
    """At tol 1e-12: at 1e-10 a warm and a cold solve of a shallow pair (overlap ~1e-8 m) differ by
    up to ~6e-9 relative whichever walker stored the warm data (the tolerance, not the swap)."""
    mix, pi, si, pj, sj, frac, swapped = mix_pairs
    TOL = 1e-12
    n = len(pi)
    warm = np.zeros((n, WARM_SIZE))
    contact_batch(pi, si, pj, sj, tol=TOL, warm=warm)
    w0 = warm.copy()
    rng = np.random.default_rng(5)
    size = np.minimum(si[:, 1], sj[:, 1])
    move = np.minimum(1e-4, 0.05 * frac) * size  # as between two DEM steps (the bench's motion)
    pj2 = pj.copy()
    pj2[:, :2] += move[:, None] * rng.normal(size=(n, 2))
    pj2[:, 2] += move / size * rng.normal(size=n)
    w = contact_batch(pi, si, pj2, sj, tol=TOL, warm=warm)
    c = contact_batch(pi, si, pj2, sj, tol=TOL)
    s = swapped
    assert (w.code[s] == 1).all() and (c.code[s] == 1).all()
    np.testing.assert_allclose(w.overlap[s], c.overlap[s], rtol=1e-9, atol=0.0)
    np.testing.assert_allclose(w.normal[s], c.normal[s], rtol=0.0, atol=1e-9)
    assert (np.abs(w.point[s] - c.point[s]).max(1) <= 1e-9 * size[s]).all()
    # the warm start itself held (no silent cold retry), as often as from the unswapped walker's data
    # (either may miss a borderline pair: WARM_ITERS Newton steps from data differing by ~1e-13)
    held = 0
    held_u = 0
    for k in np.flatnonzero(s):
        ws = w0[k].copy()
        rw = _warm_chord(*_cs(pi[k]), *si[k], *_cs(pj2[k]), *sj[k], TOL, 50, ws)
        wu = np.zeros(WARM_SIZE)
        _intersection(*_cs(pi[k]), *si[k], *_cs(pj[k]), *sj[k], TOL, 50, wu, math.nan)
        ru = _warm_chord(*_cs(pi[k]), *si[k], *_cs(pj2[k]), *sj[k], TOL, 50, wu)
        held_u += ru[0] == 1
        if rw[0] == 1:
            held += 1
            assert rw[1] == pytest.approx(c.overlap[k], rel=1e-9)
            if ru[0] == 1:
                assert rw[1] == pytest.approx(ru[1], rel=1e-9)
    assert held >= 0.95 * s.sum() and held >= held_u - 2


def test_area_law_is_untouched_on_swapped_pairs(mix_pairs):
    mix, pi, si, pj, sj, frac, swapped = mix_pairs
    s = np.flatnonzero(swapped)
    warm = np.zeros((len(pi), WARM_SIZE))
    r = contact_batch(pi, si, pj, sj, tol=TOL, warm=warm)
    area, chord, ok = overlap_area_batch(pi[s], si[s], pj[s], sj[s])
    assert ok.all()
    for q, k in enumerate(s):
        # the same warm array as the contact may be passed (only its MTD part is read)
        wk = warm[k].copy()
        c1, a1, l1 = _overlap_area(*pi[k], *si[k], *pj[k], *sj[k], 1e-12, 50, wk)
        c0, a0, l0 = _overlap_area(*pi[k], *si[k], *pj[k], *sj[k], 1e-12, 50, np.zeros(WARM_SIZE))
        assert c1 == c0 == 1
        assert a1 == pytest.approx(a0, rel=1e-12) and a1 == pytest.approx(area[q], rel=1e-12)
        # its chord is the contact's |AB| (i's walk in the area, the swapped walk in the contact)
        A, B = warm[k, 4:6], warm[k, 6:8]
        assert chord[q] == pytest.approx(np.hypot(*(B - A)), rel=1e-7)
    # dA/ds along the swapped contact normal (j moved along n) is -L: the normal is the area law's
    deep = [q for q, k in enumerate(s) if frac[k] > 1e-2][:12]
    assert len(deep) >= 8
    for q in deep:
        k = s[q]
        h = 1e-7 * min(si[k, 1], sj[k, 1])
        dp = np.r_[h * r.normal[k], 0.0]
        ap = overlap_area_batch(pi[k], si[k], pj[k] + dp, sj[k], tol=1e-14)[0][0]
        am = overlap_area_batch(pi[k], si[k], pj[k] - dp, sj[k], tol=1e-14)[0][0]
        assert (ap - am) / (2.0 * h) == pytest.approx(-chord[q], rel=1e-5)
    # and the area itself against the dense lens (polygon faceting limits this to deeper pairs)
    for q in deep[:4]:
        k = s[q]
        assert area[q] == pytest.approx(naive.overlap_area(pi[k], si[k], pj[k], sj[k], n=1 << 15), rel=1e-4)


def test_walk_fast_paths_for_the_preset_exponents_match_differences():
    """n1 == n2 = 2, 3, 4 on both sides (the chart's one-division derivatives, F_j's derivatives by
    multiplication): point and f bit for bit as the first-order evaluation, f'' and the point's
    second derivative against central differences of the first derivatives, degree = n."""
    rng = np.random.default_rng(21)
    checked = 0
    for k in range(450):
        ni, nj = (2.0, 3.0, 4.0)[k % 3], (2.0, 3.0, 4.0)[(k // 3) % 3]
        Ai, Bi, Aj, Bj = rng.uniform(1.0, 3.0, 4)
        xi, yi, xj, yj = rng.normal(0.0, 1.0, 4)
        ti, tj = rng.uniform(-3.0, 3.0, 2)
        k1, k2 = _kk(ni, ni)
        assert k1 == k2 == pytest.approx(2.0 ** (-1.0 / ni), rel=1e-15)
        tau = rng.uniform(0.0, 4.0)
        if abs(tau - round(2.0 * tau) / 2.0) < 1e-3:
            continue  # the chart's pieces join at the half units: differences straddle them
        args = (xi, yi, math.cos(ti), math.sin(ti), Ai, Bi, ni, ni, k1, k2,
                xj, yj, math.cos(tj), math.sin(tj), Aj, Bj, nj, nj)
        f, df, d2, wx, wy, wdx, wdy, wddx, wddy, deg = _cross_eval2(tau, *args)
        f0, df0, wx0, wy0 = _cross_eval(tau, *args)
        assert (f, wx, wy) == (f0, wx0, wy0) and math.isclose(df, df0, rel_tol=1e-12, abs_tol=1e-12)
        assert deg == nj
        h = 1e-6
        fd = (_cross_eval(tau + h, *args)[1] - _cross_eval(tau - h, *args)[1]) / (2.0 * h)
        assert abs(d2 - fd) <= 1e-5 * (1.0 + abs(fd))
        tp, tm = _cross_eval_t(tau + h, *args)[4:], _cross_eval_t(tau - h, *args)[4:]
        assert abs(wddx - (tp[0] - tm[0]) / (2.0 * h)) <= 1e-5 * (1.0 + abs(wddx))
        assert abs(wddy - (tp[1] - tm[1]) / (2.0 * h)) <= 1e-5 * (1.0 + abs(wddy))
        checked += 1
    assert checked > 400


def test_integer_power_derivatives_closed_form():
    for n in (3.0, 4.0):
        for u in np.r_[np.linspace(-1.3, 1.3, 101), 0.0, 1e-300, -1e-300]:
            p, d, dd = _powabs_d2_int(u, n)
            p0, d0, _ = _powabs_d2(u, n)
            assert (p, d) == (p0, d0)  # bit for bit as the general path
            au = abs(u)
            assert p == pytest.approx(au ** n, rel=1e-15, abs=0.0)
            assert d == pytest.approx(n * au ** (n - 1.0) * np.sign(u), rel=1e-15, abs=0.0)
            assert dd == pytest.approx(n * (n - 1.0) * au ** (n - 2.0), rel=1e-15, abs=0.0)


@pytest.mark.parametrize("shape", [(2.0, 1.0, 2.0, 2.0), (2.0, 1.0, 3.0, 3.0), (1.5, 1.0, 4.0, 4.0),
                                   (2.0, 0.6, 25.0, 25.0), (1.0, 0.7, 1.4, 1.4), (2.0, 1.0, 2.5, 6.0)])
def test_support_lower_bound_is_a_lower_bound(shape):
    """``_support_lower`` <= the dense support value in every direction (so a test it passes the
    exact one passes too), and equal to it for an ellipse."""
    rng = np.random.default_rng(22)
    A, B, n1, n2 = shape
    for a in rng.uniform(0.0, 2.0 * np.pi, 24):
        d = (math.cos(a), math.sin(a))
        h, _ = naive.dense_support(np.array(shape), 0.0, d)
        lo = _support_lower(A, B, n1, n2, d[0], d[1])
        assert lo <= h * (1.0 + 1e-12)
        if n1 == n2 == 2.0:
            assert lo == pytest.approx(h, rel=1e-9)
        else:
            assert lo >= 0.5 * h  # a useful bound, not a trivial one
