"""`solver.timestep`: effective contact mass, lever arms and the stable time step."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.errors import SolverError
from solver.timestep import (DT_SAFETY, check_dt, effective_mass, max_lever_arm, stable_dt)


def test_disc_limit_is_the_hand_formula():
    r, m = 0.003, 1.357e-4
    shape = np.array([[r, r, 2.0, 2.0]])
    dt = stable_dt(shape, [m], [0.5 * m * r * r], kn_max=1e4)
    assert dt == pytest.approx(DT_SAFETY * math.pi * math.sqrt(0.5 * m / 1e4), rel=1e-12)


@pytest.mark.parametrize("a, b", [(2.0, 1.0), (3.0, 1.0), (1.5, 1.0)])
def test_ellipse_lever_arm_is_a_minus_b(a, b):
    assert max_lever_arm([a, b, 2.0, 2.0]) == pytest.approx(a - b, rel=1e-6)


def test_lever_arm_of_superellipses_against_dense_polygon():
    """max |p x n| over the boundary, from an independent dense polygon (edge normals)."""
    for a, b, n in [(1.5, 1.0, 4.0), (1.0, 1.0, 8.0), (2.0, 1.0, 1.5)]:
        t = np.linspace(0, 2 * np.pi, 200001)
        x = a * np.sign(np.cos(t)) * np.abs(np.cos(t)) ** (2 / n)
        y = b * np.sign(np.sin(t)) * np.abs(np.sin(t)) ** (2 / n)
        ex, ey = np.diff(x), np.diff(y)
        L = np.hypot(ex, ey)
        ok = L > 0
        nx, ny = ey[ok] / L[ok], -ex[ok] / L[ok]
        mx, my = 0.5 * (x[1:] + x[:-1])[ok], 0.5 * (y[1:] + y[:-1])[ok]
        ref = np.abs(mx * ny - my * nx).max()
        assert max_lever_arm([a, b, n, n]) == pytest.approx(ref, rel=2e-3)


def test_effective_mass_lowers_the_limit_of_elongated_seeds():
    m, a, b = 1e-4, 0.004, 0.002
    inertia = m * (a * a + b * b) / 4  # uniform ellipse
    me = effective_mass(np.array([[a, b, 2.0, 2.0]]), [m], [inertia])[0]
    assert me == pytest.approx(1 / (1 / m + (a - b) ** 2 / inertia), rel=1e-6)
    disc = stable_dt(np.array([[a, a, 2.0, 2.0]]), [m], [m * a * a / 2], 1e4)
    ell = stable_dt(np.array([[a, b, 2.0, 2.0]]), [m], [inertia], 1e4)
    assert ell == pytest.approx(disc * math.sqrt(me / m), rel=1e-6)


def test_check_dt_refuses_with_the_limit_in_the_message():
    shape = np.array([[0.003, 0.003, 2.0, 2.0]])
    lim = stable_dt(shape, [1e-4], [4.5e-10], 1e4)
    assert check_dt(0.5 * lim, shape, [1e-4], [4.5e-10], 1e4) == pytest.approx(lim)
    with pytest.raises(SolverError) as err:
        check_dt(2 * lim, shape, [1e-4], [4.5e-10], 1e4)
    msg = str(err.value)
    assert f"is above the stable limit {lim:.4g} s" in msg and "kn = 1e+04 N/m" in msg
    assert "lightest effective mass 0.0001 kg" in msg
