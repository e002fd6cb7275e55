"""The one place for Numba compilation flags.

`FASTMATH` stays off: the engine's NaN and overlap checks must survive compilation.
`FMA` allows only LLVM's ``contract`` flag: ``a * b + c`` may become one fused multiply-add (one
rounding instead of two, so the result is as accurate or more). It leaves NaN, infinity and
signed-zero semantics alone, so every check still sees what IEEE arithmetic gives. It is used
where it was measured to pay: the lean disc loop (`solver.disc_pairs`, 35.5 -> 29.6 ns per seed on
the dense pile of `bench speed`, N = 1000) and the integrator (`solver.integrate`). The contact
kernels stay without it: there it measured slower (session 8, `bench contact`).
Kernels use ``@njit(cache=CACHE, fastmath=FASTMATH)`` (or ``FMA``); no kernel hard-codes a flag.
Every kernel module imports this one first, so the stale-cache purge below runs before any cached
kernel of the solver can load, whichever module is imported (the engine, or `solver.contact` alone
as the contact bench does).
"""

import numba

__all__ = ["CACHE", "FASTMATH", "FMA"]

CACHE = True
FASTMATH = False
FMA = {"contract"}


def _purge_stale_kernel_caches() -> None:
    """Delete the solver's Numba cache files when any solver source changed since they were made.

    Numba's cache checks only the source file of the cached function itself, not the modules it
    calls: a cached `_run_chunk` would keep an old `solver.contact._pp_contact` compiled in after
    contact.py changed. So a digest of every solver/*.py is kept beside the cache and, when it
    differs, the solver's *.nbi / *.nbc files are removed before any kernel loads (they are
    recompiled on first use). Only the default cache location (solver/__pycache__) is handled.
    """
    import glob
    import hashlib
    import os

    here = os.path.dirname(os.path.abspath(__file__))
    cache = os.path.join(here, "__pycache__")
    if numba.config.CACHE_DIR:
        return
    h = hashlib.sha256()
    for path in sorted(glob.glob(os.path.join(here, "*.py"))):
        with open(path, "rb") as fh:
            h.update(os.path.basename(path).encode() + b"\0" + fh.read())
    digest = h.hexdigest()
    stamp = os.path.join(cache, "solver-sources.sha256")
    if not glob.glob(os.path.join(cache, "*.nbi")):
        # nothing cached yet (a fresh clone): stamp the sources now, so the caches this process
        # writes are not taken for stale ones by the next process
        try:
            os.makedirs(cache, exist_ok=True)
            with open(stamp, "w") as fh:
                fh.write(digest)
        except OSError:
            pass
        return
    try:
        with open(stamp) as fh:
            if fh.read().strip() == digest:
                return
    except OSError:
        pass
    for path in glob.glob(os.path.join(cache, "*.nbi")) + glob.glob(os.path.join(cache, "*.nbc")):
        try:
            os.remove(path)
        except OSError:
            pass
    try:
        with open(stamp, "w") as fh:
            fh.write(digest)
    except OSError:
        pass


_purge_stale_kernel_caches()
