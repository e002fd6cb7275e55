"""Prescribed motions of parts: knot tables for the solver, rotation centre and cell count detection.

Motion kinds (scene ``motion = {...}``) and the tables they compile to (`solver.model`):

* ``fixed`` (default): MOTION_FIXED, one knot at t = 0 with zero speed.
* ``rotate``: MOTION_ROTATE, ω(t) [rad/s] piecewise linear in knots (t [s], ω), held after the
  last knot. ``rpm = r``: one knot (0, ω). ``ramp = {rpm = r, time = T}``: knots (0, 0), (T, ω),
  a linear start from rest. ``table = [[t, rpm], ...]``: knots as given (first t = 0).
  ω = sign · 2π · rpm / 60 with sign +1 for ``direction = "ccw"`` (default, counter-clockwise in
  the drawing's x-y frame), -1 for ``"cw"``.
* ``translate``: MOTION_TRANSLATE, v(t) [m/s] piecewise linear: ``velocity = [vx, vy]`` one knot,
  or ``table = [[t, vx, vy], ...]``.

``center = "auto"`` (default for rotations): the centre of the part's largest circle. A circle is
a full CIRCLE, or a group of arcs on the part's layers that share centre and radius (within
`CENTER_TOL`) and together cover at least 180° — so a rim broken by cell pockets still counts.
The largest radius wins; no circle is an error asking for ``center = [x, y]``.

Cells per revolution (``[report] cells = "auto"``): the wheel's primitives (circles about the centre
excluded) are grouped by a rotation-invariant signature (kind, length, distance of the start, middle
and end points from the centre, radius for arcs, and the handedness: the tangential extent from the
end nearer the centre to the farther one, so that the mirrored walls of a pocket are two groups). A group of m >= 2 members whose angular
positions about the centre are equally spaced by 2π/m is an m-fold repeated feature. The cell count
is the m that accounts for the most primitives (ties: the m of more distinct features, then the
larger m) — a cell pocket drawn with k primitives contributes k groups of n members, the rim arcs
between the cells one more. (Radial side walls half a pitch apart form one evenly spaced group of
2n: it ties with the rim and bottom arcs' n, and those are two features.)
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

__all__ = [
    "CENTER_TOL",
    "motion_table",
    "detect_center",
    "count_cells",
    "steady_rpm",
]

#: Centres / radii closer than this [m] are the same circle (CAD exports are accurate to ~1e-9 m).
CENTER_TOL = 1e-6
#: Two features are the same if their signature lengths differ by less than this [m].
SIGNATURE_TOL = 1e-6
#: Angular tolerance [rad] of "equally spaced".
SPACING_TOL = 1e-4

_FIXED, _ROTATE, _TRANSLATE = 0, 1, 2


def motion_table(motion):
    """Knot table of one part's motion.

    Args:
        motion: a validated `modeler.scene.MotionSpec`.

    Returns:
        (kind int (MOTION_*), t (K,) [s], omega (K,) [rad/s], vel (K, 2) [m/s]).
    """
    if motion.kind == "rotate":
        sign = 1.0 if motion.direction == "ccw" else -1.0
        w = sign * 2.0 * math.pi / 60.0
        if motion.rpm is not None:
            t, omega = [0.0], [w * motion.rpm]
        elif motion.ramp is not None:
            t, omega = [0.0, motion.ramp["time"]], [0.0, w * motion.ramp["rpm"]]
        else:
            t = [row[0] for row in motion.table]
            omega = [w * row[1] for row in motion.table]
        return _ROTATE, np.array(t), np.array(omega), np.zeros((len(t), 2))
    if motion.kind == "translate":
        if motion.velocity is not None:
            return (_TRANSLATE, np.zeros(1), np.zeros(1), np.array([motion.velocity], dtype=float))
        t = [row[0] for row in motion.table]
        vel = [[row[1], row[2]] for row in motion.table]
        return _TRANSLATE, np.array(t), np.zeros(len(t)), np.array(vel, dtype=float)
    return _FIXED, np.zeros(1), np.zeros(1), np.zeros((1, 2))


def steady_rpm(motion) -> float | None:
    """|rpm| after the last knot (the speed the report uses), or None for a non-rotating part."""
    if motion.kind != "rotate":
        return None
    if motion.rpm is not None:
        return abs(motion.rpm)
    if motion.ramp is not None:
        return abs(motion.ramp["rpm"])
    return abs(motion.table[-1][1])


def detect_center(arcs) -> tuple[np.ndarray, float] | None:
    """Centre of the largest circle among arcs (full circles or concentric arcs covering >= 180°).

    Args:
        arcs: iterable of `cadbridge.Arc` (center (2,) [m], radius [m], start, end [rad]).

    Returns:
        (center (2,) [m], radius [m]) or None if there is no such circle.
    """
    groups: list[list] = []  # [center, radius, covered span]
    for arc in arcs:
        span = float(arc.end - arc.start)
        for g in groups:
            if (abs(g[1] - arc.radius) <= CENTER_TOL
                    and float(np.hypot(*(g[0] - arc.center))) <= CENTER_TOL):
                g[2] += span
                break
        else:
            groups.append([np.array(arc.center, dtype=float), float(arc.radius), span])
    circles = [g for g in groups if g[2] >= math.pi - 1e-9]
    if not circles:
        return None
    best = max(circles, key=lambda g: g[1])
    return best[0], best[1]


def _angle(p, c) -> float:
    return math.atan2(p[1] - c[1], p[0] - c[0])


def count_cells(primitives, center) -> int | None:
    """Number of cells of a wheel: the dominant m-fold repeated feature about `center`.

    Args:
        primitives: the wheel part's `cadbridge` primitives (Segment, Arc, EllipticArc).
        center: (2,) [m] rotation centre.

    Returns:
        m >= 2, or None if no feature repeats.
    """
    c = np.asarray(center, dtype=float)
    feats = []
    for p in primitives:
        radius = float(getattr(p, "radius", 0.0))
        kind = type(p).__name__
        if kind == "Arc" and float(np.hypot(*(p.center - c))) <= CENTER_TOL \
                and p.end - p.start >= 2 * math.pi - 1e-9:
            continue  # a full circle about the centre repeats at every angle
        pts = [np.asarray(p.point_at(u), dtype=float) for u in (0.0, 0.5, 1.0)]
        ends = sorted(((float(np.hypot(*(q - c))), k) for k, q in ((0, pts[0]), (1, pts[2]))))
        r = [ends[0][0], ends[1][0]]
        # handedness: the tangential extent from the end nearer the centre to the farther one, as
        # seen from the middle point; a pocket's left and right walls are mirror images with the
        # same lengths and radii, and only this term (of opposite signs) tells them apart
        near, far = pts[2 * ends[0][1]], pts[2 * ends[1][1]]
        mid = pts[1] - c
        rm = float(np.hypot(*mid))
        hand = float(mid[0] * (far - near)[1] - mid[1] * (far - near)[0]) / rm if rm > 0 else 0.0
        if r[1] - r[0] <= SIGNATURE_TOL:
            hand = 0.0  # both ends as far from the centre (a rim arc): no nearer end to start from
        sig = np.array([float(p.length), r[0], r[1], float(np.hypot(*(pts[1] - c))), radius, hand])
        feats.append((kind, sig, _angle(pts[1], c)))
    groups: list[list] = []
    for kind, sig, ang in feats:
        for g in groups:
            if g[0] == kind and np.all(np.abs(g[1] - sig) <= SIGNATURE_TOL):
                g[2].append(ang)
                break
        else:
            groups.append([kind, sig, [ang]])
    votes: Counter = Counter()
    nfeat: Counter = Counter()
    for _, _, angles in groups:
        m = len(angles)
        if m < 2:
            continue
        a = np.sort(np.mod(angles, 2 * math.pi))
        gaps = np.diff(np.concatenate([a, [a[0] + 2 * math.pi]]))
        if np.all(np.abs(gaps - 2 * math.pi / m) <= SPACING_TOL):
            votes[m] += m
            nfeat[m] += 1
    if not votes:
        return None
    return max(votes, key=lambda m: (votes[m], nfeat[m], m))
