"""Wall joints (polyline vertices, chains of arcs, CAD T-joints): one seed touching walls at their
shared end must feel the solid once, not twice, and from the right side.

References: the same seed on one unbroken wall (a joint must not change the equilibrium overlap
under gravity, delta = m g / kn for the linear law); at a convex corner the seed's true overlap
with the solid wedge from shapely polygons (the minimum translation distance of the dense seed
polygon out of the wedge, and for a disc the disc-wedge distance `shapely.distance`); at a
concave box corner the two analytic face depths; the raw narrow phase of one wall
(`walls.wall_contact_batch`) for the geometry of the one contact kept.

The static checks call the engine's wall pass `solver.forces._wall_rows` directly (one seed, all
walls, zero velocity and no damping, so the force is kn * sum of the kept overlaps along their
normals); one short engine run checks a seed sliding over a convex step gains no energy.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from solver.engine import simulate
from solver.errors import SolverError
from solver.forces import _wall_rows
from solver.model import WALL_ARC, WALL_SEGMENT
from solver.shapes import bounding_radius
from solver.walls import (JOINT_CONCAVE, JOINT_CONVEX, JOINT_MAX, JOINT_SMOOTH, JOINT_SMOOTH_KIND,
                          joint_kind, wall_contact_batch, wall_endpoints, wall_joints)

from test_engine_scenes import R, disc_props, make_model, shape_props

KN = 1e4
SHAPES = {
    "disc": None,
    "ellipse": [R * 1.3, R / 1.3, 2.0, 2.0],
    "superellipse": [R * 1.2, R / 1.2, 3.0, 3.0],
}
DISC = [R, R, 2.0, 2.0]
N4 = [1.2 * R, R / 1.2, 4.0, 4.0]
L = 0.05  # [m] wall length


# ---------------------------------------------------------------------------------------- helpers
def _wall_arrays(walls):
    W = len(walls)
    wk = np.array([w[0] for w in walls], dtype=np.int64)
    wp = np.zeros((W, 8))
    for k, w in enumerate(walls):
        wp[k, : len(w) - 1] = w[1:]
    return wk, wp


def wall_pass(x, y, th, shape, walls):
    """The engine's wall pass for one seed at rest: (contacts kept, force / kn (2,) [m], kept (W,)
    bool)."""
    shape = np.asarray(shape, dtype=np.float64).reshape(1, 4)
    disc = bool(shape[0, 0] == shape[0, 1] and shape[0, 2] == 2.0 and shape[0, 3] == 2.0)
    rb0 = shape[0, 0] if disc else float(np.asarray(bounding_radius(shape)).reshape(-1)[0])
    rb = np.array([rb0])
    wk, wp = _wall_arrays(walls)
    W = len(walls)
    wpart = np.zeros(W, dtype=np.int64)
    joint, jend, jflag = wall_joints(wk, wp, wpart)  # encoded as solver.engine._Setup does
    wj = np.where(joint >= 0, ((2 * joint + jend) << 3) | jflag, -1).astype(np.int64)
    frc = np.zeros((1, 2))
    wcode = np.zeros(W, dtype=np.int8)
    z11 = np.zeros((1, 1))
    i64, u8 = np.int64, np.uint8
    nc = _wall_rows(
        0, 1, np.array([[x, y]]), np.array([th]), np.zeros((1, 2)), np.zeros(1), shape, rb,
        np.array([disc], dtype=u8), np.array([1e-4]), np.array([1e-10]), np.zeros(1, dtype=i64),
        np.ones(1, dtype=u8), np.array([shape[0, :2].min()]), np.array([0, W], dtype=i64),
        np.arange(W, dtype=i64), np.zeros((W, 3)), np.zeros((W, 4)), wcode, frc, np.zeros(1),
        wk, wp, wpart, np.zeros(W, dtype=i64), wj, np.zeros(W, dtype=u8), np.zeros((1, 2)),
        np.zeros((1, 6)), np.array([[1.0, 0.0]]), np.zeros(1, dtype=u8), np.full((1, 1), KN),
        z11, z11, z11, z11, 0, 1e-10, 50, 1e-6, 1e-6, False, 10.0)[0]
    return int(nc), frc[0] / KN, wcode != 0


def seed_polygon(x, y, th, shape, m=720):
    """(m, 2) [m] boundary points of the posed superellipse."""
    A, B, n1, n2 = shape
    t = np.linspace(0.0, 2.0 * np.pi, m, endpoint=False)
    c, s = np.cos(t), np.sin(t)
    px = A * np.sign(c) * np.abs(c) ** (2.0 / n1)
    py = B * np.sign(s) * np.abs(s) ** (2.0 / n2)
    ct, st = math.cos(th), math.sin(th)
    return np.column_stack((x + ct * px - st * py, y + st * px + ct * py))


def wedge_mtd(pts, t1, t2, m=721):
    """Minimum translation distance [m] of a convex point set out of the wedge {V + a t1 + b t2,
    a, b >= 0} (V = 0) and its direction: min over the wedge's normal cone of max_p (-p . n)."""
    n1 = np.array((t1[1], -t1[0]))
    n2 = np.array((-t2[1], t2[0]))
    n1 = -n1 if n1 @ t2 > 0 else n1
    n2 = -n2 if n2 @ t1 > 0 else n2
    b1, b2 = math.atan2(n1[1], n1[0]), math.atan2(n2[1], n2[0])
    span = (b2 - b1) % (2.0 * math.pi)
    if span > math.pi:
        b1, span = b2, 2.0 * math.pi - span
    ang = b1 + np.linspace(0.0, span, m)
    N = np.column_stack((np.cos(ang), np.sin(ang)))
    depth = (-(pts @ N.T)).max(axis=0)
    k = int(np.argmin(depth))
    return float(depth[k]), N[k]


def corner(alpha_deg):
    """A convex corner, nose up at the origin: wall 0 runs down-right into it, wall 1 out of it
    down-left; returns (walls, t1, t2, shapely wedge)."""
    al = math.radians(alpha_deg)
    t1 = np.array((math.sin(al / 2), -math.cos(al / 2)))
    t2 = np.array((-math.sin(al / 2), -math.cos(al / 2)))
    walls = [(WALL_SEGMENT, L * t1[0], L * t1[1], 0.0, 0.0),
             (WALL_SEGMENT, 0.0, 0.0, L * t2[0], L * t2[1])]
    return walls, t1, t2, Polygon([(0.0, 0.0), tuple(L * t1), tuple(L * t2)])


def place(shape, th, phi_deg, t1, t2, frac):
    """Centre (x, y) [m] on the ray at phi_deg from the nose where the seed's true overlap with the
    wedge (wedge_mtd) is frac of its smaller semi-axis."""
    u = np.array((math.cos(math.radians(phi_deg)), math.sin(math.radians(phi_deg))))
    pts0 = seed_polygon(0.0, 0.0, th, shape)
    lo, hi = 0.0, 4.0 * R
    for _ in range(40):
        d = 0.5 * (lo + hi)
        if wedge_mtd(pts0 + d * u, t1, t2)[0] > frac * min(shape[:2]):
            lo = d
        else:
            hi = d
    return 0.5 * (lo + hi) * u


def _rest_height(walls, x0, shape, theta=0.0):
    """Centre height [m] of one seed at rest on `walls` after 0.04 s, starting at rest just touching."""
    b = R if shape is None else shape[1]
    m = make_model([(x0, b)], shape=shape, theta=[theta], walls=walls, kn=KN, e=0.3, mu=0.5,
                   dt=1e-5, duration=0.04, output_interval=0.04)
    frames = []
    res = simulate(m, on_frame=frames.append, checkpoint_every_frame=False)
    assert res.status == "finished", res.message
    return float(frames[-1].pos[0, 1])


# -------------------------------------------------------------------------------- the joint table
def test_wall_joints_table():
    walls = np.zeros((5, 8))
    kind = np.array([WALL_SEGMENT, WALL_SEGMENT, WALL_ARC, WALL_SEGMENT, WALL_ARC])
    walls[0, :4] = (-1.0, 0.0, 0.0, 0.0)
    walls[1, :4] = (0.0, 0.0, 1.0, 0.0)                      # shares (0, 0) with wall 0
    walls[2, :5] = (1.0, 1.0, 1.0, -math.pi / 2, 0.0)         # starts at (1, 0): wall 1's end
    walls[3, :4] = (2.0, 1.0 + 5e-8, 3.0, 1.0)                # within JOINT_TOL of the arc's end (2, 1)
    walls[4, :5] = (5.0, 5.0, 1.0, 0.0, 2.0 * math.pi)        # a full circle: no ends
    ends = wall_endpoints(kind, walls)
    np.testing.assert_allclose(ends[2], [[1.0, 0.0], [2.0, 1.0]], atol=1e-15)
    j, e, f = wall_joints(kind, walls)
    assert j.shape == (5, 2, JOINT_MAX)
    assert j[:, :, 0].tolist() == [[-1, 1], [0, 2], [1, 3], [2, -1], [-1, -1]]
    assert (j[:, :, 1:] == -1).all()
    assert e[:, :, 0].tolist() == [[-1, 0], [1, 0], [1, 0], [1, -1], [-1, -1]]
    # collinear segments and the tangent arc are smooth; the arc meets wall 3 at a right angle
    # (its tangent at (2, 1) is +y, wall 3 leaves along +x): a corner
    smooth = (f[:, :, 0] & JOINT_SMOOTH) != 0
    assert smooth.tolist() == [[False, True], [True, True], [True, False], [False, False], [False, False]]
    # walls on different parts are never joined
    j2, _, _ = wall_joints(kind, walls, wall_part=np.array([0, 1, 1, 1, 1]))
    assert j2[0, 1, 0] == -1 and j2[1, 0, 0] == -1 and j2[1, 1, 0] == 2


def test_three_walls_at_one_point_are_all_joined():
    """A CAD T-joint: a line ending where an arc and another line end links all three pairs."""
    walls = [(WALL_SEGMENT, -L, 0.0, 0.0, 0.0), (WALL_SEGMENT, 0.0, 0.0, L, 0.0),
             (WALL_ARC, 0.02, 0.0, 0.02, math.pi, math.pi + 0.5)]  # from (0, 0) along -y
    kind, p = _wall_arrays(walls)
    j, e, f = wall_joints(kind, p)
    assert j[0, 1, :2].tolist() == [1, 2] and e[0, 1, :2].tolist() == [0, 0]
    assert j[1, 0, :2].tolist() == [0, 2] and e[1, 0, :2].tolist() == [1, 0]
    assert j[2, 0, :2].tolist() == [0, 1] and e[2, 0, :2].tolist() == [1, 0]
    smooth = (f & JOINT_SMOOTH) != 0
    assert smooth[0, 1, 0] and not smooth[0, 1, 1] and not smooth[2, 0, 0]


def test_too_many_walls_at_one_point_is_an_error():
    n = JOINT_MAX + 2
    walls = [(WALL_SEGMENT, 0.0, 0.0, math.cos(2 * math.pi * k / n), math.sin(2 * math.pi * k / n))
             for k in range(n)]
    kind, p = _wall_arrays(walls)
    with pytest.raises(ValueError, match=r"walls 0, 1, .* all end at \(0, 0\) m: at most"):
        wall_joints(kind, p)
    with pytest.raises(SolverError, match="at most"):
        simulate(make_model([(0.5, 0.5)], walls=walls, duration=1e-5, output_interval=1e-5))


def test_joint_kind_is_seen_from_the_seed():
    """A box corner (walls 0 and 1 meet at the origin at a right angle): from inside the box
    (x, y > 0) it is concave, from anywhere else convex; a collinear joint is smooth."""
    walls = [(WALL_SEGMENT, L, 0.0, 0.0, 0.0), (WALL_SEGMENT, 0.0, 0.0, 0.0, L),
             (WALL_SEGMENT, L, 0.0, 2 * L, 0.0)]
    kind, p = _wall_arrays(walls)
    j, _, f = wall_joints(kind, p)
    assert j[0, 1, 0] == 1 and j[0, 0, 0] == 2
    pts = [(1e-3, 2e-3), (-1e-3, 2e-3), (1e-3, -2e-3), (-1e-3, -1e-3)]
    want = [JOINT_CONCAVE] + 3 * [JOINT_CONVEX]
    assert joint_kind(kind, p, 0, 1, f[0, 1, 0], pts).tolist() == want
    assert joint_kind(kind, p, 1, 0, f[1, 0, 0], pts).tolist() == want
    assert joint_kind(kind, p, 0, 2, f[0, 0, 0], pts).tolist() == 4 * [JOINT_SMOOTH_KIND]
    # a pocket's sharp lip: the pocket's round side (an arc about (0, R0) rising to (R0, R0)) meets
    # the flat top there; the solid is the wedge right of the arc and below the top, so the lip is
    # convex both from inside the pocket and from above, concave only from inside that wedge
    R0 = 0.01
    walls = [(WALL_ARC, 0.0, R0, R0, -math.pi / 2, 0.0), (WALL_SEGMENT, R0, R0, 2 * R0, R0)]
    kind, p = _wall_arrays(walls)
    j, _, f = wall_joints(kind, p)
    assert j[0, 1, 0] == 1
    pts = [(0.9 * R0, 0.9 * R0), (1.05 * R0, 1.1 * R0), (1.1 * R0, 0.9 * R0)]
    assert joint_kind(kind, p, 0, 1, f[0, 1, 0], pts).tolist() == [JOINT_CONVEX, JOINT_CONVEX,
                                                                   JOINT_CONCAVE]


# --------------------------------------------------------------------------------- convex corners
@pytest.mark.parametrize("alpha", [90.0, 45.0])
def test_disc_at_a_convex_corner_feels_the_wedge_once(alpha):
    """A disc around the nose of a 90 / 45 deg wedge, from the face of one wall over the vertex to
    the other's: one contact, the overlap and normal of the exact disc-wedge distance."""
    walls, t1, t2, wedge = corner(alpha)
    for phi in np.arange(-90 + alpha / 2 + 4, 270 - alpha / 2 - 3, 12):
        x, y = place(DISC, 0.0, phi, t1, t2, 0.1)
        nc, f, kept = wall_pass(x, y, 0.0, DISC, walls)
        dist = wedge.distance(Point(x, y))
        assert nc == 1, (phi, kept)
        assert np.hypot(*f) == pytest.approx(R - dist, rel=1e-9, abs=1e-12), phi
        # pushed straight away from the nearest point of the wedge
        near = np.array(wedge.exterior.interpolate(wedge.exterior.project(Point(x, y))).coords[0])
        away = (np.array((x, y)) - near) / dist
        assert float(f @ away) / np.hypot(*f) > 1.0 - 1e-9, phi


@pytest.mark.parametrize("alpha", [90.0, 45.0])
def test_n4_seed_at_a_convex_corner_feels_the_wedge_once(alpha):
    """An n = 4 seed (1.2 : 1 / 1.2) round the nose of the wedge in three orientations: one contact,
    equal to the raw contact of the wall kept (a face, or the vertex contact with the nose), within
    25 % of the true overlap (the paper's vertex ray is not the minimum translation: it is longer
    when the ray leaves the seed obliquely) and never pointing into the solid."""
    walls, t1, t2, wedge = corner(alpha)
    kind, p = _wall_arrays(walls)
    ratios = []
    for th in (0.0, 0.6, 1.3):
        for phi in np.arange(-90 + alpha / 2 + 4, 270 - alpha / 2 - 3, 18):
            x, y = place(N4, th, phi, t1, t2, 0.1)
            ref, nref = wedge_mtd(seed_polygon(x, y, th, N4), t1, t2)
            nc, f, kept = wall_pass(x, y, th, N4, walls)
            assert nc == 1, (th, phi, kept)
            w = int(np.flatnonzero(kept)[0])
            ov, nrm, _, ok = wall_contact_batch([x, y, th], N4, kind[w], p[w])
            assert ok[0]
            np.testing.assert_allclose(f, -ov[0] * nrm[0], rtol=1e-9, atol=1e-15)
            ratios.append(np.hypot(*f) / ref)
            assert 0.8 < ratios[-1] < 1.25, (th, phi, ratios[-1])
            assert float(f @ nref) > 0.5 * np.hypot(*f), (th, phi)  # within 60 deg of the true push
    assert np.median(ratios) == pytest.approx(1.0, abs=0.03)


def test_wrong_side_face_at_a_sharp_corner_is_dropped():
    """Round a 25 deg knife edge a seed beyond one face also cuts the other wall's full line from
    the wedge's inside: that face contact pushed the seed the wrong way (before: 1.32 - 1.65 times
    the true overlap, two contacts); now one contact, the true disc-wedge overlap."""
    walls, t1, t2, wedge = corner(25.0)
    for phi in (-29.0, -20.0, 196.0, 205.0):
        x, y = place(DISC, 0.0, phi, t1, t2, 0.3)
        nc, f, kept = wall_pass(x, y, 0.0, DISC, walls)
        assert nc == 1, (phi, kept)
        assert np.hypot(*f) == pytest.approx(R - wedge.distance(Point(x, y)), rel=1e-9)
    # an ellipse 1.6 : 1 / 1.6 round a 45 deg nose (before: both walls' faces, 1.07 x the overlap)
    walls, t1, t2, wedge = corner(45.0)
    ell = [1.6 * R, R / 1.6, 2.0, 2.0]
    x, y = place(ell, 0.0, 188.0, t1, t2, 0.3)
    nc, f, kept = wall_pass(x, y, 0.0, ell, walls)
    ref, nref = wedge_mtd(seed_polygon(x, y, 0.0, ell), t1, t2)
    assert nc == 1 and kept.tolist() == [False, True]
    assert np.hypot(*f) / ref == pytest.approx(1.0, abs=0.05)
    assert float(f @ nref) / np.hypot(*f) > math.cos(math.radians(2.0))


# -------------------------------------------------------------------------------- concave corners
@pytest.mark.parametrize("name", ["disc", "n4"])
def test_seed_in_a_box_corner_keeps_both_faces(name):
    """A seed in the inside corner of a box touches the floor and the side: two contacts, each the
    wall's own (for the disc the analytic depths R - x and R - y)."""
    shape = DISC if name == "disc" else [R, R, 4.0, 4.0]
    walls = [(WALL_SEGMENT, L, 0.0, 0.0, 0.0), (WALL_SEGMENT, 0.0, 0.0, 0.0, L)]
    kind, p = _wall_arrays(walls)
    x, y = 0.93 * R, 0.96 * R
    nc, f, kept = wall_pass(x, y, 0.0, shape, walls)
    assert nc == 2 and kept.all()
    ov, nrm, _, _ = wall_contact_batch([x, y, 0.0], shape, kind, p)
    np.testing.assert_allclose(f, -(ov[:, None] * nrm).sum(axis=0), rtol=1e-12)
    if name == "disc":
        np.testing.assert_allclose(f, [R - x, R - y], rtol=1e-9)


# ------------------------------------------------------------------------------------ three walls
@pytest.mark.parametrize("third", ["line", "arc"])
@pytest.mark.parametrize("shape", [DISC, N4], ids=["disc", "n4"])
def test_three_wall_joint_counts_the_floor_once(third, shape):
    """A floor drawn as two lines meeting at the origin where a third wall (a line, or an arc
    starting there) runs down from the joint: a seed on the floor over the joint feels exactly the
    unbroken floor (before: the third wall's vertex contact survived, about twice the force)."""
    under = ((WALL_SEGMENT, 0.0, -L, 0.0, 0.0) if third == "line"
             else (WALL_ARC, 0.02, 0.0, 0.02, math.pi, math.pi + 0.5))
    walls = [(WALL_SEGMENT, -L, 0.0, 0.0, 0.0), (WALL_SEGMENT, 0.0, 0.0, L, 0.0), under]
    floor = [(WALL_SEGMENT, -L, 0.0, L, 0.0)]
    b = shape[1]
    for x0 in (0.3 * R, -0.3 * R, 0.05 * R):
        nc, f, kept = wall_pass(x0, 0.95 * b, 0.0, shape, walls)
        nc1, f1, _ = wall_pass(x0, 0.95 * b, 0.0, shape, floor)
        assert nc == 1 and not kept[2], (x0, kept)
        np.testing.assert_allclose(f, f1, rtol=1e-6, atol=1e-12 * R)


# ---------------------------------------------------------------------------------- smooth joints
@pytest.mark.parametrize("name", list(SHAPES))
@pytest.mark.parametrize("split", [0.0, 0.3e-3, -0.7e-3, 1.5e-3])
def test_collinear_split_floor_equals_one_floor(name, split):
    """A floor drawn as two collinear segments meeting under the seed (at its centre, or off it
    by a fraction of its size) holds the seed at the height of the unbroken floor."""
    shape = SHAPES[name]
    one = [(WALL_SEGMENT, -0.05, 0.0, 0.05, 0.0)]
    two = [(WALL_SEGMENT, -0.05, 0.0, split, 0.0), (WALL_SEGMENT, split, 0.0, 0.05, 0.0)]
    b = R if shape is None else shape[1]
    h1 = _rest_height(one, 0.0, shape)
    h2 = _rest_height(two, 0.0, shape)
    delta = b - h1
    mass = shape_props(shape)[0][0] if shape is not None else disc_props(1)[1][0]
    assert delta == pytest.approx(mass * 9.81 / KN, rel=1e-3)  # the linear law at rest
    assert abs(h2 - h1) <= 1e-3 * delta, (h1, h2, delta)


@pytest.mark.parametrize("name", list(SHAPES))
def test_tangent_line_arc_joint(name):
    """A flat floor that runs into a tangent arc (the bottom of a cell, drawn as a bulged
    polyline): a seed resting on the tangent point sinks in as on the flat floor (to a few per
    cent, the arc's curvature), not half as deep as it would with the joint counted twice."""
    shape = SHAPES[name]
    rc = 0.05
    walls = [(WALL_SEGMENT, -0.05, 0.0, 0.0, 0.0),
             (WALL_ARC, 0.0, rc, rc, -math.pi / 2, -math.pi / 2 + 0.5)]
    b = R if shape is None else shape[1]
    flat = b - _rest_height([(WALL_SEGMENT, -0.05, 0.0, 0.05, 0.0)], 0.0, shape)
    # the contact chord is only ~0.06 mm wide at rest: offsets of 0.01 mm keep it across the joint
    for x0 in (0.0, 1e-5, -1e-5):
        joint = b - _rest_height(walls, x0, shape)
        assert joint == pytest.approx(flat, rel=0.05), (x0, joint, flat)


def test_drum_of_arcs_equals_one_circle():
    """A seed pressed into a drum drawn as four quarter arcs (smooth joints) at one of the joints
    feels exactly the full circle's wall (the general path for the ellipse, the disc fast path)."""
    Rd = 0.02
    quarters = [(WALL_ARC, 0.0, 0.0, Rd, k * math.pi / 2, (k + 1) * math.pi / 2) for k in range(4)]
    circle = [(WALL_ARC, 0.0, 0.0, Rd, 0.0, 2.0 * math.pi)]
    for shape in (DISC, SHAPES["ellipse"]):
        b = shape[1]
        x, y = (Rd - 0.9 * b), 1e-5  # at the joint at angle 0, the seed's B axis radial
        nc, f, _ = wall_pass(x, y, math.pi / 2, shape, quarters)
        nc1, f1, _ = wall_pass(x, y, math.pi / 2, shape, circle)
        assert nc == nc1 == 1
        np.testing.assert_allclose(f, f1, rtol=1e-6)


@pytest.mark.parametrize("name", list(SHAPES))
def test_convex_corner_counts_the_vertex_once(name):
    """A seed pressed onto a table's edge (the corner of two segments) gets one vertex contact: the
    first step's impulse equals the one from the top segment alone."""
    shape = SHAPES[name]
    b = R if shape is None else shape[1]
    a = R if shape is None else shape[0]
    top = (WALL_SEGMENT, -0.05, 0.0, 0.0, 0.0)
    side = (WALL_SEGMENT, 0.0, 0.0, 0.0, -0.05)
    pos = [(0.3 * a, 0.9 * b)]  # the corner (0, 0) is inside the seed, beyond both faces' spans

    def first_step_velocity(walls):
        m = make_model(pos, shape=shape, walls=walls, kn=KN, e=0.3, mu=0.0, dt=1e-6, duration=2e-6,
                       output_interval=2e-6)
        frames = []
        res = simulate(m, on_frame=frames.append, checkpoint_every_frame=False)
        assert res.status == "finished", res.message
        return np.array(frames[-1].vel[0])

    v1 = first_step_velocity([top])
    v2 = first_step_velocity([top, side])
    v3 = first_step_velocity([side, top])
    assert np.linalg.norm(v1) > 0.0
    # the lower-index wall's vertex contact is kept: with the top first, exactly the top alone
    np.testing.assert_allclose(v2, v1, rtol=1e-12, atol=0.0)
    # with the side first, the side's vertex contact (the same for a disc; another bisector
    # otherwise, but one contact, not two)
    if shape is None:
        np.testing.assert_allclose(v3, v1, rtol=1e-9)
    else:
        assert 0.5 < np.linalg.norm(v3) / np.linalg.norm(v1) < 1.5


# ------------------------------------------------------------------------------------- engine run
@pytest.mark.parametrize("shape", [None, N4], ids=["disc", "n4"])
def test_sliding_over_a_convex_step_gains_no_energy(shape):
    """A seed slides along a table top (friction 0.2) and over its 90 deg edge under gravity: its
    kinetic energy never exceeds the initial kinetic + potential energy (no kick at the corner),
    and it does go over the edge and fall."""
    b = R if shape is None else shape[1]
    walls = [(WALL_SEGMENT, -0.05, 0.0, 0.0, 0.0), (WALL_SEGMENT, 0.0, 0.0, 0.0, -0.05)]
    m = make_model([(-0.006, b)], shape=shape, vel=[(0.25, 0.0)], walls=walls, kn=KN, e=0.5,
                   mu=0.2, dt=1e-5, duration=0.12, output_interval=1e-3)
    frames = []
    res = simulate(m, on_frame=frames.append, checkpoint_every_frame=False)
    assert res.status == "finished", res.message
    mass = shape_props(shape)[0][0] if shape is not None else disc_props(1)[1][0]
    inertia = shape_props(shape)[1][0] if shape is not None else disc_props(1)[2][0]

    def energy(fr):
        ke = 0.5 * mass * float(fr.vel[0] @ fr.vel[0]) + 0.5 * inertia * float(fr.omega[0]) ** 2
        return ke, mass * 9.81 * float(fr.pos[0, 1])

    ke0, pe0 = energy(frames[0])
    for fr in frames:
        ke, pe = energy(fr)
        assert ke + pe <= (ke0 + pe0) * (1.0 + 1e-3), (fr.t, ke, pe, ke0, pe0)
    assert frames[-1].pos[0, 0] > 0.0 and frames[-1].pos[0, 1] < -0.01  # over the edge, falling
