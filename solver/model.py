"""The solver's input: one `Model` of flat, SI, float64/int64 arrays.

This is the contract between `modeler.compile` (the only code that builds a Model) and
`solver.engine.simulate` (the only code that runs one). Nothing here knows about DXF files,
TOML scenes or reports. Every array is C-contiguous; shapes and units are given per field.

Glossary (shared with `solver/state.py`):
    N   number of particles (seeds), including those not yet born
    W   number of wall primitives
    P   number of parts (rigid bodies carrying walls); walls of part p move with it
    K   number of knots of a part's motion table
    M   number of materials (seeds and walls share one index space)
    S   number of sensors

Wall kinds and their `wall_params` row (8 floats, unused entries 0), coordinates in the part's
own frame at t = 0 (which is the world frame at t = 0):
    WALL_SEGMENT = 0     [x0, y0, x1, y1, 0, 0, 0, 0]                        [m]
    WALL_ARC = 1         [cx, cy, r, a0, a1, 0, 0, 0]  CCW from a0 to a1     [m, m, m, rad, rad]
    WALL_ELLIPSE_ARC = 2 [cx, cy, mx, my, ratio, t0, t1, 0]                  [m ... , -, rad, rad]
                         major axis vector (mx, my) from the centre, minor = ratio * |major|,
                         point(t) = c + M cos t + m sin t with m = ratio * rot90(M); CCW t0 -> t1
Walls are two-sided: a seed may touch either face.

Part motion kinds (`part_motion`):
    MOTION_FIXED = 0
    MOTION_ROTATE = 1    angular velocity omega(t) [rad/s] piecewise linear in the table
                         (part_t, part_omega), held constant after the last knot; about part_center
    MOTION_TRANSLATE = 2 velocity v(t) [m/s] piecewise linear in (part_t, part_vel)
The engine integrates the tables exactly (piecewise quadratic angle / offset), so a constant rpm
is a table with one knot.

Normal force laws (`normal_law`): NORMAL_LINEAR = 0 (spring-dashpot on the overlap depth),
NORMAL_HERTZ = 1 (Hertz-type k * delta^1.5 with matching damping), NORMAL_AREA = 2 (force from
the overlap-area potential, the energy-consistent partner of the paper's chord geometry).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "Model",
    "WALL_SEGMENT",
    "WALL_ARC",
    "WALL_ELLIPSE_ARC",
    "MOTION_FIXED",
    "MOTION_ROTATE",
    "MOTION_TRANSLATE",
    "NORMAL_LINEAR",
    "NORMAL_HERTZ",
    "NORMAL_AREA",
]

WALL_SEGMENT = 0
WALL_ARC = 1
WALL_ELLIPSE_ARC = 2

MOTION_FIXED = 0
MOTION_ROTATE = 1
MOTION_TRANSLATE = 2

NORMAL_LINEAR = 0
NORMAL_HERTZ = 1
NORMAL_AREA = 2


@dataclass(frozen=True)
class Model:
    """Everything the engine needs, as arrays. Built by `modeler.compile`, or by hand in tests.

    Particles (index i in [0, N)):
        shape: (N, 4) float64 [A m, B m, n1, n2] semi-axes and exponents, n1, n2 > 1.
        thickness: (N,) float64 [m] out-of-plane thickness (mass = density * area * thickness).
        mass: (N,) float64 [kg].
        inertia: (N,) float64 [kg m^2] about the centroid, out of plane.
        material: (N,) int64 index into the interaction tables.
        kind: (N,) int64 seed-kind index (for reports; `kind_names`).
        pos: (N, 2) float64 [m] initial (or birth) position.
        theta: (N,) float64 [rad] initial orientation of the local x axis (the A axis).
        vel: (N, 2) float64 [m/s] initial velocity.
        omega: (N,) float64 [rad/s] initial angular velocity.
        t_birth: (N,) float64 [s] time the seed enters (0 for seeds present at the start). A seed
            whose birth place is occupied (by a seed, or by a moving part's wall) waits until it
            is free.

    Walls (index w in [0, W)):
        wall_kind: (W,) int64, one of WALL_*.
        wall_params: (W, 8) float64, see the module docstring.
        wall_part: (W,) int64 part index.
        wall_material: (W,) int64 material index.
        wall_compliant: (W,) uint8, 1 where the wall belongs to a compliant part (a brush or flap
            whose surface yields: the overlap is the bristles' deflection, not interpenetration
            of solids), so its contacts are exempt from the deep-overlap and tunnelling
            watchdogs; the force law is the same. Optional: None (the default) gives all zeros.

    Parts (index p in [0, P)):
        part_motion: (P,) int64, one of MOTION_*.
        part_center: (P, 2) float64 [m] rotation centre (world frame at t = 0).
        part_t: (P, K) float64 [s] knot times, increasing; pad by repeating the last knot.
        part_omega: (P, K) float64 [rad/s] angular velocity at the knots (MOTION_ROTATE).
        part_vel: (P, K, 2) float64 [m/s] velocity at the knots (MOTION_TRANSLATE).

    Interactions, (M, M) float64 symmetric tables:
        kn: [N/m] normal stiffness of a contact of these two materials: the linear law's
            normal force is kn * delta [N] for the whole seed thickness.
        kt: [N/m] tangential stiffness.
        restitution: [-] coefficient of restitution (damping follows from it and m_eff).
        friction: [-] Coulomb sliding friction coefficient.
        rolling_friction: [-] rolling resistance coefficient (torque = mu_r * |Fn| * r_roll).

    Sensors (index s in [0, S)), fixed in the world frame:
        sensor_line: (S, 4) float64 [m] [x0, y0, x1, y1].
        sensor_remove: (S,) bool, True: a seed crossing it leaves the simulation.

    Domain and run:
        domain: (4,) float64 [m] [xmin, ymin, xmax, ymax]; a seed whose centre leaves it is removed.
        gravity: (2,) float64 [m/s^2].
        dt: float [s] time step (already resolved; see `solver.timestep`).
        duration: float [s].
        output_interval: float [s] time between frames.
        method: str, narrow-phase method name (see `solver.contact.METHODS`).
        tol: float, narrow-phase tolerance [m, relative to the seed size].
        max_iter: int, bound on every iterative contact solve.
        normal_law: int, one of NORMAL_*.
        threads: int, Numba threads (0: all).
        on_jam: str, what a jam does: a seed overlapping a wall or another seed deeper than the
            watchdog's fraction of its size, or whose centre crossed a wall it touched (a seed
            caught between a moving part and the casing; in a real meter it is crushed or cut).
            "stop" (default): the run fails with a message naming the seed; "remove": the seed is
            taken out, counted as jammed (status STATUS_JAMMED) and logged in `Result.jams`, and
            the run goes on (more than `solver.engine.JAM_LIMIT` of the seeds fed jammed still
            fails it: that is a wrong stiffness or time step, not a jam).
        seed: int, random seed used to build this model (recorded, not used by the engine).
        kind_names: tuple of seed-kind names; material_names: tuple of material names;
        part_names: tuple of part names; sensor_names: tuple of sensor names.
        wall_names: tuple of W labels, where each wall was drawn (e.g. "ELLIPSE 2F on layer
            GUARD"), for messages; empty: walls are named by index only.
    """

    shape: np.ndarray
    thickness: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    material: np.ndarray
    kind: np.ndarray
    pos: np.ndarray
    theta: np.ndarray
    vel: np.ndarray
    omega: np.ndarray
    t_birth: np.ndarray

    wall_kind: np.ndarray
    wall_params: np.ndarray
    wall_part: np.ndarray
    wall_material: np.ndarray

    part_motion: np.ndarray
    part_center: np.ndarray
    part_t: np.ndarray
    part_omega: np.ndarray
    part_vel: np.ndarray

    kn: np.ndarray
    kt: np.ndarray
    restitution: np.ndarray
    friction: np.ndarray
    rolling_friction: np.ndarray

    sensor_line: np.ndarray
    sensor_remove: np.ndarray

    domain: np.ndarray
    gravity: np.ndarray = field(default_factory=lambda: np.array([0.0, -9.81]))
    dt: float = 1e-5
    duration: float = 1.0
    output_interval: float = 0.01
    method: str = "intersection"
    tol: float = 1e-10
    max_iter: int = 50
    normal_law: int = NORMAL_LINEAR
    threads: int = 0
    on_jam: str = "stop"
    seed: int = 0
    kind_names: tuple = ()
    material_names: tuple = ()
    part_names: tuple = ()
    sensor_names: tuple = ()
    wall_names: tuple = ()
    wall_compliant: np.ndarray | None = None

    def __post_init__(self):
        if self.wall_compliant is None:  # frozen: set the default through object.__setattr__
            object.__setattr__(self, "wall_compliant",
                               np.zeros(np.asarray(self.wall_kind).shape[0], dtype=np.uint8))

    @property
    def n_particles(self) -> int:
        return int(self.shape.shape[0])

    @property
    def n_walls(self) -> int:
        return int(self.wall_kind.shape[0])
