"""Wall joints (polyline vertices, chains of arcs): one seed touching two walls at their shared end
must feel the wall once, not twice.

References are the same seed on one unbroken wall (the joint must not change the equilibrium
overlap under gravity, delta = m g / kn for the linear law) and, at a convex corner, the single
wall whose end the seed rests on.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.engine import simulate
from solver.model import WALL_ARC, WALL_SEGMENT
from solver.walls import wall_endpoints, wall_joints

from test_engine_scenes import R, disc_props, make_model, shape_props

KN = 1e4
SHAPES = {
    "disc": None,
    "ellipse": [R * 1.3, R / 1.3, 2.0, 2.0],
    "superellipse": [R * 1.2, R / 1.2, 3.0, 3.0],
}


def _rest_height(walls, x0, shape, theta=0.0):
    """Centre height [m] of one seed at rest on `walls` after 0.04 s, starting at rest just touching."""
    b = R if shape is None else shape[1]
    m = make_model([(x0, b)], shape=shape, theta=[theta], walls=walls, kn=KN, e=0.3, mu=0.5,
                   dt=1e-5, duration=0.04, output_interval=0.04)
    frames = []
    res = simulate(m, on_frame=frames.append, checkpoint_every_frame=False)
    assert res.status == "finished", res.message
    return float(frames[-1].pos[0, 1])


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
    j, smooth = wall_joints(kind, walls)
    assert j.tolist() == [[-1, 1], [0, 2], [1, 3], [2, -1], [-1, -1]]
    # collinear segments and the tangent arc are smooth; the arc meets wall 3 at a right angle...
    # (its tangent at (2, 1) is +y, wall 3 leaves along +x): a corner
    assert smooth.tolist() == [[False, True], [True, True], [True, False], [False, False], [False, False]]
    # walls on different parts are never joined
    j2, _ = wall_joints(kind, walls, wall_part=np.array([0, 1, 1, 1, 1]))
    assert j2[0, 1] == -1 and j2[1, 0] == -1 and j2[1, 1] == 2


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
