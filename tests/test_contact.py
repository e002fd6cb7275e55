"""solver.contact against independent dense references (tests/naive.py: numpy bisection, shapely)."""

import math

import numpy as np
import pytest

from solver import contact
from solver.contact import (METHOD_IDS, METHODS, NO_FALLBACK, W_HIST1, W_HIST2, WARM_SIZE, _pp_contact,
                            contact_batch, overlap_area_batch)
from tests import naive

RNG_SEED = 20260313


def _angle(a, b):
    return math.degrees(math.acos(min(1.0, max(-1.0, float(np.dot(a, b))))))


@pytest.fixture(scope="module")
def pairs():
    """Seeded random overlapping pairs over all families, overlaps 1e-5 .. 20 % of the smaller size,
    with their high-precision chord reference (only 2-crossing pairs are kept)."""
    fams = naive.FAMILIES
    combos = [(fams[k % 4], fams[(k // 4) % 4]) for k in range(16)]
    return naive.overlapping_pairs(np.random.default_rng(RNG_SEED), combos, 72)


def _stack(pairs):
    return (np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs]),
            np.array([p[2] for p in pairs]), np.array([p[3] for p in pairs]))


def test_method_tables():
    assert set(METHODS) == set(METHOD_IDS) >= {"paper", "intersection", "mtd"}
    assert len(set(METHOD_IDS.values())) == len(METHOD_IDS)
    assert all(v & NO_FALLBACK == 0 for v in METHOD_IDS.values())
    ov, nrm, pt, ok = contact_batch(np.zeros(3), [1, 0.5, 2, 2], [1.2, 0.0, 0.3], [1, 0.5, 4, 4])
    assert ov[0] > 0 and ok[0] and nrm.shape == (1, 2) and pt.shape == (1, 2)
    with pytest.raises(ValueError, match="method"):
        contact_batch(np.zeros(3), [1, 1, 2, 2], np.ones(3), [1, 1, 2, 2], method="gjk")
    with pytest.raises(ValueError, match="pose_j"):
        contact_batch(np.zeros(3), [1, 1, 2, 2], np.ones(2), [1, 1, 2, 2])


def test_disc_analytic():
    rng = np.random.default_rng(1)
    n = 200
    r1 = rng.uniform(0.1, 1.0, n)
    r2 = rng.uniform(0.1, 1.0, n)
    ang = rng.uniform(-np.pi, np.pi, n)
    d = (r1 + r2) * rng.uniform(0.5, 1.2, n)
    pi = np.column_stack([rng.normal(size=n), rng.normal(size=n), rng.uniform(-3, 3, n)])
    pj = np.column_stack([pi[:, 0] + d * np.cos(ang), pi[:, 1] + d * np.sin(ang), rng.uniform(-3, 3, n)])
    si = np.column_stack([r1, r1, np.full(n, 2.0), np.full(n, 2.0)])
    sj = np.column_stack([r2, r2, np.full(n, 2.0), np.full(n, 2.0)])
    exp_ov = np.maximum(r1 + r2 - d, 0.0)
    touching = exp_ov > 0
    for m in METHODS:
        r = contact_batch(pi, si, pj, sj, method=m)
        # the paper has no disc fast path and no fallback: compare where it converged (its failures
        # are measured in test_paper_failure_rate_measured)
        sel = r.code == 1 if m == "paper" else np.ones(n, bool)
        if m == "paper":
            assert sel[touching].mean() > 0.8
        else:
            assert r.ok.all()
        np.testing.assert_allclose(r.overlap[sel], exp_ov[sel], rtol=1e-9, atol=1e-12)
        nrm = np.column_stack([np.cos(ang), np.sin(ang)])
        touching = (exp_ov > 0) & sel
        np.testing.assert_allclose(r.normal[touching], nrm[touching], atol=1e-8)
        if m != "mtd":  # the chord's midpoint: foot of the radical line
            a = (d**2 + r1**2 - r2**2) / (2 * d)
            cross = touching & (d > np.abs(r1 - r2))
            np.testing.assert_allclose(r.point[cross], pi[cross, :2] + a[cross, None] * nrm[cross], atol=1e-8)
    # a disc scene never touches superellipse code: identical answer to the formula, to the last bit
    r = contact_batch(pi, si, pj, sj)
    touching = exp_ov > 0
    dx, dy = pj[:, 0] - pi[:, 0], pj[:, 1] - pi[:, 1]
    np.testing.assert_array_equal(r.overlap[touching], (r1 + r2 - np.sqrt(dx * dx + dy * dy))[touching])


def test_intersection_matches_high_precision_reference(pairs):
    pi, si, pj, sj = _stack(pairs)
    r = contact_batch(pi, si, pj, sj, method="intersection", tol=1e-10)
    assert (r.code == 1).all(), f"codes {r.code}"
    for k, (_, s_i, _, s_j, ref, _) in enumerate(pairs):
        assert r.overlap[k] == pytest.approx(ref["overlap"], rel=1e-6), (k, s_i, s_j)
        assert _angle(r.normal[k], ref["normal"]) < 1e-5
        scale = min(s_i[1], s_j[1])
        assert np.hypot(*(r.point[k] - ref["point"])) < 1e-8 * scale


def test_intersection_matches_shapely_polygons(pairs):
    """The brief's polygon reference: shapely crossings of 8192-gons, bisector, C and D."""
    checked = 0
    for pi, si, pj, sj, ref, frac in pairs:
        if frac < 1e-2:  # polygon faceting error (~1e-7 of the size) dominates tiny overlaps
            continue
        poly = naive.polygon_chord_contact(pi, si, pj, sj)
        if poly is None:
            continue
        r = contact_batch(pi, si, pj, sj)
        assert r.overlap[0] == pytest.approx(poly["overlap"], rel=2e-4)
        assert _angle(r.normal[0], poly["normal"]) < 0.05
        checked += 1
    assert checked >= 10


def test_swapped_order_gives_same_overlap_opposite_normal(pairs):
    pi, si, pj, sj = _stack(pairs)
    for m in METHODS:
        a = contact_batch(pi, si, pj, sj, method=m, tol=1e-12)
        b = contact_batch(pj, sj, pi, si, method=m, tol=1e-12)
        both = (a.code == 1) & (b.code == 1)
        if m != "paper":  # the paper's own failures are measured in test_paper_failure_rate_measured
            assert both.all()
        np.testing.assert_allclose(a.overlap[both], b.overlap[both], rtol=1e-7)
        np.testing.assert_allclose(a.normal[both], -b.normal[both], atol=1e-6)
        if m != "mtd":  # MTD support points are not unique on flat faces
            np.testing.assert_allclose(a.point[both], b.point[both], atol=1e-8)


def test_just_apart_pairs_report_no_contact():
    rng = np.random.default_rng(7)
    rows = []
    for k in range(40):
        si = naive.random_shape(rng, naive.FAMILIES[k % 4])
        sj = naive.random_shape(rng, naive.FAMILIES[(k // 4) % 4])
        gap = min(si[1], sj[1]) * 10 ** rng.uniform(-4, -1)
        rows.append((*naive.place_pair(rng, si, sj, gap), si, sj))
    pi = np.array([r[0] for r in rows])
    pj = np.array([r[1] for r in rows])
    si = np.array([r[2] for r in rows])
    sj = np.array([r[3] for r in rows])
    for m in METHODS:
        r = contact_batch(pi, si, pj, sj, method=m)
        np.testing.assert_array_equal(r.code, 0)
        np.testing.assert_array_equal(r.overlap, 0.0)


def test_mtd_matches_dense_support_reference(pairs):
    for pi, si, pj, sj, _, frac in pairs[::7]:
        depth, nref = naive.mtd_reference(pi, si, pj, sj)
        r = contact_batch(pi, si, pj, sj, method="mtd", tol=1e-12)
        assert r.code[0] == 1
        assert r.overlap[0] == pytest.approx(depth, rel=1e-6, abs=1e-12 * si[0])
        assert _angle(r.normal[0], nref) < 1e-3


def test_mtd_and_chord_agree_as_overlap_vanishes(pairs):
    """research brief §1.2: |CD| / MTD -> 1 and the normals coincide as delta -> 0."""
    for pi, si, pj, sj, ref, frac in pairs:
        if frac > 1e-4:
            continue
        r = contact_batch(pi, si, pj, sj, method="mtd", tol=1e-12)
        assert r.overlap[0] == pytest.approx(ref["overlap"], rel=2e-2)


def test_warm_start_same_as_cold(pairs):
    pi, si, pj, sj = _stack(pairs)
    n = len(pairs)
    for m in ("intersection", "mtd"):
        warm = np.zeros((n, WARM_SIZE))
        cold = contact_batch(pi, si, pj, sj, method=m, tol=1e-12, warm=warm)
        disc = (si[:, 0] == si[:, 1]) & (sj[:, 0] == sj[:, 1]) & (si[:, 2:] == 2).all(1) & (sj[:, 2:] == 2).all(1)
        assert (warm[~disc, 2] != 0).all()  # the disc fast path keeps no warm data
        # small relative motion, as between two DEM steps
        rng = np.random.default_rng(3)
        size = np.minimum(si[:, 1], sj[:, 1])
        pj2 = pj.copy()
        pj2[:, :2] += 1e-4 * size[:, None] * rng.normal(size=(n, 2))
        pj2[:, 2] += 1e-4 * rng.normal(size=n)
        w = contact_batch(pi, si, pj2, sj, method=m, tol=1e-12, warm=warm)
        c = contact_batch(pi, si, pj2, sj, method=m, tol=1e-12)
        assert (w.code == c.code).all()
        live = c.code == 1
        np.testing.assert_allclose(w.overlap[live], c.overlap[live], rtol=1e-7, atol=1e-14)
        np.testing.assert_allclose(w.normal[live], c.normal[live], atol=1e-7)
        if m == "intersection":  # MTD support points are not unique on flat faces
            np.testing.assert_allclose(w.point[live], c.point[live], atol=1e-9)


def test_warm_start_survives_separation_and_stale_data(pairs):
    pi, si, pj, sj, ref, _ = pairs[5]
    warm = np.zeros(WARM_SIZE)
    res = _pp_contact(*pi, *si, *pj, *sj, METHOD_IDS["intersection"], 1e-10, 50, warm)
    assert res[0] == 1 and warm[2] != 0
    far = pj.copy()
    far[:2] += 10.0
    assert _pp_contact(*pi, *si, *far, *sj, METHOD_IDS["intersection"], 1e-10, 50, warm)[0] == 0
    # garbage warm data must not change the answer: stale crossings, a stale MTD angle, an axis
    # that does not separate them, and a stale history of crossings to extrapolate from
    for flags in (3.0, 4.0, 6.0, 8.0, 15.0, 4.0 + W_HIST1, 4.0 + W_HIST1 + W_HIST2):
        warm[:] = 0.7
        warm[:10] = (0.3, 0.31, flags, 2.0, 0.6, -0.8, 0.01, 0.02, 0.5, 0.5)
        res2 = _pp_contact(*pi, *si, *pj, *sj, METHOD_IDS["intersection"], 1e-10, 50, warm)
        assert res2[0] == 1 and res2[1] == pytest.approx(res[1], rel=1e-9)
    warm[:] = 0.0
    warm[:4] = (0.3, 0.31, 3.0, 2.0)
    res3 = _pp_contact(*pi, *si, *pj, *sj, METHOD_IDS["mtd"], 1e-10, 50, warm)
    assert res3[0] in (1, 2)


def test_warm_history_extrapolates_along_a_smooth_motion(pairs):
    """Consecutive warm calls keep the last crossings as history (``W_HIST1``, then ``W_HIST2``) and
    start from their extrapolation: along a smooth relative motion every call still gives the cold
    solve's contact (the Newton solves decide, the history only starts them), and a cold solve
    (after the pair came apart) drops the history."""
    mid = METHOD_IDS["intersection"]
    hist = W_HIST1 | W_HIST2
    checked = 0
    for pi, si, pj, sj, _, depth in pairs[1::5]:
        if np.all(si[2:] == 2.0) and si[0] == si[1] and np.all(sj[2:] == 2.0) and sj[0] == sj[1]:
            continue  # two discs: the analytic path keeps no warm data
        checked += 1
        warm = np.zeros(WARM_SIZE)
        size = min(si[1], sj[1])
        eps = 0.05 * depth  # a path small against the overlap depth, so the pair stays in contact
        seen = set()
        for k in range(12):
            q = pj.copy()
            # j circles a little about its start and turns: a smooth path
            q[0] += eps * size * math.sin(0.3 * k)
            q[1] += eps * size * (1.0 - math.cos(0.3 * k))
            q[2] += 0.1 * eps * k
            res = _pp_contact(*pi, *si, *q, *sj, mid, 1e-10, 50, warm)
            cold = _pp_contact(*pi, *si, *q, *sj, mid, 1e-10, 50, np.zeros(WARM_SIZE))
            assert res[0] == cold[0] == 1
            assert res[1] == pytest.approx(cold[1], rel=1e-8, abs=1e-12 * size)
            assert np.allclose(res[2:4], cold[2:4], atol=1e-7)
            seen.add(int(warm[2]) & hist)
        assert seen >= {0, W_HIST1, hist}
        far = pj.copy()
        far[:2] += 10.0
        assert _pp_contact(*pi, *si, *far, *sj, mid, 1e-10, 50, warm)[0] == 0
        assert _pp_contact(*pi, *si, *pj, *sj, mid, 1e-10, 50, warm)[0] == 1
        assert int(warm[2]) & hist == 0  # the cold solve after the separation kept no history
    assert checked >= 8


def test_paper_failure_rate_measured(pairs, capsys):
    """The published method is the baseline: its failures are counted honestly (code -1, no fallback),
    and where it converges it must give the same geometry as the robust solve."""
    pi, si, pj, sj = _stack(pairs)
    p = contact_batch(pi, si, pj, sj, method="paper", tol=1e-12)
    r = contact_batch(pi, si, pj, sj, method="intersection", tol=1e-12)
    fail = int((p.code == -1).sum())
    missed = int((p.code == 0).sum())  # "no root": the paper would call these apart, all overlap
    good = p.code == 1
    np.testing.assert_allclose(p.overlap[good], r.overlap[good], rtol=1e-6)
    np.testing.assert_allclose(p.normal[good], r.normal[good], atol=1e-6)
    assert set(np.unique(p.code)) <= {-1, 0, 1}
    with capsys.disabled():
        print(f"\n[paper] {len(pairs)} overlapping pairs: {fail} failures (same/one root), "
              f"{missed} missed contacts (no root), {int(good.sum())} correct")


def test_rigid_motion_invariance(pairs):
    pi, si, pj, sj = _stack(pairs[:24])
    alpha = 0.7
    R = np.array([[math.cos(alpha), -math.sin(alpha)], [math.sin(alpha), math.cos(alpha)]])
    shift = np.array([3.0, -2.0])

    def move(p):
        q = p.copy()
        q[:, :2] = p[:, :2] @ R.T + shift
        q[:, 2] += alpha
        return q

    for m in ("intersection", "mtd"):
        a = contact_batch(pi, si, pj, sj, method=m, tol=1e-12)
        b = contact_batch(move(pi), si, move(pj), sj, method=m, tol=1e-12)
        np.testing.assert_allclose(b.overlap, a.overlap, rtol=1e-7)
        np.testing.assert_allclose(b.normal, a.normal @ R.T, atol=1e-7)
        if m == "intersection":  # MTD support points are not unique on flat faces
            np.testing.assert_allclose(b.point, a.point @ R.T + shift, atol=1e-8)


def test_four_crossings_and_containment_are_handled():
    # two long thin ellipses crossing in an X: four crossings
    si = np.array([1.0, 0.2, 2.0, 2.0])
    sj = np.array([1.0, 0.2, 4.0, 4.0])
    pi = np.array([0.0, 0.0, 0.0])
    pj = np.array([0.05, 0.02, 1.3])
    ref = naive.chord_contact(pi, si, pj, sj)
    assert ref["crossings"] == 4
    for m in ("intersection", "mtd"):
        r = contact_batch(pi, si, pj, sj, method=m)
        assert r.ok[0] and r.code[0] in (1, 2)
        assert 0.0 < r.overlap[0] < 2.0 and np.isfinite(r.point).all()
    # a small disc entirely inside a big ellipse: no crossing at all, but deep contact
    r = contact_batch(pi, np.array([1.0, 0.5, 2.0, 2.0]), np.array([0.1, 0.0, 0.0]), np.array([0.1, 0.1, 2.0, 2.0]))
    assert r.ok[0] and r.code[0] == 2 and r.overlap[0] > 0.2


def test_kernel_contract_and_cheap_rejection():
    warm = np.zeros(WARM_SIZE)
    args = (0.0, 0.0, 0.2, 1.0, 0.4, 3.0, 5.0)
    far = (3.0, 0.0, 0.0, 1.0, 0.4, 3.0, 5.0)
    res = _pp_contact(*args, *far, METHOD_IDS["intersection"], 1e-10, 50, warm)
    assert len(res) == 6 and res[0] == 0 and warm[2] == 0
    # inside the bounding circles but apart by the exact bounding rectangles
    box = (0.0, 1.25, 0.0, 1.0, 0.4, 3.0, 5.0)
    for m in METHODS:
        assert _pp_contact(0.0, 0.0, 0.0, 1.0, 0.4, 3.0, 5.0, *box, METHOD_IDS[m], 1e-10, 50, warm)[0] == 0
    near = (1.5, 0.3, 1.0, 0.8, 0.3, 2.0, 6.0)
    for m in METHODS:
        code, ov, nx, ny, px, py = _pp_contact(*args, *near, METHOD_IDS[m] | NO_FALLBACK, 1e-10, 50, np.zeros(WARM_SIZE))
        assert code in (-1, 0, 1)
        if code == 1:
            assert ov > 0 and abs(math.hypot(nx, ny) - 1.0) < 1e-12 and nx > 0


def test_overlap_area_vs_shapely(pairs):
    checked = 0
    for pi, si, pj, sj, ref, frac in pairs:
        if frac < 3e-3:
            continue
        area, chord, ok = overlap_area_batch(pi, si, pj, sj)
        assert ok[0]
        exact = naive.overlap_area(pi, si, pj, sj, n=1 << 15)
        assert area[0] == pytest.approx(exact, rel=1e-4), (si, sj, frac)
        assert chord[0] == pytest.approx(ref["chord"], rel=1e-8)
        checked += 1
    assert checked >= 15


def test_overlap_area_gradient_is_chord_length(pairs):
    """research brief §0.1: d(area)/d(translation of j along n) = -L (energy-consistent chord geometry)."""
    for pi, si, pj, sj, ref, frac in pairs[::6]:
        n = ref["normal"]
        h = 1e-6 * min(si[1], sj[1])
        ap = overlap_area_batch(pi, si, pj + np.r_[h * n, 0.0], sj, tol=1e-14)[0][0]
        am = overlap_area_batch(pi, si, pj - np.r_[h * n, 0.0], sj, tol=1e-14)[0][0]
        assert (am - ap) / (2 * h) == pytest.approx(ref["chord"], rel=1e-3)
    # discs: exact lens area
    r = 1.0
    d = 1.5
    lens = 2 * r * r * math.acos(d / (2 * r)) - 0.5 * d * math.sqrt(4 * r * r - d * d)
    a, L, ok = overlap_area_batch(np.zeros(3), [r, r, 2, 2], [d, 0.0, 0.0], [r, r, 2, 2])
    assert ok[0] and a[0] == pytest.approx(lens, rel=1e-12) and L[0] == pytest.approx(math.sqrt(4 - d * d), rel=1e-12)


def test_contact_module_exports():
    for name in contact.__all__:
        assert hasattr(contact, name)


@pytest.mark.parametrize("shape", [(1.0, 0.5, 2.0, 2.0), (1.0, 0.3, 25.0, 25.0), (0.7, 0.4, 1.3, 9.0)])
def test_chart_parameter_is_exact_smooth_and_invertible(shape):
    """The two-chart boundary parameter: points on F = 0, tangent = finite difference, inverse exact."""
    A, B, n1, n2 = shape
    k1, k2 = contact._kk(n1, n2)
    for tau in np.linspace(-0.9, 4.3, 53):
        x, y, dx, dy = contact._chart(tau, A, B, n1, n2, k1, k2)
        assert abs(abs(x / A) ** n1 + abs(y / B) ** n2 - 1.0) < 1e-13
        h = 1e-6
        xp, yp, _, _ = contact._chart(tau + h, A, B, n1, n2, k1, k2)
        xm, ym, _, _ = contact._chart(tau - h, A, B, n1, n2, k1, k2)
        if min(n1, n2) >= 2:  # tangent continuity (n < 2 tips have unbounded curvature)
            assert (xp - xm) / (2 * h) == pytest.approx(dx, rel=1e-4, abs=1e-6 * A)
            assert (yp - ym) / (2 * h) == pytest.approx(dy, rel=1e-4, abs=1e-6 * B)
        assert abs(math.hypot(dx, dy)) < 10.0 * max(A, B)  # bounded speed, unlike cos^(2/n)
        back = contact._chart_inv(x, y, A, B, n1, n2, k1, k2)
        assert (back - tau) % 4.0 == pytest.approx(0.0, abs=1e-9) or (back - tau) % 4.0 == pytest.approx(4.0, abs=1e-9)


def test_four_crossings_against_the_reference():
    """X-shaped overlaps (four crossings, so two arcs of i lie inside j): the solver takes the arc
    holding the seed, which after the descent from i's support point towards c_j is a local
    minimum of F_j along i's boundary; the naive reference takes the global minimum (module
    docstrings). Where both pick the same crossings the geometry agrees to 1e-6; where they do not
    (the descent stopped in the other arc), the solver's chord is still a chord of the overlap
    (its midpoint inside both seeds) with a positive |CD|, and that happens in a minority of cases."""
    rng = np.random.default_rng(5)
    same = 0
    other = 0
    for _ in range(60):
        a = rng.uniform(0.8, 1.2)
        b = a / rng.uniform(4.0, 6.0)
        n = rng.choice([2.0, 4.0])
        si = np.array([a, b, 2.0, 2.0])
        sj = np.array([rng.uniform(0.8, 1.2), b * rng.uniform(0.8, 1.2), n, n])
        pi = np.array([0.0, 0.0, 0.0])
        pj = np.array([rng.uniform(-0.1, 0.1), rng.uniform(-0.05, 0.05), rng.uniform(0.8, 2.3)])
        ref = naive.chord_contact(pi, si, pj, sj)
        if ref is None or ref["crossings"] != 4:
            continue
        r = contact_batch(pi, si, pj, sj, method="intersection", tol=1e-12)
        assert r.ok[0] and r.code[0] == 1
        if np.allclose(r.point[0], ref["point"], atol=1e-6):
            same += 1
            assert r.overlap[0] == pytest.approx(ref["overlap"], rel=1e-6)
            np.testing.assert_allclose(r.normal[0], ref["normal"], atol=1e-6)
        else:
            other += 1
            m = r.point[0][None, :]
            assert naive.implicit(si, pi, m)[0] < 0.0 and naive.implicit(sj, pj, m)[0] < 0.0
            assert 0.0 < r.overlap[0] < 2.0 * max(si[0], sj[0])
    assert same >= 25 and other <= 0.25 * (same + other), (same, other)
