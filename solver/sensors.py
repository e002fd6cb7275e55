"""End-of-step checks: sensor crossings, leaving the domain, non-finite state.

A seed crosses sensor s (a world-fixed segment a -> b) in a step when its centre moved from p
(start of the step) to q (end) with side(p) != side(q), side(x) = +1 if cross(b - a, x - a) >= 0
(left of a -> b) else -1, and the crossing point p + u (q - p), u = cross(b-a, p-a) /
(cross(b-a, p-a) - cross(b-a, q-a)), lies on the segment. The event time is t + u dt (linear in
the step), `direction` = side(q). A seed whose centre leaves `domain` [xmin, ymin, xmax, ymax] is
removed (after any sensor event of the same step).

Kernel `_end_of_step(...)` runs serially after the second kick (events append to one buffer).
In a scene without sensors it runs only when the second kick's screen
(`integrate._kick_predict_range`: the state's running sum not finite, or a centre outside the
domain) says it has something to find.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from solver._jit import CACHE, FASTMATH

__all__ = ["_end_of_step", "crossing", "EV_COLS", "FAIL_NAN"]

EV_COLS = 8  # time, particle (original index), sensor, x, y, vx, vy, direction
FAIL_NAN = 1


@njit(cache=CACHE, fastmath=FASTMATH)
def _crossing(px, py, qx, qy, ax, ay, bx, by):
    """(crossed, u, direction) for the move p -> q against the sensor segment a -> b."""
    ex = bx - ax
    ey = by - ay
    d1 = ex * (py - ay) - ey * (px - ax)
    d2 = ex * (qy - ay) - ey * (qx - ax)
    s1 = 1.0 if d1 >= 0.0 else -1.0
    s2 = 1.0 if d2 >= 0.0 else -1.0
    if s1 == s2:
        return False, 0.0, 0.0
    den = d1 - d2
    u = d1 / den if den != 0.0 else 0.0
    cx = px + u * (qx - px)
    cy = py + u * (qy - py)
    l2 = ex * ex + ey * ey
    w = ((cx - ax) * ex + (cy - ay) * ey) / l2 if l2 > 0.0 else -1.0
    if w < 0.0 or w > 1.0:
        return False, 0.0, 0.0
    return True, u, s2


def crossing(p, q, line):
    """Python wrapper of the crossing test: p, q (2,) [m], line (4,) [m] -> (crossed, u, direction)."""
    return _crossing(float(p[0]), float(p[1]), float(q[0]), float(q[1]),
                     float(line[0]), float(line[1]), float(line[2]), float(line[3]))


@njit(cache=CACHE, fastmath=FASTMATH)
def _end_of_step(n, t0, dt, pos, th, vel, om, pos_prev, alive, ids, rm_reason, domain,
                 sensor_line, sensor_remove, has_sensors, events, counters):
    """Sensor events, domain exits and the NaN watchdog for one finished step.

    Args:
        n: live count; t0 [s] time at the start of the step; pos, pos_prev (n, 2) [m];
        th, om (n,); vel (n, 2); alive (n,) uint8 (cleared on removal); ids (n,) original
        indices; rm_reason (n,) int8 set to 1 (sensor) or 2 (domain); domain (4,) [m];
        sensor_line (S, 4) [m]; sensor_remove (S,) uint8; events (cap, 8) float64 rows;
        counters (int64): [7] removed_sensor, [8] left_domain, [9] events used, [10] fail code,
        [11] failing live index.
    Returns:
        True when the step is healthy (no NaN).
    """
    S = sensor_line.shape[0]
    ecap = events.shape[0]
    for i in range(np.uint64(n)):
        if alive[i] == 0:
            continue
        x = pos[i, 0]
        y = pos[i, 1]
        # a NaN or an infinity anywhere makes the sum NaN or infinite, and then sum - sum is not 0
        # (one test per seed instead of six; an overflow of the sum alone gets the full test)
        tot = x + y + vel[i, 0] + vel[i, 1] + om[i] + th[i]
        if tot - tot != 0.0 and not (
                math.isfinite(x) and math.isfinite(y) and math.isfinite(vel[i, 0])
                and math.isfinite(vel[i, 1]) and math.isfinite(om[i]) and math.isfinite(th[i])):
            counters[10] = FAIL_NAN
            counters[11] = i
            return False
        if has_sensors:
            for s in range(S):
                hit, u, direction = _crossing(pos_prev[i, 0], pos_prev[i, 1], x, y,
                                              sensor_line[s, 0], sensor_line[s, 1],
                                              sensor_line[s, 2], sensor_line[s, 3])
                if not hit:
                    continue
                k = counters[9]
                if k < ecap:
                    events[k, 0] = t0 + u * dt
                    events[k, 1] = ids[i]
                    events[k, 2] = s
                    events[k, 3] = pos_prev[i, 0] + u * (x - pos_prev[i, 0])
                    events[k, 4] = pos_prev[i, 1] + u * (y - pos_prev[i, 1])
                    events[k, 5] = vel[i, 0]
                    events[k, 6] = vel[i, 1]
                    events[k, 7] = direction
                    counters[9] = k + 1
                if sensor_remove[s]:
                    alive[i] = 0
                    rm_reason[i] = 1
                    counters[7] += 1
                    break
            if alive[i] == 0:
                continue
        if x < domain[0] or x > domain[2] or y < domain[1] or y > domain[3]:
            alive[i] = 0
            rm_reason[i] = 2
            counters[8] += 1
    return True
