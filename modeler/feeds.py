"""Feeds: where seeds start (without overlap) and when they enter.

A feed places seeds of one or several kinds in a region: the single closed loop of a layer, or a
box [xmin, ymin, xmax, ymax] [m].

Static feeds (``count`` or ``fill_fraction``, born at t = 0) are placed on a hexagonal lattice of
bounding circles: pitch p = 2 R_max (1 + 2 GAP) with R_max the largest exact circumradius
(`solver.shapes.bounding_radius`) of the feed's seeds and GAP = `GAP` (2 %); the lattice has a random
offset and every site a random jitter of at most GAP·R_max/2, so centres stay at least
2 R_max (1 + 1.5 GAP) apart. A site is usable if its centre is inside the region and its circle of
radius R_max keeps a clearance of GAP·R_max + `CHORD_TOL` from the region's boundary, from every wall
primitive of every part (sampled by `cadbridge` with chord error <= `CHORD_TOL`) and from the seeds
of earlier feeds. A seed lies inside its bounding circle, so outlines are disjoint, inside the
region and clear of walls — exactly, not only approximately. Seeds fill the lowest usable sites
first (like a poured hopper) in a random order of kinds; sizes and orientations are random. A
region that cannot hold the count is a `SceneError` that says how many fit.

``fill_fraction`` f gives count = floor(f · region area / mean seed area).

A ``count`` or ``fill_fraction`` feed places its seeds at t = 0, or drops the whole batch in at
``start`` [s] (each seed waits while its place is taken).

Continuous inflow (``rate`` [seeds/s] from ``start`` to ``stop`` [s], or ``count`` seeds at that
rate): seed k is born at t = start + k / rate at a usable site (clear of walls and boundary) taken
from a random permutation of the sites, cycled; the engine holds a seed whose birth place is
occupied until it is free (`solver.model`).

R_max is the largest radius the size distribution allows (nominal circumradius times the upper
size bound), so the capacity reported for a region does not depend on the count asked for.

Determinism: feed i draws its seeds from ``default_rng(SeedSequence([run.seed, i, 0]))`` and its
lattice from ``SeedSequence([run.seed, i, 1])``, so a feed's seeds do not change when another
feed's count does, and the same seed gives identical arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon, box as shapely_box

from modeler.errors import SceneError
from modeler.seeds import sample_seeds

__all__ = ["GAP", "CHORD_TOL", "MAX_SITES", "PlacedSeeds", "place_feeds", "wall_lines", "region_polygon",
           "hex_sites"]

#: Clearance between bounding circles, as a fraction of the largest bounding radius.
GAP = 0.02
#: Chord tolerance [m] used to turn wall curves into polylines for the clearance test.
CHORD_TOL = 1e-6
#: Most lattice sites a region may have (a 1 m x 1 m hopper of 2 mm rapeseed has about 2e5).
MAX_SITES = 2_000_000


@dataclass(frozen=True)
class PlacedSeeds:
    """Seeds of all feeds, in feed order.

    Attributes:
        shape: (N, 4) [a m, b m, n1, n2]; thickness: (N,) [m]; theta: (N,) [rad];
        pos: (N, 2) [m]; vel: (N, 2) [m/s]; t_birth: (N,) [s]; kind: (N,) int64 kind index;
        feed: (N,) int64 feed index; radius: (N,) [m] exact bounding radius;
        capacity: per feed, the number of usable sites found.
    """

    shape: np.ndarray
    thickness: np.ndarray
    theta: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    t_birth: np.ndarray
    kind: np.ndarray
    feed: np.ndarray
    radius: np.ndarray
    capacity: tuple


def wall_lines(primitives) -> list:
    """Shapely LineStrings of wall primitives (curves sampled with chord error <= CHORD_TOL)."""
    out = []
    for p in primitives:
        pts = np.asarray(p.sample(CHORD_TOL), dtype=float)
        if len(pts) >= 2:
            out.append(LineString(pts))
    return out


def region_polygon(region, drawing):
    """The feed region as a shapely Polygon: a box tuple, or the single loop of a layer."""
    if isinstance(region, str):
        from modeler.checks import find_layer

        return find_layer(drawing, region).loops[0]
    return shapely_box(*region)


def hex_sites(poly: Polygon, pitch: float, rng: np.random.Generator) -> np.ndarray:
    """Hexagonal lattice points (K, 2) [m] covering the polygon's box, with a random offset."""
    xmin, ymin, xmax, ymax = poly.bounds
    dy = pitch * math.sqrt(3.0) / 2.0
    ox, oy = rng.uniform(0.0, pitch), rng.uniform(0.0, dy)
    rows = np.arange(ymin - dy + oy, ymax + dy, dy)
    pts = []
    for r, y in enumerate(rows):
        shift = 0.5 * pitch if r % 2 else 0.0
        xs = np.arange(xmin - pitch + ox + shift, xmax + pitch, pitch)
        pts.append(np.column_stack([xs, np.full(xs.size, y)]))
    return np.concatenate(pts) if pts else np.zeros((0, 2))


def _largest_radius(feed, kinds, radius_fn) -> float:
    """Bounding radius [m] of the largest seed the feed's kinds and their size ranges allow."""
    return max(float(radius_fn(kinds[name].shape[None, :])[0]) * kinds[name].size_range[1]
               for name in feed.seeds)


def _check_site_count(poly, feed, kinds, radius_fn, drawing, label, where, rname):
    """Refuse a region whose lattice would have more than ``MAX_SITES`` sites before building it: a
    drawing read in too large a unit (mm as metres) made a 100 m hopper, and the lattice of it
    took minutes and gigabytes before any message."""
    r_max = _largest_radius(feed, kinds, radius_fn)
    pitch = 2.0 * r_max * (1.0 + 2.0 * GAP)
    xmin, ymin, xmax, ymax = poly.bounds
    n = ((xmax - xmin) / pitch + 3.0) * ((ymax - ymin) / (pitch * math.sqrt(3.0) / 2.0) + 3.0)
    if n > MAX_SITES:
        hint = ("check the drawing's unit (read as "
                f"{drawing.source_units}: $INSUNITS, or [drawing] units)" if isinstance(feed.region, str)
                else "the box is in metres")
        raise SceneError(f"{label}: {where}: {rname} spans {xmax - xmin:.4g} m x {ymax - ymin:.4g} m, "
                         f"{n:.3g} places for seeds {2e3 * r_max:.3g} mm across (at most "
                         f"{MAX_SITES:.0e}); a seed meter's hopper is far smaller: {hint}")


def _usable(sites, poly, obstacles, clearance_r):
    """Mask of sites inside `poly` whose circle of radius clearance_r touches no obstacle."""
    if sites.size == 0:
        return np.zeros(0, dtype=bool)
    ok = shapely.contains_xy(poly, sites[:, 0], sites[:, 1])
    if obstacles:
        tree = shapely.STRtree(obstacles)
        pts = shapely.points(sites)
        hit = tree.query(pts, predicate="dwithin", distance=clearance_r)
        if hit.size:
            ok[np.unique(hit[0])] = False
    return ok


def _allocate(total: int, fractions) -> list[int]:
    f = np.asarray(fractions, dtype=float)
    f = f / f.sum()
    raw = f * total
    counts = np.floor(raw).astype(int)
    rest = total - counts.sum()
    order = np.argsort(-(raw - counts), kind="stable")
    counts[order[:rest]] += 1
    return counts.tolist()


def place_feeds(feeds, kinds: dict, kind_index: dict, drawing, walls: list, seed: int, label: str,
                area_fn, radius_fn) -> PlacedSeeds:
    """Place the seeds of every feed.

    Args:
        feeds: validated `FeedSpec` list.
        kinds: name -> `SeedKind`; kind_index: name -> kind index in the Model.
        drawing: the `cadbridge.Drawing` (for layer regions).
        walls: shapely LineStrings of every wall (`wall_lines`).
        seed: the run's random seed.
        label: scene file name for messages.
        area_fn: (N, 4) shapes -> (N,) areas [m²]; radius_fn: (N, 4) -> (N,) bounding radii [m].

    Returns:
        `PlacedSeeds`.

    Raises:
        SceneError: a region that cannot hold its seeds (with the number that fits).
    """
    parts = {k: [] for k in ("shape", "thickness", "theta", "pos", "vel", "t_birth", "kind",
                             "feed", "radius")}
    placed_static = []  # (pos (k,2), radius (k,)) of earlier static feeds
    capacity = []
    for i, feed in enumerate(feeds):
        where = f"feeds[{i}]"
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), i, 0]))
        # the lattice has its own stream, so the capacity does not depend on the count
        rng_sites = np.random.default_rng(np.random.SeedSequence([int(seed), i, 1]))
        poly = region_polygon(feed.region, drawing)
        rname = f'region "{feed.region}"' if isinstance(feed.region, str) else "region box"
        fr = feed.fractions if feed.fractions is not None else [1.0] * len(feed.seeds)
        _check_site_count(poly, feed, kinds, radius_fn, drawing, label, where, rname)
        if feed.rate is not None:
            if feed.count is not None:
                total = feed.count
            else:
                total = int(math.floor(feed.rate * (feed.stop - feed.start) + 1e-9))
            if total < 1:
                raise SceneError(f"{label}: {where}.rate: {feed.rate:g} seeds/s from {feed.start:g}"
                                 f" s to {feed.stop:g} s gives no seed")
        elif feed.count is not None:
            total = feed.count
        else:
            f = np.asarray(fr, dtype=float) / np.sum(fr)
            mean_area = 0.0
            for name, w in zip(feed.seeds, f):
                k = kinds[name]
                mean_area += w * float(area_fn(k.shape[None, :])[0]) * (1.0 + k.size_cv ** 2)
            total = int(math.floor(feed.fill_fraction * poly.area / mean_area))
            if total < 1:
                raise SceneError(f"{label}: {where}.fill_fraction: {feed.fill_fraction:g} of the "
                                 f"{rname} ({poly.area:.3g} m^2) holds no seed")
        counts = _allocate(total, fr)
        shp, thk, th, kd = [], [], [], []
        for name, n in zip(feed.seeds, counts):
            s, t, a, _ = sample_seeds(kinds[name], n, rng)
            shp.append(s)
            thk.append(t)
            th.append(a)
            kd.append(np.full(n, kind_index[name], dtype=np.int64))
        shape = np.concatenate(shp)
        thickness = np.concatenate(thk)
        theta = np.concatenate(th)
        kind = np.concatenate(kd)
        order = rng.permutation(total)
        shape, thickness, theta, kind = shape[order], thickness[order], theta[order], kind[order]
        radius = np.asarray(radius_fn(shape), dtype=float) * (1.0 + 1e-9)
        # the largest radius the size distribution allows (not the largest drawn), so the
        # capacity is a property of the region and the seed kinds, not of the count
        r_max = _largest_radius(feed, kinds, radius_fn) * (1.0 + 1e-9)
        r_max = max(r_max, float(radius.max()))
        pitch = 2.0 * r_max * (1.0 + 2.0 * GAP)
        sites = hex_sites(poly, pitch, rng_sites)
        sites = sites + _jitter(rng_sites, len(sites), 0.5 * GAP * r_max)
        clear = r_max + GAP * r_max + CHORD_TOL
        obstacles = list(walls) + [poly.exterior] + [ring for ring in poly.interiors]
        ok = _usable(sites, poly, obstacles, clear)
        if feed.rate is None and placed_static:
            prev_pos = np.concatenate([p for p, _ in placed_static])
            prev_r = float(np.concatenate([r for _, r in placed_static]).max())
            tree = shapely.STRtree(shapely.points(prev_pos))
            hit = tree.query(shapely.points(sites), predicate="dwithin",
                             distance=r_max + prev_r + GAP * r_max)
            if hit.size:
                ok[np.unique(hit[0])] = False
        usable = sites[ok]
        capacity.append(int(len(usable)))
        if feed.rate is None:
            if total > len(usable):
                raise SceneError(
                    f"{label}: {where}: {rname} holds only {len(usable)} seeds of this size "
                    f"(bounding radius {r_max * 1e3:.3g} mm, clear of walls and other feeds), "
                    f"{total} requested; enlarge the region or lower the count")
            idx = np.lexsort((usable[:, 0], usable[:, 1]))[:total]  # lowest first
            pos = usable[idx]
            t_birth = np.full(total, float(feed.start))  # a batch dropped in at start (0: present)
            placed_static.append((pos, radius))
        else:
            if len(usable) == 0:
                raise SceneError(f"{label}: {where}: {rname} holds no seed of this size "
                                 f"(bounding radius {r_max * 1e3:.3g} mm) clear of the walls")
            perm = rng.permutation(len(usable))
            pos = usable[perm[np.arange(total) % len(usable)]]
            t_birth = feed.start + np.arange(total) / feed.rate
        parts["shape"].append(shape)
        parts["thickness"].append(thickness)
        parts["theta"].append(theta)
        parts["pos"].append(pos)
        parts["vel"].append(np.tile(np.asarray(feed.velocity, dtype=float), (total, 1)))
        parts["t_birth"].append(t_birth)
        parts["kind"].append(kind)
        parts["feed"].append(np.full(total, i, dtype=np.int64))
        parts["radius"].append(radius)
    out = {k: np.ascontiguousarray(np.concatenate(v)) for k, v in parts.items()}
    return PlacedSeeds(capacity=tuple(capacity), **out)


def _jitter(rng: np.random.Generator, n: int, radius: float) -> np.ndarray:
    """(n, 2) uniform points in a disc of the given radius [m]."""
    r = radius * np.sqrt(rng.uniform(0.0, 1.0, n))
    a = rng.uniform(0.0, 2.0 * math.pi, n)
    return np.column_stack([r * np.cos(a), r * np.sin(a)])
