"""The one place for Numba compilation flags.

`FASTMATH` stays off: the engine's NaN and overlap checks must survive compilation.
`FMA` allows only LLVM's ``contract`` flag: ``a * b + c`` may become one fused multiply-add (one
rounding instead of two, so the result is as accurate or more). It leaves NaN, infinity and
signed-zero semantics alone, so every check still sees what IEEE arithmetic gives. It is used
where it was measured to pay: the lean disc loop (`solver.disc_pairs`, 35.5 -> 29.6 ns per seed on
the dense pile of `bench speed`, N = 1000) and the integrator (`solver.integrate`). The contact
kernels stay without it: there it measured slower (session 8, `bench contact`).
Kernels use ``@njit(cache=CACHE, fastmath=FASTMATH)`` (or ``FMA``); no kernel hard-codes a flag.
"""

__all__ = ["CACHE", "FASTMATH", "FMA"]

CACHE = True
FASTMATH = False
FMA = {"contract"}
