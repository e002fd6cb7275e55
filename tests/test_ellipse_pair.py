"""The quartic crossing solve of disc and ellipse pairs (``solver.ellipse_pair``) against the dense
reference (tests/naive.py), against the general chart walk it replaces for these pairs, and at its
edges: pairs just apart and pairs it hands back to the general path."""

import math

import numpy as np
import pytest

from solver.contact import _intersection_core, contact_batch
from solver.ellipse_pair import _ellipse_crossings
from tests import naive

RNG_SEED = 20261225
COMBOS = [("disc", "ellipse"), ("ellipse", "disc"), ("ellipse", "ellipse")]


@pytest.fixture(scope="module")
def pairs():
    return naive.overlapping_pairs(np.random.default_rng(RNG_SEED), COMBOS, 90)


def _args(pi, si, pj, sj):
    return (pi[0], pi[1], math.cos(pi[2]), math.sin(pi[2]), si[0], si[1],
            pj[0], pj[1], math.cos(pj[2]), math.sin(pj[2]), sj[0], sj[1], 1e-10)


def _f_long(shape, pose, p):
    """F of an ellipse at world point p, in long double."""
    c, s = np.longdouble(math.cos(pose[2])), np.longdouble(math.sin(pose[2]))
    dx = np.longdouble(p[0]) - np.longdouble(pose[0])
    dy = np.longdouble(p[1]) - np.longdouble(pose[1])
    lx = (c * dx + s * dy) / np.longdouble(shape[0])
    ly = (-s * dx + c * dy) / np.longdouble(shape[1])
    return float(lx * lx + ly * ly - 1)


def test_crossings_lie_on_both_boundaries_in_order(pairs):
    """Every overlapping pair is decided by the quartic; A and B lie on both ellipses to rounding, and
    i's boundary, counter-clockwise, enters j at A (the arc A -> B through i's deepest point is the one
    inside j: its middle is inside j)."""
    for pi, si, pj, sj, ref, frac in pairs:
        ok, ax, ay, bx, by = _ellipse_crossings(*_args(pi, si, pj, sj))
        assert ok, (si, sj, frac)
        for p in ((ax, ay), (bx, by)):
            assert abs(_f_long(si, pi, p)) < 1e-12 and abs(_f_long(sj, pj, p)) < 1e-12
        A, B = np.array([ax, ay]), np.array([bx, by])
        d_same = np.hypot(*(A - ref["A"])) + np.hypot(*(B - ref["B"]))
        d_swap = np.hypot(*(A - ref["B"])) + np.hypot(*(B - ref["A"]))
        assert min(d_same, d_swap) < 1e-9 * si[0]  # the reference's crossings
        # CCW from A to B is the right-hand sense about i's centre: the chord's right normal points into j
        nx, ny = by - ay, -(bx - ax)
        assert nx * (pj[0] - pi[0]) + ny * (pj[1] - pi[1]) > 0.0


def test_contacts_match_the_dense_reference_and_the_general_walk(pairs):
    """Overlap, normal and point against the dense chord reference (relative overlap error 1e-6, the
    issue's bound, normal within 1e-7 rad) and against the general chart walk on the same pairs
    (``_intersection_core``, which never takes the quartic), far tighter."""
    pi, si, pj, sj = (np.array([p[k] for p in pairs]) for k in range(4))
    r = contact_batch(pi, si, pj, sj, tol=1e-10, fallback=False)
    assert (r.code == 1).all()
    for k, (a, b, c, d, ref, frac) in enumerate(pairs):
        assert r.overlap[k] == pytest.approx(ref["overlap"], rel=1e-6), (k, frac)
        assert float(np.dot(r.normal[k], ref["normal"])) > math.cos(1e-7)
        g = _intersection_core(a[0], a[1], math.cos(a[2]), math.sin(a[2]), b[0], b[1], 2.0, 2.0,
                               c[0], c[1], math.cos(c[2]), math.sin(c[2]), d[0], d[1], 2.0, 2.0, 1e-14, 50,
                               math.nan)
        assert g[0] == 1
        assert r.overlap[k] == pytest.approx(g[1], rel=1e-8, abs=1e-15 * b[0])
        assert abs(r.normal[k, 0] - g[2]) < 1e-9 and abs(r.normal[k, 1] - g[3]) < 1e-9
        assert np.hypot(r.point[k, 0] - g[4], r.point[k, 1] - g[5]) < 1e-11 * b[0]


def test_both_orders_agree(pairs):
    pi, si, pj, sj = (np.array([p[k] for p in pairs]) for k in range(4))
    a = contact_batch(pi, si, pj, sj, tol=1e-10)
    b = contact_batch(pj, sj, pi, si, tol=1e-10)
    np.testing.assert_allclose(a.overlap, b.overlap, rtol=1e-9)
    np.testing.assert_allclose(a.normal, -b.normal, atol=1e-9)
    np.testing.assert_allclose(a.point, b.point, atol=1e-11)


def test_pairs_just_apart_are_left_to_the_general_path():
    """No point of i's boundary inside j: the quartic finds no seed and hands the pair back (the
    general path then finds the separating axis that the warm start caches); reported apart."""
    rng = np.random.default_rng(RNG_SEED + 1)
    for k in range(60):
        si = naive.random_shape(rng, COMBOS[k % 3][0])
        sj = naive.random_shape(rng, COMBOS[k % 3][1])
        gap = min(si[1], sj[1]) * 10 ** rng.uniform(-4, -1.5)
        pi, pj = naive.place_pair(rng, si, sj, gap)
        assert not _ellipse_crossings(*_args(pi, si, pj, sj))[0]
        r = contact_batch(pi[None], si[None], pj[None], sj[None], tol=1e-10)
        assert r.code[0] == 0 and r.overlap[0] == 0.0


def test_a_disc_inside_an_ellipse_is_handed_back():
    """j wholly inside i (no crossing: every point of i's boundary is outside j) and i's boundary
    inside j all round the far side: neither is a chord for the quartic; the general path decides."""
    big = np.array([3.0, 1.0, 2.0, 2.0])
    small = np.array([0.4, 0.4, 2.0, 2.0])
    pi = np.array([0.0, 0.0, 0.3])
    pj = np.array([0.5, 0.1, 0.0])
    assert not _ellipse_crossings(*_args(pi, big, pj, small))[0]
    assert not _ellipse_crossings(*_args(pj, small, pi, big))[0]
    r = contact_batch(pi[None], big[None], pj[None], small[None], tol=1e-10)
    s = contact_batch(pj[None], small[None], pi[None], big[None], tol=1e-10)
    assert r.code[0] == s.code[0]
    assert r.overlap[0] == pytest.approx(s.overlap[0], rel=1e-9)
