"""cadbridge.primitives: normalisation, lengths, true-curve boxes, sampling — against dense
polygons built from the construction, not from the code under test."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cad_fixtures import arc_points, box_of, ellipse_points, polyline_length
from cadbridge.primitives import (
    TWO_PI,
    Arc,
    EllipticArc,
    Segment,
    Source,
    angle_in_span,
    make_arc,
    make_elliptic_arc,
    normalize_span,
)

SRC = Source("L", "1", "TEST")


def test_normalize_span_contract():
    assert normalize_span(-math.pi / 2, math.pi / 2) == pytest.approx((1.5 * math.pi,
                                                                      2.5 * math.pi))
    s, e = normalize_span(math.radians(350), math.radians(10))
    assert s == pytest.approx(math.radians(350)) and e - s == pytest.approx(math.radians(20))
    s, e = normalize_span(3.0, 3.0 + TWO_PI)
    assert e - s == pytest.approx(TWO_PI)
    s, e = normalize_span(7.0, 0.0, full=True)
    assert 0 <= s < TWO_PI and e == pytest.approx(s + TWO_PI)
    assert normalize_span(1.0, 1.0) == (1.0, 1.0)  # empty: caller treats as degenerate
    assert make_arc((0, 0), 1.0, 1.0, 1.0, SRC) is None


def test_angle_in_span_wraps():
    assert angle_in_span(0.0, math.radians(350), math.radians(370))
    assert not angle_in_span(math.pi, math.radians(350), math.radians(370))


def test_segment_basics():
    s = Segment((0, 0), (3e-3, 4e-3), SRC)
    assert s.length == pytest.approx(5e-3)
    assert s.bbox() == pytest.approx((0, 0, 3e-3, 4e-3))
    np.testing.assert_allclose(s.point_at(0.5), [1.5e-3, 2e-3])
    with pytest.raises(ValueError):
        s.p0[0] = 1.0  # read-only


def test_full_circle_box_and_length():
    a = Arc((1.0, -2.0), 0.5, 0.0, TWO_PI, SRC)
    assert a.is_closed
    assert a.length == pytest.approx(math.pi)
    assert a.bbox() == pytest.approx((0.5, -2.5, 1.5, -1.5))


def test_arc_box_includes_axis_extremes_inside_span_only():
    # 80° → 100°: top of the circle is inside the span, the end points are lower.
    a = make_arc((0, 0), 1.0, math.radians(80), math.radians(100), SRC)
    xmin, ymin, xmax, ymax = a.bbox()
    assert ymax == pytest.approx(1.0)
    assert ymin == pytest.approx(math.sin(math.radians(80)))
    assert xmax == pytest.approx(math.cos(math.radians(80)))
    # 10° → 80°: no extreme inside: box of the end points.
    b = make_arc((0, 0), 1.0, math.radians(10), math.radians(80), SRC)
    assert b.bbox() == pytest.approx((math.cos(math.radians(80)), math.sin(math.radians(10)),
                                      math.cos(math.radians(10)), math.sin(math.radians(80))))


@settings(max_examples=60, deadline=None)
@given(
    cx=st.floats(-1, 1), cy=st.floats(-1, 1), r=st.floats(1e-3, 0.5),
    a0=st.floats(-10, 10), span=st.floats(1e-3, TWO_PI),
)
def test_arc_length_box_sample_vs_dense_polygon(cx, cy, r, a0, span):
    a = make_arc((cx, cy), r, a0, a0 + span, SRC)
    ref = arc_points((cx, cy), r, a0, a0 + span)
    assert 0 <= a.start < TWO_PI and a.start < a.end <= a.start + TWO_PI + 1e-15
    assert a.length == pytest.approx(polyline_length(ref), rel=1e-6)
    # dense reference box is inside the true one by at most the sagitta r·dt²/8
    np.testing.assert_allclose(a.bbox(), box_of(ref), atol=r * (span / 20000) ** 2 + 1e-15)
    np.testing.assert_allclose(a.start_point, ref[0], atol=1e-12)
    np.testing.assert_allclose(a.end_point, ref[-1], atol=1e-12)
    pts = a.sample(1e-6)
    # every sample on the circle, chords within tolerance
    np.testing.assert_allclose(np.hypot(pts[:, 0] - cx, pts[:, 1] - cy), r, atol=1e-12)
    c = np.hypot(*np.diff(pts, axis=0).T)
    sag = r - np.sqrt(np.maximum(r * r - c * c / 4, 0))
    assert sag.max() <= 1e-6 * (1 + 1e-9)


@settings(max_examples=60, deadline=None)
@given(
    a=st.floats(1e-3, 0.05), ratio=st.floats(0.05, 1.0), phi=st.floats(-4, 4),
    t0=st.floats(-7, 7), span=st.floats(1e-2, TWO_PI),
)
def test_elliptic_arc_length_box_vs_dense_polygon(a, ratio, phi, t0, span):
    c = np.array([0.01, -0.02])
    major = np.array([a * math.cos(phi), a * math.sin(phi)])
    e = make_elliptic_arc(c, major, ratio, t0, t0 + span, SRC)
    ref = ellipse_points(c, major, ratio, t0, t0 + span, n=40001)
    assert e.length == pytest.approx(polyline_length(ref), rel=1e-6)
    np.testing.assert_allclose(e.bbox(), box_of(ref), atol=a * (span / 40000) ** 2 / ratio + 1e-15)
    np.testing.assert_allclose(e.start_point, ref[0], atol=1e-12)
    np.testing.assert_allclose(e.end_point, ref[-1], atol=1e-12)
    # Samples: on the ellipse, and every chord within 1e-6 of the curve. The parameter of each
    # sample is recovered in the ellipse's own frame; the largest deviation of a short elliptic
    # arc from its chord is at the middle parameter.
    pts = e.sample(1e-6)
    u = major / a
    v = np.array([-u[1], u[0]])
    loc = pts - c
    x, y = loc @ u, loc @ v
    np.testing.assert_allclose((x / a) ** 2 + (y / (ratio * a)) ** 2, 1.0, atol=1e-9)
    t = np.unwrap(np.arctan2(y / ratio, x))
    assert np.all(np.diff(t) > 0)
    assert t[-1] - t[0] == pytest.approx(span, abs=1e-9)
    tm = 0.5 * (t[1:] + t[:-1])
    minor = ratio * np.array([-major[1], major[0]])
    mid = c + np.cos(tm)[:, None] * major + np.sin(tm)[:, None] * minor
    d = pts[1:] - pts[:-1]
    w = mid - pts[:-1]
    dev = np.abs(d[:, 0] * w[:, 1] - d[:, 1] * w[:, 0]) / np.hypot(d[:, 0], d[:, 1])
    assert dev.max() <= 1e-6 * 1.01


def test_elliptic_ratio_above_one_swaps_axes():
    # The same curve given with ratio 2 (axes swapped) must be the same point set.
    e = make_elliptic_arc((0, 0), (1.0, 0.0), 2.0, 0.0, math.pi / 2, SRC)
    assert e.ratio == pytest.approx(0.5)
    np.testing.assert_allclose(e.major, [0.0, 2.0], atol=1e-15)
    ref = ellipse_points((0, 0), (1.0, 0.0), 0, 0.0, math.pi / 2, n=5, minor=(0.0, 2.0))
    np.testing.assert_allclose(e.point(np.linspace(e.start, e.end, 5)), ref, atol=1e-12)


def test_an_ellipse_of_ratio_one_is_the_arc_of_the_same_points():
    # Some exports write circles as ELLIPSE (ratio 1.0): the wall is then a circular arc, so it gets
    # the circle's solver paths and meets an ARC on the same circle in the overlap checks. The
    # points are those of the ellipse formula c + M cos t + rot90(M) sin t.
    c = np.array([0.01, -0.02])
    major = np.array([-0.003, 0.004])  # |M| = 5 mm, at 126.87 deg
    t0, t1 = 5.5, 5.5 + 2.0  # wraps through 2π in angle
    e = make_elliptic_arc(c, major, 1.0, t0, t1, SRC)
    assert isinstance(e, Arc) and e.radius == pytest.approx(0.005, rel=1e-15)
    ref = ellipse_points(c, major, 1.0, t0, t1, n=9)
    np.testing.assert_allclose([e.point(a) for a in np.linspace(e.start, e.end, 9)], ref, atol=1e-15)
    assert e.span == pytest.approx(2.0, abs=1e-12)
    full = make_elliptic_arc(c, major, 1.0 - 1e-12, 0.0, TWO_PI, SRC, full=True)
    assert isinstance(full, Arc) and full.span == pytest.approx(TWO_PI, abs=1e-15)
    assert isinstance(make_elliptic_arc(c, major, 1.0 - 1e-6, t0, t1, SRC), EllipticArc)


def test_full_ellipse_length_vs_gauss_kummer_series():
    a, b = 0.03, 0.01
    e = EllipticArc((0, 0), (a, 0), b / a, 0.0, TWO_PI, SRC)
    h = ((a - b) / (a + b)) ** 2
    # P = π (a + b) Σ binom(1/2, n)² hⁿ (exact series; 40 terms converge far below 1e-15 here)
    total, coef = 0.0, 1.0
    for n in range(40):
        total += coef * coef * h**n
        coef *= (0.5 - n) / (n + 1)
    assert e.length == pytest.approx(math.pi * (a + b) * total, rel=1e-12)
    assert e.bbox() == pytest.approx((-a, -b, a, b))
