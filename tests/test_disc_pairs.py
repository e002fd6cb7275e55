"""The lean disc loop (`solver.disc_pairs._disc_rows`) against the general pair loop
(`solver.forces._pair_rows` with discs_only = False, which takes its disc branch per pair): the
same forces, torques, springs, codes and counts (to rounding: the lean loop is compiled with fused
multiply-adds) on a random packing of discs of three sizes and two materials, with dead seeds,
rolling resistance on and off, both output modes, and an overlap past the deep limit. The lean
loop's rows (c_n, spring) come from the general layout through `Lists.from_state`, as an older
checkpoint resumes, world-vector springs included. (Whole runs through the lean loop: every disc
physics test of test_physics.py and test_engine.py, since the engine takes it for every disc scene
under the linear law.)"""

import numpy as np
import pytest

from solver.broadphase import _build_pairs
from solver.contact import WARM_SIZE
from solver.disc_pairs import _disc_rows
from solver.forces import _gather_pairs, _pair_rows
from solver.state import DISC_ROW, Lists


def _packing(n=120, seed=3):
    rng = np.random.default_rng(seed)
    r = rng.choice([0.002, 0.0025, 0.003], n)
    side = int(np.ceil(np.sqrt(n)))
    k = np.arange(n)
    pos = np.column_stack([(k % side) * 0.0052, (k // side) * 0.0052]) + rng.uniform(-8e-4, 8e-4, (n, 2))
    vel = rng.normal(0, 0.05, (n, 2))
    om = rng.normal(0, 5.0, n)
    mass = 1.2e3 * np.pi * r**2 * 0.004
    inertia = 0.5 * mass * r**2
    mat = rng.integers(0, 2, n)
    alive = np.ones(n, np.uint8)
    alive[rng.choice(n, 6, replace=False)] = 0
    pos[7] = pos[8] + [0.0, 0.6 * (r[7] + r[8])]  # one overlap past the deep limit (20 % of r)
    alive[7] = alive[8] = 1
    return pos, vel, om, r, mass, inertia, mat, alive


def _lists(pos, r, alive, cap=4000):
    n = len(r)
    z = lambda *s: np.zeros(s)  # noqa: E731
    out = (np.zeros(n + 1, np.int64), np.zeros(cap, np.int64), z(cap, 2), z(cap, WARM_SIZE))
    cnt, _ = _build_pairs(n, pos, r, alive, 1e-3, np.zeros(n + 1, np.int64), np.zeros(1, np.int64),
                          z(1, 2), z(1, WARM_SIZE), *out)
    assert cnt > 0
    return out, cnt


@pytest.mark.parametrize("legacy", [False, True])
@pytest.mark.parametrize("has_roll", [False, True])
@pytest.mark.parametrize("direct", [True, False])
def test_lean_disc_loop_matches_the_general_loop(direct, has_roll, legacy):
    pos, vel, om, r, mass, inertia, mat, alive = _packing()
    n = len(r)
    (start, nj, hist0, warm0), cnt = _lists(pos, r, alive)
    rng = np.random.default_rng(9)
    # springs carried from an earlier step: scalar, or world vectors as run directories before the
    # scalar form kept them
    hist0[:cnt, 0] = rng.normal(0, 2e-5, cnt)
    if legacy:
        hist0[:cnt, 1] = rng.normal(0, 2e-5, cnt)
    kn = np.array([[1e4, 2e4], [2e4, 3e4]])
    kt = 2.0 / 7.0 * kn
    zeta = np.array([[0.2, 0.3], [0.3, 0.1]])
    mu = np.array([[0.5, 0.3], [0.3, 0.2]])
    mur = np.array([[0.05, 0.02], [0.02, 0.01]])
    shape = np.column_stack([r, r, np.full(n, 2.0), np.full(n, 2.0)])
    res = {}
    for name in ("general", "lean"):
        hist, warm = hist0.copy(), warm0.copy()
        frc = np.tile([0.0, -1e-3], (n, 1))
        trq = np.full(n, 1e-6)
        ef = np.zeros((len(nj), 5))
        ecode = np.full(len(nj), 9, np.int8)
        if name == "general":
            out = _pair_rows(0, n, pos, np.zeros(n), vel, om, shape, r, np.ones(n, np.uint8), mass,
                             inertia, mat, alive, r.copy(), np.zeros((n, 8)), start, nj, hist, warm,
                             ef, ecode, frc, trq, direct, kn, kt, zeta, mu, mur, 0, 1, 1e-10, 50,
                             1e-5, 1e-5, False, has_roll, 0.2)
            springs = hist[:cnt, 0]
        else:
            # the lean loop's rows (c_n, spring), as a checkpoint of the general layout loads
            lists = Lists.from_state({"nb_start": start, "nb_j": nj[:cnt], "nb_hist": hist[:cnt],
                                      "nb_warm": warm[:cnt], "live_pos": pos, "pair_cap": len(nj),
                                      "wall_cap": 16, "wl_start": np.zeros(n + 1, np.int64),
                                      "wl_w": np.zeros(0, np.int64), "wl_hist": np.zeros((0, 3)),
                                      "wl_warm": np.zeros((0, 4))}, DISC_ROW)
            assert not lists.nb_hist.any()
            warm = lists.nb_warm
            out = _disc_rows(0, n, pos, vel, om, r, mass, inertia, mat, alive, start, nj, warm, ef,
                             ecode, frc, trq, direct, kn, kt, zeta, mu, mur, 1e-5, 1e-5, has_roll,
                             0.2)
            springs = warm[:cnt, 1]
        if not direct:
            _gather_pairs(n, start, nj, ef, ecode, frc, trq)
        res[name] = (out, frc, trq, springs, warm[:cnt, 0], ecode[:cnt], ef[:cnt])
    (og, fg, tg, hg, wg, cg, eg), (ol, fl, tl, hl, wl, cl, el) = res["general"], res["lean"]
    assert og[0] == ol[0] > 50 and og[2] == ol[2] == 0  # contacts, failures
    assert og[3:5] == ol[3:5] and og[3] >= 0  # the same first deep pair reported
    assert np.array_equal(cg, cl) and set(np.unique(cl)) == {0, 1, 4}
    # the lean loop is compiled with fused multiply-adds (solver._jit.FMA): equal to rounding
    assert og[5] == pytest.approx(ol[5], rel=1e-12)
    for g, lean in ((fg, fl), (tg, tl), (hg, hl), (wg, wl)) + (((eg, el),) if not direct else ()):
        assert np.abs(g - lean).max() <= 1e-12 * np.abs(g).max()
    assert np.count_nonzero(hl) > 50  # springs carried in the rows
    assert np.abs(tg).max() > 1e-6  # torques are not trivially zero



def test_tangential_spring_is_rotated_with_its_length_kept_then_limited():
    """`tangential_force` against the law worked by hand: the spring is turned into the new tangent
    plane with its length kept (sign of its tangential part), then grown by v_t dt; the force is
    -k_t u - c_t v_t, scaled to mu F_n when it would exceed it, the spring then set back to match."""
    from solver.forces import tangential_force

    rng = np.random.default_rng(5)
    for _ in range(200):
        u = rng.normal(0, 1e-5, 2)
        a = rng.uniform(0, 2 * np.pi)
        n = np.array([np.cos(a), np.sin(a)])
        t = np.array([-n[1], n[0]])
        vt = rng.normal(0, 0.01) * t
        kt, ct, mu, fn, dt = 3e3, 0.02, 0.4, rng.uniform(0, 0.05), 1e-5
        ftx, fty, ux, uy = tangential_force(u[0], u[1], n[0], n[1], vt[0], vt[1], dt, kt, ct, mu, fn)
        rot = np.sign(u @ t) * np.linalg.norm(u) * t + vt * dt
        f = -kt * rot - ct * vt
        if np.linalg.norm(f) > mu * fn:
            f *= mu * fn / np.linalg.norm(f)
            rot = -(f + ct * vt) / kt
        assert np.allclose([ftx, fty], f, rtol=1e-12, atol=1e-18)
        assert np.allclose([ux, uy], rot, rtol=1e-12, atol=1e-20)
        assert abs(ux * n[0] + uy * n[1]) < 1e-12 * max(np.hypot(ux, uy), 1e-30)
    # a spring exactly along the normal has no tangential part: it is dropped
    ftx, fty, ux, uy = tangential_force(1e-5, 0.0, 1.0, 0.0, 0.0, 0.0, 1e-5, 3e3, 0.0, 0.5, 1.0)
    assert (ux, uy, ftx, fty) == (0.0, 0.0, 0.0, 0.0)


def test_scalar_spring_is_the_turned_vector_spring():
    """`tangential_spring` (the pair loops' scalar spring s along t = (-n_y, n_x)) against
    `tangential_force` (the world vector turned into the new tangent plane with its length kept):
    the same force and the same spring, s t = u, for a spring tangent to the last step's normal
    and a normal turned by up to 60 degrees, slipping or not, forward and backward; and a spring
    stored as a vector (older run directories) is taken as sign(u . t)|u|."""
    from solver.forces import tangential_force, tangential_spring

    rng = np.random.default_rng(11)
    slips = 0
    for _ in range(400):
        a0 = rng.uniform(0, 2 * np.pi)
        a = a0 + rng.uniform(-np.pi / 3, np.pi / 3)
        t0 = np.array([-np.sin(a0), np.cos(a0)])
        n = np.array([np.cos(a), np.sin(a)])
        t = np.array([-n[1], n[0]])
        s0 = rng.normal(0, 1e-5)
        u = s0 * t0
        vr = rng.normal(0, 0.01, 2)
        vt = vr - (vr @ n) * n
        kt, ct, mu, fn, dt = 3e3, 0.02, 0.4, rng.uniform(-0.01, 0.05), 1e-5
        fv = tangential_force(u[0], u[1], n[0], n[1], vt[0], vt[1], dt, kt, ct, mu, fn)
        fs = tangential_spring(s0, 0.0, n[0], n[1], vr[0], vr[1], dt, kt, ct, mu, fn)
        assert np.allclose(fs[:2], fv[:2], rtol=1e-12, atol=1e-18)
        assert np.allclose(fs[2] * t, fv[2:], rtol=1e-12, atol=1e-20)
        slips += np.hypot(*fs[:2]) >= mu * max(fn, 0.0) * (1 - 1e-12)
        # the vector form of the same spring, read from an older history row
        if abs(u[1]) > 0.0:
            fl = tangential_spring(u[0], u[1], n[0], n[1], vr[0], vr[1], dt, kt, ct, mu, fn)
            assert np.allclose(fl, fs, rtol=1e-12, atol=1e-20)
    assert 50 < slips < 350  # both branches of the Coulomb limit were taken


def test_checkpoint_springs_move_between_the_layouts():
    """A checkpoint of the lean loop's rows resumed in the general layouts (a scene changed to
    another normal law, or given a non-disc seed) keeps its springs in hist and, for discs, c_n;
    and back, a world-vector spring turns onto the tangent of its pair's centre line."""
    pos = np.array([[0.0, 0.0], [0.004, 0.003], [0.0, 0.005]])
    start = np.array([0, 2, 2, 2])
    nj = np.array([1, 2])
    rows = np.array([[0.7, 2e-6], [0.9, -3e-6]])  # (c_n, spring)
    base = {"nb_start": start, "nb_j": nj, "live_pos": pos, "pair_cap": 16, "wall_cap": 16,
            "wl_start": np.zeros(4, np.int64), "wl_w": np.zeros(0, np.int64),
            "wl_hist": np.zeros((0, 3)), "wl_warm": np.zeros((0, 4))}
    lean = dict(base, nb_hist=np.zeros((2, 2)), nb_warm=rows)
    one = Lists.from_state(lean, 1)
    assert np.array_equal(one.nb_hist[:2, 0], rows[:, 1]) and not one.nb_hist[:2, 1].any()
    assert np.array_equal(one.nb_warm[:2, 0], rows[:, 0])
    full = Lists.from_state(lean, WARM_SIZE)
    assert np.array_equal(full.nb_hist[:2, 0], rows[:, 1]) and not full.nb_warm.any()
    assert np.array_equal(Lists.from_state(lean, DISC_ROW).nb_warm[:2], rows)
    # world vectors (u_x, u_y): pair 0 has n = (0.8, 0.6), t = (-0.6, 0.8); pair 1 n = (0, 1), t = (-1, 0)
    u = np.array([[-3e-6, 4e-6], [1e-6, 1e-6]])
    back = Lists.from_state(dict(base, nb_hist=u, nb_warm=np.zeros((2, 1))), DISC_ROW)
    assert np.allclose(back.nb_warm[:2, 1], [5e-6, -np.sqrt(2e-12)], rtol=1e-14, atol=0)
    assert not back.nb_warm[:2, 0].any() and not back.nb_hist.any()
