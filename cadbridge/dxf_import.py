"""Read a DXF file into a `Drawing`: exact wall primitives per layer, world frame, metres.

`load(path, units=None, *, spline_tol=None, gap_tol=None, near_gap_tol=None) -> Drawing`.
ezdxf is imported here and nowhere else in the project.

What becomes what:
    LINE                  Segment (refused if its two ends differ in z: out of the xy-plane)
    ARC, CIRCLE           Arc (a circle is one full Arc, start 0, end 2π)
    LWPOLYLINE, 2D POLYLINE  Segments and exact Arcs from the bulges (either sign), closed flag
                          honoured, zero-length pieces dropped with a warning; a bulge whose
                          arc stays within `BULGE_FLAT_TOL` of its chord is the chord
    3D POLYLINE           Segments, if all vertices share one z
    ELLIPSE               EllipticArc (parameters are eccentric anomalies)
    SPLINE                Segments within `spline_tol` of the curve (checked, `_flatten_spline`:
                          ezdxf's flattening tests only chord midpoints and spans the whole knot
                          vector of a periodic spline); closed splines are closed (ezdxf #851)
    INSERT, MINSERT       expanded recursively with ezdxf's `virtual_entities()` (which turns
                          non-uniformly scaled circles/arcs into ellipses and gives mirrored
                          children the extrusion (0,0,-1)); block content on layer "0" takes the
                          layer of the INSERT that places it, recursively. A nested reference
                          ezdxf would misplace (turned inside a non-uniform scale; a MINSERT in a
                          scaled or mirrored block) is a CadError naming it, not a distorted wall;
                          so is a block that contains itself (directly or through others). A
                          reference on a frozen layer is skipped with a warning: CAD shows none
                          of it, whatever layers its content is on
    anything else         skipped, counted by DXF type (TEXT, MTEXT, DIMENSION, HATCH, POINT ...);
                          a DIMENSION is counted once, never expanded

OCS: ARC, CIRCLE, LWPOLYLINE, 2D POLYLINE and ELLIPSE may have the extrusion (0,0,-1) (mirrored
geometry). With that extrusion the OCS x axis is the world -x axis (arbitrary axis algorithm), so an
OCS point (x, y) is the world point (-x, y), an OCS CCW arc from a0 to a1 is the world CCW arc from
π - a1 to π - a0, and a bulge changes sign. Any other extrusion is out of the xy-plane and refused.
Constant elevation (z) is projected away.

Handles: a top-level entity's own handle; block content "INSERT/child" (e.g. "2F/1A", nested
"2F/30/1A"), where child is the handle of the entity in the block definition ("?" if unknown);
a copy of an array (MINSERT) adds its row and column, "2F[1,2]/1A".
"""

from __future__ import annotations

import io
import logging
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from cadbridge.chains import (CHORD_TOL, GAP_TOL, NEAR_GAP_TOL, build_chains, chain_polygon,
                              drop_copies)
from cadbridge.errors import CadError
from cadbridge.primitives import (
    ANGLE_TOL,
    TWO_PI,
    Arc,
    Drawing,
    Layer,
    Segment,
    Source,
    layer_key,
    make_arc,
    make_elliptic_arc,
    normalize_span,
)
from cadbridge.units import resolve_units

__all__ = ["load", "SPLINE_TOL", "SPLINE_TOL_MIN", "DEGENERATE_TOL", "PLANE_TOL"]

# Default spline flattening tolerance [m]: 1 % of a ~1 mm seed.
SPLINE_TOL = 1e-5
#: the finest spline tolerance accepted [m] (0.1 um): finer ones only multiply the segments (a
#: 1e-12 m tolerance subdivided a sample's splines for minutes)
SPLINE_TOL_MIN = 1e-7
# A line, radius or polyline piece shorter than this [m] is degenerate (dropped with a warning).
DEGENERATE_TOL = 1e-9
#: a polyline piece whose bulge arc lies within this [m] of its chord is that chord: a bulge of
#: 2e-12 (CAD round-off) would otherwise be an arc of radius 1e10 m whose ends miss the vertices
BULGE_FLAT_TOL = 1e-9
# Relative tolerance for "parallel to the xy-plane" (extrusion components, z differences / size).
PLANE_TOL = 1e-9

# Types read as walls (a block holding none of them, directly or nested, places no wall).
WALL_TYPES = frozenset({"LINE", "ARC", "CIRCLE", "LWPOLYLINE", "POLYLINE", "ELLIPSE", "SPLINE"})

# Skipped types that DO draw lines or areas a designer may have meant as walls: skipping them is
# warned about (annotations such as TEXT or DIMENSION are skipped silently, only counted).
SHAPE_TYPES = frozenset({
    "SOLID", "TRACE", "3DFACE", "MLINE", "REGION", "3DSOLID", "BODY", "SURFACE", "HELIX", "RAY",
    "XLINE", "MESH", "ACAD_PROXY_ENTITY", "POLYLINE", "HATCH",
})
_UTF8_BOM = b"\xef\xbb\xbf"
_DWG_MAGIC = b"AC10"
_BINARY_DXF = b"AutoCAD Binary DXF"


def load(path, units: str | None = None, *, spline_tol: float | None = None,
         gap_tol: float | None = None, near_gap_tol: float | None = None) -> Drawing:
    """Read a DXF drawing.

    Args:
        path: the .dxf file (str or Path).
        units: the drawing unit ("mm", "cm", "m", "in", "ft", ...). Required when the file has no
            `$INSUNITS`; when given for a file that has units it overrides them (with a warning).
        spline_tol: maximum deviation [m] of flattened splines from the true curve (default 1e-5).
        gap_tol: end points closer than this [m] are joined into chains (default 1e-6).
        near_gap_tol: chain ends closer than this [m] but not joined are reported as near gaps
            (default 5e-4).

    Returns:
        Drawing with layers of Segments / Arcs / EllipticArcs in metres (world frame), loops
        (shapely Polygons), open chains, near gaps, skipped-entity counts and warnings.

    Raises:
        CadError: one line naming the file (and entity handle) for every user-facing failure.
    """
    spath = str(path)
    spline_tol = SPLINE_TOL if spline_tol is None else float(spline_tol)
    gap_tol = GAP_TOL if gap_tol is None else float(gap_tol)
    near_gap_tol = NEAR_GAP_TOL if near_gap_tol is None else float(near_gap_tol)
    for name, val in (("spline_tol", spline_tol), ("gap_tol", gap_tol),
                      ("near_gap_tol", near_gap_tol)):
        if not (val > 0.0 and math.isfinite(val)):
            raise CadError(f"{spath}: {name} must be a positive length in metres, got {val!r}")
    if spline_tol < SPLINE_TOL_MIN:
        raise CadError(f"{spath}: spline_tol {spline_tol:g} m is finer than {SPLINE_TOL_MIN:g} m "
                       f"(0.1 um), which is already far below any seed")

    doc, warnings = _read(Path(path), spath)
    insunits = doc.header.get("$INSUNITS")  # None: not in the header (never in R12 files)
    factor, source_units, unit_warnings = resolve_units(insunits, units, spath)
    warnings.extend(unit_warnings)

    reader = _Reader(doc, spath, factor, spline_tol)
    for e in doc.modelspace():
        reader.entity(e, parent_layer=None, prefix="")
    warnings.extend(reader.warnings)
    for etype, handles in sorted(reader.shape_skips.items()):
        warnings.append(
            f"{spath}: {len(handles)} {etype} entit{'y' if len(handles) == 1 else 'ies'} "
            f"(handle{'' if len(handles) == 1 else 's'} {_short_handles(handles)}) skipped: "
            f"not wall geometry cadbridge reads "
            f"(explode to lines/arcs/polylines in CAD)"
        )

    if not reader.prims:
        skipped = ", ".join(f"{k} {v}" for k, v in sorted(reader.skipped.items())) or "nothing"
        damaged = [w for w in warnings if w.startswith(f"{spath}: damaged DXF (")]
        if damaged:  # a file cut off or corrupted before its geometry: say so, not "empty"
            raise CadError(
                f"{damaged[0].removesuffix('; read with ezdxf.recover')}: no wall geometry could be "
                f"recovered (skipped: {skipped}); the file is truncated or corrupt, export it again"
            )
        paper = sum(1 for layout in doc.layouts if not layout.is_modelspace
                    for e in layout if e.dxftype() in WALL_TYPES)
        where = (f"; {paper} such entities are in paper space (a layout): cadbridge reads model "
                 f"space, move them there in CAD" if paper else "")
        raise CadError(
            f"{spath}: drawing has no geometry (no LINE, ARC, CIRCLE, polyline, ELLIPSE or SPLINE "
            f"in model space; skipped: {skipped}){where}"
        )

    hidden = {}
    for key, name in reader.layer_names.items():
        table = doc.layers.get(name) if doc.layers.has_entry(name) else None
        if table is not None and (table.is_frozen() or table.is_off()):
            hidden[name] = "frozen" if table.is_frozen() else "off"
    layers: dict[str, Layer] = {}
    for key, prims in reader.prims.items():
        name = reader.layer_names[key]
        layer = Layer(name=name)
        for p in prims:
            if isinstance(p, Segment):
                layer.segments.append(p)
            elif isinstance(p, Arc):
                layer.arcs.append(p)
            else:
                layer.elliptic_arcs.append(p)
        unique, copies = drop_copies(prims)
        told = {}  # (copy's handle, entity, original's handle, entity) -> pieces
        for c, first in copies:
            k = (c.source.handle, c.source.entity, first.source.handle, first.source.entity)
            told[k] = told.get(k, 0) + 1
        for (h, ent, h0, ent0), n in told.items():
            what = (f"draws {n} piece{'s' if n > 1 else ''} of itself twice" if h == h0 else
                    f"draws the same {ent} as handle {h0}" if ent == ent0 else
                    f"draws the same curve as handle {h0} ({ent0})")
            warnings.append(f"{spath}: layer {name}: handle {h} {what}"
                            f"{f' ({n} pieces)' if n > 1 and h != h0 else ''}; the copy is left "
                            f"out (of the layer's outlines, and of its walls: a wall drawn twice "
                            f"would push seeds with twice its stiffness)")
        closed, open_chains, gaps = build_chains(unique, name, gap_tol, near_gap_tol)
        for c in closed:
            poly, valid = chain_polygon(c, CHORD_TOL)
            if poly is None:  # encloses nothing: keep it as an open chain
                layer.chains.append(c)
                continue
            if not valid:
                warnings.append(
                    f"{spath}: layer {name}: closed loop through handles "
                    f"{_short_handles(c.handles)} crosses itself (invalid polygon)"
                )
            layer.loops.append(poly)
            layer.closed_chains.append(c)
        layer.chains.extend(open_chains)
        layer.near_gaps.extend(gaps)
        for g in gaps:
            warnings.append(
                f"{spath}: layer {name}: gap of {g.size * 1e3:.4g} mm at "
                f"({g.location[0] * 1e3:.6g}, {g.location[1] * 1e3:.6g}) mm between handles "
                f"{g.handles[0]} and {g.handles[1]} nearly closes (gap_tol {gap_tol * 1e3:.3g} mm)"
            )
        layers[name] = layer
    empty = {}
    for key, kinds in reader.layer_skips.items():
        if key not in reader.prims:
            empty[reader._table_names.get(key, reader.skip_names[key])] = ", ".join(
                f"{n} {t}" for t, n in sorted(kinds.items()))
    for key, name in reader._table_names.items():
        if key not in reader.prims and key not in reader.layer_skips:
            empty[name] = "nothing"
    # a layer drawn in a paper-space layout (with a border or a note left in model space): say where
    paper: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    paper_names: dict[str, str] = {}
    for layout in doc.layouts:
        if not layout.is_modelspace:
            for e in layout:
                if e.dxftype() in WALL_TYPES or e.dxftype() == "INSERT":
                    written = _layer_text(e.dxf.get("layer", "0") or "0")
                    paper[layer_key(written)][layout.name] += 1
                    paper_names.setdefault(layer_key(written), written)
    by_key = {layer_key(k): k for k in empty}
    for key, where in paper.items():
        if key in reader.prims:
            continue
        name = by_key.get(key) or reader._table_names.get(key) or paper_names[key]
        n = sum(where.values())
        held = empty.get(name, "nothing")
        empty[name] = (f"{held} in model space; {n} entit{'y' if n == 1 else 'ies'} in paper "
                       f"space (layout {', '.join(where)}), which cadbridge does not read: move "
                       f"{'it' if n == 1 else 'them'} to model space in CAD")
    return Drawing(path=spath, source_units=source_units, layers=layers,
                   skipped=dict(sorted(reader.skipped.items())), warnings=warnings,
                   empty_layers=empty, hidden_layers=hidden)


def _layer_text(name: str) -> str:
    """A layer name as written: DXF R12 to R2004 store a character beyond their code page as
    \\U+XXXX (种子轮 is \\U+79cd\\U+5b50\\U+8f6e), which ezdxf passes through."""
    if "\\U+" not in name:
        return name
    from ezdxf.lldxf.encoding import decode_dxf_unicode

    return decode_dxf_unicode(name)


def _short_handles(handles: list[str], n: int = 4) -> str:
    handles = list(dict.fromkeys(handles))  # a polyline's pieces share its handle: name it once
    if len(handles) <= n:
        return ", ".join(handles)
    return ", ".join(handles[:n]) + f", ... ({len(handles)} entities)"


# --------------------------------------------------------------------------- reading the file


def _read(p: Path, spath: str):
    """Open the file with ezdxf; fall back to ezdxf.recover on structure errors.

    Returns:
        (doc, warnings: list[str])
    """
    import ezdxf
    from ezdxf import recover
    from ezdxf.lldxf.const import DXFError

    if not p.exists():
        raise CadError(f"{spath}: no such file")
    if p.is_dir():
        raise CadError(f"{spath}: is a directory, expected a DXF file")
    try:
        with open(p, "rb") as fh:
            head = fh.read(4096)
    except OSError as exc:
        raise CadError(f"{spath}: cannot read: {exc.strerror or exc}") from None
    if head.startswith(_DWG_MAGIC):
        version = head[:6].decode("ascii", "replace")
        raise CadError(
            f"{spath}: is a DWG file ({version}); DWG is not supported, export the drawing as DXF"
        )
    if not head.strip():
        raise CadError(f"{spath}: is empty, expected a DXF file")
    if not head.startswith(_BINARY_DXF) and b"\x00" in head:
        raise CadError(f"{spath}: is not a DXF file (binary data)")

    warnings: list[str] = []
    data = None  # the file without a UTF-8 byte-order mark, when it has one (Notepad saves it)
    if head.startswith(_UTF8_BOM):
        data = p.read_bytes()[len(_UTF8_BOM):]
        warnings.append(f"{spath}: starts with a UTF-8 byte-order mark, which DXF files do not have; "
                        f"read without it")
    try:
        doc = (ezdxf.readfile(spath) if data is None
               else ezdxf.read(io.StringIO(data.decode("utf-8", errors="replace"), newline=None)))
        return doc, warnings
    except (DXFError, ValueError, UnicodeDecodeError) as exc:
        first = _one_line(exc)
    except OSError as exc:  # ezdxf: "File ... is not a DXF file." (no DXF tag structure)
        if "not a DXF file" in str(exc):
            raise CadError(f"{spath}: is not a DXF file (no DXF group code / value structure)") \
                from None
        raise CadError(f"{spath}: cannot read: {_one_line(exc)}") from None
    except Exception as exc:  # ezdxf raising anything else on a bad file
        first = _one_line(exc)

    # Recover: collect the auditor's findings and ezdxf's own log messages while it works.
    records: list[str] = []

    class _Collect(logging.Handler):
        def emit(self, record):
            records.append(record.getMessage())

    logger = logging.getLogger("ezdxf")
    handler = _Collect(level=logging.WARNING)
    old_propagate = logger.propagate
    logger.addHandler(handler)
    logger.propagate = False
    try:
        doc, auditor = recover.readfile(spath) if data is None else recover.read(io.BytesIO(data))
    except Exception as exc:
        raise CadError(
            f"{spath}: is not a readable DXF file ({first}; recover: {_one_line(exc)})"
        ) from None
    finally:
        logger.removeHandler(handler)
        logger.propagate = old_propagate
    warnings.append(f"{spath}: damaged DXF ({first}); read with ezdxf.recover")
    for msg in records:
        warnings.append(f"{spath}: recover: {_one_line(msg)}")
    for entry in list(auditor.errors) + list(auditor.fixes):
        warnings.append(f"{spath}: audit: {_one_line(entry.message)}")
    return doc, warnings


def _one_line(x) -> str:
    return " ".join(str(x).split())


# --------------------------------------------------------------------------- entities


class _Reader:
    """Walks model space (and block content) and collects primitives per layer (key: ``layer_key``)."""

    def __init__(self, doc, spath: str, factor: float, spline_tol: float):
        self.doc = doc
        self.spath = spath
        self.f = factor
        self.spline_tol_du = spline_tol / factor  # in drawing units
        self.prims: dict[str, list] = defaultdict(list)
        self.n_prims = 0  # primitives added so far (an entity that adds none gave no wall)
        self.layer_names: dict[str, str] = {}
        self.skipped: dict[str, int] = defaultdict(int)
        self.shape_skips: dict[str, list[str]] = defaultdict(list)
        self.warnings: list[str] = []
        self._table_names = {}
        self._degenerate_checked: set[str] = set()  # blocks cleared by _drop_degenerate_round
        self._expanding: list[str] = []  # the blocks being expanded, outermost first (_insert)
        # per layer key: entity type -> count of what was read there but gave no wall
        self.layer_skips: dict[str, dict] = defaultdict(lambda: defaultdict(int))
        self.skip_names: dict[str, str] = {}  # layer key -> the name as first written
        self._frozen: set[str] = set()  # layer keys of frozen layers (a reference there is hidden)
        for lay in doc.layers:
            name = _layer_text(lay.dxf.name)
            self._table_names.setdefault(layer_key(name), name)
            if lay.is_frozen():
                self._frozen.add(layer_key(name))

    # ---- helpers
    def _where(self, etype: str, handle: str) -> str:
        return f"{self.spath}: {etype} handle {handle}"

    def _add(self, layer: str, prim) -> None:
        for name, value in vars(prim).items():
            if isinstance(value, (float, np.ndarray)) and not np.isfinite(value).all():
                src = prim.source
                raise CadError(f"{self._where(src.entity, src.handle)}: non-finite {name} "
                               f"({_one_line(value)}); expected finite coordinates")
        key = layer_key(layer)
        if key not in self.layer_names:
            self.layer_names[key] = self._table_names.get(key, layer)
        self.prims[key].append(prim)
        self.n_prims += 1

    def _warn(self, msg: str) -> None:
        self.warnings.append(msg)

    def _skip(self, etype: str, handle: str) -> None:
        self.skipped[etype] += 1
        if etype in SHAPE_TYPES:
            self.shape_skips[etype].append(handle)

    def _zsign(self, e, etype: str, handle: str) -> float:
        """+1 for extrusion +Z, -1 for -Z; CadError for any other extrusion."""
        ex = e.dxf.get("extrusion", (0.0, 0.0, 1.0))
        x, y, z = float(ex[0]), float(ex[1]), float(ex[2])
        n = math.sqrt(x * x + y * y + z * z)
        if not (n > 0.0) or abs(x) > PLANE_TOL * n or abs(y) > PLANE_TOL * n:
            raise CadError(
                f"{self._where(etype, handle)}: not parallel to the xy-plane "
                f"(extrusion ({x:g}, {y:g}, {z:g})); only 2D drawings in the xy-plane are supported"
            )
        return 1.0 if z > 0 else -1.0

    def _check_flat(self, zs, etype: str, handle: str, size: float) -> None:
        zs = np.asarray(zs, dtype=np.float64)
        if zs.size and float(zs.max() - zs.min()) > PLANE_TOL * max(1.0, size):
            raise CadError(
                f"{self._where(etype, handle)}: out of the xy-plane (z varies from "
                f"{zs.min():g} to {zs.max():g}); only 2D drawings in the xy-plane are supported"
            )

    # ---- dispatch
    def entity(self, e, parent_layer: str | None, prefix: str) -> None:
        etype = e.dxftype()
        own = e.dxf.get("handle", None)
        if own is None:
            src = getattr(e, "source_of_copy", None)
            own = src.dxf.get("handle", None) if src is not None else None
        handle = f"{prefix}/{own or '?'}" if prefix else str(own or "?")
        layer = _layer_text(e.dxf.get("layer", "0") or "0")
        if parent_layer is not None and layer_key(layer) == "0":
            layer = parent_layer
        if etype in WALL_TYPES and e.dxf.get("invisible", 0):
            self._warn(f"{self._where(etype, handle)}: invisible in the drawing; skipped (make it "
                       f"visible in CAD if it is a wall)")
            self.skipped[etype] += 1
            self.layer_skips[layer_key(layer)][f"invisible {etype}"] += 1
            self.skip_names.setdefault(layer_key(layer), layer)
            return
        if etype == "INSERT" and layer_key(layer) in self._frozen:
            self._warn(f"{self._where('INSERT', handle)}: block {e.dxf.get('name', '?')!r} is "
                       f"placed on frozen layer {layer}, so CAD shows none of it; skipped (thaw "
                       f"the layer in CAD if it is part of the meter)")
            self.skipped["INSERT"] += 1
            self.layer_skips[layer_key(layer)]["INSERT on a frozen layer"] += 1
            self.skip_names.setdefault(layer_key(layer), layer)
            return
        n_before = self.n_prims
        try:
            if etype == "LINE":
                self._line(e, layer, handle)
            elif etype == "ARC":
                self._arc(e, layer, handle)
            elif etype == "CIRCLE":
                self._circle(e, layer, handle)
            elif etype == "LWPOLYLINE":
                self._lwpolyline(e, layer, handle)
            elif etype == "POLYLINE":
                self._polyline(e, layer, handle)
            elif etype == "ELLIPSE":
                self._ellipse(e, layer, handle)
            elif etype == "SPLINE":
                self._spline(e, layer, handle)
            elif etype == "INSERT":
                self._insert(e, layer, handle)
            elif etype == "HATCH" and e.dxf.get("associative", 0):
                self.skipped[etype] += 1  # its boundary is drawn (and read) as entities of its own
            else:
                self._skip(etype, handle)
            if etype != "INSERT" and self.n_prims == n_before:
                # read here but no wall came of it: skipped, or degenerate (zero length ...)
                self.layer_skips[layer_key(layer)][etype if etype not in WALL_TYPES
                                                  else f"degenerate {etype}"] += 1
                self.skip_names.setdefault(layer_key(layer), layer)
        except CadError:
            raise
        except Exception as exc:  # malformed entity data that ezdxf did not catch
            raise CadError(f"{self._where(etype, handle)}: cannot be read ({_one_line(exc)})") \
                from None

    # ---- LINE
    def _line(self, e, layer, handle):
        p0, p1 = e.dxf.start, e.dxf.end
        size = max(abs(p0.x), abs(p0.y), abs(p1.x), abs(p1.y))
        self._check_flat([p0.z, p1.z], "LINE", handle, size)
        a = np.array([p0.x, p0.y]) * self.f
        b = np.array([p1.x, p1.y]) * self.f
        if math.hypot(*(b - a)) <= DEGENERATE_TOL:
            self._warn(f"{self._where('LINE', handle)}: zero-length line skipped")
            return
        self._add(layer, Segment(a, b, Source(layer, handle, "LINE")))

    # ---- ARC / CIRCLE
    def _arc(self, e, layer, handle):
        s = self._zsign(e, "ARC", handle)
        c = e.dxf.center
        r = float(e.dxf.radius) * self.f
        if not (abs(r) > DEGENERATE_TOL):
            self._warn(f"{self._where('ARC', handle)}: zero-radius arc skipped")
            return
        a0 = math.radians(float(e.dxf.start_angle))
        a1 = math.radians(float(e.dxf.end_angle))
        if s < 0:  # OCS x = world -x: mirror, CCW order reverses
            a0, a1 = math.pi - a1, math.pi - a0
        center = np.array([s * c.x, c.y]) * self.f
        arc = make_arc(center, abs(r), a0, a1, Source(layer, handle, "ARC"))
        if arc is None:
            self._warn(f"{self._where('ARC', handle)}: arc with zero span "
                       f"(start angle = end angle) skipped")
            return
        self._add(layer, arc)

    def _circle(self, e, layer, handle):
        s = self._zsign(e, "CIRCLE", handle)
        c = e.dxf.center
        r = float(e.dxf.radius) * self.f
        if not (abs(r) > DEGENERATE_TOL):
            self._warn(f"{self._where('CIRCLE', handle)}: zero-radius circle skipped")
            return
        center = np.array([s * c.x, c.y]) * self.f
        self._add(layer, Arc(center, abs(r), 0.0, TWO_PI, Source(layer, handle, "CIRCLE")))

    # ---- polylines
    def _lwpolyline(self, e, layer, handle):
        s = self._zsign(e, "LWPOLYLINE", handle)
        widths = [float(e.dxf.get("const_width", 0.0) or 0.0)]
        widths += [max(float(a), float(b)) for a, b in e.get_points("se")]
        self._width_warning("LWPOLYLINE", handle, widths)
        pts = [(s * x, y, s * b) for x, y, b in e.get_points("xyb")]
        self._bulged(pts, bool(e.closed), layer, handle, "LWPOLYLINE")

    def _width_warning(self, etype: str, handle: str, widths) -> None:
        """A polyline drawn with a width (in drawing units) is read as its centre line: say so."""
        if max(widths, default=0.0) > 0.0:
            self._warn(f"{self._where(etype, handle)}: width {max(widths) * self.f * 1e3:.4g} mm "
                       f"ignored: the wall is the centre line (draw both faces of a thick wall)")

    def _polyline(self, e, layer, handle):
        if e.is_2d_polyline:
            s = self._zsign(e, "POLYLINE", handle)
            pts = []
            widths = [float(e.dxf.get(k, 0.0) or 0.0)
                      for k in ("default_start_width", "default_end_width")]
            for v in e.vertices:
                if v.dxf.get("flags", 0) & 16:  # spline frame control point: not on the curve
                    continue
                loc = v.dxf.location
                pts.append((s * loc.x, loc.y, s * float(v.dxf.get("bulge", 0.0))))
                widths += [float(v.dxf.get(k, 0.0) or 0.0) for k in ("start_width", "end_width")]
            self._width_warning("POLYLINE", handle, widths)
            self._bulged(pts, bool(e.is_closed), layer, handle, "POLYLINE")
        elif e.is_3d_polyline:
            locs = [v.dxf.location for v in e.vertices if not (v.dxf.get("flags", 0) & 16)]
            size = max([max(abs(p.x), abs(p.y)) for p in locs] or [0.0])
            self._check_flat([p.z for p in locs], "POLYLINE", handle, size)
            pts = [(p.x, p.y, 0.0) for p in locs]
            self._bulged(pts, bool(e.is_closed), layer, handle, "POLYLINE")
        else:  # polygon / polyface mesh: surfaces, not walls
            self._skip("POLYLINE", handle)

    def _bulged(self, pts, closed: bool, layer, handle, etype: str):
        """Pieces of a polyline given world vertices [(x, y, bulge)] in drawing units."""
        if closed and len(pts) > 2 and math.hypot(pts[-1][0] - pts[0][0],
                                                  pts[-1][1] - pts[0][1]) * self.f <= DEGENERATE_TOL:
            pts = pts[:-1]  # closed and also ending on its first vertex, as many exports write it
        n = len(pts)
        src = Source(layer, handle, etype)
        npieces = n if closed else n - 1
        dropped = 0
        added = 0
        for i in range(max(0, npieces)):
            x0, y0, b = pts[i]
            x1, y1, _ = pts[(i + 1) % n]
            p0 = np.array([x0, y0]) * self.f
            p1 = np.array([x1, y1]) * self.f
            d = p1 - p0
            chord = math.hypot(*d)
            if chord <= DEGENERATE_TOL:
                dropped += 1
                continue
            if abs(b) * 0.5 * chord <= BULGE_FLAT_TOL:  # the arc's sagitta, |b| chord / 2
                self._add(layer, Segment(p0, p1, src))
                added += 1
                continue
            prim = _bulge_arc(p0, p1, b, src)
            self._add(layer, prim if prim is not None else Segment(p0, p1, src))
            added += 1
        if dropped:
            self._warn(f"{self._where(etype, handle)}: {dropped} zero-length piece(s) "
                       f"(duplicate points) dropped")
        if added == 0:
            self._warn(f"{self._where(etype, handle)}: polyline without length skipped")

    # ---- ELLIPSE
    def _ellipse(self, e, layer, handle):
        self._zsign(e, "ELLIPSE", handle)
        c = e.dxf.center
        m = e.dxf.major_axis
        ratio = float(e.dxf.ratio)
        size = max(abs(c.x), abs(c.y), abs(m.x), abs(m.y))
        if abs(m.z) > PLANE_TOL * max(1.0, size):
            raise CadError(f"{self._where('ELLIPSE', handle)}: major axis out of the xy-plane")
        major = np.array([m.x, m.y]) * self.f
        a = math.hypot(*major)
        if a <= DEGENERATE_TOL or abs(ratio) * a <= DEGENERATE_TOL:
            self._warn(f"{self._where('ELLIPSE', handle)}: degenerate ellipse (zero axis) skipped")
            return
        ex = e.dxf.get("extrusion", (0.0, 0.0, 1.0))
        t0 = float(e.dxf.get("start_param", 0.0))
        t1 = float(e.dxf.get("end_param", TWO_PI))
        full = abs(abs(t1 - t0) - TWO_PI) < 1e-9  # DXF writers round 2π differently
        # DXF minor axis = extrusion × major · ratio. With -Z it is rot(-90°)(major): the curve
        # runs clockwise in world; t' = -t turns it into the CCW form of the contract.
        if float(ex[2]) < 0:
            t0, t1 = -t1, -t0
        center = np.array([c.x, c.y]) * self.f
        arc = make_elliptic_arc(center, major, abs(ratio), t0, t1,
                                Source(layer, handle, "ELLIPSE"), full=full)
        if arc is None:
            self._warn(f"{self._where('ELLIPSE', handle)}: elliptic arc with zero span skipped")
            return
        self._add(layer, arc)

    # ---- SPLINE
    def _spline(self, e, layer, handle):
        ctrl = np.asarray([tuple(p) for p in e.control_points] or [(0, 0, 0)], dtype=np.float64)
        fit = np.asarray([tuple(p) for p in e.fit_points] or [(0, 0, 0)], dtype=np.float64)
        allp = np.vstack([ctrl, fit])
        size = float(np.abs(allp[:, :2]).max())
        zs = ctrl[:, 2] if len(e.control_points) else fit[:, 2]
        self._check_flat(zs, "SPLINE", handle, size)
        pts = _flatten_spline(e, self.spline_tol_du) * self.f
        if bool(e.closed) and len(pts) > 1:
            gap = float(np.hypot(*(pts[-1] - pts[0])))
            if gap > DEGENERATE_TOL:
                # ezdxf issue #851: a spline flagged closed whose data is an open curve (as some
                # CAD programs write it) flattens open; close it with a straight segment.
                pts = np.vstack([pts, pts[:1]])
                self._warn(f"{self._where('SPLINE', handle)}: closed spline whose curve ends "
                           f"{gap * 1e3:.4g} mm apart; closed with a straight segment")
            else:
                pts[-1] = pts[0]
        src = Source(layer, handle, "SPLINE")
        added = 0
        for p0, p1 in zip(pts[:-1], pts[1:]):
            if math.hypot(*(p1 - p0)) <= DEGENERATE_TOL:
                continue
            self._add(layer, Segment(p0, p1, src))
            added += 1
        if added == 0:
            self._warn(f"{self._where('SPLINE', handle)}: spline without length skipped")

    # ---- INSERT / MINSERT
    def _check_nested(self, e, handle) -> None:
        """Refuse block references nested in `e` that ezdxf's expansion would misplace
        (`_nested_problem`): a silently distorted wall is worse than an error."""
        sx, sy = float(e.dxf.get("xscale", 1.0)), float(e.dxf.get("yscale", 1.0))
        if float(e.dxf.get("extrusion", (0.0, 0.0, 1.0))[2]) < 0.0:
            sx = -sx  # mirrored through its OCS: x runs the other way in the world
        for child in self.doc.blocks.get(e.dxf.name):
            if child.dxftype() != "INSERT" or not self._has_walls(child.dxf.name):
                continue  # a symbol or a title block with no wall geometry is not placed
            why = _nested_problem(sx, sy, child)
            if why is not None:
                raise CadError(
                    f"{self._where('INSERT', handle)}: block {e.dxf.name!r} holds block "
                    f"{child.dxf.name!r} (handle {child.dxf.handle}) {why}, which cadbridge cannot "
                    f"place exactly; explode the outer block (or that reference) in CAD")

    def _has_walls(self, name: str, depth: int = 0) -> bool:
        """True if block `name` (or a block it references) holds wall geometry."""
        block = self.doc.blocks.get(name)
        if block is None or depth > 16:
            return False
        for child in block:
            kind = child.dxftype()
            if kind in WALL_TYPES or (kind == "INSERT" and self._has_walls(child.dxf.name,
                                                                           depth + 1)):
                return True
        return False

    def _drop_degenerate_round(self, name: str) -> None:
        """Before block `name` is expanded with a non-uniform scale, remove (from this in-memory
        copy of the drawing, with a warning each) its ARCs and CIRCLEs of zero radius or zero
        span. ezdxf turns the others into ELLIPSEs, but drops a zero-radius one silently and makes
        a zero-span ARC a whole ellipse: a closed wall the drawing does not have."""
        if name in self._degenerate_checked:
            return
        self._degenerate_checked.add(name)
        block = self.doc.blocks.get(name)
        for child in list(block):
            kind = child.dxftype()
            if kind not in ("ARC", "CIRCLE"):
                continue
            where = f"{self.spath}: {kind} handle {child.dxf.get('handle', '?')} in block {name!r}"
            if not (abs(float(child.dxf.radius)) * self.f > DEGENERATE_TOL):
                self._warn(f"{where}: zero-radius {kind.lower()} skipped")
            elif kind == "ARC" and _zero_span(math.radians(float(child.dxf.start_angle)),
                                              math.radians(float(child.dxf.end_angle))):
                self._warn(f"{where}: arc with zero span (start angle = end angle) skipped")
            else:
                continue
            block.delete_entity(child)

    def _insert(self, e, layer, handle):
        if self.doc.blocks.get(e.dxf.name) is None:
            self._warn(f"{self._where('INSERT', handle)}: block {e.dxf.name!r} is not defined; "
                       f"INSERT skipped")
            self.skipped["INSERT"] += 1
            return
        block = self.doc.blocks.get(e.dxf.name)
        if block.block is not None and block.block.is_xref:
            path = block.block.dxf.get("xref_path", "") or "?"
            self._warn(f"{self._where('INSERT', handle)}: block {e.dxf.name!r} is an external "
                       f"reference to {path}, which is not read; bind it in CAD (XBIND / Bind) to "
                       f"include its geometry; INSERT skipped")
            self.skipped["INSERT"] += 1
            return
        name = e.dxf.name
        if name in self._expanding:  # it would be expanded forever (Python's recursion limit)
            chain = " -> ".join(repr(b) for b in self._expanding[self._expanding.index(name):] + [name])
            raise CadError(f"{self._where('INSERT', handle)}: block {name!r} contains itself "
                           f"({chain}); remove that reference from the block in CAD")
        self._check_nested(e, handle)
        sx, sy = float(e.dxf.get("xscale", 1.0)), float(e.dxf.get("yscale", 1.0))
        if abs(abs(sx) - abs(sy)) > 1e-9 * max(abs(sx), abs(sy)):
            self._drop_degenerate_round(name)
        inserts = list(e.multi_insert()) if e.mcount > 1 else [e]
        self._expanding.append(name)
        # each copy of an array (MINSERT) by its place in it: "2F[1,2]" is row 1, column 2 (ezdxf
        # yields them row by row, one per distinct place: a zero spacing gives one column)
        cols = int(e.dxf.get("column_count", 1) or 1) if e.dxf.get("column_spacing", 0.0) else 1
        try:
            for k, ins in enumerate(inserts):
                where = f"{handle}[{k // cols},{k % cols}]" if len(inserts) > 1 else handle
                for child in ins.virtual_entities():
                    self.entity(child, parent_layer=layer, prefix=where)
        finally:
            self._expanding.pop()
        for att in e.attribs:  # attached attributes are text
            self.skipped[att.dxftype()] += 1


def _max_deviation(curve: np.ndarray, poly: np.ndarray) -> float:
    """Largest distance from the points `curve` (N, 2) to the polyline `poly` (K, 2): all pairs
    for small inputs, else each point's nearest segment from a shapely STRtree (memory and time
    ~ N log K: a traced outline of 1000 control points is 64 000 samples)."""
    if len(curve) * len(poly) > 20000:
        import shapely

        segs = shapely.linestrings(np.stack([poly[:-1], poly[1:]], axis=1))
        _, dist = shapely.STRtree(segs).query_nearest(shapely.points(curve), return_distance=True,
                                                      all_matches=False)
        return float(dist.max())
    a, b = poly[:-1], poly[1:]
    ab = b - a
    l2 = np.maximum((ab * ab).sum(axis=1), 1e-300)
    ap = curve[:, None, :] - a[None, :, :]
    t = np.clip((ap * ab[None]).sum(axis=2) / l2[None], 0.0, 1.0)
    d = ap - t[..., None] * ab[None]
    return float(np.sqrt((d * d).sum(axis=2).min(axis=1)).max())


def _flatten_spline(e, tol: float) -> np.ndarray:
    """(K, 2) points [drawing units] of a SPLINE within `tol` of the curve.

    ezdxf's `flattening` is kept where it meets the tolerance (checked against 64 samples per
    knot span): it tests only each chord's midpoint and was seen 30x off on a 5-point cubic, and
    it runs over the whole knot vector, which for an unclamped (periodic, as ezdxf's set_closed()
    and LibreCAD write) spline holds p spans of garbage at each end. Otherwise the curve is
    subdivided here over its valid domain [t_p, t_n] (p the degree, n the number of control
    points) until the points at 1/4, 1/2 and 3/4 of every piece are within 0.8 `tol` of its
    chord."""
    bs = e.construction_tool()
    p, n = bs.degree, bs.count
    knots = np.asarray(bs.knots(), dtype=np.float64)
    t0, t1 = float(knots[p]), float(knots[n])
    spans = np.unique(knots[(knots >= t0) & (knots <= t1)])

    def at(ts):
        return np.array([(q.x, q.y) for q in bs.points(list(ts))], dtype=np.float64)

    if knots[0] == t0 and knots[-1] == t1:  # clamped: ezdxf's own points, if within tol
        dense = at(np.concatenate([np.linspace(a, b, 64, endpoint=False) for a, b in
                                   zip(spans[:-1], spans[1:])] + [[t1]]))
        pts = np.array([(q.x, q.y) for q in e.flattening(tol)], dtype=np.float64)
        if len(pts) > 1 and _max_deviation(dense, pts) <= tol:
            return pts
    ts = list(np.concatenate([np.linspace(a, b, 4, endpoint=False) for a, b in
                              zip(spans[:-1], spans[1:])] + [[t1]]))
    out_t = [ts[0]]
    stack = [(b, a, 0) for a, b in reversed(list(zip(ts[:-1], ts[1:])))]
    while stack:  # depth first, left to right: out_t stays sorted
        tb, ta, depth = stack.pop()
        pa, q1, pm, q3, pb = at([ta, 0.75 * ta + 0.25 * tb, 0.5 * (ta + tb),
                                 0.25 * ta + 0.75 * tb, tb])
        # 0.8 tol: the three points tested sit near, not at, a piece's farthest point
        if depth < 30 and _max_deviation(np.array([q1, pm, q3]), np.array([pa, pb])) > 0.8 * tol:
            tm = 0.5 * (ta + tb)
            stack.append((tb, tm, depth + 1))
            stack.append((tm, ta, depth + 1))
            continue
        out_t.append(tb)
    return at(out_t)


def _nested_problem(sx: float, sy: float, child) -> str | None:
    """Why ezdxf would place the block reference `child` (an INSERT in a block inserted with
    scales sx, sy) wrongly, or None. Its transform keeps a nested INSERT a rotation and two
    scales: a child turned inside a non-uniform scale (by other than a multiple of 180 degrees)
    is sheared, or at 90 degrees has its axes swapped, which that gets wrong (the result was
    distorted, not refused: a 90-degree child of a (2, 1) block came out twice as long); and a
    nested MINSERT
    keeps its row and column spacing unscaled and unmirrored."""
    nonuniform = not math.isclose(abs(sx), abs(sy), rel_tol=1e-9)
    rot = float(child.dxf.get("rotation", 0.0)) % 180.0
    if nonuniform and min(rot, 180.0 - rot) > 1e-9:
        return (f"turned {float(child.dxf.get('rotation', 0.0)):g} degrees inside a block scaled "
                f"non-uniformly ({sx:g}, {sy:g})")
    if child.mcount > 1 and not (math.isclose(sx, 1.0, rel_tol=1e-9)
                                 and math.isclose(sy, 1.0, rel_tol=1e-9)):
        return f"an array (MINSERT) inside a block scaled or mirrored ({sx:g}, {sy:g})"
    return None


def _zero_span(start: float, end: float) -> bool:
    """True if the CCW angles [rad] span nothing (``make_arc`` would return None)."""
    s0, s1 = normalize_span(start, end)
    return s1 - s0 <= ANGLE_TOL


def _bulge_arc(p0: np.ndarray, p1: np.ndarray, bulge: float, src: Source) -> Arc:
    """The exact arc of a polyline piece from p0 to p1 [m] with `bulge` = tan(θ/4) (θ the signed
    included angle, > 0 counter-clockwise).

    Centre = midpoint + (1 - b²)/(4b) · rot90(p1 - p0), radius = |p1 - p0|·(1 + b²)/(4|b|).
    A CCW piece (b > 0) runs start→end as the Arc does; a CW piece is the CCW Arc from p1 to p0.
    """
    d = p1 - p0
    chord = math.hypot(*d)
    b = float(bulge)
    center = 0.5 * (p0 + p1) + (1.0 - b * b) / (4.0 * b) * np.array([-d[1], d[0]])
    r = chord * (1.0 + b * b) / (4.0 * abs(b))
    span = 4.0 * math.atan(abs(b))
    first = p0 if b > 0 else p1
    a0 = math.atan2(first[1] - center[1], first[0] - center[0])
    return make_arc(center, r, a0, a0 + span, src, full=False)
