"""Stable time step of the DEM integrator from the stiffest contact and the lightest contact mass.

A linear spring-dashpot contact of stiffness k between bodies of effective mass m* is a damped
oscillator of angular frequency w = sqrt(k / m*); its undamped duration is t_c = pi sqrt(m* / k).
For an elongated or blocky seed the normal of a contact need not pass through the centroid: the
contact then also drives the rotation, and the mass the spring "feels" is the effective contact mass
(research brief superellipse-dem.md, §0.8 and §5)

    1 / m_eff = 1 / m + r_perp^2 / I,     r_perp = |(p - c) x n|,

maximised over the boundary points p (normal n) of each distinct shape; it is computed numerically
here (dense sampling of the parametric boundary, 4096 points per quadrant), and it is exactly a - b
for an ellipse (tested). The lightest contact is a pair of the lightest seeds: m* = m_eff,min / 2.

Limit used (`stable_dt`):  dt_max = safety * pi * sqrt(m* / k),  safety = `DT_SAFETY` = 0.2,
i.e. at least 1 / safety = 5 steps per undamped contact. Why 0.2: velocity Verlet is stable for
w dt < 2 (dt < 0.64 t_c) without damping, and the half-step-velocity dashpot lowers that bound by
sqrt(1 + zeta^2) - zeta (0.57 at e = 0.1); 0.2 pi = 0.63 = w dt keeps a factor >= 1.8 to the
damped bound for every e >= 0.1, and still resolves the contact with 5 steps (accuracy needs more:
the peers' benchmark runs 26 steps per contact; a scene's `dt = "auto"` should use a smaller
safety, e.g. `AUTO_SAFETY` = 0.05, i.e. 20 steps per contact).

For the Hertz-type law (F = k delta^1.5) pass the tangent stiffness at the largest overlap the
engine accepts (`hertz_stiffness`). For the area law (NORMAL_AREA, F = k_A A_ov L, see
`solver.forces`) pass `area_law_stiffness`: the tangent stiffness S = (4/3) k_A L^2 (exact for
round contacts, an upper bound of k_A L^2 for flat ones) at the expected overlap delta_ref (the
law's reference overlap, 0.1 x the smaller semi-axis) with the longest chord L any pair of the
scene's shapes can have there, bounded by the shorter of the two caps of depth delta_ref
(a cap of a convex body holds every lens chord at that depth).
"""

from __future__ import annotations

import math

import numpy as np

from solver.errors import SolverError

__all__ = [
    "DT_SAFETY",
    "AUTO_SAFETY",
    "max_lever_arm",
    "effective_mass",
    "stable_dt",
    "check_dt",
    "hertz_stiffness",
    "cap_chord",
    "area_law_stiffness",
]

DT_SAFETY = 0.2
AUTO_SAFETY = 0.05
_SAMPLES = 4096


def max_lever_arm(shape) -> float:
    """Largest lever arm max |(p - c) x n| over the boundary of one superellipse.

    Args:
        shape: (4,) float64 [A m, B m, n1, n2].
    Returns:
        r_perp_max [m] (0 for a disc), from dense sampling of the first quadrant (the shape is
        symmetric about both axes) of the parametric boundary
        x = A cos^(2/n1) t, y = B sin^(2/n2) t with the implicit-gradient normal.
    """
    a, b, n1, n2 = (float(v) for v in shape)
    if a == b and n1 == 2.0 and n2 == 2.0:
        return 0.0
    t = np.linspace(0.0, 0.5 * np.pi, _SAMPLES)
    c = np.clip(np.cos(t), 0.0, 1.0)
    s = np.clip(np.sin(t), 0.0, 1.0)
    x = a * c ** (2.0 / n1)
    y = b * s ** (2.0 / n2)
    with np.errstate(divide="ignore", invalid="ignore"):
        gx = n1 / a * (x / a) ** (n1 - 1.0)
        gy = n2 / b * (y / b) ** (n2 - 1.0)
    g = np.hypot(gx, gy)
    ok = g > 0
    r = np.abs(x[ok] * gy[ok] - y[ok] * gx[ok]) / g[ok]
    return float(r.max()) if r.size else 0.0


def effective_mass(shape, mass, inertia) -> np.ndarray:
    """Smallest effective contact mass of each particle, 1 / m_eff = 1 / m + r_perp_max^2 / I.

    Args:
        shape: (N, 4) float64 [A m, B m, n1, n2].
        mass: (N,) float64 [kg].
        inertia: (N,) float64 [kg m^2].
    Returns:
        (N,) float64 [kg]; the lever arm is computed once per distinct shape row.
    """
    shape = np.ascontiguousarray(shape, dtype=np.float64).reshape(-1, 4)
    mass = np.asarray(mass, dtype=np.float64).reshape(-1)
    inertia = np.asarray(inertia, dtype=np.float64).reshape(-1)
    if shape.shape[0] == 0:
        return np.zeros(0)
    uniq, inv = np.unique(shape, axis=0, return_inverse=True)
    arms = np.array([max_lever_arm(row) for row in uniq])[np.asarray(inv).reshape(-1)]
    with np.errstate(divide="ignore"):
        inv_m = 1.0 / mass + np.where(inertia > 0, arms**2 / np.where(inertia > 0, inertia, 1.0), 0.0)
    return 1.0 / inv_m


def hertz_stiffness(k_hertz: float, delta_max: float) -> float:
    """Tangent stiffness dF/d delta = 1.5 k delta^0.5 [N/m] of F = k delta^1.5 at delta_max [m]."""
    return 1.5 * float(k_hertz) * math.sqrt(max(float(delta_max), 0.0))


def cap_chord(shape, depth: float, n_dir: int = 180) -> float:
    """Longest chord [m] of a cap of the given depth [m] cut off one superellipse, over all
    directions (boundary sampled with 1024 points per quadrant, n_dir directions over pi)."""
    a, b, n1, n2 = (float(v) for v in shape)
    t = np.linspace(0.0, 0.5 * np.pi, 1024)
    x = a * np.clip(np.cos(t), 0.0, 1.0) ** (2.0 / n1)
    y = b * np.clip(np.sin(t), 0.0, 1.0) ** (2.0 / n2)
    px = np.concatenate([x, -x, -x, x])
    py = np.concatenate([y, y, -y, -y])
    phi = np.linspace(0.0, np.pi, n_dir, endpoint=False)  # the shape is centrally symmetric
    c = np.cos(phi)[:, None]
    s = np.sin(phi)[:, None]
    proj = px[None, :] * c + py[None, :] * s
    perp = -px[None, :] * s + py[None, :] * c
    sel = proj >= proj.max(axis=1, keepdims=True) - depth
    hi = np.where(sel, perp, -np.inf).max(axis=1)
    lo = np.where(sel, perp, np.inf).min(axis=1)
    return float((hi - lo).max())


def area_law_stiffness(shape, kn_max: float) -> float:
    """Upper bound [N/m] of the area law's tangent stiffness at its reference overlap over every
    pair of the scene's shapes (module docstring; k_A from `solver.forces.area_stiffness`).

    For a pair (p, q) with b_p <= b_q, delta_ref = AREA_REF_FRACTION b_p and the chord is at most
    the cap chord c_p(delta_ref); 1 / R* <= 1 / r_p + 1 / r_min (r_min: the smallest equal-area
    radius of the shapes with b >= b_p), so S <= (4/3) 3 kn (1/r_p + 1/r_min) c_p^2 / (16 delta_ref): one cap
    per distinct shape, not per pair. Walls are covered by the same bound: flat and convex ones
    (R* = r_p, and a chord no longer than on a flat wall), and concave arcs, whose longer chord
    is offset by R* = r_p R / (R - r_p) (`solver.forces.area_stiffness_arc`).

    Args: shape: (N, 4) [A m, B m, n1, n2]; kn_max: stiffest linear-law kn of the scene [N/m].
    """
    from solver.forces import AREA_REF_FRACTION, equivalent_radius

    uniq = np.unique(np.ascontiguousarray(shape, dtype=np.float64).reshape(-1, 4), axis=0)
    if uniq.shape[0] == 0:
        return float(kn_max)
    semi = np.minimum(uniq[:, 0], uniq[:, 1])
    order = np.argsort(semi, kind="stable")
    uniq = uniq[order]
    semi = semi[order]
    req = np.array([equivalent_radius(*row) for row in uniq])
    # partners of shape k with b >= b_k: the smallest of their radii (suffix minimum)
    rpart = np.minimum.accumulate(req[::-1])[::-1]
    best = 0.0
    for row, b, r, rp in zip(uniq, semi, req, rpart):
        dref = AREA_REF_FRACTION * b
        L = cap_chord(row, dref)
        best = max(best, 4.0 / 3.0 * 3.0 * float(kn_max) * (1.0 / r + 1.0 / rp) * L * L / (16.0 * dref))
    return max(best, float(kn_max))


def stable_dt(shape, mass, inertia, kn_max: float, safety: float = DT_SAFETY) -> float:
    """Largest time step the engine accepts for these seeds.

    Args:
        shape: (N, 4) float64 [A m, B m, n1, n2].
        mass: (N,) float64 [kg].
        inertia: (N,) float64 [kg m^2].
        kn_max: stiffest normal contact [N/m].
        safety: fraction of the undamped pair contact duration (module docstring).
    Returns:
        dt_max = safety * pi * sqrt(m* / kn_max) [s], m* = min(m_eff) / 2.
    """
    if not (kn_max > 0 and math.isfinite(kn_max)):
        raise SolverError(f"stable_dt: kn_max = {kn_max!r} N/m, expected a positive finite stiffness")
    meff = effective_mass(shape, mass, inertia)
    if meff.size == 0:
        return math.inf
    m_star = 0.5 * float(meff.min())
    return safety * math.pi * math.sqrt(m_star / float(kn_max))


def check_dt(dt: float, shape, mass, inertia, kn_max: float, safety: float = DT_SAFETY) -> float:
    """Refuse a time step above `stable_dt`; return the limit [s] otherwise.

    Raises:
        SolverError: "dt = X s is above the stable limit Y s for this scene (stiffest contact
        kn = ... N/m, lightest effective mass ... kg)".
    """
    if not (dt > 0 and math.isfinite(dt)):
        raise SolverError(f"dt = {dt!r} s: expected a positive finite time step")
    limit = stable_dt(shape, mass, inertia, kn_max, safety)
    if dt > limit:
        meff = effective_mass(shape, mass, inertia)
        raise SolverError(
            f"dt = {dt:.4g} s is above the stable limit {limit:.4g} s for this scene "
            f"(stiffest contact kn = {kn_max:.4g} N/m, lightest effective mass "
            f"{float(meff.min()):.4g} kg; at least {1.0 / safety:.0f} steps per contact)"
        )
    return limit
