"""Chains, loops and near-gaps of one layer's primitives.

Terms (in the spirit of ezdxf's `edgeminer` module docstring):
    primitive   a Segment, Arc or EllipticArc; it has a start point and an end point. Its direction
                is arbitrary (a DXF arc is always CCW, a polyline's CW bulge comes back reversed),
                so chaining matches EITHER end of a primitive.
    node        a cluster of primitive end points that lie within `gap_tol` of each other.
    chain       a sequence of primitives where each one's exit end and the next one's entry end
                share a node. Chains are walked greedily from dangling ends: at a node where
                more than two ends meet (a T or X junction) the first unused primitive is
                taken, and whenever a walk comes back to a node already on its path the cycle
                since that node is split off as a loop (a figure eight is two loops, a square
                with a tail is one loop plus an open chain).
    loop        a closed chain: its last exit end shares a node with its first entry end. A full
                circle or full ellipse is a loop by itself. Loops become shapely Polygons (curves
                sampled with chord error <= `chord_tol`); nested loops are separate polygons.
    open chain  a chain that is not a loop; its two free ends are dangling ends.
    gap         the distance between two dangling ends (of one chain, or of two chains). A gap
                <= `gap_tol` is closed (the ends share a node); a gap in (gap_tol, near_gap_tol]
                is a NEAR gap: probably a drawing error, reported with location and size.

Tolerances [m]: GAP_TOL = 1e-6 (far below any real gap in a seed meter), NEAR_GAP_TOL = 5e-4
(0.5 mm, a seed is several mm), CHORD_TOL = 1e-6 (polygon sampling).
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np

from cadbridge.primitives import Chain, Gap, Segment, curve_key

__all__ = ["GAP_TOL", "NEAR_GAP_TOL", "CHORD_TOL", "build_chains", "chain_polygon", "drop_copies"]

GAP_TOL = 1e-6
NEAR_GAP_TOL = 5e-4
CHORD_TOL = 1e-6


def _cluster(points: np.ndarray, tol: float) -> np.ndarray:
    """Union points closer than `tol` into nodes.

    Args:
        points: (K, 2) float64 [m].
        tol: [m].

    Returns:
        (K,) int64 node id per point (transitive closure of "within tol").
    """
    k = len(points)
    parent = np.arange(k)

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    cell = max(tol, 1e-300)
    grid: dict[tuple[int, int], list[int]] = defaultdict(list)
    keys = np.floor(points / cell).astype(np.int64)
    for i, (gx, gy) in enumerate(keys):
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for j in grid.get((gx + dx, gy + dy), ()):
                    if math.hypot(*(points[i] - points[j])) <= tol:
                        ri, rj = find(i), find(j)
                        if ri != rj:
                            parent[ri] = rj
        grid[(gx, gy)].append(i)
    return np.array([find(i) for i in range(k)], dtype=np.int64)


def drop_copies(primitives) -> tuple[list, list]:
    """A layer's primitives without the copies of one drawn before (`curve_key`: the same curve
    to 1 nm, either way round), and the copies as (copy, the one kept) pairs. A copy in place
    (an edge drawn twice, an outline copied onto itself) would otherwise pair with its original
    as a loop of two pieces that encloses nothing, and break the outline it belongs to."""
    kept, copies, seen = [], [], {}
    for p in primitives:
        key = curve_key(p)
        if key in seen:
            copies.append((p, seen[key]))
        else:
            seen[key] = p
            kept.append(p)
    return kept, copies


def build_chains(primitives, layer: str, gap_tol: float = GAP_TOL,
                 near_gap_tol: float = NEAR_GAP_TOL):
    """Join a layer's primitives into closed and open chains and find near gaps.

    Args:
        primitives: sequence of Segment / Arc / EllipticArc (metres).
        layer: layer name (for the gaps).
        gap_tol: end points within this distance [m] are joined.
        near_gap_tol: dangling ends within this distance [m] (but > gap_tol) are a near gap.

    Returns:
        (closed: list[Chain], open: list[Chain], gaps: list[Gap])
    """
    prims = list(primitives)
    closed: list[Chain] = []
    rest = []
    for p in prims:
        if p.is_closed:
            closed.append(Chain((p,), (False,), True))
        else:
            rest.append(p)
    if rest:
        ends = np.array([[p.start_point, p.end_point] for p in rest]).reshape(-1, 2)
        node = _cluster(ends, gap_tol)
    else:
        node = np.zeros(0, dtype=np.int64)
    # adjacency: node -> list of (primitive index, end index 0/1 at this node)
    adj: dict[int, list[tuple[int, int]]] = defaultdict(list)
    for i in range(len(rest)):
        adj[int(node[2 * i])].append((i, 0))
        adj[int(node[2 * i + 1])].append((i, 1))
    used = [False] * len(rest)

    def walk(start_node: int):
        """Follow unused primitives from `start_node` until stuck. Whenever the walk reaches a
        node already on its current path, the part of the path since that node is a simple
        cycle: it is split off as a loop and the walk goes on from there (so a figure eight
        gives two loops, a square with a tail one loop and one open chain).

        Returns:
            (open path as [(primitive index, reversed)], [loop as [(index, reversed)], ...])
        """
        path_nodes = [start_node]
        path: list[tuple[int, bool]] = []
        where = {start_node: 0}
        loops = []
        n = start_node
        while True:
            nxt = None
            for i, e in adj[n]:
                if not used[i]:
                    nxt = (i, e)
                    break
            if nxt is None:
                break
            i, e = nxt
            used[i] = True
            path.append((i, e == 1))  # entering through its end point: traversed reversed
            m = int(node[2 * i + (1 - e)])
            if m in where:
                k = where[m]
                loops.append(path[k:])
                for dropped in path_nodes[k + 1:]:
                    del where[dropped]
                path_nodes = path_nodes[: k + 1]
                path = path[:k]
            else:
                where[m] = len(path_nodes)
                path_nodes.append(m)
            n = m
        return path, loops

    def chain(items, is_closed):
        return Chain(tuple(rest[i] for i, _ in items), tuple(r for _, r in items), is_closed)

    open_chains: list[Chain] = []
    # Open chains start at nodes with an odd number of ends (dangling ends first, then T or
    # Y junctions); what is left afterwards has even degree everywhere and forms cycles.
    odd = [n for n, lst in adj.items() if len(lst) % 2 == 1]
    odd.sort(key=lambda n: (len(adj[n]) != 1, n))
    starts = odd + [int(node[2 * i]) for i in range(len(rest))]
    for n in starts:
        while any(not used[i] for i, _ in adj[n]):
            path, loops = walk(n)
            closed.extend(chain(lp, True) for lp in loops)
            if path:
                open_chains.append(chain(path, False))

    gaps = _near_gaps(open_chains, layer, gap_tol, near_gap_tol)
    return closed, open_chains, gaps


def _near_gaps(chains, layer: str, gap_tol: float, near_gap_tol: float) -> list[Gap]:
    """Pairs of dangling ends (any two ends of open chains, the two ends of one chain included
    unless it is a single straight segment) in (gap_tol, near_gap_tol]; each end is reported at
    most once, with its nearest partner (closest pairs first)."""
    ends = []
    owner = []
    for k, c in enumerate(chains):
        h0 = c.primitives[0].source.handle
        h1 = c.primitives[-1].source.handle
        ends.append((c.start_point, h0))
        ends.append((c.end_point, h1))
        # a single straight segment cannot nearly close on itself (its "gap" is its length)
        single_segment = len(c.primitives) == 1 and isinstance(c.primitives[0], Segment)
        owner.extend([(k, single_segment)] * 2)
    if len(ends) < 2:
        return []
    pts = np.array([e[0] for e in ends])
    d = np.hypot(pts[:, None, 0] - pts[None, :, 0], pts[:, None, 1] - pts[None, :, 1])
    np.fill_diagonal(d, np.inf)
    pairs = []
    for i in range(len(ends)):
        for j in range(i + 1, len(ends)):
            if owner[i][0] == owner[j][0] and owner[i][1]:
                continue
            if gap_tol < d[i, j] <= near_gap_tol:
                pairs.append((d[i, j], i, j))
    pairs.sort()
    taken = set()
    gaps = []
    for dist, i, j in pairs:
        if i in taken or j in taken:
            continue
        taken.update((i, j))
        gaps.append(Gap(0.5 * (pts[i] + pts[j]), float(dist), layer, (ends[i][1], ends[j][1])))
    return gaps


def chain_polygon(chain: Chain, chord_tol: float = CHORD_TOL, gap_tol: float = GAP_TOL):
    """The shapely Polygon bounded by a closed chain (curves sampled to `chord_tol` [m]).

    Points within `gap_tol` [m] of the point kept before them are dropped, and so is a last point
    within it of the first: the chain's joins are only that exact, and an end overshooting the
    next start by a nanometre (6-decimal CAD round-off) would otherwise be a spike that makes the
    outline cross itself.

    Returns:
        (polygon, valid: bool) — shapely's validity (False for a self-crossing outline);
        (None, False) if the chain encloses nothing (fewer than 3 distinct points, e.g. a single
        primitive shorter than the gap tolerance).
    """
    import shapely

    pts = np.asarray(chain.points(chord_tol), dtype=np.float64)
    keep = [0]
    for k in range(1, len(pts)):
        if math.hypot(*(pts[k] - pts[keep[-1]])) > gap_tol:
            keep.append(k)
    if len(keep) > 1 and math.hypot(*(pts[keep[-1]] - pts[0])) <= gap_tol:
        keep.pop()
    pts = pts[keep]
    if len(pts) < 3:
        return None, False
    poly = shapely.Polygon(pts)
    return poly, bool(poly.is_valid)
