"""Exact wall primitives of a drawing, in metres and world coordinates, grouped by layer.

This is the data half of the `cadbridge → modeler` contract (ARCHITECTURE.md §1). The DXF reader
(`cadbridge.dxf_import`) builds these objects; nothing here knows about DXF or ezdxf.

Primitives (frozen; their arrays are read-only):
    Segment      p0, p1 (2,) float64 [m]
    Arc          circular arc: center (2,) [m], radius [m], start, end [rad]; counter-clockwise
                 from start to end with 0 <= start < 2π and start < end <= start + 2π
                 (a full circle has end = start + 2π)
    EllipticArc  center (2,) [m], major (2,) [m] (vector centre → major vertex), ratio (minor/major,
                 0 < ratio <= 1), start, end [rad] eccentric-anomaly PARAMETERS (not polar angles),
                 CCW, normalised like Arc;
                 point(t) = center + major·cos t + ratio·rot90(major)·sin t

Each primitive has `length` [m], `bbox() -> (xmin, ymin, xmax, ymax)` [m] of the TRUE curve
(axis extremes inside the span included), `point_at(u)` for u in [0, 1] from start to end,
`start_point` / `end_point` (2,) [m] and `sample(chord_tol)` -> (K, 2) [m] points along the curve
whose chords deviate from it by at most `chord_tol` [m].

Containers: `Source` (where a primitive came from), `Chain` (primitives joined end to end, see
`cadbridge.chains`), `Gap` (two chain ends that nearly meet), `Layer`, `Drawing`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Union

import numpy as np

from cadbridge.errors import CadError

__all__ = [
    "TWO_PI",
    "layer_key",
    "ANGLE_TOL",
    "Source",
    "Segment",
    "Arc",
    "EllipticArc",
    "Primitive",
    "curve_key",
    "Chain",
    "Gap",
    "Layer",
    "Drawing",
    "normalize_span",
    "angle_in_span",
    "make_arc",
    "make_elliptic_arc",
]

TWO_PI = 2.0 * math.pi
# An angular span shorter than this [rad] is treated as empty, one within this of 2π as full.
ANGLE_TOL = 1e-12
# Hard cap on the number of points a single curve is sampled with (protects against absurd
# chord tolerances on huge curves).
MAX_SAMPLES = 200_000
# An ellipse whose axis ratio is within this of 1 is a circle and is returned as an `Arc`: some
# CAD exports write circles as ELLIPSE entities (ratio 1.0), and a wall of the circle kind gets
# the solver's circle paths and meets the ARC or CIRCLE drawn on the same curve in overlap checks.
CIRCLE_RATIO_TOL = 1e-9

# Gauss-Legendre nodes for the elliptic arc length (32 nodes per sub-interval of <= π/16 rad:
# the integrand is analytic, the quadrature error is far below 1e-12 relative for ratio >= 1e-3).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(32)


def layer_key(name: str) -> str:
    """The key under which layer names compare: ``str.lower``, as ezdxf's layer table and CAD
    programs compare them ("Hopper" and "HOPPER" are one layer, "Straße" and "STRASSE" two)."""
    return name.lower()


def _vec2(v) -> np.ndarray:
    a = np.array(v, dtype=np.float64).reshape(2)
    a.setflags(write=False)
    return a


def normalize_span(start: float, end: float, full: bool = False) -> tuple[float, float]:
    """Normalise a CCW angular interval.

    Args:
        start, end: angles [rad], the curve runs counter-clockwise from start to end.
        full: the interval is a whole turn (a circle / closed ellipse).

    Returns:
        (start, end) [rad] with 0 <= start < 2π and start < end <= start + 2π. A span that wraps
        to (nearly) zero is returned as zero length (start == end) unless `full`; callers treat
        that as degenerate.
    """
    s = math.fmod(start, TWO_PI)
    if s < 0.0:
        s += TWO_PI
    if s >= TWO_PI:  # fmod of a tiny negative number
        s = 0.0
    if full:
        return s, s + TWO_PI
    span = math.fmod(end - start, TWO_PI)
    if span < 0.0:
        span += TWO_PI
    if span < ANGLE_TOL or span > TWO_PI - ANGLE_TOL:
        # Either nothing, or everything: an interval given as (a, a + 2π) is a full turn.
        if abs(end - start) > math.pi:
            return s, s + TWO_PI
        return s, s
    return s, s + span


def angle_in_span(t: float, start: float, end: float) -> bool:
    """True if angle `t` [rad] lies on the CCW interval [start, end] (normalised, see above)."""
    d = math.fmod(t - start, TWO_PI)
    if d < 0.0:
        d += TWO_PI
    return d <= (end - start) + 1e-15 or d >= TWO_PI - 1e-15


def _box_of_points(p: np.ndarray) -> tuple[float, float, float, float]:
    """(xmin, ymin, xmax, ymax) of (K, 2) points."""
    lo, hi = p.min(axis=0), p.max(axis=0)
    return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


def _union_of_boxes(boxes) -> tuple[float, float, float, float]:
    """The box enclosing boxes [(xmin, ymin, xmax, ymax), ...]."""
    b = np.array(boxes)
    return (float(b[:, 0].min()), float(b[:, 1].min()), float(b[:, 2].max()), float(b[:, 3].max()))


def _rot90(v: np.ndarray) -> np.ndarray:
    return np.array([-v[1], v[0]])


@dataclass(frozen=True)
class Source:
    """Where a primitive came from.

    Attributes:
        layer: layer name as written in the file (after layer-0 inheritance of block content).
        handle: DXF handle of the entity; for block content "INSERT/child", e.g. "2F/1A".
        entity: DXF type of the entity that was drawn, e.g. "LWPOLYLINE", "ARC".
    """

    layer: str
    handle: str
    entity: str


@dataclass(frozen=True, eq=False)
class Segment:
    """A straight wall from p0 to p1.

    Attributes:
        p0, p1: (2,) float64 [m] end points, world frame.
        source: origin in the DXF file.
    """

    p0: np.ndarray
    p1: np.ndarray
    source: Source

    def __post_init__(self):
        object.__setattr__(self, "p0", _vec2(self.p0))
        object.__setattr__(self, "p1", _vec2(self.p1))

    @property
    def length(self) -> float:
        """Length [m]."""
        return float(math.hypot(*(self.p1 - self.p0)))

    @property
    def start_point(self) -> np.ndarray:
        return self.p0

    @property
    def end_point(self) -> np.ndarray:
        return self.p1

    @property
    def is_closed(self) -> bool:
        return False

    def bbox(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) [m]."""
        return (
            float(min(self.p0[0], self.p1[0])),
            float(min(self.p0[1], self.p1[1])),
            float(max(self.p0[0], self.p1[0])),
            float(max(self.p0[1], self.p1[1])),
        )

    def point_at(self, u: float) -> np.ndarray:
        """Point (2,) [m] at fraction u in [0, 1] of the way from p0 to p1."""
        return self.p0 + (self.p1 - self.p0) * float(u)

    def sample(self, chord_tol: float = 1e-6) -> np.ndarray:
        """(2, 2) [m]: the two end points (a segment is its own chord)."""
        return np.array([self.p0, self.p1])


@dataclass(frozen=True, eq=False)
class Arc:
    """A circular arc, counter-clockwise from `start` to `end`.

    Attributes:
        center: (2,) float64 [m].
        radius: [m], > 0.
        start, end: [rad], 0 <= start < 2π, start < end <= start + 2π
            (full circle: end = start + 2π).
        source: origin in the DXF file.
    """

    center: np.ndarray
    radius: float
    start: float
    end: float
    source: Source

    def __post_init__(self):
        object.__setattr__(self, "center", _vec2(self.center))
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "start", float(self.start))
        object.__setattr__(self, "end", float(self.end))

    @property
    def span(self) -> float:
        """Angular span end - start [rad], in (0, 2π]."""
        return self.end - self.start

    @property
    def is_closed(self) -> bool:
        """True for a full circle."""
        return self.span >= TWO_PI - ANGLE_TOL

    @property
    def length(self) -> float:
        """Arc length r·span [m]."""
        return self.radius * self.span

    def point(self, angle: float) -> np.ndarray:
        """Point (2,) [m] at polar angle `angle` [rad] about the centre."""
        return self.center + self.radius * np.array([math.cos(angle), math.sin(angle)])

    @property
    def start_point(self) -> np.ndarray:
        return self.point(self.start)

    @property
    def end_point(self) -> np.ndarray:
        return self.point(self.end)

    def point_at(self, u: float) -> np.ndarray:
        """Point (2,) [m] at fraction u in [0, 1] of the span (equal to the fraction of length)."""
        return self.point(self.start + float(u) * self.span)

    def bbox(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) [m] of the true arc: end points plus the axis extremes
        (0, π/2, π, 3π/2) that lie inside the span."""
        pts = [self.start_point, self.end_point]
        for k in range(4):
            a = k * math.pi / 2
            if angle_in_span(a, self.start, self.end):
                pts.append(self.point(a))
        return _box_of_points(np.array(pts))

    def sample(self, chord_tol: float = 1e-6) -> np.ndarray:
        """(K, 2) [m] points from start to end; every chord's sagitta is <= chord_tol [m]."""
        if chord_tol >= self.radius:
            step = math.pi / 2
        else:
            step = 2.0 * math.acos(1.0 - chord_tol / self.radius)
        n = min(MAX_SAMPLES, max(2, int(math.ceil(self.span / step)) + 1))
        t = np.linspace(self.start, self.end, n)
        return self.center + self.radius * np.column_stack([np.cos(t), np.sin(t)])


@dataclass(frozen=True, eq=False)
class EllipticArc:
    """An elliptic arc, counter-clockwise in the eccentric-anomaly parameter from start to end.

    point(t) = center + major·cos t + ratio·rot90(major)·sin t

    Attributes:
        center: (2,) float64 [m].
        major: (2,) float64 [m] vector from the centre to the major vertex (t = 0).
        ratio: minor / major semi-axis, 0 < ratio <= 1.
        start, end: parameters [rad], normalised like `Arc` (full ellipse: end = start + 2π).
        source: origin in the DXF file.
    """

    center: np.ndarray
    major: np.ndarray
    ratio: float
    start: float
    end: float
    source: Source

    def __post_init__(self):
        object.__setattr__(self, "center", _vec2(self.center))
        object.__setattr__(self, "major", _vec2(self.major))
        object.__setattr__(self, "ratio", float(self.ratio))
        object.__setattr__(self, "start", float(self.start))
        object.__setattr__(self, "end", float(self.end))

    @property
    def span(self) -> float:
        """Parameter span end - start [rad], in (0, 2π]."""
        return self.end - self.start

    @property
    def is_closed(self) -> bool:
        return self.span >= TWO_PI - ANGLE_TOL

    @property
    def minor(self) -> np.ndarray:
        """(2,) [m] vector centre → minor vertex (t = π/2)."""
        return self.ratio * _rot90(self.major)

    @property
    def a(self) -> float:
        """Major semi-axis [m]."""
        return float(math.hypot(*self.major))

    @property
    def b(self) -> float:
        """Minor semi-axis [m]."""
        return self.ratio * self.a

    def point(self, t: float | np.ndarray) -> np.ndarray:
        """Point(s) at parameter t [rad]: (2,) for a scalar, (K, 2) for a (K,) array [m]."""
        t = np.asarray(t, dtype=np.float64)
        out = (
            self.center
            + np.multiply.outer(np.cos(t), self.major)
            + np.multiply.outer(np.sin(t), self.minor)
        )
        return out

    @property
    def start_point(self) -> np.ndarray:
        return self.point(self.start)

    @property
    def end_point(self) -> np.ndarray:
        return self.point(self.end)

    def _speed(self, t: np.ndarray) -> np.ndarray:
        a, b = self.a, self.b
        return np.sqrt((a * np.sin(t)) ** 2 + (b * np.cos(t)) ** 2)

    def length_between(self, t0: float, t1: float) -> float:
        """Arc length [m] from parameter t0 to t1 (t1 >= t0), Gauss-Legendre quadrature."""
        n = max(1, int(math.ceil((t1 - t0) / (math.pi / 16))))
        edges = np.linspace(t0, t1, n + 1)
        half = 0.5 * (edges[1:] - edges[:-1])
        mid = 0.5 * (edges[1:] + edges[:-1])
        t = mid[:, None] + half[:, None] * _GL_X[None, :]
        return float(np.sum(half[:, None] * _GL_W[None, :] * self._speed(t)))

    @property
    def length(self) -> float:
        """Arc length [m] (numerical quadrature, relative error < 1e-12)."""
        return self.length_between(self.start, self.end)

    def point_at(self, u: float) -> np.ndarray:
        """Point (2,) [m] at fraction u in [0, 1] of the PARAMETER span (not of arc length)."""
        return self.point(self.start + float(u) * self.span)

    def bbox(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) [m] of the true elliptic arc: end points plus the parameters
        where x(t) or y(t) is extreme, if inside the span."""
        pts = [self.start_point, self.end_point]
        mj, mn = self.major, self.minor
        for k in range(2):
            # x(t) = cx + mj_x cos t + mn_x sin t is extreme where tan t = mn_x / mj_x.
            t0 = math.atan2(mn[k], mj[k])
            for t in (t0, t0 + math.pi):
                if angle_in_span(t, self.start, self.end):
                    pts.append(self.point(t))
        return _box_of_points(np.array(pts))

    def sample(self, chord_tol: float = 1e-6) -> np.ndarray:
        """(K, 2) [m] points from start to end; chord sagitta <= chord_tol [m].

        Uniform in the parameter with step sqrt(8·tol·b²/a³): the speed is <= a and the curvature
        <= a/b², so a chord spanning dt deviates by at most (a/b²)(a·dt)²/8 <= tol.
        """
        a, b = self.a, self.b
        step = min(math.pi / 2, math.sqrt(8.0 * chord_tol * b * b / a**3))
        n = min(MAX_SAMPLES, max(2, int(math.ceil(self.span / step)) + 1))
        t = np.linspace(self.start, self.end, n)
        return self.point(t)


Primitive = Union[Segment, Arc, EllipticArc]


def curve_key(prim) -> tuple:
    """A key equal for two primitives that are the same curve to 1 nm (a segment either way round;
    an arc or elliptic arc with the same centre, axes and span), as a CAD copy in place makes."""
    def q(*values):
        return tuple(int(round(v * 1e9)) for v in values)

    if isinstance(prim, Segment):
        return ("S", *sorted([q(*prim.p0), q(*prim.p1)]))
    if isinstance(prim, Arc):
        return ("A", q(*prim.center, prim.radius, prim.start, prim.end))
    return ("E", q(*prim.center, *prim.major, prim.ratio, prim.start, prim.end))


def make_arc(center, radius: float, start: float, end: float, source: Source, full: bool = False):
    """An `Arc` from CCW angles [rad] in any range (normalised here); None if the span is empty."""
    s, e = normalize_span(start, end, full)
    if e - s <= ANGLE_TOL:
        return None
    return Arc(center, radius, s, e, source)


def make_elliptic_arc(center, major, ratio: float, start: float, end: float, source: Source,
                      full: bool = False):
    """An `EllipticArc` from CCW parameters [rad] in any range, with a ratio possibly > 1 (then
    the axes are swapped: the new major is ratio·rot90(major), parameters shift by -π/2).
    A ratio within CIRCLE_RATIO_TOL of 1 gives the `Arc` of the same points (the parameter t is
    then the angle t + angle(major)). Returns None if the span is empty."""
    major = np.asarray(major, dtype=np.float64)[:2]
    if abs(ratio - 1.0) <= CIRCLE_RATIO_TOL:
        phi = math.atan2(major[1], major[0])
        return make_arc(center, math.hypot(major[0], major[1]), start + phi, end + phi, source, full)
    if ratio > 1.0:
        major = ratio * _rot90(major)
        ratio = 1.0 / ratio
        start -= math.pi / 2
        end -= math.pi / 2
    s, e = normalize_span(start, end, full)
    if e - s <= ANGLE_TOL:
        return None
    return EllipticArc(center, major, ratio, s, e, source)


@dataclass(frozen=True, eq=False)
class Chain:
    """Primitives joined end to end (see `cadbridge.chains`).

    Attributes:
        primitives: the primitives in chain order.
        reversed: per primitive, True if the chain runs through it from its end to its start.
        closed: the last end meets the first start (within the gap tolerance).
    """

    primitives: tuple
    reversed: tuple
    closed: bool

    @property
    def length(self) -> float:
        """Total length [m]."""
        return float(sum(p.length for p in self.primitives))

    @property
    def start_point(self) -> np.ndarray:
        p, r = self.primitives[0], self.reversed[0]
        return p.end_point if r else p.start_point

    @property
    def end_point(self) -> np.ndarray:
        p, r = self.primitives[-1], self.reversed[-1]
        return p.start_point if r else p.end_point

    @property
    def handles(self) -> list[str]:
        return [p.source.handle for p in self.primitives]

    def points(self, chord_tol: float = 1e-6) -> np.ndarray:
        """(K, 2) [m] polyline along the chain, curves sampled to `chord_tol` [m]; duplicated
        joint points removed."""
        parts = []
        for p, r in zip(self.primitives, self.reversed):
            pts = p.sample(chord_tol)
            parts.append(pts[::-1] if r else pts)
        out = [parts[0]]
        for pts in parts[1:]:
            out.append(pts[1:])
        return np.vstack(out)


@dataclass(frozen=True, eq=False)
class Gap:
    """Two chain ends that nearly meet: farther apart than the gap tolerance, closer than the
    near-gap tolerance.

    Attributes:
        location: (2,) float64 [m] midpoint between the two ends.
        size: distance between the two ends [m].
        layer: layer name.
        handles: (handle at one end, handle at the other end).
    """

    location: np.ndarray
    size: float
    layer: str
    handles: tuple

    def __post_init__(self):
        object.__setattr__(self, "location", _vec2(self.location))


@dataclass(eq=False)
class Layer:
    """Everything on one layer.

    Attributes:
        name: layer name as written in the file.
        segments, arcs, elliptic_arcs: the exact primitives (full circles are Arcs).
        loops: closed chains as shapely Polygons (shells only; nested loops are separate polygons).
        chains: open chains.
        closed_chains: the closed chains the loops were made from (same order as `loops`).
        near_gaps: chain ends that nearly meet.
    """

    name: str
    segments: list = field(default_factory=list)
    arcs: list = field(default_factory=list)
    elliptic_arcs: list = field(default_factory=list)
    loops: list = field(default_factory=list)
    chains: list = field(default_factory=list)
    closed_chains: list = field(default_factory=list)
    near_gaps: list = field(default_factory=list)

    @property
    def primitives(self) -> list:
        """All primitives: segments, then arcs, then elliptic arcs."""
        return [*self.segments, *self.arcs, *self.elliptic_arcs]

    @property
    def length(self) -> float:
        """Total length of the layer's primitives [m]."""
        return float(sum(p.length for p in self.primitives))

    def bbox(self) -> tuple[float, float, float, float] | None:
        """(xmin, ymin, xmax, ymax) [m] of the true curves, None for an empty layer."""
        boxes = [p.bbox() for p in self.primitives]
        if not boxes:
            return None
        return _union_of_boxes(boxes)


@dataclass(eq=False)
class Drawing:
    """A loaded drawing.

    Attributes:
        path: the file it was read from.
        source_units: units of the file ("mm", "in", ...), as resolved (given or from $INSUNITS).
        layers: layer name (as written) -> Layer, only layers with geometry.
        skipped: DXF entity type -> count of entities that carry no wall geometry (TEXT, HATCH ...).
        warnings: one-line messages (recovered file, degenerate entities, near gaps, overridden
            units).
        empty_layers: layer name (as written) -> what it holds instead of wall geometry ("1 TEXT,
            1 HATCH", "nothing"), for the drawing's other layers (its layer table and entities).
        hidden_layers: layer name -> "frozen" or "off", for layers with geometry hidden in CAD.
    """

    path: str
    source_units: str
    layers: dict
    skipped: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    empty_layers: dict = field(default_factory=dict)
    hidden_layers: dict = field(default_factory=dict)

    def layer(self, name: str) -> Layer:
        """The layer called `name`, case-insensitively; CadError naming the known layers if none."""
        key = layer_key(name)
        for lname, layer in self.layers.items():
            if layer_key(lname) == key:
                return layer
        known = ", ".join(sorted(self.layers)) or "none"
        raise CadError(f"{self.path}: no layer {name!r} with geometry; layers: {known}")

    def has_layer(self, name: str) -> bool:
        """True if a layer called `name` (case-insensitive) has geometry."""
        key = layer_key(name)
        return any(layer_key(lname) == key for lname in self.layers)

    def bbox(self) -> tuple[float, float, float, float] | None:
        """(xmin, ymin, xmax, ymax) [m] of all layers, None if empty."""
        boxes = [b for b in (lay.bbox() for lay in self.layers.values()) if b is not None]
        if not boxes:
            return None
        return _union_of_boxes(boxes)
