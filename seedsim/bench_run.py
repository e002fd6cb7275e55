"""`seedsim bench run`: a standard scene at several method / dt / tolerance settings, each
observable's error against a converged reference run, beside its wall time.

The scene: superellipse seeds (A/B = 1.25, n = 3, soybean-sized) poured from a lattice into a small
box with a tilted floor segment and a concave arc, settling under gravity. Granular flow is chaotic,
so single trajectories are not comparable between settings; the observables are bulk ones that a
designer reads: the pile's centroid height [m] (its potential energy m g y is the same number times
M g, so it has the same relative error) and the seeds' kinetic energy at the end [J]. Each row
gives ``relerr_centroid_y`` (dimensionless, |y - y_ref| / |y_ref|) against the reference, the
`intersection` method at tol = 1e-12 and a quarter of the automatic time step.
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["standard_model", "observables", "run"]


def standard_model(n: int = 120, *, dt: float | None = None, method: str = "intersection",
                   tol: float = 1e-10, duration: float = 0.4, seed: int = 3):
    """The benchmark scene as a solver Model (no drawing needed)."""
    from solver.model import MOTION_FIXED, WALL_ARC, WALL_SEGMENT, Model
    from solver.shapes import area, polar_moment
    from solver.timestep import stable_dt

    rng = np.random.default_rng(seed)
    a, b, nn = 3.75e-3, 3.0e-3, 3.0
    shape = np.tile([a, b, nn, nn], (n, 1)).astype(float)
    thickness = np.full(n, 5e-3)
    rho = 1200.0
    mass = rho * thickness * area(shape)
    inertia = rho * thickness * polar_moment(shape)
    width = 0.08
    cols = int(width / (2.4 * a))
    pitch = width / cols
    ij = np.arange(n)
    pos = np.stack([(ij % cols + 0.5) * pitch, 0.03 + (ij // cols) * pitch * 0.9], axis=1)
    pos[:, 0] += rng.uniform(-0.3e-3, 0.3e-3, n)
    theta = rng.uniform(0, np.pi, n)
    walls = [
        (WALL_SEGMENT, [0.0, 0.012, 0.0, 0.3, 0, 0, 0, 0]),
        (WALL_SEGMENT, [width, 0.0, width, 0.3, 0, 0, 0, 0]),
        (WALL_SEGMENT, [0.0, 0.012, 0.05, 0.0, 0, 0, 0, 0]),                 # tilted floor
        (WALL_ARC, [0.065, 0.015, 0.015, np.pi, 1.5 * np.pi + 0.5, 0, 0, 0]),  # concave pocket
        (WALL_SEGMENT, [0.05, 0.0, 0.065, 0.0, 0, 0, 0, 0]),
    ]
    kn = 4000.0
    m = 1
    model_kw = dict(
        shape=shape, thickness=thickness, mass=mass, inertia=inertia,
        material=np.zeros(n, np.int64), kind=np.zeros(n, np.int64), pos=pos, theta=theta,
        vel=np.zeros((n, 2)), omega=np.zeros(n), t_birth=np.zeros(n),
        wall_kind=np.array([w[0] for w in walls], np.int64),
        wall_params=np.array([w[1] for w in walls], float),
        wall_part=np.zeros(len(walls), np.int64), wall_material=np.zeros(len(walls), np.int64),
        part_motion=np.array([MOTION_FIXED], np.int64), part_center=np.zeros((1, 2)),
        part_t=np.zeros((1, 1)), part_omega=np.zeros((1, 1)), part_vel=np.zeros((1, 1, 2)),
        kn=np.full((m, m), kn), kt=np.full((m, m), kn * 2 / 7),
        restitution=np.full((m, m), 0.5), friction=np.full((m, m), 0.4),
        rolling_friction=np.full((m, m), 0.02),
        sensor_line=np.zeros((0, 4)), sensor_remove=np.zeros(0, bool),
        domain=np.array([-0.05, -0.05, width + 0.05, 0.4]),
        duration=duration, output_interval=duration / 4, method=method, tol=tol,
        kind_names=("seed",), material_names=("seed",), part_names=("box",), sensor_names=(),
    )
    auto = stable_dt(shape, mass, inertia, kn)
    model_kw["dt"] = auto if dt is None else dt
    return Model(**model_kw), auto


def observables(frame, model) -> dict:
    """Bulk observables of the final frame."""
    alive = frame.alive.astype(bool)
    y = frame.pos[alive, 1]
    m = model.mass[alive]
    v2 = (frame.vel[alive] ** 2).sum(axis=1)
    return {
        "centroid_y_m": float((m * y).sum() / m.sum()),
        "potential_J": float((m * 9.81 * y).sum()),
        "kinetic_J": float(0.5 * (m * v2).sum() + 0.5 * (model.inertia[alive]
                                                      * frame.omega[alive] ** 2).sum()),
        "alive": int(alive.sum()),
    }


def _one(model) -> tuple[dict, float, dict]:
    from solver.engine import simulate

    last = {}

    def on_frame(frame):
        last["f"] = frame

    t0 = time.perf_counter()
    res = simulate(model, on_frame=on_frame)
    wall = time.perf_counter() - t0
    return observables(last["f"], model), wall, res


def run(quick: bool = False) -> list[dict]:
    """Rows: method, dt factor, tol, wall time, each observable's relative error vs the reference."""
    from solver.contact import METHOD_IDS

    n = 40 if quick else 120
    duration = 0.1 if quick else 0.4
    ref_model, auto = standard_model(n, duration=duration, tol=1e-12)
    ref_model, _ = standard_model(n, dt=auto / 4, duration=duration, tol=1e-12)
    _one(standard_model(n, dt=auto, duration=0.002)[0])  # warm-up: compile outside the timings
    ref, ref_wall, _ = _one(ref_model)
    rows = [{"method": "intersection", "dt_factor": 0.25, "tol": 1e-12, "wall_s": ref_wall,
             "reference": True, **{f"{k}": v for k, v in ref.items()}}]
    methods = [m for m in METHOD_IDS if m != "disc"]
    settings = [(m, f, t) for m in methods for f in (1.0, 0.5) for t in (1e-6, 1e-10)]
    if quick:
        settings = [(m, 1.0, 1e-8) for m in methods]
    for method, factor, tol in settings:
        model, _ = standard_model(n, dt=auto * factor, method=method, tol=tol, duration=duration)
        obs, wall, res = _one(model)
        row = {"method": method, "dt_factor": factor, "tol": tol, "wall_s": wall,
               "reference": False, "status": res.status,
               "pp_fallbacks": int(res.counters.get("pp_fallbacks", 0)),
               "pp_failures": int(res.counters.get("pp_failures", 0))}
        row["relerr_centroid_y"] = abs(obs["centroid_y_m"] - ref["centroid_y_m"]) / abs(ref["centroid_y_m"])
        row["kinetic_J"] = obs["kinetic_J"]
        rows.append(row)
    return rows
