"""``solver.fastpow._fast_pow`` (the real-exponent power behind ``solver.shapes._pow_pos``) against
independent references.

- long-double ``powl`` (numpy ``longdouble``: a 64-bit mantissa on x86-64, ~1e-19) over the whole
  fast domain, ``a`` in [1e-300, 1e300] and ``|e| <= 64`` wherever the result is
  normal, over the solver's own ranges, next to 1, and at the edges of every table subinterval
  (where ``|r|`` and so the binomial truncation are largest);
- 40-digit decimal arithmetic (``Decimal ** Decimal``), independent of the platform's long double;
- the exact identity ``(2^k)^e = 2^(k e)``: bit-exact when ``k e`` is an integer;
- exact values ``a = 1``, ``e = 0``, ``a = 0``; libm's ``pow`` itself outside the fast domain
  (subnormal, infinite or NaN ``a``, ``|e| > 64``, results beyond ``2^±1020``);
- ``_pow_pos`` hands every exponent without a multiplication path to it.

Required accuracy: a few ulp (the contact solves converge to 1e-10 and must not notice the change of
power); the tests hold it to POW_REL_TOL = 1e-15
(measured: 5e-16, i.e. a few ulp; libm's ``pow`` is within 1.3e-16 of the same references).
"""

import math
from decimal import Decimal, localcontext

import numpy as np
import pytest
from numba import njit

from solver.fastpow import (
    _LOG_INVC,
    _LOG_INVC_LO,
    _OFF,
    FAST_EXP_MAX,
    LOG_TABLE_BITS,
    _fast_pow,
)
from solver.shapes import _pow_pos

RNG_SEED = 20261213
#: Relative error allowed against the references (a few ulp).
POW_REL_TOL = 1e-15
#: |e log2 a| kept inside the fast domain (results normal, well away from overflow).
LOG2_RESULT_MAX = 1000.0

LD = np.longdouble
LONG_DOUBLE_OK = np.finfo(LD).nmant >= 63


@njit(cache=False)
def _libm_pow(a, e):
    return a**e


def _fp(a, e):
    return np.array([_fast_pow(float(x), float(y)) for x, y in zip(a, e)])


def _rel_err_ld(a, e):
    """Max relative error of _fast_pow against long-double powl over the pairs (a, e)."""
    got = _fp(a, e).astype(LD)
    ref = np.power(np.asarray(a, dtype=LD), np.asarray(e, dtype=LD))
    return float(np.max(np.abs((got - ref) / ref)))


def _domain_sample(rng, n):
    """(a, e) with e uniform in [-64, 64] and log2 a uniform where |e log2 a| <= LOG2_RESULT_MAX."""
    e = rng.uniform(-FAST_EXP_MAX, FAST_EXP_MAX, n)
    lim = np.minimum(996.0, LOG2_RESULT_MAX / np.maximum(np.abs(e), 1e-3))
    a = np.exp2(rng.uniform(-1.0, 1.0, n) * lim)
    return a, e


needs_long_double = pytest.mark.skipif(not LONG_DOUBLE_OK, reason="long double is not 80-bit here")


@needs_long_double
def test_whole_domain_matches_long_double_powl():
    rng = np.random.default_rng(RNG_SEED)
    a, e = _domain_sample(rng, 30000)
    assert a.min() < 1e-250 and a.max() > 1e250  # the sample spans the domain
    assert _rel_err_ld(a, e) <= POW_REL_TOL


@needs_long_double
def test_decades_1e_minus300_to_1e300_match_long_double_powl():
    rng = np.random.default_rng(RNG_SEED + 1)
    a = 10.0 ** rng.uniform(-300.0, 300.0, 40000)
    e = rng.uniform(-FAST_EXP_MAX, FAST_EXP_MAX, a.size)
    keep = np.abs(e * np.log2(a)) <= LOG2_RESULT_MAX
    assert keep.sum() > 3000
    assert _rel_err_ld(a[keep], e[keep]) <= POW_REL_TOL


@needs_long_double
def test_solver_ranges_match_long_double_powl():
    """|x/A| and the like in (0, 4], exponents n, n - 1, 1/n, 2/n, n/(n-1) of n in [1.3, 25]."""
    rng = np.random.default_rng(RNG_SEED + 2)
    n = rng.uniform(1.3, 25.0, 20000)
    kind = rng.integers(0, 5, n.size)
    e = np.choose(kind, [n, n - 1.0, 1.0 / n, 2.0 / n, n / (n - 1.0)])
    half = n.size // 2
    a = np.concatenate([rng.uniform(0.0, 4.0, half), 10.0 ** rng.uniform(-12.0, 0.6, half)])
    a = np.maximum(a, 1e-300)
    ref = np.power(a.astype(LD), e.astype(LD))
    keep = ref > 1e-300
    assert _rel_err_ld(a[keep], e[keep]) <= POW_REL_TOL


@needs_long_double
def test_near_one_and_large_exponents_match_long_double_powl():
    rng = np.random.default_rng(RNG_SEED + 3)
    a = 1.0 + rng.uniform(-2e-3, 2e-3, 20000)
    e = rng.uniform(-FAST_EXP_MAX, FAST_EXP_MAX, a.size)
    assert _rel_err_ld(a, e) <= POW_REL_TOL


@needs_long_double
def test_table_subinterval_edges_match_long_double_powl():
    """First and last mantissa of every subinterval, times 2^k, with |e| close to 64: the largest
    |r| and |e r|, where the order-10 binomial series is truncated."""
    step = 1 << (52 - LOG_TABLE_BITS)
    bits = []
    for i in range(1 << LOG_TABLE_BITS):
        bits += [_OFF + i * step, _OFF + (i + 1) * step - 1]
    z = np.array(bits, dtype=np.int64).view(np.float64)
    rng = np.random.default_rng(RNG_SEED + 4)
    a = np.concatenate([z, z * 2.0**-7, z * 2.0**9])
    for sign in (1.0, -1.0):
        e = sign * rng.uniform(60.0, FAST_EXP_MAX, a.size)
        assert _rel_err_ld(a, e) <= POW_REL_TOL


def test_reduction_keeps_r_small_on_every_subinterval():
    """|z 2^-h - 1| < 0.00196 over each subinterval (exact decimal arithmetic): the bound the
    order-10 binomial truncation (< 1e-17 for |e| <= 64) is computed for."""
    step = 1 << (52 - LOG_TABLE_BITS)
    with localcontext() as ctx:
        ctx.prec = 40
        worst = Decimal(0)
        for i in range(1 << LOG_TABLE_BITS):
            ic = Decimal(float(_LOG_INVC[i])) + Decimal(float(_LOG_INVC_LO[i]))
            for b in (_OFF + i * step, _OFF + (i + 1) * step - 1):
                z = Decimal(float(np.int64(b).view(np.float64)))
                worst = max(worst, abs(z * ic - 1))
    assert worst < Decimal("0.00196")


def test_decimal_reference_on_a_sample():
    rng = np.random.default_rng(RNG_SEED + 5)
    a, e = _domain_sample(rng, 300)
    with localcontext() as ctx:
        ctx.prec = 40
        for x, y in zip(a, e):
            exact = Decimal(float(x)) ** Decimal(float(y))
            got = Decimal(_fast_pow(float(x), float(y)))
            assert abs(got - exact) <= Decimal(POW_REL_TOL) * exact, (x, y)


def test_powers_of_two_follow_the_exact_identity():
    # (2^k)^e = 2^(k e) exactly when k e is an integer
    for k in range(-1016, 1017, 8):
        for e in (0.375, 0.125, -0.625, 1.875, 0.5, -1.0):
            if abs(k * e) <= 1020:
                assert _fast_pow(2.0**k, e) == 2.0 ** (k * e), (k, e)
    # otherwise against exp2 in long double (k e is exact in a 64-bit mantissa)
    if LONG_DOUBLE_OK:
        rng = np.random.default_rng(RNG_SEED + 6)
        for k in range(-1000, 1001, 7):
            for e in rng.uniform(-FAST_EXP_MAX, FAST_EXP_MAX, 4):
                if abs(k * e) <= LOG2_RESULT_MAX:
                    ref = np.exp2(LD(k) * LD(e))
                    got = LD(_fast_pow(2.0**k, float(e)))
                    assert abs((got - ref) / ref) <= POW_REL_TOL, (k, e)


def test_exact_values():
    rng = np.random.default_rng(RNG_SEED + 7)
    exps = np.concatenate([rng.uniform(-FAST_EXP_MAX, FAST_EXP_MAX, 200), [0.3, 25.0, -64.0, 64.0]])
    for e in exps:
        assert _fast_pow(1.0, float(e)) == 1.0
    for a in 10.0 ** rng.uniform(-300.0, 300.0, 200):
        assert _fast_pow(float(a), 0.0) == 1.0
        assert _fast_pow(float(a), 1.0) == pytest.approx(float(a), rel=POW_REL_TOL)
    for e in (1e-3, 0.3, 1.7, 25.0, 100.0):
        assert _fast_pow(0.0, e) == 0.0


@pytest.mark.parametrize(
    ("a", "e"),
    [
        (5e-324, 0.5),  # subnormal a
        (1e-310, 1.3),
        (1e-310, -0.01),
        (math.inf, 2.5),
        (math.inf, -2.5),
        (1.01, 100.0),  # |e| > 64
        (0.7, -80.5),
        (1e300, 3.7),  # overflow
        (1e-300, 3.7),  # underflow
        (2.0**16, 63.9),  # 2^1022.4: beyond 2^1020, still finite
        (2.0**-16, 63.9),  # 2^-1022.4: subnormal
    ],
)
def test_outside_the_fast_domain_it_is_libm_pow(a, e):
    ref = _libm_pow(a, e)  # libm's pow, as a Numba kernel calls it (math.pow raises on overflow)
    assert _fast_pow(a, e) == ref
    if math.isfinite(ref) and ref > 0.0:
        assert ref == math.pow(a, e)


def test_integer_arguments_are_converted():
    assert _fast_pow(2, 3) == 8.0
    assert _fast_pow(3, 0.5) == pytest.approx(math.sqrt(3.0), rel=POW_REL_TOL)
    assert _fast_pow(2.0, -2) == 0.25


def test_nan_propagates():
    assert math.isnan(_fast_pow(math.nan, 2.3))
    assert math.isnan(_fast_pow(2.0, math.nan))


def test_pow_pos_routes_real_exponents_here():
    rng = np.random.default_rng(RNG_SEED + 8)
    for e in (2.3, 0.7, 1.0 / 2.6, 2.0 / 7.3, 7.3 / 6.3, 17.3, 24.9, 1.0000000000000002):
        for x in 10.0 ** rng.uniform(-8.0, 1.0, 30):
            assert _pow_pos(float(x), e) == _fast_pow(float(x), e)
    # exponents with a multiplication / root path do not come here, and stay within a few ulp
    for e in (0.5, 1.5, 2.5, 4.0, 1.0 / 3.0, 4.0 / 3.0):
        for x in rng.uniform(0.01, 3.0, 30):
            assert _pow_pos(float(x), e) == pytest.approx(math.pow(x, e), rel=POW_REL_TOL)
