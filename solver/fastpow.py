"""A short-latency real-exponent power ``a^e`` for ``a > 0``, for the superellipse kernels.

``solver.shapes._pow_pos`` handles integer, quarter-integer and thirds exponents without ``pow``;
every other exponent (the real n of the test mix, n - 1, 1/n, n/(n-1)) comes here instead of libm's
``pow``. The contact kernels are latency-bound chains of powers (a Newton step waits for its F), so
this is written for a short dependency chain rather than for the fewest operations: libm's ``pow``
(and a table-driven ``exp(e log a)``) evaluates a log polynomial and *then* an exp polynomial; here
the two polynomials run side by side.

Method, with ``a = 2^k z``, ``z = c (1 + r)`` from the bits of ``a``:

- ``c = 2^h`` from a 256-entry table over the mantissa range ``z`` in ``[0.7077, 1.4154)``: ``h`` is
  ``log2`` of the subinterval's midpoint rounded to the 2^-42 grid (``h = 0`` on the subinterval
  centred on 1), ``2^-h`` is stored as a double plus a correction, so
  ``r = fma(z, lo, fma(z, hi, -1))`` is ``z 2^-h - 1`` to 2^-62 and ``|r| < 0.00196``;
- ``a^e = 2^(e T) (1 + r)^e`` with ``T = k + h`` (exact: ``|T| < 2^11`` on the 2^-42 grid);
- ``2^(e T)``: ``e T = M + f`` with ``M`` a multiple of 1/128 (two FMAs: ``M`` exact, ``f`` with
  one rounding), ``2^M`` from the exponent bits and a 128-entry table of ``2^(j/128)`` (double plus
  relative tail), ``2^f - 1`` for ``|f| <= 1/256`` from an order-5 Taylor polynomial;
- ``(1 + r)^e`` from its binomial series to order 10 (coefficients ``C(e, m)`` from ``e`` alone, by
  products in a shallow tree), evaluated by Estrin's scheme; for ``|e| <= 64`` the truncation is
  below 1e-17.

Accuracy: a few ulp (tests/test_fastpow.py: max relative error against long-double ``powl``
5e-16 for ``a`` in [1e-300, 1e300], ``|e| <= 64``); ``a = 1``, ``e = 0`` and powers of two raised
to an exponent that makes the result a power of two are exact.
Arguments outside the fast domain -- ``a`` zero, subnormal, infinite or NaN, ``|e| > 64``, or a
result beyond ``2^±1020`` -- take libm's ``pow`` (so ``0^e = 0`` for ``e > 0``, as ``a ** e``).
``llvm.fma`` is one instruction on FMA hardware (x86-64-v3); elsewhere LLVM calls libm's ``fma``,
correct but slow.

Speed (numba loop over 2e5 random pairs, a in (0, 3], e in (0, 26], best of 15 passes, this
2-vCPU box): 8.0 ns per call against 10.8 ns for ``a ** e`` when the calls are independent, and
17.8 against 29.1 ns in a dependent chain (3.1 ns of which is the loop itself).

The tables are built once at import from 40-digit decimal arithmetic, are read-only, and are frozen
into the compiled kernels as constants (they never change, so a cache cannot hold a stale copy).

Kernels (``@njit``):

- ``_fast_pow(a, e) -> a^e`` for ``a >= 0`` and real ``e`` (float64 in, float64 out; inlined)
- ``_fast_exp(x) -> e^x`` and ``_fast_log(a) -> ln a`` (``a > 0``): the two halves of ``_fast_pow``
  on their own, from the same tables (``e^x = 2^(M/128) e^r`` with ``r = x - M ln2/128`` by a
  two-part ln 2, ``|r| <= ln2/256``, order-5 Taylor; ``ln a = (k + h) ln 2 + log1p(r)``, order-7
  series), within an ulp or two (tests/test_seed_stage.py against long-double ``expl``/``logl``);
  libm's ``exp``/``log`` outside the fast domain (``|x| > 708``, NaN; ``a`` zero, negative,
  subnormal, infinite or NaN). For the ``n1 != n2`` support solve of ``solver.shapes``.
- ``_sincos(x) -> (sin x, cos x)``: both from one argument reduction, x = k pi/2 + r by a
  two-part pi/2 (fdlibm's 33-bit head, so k pi/2_head and its difference with x are exact for
  |k| <= 2^19; one rounding for the tail), |r| <= pi/4, then fdlibm's degree-13 sine and degree-14
  cosine kernels; absolute error below 2e-16 (tests/test_sincos.py against long-double
  ``sinl``/``cosl`` and 40-digit series), libm's ``sin``/``cos`` beyond |x| = ``SINCOS_ARG_MAX`` (8.2e5 rad) and for
  NaN or infinity. For the rotations of ``contact_batch``'s pairs (``solver.contact._pp_contact``);
  the engine keeps libm's ``cos``/``sin`` for its per-seed rotation (no measured gain there, and
  its runs keep their trajectories).
- ``_as_int64(x)`` / ``_as_float64(i)``: bit casts between float64 and int64 (Numba intrinsics)
- ``_fma(x, y, z) -> x*y + z`` with one rounding (Numba intrinsic)
"""

from __future__ import annotations

import math
from decimal import Decimal, localcontext

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from solver._jit import CACHE, FASTMATH

__all__ = ["LOG_TABLE_BITS", "EXP_TABLE_BITS", "FAST_ARG_MIN", "FAST_EXP_MAX", "FAST_LOG2_MAX",
           "FAST_EXP_ARG_MAX", "SINCOS_ARG_MAX"]

#: log2 of the number of subintervals of the mantissa range in the logarithm table.
LOG_TABLE_BITS = 8
#: log2 of the number of entries 2^(j/N) in the exponential table.
EXP_TABLE_BITS = 7
#: Smallest argument taken by the fast path (the smallest normal double); below it: libm ``pow``.
FAST_ARG_MIN = 2.2250738585072014e-308
#: Largest |e| taken by the fast path (the order-10 binomial series is exact to 1e-17 up to it).
FAST_EXP_MAX = 64.0
#: Largest |e log2 a| taken by the fast path (results stay normal and finite); beyond it: libm.
FAST_LOG2_MAX = 1020.0

_LOG_N = 1 << LOG_TABLE_BITS
_EXP_N = 1 << EXP_TABLE_BITS
#: Bit pattern of the lower end z_min = 0.70768 of the reduced mantissa range [z_min, 2 z_min):
#: 149 2/3 subintervals below 1, so the subinterval holding 1 is centred on it (|r| <= 0.0013).
_OFF = 0x3FF0000000000000 - (149 * (1 << 44) + ((1 << 45) + 1) // 3)
#: 1.5 * 2^45: adding it rounds a double of magnitude < 2^44 to a multiple of 1/128.
_SHIFT = 1.5 * 2.0**45
#: Largest |x| taken by ``_fast_exp`` (e^x stays a normal finite double); beyond it: libm ``exp``.
FAST_EXP_ARG_MAX = 708.0
#: Largest |x| [rad] taken by ``_sincos`` (the quadrant count k stays below 2^19, so k times the
#: 33-bit head of pi/2 is exact); beyond it: libm ``sin`` / ``cos``.
SINCOS_ARG_MAX = 2.0**19 * 1.5707963267948966
_TWO_OVER_PI = 0.63661977236758134308
#: fdlibm's pi/2 split: a 33-bit head and the double nearest to pi/2 minus it
_PIO2_HI = 1.57079632673412561417e+00
_PIO2_LO = 6.07710050650619224932e-11
#: fdlibm's __kernel_sin / __kernel_cos coefficients (|r| <= pi/4)
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


# ------------------------------------------------------------------------------------- intrinsics
@intrinsic
def _as_int64(typingctx, x):
    """The IEEE-754 bits of a float64 as an int64 (no conversion)."""
    if not (isinstance(x, types.Float) and x.bitwidth == 64):
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(types.float64), codegen


@intrinsic
def _as_float64(typingctx, i):
    """The float64 whose IEEE-754 bits are the int64 ``i`` (no conversion)."""
    if not (isinstance(i, types.Integer) and i.bitwidth == 64):
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(i), codegen


@intrinsic
def _fma(typingctx, x, y, z):
    """x * y + z with one rounding (``llvm.fma.f64``: one instruction on FMA hardware)."""
    if not all(isinstance(t, types.Float) and t.bitwidth == 64 for t in (x, y, z)):
        return None

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(fn, args)

    return types.float64(types.float64, types.float64, types.float64), codegen


# ---------------------------------------------------------------------------------------- tables
def _f2i(x: float) -> int:
    return int(np.array(x, dtype=np.float64).view(np.int64))


def _i2f(i: int) -> float:
    return float(np.array(i, dtype=np.int64).view(np.float64))


def _round_to_grid(x: Decimal, grid_exp: int) -> float:
    """x rounded to a multiple of 2^grid_exp, as a float (exact below 2^(53 + grid_exp))."""
    q = (x / (Decimal(2) ** grid_exp)).to_integral_value()
    return float(q) * 2.0**grid_exp


def _build_tables():
    """Log table (2^-h as double + correction, h = log2 c on the 2^-42 grid) per mantissa
    subinterval and exp table (2^(j/N) bits less j << 45, relative tail), from 40-digit decimals."""
    with localcontext() as ctx:
        ctx.prec = 40
        ln2 = Decimal(2).ln()
        invc = np.empty(_LOG_N)
        invc_lo = np.empty(_LOG_N)
        log2c = np.empty(_LOG_N)
        step = 1 << (52 - LOG_TABLE_BITS)
        for i in range(_LOG_N):
            z0 = _i2f(_OFF + i * step)
            z1 = _i2f(_OFF + (i + 1) * step)
            # c = 2^head near the midpoint, head on the 2^-42 grid (0 on the subinterval of 1)
            mid = Decimal(z0) / 2 + Decimal(z1) / 2
            head = 0.0 if z0 <= 1.0 < z1 else _round_to_grid(mid.ln() / ln2, -42)
            ic = (-Decimal(head) * ln2).exp()  # 1/c = 2^-head, as a double plus a correction
            invc[i] = float(ic)
            invc_lo[i] = float(ic - Decimal(invc[i]))
            log2c[i] = head
        ebits = np.empty(_EXP_N, dtype=np.int64)
        etail = np.empty(_EXP_N)
        for j in range(_EXP_N):
            v = (ln2 * j / _EXP_N).exp()
            d = float(v)
            ebits[j] = _f2i(d) - (j << (52 - EXP_TABLE_BITS))  # the kernel adds M << 45 (holds j)
            etail[j] = float(v / Decimal(d) - 1)
        ln2f = float(ln2)
    for arr in (invc, invc_lo, log2c, ebits, etail):
        arr.setflags(write=False)
    return invc, invc_lo, log2c, ebits, etail, ln2f


_LOG_INVC, _LOG_INVC_LO, _LOG2_C, _EXP_BITS, _EXP_TAIL, _LN2 = _build_tables()

# 2^f - 1 = sum (f ln2)^m / m!, m = 1..5 (|f| <= 1/256 leaves < 1e-18)
_Q1 = _LN2
_Q2 = _LN2**2 / 2.0
_Q3 = _LN2**3 / 6.0
_Q4 = _LN2**4 / 24.0
_Q5 = _LN2**5 / 120.0
# ln 2 in two parts for the exp reduction r = x - M ln2 (M a multiple of 1/128, |M| < 1022, so
# M * _LN2_HI is exact with 17 bits of M and 36 of _LN2_HI), and log2(e) for M itself
with localcontext() as _ctx:
    _ctx.prec = 40
    _LN2_D = Decimal(2).ln()
    _bits = int(np.array(float(_LN2_D), dtype=np.float64).view(np.int64)) & ~((1 << 17) - 1)
    _LN2_HI = float(np.array(_bits, dtype=np.int64).view(np.float64))
    _LN2_LO = float(_LN2_D - Decimal(_LN2_HI))
    _LOG2E = float(1 / _LN2_D)
del _ctx, _bits


# --------------------------------------------------------------------------------------- kernels
@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _fast_pow(a, e):
    """a^e for a >= 0 and real e: float64 -> float64, within a few ulp (libm ``pow`` outside
    the fast domain: a zero, subnormal, infinite or NaN, |e| > FAST_EXP_MAX, or
    |e log2 a| > FAST_LOG2_MAX). Integer arguments are converted to float64 first."""
    return _fast_pow_f(float(a), float(e))


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _fast_pow_f(a, e):
    """``_fast_pow`` for float64 a, e (inlined into the callers: no call, no status check)."""
    if not (a >= FAST_ARG_MIN and a < np.inf and abs(e) <= FAST_EXP_MAX):
        return a**e
    ix = _as_int64(a)
    # a = 2^k z, z = c (1 + r) on subinterval i of [z_min, 2 z_min)
    tmp = ix - _OFF
    i = (tmp >> (52 - LOG_TABLE_BITS)) & (_LOG_N - 1)
    k = tmp >> 52
    z = _as_float64(ix - (k << 52))
    r = _fma(z, _LOG_INVC_LO[i], _fma(z, _LOG_INVC[i], -1.0))  # z 2^-head - 1, two roundings
    t = float(k) + _LOG2_C[i]  # exact: head on the 2^-42 grid, |t| < 2^11
    # 2^(e t) = 2^(M/128) 2^f, M integer (exact), |f| <= 1/256 (one rounding)
    md = _fma(e, t, _SHIFT)
    mi = _as_int64(md)
    md -= _SHIFT
    if not (abs(md) <= FAST_LOG2_MAX):
        return a**e
    f = _fma(e, t, -md)
    j = mi & (_EXP_N - 1)
    scale = _as_float64(_EXP_BITS[j] + (mi << (52 - EXP_TABLE_BITS)))  # 2^(M >> 7) 2^(j/128)
    f2 = f * f
    # u = 2^f (1 + tail_j) - 1
    u = _fma(f2, _fma(f2, _fma(f, _Q5, _Q4), _fma(f, _Q3, _Q2)), _fma(f, _Q1, _EXP_TAIL[j]))
    # binomial coefficients C(e, m) = C(e, m-1) d_m, d_m = (e - m + 1) / m, in a shallow tree
    d2 = _fma(e, 0.5, -0.5)
    d3 = _fma(e, 1.0 / 3.0, -2.0 / 3.0)
    d4 = _fma(e, 0.25, -0.75)
    d5 = _fma(e, 0.2, -0.8)
    d6 = _fma(e, 1.0 / 6.0, -5.0 / 6.0)
    d7 = _fma(e, 1.0 / 7.0, -6.0 / 7.0)
    d8 = _fma(e, 0.125, -0.875)
    d9 = _fma(e, 1.0 / 9.0, -8.0 / 9.0)
    d10 = _fma(e, 0.1, -0.9)
    c2 = e * d2
    c3 = c2 * d3
    c4 = c2 * (d3 * d4)
    d56 = d5 * d6
    c5 = c4 * d5
    c6 = c4 * d56
    c7 = c4 * (d56 * d7)
    c8 = c4 * (d56 * (d7 * d8))
    c9 = c8 * d9
    c10 = c8 * (d9 * d10)
    # (1 + r)^e = sum C(e, m) r^m, m = 0..10, by Estrin's scheme
    r2 = r * r
    r4 = r2 * r2
    p = _fma(r2, _fma(r, c3, c2), _fma(r, e, 1.0))
    p = _fma(r4, _fma(r2, _fma(r, c7, c6), _fma(r, c5, c4)), p)
    p = _fma(r4 * r4, _fma(r2, c10, _fma(r, c9, c8)), p)
    sp = scale * p
    return _fma(sp, u, sp)


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _fast_exp(x):
    """e^x for float64 x within an ulp or two (libm ``exp`` for |x| > FAST_EXP_ARG_MAX or NaN).

    x = M ln2 + r, M a multiple of 1/128 (the nearest to x log2 e), r by a two-part ln 2 (exact
    product, one rounding), |r| <= ln2/256 + tiny; e^x = 2^(M >> 7) 2^(j/128) (1 + tail_j) e^r with
    e^r - 1 from its order-5 Taylor polynomial (truncation < 6e-19)."""
    if not (abs(x) <= FAST_EXP_ARG_MAX):
        return math.exp(x)
    md = _fma(x, _LOG2E, _SHIFT)
    mi = _as_int64(md)
    md -= _SHIFT
    r = _fma(-md, _LN2_HI, x)
    r = _fma(-md, _LN2_LO, r)
    j = mi & (_EXP_N - 1)
    scale = _as_float64(_EXP_BITS[j] + (mi << (52 - EXP_TABLE_BITS)))
    r2 = r * r
    # u = e^r (1 + tail_j) - 1 (the product tail * (e^r - 1) < 1e-19 is dropped, as in _fast_pow)
    u = _fma(r2, _fma(r2, _fma(r, 1.0 / 120.0, 1.0 / 24.0), _fma(r, 1.0 / 6.0, 0.5)), r + _EXP_TAIL[j])
    return _fma(scale, u, scale)


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _fast_log(a):
    """ln a for float64 a > 0 within an ulp or two (libm ``log`` for a zero, negative, subnormal,
    infinite or NaN). a = 2^k z, z = c (1 + r) as in ``_fast_pow`` (|r| < 0.002), ln a =
    (k + h) ln 2 + log1p(r), log1p(r) from its series to order 7 (truncation < 1e-22)."""
    if not (a >= FAST_ARG_MIN and a < np.inf):
        return math.log(a)
    ix = _as_int64(a)
    tmp = ix - _OFF
    i = (tmp >> (52 - LOG_TABLE_BITS)) & (_LOG_N - 1)
    k = tmp >> 52
    z = _as_float64(ix - (k << 52))
    r = _fma(z, _LOG_INVC_LO[i], _fma(z, _LOG_INVC[i], -1.0))
    t = float(k) + _LOG2_C[i]  # exact
    r2 = r * r
    # log1p(r) = r - r^2/2 + r^3/3 - r^4/4 + r^5/5 - r^6/6 + r^7/7, by Estrin's scheme
    p = _fma(r2, _fma(r2, _fma(r2, 1.0 / 7.0 * r - 1.0 / 6.0, _fma(r, 0.2, -0.25)),
                      _fma(r, 1.0 / 3.0, -0.5)), r)
    return _fma(t, _LN2_HI, _fma(t, _LN2_LO, p))


@njit(cache=CACHE, fastmath=FASTMATH, inline="always")
def _sincos(x):
    """(sin x, cos x) for float64 x [rad], absolute error below 2e-16 (see the module docstring);
    libm's ``sin`` / ``cos`` for |x| > SINCOS_ARG_MAX, infinity or NaN."""
    if not (abs(x) <= SINCOS_ARG_MAX):
        return math.sin(x), math.cos(x)
    k = math.floor(_fma(x, _TWO_OVER_PI, 0.5))  # the nearest quadrant count (an int64)
    kf = float(k)
    r = _fma(-kf, _PIO2_HI, x)  # exact: kf * head has <= 53 bits, and x is within a factor 2 of it
    r = _fma(-kf, _PIO2_LO, r)
    z = r * r
    sp = _fma(z, _fma(z, _fma(z, _fma(z, _fma(z, _S6, _S5), _S4), _S3), _S2), _S1)
    sr = _fma(r * z, sp, r)
    cp = _fma(z, _fma(z, _fma(z, _fma(z, _fma(z, _C6, _C5), _C4), _C3), _C2), _C1)
    cr = 1.0 - _fma(-z * z, cp, 0.5 * z)
    # the quadrant by selects and a sign, not a four-way branch (a seed's quadrant is random)
    odd = (k & 1) != 0
    sg = float(1 - (k & 2))
    so = cr if odd else sr
    co = -sr if odd else cr
    return sg * so, sg * co
