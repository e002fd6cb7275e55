"""The apart certificate of the warm start (`solver.contact._pp_warm`, ``W_GAP``): a pair kept apart
by its cached separating axis records the gap along it; later calls report "apart" without a
support evaluation while the motion since cannot have closed that gap.

References at the new poses: the gap along the same axis from the closed-form support function
(`solver.shapes.support_function`, itself tested against dense polygons in test_shapes.py), and
shapely's distance between dense polygons of the two seeds (4096-gons). The certificate must never
fire on a pair whose gap has closed (it would hide a contact), and it must fire on most small
motions (else it saves nothing)."""

import math

import numpy as np
import pytest
from shapely.geometry import Polygon

from seedsim.bench_contact import make_pairs
from solver.contact import METHOD_IDS, NOT_HANDLED, W_AXIS, W_GAP, WARM_SIZE, _pp_contact_cs, _pp_warm
from solver.shapes import support_function

MID = METHOD_IDS["intersection"]
TOL = 1e-10


def _polygon(x, y, th, A, B, n1, n2, k=4096):
    t = np.linspace(0.0, 2.0 * np.pi, k, endpoint=False)
    c, s = np.cos(t), np.sin(t)
    lx = A * np.sign(c) * np.abs(c) ** (2.0 / n1)
    ly = B * np.sign(s) * np.abs(s) ** (2.0 / n2)
    ct, st = math.cos(th), math.sin(th)
    return np.column_stack([x + ct * lx - st * ly, y + st * lx + ct * ly])


def _apart_pairs(mix, n, seed):
    """Pairs of the bench mix moved apart along their centre line by 1e-4 .. 3e-2 of the size."""
    pi, si, pj, sj, _ = make_pairs(n, seed, mix)
    rng = np.random.default_rng(seed + 1)
    d = pj[:, :2] - pi[:, :2]
    u = d / np.linalg.norm(d, axis=1)[:, None]
    size = np.minimum(si[:, 1], sj[:, 1])
    gap = size * 10.0 ** rng.uniform(-4.0, math.log10(3e-2), n)
    pj = pj.copy()
    pj[:, :2] += u * (gap + 0.25 * size)[:, None]
    return pi, si, pj, sj, size


def _warm_call(p_i, s_i, p_j, s_j, warm):
    ci, sn_i, cj, sn_j = math.cos(p_i[2]), math.sin(p_i[2]), math.cos(p_j[2]), math.sin(p_j[2])
    return _pp_warm(p_i[0], p_i[1], ci, sn_i, *s_i, p_j[0], p_j[1], cj, sn_j, *s_j, MID, TOL, 50, warm)


@pytest.mark.parametrize("mix", ["seeds", "full"])
def test_gap_certificate_never_hides_a_contact(mix):
    pi, si, pj, sj, size = _apart_pairs(mix, 160, 7)
    rng = np.random.default_rng(3)
    fired = checked = 0
    for k in range(len(pi)):
        warm = np.zeros(WARM_SIZE)
        ci, sn_i = math.cos(pi[k, 2]), math.sin(pi[k, 2])
        cj, sn_j = math.cos(pj[k, 2]), math.sin(pj[k, 2])
        r = _pp_contact_cs(pi[k, 0], pi[k, 1], pi[k, 2], ci, sn_i, *si[k], pj[k, 0], pj[k, 1], pj[k, 2],
                           cj, sn_j, *sj[k], MID, TOL, 50, warm)
        if r[0] != 0 or (int(warm[2]) & W_AXIS) == 0:
            continue  # apart by the bounding circles: no axis cached
        assert _warm_call(pi[k], si[k], pj[k], sj[k], warm)[0] == 0  # the exact test records the gap
        assert int(warm[2]) == W_AXIS | W_GAP and warm[3] > 0.0
        ux, uy = warm[4], warm[5]
        for trial in range(12):
            # moves and turns from a fiftieth of the recorded gap to twice it, and once a whole turn
            g = warm[3] * (0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0)[trial % 7]
            mi = rng.normal(0.0, 0.5 * g, 2)
            mj = rng.normal(0.0, 0.5 * g, 2)
            ti = rng.normal(0.0, 0.5 * g / (si[k, 0] + si[k, 1]))
            tj = rng.normal(0.0, 0.5 * g / (sj[k, 0] + sj[k, 1]))
            if trial == 11:
                ti += 2.0 * np.pi  # the same pose after a full turn: the bound must use the short way
            qi = pi[k] + [mi[0], mi[1], ti]
            qj = pj[k] + [mj[0], mj[1], tj]
            w = warm.copy()
            code = _warm_call(qi, si[k], qj, sj[k], w)[0]
            gap_path = code == 0 and np.array_equal(w, warm)  # apart with nothing recomputed
            exact_gap = ((qj[0] - qi[0]) * ux + (qj[1] - qi[1]) * uy
                         - support_function(si[k], qi[2], np.array([ux, uy]))
                         - support_function(sj[k], qj[2], np.array([-ux, -uy])))
            if gap_path:
                fired += 1
                assert exact_gap > 0.0  # the axis still separates them
                if trial % 4 == 0:
                    pa = Polygon(_polygon(*qi, *si[k]))
                    pb = Polygon(_polygon(*qj, *sj[k]))
                    assert pa.distance(pb) > 0.0
            else:
                assert code in (0, NOT_HANDLED)
            checked += 1
    assert checked > 600
    assert fired > 0.3 * checked  # small motions are decided without a support evaluation


def test_gap_certificate_fires_on_a_resting_pair_and_lets_a_closing_one_through():
    """Two flat ellipses stacked, both tilted by 0.6 rad, with a 1e-5 m gap (their exact boxes
    overlap, so an axis is cached): the pair stays apart by the certificate while j creeps onto i
    by 1e-7 m a step, and the warm start hands the pair on (never "apart") once the gap has closed."""
    s = np.array([3e-3, 1.5e-3, 2.0, 2.0])
    th = 0.6
    up = np.array([-math.sin(th), math.cos(th)])
    p_i = np.array([0.0, 0.0, th])
    warm = np.zeros(WARM_SIZE)

    def place(gap):
        return np.array([*((3e-3 + gap) * up), th])

    p_j = place(1e-5)
    r = _pp_contact_cs(0.0, 0.0, th, math.cos(th), math.sin(th), *s, p_j[0], p_j[1], th, math.cos(th),
                       math.sin(th), *s, MID, TOL, 50, warm)
    assert r[0] == 0 and (int(warm[2]) & W_AXIS) != 0
    assert _warm_call(p_i, s, p_j, s, warm)[0] == 0
    assert int(warm[2]) == W_AXIS | W_GAP
    steps_apart = by_gap = 0
    for step in range(1, 200):
        gap = 1e-5 - step * 1e-7
        w = warm.copy()
        code = _warm_call(p_i, s, place(gap), s, warm)[0]
        if gap > 1e-9:
            assert code == 0
            steps_apart += 1
            by_gap += np.array_equal(w, warm)
        elif gap < -1e-9:
            assert code != 0  # overlapping: never reported apart
            break
    assert steps_apart == 99
    # the recorded gap is refreshed by an exact test each time the creep has used it up (the
    # certificate needs moved < gap), so most steps need no support value
    assert by_gap > 80
