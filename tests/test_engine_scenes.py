"""Small hand-built scenes shared by the engine, physics and stability tests (no tests here).

`make_model(...)` builds a solver.model.Model from a few per-particle lists with one material
(or the (M, M) tables given), SI units throughout.
"""

from __future__ import annotations

import math

import numpy as np

from solver.model import Model

__all__ = ["make_model", "disc_props", "shape_props", "R", "RHO", "THICK"]

R = 0.003          # [m] disc radius
RHO = 1200.0       # [kg/m^3]
THICK = 0.004      # [m]


def shape_props(shape):
    """(mass (N,) kg, inertia (N,) kg m^2) of laminae of density RHO and thickness THICK."""
    from solver.shapes import area, polar_moment

    shape = np.asarray(shape, dtype=np.float64).reshape(-1, 4)
    return RHO * THICK * area(shape), RHO * THICK * polar_moment(shape)


def disc_props(n, r=R):
    shape = np.tile([r, r, 2.0, 2.0], (n, 1))
    m = RHO * THICK * math.pi * r * r
    return shape, np.full(n, m), np.full(n, 0.5 * m * r * r)


def make_model(pos, *, shape=None, vel=None, theta=None, omega=None, t_birth=None, mass=None,
               inertia=None, walls=(), wall_part=None, parts=None, kn=1e4, kt=None, e=0.5,
               mu=0.5, mur=0.0, gravity=(0.0, -9.81), dt=1e-5, duration=0.01,
               output_interval=None, sensors=(), sensor_remove=None, domain=None, threads=1,
               normal_law=0, method="intersection"):
    """Model of len(pos) seeds; walls: list of (kind, params...) tuples; parts: list of dicts
    {motion, center, t, omega, vel} (default: one fixed part)."""
    pos = np.asarray(pos, dtype=np.float64).reshape(-1, 2)
    n = pos.shape[0]
    if shape is None:
        shape, m0, i0 = disc_props(n)
    else:
        shape = np.asarray(shape, dtype=np.float64).reshape(-1, 4)
        if shape.shape[0] == 1 and n > 1:
            shape = np.tile(shape, (n, 1))
        m0, i0 = shape_props(shape)
    mass = m0 if mass is None else np.asarray(mass, dtype=np.float64)
    inertia = i0 if inertia is None else np.asarray(inertia, dtype=np.float64)
    W = len(walls)
    wk = np.array([w[0] for w in walls], dtype=np.int64)
    wp = np.zeros((W, 8))
    for k, w in enumerate(walls):
        wp[k, : len(w) - 1] = w[1:]
    if parts is None:
        parts = [dict(motion=0)]
    P = len(parts)
    K = max(len(np.atleast_1d(p.get("t", [0.0]))) for p in parts)
    pt = np.zeros((P, K))
    pom = np.zeros((P, K))
    pv = np.zeros((P, K, 2))
    pc = np.zeros((P, 2))
    pm = np.zeros(P, dtype=np.int64)
    for k, p in enumerate(parts):
        pm[k] = p.get("motion", 0)
        pc[k] = p.get("center", (0.0, 0.0))
        t = np.atleast_1d(np.asarray(p.get("t", [0.0]), dtype=np.float64))
        pt[k, : len(t)] = t
        pt[k, len(t):] = t[-1]
        om = np.atleast_1d(np.asarray(p.get("omega", [0.0] * len(t)), dtype=np.float64))
        pom[k, : len(om)] = om
        pom[k, len(om):] = om[-1]
        v = np.asarray(p.get("vel", [[0.0, 0.0]] * len(t)), dtype=np.float64).reshape(-1, 2)
        pv[k, : len(v)] = v
        pv[k, len(v):] = v[-1]
    wall_part = np.zeros(W, dtype=np.int64) if wall_part is None else np.asarray(wall_part, dtype=np.int64)
    S = len(sensors)
    if domain is None:
        domain = (-1.0, -1.0, 1.0, 1.0)
    tab = lambda v: np.full((1, 1), float(v))  # noqa: E731
    return Model(
        shape=np.ascontiguousarray(shape), thickness=np.full(n, THICK), mass=mass, inertia=inertia,
        material=np.zeros(n, np.int64), kind=np.zeros(n, np.int64), pos=pos,
        theta=np.zeros(n) if theta is None else np.asarray(theta, dtype=np.float64),
        vel=np.zeros((n, 2)) if vel is None else np.asarray(vel, dtype=np.float64).reshape(n, 2),
        omega=np.zeros(n) if omega is None else np.asarray(omega, dtype=np.float64),
        t_birth=np.zeros(n) if t_birth is None else np.asarray(t_birth, dtype=np.float64),
        wall_kind=wk, wall_params=wp, wall_part=wall_part, wall_material=np.zeros(W, np.int64),
        part_motion=pm, part_center=pc, part_t=pt, part_omega=pom, part_vel=pv,
        kn=tab(kn), kt=tab(2.0 / 7.0 * kn if kt is None else kt), restitution=tab(e),
        friction=tab(mu), rolling_friction=tab(mur),
        sensor_line=np.asarray(sensors, dtype=np.float64).reshape(S, 4),
        sensor_remove=np.zeros(S, bool) if sensor_remove is None else np.asarray(sensor_remove, bool),
        domain=np.asarray(domain, dtype=np.float64), gravity=np.asarray(gravity, dtype=np.float64),
        dt=dt, duration=duration, output_interval=output_interval or duration,
        threads=threads, normal_law=normal_law, method=method,
    )
