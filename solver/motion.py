"""Prescribed motion of the parts (rigid bodies carrying walls).

A part's motion table gives, at knot times t_k, its angular velocity w_k (MOTION_ROTATE, about
`part_center`) or its velocity v_k (MOTION_TRANSLATE); between knots the rate is linear in t and
after the last knot it is held constant (before the first knot: the first value). The pose is the
exact integral of the table, piecewise quadratic in t:

    phi(t) = PHI_k + w_k tau + (w_{k+1} - w_k) tau^2 / (2 (t_{k+1} - t_k)),   tau = t - t_k,

with PHI_k the integral up to knot k (`prepare_motion` tabulates it once, in Python). The same form
gives the offset of a translating part. A point fixed in the part at p0 (part frame = world frame
at t = 0) is at R(phi)(p0 - c) + c + offset, and moves with v = v_off + w x (p - c - offset).

Kernel `_part_pose(t, motion, kt, kw, kv, kphi, koff, out)` writes (phi, off_x, off_y, w, v_x, v_y)
into out (6,) for one part.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from solver._jit import CACHE, FASTMATH
from solver.model import MOTION_FIXED, MOTION_ROTATE, MOTION_TRANSLATE

__all__ = ["prepare_motion", "part_pose", "_part_pose"]


def prepare_motion(part_motion, part_t, part_omega, part_vel):
    """Tabulate the knot integrals of every part's motion table.

    Args:
        part_motion: (P,) int64 MOTION_*.
        part_t: (P, K) float64 [s] knot times (increasing, padded by repetition).
        part_omega: (P, K) float64 [rad/s].
        part_vel: (P, K, 2) float64 [m/s].
    Returns:
        (kphi (P, K) [rad], koff (P, K, 2) [m]): angle and offset at each knot, from t = 0.
    """
    part_t = np.asarray(part_t, dtype=np.float64)
    P = part_t.shape[0]
    K = part_t.shape[1] if part_t.ndim == 2 else 0
    kphi = np.zeros((P, K))
    koff = np.zeros((P, K, 2))
    for p in range(P):
        if K == 0:
            continue
        tt = part_t[p]
        w = np.asarray(part_omega[p], dtype=np.float64)
        v = np.asarray(part_vel[p], dtype=np.float64)
        # from t = 0 to the first knot the rate is the first value
        kphi[p, 0] = w[0] * tt[0]
        koff[p, 0] = v[0] * tt[0]
        for k in range(1, K):
            h = tt[k] - tt[k - 1]
            kphi[p, k] = kphi[p, k - 1] + 0.5 * (w[k - 1] + w[k]) * h
            koff[p, k] = koff[p, k - 1] + 0.5 * (v[k - 1] + v[k]) * h
    return kphi, koff


@njit(cache=CACHE, fastmath=FASTMATH)
def _rate_integral(t, tt, r0, r1_arr, kint):
    """(integral from 0 to t, rate at t) of a piecewise-linear rate held constant outside."""
    K = tt.shape[0]
    if t <= tt[0]:
        return r1_arr[0] * t, r1_arr[0]
    k = 0
    while k + 1 < K and t > tt[k + 1]:
        k += 1
    if k + 1 >= K or tt[k + 1] <= tt[k]:
        return kint[k] + r1_arr[k] * (t - tt[k]), r1_arr[k]
    tau = t - tt[k]
    h = tt[k + 1] - tt[k]
    slope = (r1_arr[k + 1] - r1_arr[k]) / h
    return kint[k] + r1_arr[k] * tau + 0.5 * slope * tau * tau, r1_arr[k] + slope * tau


@njit(cache=CACHE, fastmath=FASTMATH)
def _part_pose(t, motion, tt, w, v, kphi, koff, out):
    """Pose and rates of one part at time t [s].

    Args:
        motion: MOTION_* id; tt (K,) [s]; w (K,) [rad/s]; v (K, 2) [m/s]; kphi (K,) [rad];
        koff (K, 2) [m]; out (6,) float64 written as [phi rad, off_x m, off_y m, w rad/s,
        v_x m/s, v_y m/s].
    """
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.0
    out[3] = 0.0
    out[4] = 0.0
    out[5] = 0.0
    if tt.shape[0] == 0:
        return
    if motion == 1:
        phi, rate = _rate_integral(t, tt, 0.0, w, kphi)
        out[0] = phi
        out[3] = rate
    elif motion == 2:
        ox, rx = _rate_integral(t, tt, 0.0, v[:, 0], koff[:, 0])
        oy, ry = _rate_integral(t, tt, 0.0, v[:, 1], koff[:, 1])
        out[1] = ox
        out[2] = oy
        out[4] = rx
        out[5] = ry


def part_pose(t: float, part_motion, part_t, part_omega, part_vel):
    """Poses of all parts at time t [s] (numpy wrapper of `_part_pose`).

    Returns:
        (P, 6) float64: [phi rad, off_x m, off_y m, omega rad/s, v_x m/s, v_y m/s] per part.
    """
    part_motion = np.asarray(part_motion, dtype=np.int64)
    part_t = np.ascontiguousarray(part_t, dtype=np.float64)
    part_omega = np.ascontiguousarray(part_omega, dtype=np.float64)
    part_vel = np.ascontiguousarray(part_vel, dtype=np.float64)
    kphi, koff = prepare_motion(part_motion, part_t, part_omega, part_vel)
    out = np.zeros((part_motion.shape[0], 6))
    for p in range(part_motion.shape[0]):
        _part_pose(float(t), int(part_motion[p]), part_t[p], part_omega[p], part_vel[p],
                   kphi[p], koff[p], out[p])
    return out


assert MOTION_FIXED == 0 and MOTION_ROTATE == 1 and MOTION_TRANSLATE == 2
