"""The pair-force loop of a scene of discs under the linear law: what `forces._pair_rows` does
for such a scene, with nothing else in the loop.

A scene of only discs with the linear spring-dashpot law (the peers' benchmark, and any disc
study) spends most of its step here, so this loop keeps only what a disc pair needs: the centre
distance, the analytic overlap, normal and chord midpoint, the dashpot coefficient cached per list
entry, the tangential spring and (when the scene has it) rolling resistance. Per-seed values are
read once per row, forces on seed i are summed in registers and written once per row, and the
alive test of j comes after the distance test. Row, entry and neighbour indices are unsigned
(uint64): Numba wraps a signed index around when it is negative, and skipping that on every array
access measured 12 % of this loop (42.3 -> 37.2 ns per seed, the dense pile of `bench speed`).

What it carries per list entry is one row ``warm[e] = (c_n, s)`` (`solver.state.DISC_ROW`): the
cached dashpot coefficient and the signed tangential spring, side by side, so an entry streams one
array, not two (the general loop keeps the spring in ``hist``; 38.6 -> 35.1 ns per seed at
N = 4000). It computes the general loop's formulas with the lever arms taken straight from the
chord midpoint's distance along the normal (p - x_i = a n, p - x_j = a n - d), the deep-overlap
limit from the radii (a disc's smallest semi-axis is its radius), and fused multiply-adds
(`solver._jit.FMA`: 35.5 -> 29.6 ns per seed, N = 1000), so it agrees with the general loop to
rounding (`tests/test_disc_pairs.py` checks it against `_pair_rows` to 1e-12 of each array's
scale).

Arrays as in `forces._pair_rows`: pos, vel (n, 2) [m], [m/s]; om (n,) [rad/s]; rb (n,) disc
radius [m]; mass, inertia (n,) [kg], [kg m^2]; mat (n,) material index; alive (n,) uint8;
start (n + 1,), nj (cap,) the half neighbour list; warm (cap, 2) the rows above [N s/m], [m]
(c_n = 0: not cached yet; the spring as `forces.tangential_spring` keeps it); ef (cap, 5), ecode
(cap,) int8; frc (n, 2) [N], trq (n,) [N m]; kn, kt, zeta, mu, mur (M, M) pair tables.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from solver._jit import CACHE, FMA
from solver.forces import rolling_torque, tangential_spring

__all__ = ["_disc_rows"]


@njit(cache=CACHE, fastmath=FMA)
def _disc_rows(lo, hi, pos, vel, om, rb, mass, inertia, mat, alive, start, nj, warm, ef, ecode,
               frc, trq, direct, kn, kt, zeta, mu, mur, dt, hist_dt, has_roll, deep_frac):
    """Linear-law disc contacts of the list rows lo <= i < hi (see `forces._pair_rows` for
    direct / ef and the return value (contacts, fallbacks = 0, failures, deep_i, deep_j,
    deep_overlap))."""
    ncont = 0
    nfail = 0
    bad_i = -1
    bad_j = -1
    bad_d = 0.0
    one = np.uint64(1)
    for i in range(np.uint64(lo), np.uint64(hi)):
        e0 = np.uint64(start[i])
        e1 = np.uint64(start[i + one])
        if alive[i] == 0:
            for e in range(e0, e1):
                ecode[e] = 0
            continue
        xi = pos[i, 0]
        yi = pos[i, 1]
        vxi = vel[i, 0]
        vyi = vel[i, 1]
        omi = om[i]
        ri = rb[i]
        mi = mass[i]
        ma = mat[i]
        fxi = 0.0
        fyi = 0.0
        tqi = 0.0
        for e in range(e0, e1):
            j = np.uint64(nj[e])
            dx = pos[j, 0] - xi
            dy = pos[j, 1] - yi
            d2 = dx * dx + dy * dy
            rj = rb[j]
            rs = ri + rj
            if d2 >= rs * rs or alive[j] == 0:
                ecode[e] = 0
                if warm[e, 1] != 0.0:
                    warm[e, 1] = 0.0
                continue
            d = math.sqrt(d2)
            if d <= 0.0:
                ecode[e] = 3
                nfail += 1
                continue
            delta = rs - d
            inv_d = 1.0 / d
            nx = dx * inv_d
            ny = dy * inv_d
            a = 0.5 * (d + (ri * ri - rj * rj) * inv_d)
            # contact point p = x_i + a n; lever arms p - x_i = a n and p - x_j = a n - d
            rix = a * nx
            riy = a * ny
            rjx = rix - dx
            rjy = riy - dy
            omj = om[j]
            vrx = (vxi - omi * riy) - (vel[j, 0] - omj * rjy)
            vry = (vyi + omi * rix) - (vel[j, 1] + omj * rjx)
            vn = vrx * nx + vry * ny
            mb = mat[j]
            k = kn[ma, mb]
            cn = warm[e, 0]
            if cn == 0.0:
                mj = mass[j]
                cn = 2.0 * zeta[ma, mb] * math.sqrt(k * (mi * mj / (mi + mj)))
                warm[e, 0] = cn
            fn = k * delta + cn * vn
            ftx, fty, us = tangential_spring(warm[e, 1], 0.0, nx, ny, vrx, vry, hist_dt,
                                             kt[ma, mb], 0.5 * cn, mu[ma, mb], fn)
            warm[e, 1] = us
            fx = -fn * nx + ftx
            fy = -fn * ny + fty
            ti = rix * fy - riy * fx
            tj = rjy * fx - rjx * fy
            if has_roll:
                li = math.sqrt(rix * rix + riy * riy)
                lj = math.sqrt(rjx * rjx + rjy * rjy)
                rr = li * lj / (li + lj) if li + lj > 0.0 else 0.0
                ii = inertia[i]
                ij = inertia[j]
                tr = rolling_torque(mur[ma, mb], fn, rr, omi - omj, ii * ij / (ii + ij), dt)
                ti += tr
                tj -= tr
            if direct:
                fxi += fx
                fyi += fy
                tqi += ti
                frc[j, 0] -= fx
                frc[j, 1] -= fy
                trq[j] += tj
            else:
                ef[e, 0] = fx
                ef[e, 1] = fy
                ef[e, 2] = ti
                ef[e, 3] = tj
                ef[e, 4] = delta
            ncont += 1
            code = 1
            lim = ri if ri < rj else rj
            if delta > deep_frac * lim:
                code = 4
                if bad_i < 0:
                    bad_i = int(i)
                    bad_j = int(j)
                    bad_d = delta
            ecode[e] = code
        if direct:
            frc[i, 0] += fxi
            frc[i, 1] += fyi
            trq[i] += tqi
    return ncont, 0, nfail, bad_i, bad_j, bad_d
