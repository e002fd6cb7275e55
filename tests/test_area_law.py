"""The area-based normal force law (NORMAL_AREA) and the energy drift of both normal laws.

References: research brief superellipse-dem.md §0.1 (U(A_ov) -> F = U'(A) L n at the chord
midpoint), Feng, Han & Owen 2012 (energy-conserving 2D contact); `solver.forces` docstring for
the stiffness k_A = 3 kn / (16 R* delta_ref). The force is checked against -dU/dx by central
differences of U = k_A A_ov^2 / 2 with A_ov from `solver.contact.overlap_area_batch` (itself
checked against shapely in tests/test_contact.py), its line against shapely's boundary crossings,
and the engine's energy against kinetic + contact potentials computed here from the frames.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from shapely.geometry import Polygon

from solver.contact import contact_batch, overlap_area_batch
from solver.engine import simulate
from solver.model import NORMAL_AREA, NORMAL_LINEAR, WALL_ARC, WALL_ELLIPSE_ARC, WALL_SEGMENT

from test_engine_scenes import make_model, shape_props

KN = 1e4

PAIRS = [  # (shape_i, shape_j, pose_i, pose_j)
    ([0.004, 0.002, 2.0, 2.0], [0.004, 0.002, 2.0, 2.0], [0.0, 0.0, 0.3], [0.0062, 0.0015, 1.1]),
    ([0.004, 0.002, 4.0, 4.0], [0.003, 0.0015, 4.0, 4.0], [0.0, 0.0, -0.4], [0.0058, 0.001, 0.7]),
    ([0.004, 0.002, 2.0, 4.0], [0.0025, 0.0025, 2.0, 2.0], [0.0, 0.0, 0.9], [0.0015, 0.0035, 0.0]),
    ([0.0045, 0.0015, 3.0, 2.5], [0.004, 0.002, 4.0, 4.0], [0.0, 0.0, 1.9], [-0.002, 0.0031, 0.2]),
]


def _k_area(kn, si, sj):
    """k_A = 3 kn / (16 R* delta_ref), written out independently of solver.forces."""
    from solver.shapes import area

    ri = math.sqrt(float(area(np.array([si]))[0]) / math.pi)
    rj = math.sqrt(float(area(np.array([sj]))[0]) / math.pi)
    rs = ri * rj / (ri + rj)
    dref = 0.1 * min(si[0], si[1], sj[0], sj[1])
    return 3.0 * kn / (16.0 * rs * dref)


def _U(ka, pi, si, pj, sj):
    a, _, ok = overlap_area_batch(np.array([pi]), si, np.array([pj]), sj, tol=1e-14)
    assert ok[0]
    return 0.5 * ka * a[0] ** 2


def _poly(pose, shape, n=4000):
    x, y, th = pose
    A, B, n1, n2 = shape
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    c, s = np.cos(t), np.sin(t)
    lx = A * np.sign(c) * np.abs(c) ** (2 / n1)
    ly = B * np.sign(s) * np.abs(s) ** (2 / n2)
    return Polygon(np.c_[x + np.cos(th) * lx - np.sin(th) * ly, y + np.sin(th) * lx + np.cos(th) * ly])


@pytest.mark.parametrize("k", range(len(PAIRS)))
def test_area_force_is_minus_grad_of_the_area_potential(k):
    from solver.forces import area_pair_force

    si, sj, pi, pj = (np.array(v, dtype=float) for v in PAIRS[k])
    ka = _k_area(KN, si, sj)
    r = area_pair_force(np.array([pi]), si, np.array([pj]), sj, KN, tol=1e-13)
    assert r["code"][0] == 1 and r["area"][0] > 0
    assert r["ka"][0] == pytest.approx(ka, rel=1e-12)
    F = r["force_i"][0]
    h = 1e-8
    grads = []
    for which, q in [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2)]:
        pp = [pi.copy(), pj.copy()]
        pm = [pi.copy(), pj.copy()]
        hh = h if q < 2 else h / 0.003
        pp[which][q] += hh
        pm[which][q] -= hh
        grads.append((_U(ka, pp[0], si, pp[1], sj) - _U(ka, pm[0], si, pm[1], sj)) / (2 * hh))
    g = np.array(grads)
    fmag = np.hypot(*F)
    # force on i, force on j = -force on i (equal and opposite), both torques
    np.testing.assert_allclose(F, -g[0:2], rtol=0, atol=2e-5 * fmag)
    np.testing.assert_allclose(-F, -g[3:5], rtol=0, atol=2e-5 * fmag)
    assert r["torque_i"][0] == pytest.approx(-g[2], abs=2e-5 * fmag * 0.003)
    assert r["torque_j"][0] == pytest.approx(-g[5], abs=2e-5 * fmag * 0.003)
    # the elastic energy reported is U
    assert r["energy"][0] == pytest.approx(_U(ka, pi, si, pj, sj), rel=1e-8)


@pytest.mark.parametrize("k", range(len(PAIRS)))
def test_area_force_line_is_the_chord_geometry(k):
    """Direction: perpendicular to AB (shapely's boundary crossings), pointing i -> j; the line of
    action passes through the chord midpoint; equals the intersection method's chord normal."""
    from solver.forces import area_pair_force

    si, sj, pi, pj = (np.array(v, dtype=float) for v in PAIRS[k])
    r = area_pair_force(np.array([pi]), si, np.array([pj]), sj, KN)
    F = r["force_i"][0]
    n = -F / np.hypot(*F)
    P, Q = _poly(pi, si), _poly(pj, sj)
    pts = P.exterior.intersection(Q.exterior)
    xy = np.array([[g.x, g.y] for g in pts.geoms])
    assert len(xy) == 2
    ab = xy[1] - xy[0]
    m = xy.mean(axis=0)
    assert abs(n @ ab) / np.hypot(*ab) < 2e-3
    assert n @ (pj[:2] - pi[:2]) > 0
    # line of action through m: torque on i about its centre is (m - c_i) x F
    tq = (m[0] - pi[0]) * F[1] - (m[1] - pi[1]) * F[0]
    assert r["torque_i"][0] == pytest.approx(tq, abs=2e-3 * np.hypot(*F) * si[0])
    c = contact_batch(np.array([pi]), si, np.array([pj]), sj, method="intersection")
    np.testing.assert_allclose(n, c.normal[0], atol=1e-9)
    # chord length equals |AB| and the lens area equals shapely's
    assert r["chord"][0] == pytest.approx(np.hypot(*ab), rel=2e-3)
    assert r["area"][0] == pytest.approx(P.intersection(Q).area, rel=2e-3)


def test_disc_area_force_matches_linear_at_reference_overlap():
    """Two equal discs: F = (16/3) k_A R* delta^2 for small delta, = kn delta at delta_ref = 0.1 R."""
    from solver.forces import area_pair_force

    R = 0.003
    s = np.array([R, R, 2.0, 2.0])
    for delta in (0.3e-4, 0.1 * R):
        r = area_pair_force(np.array([[0.0, 0.0, 0.0]]), s, np.array([[2 * R - delta, 0.0, 0.0]]), s, KN)
        ka = 3 * KN / (16 * (R / 2) * 0.1 * R)
        a, L, _ = overlap_area_batch(np.zeros(3), s, [2 * R - delta, 0.0, 0.0], s)
        assert -r["force_i"][0, 0] == pytest.approx(ka * a[0] * L[0], rel=1e-9)
        assert -r["force_i"][0, 0] == pytest.approx(16 / 3 * ka * R / 2 * delta**2, rel=0.05)
    assert -r["force_i"][0, 0] == pytest.approx(KN * 0.1 * R, rel=0.05)


# ------------------------------------------------------------------------------------ engine
def _pair_potential(law, f, shape, kn):
    """Elastic energy of the overlapping pairs of a frame: linear 1/2 kn |CD|^2, area 1/2 k_A A^2."""
    n = len(f.pos)
    iu, ju = np.triu_indices(n, 1)
    pose = np.c_[f.pos, f.theta]
    if law == NORMAL_LINEAR:
        c = contact_batch(pose[iu], shape[iu], pose[ju], shape[ju], method="intersection")
        ov = np.where(c.code > 0, c.overlap, 0.0)
        return 0.5 * kn * float((ov**2).sum())
    a, _, ok = overlap_area_batch(pose[iu], shape[iu], pose[ju], shape[ju], tol=1e-12)
    assert ok.all()
    ka = np.array([_k_area(kn, shape[i], shape[j]) for i, j in zip(iu, ju)])
    return 0.5 * float((ka * a**2).sum())


def _wall_potential(law, f, shape, walls, kn):
    """Elastic energy of the wall contacts: linear 1/2 kn delta^2 (solver.walls overlap); area
    1/2 k_A A_cap^2 with A_cap the part of the seed beyond the segment's line (shapely) and
    k_A = 3 kn / (16 r delta_ref) (flat wall: R* = r)."""
    from solver.shapes import area
    from solver.walls import wall_contact_batch

    if not walls:
        return 0.0
    e = 0.0
    pose = np.c_[f.pos, f.theta]
    for w in walls:
        params = np.zeros(8)
        params[: len(w) - 1] = w[1:]
        if law == NORMAL_LINEAR:
            overlap, _, _, ok = wall_contact_batch(pose, shape, w[0], params)
            assert ok.all()
            e += 0.5 * kn * float((np.clip(overlap, 0.0, None) ** 2).sum())
            continue
        if w[0] == WALL_ELLIPSE_ARC:  # full ellipses here, axis-aligned (M along x)
            c = np.array(w[1:3], dtype=float)
            a_, b_ = float(w[3]), float(w[5]) * float(w[3])
            for k in range(len(pose)):
                seed = _poly(pose[k], shape[k])
                q = pose[k, :2] - c
                inside = (q[0] / a_) ** 2 + (q[1] / b_) ** 2 < 1.0
                ell = _ellipse_poly(c, a_, b_)
                a = seed.difference(ell).area if inside else seed.intersection(ell).area
                if a > 0:
                    r = math.sqrt(float(area(shape[k][None, :])[0]) / math.pi)
                    R = b_ * b_ / a_
                    rs = min(r * R / (R - r), 8 * r) if (inside and R > r) else (8 * r if inside else r)
                    ka = 3.0 * kn / (16.0 * rs * 0.1 * min(shape[k, 0], shape[k, 1]))
                    e += 0.5 * ka * a * a
            continue
        if w[0] == WALL_ARC:  # full circles here: the part of the seed beyond the circle
            c = np.array(w[1:3], dtype=float)
            R = float(w[3])
            for k in range(len(pose)):
                seed = _poly(pose[k], shape[k])
                inside = np.hypot(*(pose[k, :2] - c)) < R
                a = _beyond_circle(seed, c, R, inside)
                if a > 0:
                    r = math.sqrt(float(area(shape[k][None, :])[0]) / math.pi)
                    rs = r * R / (R - r) if inside else r
                    ka = 3.0 * kn / (16.0 * rs * 0.1 * min(shape[k, 0], shape[k, 1]))
                    e += 0.5 * ka * a * a
            continue
        p0 = np.array(w[1:3], dtype=float)
        p1 = np.array(w[3:5], dtype=float)
        t = (p1 - p0) / np.hypot(*(p1 - p0))
        nrm = np.array([-t[1], t[0]])
        for k in range(len(pose)):
            side = -np.sign((pose[k, :2] - p0) @ nrm) * nrm  # from the centre towards the wall
            far = Polygon([p0 - t, p1 + t, p1 + t + side, p0 - t + side])
            a = _poly(pose[k], shape[k]).intersection(far).area
            if a > 0:
                r = math.sqrt(float(area(shape[k][None, :])[0]) / math.pi)
                ka = 3.0 * kn / (16.0 * r * 0.1 * min(shape[k, 0], shape[k, 1]))
                e += 0.5 * ka * a * a
    return e


def _circle(c, R, n=20000):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return Polygon(np.c_[c[0] + R * np.cos(t), c[1] + R * np.sin(t)])


def _ellipse_poly(c, a, b, n=20000):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return Polygon(np.c_[c[0] + a * np.cos(t), c[1] + b * np.sin(t)])


def _beyond_circle(seed, c, R, inside):
    """Area [m^2] of the seed polygon outside the circle (seed centre inside: a drum) or inside it
    (a wheel), by shapely."""
    disc = _circle(c, R)
    return seed.difference(disc).area if inside else seed.intersection(disc).area


def _drift(law, pos, vel, shape, theta=None, omega=None, walls=(), dt=1e-6, duration=0.01,
           out=2e-4, gravity=(0.0, 0.0)):
    shape = np.asarray(shape, dtype=float).reshape(-1, 4)
    if shape.shape[0] == 1:
        shape = np.tile(shape, (len(pos), 1))
    m = make_model(pos, vel=vel, theta=theta, omega=omega, shape=shape, walls=list(walls), e=1.0,
                   mu=0.0, gravity=gravity, kn=KN, dt=dt, duration=duration,
                   output_interval=out, normal_law=law, domain=(-0.1, -0.1, 0.1, 0.1))
    frames = []
    t0 = time.process_time()
    res = simulate(m, on_frame=frames.append, checkpoint_every_frame=False)
    cpu = time.process_time() - t0
    assert res.status == "finished", res.message
    mass, inertia = shape_props(shape)
    E = []
    for f in frames:
        ke = 0.5 * (mass * (f.vel**2).sum(1)).sum() + 0.5 * (inertia * f.omega**2).sum()
        ke -= float((mass * (f.pos @ np.asarray(gravity))).sum())  # + m g h
        E.append(ke + _pair_potential(law, f, shape, KN) + _wall_potential(law, f, shape, walls, KN))
    E = np.array(E)
    return float(np.abs(E / E[0] - 1).max()), float(E[-1] / E[0] - 1), res, cpu


COLLISIONS = [  # (shape, pos, vel, theta, omega)
    ([0.004, 0.002, 2.0, 2.0], [[-0.0045, 0.0], [0.0045, 0.0012]], [[0.5, 0.0], [-0.5, 0.0]], [0.6, 2.1], [0.0, 20.0]),
    ([0.004, 0.002, 4.0, 4.0], [[-0.0048, 0.0], [0.0048, 0.0015]], [[0.5, 0.05], [-0.5, 0.0]], [0.4, -0.3], [10.0, 0.0]),
    ([0.0045, 0.0015, 2.0, 2.0], [[-0.0045, -0.003], [0.0045, 0.003]], [[0.4, 0.3], [-0.4, -0.3]], [1.2, 0.1], [0.0, 0.0]),
    ([0.004, 0.0025, 4.0, 4.0], [[0.0, -0.0036], [0.0, 0.0036]], [[0.0, 0.5], [0.02, -0.5]], [1.4, 0.1], [0.0, -15.0]),
]


@pytest.mark.parametrize("k", range(len(COLLISIONS)))
def test_undamped_superellipse_collision_energy_both_laws(k):
    shape, pos, vel, th, om = COLLISIONS[k]
    drifts = {}
    for law in (NORMAL_LINEAR, NORMAL_AREA):
        dmax, dend, res, _ = _drift(law, pos, vel, shape, th, om, duration=0.006, out=2e-5)
        assert res.counters["contacts_max"] > 0
        drifts[law] = (dmax, dend)
    print(f"\ncollision {k}: linear |CD| max {drifts[0][0]:.3e} end {drifts[0][1]:+.3e}; "
          f"area max {drifts[2][0]:.3e} end {drifts[2][1]:+.3e}")
    assert drifts[NORMAL_AREA][0] < 0.01


def _pile():
    """10 seeds (n = 2 and n = 4, elongated) dropped into a 20 mm wide box, gravity on."""
    W, H = 0.02, 0.05
    rng = np.random.default_rng(7)
    shapes = np.array([[0.0035, 0.0018, 2.0, 2.0], [0.003, 0.0018, 4.0, 4.0]])
    pos = np.array([[x, y] for y in (0.005, 0.013, 0.021, 0.029, 0.037) for x in (0.005, 0.015)])
    shape = shapes[np.arange(10) % 2]
    vel = rng.uniform(-0.3, 0.3, size=(10, 2))
    th = rng.uniform(0, np.pi, 10)
    walls = [(WALL_SEGMENT, 0, 0, W, 0), (WALL_SEGMENT, W, 0, W, H), (WALL_SEGMENT, W, H, 0, H),
             (WALL_SEGMENT, 0, H, 0, 0)]
    return pos, vel, shape, th, walls


def test_undamped_pile_in_a_box_energy_both_laws():
    """A small pile: 10 seeds in a closed box under gravity, e = 1, mu = 0, 0.1 s (they pile up
    and keep bouncing). Under NORMAL_AREA the segment walls use the area law too (linear only at
    segment ends and corners). Energy = kinetic + m g y + contact potentials."""
    pos, vel, shape, th, walls = _pile()
    out = {}
    for law in (NORMAL_LINEAR, NORMAL_AREA):
        out[law] = _drift(law, pos, vel, shape, th, np.zeros(10), walls=walls, dt=1e-6,
                          duration=0.1, out=1e-3, gravity=(0.0, -9.81))
        assert out[law][2].counters["contacts_max"] >= 2 and out[law][2].counters["wall_contacts_max"] >= 2
    print(f"\npile: linear |CD| max {out[0][0]:.3e} end {out[0][1]:+.3e} cpu {out[0][3]:.2f} s; "
          f"area max {out[2][0]:.3e} end {out[2][1]:+.3e} cpu {out[2][3]:.2f} s; "
          f"contacts_max {out[0][2].counters['contacts_max']} / {out[2][2].counters['contacts_max']}")
    assert out[NORMAL_AREA][0] < 0.01


@pytest.mark.parametrize("e", [0.3, 0.7])
def test_area_law_restitution_normal_impact(e):
    """Head-on impact along the A axis (no lever arm): normal restitution within 3 % of e."""
    for shape in ([0.003, 0.003, 2.0, 2.0], [0.004, 0.0025, 4.0, 4.0]):
        A = shape[0]
        m = make_model([[-A - 1e-4, 0.0], [A + 1e-4, 0.0]], vel=[[0.5, 0.0], [-0.5, 0.0]],
                       shape=[shape], e=e, mu=0.0, gravity=(0.0, 0.0), kn=KN, dt=5e-7,
                       duration=1.5e-3, output_interval=1.5e-3, normal_law=NORMAL_AREA)
        frames = []
        res = simulate(m, on_frame=frames.append, checkpoint_every_frame=False)
        assert res.status == "finished", res.message
        rel = frames[-1].vel[1, 0] - frames[-1].vel[0, 0]
        assert rel == pytest.approx(1.0 * e, rel=0.03)


def test_area_law_time_step_check():
    """The stable step for NORMAL_AREA uses the area law's stiffness: above it is refused."""
    from solver.errors import SolverError
    from solver.timestep import area_law_stiffness, stable_dt

    shape = np.array([[0.004, 0.002, 4.0, 4.0]] * 2)
    mass, inertia = shape_props(shape)
    k = area_law_stiffness(shape, KN)
    assert k > KN  # flat faces are stiffer under the area law
    lim = stable_dt(shape, mass, inertia, k)
    m = make_model([[-0.005, 0.0], [0.005, 0.0]], shape=shape, kn=KN, dt=1.05 * lim,
                   normal_law=NORMAL_AREA, gravity=(0.0, 0.0))
    with pytest.raises(SolverError, match="stable limit"):
        simulate(m)
    m = make_model([[-0.005, 0.0], [0.005, 0.0]], shape=shape, kn=KN, dt=0.9 * lim, duration=1e-4,
                   normal_law=NORMAL_AREA, gravity=(0.0, 0.0))
    assert simulate(m).status == "finished"


@pytest.mark.parametrize("shape,pose", [
    ([0.004, 0.002, 2.0, 2.0], [0.001, 0.0016, 0.7]),
    ([0.004, 0.002, 4.0, 4.0], [0.0, 0.0018, -0.2]),
    ([0.0045, 0.0015, 3.0, 2.5], [0.0, 0.0035, 1.3]),
])
def test_wall_cap_area_and_its_gradient(shape, pose):
    """Segment-wall area law: the cap beyond the line y = 0 equals shapely's, and the applied
    force L n at the chord midpoint is dA/d(x, y, theta) by central differences."""
    from solver.forces import _halfplane_cap

    shape = np.array(shape)
    pose = np.array(pose)
    o, n = (0.0, 0.0), (0.0, -1.0)  # centre above the wall line: the region y <= 0

    def cap(p):
        return _halfplane_cap(p[0], p[1], p[2], *shape, o[0], o[1], n[0], n[1], 1e-14, 50)

    code, a, L, ax, ay, bx, by = cap(pose)
    assert code == 1 and a > 0
    far = Polygon([(-1, 0), (1, 0), (1, -1), (-1, -1)])
    assert a == pytest.approx(_poly(pose, shape).intersection(far).area, rel=1e-4)
    assert abs(ay) < 1e-12 and abs(by) < 1e-12 and L == pytest.approx(abs(bx - ax), rel=1e-12)
    mx = 0.5 * (ax + bx)
    g = []
    for q, h in ((0, 1e-8), (1, 1e-8), (2, 1e-6)):
        pp, pm = pose.copy(), pose.copy()
        pp[q] += h
        pm[q] -= h
        g.append((cap(pp)[1] - cap(pm)[1]) / (2 * h))
    # dA/dx = L n (moving towards the wall adds area); dA/dtheta = (m - c) x (L n)
    assert g[0] == pytest.approx(L * n[0], abs=1e-6 * L)
    assert g[1] == pytest.approx(L * n[1], rel=1e-6)
    assert g[2] == pytest.approx((mx - pose[0]) * L * n[1] - (0.0 - pose[1]) * L * n[0], rel=1e-5, abs=1e-9 * L)


# ------------------------------------------------------------------------------ circular walls
ARC_CASES = [  # (shape, pose, circle centre, R): inside a drum (concave) and on a wheel (convex)
    ([0.004, 0.002, 2.0, 2.0], [0.0, -0.0102, 0.4], (0.0, 0.0), 0.012),
    ([0.004, 0.002, 4.0, 4.0], [0.0012, -0.0104, -0.3], (0.0, 0.0), 0.012),
    ([0.0045, 0.0015, 3.0, 2.5], [0.0, 0.0124, 1.3], (0.0, 0.0), 0.010),
    ([0.004, 0.002, 4.0, 4.0], [0.003, 0.0115, 0.2], (0.0, 0.0), 0.010),
]


def _arc_area(pose, shape, c, R):
    """(code, area, L, normal, point) of the engine's arc area law at a pose: the crossings from
    the wall contact (cold), then `_arc_cap`."""
    from solver.forces import _arc_cap
    from solver.walls import _wall_contact

    params = np.array([c[0], c[1], R, 0.0, 2.0 * np.pi, 0.0, 0.0, 0.0])
    warm = np.zeros(4)
    code, delta, nx, ny, px, py = _wall_contact(pose[0], pose[1], pose[2], *shape, WALL_ARC, params,
                                                1e-14, 60, warm)
    assert code == 1
    inside = math.hypot(pose[0] - c[0], pose[1] - c[1]) < R
    hc, a, L = _arc_cap(pose[0], pose[1], pose[2], *shape, c[0], c[1], R, warm[0], warm[1], inside,
                        1e-14, 60)
    return hc, a, L, np.array([nx, ny]), np.array([px, py])


@pytest.mark.parametrize("k", range(len(ARC_CASES)))
def test_arc_cap_area_and_its_gradient(k):
    """Circular-wall area law: the part of the seed beyond the circle equals shapely's, and the
    force the engine applies, L n at the chord midpoint, is dA/d(x, y, theta) by central
    differences (the crossings recomputed at every pose)."""
    shape, pose, c, R = ARC_CASES[k]
    shape = np.array(shape)
    pose = np.array(pose)
    hc, a, L, n, m = _arc_area(pose, shape, c, R)
    assert hc == 1 and a > 0
    inside = math.hypot(pose[0] - c[0], pose[1] - c[1]) < R
    assert a == pytest.approx(_beyond_circle(_poly(pose, shape), c, R, inside), rel=2e-4)
    g = []
    for q, h in ((0, 1e-8), (1, 1e-8), (2, 1e-6)):
        pp, pm = pose.copy(), pose.copy()
        pp[q] += h
        pm[q] -= h
        g.append((_arc_area(pp, shape, c, R)[1] - _arc_area(pm, shape, c, R)[1]) / (2 * h))
    # moving the seed along n (towards the wall) adds area L per metre
    assert np.allclose(g[:2], L * n, rtol=0, atol=2e-6 * L)
    torque = (m[0] - pose[0]) * L * n[1] - (m[1] - pose[1]) * L * n[0]
    assert g[2] == pytest.approx(torque, rel=1e-4, abs=1e-6 * L * max(shape[:2]))


DRUMS = {  # three seeds (a disc, an ellipse, an n = 4 block) inside a closed curved wall
    "drum": ([(WALL_ARC, 0.0, 0.0, 0.012, 0.0, 2.0 * np.pi)],
             [[-0.004, -0.004], [0.004, 0.0], [0.0, 0.0055]]),
    "elliptic drum": ([(WALL_ELLIPSE_ARC, 0.0, 0.0, 0.016, 0.0, 0.625, 0.0, 2.0 * np.pi)],
                      [[-0.006, -0.003], [0.006, 0.0], [0.0, 0.004]]),
}


@pytest.mark.parametrize("name", list(DRUMS))
def test_undamped_seeds_in_a_drum_energy_both_laws(name):
    """Three seeds bouncing inside a circular drum (R = 12 mm) or an elliptic one (32 x 20 mm),
    one full-curve wall (concave side), e = 1, mu = 0, gravity on, 0.05 s. Under NORMAL_AREA the
    drum uses the arc / elliptic-arc area law; energy = kinetic + m g y + contact potentials (the
    drum's from shapely)."""
    walls, pos = DRUMS[name]
    vel = [[0.3, -0.4], [-0.2, 0.35], [0.25, 0.1]]
    shape = np.array([[0.0025, 0.0025, 2.0, 2.0], [0.003, 0.0017, 2.0, 2.0], [0.0028, 0.0018, 4.0, 4.0]])
    out = {}
    for law in (NORMAL_LINEAR, NORMAL_AREA):
        out[law] = _drift(law, pos, vel, shape, [0.3, 1.0, 2.0], np.zeros(3), walls=walls, dt=1e-6,
                          duration=0.05, out=5e-4, gravity=(0.0, -9.81))
        assert out[law][2].counters["wall_contacts_max"] >= 1
    print(f"\n{name}: linear |CD| max {out[0][0]:.3e} end {out[0][1]:+.3e}; "
          f"area max {out[2][0]:.3e} end {out[2][1]:+.3e}")
    assert out[NORMAL_AREA][0] < 0.01


def test_undamped_seeds_on_a_wheel_energy_area_law():
    """A disc and an n = 4 block dropped onto the top of a circular wheel (R = 10 mm, convex side),
    e = 1, mu = 0, 0.012 s: each bounces once on the arc's face (the area law all along)."""
    pos = [[0.003, 0.0135], [-0.0045, 0.0128]]
    vel = [[0.0, -0.3], [0.05, -0.25]]
    shape = np.array([[0.0025, 0.0025, 2.0, 2.0], [0.0028, 0.0018, 4.0, 4.0]])
    walls = [(WALL_ARC, 0.0, 0.0, 0.010, 0.0, 2.0 * np.pi)]
    dmax, dend, res, _ = _drift(NORMAL_AREA, pos, vel, shape, [0.0, 0.2], np.zeros(2), walls=walls,
                                dt=1e-6, duration=0.012, out=2e-4, gravity=(0.0, -9.81))
    assert res.counters["wall_contacts_max"] >= 1
    print(f"\nwheel: area max {dmax:.3e} end {dend:+.3e}")
    assert dmax < 0.01


@pytest.mark.parametrize("R,concave,rs", [
    (0.05, False, 0.003),                    # convex: R* = r, as a flat wall
    (0.05, True, 0.003 * 0.05 / 0.047),      # inside a drum: r R / (R - r)
    (0.0032, True, 8 * 0.003),               # a pocket bottom barely larger than the seed: capped
])
def test_arc_area_stiffness(R, concave, rs):
    from solver.forces import area_stiffness_arc

    kn, r, b = 1e4, 0.003, 0.002
    assert area_stiffness_arc(kn, r, b, R, concave) == pytest.approx(3 * kn / (16 * rs * 0.1 * b), rel=1e-12)


ELLIPSE_CASES = [  # (shape, pose, ellipse centre, a, b, major-axis angle): inside and outside
    ([0.004, 0.002, 2.0, 2.0], [0.002, -0.0083, 0.4], (0.0, 0.0), 0.016, 0.010, 0.0),
    ([0.004, 0.002, 4.0, 4.0], [0.0135, 0.002, 1.2], (0.0, 0.0), 0.016, 0.010, 0.0),
    ([0.0045, 0.0015, 3.0, 2.5], [0.004, 0.0114, -0.3], (0.0, 0.0), 0.014, 0.008, 0.5),
    ([0.003, 0.003, 2.0, 2.0], [0.0, 0.0108, 0.0], (0.0, 0.0), 0.014, 0.008, 0.0),
]


def _ellipse_params(c, a, b, ang):
    return np.array([c[0], c[1], a * math.cos(ang), a * math.sin(ang), b / a, 0.0, 2 * math.pi, 0.0])


def _ellipse_area(pose, shape, params):
    from solver.forces import _ellipse_cap
    from solver.walls import _wall_contact

    warm = np.zeros(4)
    code, delta, nx, ny, px, py = _wall_contact(pose[0], pose[1], pose[2], *shape, WALL_ELLIPSE_ARC,
                                                params, 1e-14, 60, warm)
    assert code == 1
    M = params[2:4]
    q = pose[:2] - params[:2]
    a2 = M @ M
    qa = (q @ M) / a2
    qb = (-q[0] * M[1] + q[1] * M[0]) / (params[4] * a2)
    inside = qa * qa + qb * qb < 1.0
    hc, a, L = _ellipse_cap(pose[0], pose[1], pose[2], *shape, params, warm[0], warm[1], inside,
                            1e-14, 60)
    return hc, a, L, np.array([nx, ny]), np.array([px, py]), inside


@pytest.mark.parametrize("k", range(len(ELLIPSE_CASES)))
def test_ellipse_cap_area_and_its_gradient(k):
    """Elliptic-arc area law: the part of the seed beyond the ellipse equals shapely's, and the
    engine's L n at the chord midpoint is dA/d(x, y, theta): the midpoint gives the exact torque
    for a non-circular wall too."""
    shape, pose, c, a, b, ang = ELLIPSE_CASES[k]
    shape = np.array(shape)
    pose = np.array(pose)
    params = _ellipse_params(c, a, b, ang)
    hc, A_ov, L, n, m, inside = _ellipse_area(pose, shape, params)
    assert hc == 1 and A_ov > 0
    t = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
    ell = Polygon(np.c_[c[0] + a * np.cos(t) * math.cos(ang) - b * np.sin(t) * math.sin(ang),
                        c[1] + a * np.cos(t) * math.sin(ang) + b * np.sin(t) * math.cos(ang)])
    seed = _poly(pose, shape)
    ref = seed.difference(ell).area if inside else seed.intersection(ell).area
    assert A_ov == pytest.approx(ref, rel=2e-4)
    g = []
    for q, h in ((0, 1e-8), (1, 1e-8), (2, 1e-6)):
        pp, pm = pose.copy(), pose.copy()
        pp[q] += h
        pm[q] -= h
        g.append((_ellipse_area(pp, shape, params)[1] - _ellipse_area(pm, shape, params)[1]) / (2 * h))
    assert np.allclose(g[:2], L * n, rtol=0, atol=2e-6 * L)
    torque = (m[0] - pose[0]) * L * n[1] - (m[1] - pose[1]) * L * n[0]
    assert g[2] == pytest.approx(torque, rel=1e-4, abs=1e-6 * L * max(shape[:2]))


def test_equal_area_radius_memo_follows_the_shape():
    """The per-contact equal-area radius is remembered for the last shape only: alternating and
    repeated shapes each get the radius of the disc of their own area (A·B·4Γ(1+1/n1)Γ(1+1/n2)/
    Γ(1+1/n1+1/n2), checked against a dense polygon's area)."""
    from solver.forces import _req_memo

    shapes = np.array([[0.004, 0.002, 2.0, 2.0], [0.003, 0.003, 7.5, 3.0], [0.004, 0.002, 2.0, 2.0],
                       [0.004, 0.002, 2.0, 2.0], [0.005, 0.001, 2.5, 2.5]])
    memo = np.zeros(5)
    for k, (A, B, n1, n2) in enumerate(shapes):
        t = np.linspace(0, 2 * np.pi, 40000, endpoint=False)
        c, s = np.cos(t), np.sin(t)
        poly = Polygon(np.c_[A * np.sign(c) * np.abs(c) ** (2 / n1), B * np.sign(s) * np.abs(s) ** (2 / n2)])
        assert _req_memo(shapes, k, memo) == pytest.approx(math.sqrt(poly.area / math.pi), rel=1e-6)
