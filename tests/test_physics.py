"""Physics verification of the engine against closed forms (research brief §4, DESIGN.md §6).

Linear spring-dashpot references: m* = m_i m_j / (m_i + m_j) (m against a wall),
zeta = -ln e / sqrt(pi^2 + ln^2 e), c = 2 zeta sqrt(k m*), contact duration
t_c = pi / sqrt(k / m* - (c / 2 m*)^2), restitution exp(-pi zeta / sqrt(1 - zeta^2)) = e.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.engine import simulate
from solver.model import MOTION_ROTATE, WALL_SEGMENT

from test_engine_scenes import R, disc_props, make_model, shape_props

KN = 1e4


def _run(model, every_step=False):
    frames = []
    res = simulate(model, on_frame=frames.append, checkpoint_every_frame=False)
    assert res.status == "finished", res.message
    return res, frames


def _closed_form(meff, e, k=KN):
    le = math.log(e)
    zeta = -le / math.sqrt(math.pi**2 + le**2)
    c = 2 * zeta * math.sqrt(k * meff)
    return math.pi / math.sqrt(k / meff - (c / (2 * meff)) ** 2)


def _impact(pos, vel, shape=None, walls=(), e=0.5, dt=1e-6, T=1.2e-3):
    m = make_model(pos, vel=vel, shape=shape, walls=walls, e=e, mu=0.0, gravity=(0.0, 0.0),
                   kn=KN, dt=dt, duration=T, output_interval=dt)
    res, frames = _run(m)
    return frames


def _contact_time(frames, gap_fn):
    t = np.array([f.t for f in frames])
    touching = np.array([gap_fn(f) < 0 for f in frames])
    return t[touching].max() - t[touching].min() if touching.any() else 0.0


@pytest.mark.parametrize("e", [0.5, 0.9])
def test_disc_pair_restitution_and_duration(e):
    v = 0.5
    frames = _impact([[-R - 1e-4, 0.0], [R + 1e-4, 0.0]], [[v, 0.0], [-v, 0.0]], e=e)
    rel_out = frames[-1].vel[1, 0] - frames[-1].vel[0, 0]
    assert rel_out == pytest.approx(2 * v * e, rel=0.01)
    _, m, _ = disc_props(1)
    tc = _contact_time(frames, lambda f: np.hypot(*(f.pos[1] - f.pos[0])) - 2 * R)
    assert tc == pytest.approx(_closed_form(m[0] / 2, e), rel=0.01)


def test_disc_wall_restitution_and_duration():
    e = 0.5
    frames = _impact([[0.0, R + 1e-4]], [[0.0, -0.5]], e=e,
                     walls=[(WALL_SEGMENT, -0.05, 0.0, 0.05, 0.0)])
    assert frames[-1].vel[0, 1] == pytest.approx(0.5 * e, rel=0.01)
    _, m, _ = disc_props(1)
    tc = _contact_time(frames, lambda f: f.pos[0, 1] - R)
    assert tc == pytest.approx(_closed_form(m[0], e), rel=0.01)


SE = [0.004, 0.0025, 4.0, 4.0]


def test_superellipse_restitution_pair_and_wall():
    """Head-on along the A axis (no lever arm): the translational closed forms still hold."""
    e = 0.5
    A = SE[0]
    frames = _impact([[-A - 1e-4, 0.0], [A + 1e-4, 0.0]], [[0.5, 0.0], [-0.5, 0.0]], shape=[SE], e=e)
    rel = frames[-1].vel[1, 0] - frames[-1].vel[0, 0]
    assert rel == pytest.approx(1.0 * e, rel=0.01)
    assert np.abs(frames[-1].omega).max() < 1e-6
    B = SE[1]
    frames = _impact([[0.0, B + 1e-4]], [[0.0, -0.5]], shape=[SE], e=e,
                     walls=[(WALL_SEGMENT, -0.05, 0.0, 0.05, 0.0)])
    assert frames[-1].vel[0, 1] == pytest.approx(0.25, rel=0.01)
    m, _ = shape_props(SE)
    tc = _contact_time(frames, lambda f: f.pos[0, 1] - B)
    assert tc == pytest.approx(_closed_form(m[0], e), rel=0.02)


def test_undamped_energy_drift_below_one_percent():
    """e = 1, mu = 0, no gravity: discs bouncing in a closed box for many collisions."""
    rng = np.random.default_rng(3)
    L = 0.04
    pos = np.array([[x, y] for x in np.linspace(0.006, L - 0.006, 4) for y in np.linspace(0.006, L - 0.006, 4)])
    vel = rng.uniform(-0.3, 0.3, size=pos.shape)
    walls = [(WALL_SEGMENT, 0, 0, L, 0), (WALL_SEGMENT, L, 0, L, L), (WALL_SEGMENT, L, L, 0, L),
             (WALL_SEGMENT, 0, L, 0, 0)]
    m = make_model(pos, vel=vel, walls=walls, e=1.0, mu=0.0, gravity=(0, 0), dt=2e-6,
                   duration=0.2, output_interval=0.01)
    res, frames = _run(m)
    _, mass, inertia = disc_props(len(pos))

    def energy(f):
        """Kinetic + elastic energy 1/2 kn delta^2 of every overlapping pair and wall."""
        ke = 0.5 * (mass * (f.vel**2).sum(1)).sum() + 0.5 * (inertia * f.omega**2).sum()
        d = np.hypot(*(f.pos[:, None, :] - f.pos[None, :, :]).transpose(2, 0, 1))
        iu = np.triu_indices(len(f.pos), 1)
        dp = np.clip(2 * R - d[iu], 0, None)
        x, y = f.pos[:, 0], f.pos[:, 1]
        dw = np.clip(R - np.concatenate([x, L - x, y, L - y]), 0, None)
        return ke + 0.5 * KN * ((dp**2).sum() + (dw**2).sum())

    E = np.array([energy(f) for f in frames])
    assert res.counters["contacts_max"] > 0 and res.counters["wall_contacts_max"] > 0
    assert np.abs(E / E[0] - 1).max() < 0.01


@pytest.mark.parametrize("angle_deg, slides", [(20.0, False), (35.0, True)])
def test_block_on_incline_sticks_or_slides(angle_deg, slides):
    """n = 10 superellipse block on a plane tilted by alpha (gravity rotated): it sticks for
    tan(alpha) < mu = 0.5 and slides with a = g (sin alpha - mu cos alpha) above."""
    mu = 0.5
    a = math.radians(angle_deg)
    g = 9.81
    shp = [0.004, 0.002, 10.0, 10.0]
    B = shp[1]
    m = make_model([[0.0, B - 2e-6]], shape=[shp], walls=[(WALL_SEGMENT, -0.5, 0.0, 0.5, 0.0)],
                   mu=mu, e=0.3, gravity=(g * math.sin(a), -g * math.cos(a)), dt=5e-6,
                   duration=0.1, output_interval=0.05)
    res, frames = _run(m)
    x = frames[-1].pos[0, 0] - frames[0].pos[0, 0]
    T = frames[-1].t
    expect = 0.5 * g * (math.sin(a) - mu * math.cos(a)) * T * T
    if slides:
        # the block tilts a little under the friction torque, which tilts the chord normal of
        # its flat face: the measured effective mu is ~0.49, so allow 8 %
        assert x == pytest.approx(expect, rel=0.08)
    else:
        # sticking: some µm of elastic settling and rocking, < 10 µm creep in the second half
        # (free sliding at this angle without friction would cover ~1.7 cm)
        assert abs(x) < 1e-4
        assert abs(frames[-1].pos[0, 0] - frames[1].pos[0, 0]) < 1e-5  # sliding: ~6 mm
    assert abs(frames[-1].theta[0]) < 0.05  # it slides or sticks flat; it does not tip over


def test_seed_in_rotating_cell_moves_with_the_wall():
    """A disc in a U-shaped cell on a part rotating at 2 rad/s about the origin is carried
    round: its polar angle follows the part angle and its speed is close to w r."""
    rc = 0.05
    w = 2.0
    h = 2 * R + 0.0006  # cup half-width
    cup = [(WALL_SEGMENT, rc - h, 0.0, rc + h, 0.0),
           (WALL_SEGMENT, rc - h, 0.0, rc - h, 0.01),
           (WALL_SEGMENT, rc + h, 0.0, rc + h, 0.01)]
    m = make_model([[rc, R + 1e-5]], walls=cup, parts=[dict(motion=MOTION_ROTATE, center=(0, 0), t=[0.0], omega=[w])],
                   mu=0.5, e=0.3, dt=1e-5, duration=0.4, output_interval=0.05)
    res, frames = _run(m)
    f = frames[-1]
    assert f.part_angle[0] == pytest.approx(w * f.t)
    ang = math.atan2(f.pos[0, 1], f.pos[0, 0])
    assert ang == pytest.approx(w * f.t, abs=0.1)
    r = np.hypot(*f.pos[0])
    assert np.hypot(*f.vel[0]) == pytest.approx(w * r, rel=0.15)


def test_integrator_is_second_order():
    """Disc oscillating on an undamped floor contact without leaving it (amplitude half the
    static overlap): the largest error of y(t) on a common time grid, against a dt / 32
    reference, falls by ~4 per halving of dt."""
    _, mass, _ = disc_props(1)
    g = 9.81
    d_eq = mass[0] * g / KN
    w = math.sqrt(KN / mass[0])

    def y_of_t(dt):
        m = make_model([[0.0, R - d_eq]], vel=[[0.0, -0.5 * d_eq * w]],
                       walls=[(WALL_SEGMENT, -1, 0, 1, 0)], e=1.0, mu=0.0, dt=dt, duration=2e-3,
                       output_interval=1e-4)
        res, frames = _run(m)
        return np.array([f.pos[0, 1] for f in frames])

    ref = y_of_t(1e-5 / 32)
    errs = [np.abs(y_of_t(dt) - ref).max() for dt in (1e-5, 5e-6, 2.5e-6)]
    r1, r2 = errs[0] / errs[1], errs[1] / errs[2]
    assert 3.5 < r1 < 4.5 and 3.5 < r2 < 4.5, errs


def test_pair_forces_equal_and_opposite():
    """Zero gravity, no walls: superellipses colliding off-centre conserve linear momentum and
    angular momentum about the origin (forces equal and opposite, torques from (p - c) x F)."""
    shp = [0.004, 0.002, 3.0, 3.0]
    pos = [[-0.0045, 0.001], [0.0045, -0.0005]]
    vel = [[0.4, 0.0], [-0.3, 0.05]]
    m = make_model(pos, vel=vel, shape=[shp], theta=[0.3, -0.7], omega=[5.0, -2.0], e=0.6,
                   mu=0.4, gravity=(0, 0), dt=2e-6, duration=4e-3, output_interval=2e-4)
    res, frames = _run(m)
    assert res.counters["contacts_max"] == 1
    mass, inertia = shape_props([shp, shp])

    def momenta(f):
        p = (mass[:, None] * f.vel).sum(0)
        L = (inertia * f.omega).sum() + (mass * (f.pos[:, 0] * f.vel[:, 1] - f.pos[:, 1] * f.vel[:, 0])).sum()
        return p, L

    p0, L0 = momenta(frames[0])
    scale_p = float(np.abs(mass[:, None] * np.asarray(vel)).sum())
    moved = False
    for f in frames[1:]:
        p, L = momenta(f)
        assert np.abs(p - p0).max() < 1e-12 * scale_p / 1e-4 * 1e-4 + 1e-15
        assert abs(L - L0) < 1e-9 * abs(L0) + 1e-16
        moved |= not np.allclose(f.omega, frames[0].omega)
    assert moved  # the collision happened and changed the spins


def test_hertz_law_peak_overlap_and_elastic_rebound():
    """NORMAL_HERTZ, F = k delta^1.5 (k in N/m^1.5), e = 1: peak overlap of a head-on disc impact
    (5 m* v^2 / (4 k))^(2/5) from energy balance, and the rebound speed equals the approach."""
    k = 2e6
    v = 0.5
    m = make_model([[-R - 1e-5, 0.0], [R + 1e-5, 0.0]], vel=[[v, 0.0], [-v, 0.0]], e=1.0, mu=0.0,
                   gravity=(0, 0), kn=k, normal_law=1, dt=2e-7, duration=1e-3, output_interval=2e-7)
    res, frames = _run(m)
    _, mass, _ = disc_props(1)
    overlap = max(2 * R - np.hypot(*(f.pos[1] - f.pos[0])) for f in frames)
    expect = (5 * (mass[0] / 2) * (2 * v) ** 2 / (4 * k)) ** 0.4
    assert overlap == pytest.approx(expect, rel=0.01)
    assert frames[-1].vel[1, 0] - frames[-1].vel[0, 0] == pytest.approx(2 * v, rel=1e-3)
