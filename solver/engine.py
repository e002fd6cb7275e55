"""The DEM engine loop: `simulate(model, ...) -> Result`.

Python drives, Numba steps. `simulate` validates the model, resolves the scene's features once
(discs only? non-disc shapes? moving parts? rolling resistance? sensors? walls?), bins the walls
once per part, and then alternates between

* Python, at chunk boundaries (frames, births, events, capacity overflow): births (a seed whose
  birth spot overlaps a live seed, lies within its bounding radius of a moving part's wall, or
  has been swept over by a closed outline of a moving part since t = 0 (it is inside that part's
  body, or a drum's chamber has moved off it) waits, retried every `BIRTH_RETRY_STEPS`),
  compaction of the
  removed seeds out of the live arrays (cost follows the live count; `ids` maps back to the
  original index), sensor events to `on_events`, frames to `on_frame`, the kinetic-energy
  watchdog, `stop()`;
* `_run_chunk`, a jitted loop over many steps with no Python per step. Each step (velocity
  Verlet, `solver.integrate`): part poses at t + dt (`solver.motion`), predicted positions,
  neighbour-list rebuild when a centre moved more than skin / 2 in the world or in a moving
  part's frame (`solver.broadphase`), first kick + drift, the rotated boxes of non-disc seeds,
  contact forces (`solver.forces`: pair rows and wall rows in parallel, one row per particle,
  then a serial gather), second kick, sensors / domain / NaN checks (`solver.sensors`).

Watchdogs (stop with Result.status == "failed", a message naming the seed by original index,
the time and the likely cause; the last good frame has already been emitted):
  NaN/inf in the state; overlap deeper than `DEEP_OVERLAP_FRACTION` (20 %) of the smaller
  semi-axis of the seed(s); a seed centre crossing a wall between steps while in contact with it
  (tunnelling); kinetic energy above `ENERGY_BLOWUP_FACTOR` (100) times the energy put into the
  seeds (their kinetic energy at birth + the potential energy released since + the work done by
  the moving parts, floored at sum m |g| r_bound), checked at every chunk end.

Jams (`Model.on_jam == "remove"`): a deep overlap or a tunnelling seed is then a seed caught
between a moving part and the casing, or driven by a moving part into the seed mass, as real
meters crush or cut one. The kernel finishes that step (sensors and domain included) and
returns; the driver takes the seed named by the watchdog out (status STATUS_JAMMED, compacted
out like a sensor removal), logs it in `Result.jams` with the watchdog's message and what held
it (`JAM_PINCH`, `JAM_PRESSED`, `JAM_SEEDS`), clears the failure and goes on. Only the first jam
of a step is taken (another one is seen at the next step). More than `JAM_LIMIT` of the seeds born (and more than
`JAM_MIN`) jammed fails the run: that many points to a wrong stiffness or time step.

Determinism: every step is the same function of the state whatever the chunking, births happen
only at their birth step or on the retry grid, time is `step * dt`; so a run resumed from a
frame's `state` reproduces the uninterrupted run bitwise (tested).
"""

from __future__ import annotations

import math
import time

import numba
import numpy as np
from numba import njit, prange

from solver import forces as _forces
from solver._jit import CACHE, FASTMATH
from solver.broadphase import _build_pairs, _build_walls, build_wall_grid
from solver.disc_pairs import _disc_rows
from solver.errors import SolverError
from solver.forces import EXT_CACHE, _gather_pairs, _pair_rows, _wall_rows, damping_ratio
from solver.integrate import (_commit_one, _kick_predict_par, _kick_predict_range, _predict_par,
                              _predict_range)
from solver.model import NORMAL_AREA, NORMAL_HERTZ, NORMAL_LINEAR, Model
from solver.motion import _part_pose, part_pose, prepare_motion
from solver.sensors import EV_COLS, _end_of_step
from solver.shapes import _aabb_half_cs
from solver.walls import JOINT_MAX, full_curves, wall_joints
from solver.state import (COUNTER_NAMES, DISC_ROW, N_COUNTERS, STATUS_ALIVE, STATUS_JAMMED,
                          STATUS_LEFT_DOMAIN, STATUS_REMOVED_SENSOR, STATUS_UNBORN, WARM_SIZE, Frame,
                          Lists, Live, Result)
from solver.timestep import area_law_stiffness, check_dt, hertz_stiffness

__all__ = [
    "simulate",
    "Frame",
    "Result",
    "SKIN_FRACTION",
    "DEEP_OVERLAP_FRACTION",
    "ENERGY_BLOWUP_FACTOR",
    "BIRTH_RETRY_STEPS",
    "MAX_CHUNK_STEPS",
    "JAM_LIMIT",
    "JAM_MIN",
]

SKIN_FRACTION = 0.3          # Verlet skin = 0.3 x the largest bounding radius
DEEP_OVERLAP_FRACTION = 0.2  # overlap watchdog, fraction of the smaller semi-axis
ENERGY_BLOWUP_FACTOR = 100.0
AABB_DTH = 0.05             # [rad] angle quantum of the per-seed reference box (see _advance_range)
BIRTH_RETRY_STEPS = 100
BIRTH_WALL_SPACING = 0.1  # moving walls sampled every 0.1 of the smallest bounding radius (births)
MAX_CHUNK_STEPS = 5000
JAM_LIMIT = 0.1             # on_jam = "remove": fail when more than this fraction of the seeds born
JAM_MIN = 5                 # ... and more than this many seeds have jammed
JAM_COLS = 11               # columns of a jam-log row (`_jam_dict`); checkpoints before session 17 have 9
#: what held a jammed seed (`Result.jams` "kind"): two parts touched it; one part touched it (other
#: seeds pressed it there: a cell edge driving a seed into the seed mass, say); no part did
JAM_PINCH, JAM_PRESSED, JAM_SEEDS = "between parts", "against one part", "between seeds"

FAIL_NAN = 1
FAIL_DEEP_PAIR = 2
FAIL_DEEP_WALL = 3
FAIL_TUNNEL = 4

_C = {name: k for k, name in enumerate(COUNTER_NAMES)}


# ============================================================================ kernels
@njit(cache=CACHE, fastmath=FASTMATH)
def _parts_at(t, part_motion, part_t, part_omega, part_vel, kphi, koff, ppose, pcs):
    """Poses (P, 6) and (cos, sin) (P, 2) of every part at time t [s]."""
    for p in range(part_motion.shape[0]):
        _part_pose(t, part_motion[p], part_t[p], part_omega[p], part_vel[p], kphi[p], koff[p],
                   ppose[p])
        pcs[p, 0] = math.cos(ppose[p, 0])
        pcs[p, 1] = math.sin(ppose[p, 0])


@njit(cache=EXT_CACHE, fastmath=FASTMATH)
def _advance_range(lo, hi, commit, PT, WL, WG, PR, TB, fpar, ipar, hist_dt, gx, gy, out):
    """Pass 1 of a step, per particle: first kick + drift (if commit), the rotated box of a
    non-disc seed, F = m g + wall forces, torque = wall torques (rows owned: no race).

    out (7,) float64 receives [wall contacts, fallbacks, failures, power W, bad code, bad i,
    bad wall] for this range.
    """
    (pos, th, vel, om, frc, trq, shape, rb, isdisc, mass, inertia, inv_m, inv_i, mat, alive,
     minsemi, ids, aabb, pos_prev, xnew, pos_ref, fw, wpow, rm_reason) = PT
    wl_start, wl_w, wl_hist, wl_warm, wl_start2, wl_w2, wl_hist2, wl_warm2, wcode = WL
    wall_kind, wall_params, wall_part, wall_mat, ginfo, gstart, gwall, wall_joint, wall_compliant = WG
    (part_motion, part_center, part_t, part_omega, part_vel, kphi, koff, ppose, pcs, pmoving,
     pose_ref) = PR
    kn, kt, zeta, mu, mur = TB
    dt = fpar[0]
    deep = fpar[2]
    tol = fpar[3]
    has_walls = ipar[7] != 0
    has_shapes = ipar[10] != 0
    has_roll = ipar[4] != 0
    nc = 0
    nfb = 0
    nfail = 0
    pw = 0.0
    bad = 0
    bad_i = -1
    bad_w = -1
    for i in range(np.uint64(lo), np.uint64(hi)):
        if alive[i] == 0:
            pos_prev[i, 0] = pos[i, 0]
            pos_prev[i, 1] = pos[i, 1]
            frc[i, 0] = 0.0
            frc[i, 1] = 0.0
            trq[i] = 0.0
            continue
        if commit:
            _commit_one(i, dt, pos, th, vel, om, frc, trq, inv_m, inv_i, xnew, pos_prev)
        if has_shapes:
            if isdisc[i] == 0:
                thi = th[i]
                aabb[i, 2] = math.cos(thi)
                aabb[i, 3] = math.sin(thi)
                # the exact box at the nearest multiple q*AABB_DTH of the angle (recomputed only when q
                # changes, a pure function of theta, so resumed runs agree bitwise), grown by
                # rb |theta - q*AABB_DTH|: rotating a shape by a moves its support values by <= rb |a|
                q = math.floor(thi / AABB_DTH + 0.5)
                if aabb[i, 7] == 0.0 or aabb[i, 6] != q:
                    tq = q * AABB_DTH
                    hx, hy = _aabb_half_cs(math.cos(tq), math.sin(tq), shape[i, 0], shape[i, 1],
                                           shape[i, 2], shape[i, 3])
                    aabb[i, 4] = hx
                    aabb[i, 5] = hy
                    aabb[i, 6] = q
                    aabb[i, 7] = 1.0
                grow = rb[i] * abs(thi - q * AABB_DTH)
                aabb[i, 0] = aabb[i, 4] + grow
                aabb[i, 1] = aabb[i, 5] + grow
            else:  # a disc's box is its radius and any frame will do for its geometry
                aabb[i, 0] = shape[i, 0]
                aabb[i, 1] = shape[i, 0]
                aabb[i, 2] = 1.0
                aabb[i, 3] = 0.0
        m = mass[i]
        frc[i, 0] = m * gx
        frc[i, 1] = m * gy
        trq[i] = 0.0
    if has_walls:
        nc, nfb, nfail, pw, bad, bad_i, bad_w = _wall_rows(
            lo, hi, pos, th, vel, om, shape, rb, isdisc, mass, inertia, mat, alive, minsemi,
            wl_start, wl_w, wl_hist, wl_warm, wcode, frc, trq, wall_kind, wall_params, wall_part,
            wall_mat, wall_joint, wall_compliant, part_center, ppose, pcs, pmoving, kn, kt, zeta, mu,
            mur, ipar[0], tol, ipar[2], dt, hist_dt, has_roll, deep)
    out[0] = nc
    out[1] = nfb
    out[2] = nfail
    out[3] = pw
    out[4] = bad
    out[5] = bad_i
    out[6] = bad_w


@njit(cache=EXT_CACHE, fastmath=FASTMATH, parallel=True)
def _advance_par(n, nblk, commit, PT, WL, WG, PR, TB, fpar, ipar, hist_dt, gx, gy, bout):
    bs = (n + nblk - 1) // nblk
    for b in prange(nblk):
        lo = b * bs
        hi = min(n, lo + bs)
        _advance_range(lo, hi, commit, PT, WL, WG, PR, TB, fpar, ipar, hist_dt, gx, gy, bout[b])


@njit(cache=EXT_CACHE, fastmath=FASTMATH)
def _pairs_range(lo, hi, direct, PT, NL, TB, fpar, ipar, hist_dt, out):
    """Pass 2 (pair forces) for rows lo..hi; out (6,) [contacts, fallbacks, failures, bad i,
    bad j, bad overlap m]."""
    (pos, th, vel, om, frc, trq, shape, rb, isdisc, mass, inertia, inv_m, inv_i, mat, alive,
     minsemi, ids, aabb, pos_prev, xnew, pos_ref, fw, wpow, rm_reason) = PT
    nb_start, nb_j, nb_hist, nb_warm, nb_start2, nb_j2, nb_hist2, nb_warm2, ef, ecode = NL
    kn, kt, zeta, mu, mur = TB
    if ipar[3] != 0 and ipar[0] == NORMAL_LINEAR:  # discs only, linear law: the lean loop
        nc, nfb, nfail, bi, bj, bd = _disc_rows(
            lo, hi, pos, vel, om, rb, mass, inertia, mat, alive, nb_start, nb_j, nb_warm, ef,
            ecode, frc, trq, direct, kn, kt, zeta, mu, mur, fpar[0], hist_dt, ipar[4] != 0,
            fpar[2])
    else:
        nc, nfb, nfail, bi, bj, bd = _pair_rows(
            lo, hi, pos, th, vel, om, shape, rb, isdisc, mass, inertia, mat, alive, minsemi, aabb,
            nb_start, nb_j, nb_hist, nb_warm, ef, ecode, frc, trq, direct, kn, kt, zeta, mu, mur,
            ipar[0], ipar[1], fpar[3], ipar[2], fpar[0], hist_dt, ipar[3] != 0, ipar[4] != 0,
            fpar[2])
    out[0] = nc
    out[1] = nfb
    out[2] = nfail
    out[3] = bi
    out[4] = bj
    out[5] = bd


@njit(cache=EXT_CACHE, fastmath=FASTMATH, parallel=True)
def _pairs_par(n, nblk, PT, NL, TB, fpar, ipar, hist_dt, bout):
    bs = (n + nblk - 1) // nblk
    for b in prange(nblk):
        lo = b * bs
        hi = min(n, lo + bs)
        _pairs_range(lo, hi, False, PT, NL, TB, fpar, ipar, hist_dt, bout[b])


@njit(cache=EXT_CACHE, fastmath=FASTMATH)
def _forces_step(n, commit, PT, NL, WL, WG, PR, TB, fpar, ipar, hist_dt, bout, counters, fstate,
                 pblk):
    """Passes 1 and 2 of a step (serial or parallel), reductions, counters and the overlap /
    tunnelling watchdogs. Returns False on a failure (counters[10..12], fstate[1] set).

    pblk: None (one thread; the parallel kernels are then pruned at compile time, see
    `_run_chunk`) or the number of prange blocks."""
    (pos, th, vel, om, frc, trq, shape, rb, isdisc, mass, inertia, inv_m, inv_i, mat, alive,
     minsemi, ids, aabb, pos_prev, xnew, pos_ref, fw, wpow, rm_reason) = PT
    nb_start, nb_j, nb_hist, nb_warm, nb_start2, nb_j2, nb_hist2, nb_warm2, ef, ecode = NL
    gravity_x = fpar[4]
    gravity_y = fpar[5]
    if pblk is None:
        nblk = 1
        _advance_range(0, n, commit, PT, WL, WG, PR, TB, fpar, ipar, hist_dt, gravity_x,
                       gravity_y, bout[0])
    else:
        nblk = pblk
        _advance_par(n, nblk, commit, PT, WL, WG, PR, TB, fpar, ipar, hist_dt, gravity_x,
                     gravity_y, bout)
    ok = True
    nw = 0
    power = 0.0
    for b in range(nblk):
        nw += int(bout[b, 0])
        counters[5] += int(bout[b, 1])
        counters[6] += int(bout[b, 2])
        power += bout[b, 3]
        if bout[b, 4] != 0 and ok:
            ok = False
            counters[10] = FAIL_DEEP_WALL if bout[b, 4] == 4 else FAIL_TUNNEL
            counters[11] = int(bout[b, 5])
            counters[12] = int(bout[b, 6])
    if nw > counters[15]:
        counters[15] = nw
    if ipar[5] != 0:
        fstate[0] += power * fpar[0]
    if pblk is None:
        _pairs_range(0, n, True, PT, NL, TB, fpar, ipar, hist_dt, bout[0])
    else:
        _pairs_par(n, nblk, PT, NL, TB, fpar, ipar, hist_dt, bout)
        _gather_pairs(n, nb_start, nb_j, ef, ecode, frc, trq)
    nc = 0
    for b in range(nblk):
        nc += int(bout[b, 0])
        counters[3] += int(bout[b, 1])
        counters[4] += int(bout[b, 2])
        if bout[b, 3] >= 0 and ok:
            ok = False
            counters[10] = FAIL_DEEP_PAIR
            counters[11] = int(bout[b, 3])
            counters[12] = int(bout[b, 4])
            fstate[1] = bout[b, 5]
    if nc > counters[2]:
        counters[2] = nc
    return ok


@njit(cache=EXT_CACHE, fastmath=FASTMATH)
def _rebuild(n, PT, NL, WL, WG, PR, skin, has_walls, counters):
    """Both neighbour lists at the positions in xnew; False on overflow (live lists untouched)."""
    (pos, th, vel, om, frc, trq, shape, rb, isdisc, mass, inertia, inv_m, inv_i, mat, alive,
     minsemi, ids, aabb, pos_prev, xnew, pos_ref, fw, wpow, rm_reason) = PT
    nb_start, nb_j, nb_hist, nb_warm, nb_start2, nb_j2, nb_hist2, nb_warm2, ef, ecode = NL
    wl_start, wl_w, wl_hist, wl_warm, wl_start2, wl_w2, wl_hist2, wl_warm2, wcode = WL
    wall_kind, wall_params, wall_part, wall_mat, ginfo, gstart, gwall, wall_joint, wall_compliant = WG
    (part_motion, part_center, part_t, part_omega, part_vel, kphi, koff, ppose, pcs, pmoving,
     pose_ref) = PR
    cnt, need = _build_pairs(n, xnew, rb, alive, skin, nb_start, nb_j, nb_hist, nb_warm,
                             nb_start2, nb_j2, nb_hist2, nb_warm2)
    if cnt < 0:
        counters[13] = 1
        counters[14] = need
        return False
    wcnt = 0
    if has_walls:
        wcnt, wneed = _build_walls(n, xnew, rb, alive, skin, wall_kind, wall_params, part_center,
                                   ppose, pcs, ginfo, gstart, gwall, wl_start, wl_w, wl_hist,
                                   wl_warm, wl_start2, wl_w2, wl_hist2, wl_warm2)
        if wcnt < 0:
            counters[13] = 2
            counters[14] = wneed
            return False
    for i in range(n + 1):
        nb_start[i] = nb_start2[i]
    for e in range(cnt):
        nb_j[e] = nb_j2[e]
        nb_hist[e, 0] = nb_hist2[e, 0]
        nb_hist[e, 1] = nb_hist2[e, 1]
        for k in range(nb_warm.shape[1]):
            nb_warm[e, k] = nb_warm2[e, k]
    if has_walls:
        for i in range(n + 1):
            wl_start[i] = wl_start2[i]
        for e in range(wcnt):
            wl_w[e] = wl_w2[e]
            for k in range(3):
                wl_hist[e, k] = wl_hist2[e, k]
            for k in range(wl_warm.shape[1]):
                wl_warm[e, k] = wl_warm2[e, k]
    for i in range(n):
        pos_ref[i, 0] = xnew[i, 0]
        pos_ref[i, 1] = xnew[i, 1]
    for p in range(ppose.shape[0]):
        pose_ref[p, 0] = ppose[p, 0]
        pose_ref[p, 1] = ppose[p, 1]
        pose_ref[p, 2] = ppose[p, 2]
        pose_ref[p, 3] = pcs[p, 0]
        pose_ref[p, 4] = pcs[p, 1]
    counters[1] += 1
    counters[16] = 0
    return True


@njit(cache=EXT_CACHE, fastmath=FASTMATH)
def _run_chunk(nsteps, step0, init, PT, NL, WL, WG, PR, TB, SN, fpar, ipar, counters, fstate,
               blk, bout, pblk):
    """Advance up to nsteps steps from step index step0 (t = step0 dt); no Python per step.

    init = 1: no step; build the lists and compute the forces at the current state (t = 0).
    Returns the number of steps completed. It returns early (counters tell why) on a capacity
    overflow (counters[13] != 0: that step was not started, nothing changed), on a watchdog
    failure (counters[10] != 0: that step was taken and is counted) or when the event buffer is
    nearly full.

    A step: [rebuild if a predicted centre moved > skin / 2] -> pass 1 (kick, drift, boxes,
    gravity + walls) -> pass 2 (pairs) -> part poses for the next step -> pass 3 (second kick
    fused with the next prediction) -> sensors / domain / NaN.

    pblk: None for one thread, else the number of prange blocks (threads > 1). Given None, the
    ``pblk is None`` branches are pruned before typing, so a one-thread run never compiles the
    parallel kernels (about half of the engine's compile time). A constant argument makes Numba
    compile the callee for that value (``Literal`` types): the serial path keeps its constants
    (lo = 0, direct = True: one version in a one-thread run), but `_forces_step`'s ``commit``,
    False at the initial force pass and True in the loop, is a runtime value (``init == 0``), or
    every kernel under it would be compiled twice.
    """
    (pos, th, vel, om, frc, trq, shape, rb, isdisc, mass, inertia, inv_m, inv_i, mat, alive,
     minsemi, ids, aabb, pos_prev, xnew, pos_ref, fw, wpow, rm_reason) = PT
    (part_motion, part_center, part_t, part_omega, part_vel, kphi, koff, ppose, pcs, pmoving,
     pose_ref) = PR
    gravity, domain, sensor_line, sensor_remove, events = SN
    n = pos.shape[0]
    dt = fpar[0]
    skin = fpar[1]
    half2 = 0.25 * skin * skin
    has_moving = ipar[5] != 0
    has_sensors = ipar[6] != 0
    has_walls = ipar[7] != 0
    S = sensor_line.shape[0]
    ecap = events.shape[0]
    if init != 0:
        _parts_at(step0 * dt, part_motion, part_t, part_omega, part_vel, kphi, koff, ppose, pcs)
        for i in range(n):
            xnew[i, 0] = pos[i, 0]
            xnew[i, 1] = pos[i, 1]
        if not _rebuild(n, PT, NL, WL, WG, PR, skin, has_walls, counters):
            return 0
        _forces_step(n, init == 0, PT, NL, WL, WG, PR, TB, fpar, ipar, 0.0, bout, counters, fstate,
                     pblk)  # commit = False
        return 0
    if nsteps <= 0:
        return 0
    _parts_at((step0 + 1) * dt, part_motion, part_t, part_omega, part_vel, kphi, koff, ppose, pcs)
    if pblk is None:
        dmax = _predict_range(0, n, dt, pos, vel, frc, inv_m, alive, xnew, pos_ref,
                              part_center, ppose, pcs, pose_ref, pmoving)
    else:
        dmax = _predict_par(n, pblk, blk, dt, pos, vel, frc, inv_m, alive, xnew, pos_ref,
                            part_center, ppose, pcs, pose_ref, pmoving)
    for k in range(nsteps):
        step = step0 + k
        t0 = step * dt
        if counters[16] != 0 or dmax > half2:
            if not _rebuild(n, PT, NL, WL, WG, PR, skin, has_walls, counters):
                return k
        ok = _forces_step(n, init == 0, PT, NL, WL, WG, PR, TB, fpar, ipar, dt, bout, counters,
                          fstate, pblk)  # commit = True
        if has_moving:
            _parts_at((step + 2) * dt, part_motion, part_t, part_omega, part_vel, kphi, koff,
                      ppose, pcs)
        if pblk is None:
            dmax, clean = _kick_predict_range(0, n, dt, pos, vel, om, frc, trq, inv_m,
                                              inv_i, alive, xnew, pos_ref, part_center, ppose,
                                              pcs, pose_ref, pmoving, th, domain)
        else:
            dmax, clean = _kick_predict_par(n, pblk, blk, dt, pos, vel, om, frc, trq, inv_m,
                                            inv_i, alive, xnew, pos_ref, part_center, ppose, pcs,
                                            pose_ref, pmoving, th, domain)
        counters[0] += 1
        if not ok and (ipar[11] == 0 or counters[10] == FAIL_NAN):
            return k + 1
        # without sensors, a clean screen (all finite, all inside the domain) leaves the
        # end-of-step pass nothing to do: skip its sweep over the seeds
        if has_sensors or not clean:
            if not _end_of_step(n, t0, dt, pos, th, vel, om, pos_prev, alive, ids, rm_reason,
                                domain, sensor_line, sensor_remove, has_sensors, events,
                                counters):
                return k + 1
        if not ok:  # a jam, for the driver to take out (on_jam = "remove")
            return k + 1
        if has_sensors and counters[9] + n * S > ecap:
            return k + 1
    return nsteps


# ============================================================================ set-up
class _Setup:
    """Everything derived once from the Model (validated): per-particle constants, tables,
    wall grids, motion integrals and feature flags."""

    def __init__(self, model: Model):
        if not isinstance(model, Model):
            raise SolverError(f"simulate: expected a solver.model.Model, got {type(model).__name__}")
        m = model
        N = m.n_particles
        self.N = N
        f64 = lambda a, shape=None: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
        shape = f64(m.shape).reshape(-1, 4)
        if shape.shape[0] != N:
            raise SolverError(f"Model.shape: expected (N, 4), got {shape.shape}")
        for name in ("thickness", "mass", "inertia", "theta", "omega", "t_birth"):
            a = np.asarray(getattr(m, name))
            if a.shape != (N,):
                raise SolverError(f"Model.{name}: expected shape ({N},), got {a.shape}")
        for name in ("pos", "vel"):
            a = np.asarray(getattr(m, name))
            if a.shape != (N, 2):
                raise SolverError(f"Model.{name}: expected shape ({N}, 2), got {a.shape}")
        if N and (np.any(shape[:, :2] <= 0) or np.any(shape[:, 2:] <= 1.0)):
            raise SolverError("Model.shape: expected A, B > 0 m and n1, n2 > 1")
        mass = f64(m.mass)
        inertia = f64(m.inertia)
        if N and (np.any(mass <= 0) or np.any(inertia <= 0)):
            raise SolverError("Model.mass / Model.inertia: expected positive values")
        if not (m.dt > 0 and m.duration >= 0 and m.output_interval > 0):
            raise SolverError("Model.dt, duration, output_interval: expected dt > 0, "
                              "duration >= 0, output_interval > 0")
        M = np.asarray(m.kn).shape[0]
        for name in ("kn", "kt", "restitution", "friction", "rolling_friction"):
            if np.asarray(getattr(m, name)).shape != (M, M):
                raise SolverError(f"Model.{name}: expected an (M, M) table, M = {M}")
        mat = np.ascontiguousarray(m.material, dtype=np.int64)
        wmat = np.ascontiguousarray(m.wall_material, dtype=np.int64)
        if (N and (mat.min() < 0 or mat.max() >= M)) or (wmat.size and (wmat.min() < 0 or wmat.max() >= M)):
            raise SolverError(f"Model.material / wall_material: expected indices in [0, {M})")
        if m.normal_law not in (NORMAL_LINEAR, NORMAL_HERTZ, NORMAL_AREA):
            raise SolverError(f"Model.normal_law = {m.normal_law}: expected 0, 1 or 2")
        if m.on_jam not in ("stop", "remove"):
            raise SolverError(f'Model.on_jam = {m.on_jam!r}: expected "stop" or "remove"')
        self.jam_remove = m.on_jam == "remove"
        self.model = m
        self.dt = float(m.dt)
        self.isdisc = ((shape[:, 0] == shape[:, 1]) & (shape[:, 2] == 2.0)
                       & (shape[:, 3] == 2.0)).astype(np.uint8)
        self.discs_only = bool(np.all(self.isdisc == 1))
        from solver.shapes import bounding_radius  # numpy-level wrapper

        rb = np.where(self.isdisc == 1, shape[:, 0],
                      np.asarray(bounding_radius(shape), dtype=np.float64).reshape(-1) if N else 0.0)
        self.props = {
            "shape": shape, "rb": np.ascontiguousarray(rb, dtype=np.float64),
            "isdisc": self.isdisc, "mass": mass, "inertia": inertia, "inv_m": 1.0 / mass,
            "inv_i": 1.0 / inertia, "material": mat,
            "minsemi": np.ascontiguousarray(np.minimum(shape[:, 0], shape[:, 1])),
        }
        # walls and parts
        W = m.n_walls
        self.W = W
        P = int(np.asarray(m.part_motion).shape[0])
        self.P = P
        wall_kind = np.ascontiguousarray(m.wall_kind, dtype=np.int64)
        wall_params = f64(m.wall_params).reshape(-1, 8)
        wall_part = np.ascontiguousarray(m.wall_part, dtype=np.int64)
        if W and (wall_part.min() < 0 or wall_part.max() >= P):
            raise SolverError(f"Model.wall_part: expected part indices in [0, {P})")
        if W and (wall_kind.min() < 0 or wall_kind.max() > 2):
            raise SolverError("Model.wall_kind: expected 0 (segment), 1 (arc) or 2 (elliptic arc)")
        part_motion = np.ascontiguousarray(m.part_motion, dtype=np.int64)
        part_t = f64(m.part_t).reshape(P, -1)
        K = part_t.shape[1]
        part_omega = f64(m.part_omega).reshape(P, K)
        part_vel = f64(m.part_vel).reshape(P, K, 2)
        kphi, koff = prepare_motion(part_motion, part_t, part_omega, part_vel)
        has_wall_of = np.zeros(P, dtype=bool)
        has_wall_of[wall_part] = True
        self.pmoving = ((part_motion != 0) & has_wall_of).astype(np.uint8)
        needs_ext_wall = bool(W and (np.any(wall_kind == 2) or not self.discs_only))
        if needs_ext_wall and not _forces.HAVE_WALL_CONTACT:
            raise SolverError("this scene needs solver.walls._wall_contact (non-disc seeds or "
                              "elliptic-arc walls), which is not available")
        if not self.discs_only and not _forces.HAVE_PP_CONTACT:
            raise SolverError("this scene has non-disc seeds and needs solver.contact._pp_contact,"
                              " which is not available")
        rbmax = float(rb.max()) if N else 1e-3
        self.skin = SKIN_FRACTION * rbmax
        ginfo, gstart, gwall = build_wall_grid(wall_kind, wall_params, wall_part, P,
                                               rbmax + self.skin, 2.0 * rbmax + self.skin)
        # wall ends shared by walls of a part (polyline vertices, CAD T-joints): the joint rule of
        # _wall_rows; per end and neighbour ((neighbour * 2 + its end) << 3) | flags, or -1
        wall_joint = np.full((0, 2, JOINT_MAX), -1, dtype=np.int64)
        if W:
            try:
                joint, jend, jflag = wall_joints(wall_kind, wall_params, wall_part)
            except ValueError as exc:
                raise SolverError(f"Model walls: {exc}") from None
            wall_joint = np.where(joint >= 0, ((2 * joint + jend) << 3) | jflag,
                                  -1).astype(np.int64)
        # compliant parts (brushes, flaps): their contacts skip the deep-overlap / tunnelling watchdogs
        wc = m.wall_compliant
        wall_compliant = (np.zeros(W, dtype=np.uint8) if wc is None
                          else np.ascontiguousarray(wc, dtype=np.uint8))
        if wall_compliant.shape != (W,):
            raise SolverError(f"Model.wall_compliant: expected shape ({W},), got {wall_compliant.shape}")
        self.WG = (wall_kind, wall_params, wall_part, wmat, ginfo, gstart, gwall, wall_joint,
                   wall_compliant)
        # the walls of moving parts as points in their part's frame, for the birth test: a seed
        # is born only where no wall has moved in since the feed's places were checked (t = 0)
        rbmin = float(rb.min()) if N else 1e-3
        self.birth_walls = [(p, _wall_points(wall_kind[wall_part == p], wall_params[wall_part == p],
                                             BIRTH_WALL_SPACING * rbmin))
                            for p in np.flatnonzero(self.pmoving)]
        self.birth_wall_slack = BIRTH_WALL_SPACING * rbmin
        # ... and only where no closed outline of a moving part has swept over the spot since then
        # (a seed placed clear of a wheel's walls can still lie inside its solid body later)
        loops = (_loop_walls(wall_kind, wall_params, joint, self.pmoving[wall_part] == 1) if W
                 else np.zeros(0, dtype=bool))
        self.birth_loops = [(p, _loop_segments(wall_kind[sel], wall_params[sel],
                                               BIRTH_WALL_SPACING * rbmin))
                            for p in np.flatnonzero(self.pmoving)
                            for sel in [(wall_part == p) & loops] if sel.any()]
        self.ppose = np.zeros((P, 6))
        self.pcs = np.zeros((P, 2))
        self.pcs[:, 0] = 1.0
        self.part_center = f64(m.part_center).reshape(P, 2)
        self.PR_static = (part_motion, self.part_center, part_t, part_omega, part_vel, kphi, koff)
        # tables
        e = np.asarray(m.restitution, dtype=np.float64)
        zeta = np.vectorize(lambda v: damping_ratio(float(v)))(e) if M else np.zeros((0, 0))
        self.TB = (f64(m.kn), f64(m.kt), f64(zeta).reshape(M, M), f64(m.friction),
                   f64(m.rolling_friction))
        # features
        used = np.unique(np.concatenate([mat, wmat])) if (N or W) else np.zeros(0, dtype=np.int64)
        self.has_roll = bool(np.any(np.asarray(m.rolling_friction)[np.ix_(used, used)] > 0)) if used.size else False
        S = int(np.asarray(m.sensor_line).reshape(-1, 4).shape[0])
        self.sensor_line = f64(m.sensor_line).reshape(S, 4)
        self.sensor_remove = np.ascontiguousarray(m.sensor_remove, dtype=np.uint8).reshape(S)
        self.S = S
        self.domain = f64(m.domain).reshape(4)
        self.gravity = f64(m.gravity).reshape(2)
        # time step check
        knt = np.asarray(m.kn, dtype=np.float64)
        kn_max = float(knt[np.ix_(used, used)].max()) if used.size else 0.0
        if kn_max > 0 and N:
            if m.normal_law == NORMAL_HERTZ:
                kn_max = hertz_stiffness(kn_max, DEEP_OVERLAP_FRACTION * float(self.props["minsemi"].min()))
            elif m.normal_law == NORMAL_AREA:
                kn_max = area_law_stiffness(shape, kn_max)
            self.dt_limit = check_dt(self.dt, shape, mass, inertia, kn_max)
        else:
            self.dt_limit = math.inf
        self.method_id = 0
        if not self.discs_only:
            from solver.contact import METHOD_IDS

            if m.method not in METHOD_IDS:
                raise SolverError(f"Model.method = {m.method!r}: expected one of {sorted(METHOD_IDS)}")
            self.method_id = int(METHOD_IDS[m.method])
        self.birth_step = np.ceil(np.asarray(m.t_birth, dtype=np.float64) / self.dt - 1e-9).astype(np.int64)
        self.birth_step = np.maximum(self.birth_step, 0)
        self.n_total = int(round(float(m.duration) / self.dt))
        self.frame_every = max(1, int(round(float(m.output_interval) / self.dt)))
        self.fpar = np.array([self.dt, self.skin, DEEP_OVERLAP_FRACTION, float(m.tol),
                              float(self.gravity[0]), float(self.gravity[1])])

    def ipar(self, has_shapes: bool, par: bool, nblk: int) -> np.ndarray:
        m = self.model
        return np.array([
            int(m.normal_law), self.method_id, int(m.max_iter), int(self.discs_only),
            int(self.has_roll), int(bool(np.any(self.pmoving))), int(self.S > 0), int(self.W > 0),
            int(par), int(nblk), int(has_shapes), int(self.jam_remove),
        ], dtype=np.int64)


def _method_names() -> tuple:
    try:
        from solver.contact import METHOD_IDS

        return tuple(METHOD_IDS)
    except Exception:  # noqa: BLE001
        return ()


def _energy(live: Live, g) -> tuple:
    """(kinetic [J], potential -m g.x [J], index of the seed with most kinetic energy)."""
    if live.n == 0:
        return 0.0, 0.0, -1
    ke = 0.5 * live.mass * (live.vel**2).sum(axis=1) + 0.5 * live.inertia * live.omega**2
    pe = -live.mass * (live.pos @ g)
    return float(ke.sum()), float(pe.sum()), int(np.argmax(ke))


def _wall_points(kind, params, spacing: float) -> np.ndarray:
    """(K, 2) [m] points along walls (solver.model rows) at most `spacing` apart along each curve,
    both ends included: a point's distance to the walls is within spacing / 2 of the sampled one."""
    pts = [np.zeros((0, 2))]
    for k, q in zip(kind, params):
        if k == 0:
            length = math.hypot(q[2] - q[0], q[3] - q[1])
            t = np.linspace(0.0, 1.0, max(2, int(math.ceil(length / spacing)) + 1))
            pts.append(np.column_stack([q[0] + t * (q[2] - q[0]), q[1] + t * (q[3] - q[1])]))
        elif k == 1:
            a0, a1 = q[3], q[4]
            span = (a1 - a0) % (2.0 * math.pi) or 2.0 * math.pi
            a = a0 + np.linspace(0.0, span, max(2, int(math.ceil(q[2] * span / spacing)) + 1))
            pts.append(np.column_stack([q[0] + q[2] * np.cos(a), q[1] + q[2] * np.sin(a)]))
        else:
            mx, my, ratio = q[2], q[3], q[4]
            t0, t1 = q[5], q[6]
            span = (t1 - t0) % (2.0 * math.pi) or 2.0 * math.pi
            big = math.hypot(mx, my)  # the longest way round per radian
            t = t0 + np.linspace(0.0, span, max(2, int(math.ceil(big * span / spacing)) + 1))
            c, s = np.cos(t), np.sin(t)
            pts.append(np.column_stack([q[0] + mx * c - ratio * my * s, q[1] + my * c + ratio * mx * s]))
    return np.concatenate(pts)


def _loop_walls(kind, params, joint, among) -> np.ndarray:
    """(W,) bool: the walls of `among` on simple closed outlines. First the 2-core of the joint
    graph: a wall is pruned while one of its ends has no neighbour left (a tail; a full circle or
    ellipse has no ends and stays). Then a wall with an end where three or more of what is left
    meet (a spoke across a rim) is left out, and the rest pruned again: the even-odd count would
    take the spoke for an outline, so such a part is only tested by its walls, as before.
    kind (W,), params (W, 8): as in `solver.model`; joint (W, 2, JOINT_MAX) int64: the neighbours
    of `solver.walls.wall_joints`, -1 as padding; among (W,) bool: the walls to sort."""
    closed = full_curves(kind, params)

    def core(keep):
        def loose(w) -> bool:  # an end with no neighbour left
            if closed[w]:
                return False
            return any(not any(keep[v] for v in joint[w, e] if v >= 0) for e in (0, 1))

        todo = [int(w) for w in np.flatnonzero(keep)]
        while todo:
            w = todo.pop()
            if keep[w] and loose(w):
                keep[w] = False
                todo.extend(int(v) for v in joint[w].ravel() if v >= 0 and keep[v])
        return keep

    keep = core(np.asarray(among, dtype=bool).copy())
    branch = np.array([keep[w] and any(sum(1 for v in joint[w, e] if v >= 0 and keep[v]) > 1
                                       for e in (0, 1)) for w in range(len(kind))], dtype=bool)
    if branch.any():
        keep = core(keep & ~branch)
    return keep


def _loop_segments(kind, params, spacing: float) -> np.ndarray:
    """(K, 4) [m] chords x0, y0, x1, y1 of the walls sampled at `spacing` (`_wall_points`, wall by
    wall), for the even-odd test of `_inside_loops`."""
    out = [np.zeros((0, 4))]
    for k, q in zip(kind, params):
        pts = _wall_points(np.array([k]), q[None, :], spacing)
        out.append(np.column_stack([pts[:-1], pts[1:]]))
    return np.concatenate(out)


def _inside_loops(x, frame, segs) -> bool:
    """Whether world point x [m] lies inside an odd number of the closed outlines sampled as `segs`
    ((K, 4) chords in the part's frame, `_loop_segments`) of a part posed as `frame`."""
    if segs.shape[0] == 0:
        return False
    xl, yl = _to_part_frame(x, frame)
    y0, y1 = segs[:, 1], segs[:, 3]
    cross = (y0 > yl) != (y1 > yl)
    if not cross.any():
        return False
    s = segs[cross]
    xc = s[:, 0] + (yl - s[:, 1]) * (s[:, 2] - s[:, 0]) / (s[:, 3] - s[:, 1])
    return bool(np.count_nonzero(xc > xl) % 2)


def _to_part_frame(x, frame) -> tuple:
    """World point x [m] into a part's frame (`_moving_part_frames`): R(-phi)(x - c - off) + c."""
    c, s, cx, cy, ox, oy = frame
    ux, uy = x[0] - cx - ox, x[1] - cy - oy
    return c * ux + s * uy + cx, -s * ux + c * uy + cy


def _moving_part_frames(setup, t: float, items=None) -> list:
    """[((cos, sin, cx, cy, off_x, off_y), data), ...] of the moving parts at time t [s], for the
    [(part, data), ...] of `items` (default: `setup.birth_walls`, data = the wall points)."""
    m = setup.model
    pose = part_pose(t, m.part_motion, np.asarray(m.part_t).reshape(setup.P, -1),
                     np.asarray(m.part_omega).reshape(setup.P, -1),
                     np.asarray(m.part_vel).reshape(setup.P, -1, 2))
    out = []
    for p, pts in (setup.birth_walls if items is None else items):
        cx, cy = setup.part_center[p]
        out.append(((math.cos(pose[p, 0]), math.sin(pose[p, 0]), cx, cy, pose[p, 1], pose[p, 2]), pts))
    return out


def _near_points(x, frame, pts, r: float) -> bool:
    """Whether world point x [m] lies within r [m] of `pts` (a part's frame, `_moving_part_frames`)."""
    if pts.shape[0] == 0:
        return False
    xl, yl = _to_part_frame(x, frame)
    return bool(((pts[:, 0] - xl) ** 2 + (pts[:, 1] - yl) ** 2).min() < r * r)


# ============================================================================ driver
def simulate(model: Model, *, on_frame=None, on_events=None, max_steps=None, stop=None,
             resume=None, checkpoint_every_frame=True) -> Result:
    """Run the DEM simulation of `model` from t = 0 (or from `resume`) to `model.duration`.

    Args:
        model: solver.model.Model (SI arrays; see its docstring).
        on_frame: callable(Frame) at t = 0, every `output_interval` and at the end (and, for an
            interrupted run, at the stop). Arrays are full-size (original N indexing) copies.
            A resumed run does not repeat the frame of its resume point.
        on_events: callable(list of (time s, particle, sensor, x m, y m, vx m/s, vy m/s,
            direction +1/-1)) with the sensor crossings of each chunk, in step order.
        max_steps: at most this many steps in this call.
        stop: callable() -> bool polled between chunks; True ends the run with status
            "interrupted" after a final frame.
        resume: a `Frame.state` dict from an earlier run of the same model.
        checkpoint_every_frame: attach the state dict to every frame (else only the last one).
    Returns:
        Result(status, message, steps, t_end, counters, timings).
    Raises:
        SolverError: the model is invalid (message names the field) or its dt is above the stable
        limit.
    """
    t_start = time.perf_counter()
    setup = _Setup(model)
    N, P = setup.N, setup.P
    threads = int(model.threads) if int(model.threads) > 0 else int(numba.config.NUMBA_NUM_THREADS)
    threads = max(1, min(threads, int(numba.config.NUMBA_NUM_THREADS)))
    numba.set_num_threads(threads)
    par = threads > 1
    nblk = threads
    g = setup.gravity
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    fstate = np.zeros(4)
    blk = np.zeros(max(nblk, 1))
    bout = np.zeros((max(nblk, 1), 8))
    ppose = setup.ppose
    pcs = setup.pcs
    pose_ref = np.zeros((P, 5))
    pose_ref[:, 3] = 1.0

    # pair rows: the lean disc loop keeps (c_n, spring), other disc scenes only c_n
    if setup.discs_only:
        warm_w = DISC_ROW if int(model.normal_law) == NORMAL_LINEAR else 1
    else:
        warm_w = WARM_SIZE
    if resume is not None:
        st = resume
        step = int(st["step"])
        status = np.asarray(st["status"]).astype(np.int8).copy()
        live = Live.from_state(setup.props, st)
        lists = Lists.from_state(st, warm_w)
        last = {k: np.asarray(st["last_" + k]).copy() for k in ("pos", "theta", "vel", "omega")}
        pose_ref[:] = st["pose_ref"]
        counters[:] = st["counters"]
        fstate[:] = st["fstate"]
        energy = {k: float(st["energy_" + k]) for k in ("ke_in", "pe_in", "pe_out")}
        regrowths = int(st["regrowths"])
        saved = np.asarray(st.get("jam_log", np.zeros((0, JAM_COLS))), dtype=np.float64)
        if saved.shape[1:] == (9,):  # a checkpoint from before the walls were logged: none known
            saved = np.hstack([saved, np.full((saved.shape[0], 2), -1.0)])
        jam_log = [list(map(float, r)) for r in saved]
        init = False
    else:
        step = 0
        status = np.zeros(N, dtype=np.int8)
        last = {"pos": np.array(model.pos, dtype=np.float64).reshape(N, 2),
                "theta": np.array(model.theta, dtype=np.float64).reshape(N),
                "vel": np.array(model.vel, dtype=np.float64).reshape(N, 2),
                "omega": np.array(model.omega, dtype=np.float64).reshape(N)}
        empty = np.zeros(0, dtype=np.int64)
        live = Live(None, setup.props, empty, np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)),
                    np.zeros(0), np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)))
        lists = Lists(0, 64, 64, warm_w)
        energy = {"ke_in": 0.0, "pe_in": 0.0, "pe_out": 0.0}
        regrowths = 0
        jam_log = []  # rows of JAM_COLS: see _jam_dict
        init = True
    floor_e = float(np.sum(setup.props["mass"] * np.linalg.norm(g) * setup.props["rb"])) + 1e-12
    ecap0 = 1024

    def tuples(live, lists, events):
        PT = (live.pos, live.theta, live.vel, live.omega, live.force, live.torque, live.shape,
              live.rb, live.isdisc, live.mass, live.inertia, live.inv_m, live.inv_i, live.mat,
              live.alive, live.minsemi, live.ids, live.aabb, live.pos_prev, live.xnew,
              live.pos_ref, live.fw, live.wpow, live.rm_reason)
        NL = (lists.nb_start, lists.nb_j, lists.nb_hist, lists.nb_warm, lists.nb_start2,
              lists.nb_j2, lists.nb_hist2, lists.nb_warm2, lists.ef, lists.ecode)
        WL = (lists.wl_start, lists.wl_w, lists.wl_hist, lists.wl_warm, lists.wl_start2,
              lists.wl_w2, lists.wl_hist2, lists.wl_warm2, lists.wcode)
        PR = setup.PR_static + (ppose, pcs, setup.pmoving, pose_ref)
        SN = (setup.gravity, setup.domain, setup.sensor_line, setup.sensor_remove, events)
        return PT, NL, WL, PR, SN

    def call(nsteps, init_flag, live, lists):
        has_shapes = bool(np.any(live.isdisc == 0))
        events = np.zeros((max(ecap0, 2 * live.n * setup.S), EV_COLS))
        counters[9] = 0
        PT, NL, WL, PR, SN = tuples(live, lists, events)
        done = _run_chunk(nsteps, step, int(init_flag), PT, NL, WL, setup.WG, PR, setup.TB, SN,
                          setup.fpar, setup.ipar(has_shapes, par, nblk), counters, fstate, blk, bout,
                          nblk if par else None)
        return int(done), events[: counters[9]].copy()

    # compile (a zero-step call), timed apart from the loop
    t_c = time.perf_counter()
    call(0, False, live, lists)
    compile_s = time.perf_counter() - t_c

    def births(live, lists, step):
        """Insert the seeds due at this step whose birth spot is free; returns (live, lists)."""
        due = np.nonzero((status == STATUS_UNBORN) & (setup.birth_step <= step))[0]
        if due.size == 0:
            return live, lists
        lag = step - setup.birth_step[due]
        due = due[(lag == 0) | (lag % BIRTH_RETRY_STEPS == 0)]
        if due.size == 0:
            return live, lists
        rb = setup.props["rb"]
        shp = setup.props["shape"]
        isd = setup.isdisc
        keep_alive = live.alive == 1
        occ_pos = live.pos[keep_alive]
        occ_th = live.theta[keep_alive]
        occ_rb = live.rb[keep_alive]
        occ_shape = live.shape[keep_alive]
        occ_disc = live.isdisc[keep_alive]
        new = []
        moved = _moving_part_frames(setup, step * setup.dt) if setup.birth_walls and step > 0 else ()
        swept = (list(zip(_moving_part_frames(setup, 0.0, setup.birth_loops),
                          _moving_part_frames(setup, step * setup.dt, setup.birth_loops)))
                 if setup.birth_loops and step > 0 else ())
        for i in due:
            p = last["pos"][i]
            if any(_near_points(p, frame, pts, rb[i] + setup.birth_wall_slack)
                   for frame, pts in moved):
                continue  # a moving part's wall is where it would be born: wait, as for a seed
            if any(_inside_loops(p, f0, segs) != _inside_loops(p, f1, segs)
                   for (f0, segs), (f1, _) in swept):
                continue  # a moving outline has swept over the spot since t = 0: inside its body
            if step > 0 and occ_pos.shape[0]:
                d = np.hypot(occ_pos[:, 0] - p[0], occ_pos[:, 1] - p[1])
                near = np.nonzero(d < occ_rb + rb[i])[0]
                if near.size and isd[i] and np.all(occ_disc[near] == 1):
                    if np.any(d[near] < occ_rb[near] + rb[i]):
                        continue
                elif near.size:
                    from solver.contact import contact_batch

                    k = near.size
                    pose_i = np.tile([p[0], p[1], last["theta"][i]], (k, 1))
                    pose_j = np.column_stack([occ_pos[near], occ_th[near]])
                    res = contact_batch(pose_i, np.tile(shp[i], (k, 1)), pose_j, occ_shape[near],
                                        method="mtd" if "mtd" in _method_names() else setup.model.method)
                    if np.any(np.asarray(res[0]) > 0):
                        continue
            new.append(i)
            occ_pos = np.vstack([occ_pos, p[None, :]])
            occ_th = np.append(occ_th, last["theta"][i])
            occ_rb = np.append(occ_rb, rb[i])
            occ_shape = np.vstack([occ_shape, shp[i][None, :]])
            occ_disc = np.append(occ_disc, isd[i])
        if not new:
            return live, lists
        new = np.array(new, dtype=np.int64)
        keep = live.alive == 1
        m_ = setup.props["mass"][new]
        force = m_[:, None] * g[None, :]
        live2 = live.select(keep).append(new, last["pos"][new], last["theta"][new],
                                         last["vel"][new], last["omega"][new], force)
        lists2 = lists.remap(keep, live2.n)
        status[new] = STATUS_ALIVE
        ke = 0.5 * m_ * (last["vel"][new] ** 2).sum(axis=1) + 0.5 * setup.props["inertia"][new] * last["omega"][new] ** 2
        energy["ke_in"] += float(ke.sum())
        energy["pe_in"] += float((-m_ * (last["pos"][new] @ g)).sum())
        counters[16] = 1
        return live2, lists2

    def compact(live, lists):
        rm = live.rm_reason != 0
        if not np.any(rm):
            return live, lists
        gone = live.ids[rm]
        why = live.rm_reason[rm]
        status[gone[why == 1]] = STATUS_REMOVED_SENSOR
        status[gone[why == 2]] = STATUS_LEFT_DOMAIN
        status[gone[why == 3]] = STATUS_JAMMED
        for k, arr in (("pos", live.pos), ("theta", live.theta), ("vel", live.vel), ("omega", live.omega)):
            last[k][gone] = arr[rm]
        energy["pe_out"] += float((-live.mass[rm] * (live.pos[rm] @ g)).sum())
        keep = ~rm
        return live.select(keep), lists.remap(keep, int(keep.sum()))

    def snapshot(live, lists):
        st = {"step": np.int64(step), "t": np.float64(step * setup.dt), "status": status.copy(),
              "pose_ref": pose_ref.copy(), "counters": counters.copy(), "fstate": fstate.copy(),
              "regrowths": np.int64(regrowths),
              "jam_log": np.array(jam_log, dtype=np.float64).reshape(-1, JAM_COLS)}
        for k in last:
            st["last_" + k] = last[k].copy()
        for k, v in energy.items():
            st["energy_" + k] = np.float64(v)
        st.update(live.to_state())
        st.update(lists.to_state())
        return st

    def emit(live, lists, final=False):
        if on_frame is None:
            return
        for k, arr in (("pos", live.pos), ("theta", live.theta), ("vel", live.vel), ("omega", live.omega)):
            last[k][live.ids] = arr
        t = step * setup.dt
        pp = np.zeros((P, 6))
        ms, mc, mt, mo, mv, kphi, koff = setup.PR_static
        for p in range(P):
            _part_pose(t, int(ms[p]), mt[p], mo[p], mv[p], kphi[p], koff[p], pp[p])
        state = snapshot(live, lists) if (checkpoint_every_frame or final) else None
        on_frame(Frame(t=t, pos=last["pos"].copy(), theta=last["theta"].copy(),
                       vel=last["vel"].copy(), omega=last["omega"].copy(),
                       alive=status == STATUS_ALIVE, part_angle=pp[:, 0].copy(),
                       part_offset=pp[:, 1:3].copy(), state=state))

    def touched_parts(i, lists) -> list:
        """The parts live seed i touched at the last step, as (part, a wall of it in contact)
        pairs in ascending part index."""
        parts = {}
        if lists is None or not (0 <= i < lists.n):
            return []
        wp = np.asarray(setup.model.wall_part)
        for e in range(int(lists.wl_start[i]), int(lists.wl_start[i + 1])):
            if lists.wcode[e] in (1, 2, 4, 5):
                w = int(lists.wl_w[e])
                parts.setdefault(int(wp[w]), w)
        return sorted(parts.items())

    def fail_message(live, lists=None, hint=True) -> str:
        code = int(counters[10])
        i = int(counters[11])
        t = step * setup.dt
        oid = int(live.ids[i]) if 0 <= i < live.n else -1
        # where the seed was: the designer looks there in the drawing (mm, its usual unit)
        at = (f", at ({live.pos[i, 0] * 1e3:.2f}, {live.pos[i, 1] * 1e3:.2f}) mm"
              if 0 <= i < live.n else "")
        why = ""
        if hint and code in (FAIL_DEEP_PAIR, FAIL_DEEP_WALL, FAIL_TUNNEL):
            touched = touched_parts(i, lists)
            parts = [_part_label(setup.model, p, w) for p, w in touched]
            moving = [name for (p, _), name in zip(touched, parts) if setup.pmoving[p]]
            if len(parts) >= 2:
                why = (f" (caught between {parts[0]} and {parts[1]}: a gap of the drawing "
                       f"narrower than the seed there; [run] on_jam = \"remove\" takes such seeds "
                       f"out as jammed and goes on)")
            elif moving:
                why = (f" (pressed against the moving part {moving[0]}, likely by other seeds: a "
                       f"jam, unless dt is too large or the stiffness too low for these speeds; "
                       f"[run] on_jam = \"remove\" takes such seeds out as jammed and goes on)")
        if code == FAIL_NAN:
            return (f"seed {oid}: non-finite position or velocity at t = {t:.6g} s"
                    + (" (dt too large or stiffness too low/high for this scene)" if hint else ""))
        if code == FAIL_DEEP_PAIR:
            j = int(counters[12])
            oj = int(live.ids[j]) if 0 <= j < live.n else -1
            lim = DEEP_OVERLAP_FRACTION * min(live.minsemi[i], live.minsemi[j])
            return (f"seeds {oid} and {oj}: overlap {fstate[1]:.3g} m deeper than "
                    f"{DEEP_OVERLAP_FRACTION:.0%} of the smaller semi-axis ({lim:.3g} m) at "
                    f"t = {t:.6g} s{at}" + (why or (" (dt too large or stiffness too low for these "
                                                  "speeds)" if hint else "")))
        if code == FAIL_DEEP_WALL:
            return (f"seed {oid}: overlap with {_wall_label(setup.model, int(counters[12]))} "
                    f"deeper than {DEEP_OVERLAP_FRACTION:.0%} of its smaller semi-axis at "
                    f"t = {t:.6g} s{at}"
                    + (why or (" (dt too large or wall stiffness too low for these speeds)"
                               if hint else "")))
        if code == FAIL_TUNNEL:
            return (f"seed {oid}: its centre tunnelled through "
                    f"{_wall_label(setup.model, int(counters[12]))} at "
                    f"t = {t:.6g} s{at}" + (why or (" (dt too large or stiffness too low for these "
                                                  "speeds)" if hint else "")))
        return f"unknown failure code {code} at t = {t:.6g} s"

    def take_jam(live, lists) -> str:
        """Take the seed the watchdog named out as jammed (on_jam = "remove"); clears the failure.
        Returns "" or, past the jam limit, the run's failure message."""
        code = int(counters[10])
        i = int(counters[11])
        other = -1
        wall = -1
        if code == FAIL_DEEP_PAIR:
            j = int(counters[12])
            other = int(live.ids[j]) if 0 <= j < live.n else -1
        else:
            wall = int(counters[12])
        detail = fail_message(live, hint=False)
        counters[10:13] = 0
        fstate[1] = 0.0
        if not (0 <= i < live.n) or live.alive[i] == 0:  # gone through a sensor in that very step
            return ""
        # the parts it touched at that step, and a wall of each: what pinched it (the first two,
        # by part index)
        touched = touched_parts(i, lists)[:2] + [(-1, -1), (-1, -1)]
        live.alive[i] = 0
        live.rm_reason[i] = 3
        jam_log.append([float(live.ids[i]), step * setup.dt, float(live.pos[i, 0]),
                        float(live.pos[i, 1]), float(code), float(wall), float(other),
                        float(touched[0][0]), float(touched[1][0]), float(touched[0][1]),
                        float(touched[1][1])])
        born = int(np.sum(status != STATUS_UNBORN))
        if len(jam_log) > max(JAM_MIN, JAM_LIMIT * born):
            return (f"{len(jam_log)} of the {born} seeds fed jammed (more than {JAM_LIMIT:.0%}): "
                    f"the stiffness is likely too low or dt too large for these speeds, or a gap "
                    f"of the drawing is narrower than a seed; the last: {detail}")
        return ""

    t_loop = time.perf_counter()
    c_loop = time.process_time()
    result_status, message = "finished", ""
    end_step = setup.n_total if max_steps is None else min(setup.n_total, step + int(max_steps))
    fe = setup.frame_every
    last_emitted = -1

    if init:
        live, lists = births(live, lists, 0)
        while True:
            counters[13] = 0
            call(0, True, live, lists)
            if counters[13] == 1:
                lists.grow_pairs(int(counters[14]))
                regrowths += 1
                continue
            if counters[13] == 2:
                lists.grow_walls(int(counters[14]))
                regrowths += 1
                continue
            break
        counters[16] = 0
        if counters[10] != 0:
            return Result("failed", fail_message(live), step, 0.0,
                          dict(_public(counters, status), overflow_regrowths=regrowths),
                          {"compile_s": compile_s, "loop_s": 0.0,
                           "total_s": time.perf_counter() - t_start})
        emit(live, lists)
        last_emitted = 0

    while step < end_step:
        if stop is not None and stop():
            result_status, message = "interrupted", f"interrupted at t = {step * setup.dt:.6g} s"
            break
        live, lists = births(live, lists, step)
        nxt = min((step // fe + 1) * fe, end_step, step + MAX_CHUNK_STEPS)
        unborn = np.nonzero(status == STATUS_UNBORN)[0]
        if unborn.size:
            bs = setup.birth_step[unborn]
            future = bs[bs > step]
            cand = [int(future.min())] if future.size else []
            waiting = bs[bs <= step]
            if waiting.size:
                lag = step - waiting
                cand.append(int((step + (BIRTH_RETRY_STEPS - lag % BIRTH_RETRY_STEPS)).min()))
            if cand:
                nxt = min(nxt, min(cand))
        counters[13] = 0
        done, ev = call(nxt - step, False, live, lists)
        step += done
        if ev.shape[0] and on_events is not None:
            on_events([(float(r[0]), int(r[1]), int(r[2]), float(r[3]), float(r[4]), float(r[5]),
                        float(r[6]), int(r[7])) for r in ev])
        if counters[13] != 0:
            if counters[13] == 1:
                lists.grow_pairs(int(counters[14]))
            else:
                lists.grow_walls(int(counters[14]))
            regrowths += 1
            counters[13] = 0
            continue
        if counters[10] != 0:
            if setup.jam_remove and counters[10] != FAIL_NAN:
                message = take_jam(live, lists)
                if message:
                    result_status = "failed"
                    live, lists = compact(live, lists)
                    break
            else:
                result_status, message = "failed", fail_message(live, lists)
                break
        live, lists = compact(live, lists)
        ke, pe, imax = _energy(live, g)
        budget = energy["ke_in"] + max(0.0, energy["pe_in"] - pe - energy["pe_out"]) + max(0.0, fstate[0])
        if ke > ENERGY_BLOWUP_FACTOR * budget + floor_e:
            result_status = "failed"
            message = (f"seed {int(live.ids[imax])}: kinetic energy {ke:.3g} J is more than "
                       f"{ENERGY_BLOWUP_FACTOR:.0f}x the energy put in ({budget:.3g} J) at "
                       f"t = {step * setup.dt:.6g} s (dt too large or stiffness too low/high)")
            break
        if step % fe == 0 or step == end_step:
            emit(live, lists, final=(step == end_step))
            last_emitted = step
    if result_status == "finished" and step < setup.n_total:
        more = f" more ({step} in all)" if resume is not None else ""  # counted from the resume
        message = (f"stopped after max_steps = {int(max_steps)} steps{more} at "
                   f"t = {step * setup.dt:.6g} s")
    if result_status == "interrupted" and last_emitted != step:
        emit(live, lists, final=True)
    loop_s = time.perf_counter() - t_loop
    loop_cpu_s = time.process_time() - c_loop
    out_counters = _public(counters, status)
    out_counters["overflow_regrowths"] = int(regrowths)
    return Result(result_status, message, step, step * setup.dt, out_counters,
                  {"compile_s": compile_s, "loop_s": loop_s, "loop_cpu_s": loop_cpu_s,
                   "total_s": time.perf_counter() - t_start, "threads": threads},
                  tuple(_jam_dict(r, model) for r in jam_log))


def _wall_drawn(model, w: int) -> str:
    """Where wall w was drawn ("LINE 2F on layer GUARD", ``Model.wall_names``), or ""."""
    names = tuple(model.wall_names)
    return str(names[w]) if 0 <= w < len(names) else ""


def _wall_label(model, w: int) -> str:
    """"wall 73", or "wall 73 (LINE 2F on layer GUARD)" when the model knows where it was drawn."""
    drawn = _wall_drawn(model, w)
    return f"wall {w} ({drawn})" if drawn else f"wall {w}"


def _part_label(model, p: int, w: int = -1) -> str:
    """"'casing'", or "'casing' (LINE 58 on layer HOPPER)" with where its wall w was drawn."""
    names = tuple(model.part_names)
    name = repr(names[p]) if 0 <= p < len(names) else f"part {p}"
    drawn = _wall_drawn(model, w)
    return f"{name} ({drawn})" if drawn else name


def _jam_dict(row, model) -> dict:
    """One `Result.jams` entry from a jam-log row of JAM_COLS [seed, t, x, y, cause, wall, other
    seed, part, part, wall of the first part, wall of the second] (the parts it touched then and
    a wall of each in contact, -1 for none)."""
    seed, t, x, y, code, wall, other, p0, p1, w0, w1 = row
    cause = {FAIL_DEEP_PAIR: "seed", FAIL_DEEP_WALL: "wall", FAIL_TUNNEL: "tunnel"}.get(int(code), "?")
    w = int(wall)
    where = ""
    if w >= 0:
        p = int(np.asarray(model.wall_part)[w]) if w < model.n_walls else -1
        names = tuple(model.part_names)
        drawn = _wall_drawn(model, w)
        where = (f" part {names[p]!r} (wall {w}{', ' + drawn if drawn else ''})"
                 if 0 <= p < len(names) else f" {_wall_label(model, w)}")
    what = {"seed": f"pressed into seed {int(other)} deeper than {DEEP_OVERLAP_FRACTION:.0%} of "
                    f"the smaller semi-axis",
            "wall": f"pressed into{where} deeper than {DEEP_OVERLAP_FRACTION:.0%} of its smaller "
                    f"semi-axis",
            "tunnel": f"pushed through{where}"}.get(cause, "jammed")
    names = tuple(model.part_names)
    touched = [names[int(p)] if int(p) < len(names) else f"part {int(p)}" for p in (p0, p1) if p >= 0]
    msg = f"seed {int(seed)} jammed at t = {t:.6g} s at ({x * 1e3:.2f}, {y * 1e3:.2f}) mm: {what}"
    if len(touched) == 2:
        kind = JAM_PINCH
        msg += (f", caught between {_part_label(model, int(p0), int(w0))} and "
                f"{_part_label(model, int(p1), int(w1))}")
    elif len(touched) == 1:
        kind = JAM_PRESSED
        msg += (f", pressed against {_part_label(model, int(p0), int(w0))} by other seeds (no "
                f"second part touched it)")
    else:
        kind = JAM_SEEDS
        msg += ", squeezed between seeds (no part touched it)"
    return {"seed": int(seed), "t": float(t), "x": float(x), "y": float(y), "cause": cause,
            "wall": w, "other": int(other), "parts": touched, "kind": kind, "message": msg}


def _public(counters, status) -> dict:
    out = {name: int(counters[k]) for k, name in enumerate(COUNTER_NAMES) if not name.startswith("_")}
    out["born"] = int(np.sum(status != STATUS_UNBORN))
    out["alive"] = int(np.sum(status == STATUS_ALIVE))
    out["removed_sensor"] = int(np.sum(status == STATUS_REMOVED_SENSOR))
    out["left_domain"] = int(np.sum(status == STATUS_LEFT_DOMAIN))
    out["jammed"] = int(np.sum(status == STATUS_JAMMED))
    return out
