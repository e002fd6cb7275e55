"""The rational-parameter crossing solve of pairs with a disc or ellipse (``solver.ellipse_pair``):
against the dense reference (tests/naive.py), against the general chart walk it replaces for these
pairs, and at its edges: pairs just apart (separated by the axis it offers, certified by support
values) and pairs it hands back to the general path."""

import math

import numpy as np
import pytest

from solver.contact import W_AXIS, WARM_SIZE, _intersection_core, contact_batch
from solver.ellipse_pair import _ellipse_crossings
from tests import naive

RNG_SEED = 20261225
#: the first of each pair is walked (a disc or an ellipse: the cheaper boundary)
QUARTIC = [("disc", "ellipse"), ("ellipse", "disc"), ("ellipse", "ellipse")]
POWER = [("disc", "super"), ("ellipse", "super"), ("disc", "mixed"), ("ellipse", "mixed")]


@pytest.fixture(scope="module", params=["quartic", "power"])
def pairs(request):
    combos = QUARTIC if request.param == "quartic" else POWER
    return naive.overlapping_pairs(np.random.default_rng(RNG_SEED + len(combos)), combos, 84)


def _args(pw, sw, po, so):
    return (pw[0], pw[1], math.cos(pw[2]), math.sin(pw[2]), sw[0], sw[1],
            po[0], po[1], math.cos(po[2]), math.sin(po[2]), so[0], so[1], so[2], so[3], 1e-10)


def _f_long(shape, pose, p):
    """F of a superellipse at world point p, in long double."""
    c, s = np.longdouble(math.cos(pose[2])), np.longdouble(math.sin(pose[2]))
    dx = np.longdouble(p[0]) - np.longdouble(pose[0])
    dy = np.longdouble(p[1]) - np.longdouble(pose[1])
    lx = abs((c * dx + s * dy) / np.longdouble(shape[0]))
    ly = abs((-s * dx + c * dy) / np.longdouble(shape[1]))
    return float(lx ** np.longdouble(shape[2]) + ly ** np.longdouble(shape[3]) - 1)


def test_crossings_lie_on_both_boundaries_in_order(pairs):
    """Every overlapping pair is decided here; A and B lie on both boundaries (|F| <= tol), they are
    the dense reference's crossings, and w's boundary, counter-clockwise, enters o at A (the chord's
    right normal points from w to o)."""
    for pw, sw, po, so, ref, frac in pairs:
        st, ax, ay, bx, by = _ellipse_crossings(*_args(pw, sw, po, so))
        assert st == 1, (sw, so, frac)
        for p in ((ax, ay), (bx, by)):
            assert abs(_f_long(sw, pw, p)) < 1e-12 and abs(_f_long(so, po, p)) < 1e-10
        A, B = np.array([ax, ay]), np.array([bx, by])
        d_same = np.hypot(*(A - ref["A"])) + np.hypot(*(B - ref["B"]))
        d_swap = np.hypot(*(A - ref["B"])) + np.hypot(*(B - ref["A"]))
        assert min(d_same, d_swap) < 1e-8 * sw[0]  # the reference's crossings
        nx, ny = by - ay, -(bx - ax)
        assert nx * (po[0] - pw[0]) + ny * (po[1] - pw[1]) > 0.0


def test_contacts_match_the_dense_reference_and_the_general_walk(pairs):
    """Overlap, normal and point against the dense chord reference (relative overlap error 1e-6, the
    issue's bound, normal within 1e-7 rad) and against the general chart walk on the same pairs
    (``_intersection_core``, which never takes this solve), far tighter."""
    pw, sw, po, so = (np.array([p[k] for p in pairs]) for k in range(4))
    r = contact_batch(pw, sw, po, so, tol=1e-10, fallback=False)
    assert (r.code == 1).all()
    for k, (a, b, c, d, ref, frac) in enumerate(pairs):
        assert r.overlap[k] == pytest.approx(ref["overlap"], rel=1e-6), (k, frac)
        assert float(np.dot(r.normal[k], ref["normal"])) > math.cos(1e-7)
        g = _intersection_core(a[0], a[1], math.cos(a[2]), math.sin(a[2]), b[0], b[1], b[2], b[3],
                               c[0], c[1], math.cos(c[2]), math.sin(c[2]), d[0], d[1], d[2], d[3], 1e-14, 50,
                               math.nan)
        assert g[0] == 1
        assert r.overlap[k] == pytest.approx(g[1], rel=1e-7, abs=1e-15 * b[0])
        assert abs(r.normal[k, 0] - g[2]) < 1e-8 and abs(r.normal[k, 1] - g[3]) < 1e-8
        assert np.hypot(r.point[k, 0] - g[4], r.point[k, 1] - g[5]) < 1e-10 * b[0]


def test_both_orders_agree(pairs):
    pw, sw, po, so = (np.array([p[k] for p in pairs]) for k in range(4))
    a = contact_batch(pw, sw, po, so, tol=1e-10)
    b = contact_batch(po, so, pw, sw, tol=1e-10)
    np.testing.assert_allclose(a.overlap, b.overlap, rtol=1e-8)
    np.testing.assert_allclose(a.normal, -b.normal, atol=1e-8)
    np.testing.assert_allclose(a.point, b.point, atol=1e-10)


@pytest.mark.parametrize("combos", [QUARTIC, POWER], ids=["quartic", "power"])
def test_pairs_just_apart_are_separated_by_the_offered_axis(combos):
    """Near misses (gap 1e-4 .. 3e-2 of the size): no point of w inside o, and the axis offered
    (o's normal where F_o is least on w) separates them by the dense support values too; the pair is
    reported apart with that axis cached for the warm start, in (i, j) terms for both orders."""
    rng = np.random.default_rng(RNG_SEED + 1)
    offered = 0
    for k in range(80):
        fw, fo = combos[k % len(combos)]
        sw = naive.random_shape(rng, fw)
        so = naive.random_shape(rng, fo)
        gap = min(sw[1], so[1]) * 10 ** rng.uniform(-4, -1.5)
        pw, po = naive.place_pair(rng, sw, so, gap)
        st, ux, uy, _, _ = _ellipse_crossings(*_args(pw, sw, po, so))
        assert st != 1
        for (pa, sa, pb, sb, forward) in ((pw, sw, po, so, True), (po, so, pw, sw, False)):
            warm = np.zeros((1, WARM_SIZE))
            r = contact_batch(pa[None], sa[None], pb[None], sb[None], tol=1e-10, warm=warm)
            assert r.code[0] == 0 and r.overlap[0] == 0.0
            if forward and st == 0 and np.allclose(warm[0, 4:6], [ux, uy]):
                offered += 1  # the offered one (the reverse order may walk the other ellipse)
        if st == 0:
            u = np.array([ux, uy])
            hw = naive.dense_support(sw, pw[2], u)[0]
            ho = naive.dense_support(so, po[2], -u)[0]
            assert float(np.dot(po[:2] - pw[:2], u)) - hw - ho > 0.0
    assert offered >= 64  # most near misses are settled by the offered axis (75 / 80 and 74 / 80 here)


def test_a_disc_inside_an_ellipse_is_handed_back():
    """j wholly inside i (no crossing: every point of i's boundary is outside j, and no axis
    separates them) and i's boundary inside j all round the far side: neither is for this solve; the
    general path decides, the same in both orders."""
    big = np.array([3.0, 1.0, 2.0, 2.0])
    small = np.array([0.4, 0.4, 2.0, 2.0])
    pi = np.array([0.0, 0.0, 0.3])
    pj = np.array([0.5, 0.1, 0.0])
    st_big = _ellipse_crossings(*_args(pi, big, pj, small))[0]
    assert st_big == -1 or st_big == 0  # an axis may be offered; the support test must refuse it
    assert _ellipse_crossings(*_args(pj, small, pi, big))[0] == -1
    r = contact_batch(pi[None], big[None], pj[None], small[None], tol=1e-10)
    s = contact_batch(pj[None], small[None], pi[None], big[None], tol=1e-10)
    assert r.code[0] == s.code[0] != 0
    assert r.overlap[0] == pytest.approx(s.overlap[0], rel=1e-9)


def test_a_flat_seed_pressed_deep_into_a_disc():
    """A flat-sided seed (n1 = 19.7, aspect 1:4.8) pushed end first 0.3 .. 0.5 of its length into a
    disc: D lies at the seed's inner end, and the ray to it starts on the seed's centre line, where
    F changes little along the ray. Halley's step is tiny there however far the boundary is (it
    shrinks like 2 F'/F''), and a solve that stopped on that small step put D next to the chord
    (overlap 0.01 instead of 0.4, in 92 of 554 such pairs). The fast path, the general walk and the
    dense reference agree, in both orders."""
    rng = np.random.default_rng(RNG_SEED + 7)
    disc = np.array([0.9688, 0.9688, 2.0, 2.0])
    bar = np.array([0.648, 0.136, 19.67, 2.06])
    checked = 0
    while checked < 24:
        pw, po = naive.place_pair(rng, disc, bar, -rng.uniform(0.3, 0.5) * bar[0])
        ref = naive.chord_contact(pw, disc, po, bar)
        if ref is None or ref["crossings"] != 2:
            continue
        checked += 1
        r = contact_batch(pw[None], disc[None], po[None], bar[None], tol=1e-10)
        s = contact_batch(po[None], bar[None], pw[None], disc[None], tol=1e-10)
        g = _intersection_core(pw[0], pw[1], math.cos(pw[2]), math.sin(pw[2]), *disc,
                               po[0], po[1], math.cos(po[2]), math.sin(po[2]), *bar, 1e-14, 50, math.nan)
        assert g[0] == 1 and g[1] == pytest.approx(ref["overlap"], rel=1e-6)
        assert r.code[0] == 1 and r.overlap[0] == pytest.approx(ref["overlap"], rel=1e-6)
        assert float(np.dot(r.normal[0], ref["normal"])) > math.cos(1e-7)
        assert s.overlap[0] == pytest.approx(r.overlap[0], rel=1e-8)
        np.testing.assert_allclose(s.normal[0], -r.normal[0], atol=1e-8)
