"""solver.shapes against dense-polygon integration, dense sampling and closed forms."""

import math

import numpy as np
import pytest

from solver import shapes
from tests import naive

# A, B [m], n1, n2: discs, ellipses to 1:5, pointed (n < 2), blocky to n = 25, n1 != n2
CASES = [
    (1.0, 1.0, 2.0, 2.0),
    (3e-3, 1e-3, 2.0, 2.0),
    (5.0, 1.0, 2.0, 2.0),
    (1.0, 0.2, 4.0, 4.0),
    (0.7, 0.7, 25.0, 25.0),
    (1.0, 0.5, 25.0, 3.0),
    (1.0, 0.2, 1.5, 1.5),
    (0.4, 1.0, 1.2, 8.0),
    (2.0, 1.0, 3.0, 1.7),
    (1.0, 0.3, 10.0, 2.0),
]


def _random_shapes(rng, k):
    a = rng.uniform(0.2, 1.0, k)
    b = a * rng.uniform(0.2, 1.0, k)
    n1 = np.exp(rng.uniform(np.log(1.2), np.log(25.0), k))
    n2 = np.where(rng.random(k) < 0.5, n1, np.exp(rng.uniform(np.log(1.2), np.log(25.0), k)))
    return np.column_stack([a, b, n1, n2])


@pytest.mark.parametrize("shape", CASES)
def test_area_and_polar_moment_vs_dense_polygon(shape):
    pts = naive.polygon_points(shape, (0.0, 0.0, 0.0), n=1 << 16)
    area_ref, j_ref = naive.polygon_area_moment(pts)
    # the inscribed polygon error is O(1/n^2) for smooth parts and larger near pointed tips (n < 2)
    rtol = 1e-6 if min(shape[2:]) >= 2 else 3e-6
    assert shapes.area(np.array(shape)) == pytest.approx(area_ref, rel=rtol)
    assert shapes.polar_moment(np.array(shape)) == pytest.approx(j_ref, rel=rtol)


def test_area_moment_vectorised_and_shapely():
    rng = np.random.default_rng(1)
    s = _random_shapes(rng, 20)
    a = shapes.area(s)
    j = shapes.polar_moment(s)
    assert a.shape == (20,) and j.shape == (20,)
    for k in range(20):
        poly = naive.polygon(s[k], (0.0, 0.0, 0.0), n=1 << 15)
        assert a[k] == pytest.approx(poly.area, rel=2e-5)
        _, jr = naive.polygon_area_moment(naive.polygon_points(s[k], (0.0, 0.0, 0.0), n=1 << 15))
        assert j[k] == pytest.approx(jr, rel=2e-5)


def test_ellipse_closed_forms():
    s = np.array([[2.0, 0.5, 2.0, 2.0], [1.0, 1.0, 2.0, 2.0]])
    np.testing.assert_allclose(shapes.area(s), np.pi * s[:, 0] * s[:, 1], rtol=1e-14)
    np.testing.assert_allclose(
        shapes.polar_moment(s), np.pi * s[:, 0] * s[:, 1] * (s[:, 0] ** 2 + s[:, 1] ** 2) / 4.0, rtol=1e-14
    )
    jxx, jyy = shapes.second_moments(s[0])
    assert jxx == pytest.approx(np.pi * 2.0**3 * 0.5 / 4.0, rel=1e-14)
    assert jyy == pytest.approx(np.pi * 2.0 * 0.5**3 / 4.0, rel=1e-14)
    # square limit: n -> large gives the 2A x 2B rectangle, J -> 4AB(A^2 + B^2)/3
    sq = np.array([1.0, 0.5, 400.0, 400.0])
    assert shapes.area(sq) == pytest.approx(2.0, rel=1e-2)
    assert shapes.polar_moment(sq) == pytest.approx(4 * 0.5 * 1.25 / 3, rel=1e-2)


@pytest.mark.parametrize("shape", CASES)
def test_aabb_matches_dense_sampling(shape):
    for th in (0.0, 0.3, 1.1, 2.5, -0.77, np.pi / 2):
        hx, hy = shapes.aabb_half(np.array(shape), th)
        rx, ry = naive.dense_aabb_half(shape, th)
        assert hx == pytest.approx(rx, rel=1e-9)
        assert hy == pytest.approx(ry, rel=1e-9)


def test_aabb_random_vectorised_and_closed_form():
    rng = np.random.default_rng(2)
    s = _random_shapes(rng, 40)
    th = rng.uniform(-np.pi, np.pi, 40)
    hx, hy = shapes.aabb_half(s, th)
    for k in range(40):
        rx, ry = naive.dense_aabb_half(s[k], th[k])
        assert hx[k] == pytest.approx(rx, rel=1e-9)
        assert hy[k] == pytest.approx(ry, rel=1e-9)
    # research brief §0.7 closed form for n1 == n2
    A, B, n = 1.3, 0.4, 5.0
    q = n / (n - 1)
    ex = (abs(A * math.cos(0.4)) ** q + abs(B * math.sin(0.4)) ** q) ** (1 / q)
    assert shapes.aabb_half(np.array([A, B, n, n]), 0.4)[0] == pytest.approx(ex, rel=1e-14)


def test_support_point_on_boundary_and_maximal():
    rng = np.random.default_rng(3)
    s = _random_shapes(rng, 30)
    th = rng.uniform(-np.pi, np.pi, 30)
    ang = rng.uniform(-np.pi, np.pi, 30)
    d = np.column_stack([np.cos(ang), np.sin(ang)])
    p = shapes.support_point(s, th, d)
    h = shapes.support_function(s, th, d)
    for k in range(30):
        href, pref = naive.dense_support(s[k], th[k], d[k])
        assert h[k] == pytest.approx(href, rel=1e-9)
        assert p[k] @ d[k] == pytest.approx(h[k], rel=1e-12)
        assert abs(naive.implicit(s[k], (0.0, 0.0, th[k]), p[k][None])[0]) < 1e-9
        # away from flat faces the maximiser is unique, so the point itself must match
        if max(s[k, 2:]) < 6:
            np.testing.assert_allclose(p[k], pref, atol=1e-6 * s[k, 0])


def test_support_axis_directions_and_errors():
    p = shapes.support_point(np.array([2.0, 1.0, 3.0, 5.0]), 0.0, (0.0, -1.0))
    np.testing.assert_allclose(p, [0.0, -1.0], atol=1e-15)
    with pytest.raises(ValueError, match="n1, n2 > 1"):
        shapes.area(np.array([1.0, 1.0, 1.0, 2.0]))
    with pytest.raises(ValueError, match=r"shape\[1\]"):
        shapes.area(np.array([[1.0, 1.0, 2.0, 2.0], [1.0, -1.0, 2.0, 2.0]]))
    with pytest.raises(ValueError, match=r"\(N, 4\)"):
        shapes.area(np.ones((3, 3)))


def test_bounding_radius():
    for shape in CASES + [tuple(r) for r in _random_shapes(np.random.default_rng(4), 20)]:
        r = shapes.bounding_radius(np.array(shape))
        assert r == pytest.approx(naive.dense_radius(shape), rel=1e-9)
    assert shapes.bounding_radius(np.array([1.0, 1.0, 4.0, 4.0])) == pytest.approx(2 ** 0.25, rel=1e-14)


def test_implicit_and_boundary_point():
    shape = np.array([1.0, 0.5, 3.0, 1.5])
    t = np.linspace(0, 2 * np.pi, 50)
    loc = shapes.boundary_point(shape, t)
    pose = (0.3, -0.2, 0.7)
    c, s = math.cos(0.7), math.sin(0.7)
    world = loc @ np.array([[c, s], [-s, c]]) + pose[:2]
    np.testing.assert_allclose(shapes.implicit(shape, pose, world), 0.0, atol=1e-12)
    assert shapes.implicit(shape, pose, np.array([pose[:2]]))[0] == -1.0
