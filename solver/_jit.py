"""The one place for Numba compilation flags.

`FASTMATH` stays off: the engine's NaN and overlap checks must survive compilation.
Kernels use ``@njit(cache=CACHE, fastmath=FASTMATH)``; tests grep for hard-coded flags.
"""

__all__ = ["CACHE", "FASTMATH"]

CACHE = True
FASTMATH = False
