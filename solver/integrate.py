"""Velocity Verlet (kick-drift-kick) integration of translation and rotation.

One step from t to t + dt, with forces F(t) and torques T(t) known from the previous step:

    v(t + dt/2) = v(t) + dt/2 F(t)/m            w(t + dt/2) = w(t) + dt/2 T(t)/I
    x(t + dt)   = x(t) + dt v(t + dt/2)         theta(t + dt) = theta(t) + dt w(t + dt/2)
    F(t + dt), T(t + dt) from x(t + dt) and the half-step velocities (the dashpot and the
    tangential spring see v(t + dt/2), as in LAMMPS `fix nve/sphere`)
    v(t + dt)   = v(t + dt/2) + dt/2 F(t + dt)/m     (same for w)

It is symplectic and second order for conservative forces (tested: halving dt divides the error
of a contact oscillation by 4). In 2D the rotation is a scalar, so the angle update is exact.

The drift is split in two so that a neighbour-list rebuild that runs out of capacity can be
retried without having touched the state: `_predict_range` only computes x(t + dt) into a scratch
array (and the largest displacement since the last build); `_commit_range` then applies the first
kick and the drift with the identical expression (so the result is bitwise the same); `_kick_range`
applies the second kick. The `*_par` versions split the index range into blocks over `prange`
(each block writes only its own indices and its own slot of the block-maximum array: no race).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from solver._jit import CACHE, FMA

__all__ = [
    "_predict_one",
    "_predict_range",
    "_kick_predict_range",
    "_kick_predict_par",
    "_commit_one",
    "_commit_range",
    "_kick_range",
    "_predict_par",
    "_commit_par",
    "_kick_par",
]


@njit(cache=CACHE, fastmath=FMA, inline="always")
def _predict_one(i, dt, pos, vel, frc, inv_m, xnew, pos_ref, part_center, ppose, pcs, pose_ref,
                 pmoving):
    """x(t + dt) of live particle i into xnew[i]; returns its largest squared displacement
    [m^2] since the last build, in the world frame and in every moving part's frame
    (pose_ref (P, 5): [phi, off_x, off_y, cos phi, sin phi] of each part at the last build)."""
    hdt = 0.5 * dt
    vx = vel[i, 0] + hdt * frc[i, 0] * inv_m[i]
    vy = vel[i, 1] + hdt * frc[i, 1] * inv_m[i]
    x = pos[i, 0] + dt * vx
    y = pos[i, 1] + dt * vy
    xnew[i, 0] = x
    xnew[i, 1] = y
    dx = x - pos_ref[i, 0]
    dy = y - pos_ref[i, 1]
    dmax = dx * dx + dy * dy
    for p in range(pmoving.shape[0]):
        if pmoving[p] == 0:
            continue
        cx = part_center[p, 0]
        cy = part_center[p, 1]
        c = pcs[p, 0]
        s = pcs[p, 1]
        ux = x - cx - ppose[p, 1]
        uy = y - cy - ppose[p, 2]
        lx = c * ux + s * uy
        ly = -s * ux + c * uy
        c0 = pose_ref[p, 3]
        s0 = pose_ref[p, 4]
        rx = pos_ref[i, 0] - cx - pose_ref[p, 1]
        ry = pos_ref[i, 1] - cy - pose_ref[p, 2]
        l0x = c0 * rx + s0 * ry
        l0y = -s0 * rx + c0 * ry
        d2 = (lx - l0x) ** 2 + (ly - l0y) ** 2
        if d2 > dmax:
            dmax = d2
    return dmax


@njit(cache=CACHE, fastmath=FMA)
def _predict_range(lo, hi, dt, pos, vel, frc, inv_m, alive, xnew, pos_ref,
                   part_center, ppose, pcs, pose_ref, pmoving):
    """x(t + dt) into xnew (n, 2) [m] for lo <= i < hi; returns the largest squared displacement
    [m^2] since the last build, in the world frame and in the frame of every moving part."""
    dmax = 0.0
    for i in range(np.uint64(lo), np.uint64(hi)):
        if alive[i] == 0:
            xnew[i, 0] = pos[i, 0]
            xnew[i, 1] = pos[i, 1]
            continue
        d2 = _predict_one(i, dt, pos, vel, frc, inv_m, xnew, pos_ref, part_center, ppose, pcs,
                          pose_ref, pmoving)
        if d2 > dmax:
            dmax = d2
    return dmax


@njit(cache=CACHE, fastmath=FMA)
def _kick_predict_range(lo, hi, dt, pos, vel, om, frc, trq, inv_m, inv_i, alive, xnew, pos_ref,
                        part_center, ppose, pcs, pose_ref, pmoving, th, domain):
    """Second kick of this step fused with the prediction of the next one (the same arithmetic
    as `_kick_range` followed by `_predict_range`, so chunking never changes a bit), and the
    screen of the end-of-step checks on the values it has in hand.

    th (n,) [rad]; domain (4,) [m] xmin, ymin, xmax, ymax. Returns (dmax [m^2], clean): clean is
    False when a live seed's x, y, v, w or theta is not finite (their running sum is then not
    finite; an overflow of the sum alone also says False) or its centre is outside the domain.
    When clean is True, `sensors._end_of_step` without sensors would find nothing to do.
    """
    hdt = 0.5 * dt
    dmax = 0.0
    tot = 0.0
    outside = False
    x0 = domain[0]
    y0 = domain[1]
    x1 = domain[2]
    y1 = domain[3]
    for i in range(np.uint64(lo), np.uint64(hi)):
        if alive[i] == 0:
            xnew[i, 0] = pos[i, 0]
            xnew[i, 1] = pos[i, 1]
            continue
        vx = vel[i, 0] + hdt * frc[i, 0] * inv_m[i]
        vy = vel[i, 1] + hdt * frc[i, 1] * inv_m[i]
        w = om[i] + hdt * trq[i] * inv_i[i]
        vel[i, 0] = vx
        vel[i, 1] = vy
        om[i] = w
        x = pos[i, 0]
        y = pos[i, 1]
        tot += x + y + vx + vy + w + th[i]
        outside |= (x < x0) | (x > x1) | (y < y0) | (y > y1)
        d2 = _predict_one(i, dt, pos, vel, frc, inv_m, xnew, pos_ref, part_center, ppose, pcs,
                          pose_ref, pmoving)
        if d2 > dmax:
            dmax = d2
    return dmax, tot - tot == 0.0 and not outside


@njit(cache=CACHE, fastmath=FMA, parallel=True)
def _kick_predict_par(n, nblk, blk, dt, pos, vel, om, frc, trq, inv_m, inv_i, alive, xnew,
                      pos_ref, part_center, ppose, pcs, pose_ref, pmoving, th, domain):
    """Parallel `_kick_predict_range` over nblk blocks; blk (nblk,) receives the block maxima.
    Returns (dmax, clean) over all blocks."""
    bs = (n + nblk - 1) // nblk
    unclean = 0
    for b in prange(nblk):
        lo = b * bs
        hi = min(n, lo + bs)
        d = 0.0
        c = True
        if lo < hi:
            d, c = _kick_predict_range(lo, hi, dt, pos, vel, om, frc, trq, inv_m, inv_i, alive,
                                       xnew, pos_ref, part_center, ppose, pcs, pose_ref, pmoving,
                                       th, domain)
        blk[b] = d
        unclean += 0 if c else 1
    m = 0.0
    for b in range(nblk):
        if blk[b] > m:
            m = blk[b]
    return m, unclean == 0


@njit(cache=CACHE, fastmath=FMA, inline="always")
def _commit_one(i, dt, pos, th, vel, om, frc, trq, inv_m, inv_i, xnew, pos_prev):
    """First kick and drift of live particle i: v, w to the half step, x = xnew (bitwise the
    predicted value), theta += dt w."""
    hdt = 0.5 * dt
    pos_prev[i, 0] = pos[i, 0]
    pos_prev[i, 1] = pos[i, 1]
    vel[i, 0] = vel[i, 0] + hdt * frc[i, 0] * inv_m[i]
    vel[i, 1] = vel[i, 1] + hdt * frc[i, 1] * inv_m[i]
    om[i] = om[i] + hdt * trq[i] * inv_i[i]
    pos[i, 0] = xnew[i, 0]
    pos[i, 1] = xnew[i, 1]
    th[i] = th[i] + dt * om[i]


@njit(cache=CACHE, fastmath=FMA, parallel=True)
def _predict_par(n, nblk, blk, dt, pos, vel, frc, inv_m, alive, xnew, pos_ref,
                 part_center, ppose, pcs, pose_ref, pmoving):
    """Parallel `_predict_range` over nblk blocks; blk (nblk,) receives the block maxima."""
    bs = (n + nblk - 1) // nblk
    for b in prange(nblk):
        lo = b * bs
        hi = min(n, lo + bs)
        blk[b] = _predict_range(lo, hi, dt, pos, vel, frc, inv_m, alive, xnew, pos_ref,
                                part_center, ppose, pcs, pose_ref, pmoving) if lo < hi else 0.0
    m = 0.0
    for b in range(nblk):
        if blk[b] > m:
            m = blk[b]
    return m


@njit(cache=CACHE, fastmath=FMA)
def _commit_range(lo, hi, dt, pos, th, vel, om, frc, trq, inv_m, inv_i, alive, xnew, pos_prev):
    """First kick and drift: v, w to the half step, x = xnew (bitwise the predicted value), theta."""
    hdt = 0.5 * dt
    for i in range(np.uint64(lo), np.uint64(hi)):
        pos_prev[i, 0] = pos[i, 0]
        pos_prev[i, 1] = pos[i, 1]
        if alive[i] == 0:
            continue
        vel[i, 0] = vel[i, 0] + hdt * frc[i, 0] * inv_m[i]
        vel[i, 1] = vel[i, 1] + hdt * frc[i, 1] * inv_m[i]
        om[i] = om[i] + hdt * trq[i] * inv_i[i]
        pos[i, 0] = xnew[i, 0]
        pos[i, 1] = xnew[i, 1]
        th[i] = th[i] + dt * om[i]


@njit(cache=CACHE, fastmath=FMA, parallel=True)
def _commit_par(n, nblk, dt, pos, th, vel, om, frc, trq, inv_m, inv_i, alive, xnew, pos_prev):
    bs = (n + nblk - 1) // nblk
    for b in prange(nblk):
        lo = b * bs
        hi = min(n, lo + bs)
        _commit_range(lo, hi, dt, pos, th, vel, om, frc, trq, inv_m, inv_i, alive, xnew, pos_prev)


@njit(cache=CACHE, fastmath=FMA)
def _kick_range(lo, hi, dt, vel, om, frc, trq, inv_m, inv_i, alive):
    """Second kick: v(t + dt) = v(t + dt/2) + dt/2 F(t + dt)/m, same for w."""
    hdt = 0.5 * dt
    for i in range(np.uint64(lo), np.uint64(hi)):
        if alive[i] == 0:
            continue
        vel[i, 0] = vel[i, 0] + hdt * frc[i, 0] * inv_m[i]
        vel[i, 1] = vel[i, 1] + hdt * frc[i, 1] * inv_m[i]
        om[i] = om[i] + hdt * trq[i] * inv_i[i]


@njit(cache=CACHE, fastmath=FMA, parallel=True)
def _kick_par(n, nblk, dt, vel, om, frc, trq, inv_m, inv_i, alive):
    bs = (n + nblk - 1) // nblk
    for b in prange(nblk):
        lo = b * bs
        hi = min(n, lo + bs)
        _kick_range(lo, hi, dt, vel, om, frc, trq, inv_m, inv_i, alive)

