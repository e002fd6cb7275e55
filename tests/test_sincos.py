"""``solver.fastpow._sincos`` (both particles' (sin theta, cos theta) of each ``contact_batch`` pair)
against independent references.

- long-double ``sinl`` / ``cosl`` (numpy ``longdouble``: a 64-bit mantissa on x86-64) over the
  angles a run meets (|theta| up to 1e4 rad), the whole fast domain (|x| <= ``SINCOS_ARG_MAX``),
  next to every multiple of pi/2 up to 1000 pi (where the reduced argument is tiny and the
  two-part reduction is tested hardest), next to the quadrant boundaries (r = ±pi/4) and tiny x;
- 40-digit decimal series for a few hundred of those angles (independent of the platform's long
  double);
- libm's ``sin`` / ``cos`` themselves outside the fast domain (beyond it, infinity, NaN).

Required accuracy: an absolute error of 2e-16 (a rotation matrix to rounding; the contact solves
converge to 1e-10 of the size); measured 1.4e-16.
"""

import math
from decimal import Decimal, getcontext

import numpy as np
import pytest
from numba import njit

from solver.fastpow import SINCOS_ARG_MAX, _sincos

LD = np.longdouble
needs_ld = pytest.mark.skipif(np.finfo(LD).nmant < 63, reason="needs an 80-bit long double")
ABS_TOL = 2e-16


@njit(cache=False)
def _many(x, out):
    for k in range(x.size):
        s, c = _sincos(x[k])
        out[k, 0] = s
        out[k, 1] = c


def _sc(x):
    out = np.zeros((x.size, 2))
    _many(np.ascontiguousarray(x, dtype=np.float64), out)
    return out


def _angles(rng):
    near = (np.arange(-2000, 2001) * (np.pi / 2))[:, None] + rng.uniform(-1e-9, 1e-9, (4001, 3))
    edges = (np.arange(-400, 401) * (np.pi / 2) + np.pi / 4)[:, None] + rng.uniform(-1e-12, 1e-12, (801, 3))
    return np.concatenate([rng.uniform(-10.0, 10.0, 100_000), rng.uniform(-1e4, 1e4, 100_000),
                           rng.uniform(-SINCOS_ARG_MAX, SINCOS_ARG_MAX, 50_000), near.ravel(),
                           edges.ravel(), rng.uniform(-1e-6, 1e-6, 1000), [0.0, -0.0, 5e-324, 1e-300],
                           [SINCOS_ARG_MAX, -SINCOS_ARG_MAX]])


@needs_ld
def test_sincos_matches_long_double_sinl_cosl():
    x = _angles(np.random.default_rng(20261213))
    got = _sc(x)
    xl = x.astype(LD)
    assert float(np.max(np.abs(got[:, 0] - np.sin(xl)))) < ABS_TOL
    assert float(np.max(np.abs(got[:, 1] - np.cos(xl)))) < ABS_TOL
    assert float(np.max(np.abs(got[:, 0] ** 2 + got[:, 1] ** 2 - 1.0))) < 3e-16


def _dec_sincos(x, digits=40):
    """sin and cos of the float x (taken exactly) from their Taylor series in 40-digit decimals,
    after reducing by a 50-digit pi/2."""
    getcontext().prec = digits + 10
    pio2 = Decimal("1.5707963267948966192313216916397514420985846996875529")
    d = Decimal(float(x))
    k = int((d / pio2).to_integral_value())
    r = d - k * pio2
    s = Decimal(0)
    c = Decimal(0)
    term = r
    n = 1
    while abs(term) > Decimal(10) ** -(digits + 5):  # sin: r - r^3/3! + ...
        s += term
        term = -term * r * r / ((n + 1) * (n + 2))
        n += 2
    term = Decimal(1)
    n = 0
    while abs(term) > Decimal(10) ** -(digits + 5):
        c += term
        term = -term * r * r / ((n + 1) * (n + 2))
        n += 2
    q = k % 4
    return [(s, c), (c, -s), (-s, -c), (-c, s)][q]


def test_sincos_matches_decimal_series():
    rng = np.random.default_rng(7)
    x = np.concatenate([rng.uniform(-1e4, 1e4, 200), np.arange(1, 41) * (np.pi / 2) + 1e-10,
                        rng.uniform(-SINCOS_ARG_MAX, SINCOS_ARG_MAX, 40)])
    got = _sc(x)
    for k, xv in enumerate(x):
        s, c = _dec_sincos(xv)
        assert abs(got[k, 0] - float(s)) < ABS_TOL, xv
        assert abs(got[k, 1] - float(c)) < ABS_TOL, xv


def test_sincos_takes_libm_outside_the_fast_domain():
    x = np.array([SINCOS_ARG_MAX * (1 + 1e-15), -1e6, 3.7e7, 1e300, np.inf, -np.inf, np.nan])
    got = _sc(x)
    with np.errstate(invalid="ignore"):
        ref = np.column_stack([[math.sin(v) if math.isfinite(v) else math.nan for v in x],
                               [math.cos(v) if math.isfinite(v) else math.nan for v in x]])
    assert np.array_equal(got, ref, equal_nan=True)
