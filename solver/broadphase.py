"""Broad phase: cell grid + Verlet skin for particle pairs, walls binned once per part.

Particle pairs. Every particle has a bounding radius rb (exact circumradius of its superellipse,
`solver.shapes._bounding_radius`). The neighbour list holds the pairs i < j with
|c_i - c_j| < rb_i + rb_j + skin, found with a cell grid of cell size 2 max(rb) + skin over the
live particles' extent (counting sort, stable, so row order is deterministic). Because the test
uses bounding CIRCLES, a rotation can never make a seed's box grow past the skin: the list stays
valid until some centre has moved more than skin / 2 from where it was at the build (elongated
seeds are safe by construction; the price is a few more candidate pairs than a box test would
give). Before any narrow phase the engine applies the paper's exact bounding-rectangle test
(`solver.shapes._aabb_half` of both rotated seeds) every step.

Walls. Each part's walls are binned ONCE, in the part's own frame (the world frame at t = 0), on
a uniform grid (`build_wall_grid`, Python/numpy at set-up): wall w is registered in every cell
whose rectangle comes within `margin` = max(rb) + skin of the wall curve (segment distance,
annulus test for arcs, box test for elliptic arcs). At a rebuild each particle is transformed into
the frame of each part (x_local = R(-phi)(x - c - offset) + c), its cell looked up, and the
candidates kept whose curve lies within rb_i + skin of its centre. For a moving part the list is
valid while the particle's displacement IN THE PART FRAME stays below skin / 2, which the engine
checks every step alongside the world displacement.

Lists are CSR: `start (n + 1,)`, `j (cap,)` (or `w (cap,)`) with per-entry contact history that
is carried across rebuilds by matching (i, j) / (i, w) in the old row (rows are short, so a linear
search). Capacity is fixed; a build that would exceed it writes nothing to the live arrays and
returns the needed size (the engine regrows x1.5 and reruns the step).

Glossary as in `solver/state.py`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from solver._jit import CACHE, FASTMATH
from solver.model import WALL_ARC, WALL_ELLIPSE_ARC, WALL_SEGMENT

__all__ = [
    "build_wall_grid",
    "wall_bbox_np",
    "pair_list_naive",
    "_build_pairs",
    "_build_walls",
    "_seg_closest",
    "_arc_closest",
    "_wall_distance",
]

_TWO_PI = 2.0 * math.pi


# ----------------------------------------------------------------------------- wall geometry
@njit(cache=CACHE, fastmath=FASTMATH)
def _seg_closest(x, y, x0, y0, x1, y1):
    """Closest point of segment (x0, y0)-(x1, y1) to (x, y): (qx, qy, s) with s in [0, 1]."""
    ex = x1 - x0
    ey = y1 - y0
    l2 = ex * ex + ey * ey
    s = 0.0
    if l2 > 0.0:
        s = ((x - x0) * ex + (y - y0) * ey) / l2
        if s < 0.0:
            s = 0.0
        elif s > 1.0:
            s = 1.0
    return x0 + s * ex, y0 + s * ey, s


@njit(cache=CACHE, fastmath=FASTMATH)
def _angle_in_span(a, a0, a1):
    """True if angle a [rad] lies on the CCW span a0 -> a1 (a1 - a0 in (0, 2 pi])."""
    d = (a - a0) % _TWO_PI
    return d <= (a1 - a0)


@njit(cache=CACHE, fastmath=FASTMATH)
def _arc_closest(x, y, cx, cy, r, a0, a1):
    """Closest point of the circular arc (centre, radius r, CCW a0 -> a1) to (x, y).

    Returns (qx, qy, interior): interior is True when the foot lies inside the span (not an end).
    """
    dx = x - cx
    dy = y - cy
    a = math.atan2(dy, dx)
    if _angle_in_span(a, a0, a1):
        d = math.sqrt(dx * dx + dy * dy)
        if d > 0.0:
            return cx + r * dx / d, cy + r * dy / d, True
        return cx + r * math.cos(a0), cy + r * math.sin(a0), True
    ex0 = cx + r * math.cos(a0)
    ey0 = cy + r * math.sin(a0)
    ex1 = cx + r * math.cos(a1)
    ey1 = cy + r * math.sin(a1)
    d0 = (x - ex0) ** 2 + (y - ey0) ** 2
    d1 = (x - ex1) ** 2 + (y - ey1) ** 2
    if d0 <= d1:
        return ex0, ey0, False
    return ex1, ey1, False


@njit(cache=CACHE, fastmath=FASTMATH)
def _ellipse_box_distance(x, y, params):
    """Lower bound of the distance from (x, y) to an elliptic arc: distance to its full box."""
    cx = params[0]
    cy = params[1]
    mx = params[2]
    my = params[3]
    ratio = params[4]
    hx = math.sqrt(mx * mx + (ratio * my) ** 2)
    hy = math.sqrt(my * my + (ratio * mx) ** 2)
    ddx = max(abs(x - cx) - hx, 0.0)
    ddy = max(abs(y - cy) - hy, 0.0)
    # inside the box: the curve may still be far (centre of a big ellipse): bound by the
    # distance to the annulus between the minor and major radii
    if ddx == 0.0 and ddy == 0.0:
        rmaj = math.sqrt(mx * mx + my * my)
        rmin = ratio * rmaj
        d = math.sqrt((x - cx) ** 2 + (y - cy) ** 2)
        if d < rmin:
            return rmin - d
        if d > rmaj:
            return d - rmaj
        return 0.0
    return math.sqrt(ddx * ddx + ddy * ddy)


@njit(cache=CACHE, fastmath=FASTMATH)
def _wall_distance(x, y, kind, params):
    """Distance [m] from (x, y) to the wall curve (exact for segments and arcs, a lower bound for
    elliptic arcs), in the wall's own frame."""
    if kind == 0:
        qx, qy, s = _seg_closest(x, y, params[0], params[1], params[2], params[3])
        return math.sqrt((x - qx) ** 2 + (y - qy) ** 2)
    if kind == 1:
        qx, qy, inside = _arc_closest(x, y, params[0], params[1], params[2], params[3], params[4])
        return math.sqrt((x - qx) ** 2 + (y - qy) ** 2)
    return _ellipse_box_distance(x, y, params)


def wall_bbox_np(kind: int, params) -> tuple:
    """Box (xmin, ymin, xmax, ymax) [m] of one wall curve (exact for segments and arcs; the full
    ellipse box for elliptic arcs), in the wall's frame."""
    p = np.asarray(params, dtype=np.float64)
    if kind == WALL_SEGMENT:
        return (min(p[0], p[2]), min(p[1], p[3]), max(p[0], p[2]), max(p[1], p[3]))
    if kind == WALL_ARC:
        cx, cy, r, a0, a1 = p[:5]
        pts = [(cx + r * math.cos(a0), cy + r * math.sin(a0)), (cx + r * math.cos(a1), cy + r * math.sin(a1))]
        k0 = math.ceil(a0 / (0.5 * math.pi))
        k = k0
        while k * 0.5 * math.pi <= a1 + 1e-15:
            a = k * 0.5 * math.pi
            pts.append((cx + r * math.cos(a), cy + r * math.sin(a)))
            k += 1
        xs = [q[0] for q in pts]
        ys = [q[1] for q in pts]
        return (min(xs), min(ys), max(xs), max(ys))
    if kind == WALL_ELLIPSE_ARC:
        cx, cy, mx, my, ratio = p[:5]
        hx = math.hypot(mx, ratio * my)
        hy = math.hypot(my, ratio * mx)
        return (cx - hx, cy - hy, cx + hx, cy + hy)
    raise ValueError(f"wall kind {kind}: expected 0 (segment), 1 (arc) or 2 (elliptic arc)")


def build_wall_grid(wall_kind, wall_params, wall_part, n_parts: int, margin: float, cell: float):
    """Bin every part's walls once, in the part's own frame.

    Args:
        wall_kind: (W,) int64; wall_params: (W, 8) float64; wall_part: (W,) int64.
        n_parts: P. margin: [m] registration distance (max bounding radius + skin).
        cell: [m] target cell size (grids are capped at 512 x 512 cells per part).
    Returns:
        (ginfo (P, 6) float64 [x0, y0, cell, nx, ny, offset into gstart],
         gstart (sum(nx ny) + P,) int64 CSR row starts, gwall (E,) int64 wall ids).
        A part without walls has nx = ny = 0.
    """
    W = int(len(wall_kind))
    ginfo = np.zeros((n_parts, 6))
    starts = []
    walls = []
    off = 0
    base = 0
    for p in range(n_parts):
        ws = [w for w in range(W) if int(wall_part[w]) == p]
        if not ws:
            ginfo[p] = (0.0, 0.0, 1.0, 0, 0, off)
            starts.append(np.array([base], dtype=np.int64))
            off += 1
            continue
        boxes = np.array([wall_bbox_np(int(wall_kind[w]), wall_params[w]) for w in ws])
        x0 = boxes[:, 0].min() - margin
        y0 = boxes[:, 1].min() - margin
        x1 = boxes[:, 2].max() + margin
        y1 = boxes[:, 3].max() + margin
        c = max(cell, (x1 - x0) / 512.0, (y1 - y0) / 512.0, 1e-12)
        nx = int(math.floor((x1 - x0) / c)) + 1
        ny = int(math.floor((y1 - y0) / c)) + 1
        cells = [[] for _ in range(nx * ny)]
        half = 0.5 * c * math.sqrt(2.0)
        for k, w in enumerate(ws):
            bx0, by0, bx1, by1 = boxes[k]
            ix0 = max(int(math.floor((bx0 - margin - x0) / c)), 0)
            iy0 = max(int(math.floor((by0 - margin - y0) / c)), 0)
            ix1 = min(int(math.floor((bx1 + margin - x0) / c)), nx - 1)
            iy1 = min(int(math.floor((by1 + margin - y0) / c)), ny - 1)
            for iy in range(iy0, iy1 + 1):
                for ix in range(ix0, ix1 + 1):
                    # distance from the cell centre to the curve, less the half diagonal
                    xc = x0 + (ix + 0.5) * c
                    yc = y0 + (iy + 0.5) * c
                    d = _wall_distance(xc, yc, int(wall_kind[w]), np.ascontiguousarray(wall_params[w], dtype=np.float64))
                    if d - half <= margin:
                        cells[iy * nx + ix].append(w)
        counts = np.array([len(q) for q in cells], dtype=np.int64)
        st = base + np.concatenate([[0], np.cumsum(counts)])
        starts.append(st)
        for q in cells:
            walls.extend(q)
        base = int(st[-1])
        ginfo[p] = (x0, y0, c, nx, ny, off)
        off += nx * ny + 1
    gstart = np.concatenate(starts).astype(np.int64) if starts else np.zeros(1, dtype=np.int64)
    gwall = np.array(walls, dtype=np.int64)
    return ginfo, gstart, gwall


# ----------------------------------------------------------------------------- pair list
@njit(cache=CACHE, fastmath=FASTMATH)
def _build_pairs(n, pos, rb, alive, skin, ostart, oj, ohist, owarm, nstart, nj, nhist, nwarm):
    """Build the half neighbour list of live particles into (nstart, nj, nhist, nwarm).

    Args:
        n: live count; pos (n, 2) [m] positions to build at; rb (n,) [m]; alive (n,) uint8;
        skin [m]; ostart (n + 1,), oj (cap,), ohist (cap, 2), owarm (cap, W): the current list
        (history is copied for pairs that stay); nstart, nj, nhist, nwarm: output, capacity
        nj.shape[0].
    Returns:
        (count, needed): count entries written, or count = -1 and needed = the size required when
        the capacity is too small (then nothing useful is written).
    """
    cap = nj.shape[0]
    if n == 0:
        nstart[0] = 0
        return 0, 0
    xmin = 1e300
    ymin = 1e300
    xmax = -1e300
    ymax = -1e300
    rmax = 0.0
    for i in range(n):
        if alive[i] == 0:
            continue
        x = pos[i, 0]
        y = pos[i, 1]
        if x < xmin:
            xmin = x
        if x > xmax:
            xmax = x
        if y < ymin:
            ymin = y
        if y > ymax:
            ymax = y
        if rb[i] > rmax:
            rmax = rb[i]
    if xmax < xmin:
        for i in range(n + 1):
            nstart[i] = 0
        return 0, 0
    cell = 2.0 * rmax + skin
    # cap the grid at ~4 n + 64 cells: a seed far from the rest enlarges the cells, not memory
    ncmax = 4 * n + 64
    while True:
        ncx = int((xmax - xmin) / cell) + 1
        ncy = int((ymax - ymin) / cell) + 1
        if ncx * ncy <= ncmax:
            break
        cell *= 1.5
    ncell = ncx * ncy
    cstart = np.zeros(ncell + 1, dtype=np.int64)
    cid = np.empty(n, dtype=np.int64)
    for i in range(n):
        if alive[i] == 0:
            cid[i] = -1
            continue
        cx = int((pos[i, 0] - xmin) / cell)
        cy = int((pos[i, 1] - ymin) / cell)
        c = cy * ncx + cx
        cid[i] = c
        cstart[c + 1] += 1
    for c in range(ncell):
        cstart[c + 1] += cstart[c]
    fill = cstart[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = cid[i]
        if c >= 0:
            order[fill[c]] = i
            fill[c] += 1
    count = 0
    for i in range(n):
        nstart[i] = min(count, cap)
        c = cid[i]
        if c < 0:
            continue
        cx = c % ncx
        cy = c // ncx
        xi = pos[i, 0]
        yi = pos[i, 1]
        ri = rb[i] + skin
        o0 = ostart[i]
        o1 = ostart[i + 1]
        for gy in range(max(cy - 1, 0), min(cy + 2, ncy)):
            for gx in range(max(cx - 1, 0), min(cx + 2, ncx)):
                g = gy * ncx + gx
                for q in range(cstart[g], cstart[g + 1]):
                    j = order[q]
                    if j <= i:
                        continue
                    dx = pos[j, 0] - xi
                    dy = pos[j, 1] - yi
                    rr = ri + rb[j]
                    if dx * dx + dy * dy >= rr * rr:
                        continue
                    if count < cap:
                        nj[count] = j
                        found = -1
                        for e in range(o0, o1):
                            if oj[e] == j:
                                found = e
                                break
                        if found >= 0:
                            nhist[count, 0] = ohist[found, 0]
                            nhist[count, 1] = ohist[found, 1]
                            for k in range(nwarm.shape[1]):
                                nwarm[count, k] = owarm[found, k]
                        else:
                            nhist[count, 0] = 0.0
                            nhist[count, 1] = 0.0
                            for k in range(nwarm.shape[1]):
                                nwarm[count, k] = 0.0
                    count += 1
    nstart[n] = min(count, cap)
    if count > cap:
        return -1, count
    return count, count


def pair_list_naive(pos, rb, skin):
    """O(N^2) reference: sorted (i, j) pairs with i < j and |c_i - c_j| < rb_i + rb_j + skin."""
    pos = np.asarray(pos, dtype=np.float64)
    out = []
    for i in range(len(pos)):
        for j in range(i + 1, len(pos)):
            if np.hypot(*(pos[j] - pos[i])) < rb[i] + rb[j] + skin:
                out.append((i, j))
    return out


# ----------------------------------------------------------------------------- wall list
@njit(cache=CACHE, fastmath=FASTMATH)
def _build_walls(n, pos, rb, alive, skin, wall_kind, wall_params, part_center, ppose, pcs,
                 ginfo, gstart, gwall, ostart, ow, ohist, owarm, nstart, nw, nhist, nwarm):
    """Build the particle-wall candidate list (rows per particle, walls of every part).

    Args:
        pos (n, 2) [m] world positions to build at; rb (n,) [m]; alive (n,) uint8; skin [m];
        wall_kind (W,), wall_params (W, 8); part_center (P, 2) [m]; ppose (P, 6) part poses
        [phi, off_x, off_y, w, v_x, v_y]; pcs (P, 2) [cos phi, sin phi]; ginfo, gstart, gwall
        from `build_wall_grid`; o*: the current list (history copied for (i, w) that stay);
        n*: output, capacity nw.shape[0]. History rows are (cap, 3), warm rows (cap, 4).
    Returns:
        (count, needed) as `_build_pairs`.
    """
    cap = nw.shape[0]
    P = ginfo.shape[0]
    count = 0
    for i in range(n):
        nstart[i] = min(count, cap)
        if alive[i] == 0:
            continue
        o0 = ostart[i]
        o1 = ostart[i + 1]
        for p in range(P):
            gnx = int(ginfo[p, 3])
            gny = int(ginfo[p, 4])
            if gnx == 0:
                continue
            c = pcs[p, 0]
            s = pcs[p, 1]
            dx = pos[i, 0] - part_center[p, 0] - ppose[p, 1]
            dy = pos[i, 1] - part_center[p, 1] - ppose[p, 2]
            lx = c * dx + s * dy + part_center[p, 0]
            ly = -s * dx + c * dy + part_center[p, 1]
            cell = ginfo[p, 2]
            ix = int(math.floor((lx - ginfo[p, 0]) / cell))
            iy = int(math.floor((ly - ginfo[p, 1]) / cell))
            if ix < 0 or iy < 0 or ix >= gnx or iy >= gny:
                continue
            g = int(ginfo[p, 5]) + iy * gnx + ix
            for q in range(gstart[g], gstart[g + 1]):
                w = gwall[q]
                if _wall_distance(lx, ly, wall_kind[w], wall_params[w]) >= rb[i] + skin:
                    continue
                if count < cap:
                    nw[count] = w
                    found = -1
                    for e in range(o0, o1):
                        if ow[e] == w:
                            found = e
                            break
                    if found >= 0:
                        for k in range(3):
                            nhist[count, k] = ohist[found, k]
                        for k in range(nwarm.shape[1]):
                            nwarm[count, k] = owarm[found, k]
                    else:
                        for k in range(3):
                            nhist[count, k] = 0.0
                        for k in range(nwarm.shape[1]):
                            nwarm[count, k] = 0.0
                count += 1
    nstart[n] = min(count, cap)
    if count > cap:
        return -1, count
    return count, count
