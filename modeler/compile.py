"""`compile_scene(scene) -> (Model, CompileInfo)`: the only code that turns a scene into solver arrays.

What it does, in order:
    1. material index space: the seeds' materials, then the walls' (scene order), shared by seeds
       and walls (`solver.model`);
    2. walls: every segment / arc / elliptic arc of each part's layers, in the part's frame at
       t = 0 (= the world frame), with its part and material index; a stretch a part draws twice
       is kept once (exact copies here, overlaps in `modeler.overlaps`), each named in a warning;
    3. parts: motion knot tables (`modeler.motion`), padded to a common K by repeating the last
       knot; rotation centre given or detected ("auto"); a part whose walls move faster than
       WALL_SPEED_MAX (3000 rpm typed for 30) is named in a warning, one faster than SPEED_LIMIT
       refused (as a feed's velocity and gravity beyond GRAVITY_LIMIT: a unit mistake);
    4. seeds: placed by the feeds (`modeler.feeds`), masses m = ρ·t·area and inertias I = ρ·t·J
       from `solver.shapes`;
    5. the (M, M) pair tables, resolving kn "auto" / "elastic" (`modeler.materials`);
    6. sensors, domain (drawing box + margin, or the scene's box);
    7. the time step: ``dt = "auto"`` is `solver.timestep.stable_dt` with the safety
       ``run.dt_safety`` (default `solver.timestep.AUTO_SAFETY`, 20 steps per contact); an explicit
       dt above the engine's limit (`solver.timestep.DT_SAFETY`) is a SceneError stating the limit.

`CompileInfo` (a dict with attribute access) carries what the report and run.json need and the
solver does not: ``cells``, ``wheel_rpm``, ``release_rate`` (``[report] release_rate``
[seeds/s] or None), ``wheel_part``, ``forward_speed_kmh``, ``formats``, ``drawing_summary``,
``scene_dict`` (resolved scene, JSON-serialisable), ``report_sensor`` (the sensor the report
counts: ``[report] sensor``, or the only sensor, or None), plus ``dt``, ``dt_limit``, ``kn_max``,
``part_layers``, ``feed_capacity``, ``presets``.
"""

from __future__ import annotations

import math

import numpy as np

from cadbridge.primitives import curve_key
from modeler.checks import layer_primitives
from modeler.errors import SceneError
from modeler.feeds import place_feeds, region_polygon, wall_lines
from modeler.materials import EPS_IMPACT, G_STANDARD, auto_kn, elastic_kn
from modeler.motion import count_cells, detect_center, motion_table, steady_rpm
from modeler.overlaps import trim_overlaps
from modeler.scene import NORMAL_LAWS, Scene
from modeler.sensors import sensor_arrays

__all__ = ["compile_scene", "CompileInfo", "HERTZ_MAX_OVERLAP"]

#: Overlap, as a fraction of the smaller semi-axis, at which the Hertz tangent stiffness is taken
#: for the time-step limit (the engine's deep-overlap watchdog stops at 20 %).
HERTZ_MAX_OVERLAP = 0.2


class CompileInfo(dict):
    """What the report needs but the solver does not; a dict whose keys are also attributes."""

    def __getattr__(self, key):
        try:
            return self[key]
        except KeyError:
            raise AttributeError(key) from None


def _part_of_layer(scene: Scene) -> dict:
    """Lower-cased layer name -> the part whose wall it is."""
    return {lname.lower(): pname for pname, layers in scene.part_layers.items() for lname in layers}


def _region_wall_warnings(scene: Scene, label: str) -> list:
    """A feed region drawn on a layer that is also a part's wall: the seeds start inside that
    closed wall loop and can leave it only if it opens (intended for a drum; usually the FILL
    layer mapped by mistake)."""
    out = []
    walls = _part_of_layer(scene)
    for k, feed in enumerate(scene.spec.feeds):
        if isinstance(feed.region, str) and feed.region.lower() in walls:
            out.append(f"{label}: feeds[{k}].region: layer {feed.region} is also a wall of part "
                       f"{walls[feed.region.lower()]}: its seeds start inside that closed wall "
                       f"loop (meant for a drum? else draw the region on a layer of its own)")
    return out


def _sensor_warnings(scene: Scene, label: str, sensor_line, domain) -> list:
    """A sensor no seed can cross: its line (S, 4) [m] outside the domain box (4,) [m] (millimetres
    typed as metres), or drawn on a layer that is also a wall."""
    out = []
    walls = _part_of_layer(scene)
    for k, (sensor, line) in enumerate(zip(scene.spec.sensors, sensor_line)):
        x0, y0, x1, y1 = (float(v) for v in line)
        if (max(x0, x1) < domain[0] or min(x0, x1) > domain[2] or max(y0, y1) < domain[1]
                or min(y0, y1) > domain[3]):
            out.append(f"{label}: sensors[{k}]: the line ({x0:.4g}, {y0:.4g}) - ({x1:.4g}, {y1:.4g}) m "
                       f"lies outside the domain box {[round(float(v), 6) for v in domain]}: no seed "
                       f"can cross it (lengths are in metres)")
        if sensor.layer is not None and sensor.layer.lower() in walls:
            out.append(f"{label}: sensors[{k}].layer: layer {sensor.layer} is also a wall of part "
                       f"{walls[sensor.layer.lower()]}: seeds stop on it and never cross it")
    return out


def _part_gap_warnings(scene: Scene, label: str) -> list:
    """An open chain end of one layer of a part that nearly meets another layer of the same part:
    farther than the drawing's gap tolerance (so the two are not joined) but within its near-gap
    tolerance (`cadbridge.NEAR_GAP_TOL`, 0.5 mm). The drawing reports such gaps inside a layer; a
    part drawn on several layers (housing, hopper, brush) has them where its layers meet, as a
    T-junction drawn short or an end snapped to the wrong point. One warning per end, the nearest
    layer named."""
    import shapely

    from cadbridge.chains import GAP_TOL, NEAR_GAP_TOL

    out = []
    for pname, lnames in scene.part_layers.items():
        if len(lnames) < 2:
            continue
        layers = {n: scene.drawing.layer(n) for n in lnames}
        lines, owner = [], []  # every chain of the part as a polyline (0.1 um chords), and its layer
        for n, lay in layers.items():
            for c in [*lay.chains, *lay.closed_chains]:
                lines.append(shapely.LineString(c.points(1e-7)))
                owner.append(n)
        tree = shapely.STRtree(lines)
        for n, lay in layers.items():
            for chain in lay.chains:
                for end, prim in ((chain.start_point, chain.primitives[0]),
                                  (chain.end_point, chain.primitives[-1])):
                    pt = shapely.Point(float(end[0]), float(end[1]))
                    near = [(shapely.distance(lines[i], pt), owner[i])
                            for i in tree.query(pt.buffer(NEAR_GAP_TOL)) if owner[i] != n]
                    if not near:
                        continue
                    d, m = min(near)
                    if GAP_TOL < d <= NEAR_GAP_TOL:
                        out.append(f"{label}: parts.{pname}: layer {n} ends {d * 1e3:.3g} mm from "
                                   f"layer {m} at ({end[0] * 1e3:.6g}, {end[1] * 1e3:.6g}) mm "
                                   f"(handle {prim.source.handle}), not joined; join them in "
                                   f"the drawing if they should meet")
    return out


#: Walls spanning more than this [m] are named: a seed meter is well under 1 m across, and a
#: drawing in millimetres read as inches (25.4x) or metres (1000x) lands above it.
SCALE_MAX = 2.0
#: Walls spanning fewer than this many of the largest seed's widths are named (a drawing read in
#: too small a unit).
SCALE_MIN_SEEDS = 4.0
#: A moving part whose walls move faster than this [m/s] is named (a seed meter's cell wheel runs
#: at 10-60 r/min, its rim well under 2 m/s)
WALL_SPEED_MAX = 5.0
#: A part or feed faster than this [m/s] is refused: ten times any seed meter's, as mm/s typed as
#: m/s gives (a seed flung at 1000 m/s leaves through the walls and the run still "finishes")
SPEED_LIMIT = 50.0
#: Gravity above this [m/s^2] (~100 g) is refused: mm/s^2 typed as m/s^2
GRAVITY_LIMIT = 1000.0


def _scale_warnings(scene: Scene, prims) -> list:
    """A drawing read in the wrong unit runs without complaint: seeds fall metres inside a 150 m
    wheel. Name a wall extent far from a seed meter's, with the unit it was read in (messages
    without the scene's label)."""
    if not prims:
        return []
    x0, y0, x1, y1 = _bbox(prims)
    span = max(x1 - x0, y1 - y0)
    widest = max(2.0 * max(s.shape[0], s.shape[1]) for s in scene.seeds.values())
    unit = scene.drawing.source_units
    check = (f"check the drawing's unit (read as {unit}: $INSUNITS, or [drawing] units for a "
             f"drawing without it)")
    if span > SCALE_MAX:
        return [f"the walls span {span:.4g} m across; a seed meter is well under 1 m: {check}"]
    if span < SCALE_MIN_SEEDS * widest:
        return [f"the walls span {span * 1e3:.4g} mm across, less than {SCALE_MIN_SEEDS:g} seeds of "
                f"{widest * 1e3:.4g} mm: {check}"]
    return []


def _speed_warnings(scene: Scene, label: str, prims_by_part: dict, part_center, part_omega,
                    part_vel) -> tuple[list, str | None]:
    """A speed typed in the wrong unit or with a digit too many (3000 rpm for 30) runs, slowly and
    with seeds flung off or through the walls. Name a part whose walls move faster than
    WALL_SPEED_MAX at any knot (the farthest wall point from the rotation centre times the largest
    |omega|, or the largest translation speed), and a feed that throws its seeds in faster. A speed
    above SPEED_LIMIT, or gravity above GRAVITY_LIMIT, is a unit mistake (mm/s typed as m/s):
    returned as the refusal (the first; None if none), a SceneError message naming the key, that
    the caller raises once the feeds are placed (a drawing read in the wrong unit is named there
    first, by its feed region)."""
    out, refusal = [], []
    for p, (pname, pspec) in enumerate(scene.spec.parts.items()):
        kind = pspec.motion.kind
        if kind == "rotate" and prims_by_part[pname]:
            w = float(np.abs(part_omega[p]).max())
            pts = np.vstack([prim.sample(1e-6) for prim in prims_by_part[pname]])
            r = float(np.hypot(*(pts - part_center[p]).T).max())
            v = w * r
            what = (f"its walls move at up to {v:.3g} m/s ({w * 60.0 / (2.0 * math.pi):.4g} r/min at "
                    f"{r * 1e3:.4g} mm from the centre)")
            check = "check the speed (rpm is revolutions per minute) and the centre"
        elif kind == "translate":
            v = float(np.hypot(part_vel[p, :, 0], part_vel[p, :, 1]).max())
            what, check = f"it moves at up to {v:.3g} m/s", "check the velocity (m/s)"
        else:
            continue
        if v > SPEED_LIMIT:
            refusal.append(f"{label}: parts.{pname}.motion: {what}; a seed meter's walls move at a "
                           f"few m/s at most, and above {SPEED_LIMIT:g} m/s a unit is wrong: {check}")
        elif v > WALL_SPEED_MAX:
            out.append(f"{label}: parts.{pname}.motion: {what}; a seed meter's walls move well under "
                       f"{WALL_SPEED_MAX:g} m/s: {check}")
    for k, feed in enumerate(scene.spec.feeds):
        v = math.hypot(*feed.velocity)
        if v > SPEED_LIMIT:
            refusal.append(f"{label}: feeds[{k}].velocity: {v:.4g} m/s; seeds enter a meter at a "
                           f"few m/s at most, and above {SPEED_LIMIT:g} m/s a unit is wrong "
                           f"(the velocity is in m/s)")
        elif v > WALL_SPEED_MAX:
            out.append(f"{label}: feeds[{k}].velocity: {v:.4g} m/s; seeds enter a meter well under "
                       f"{WALL_SPEED_MAX:g} m/s: check the velocity (m/s)")
    g = math.hypot(*scene.spec.run.gravity)
    if g > GRAVITY_LIMIT:
        refusal.append(f"{label}: run.gravity: {g:.4g} m/s^2 ({g / 9.81:.3g} g); above "
                       f"{GRAVITY_LIMIT:g} m/s^2 a unit is wrong (gravity is in m/s^2: "
                       f"[0.0, -9.81])")
    return out, (refusal[0] if refusal else None)


#: seed and wall densities [kg/m³] outside this range are named (g/cm³ typed gives ~1)
DENSITY_RANGE = (100.0, 25000.0)
#: a forward speed [km/h] above this is named (precision planters run at 4-16 km/h)
FORWARD_SPEED_MAX = 40.0


def _plausibility_warnings(scene: Scene, label: str, mat_names, domain, prims) -> list:
    """Values that run but are most likely a slip: a density in g/cm³, gravity pointing up, a
    forward speed no planter drives, a domain box in millimetres typed as metres, no sensor at all
    (nothing is counted), a feed's fractions that do not sum to 1 (or 100) and an output interval
    longer than the run."""
    spec = scene.spec
    out = []
    for m in mat_names:
        rho = scene.materials[m].density
        if not DENSITY_RANGE[0] <= rho <= DENSITY_RANGE[1]:
            out.append(f"{label}: materials.{m}.density: {rho:g} kg/m^3; seeds are about 500-1500 "
                       f"and steel 7850 kg/m^3: check the unit (kg/m^3, not g/cm^3)")
    gx, gy = spec.run.gravity
    if gy > 0.0 and abs(gy) >= abs(gx):
        out.append(f"{label}: run.gravity: [{gx:g}, {gy:g}] m/s^2 points up (+y); the drawing's "
                   f"down is -y: gravity = [0.0, -9.81]")
    v = spec.report.forward_speed_kmh
    if v > FORWARD_SPEED_MAX:
        out.append(f"{label}: report.forward_speed_kmh: {v:g} km/h; planters sow at 4-16 km/h: "
                   f"check the unit (km/h)")
    if spec.domain.box is not None and prims:
        x0, y0, x1, y1 = _bbox(prims)
        span = max(x1 - x0, y1 - y0)
        box = max(domain[2] - domain[0], domain[3] - domain[1])
        if box > 20.0 * span:
            out.append(f"{label}: domain.box spans {box:.4g} m, {box / span:.0f} times the walls' "
                       f"{span:.4g} m: check the unit (m); seeds that leave the walls fly on "
                       f"until they leave it")
    if not spec.sensors:
        out.append(f"{label}: no [[sensors]]: no seed is counted, so the report has no statistics")
    for k, feed in enumerate(spec.feeds):
        total = sum(feed.fractions) if feed.fractions is not None else 1.0
        if abs(total - 1.0) > 1e-6 and abs(total - 100.0) > 1e-6:  # 100: given in per cent
            shares = ", ".join(f"{f / total:.3g}" for f in feed.fractions)
            out.append(f"{label}: feeds[{k}].fractions sum to {total:g}, not 1: they are taken as "
                       f"shares ({shares})")
    if spec.run.output_interval > spec.run.duration > 0.0:
        out.append(f"{label}: run.output_interval: {spec.run.output_interval:g} s is longer than "
                   f"run.duration ({spec.run.duration:g} s): the trajectory and the animation get "
                   f"only the first and last frames")
    return out


def _feed_across_loop_warnings(scene: Scene, label: str, pos, feed_of=None) -> list:
    """A feed region that crosses a closed wall loop of a part (a fill box drawn over the wheel):
    seeds are placed on both sides of that wall, some inside the part's solid outline. A region
    wholly inside a loop (the chamber of an inner-cell drum) or wholly outside is not named.
    pos (N, 2) [m]: the seeds as placed; feed_of (N,): each one's feed index."""
    import shapely

    out = []
    pos = np.asarray(pos, dtype=float).reshape(-1, 2)
    for k, feed in enumerate(scene.spec.feeds):
        region = region_polygon(feed.region, scene.drawing)
        mine = pos[np.asarray(feed_of) == k] if feed_of is not None else pos
        pts = shapely.points(mine) if len(mine) else None
        for pname, lnames in scene.part_layers.items():
            for lname in lnames:
                crossed = 0  # one warning per layer, however many of its loops
                within = np.zeros(len(mine), dtype=bool)  # inside any loop crossed (nested: once)
                for loop in scene.drawing.layer(lname).loops:
                    # across, not flush against it: region area on both sides of the outline
                    eps = 1e-9 * max(region.area, 1e-12)
                    if not (region.intersection(loop).area > eps and region.difference(loop).area > eps):
                        continue
                    crossed += 1
                    if pts is not None:
                        within |= shapely.contains(loop, pts)
                inside = int(within.sum())
                if crossed == 1:
                    out.append(f"{label}: feeds[{k}].region crosses the closed wall loop of part {pname} "
                               f"(layer {lname}): seeds are placed on both sides of that wall, {inside} "
                               f"of them inside it (draw the region clear of the part, or wholly "
                               f"inside it for a drum)")
                elif crossed > 1:
                    out.append(f"{label}: feeds[{k}].region crosses {crossed} closed wall loops of part "
                               f"{pname} (layer {lname}): seeds are placed on both sides of those walls, "
                               f"{inside} of them inside them (draw the region clear of the part, or "
                               f"wholly inside it for a drum)")
    return out


def _walls(scene: Scene, mat_index: dict):
    from solver.model import WALL_ARC, WALL_ELLIPSE_ARC, WALL_SEGMENT

    kinds, params, part, mat, layer, names = [], [], [], [], [], []
    prims_by_part = {}
    duplicates = {}  # (part, layer, handle, entity, first handle, first layer) -> pieces
    overlapping = []  # (part, layer, handle, entity, first handle, first layer, metres cut)
    for p, (pname, pspec) in enumerate(scene.spec.parts.items()):
        prims, part_layers = [], []
        seen = {}
        for lname in scene.part_layers[pname]:
            for prim in layer_primitives(scene.drawing.layers[lname]):
                key = curve_key(prim)
                if key in seen:  # drawn twice: two walls in one place push with twice the stiffness
                    first, first_layer = seen[key]
                    if first_layer == lname:  # the drawing has said so (cadbridge.drop_copies)
                        continue
                    pair = (pname, lname, prim.source.handle, prim.source.entity, first.source.handle,
                            first_layer, first.source.entity)
                    duplicates[pair] = duplicates.get(pair, 0) + 1
                    continue
                seen[key] = (prim, lname)
                prims.append(prim)
                part_layers.append(lname)
        prims, part_layers, cut = trim_overlaps(prims, part_layers)
        for (lname, handle, entity, first, first_layer), metres in cut.items():
            overlapping.append((pname, lname, handle, entity, first, first_layer, metres))
        layer.extend(part_layers)
        prims_by_part[pname] = prims
        for prim, lname in zip(prims, part_layers):
            names.append(f"{prim.source.entity} {prim.source.handle} on layer {lname}")
            row = np.zeros(8)
            name = type(prim).__name__
            if name == "Segment":
                kinds.append(WALL_SEGMENT)
                row[:4] = [prim.p0[0], prim.p0[1], prim.p1[0], prim.p1[1]]
            elif name == "Arc":
                kinds.append(WALL_ARC)
                row[:5] = [prim.center[0], prim.center[1], prim.radius, prim.start, prim.end]
            elif name == "EllipticArc":
                kinds.append(WALL_ELLIPSE_ARC)
                row[:7] = [prim.center[0], prim.center[1], prim.major[0], prim.major[1],
                           prim.ratio, prim.start, prim.end]
            else:  # pragma: no cover - cadbridge only makes these three
                raise SceneError(f"{scene.label}: parts.{pname}: unsupported primitive {name}")
            params.append(row)
            part.append(p)
            mat.append(mat_index[pspec.material])
    told = []
    for (pname, lname, handle, entity, first, first_layer, first_entity), n in duplicates.items():
        where = "" if first_layer == lname else f" on layer {first_layer}"
        same = (f"the same {entity} as handle {first}" if entity == first_entity else
                f"the same curve as handle {first} ({first_entity})")  # a CIRCLE as an ELLIPSE
        what = (f"draws {n} piece{'s' if n > 1 else ''} of itself twice" if first == handle else
                f"draws {same}{where}"
                + (f" ({n} pieces)" if n > 1 else ""))
        told.append(f"{scene.label}: parts.{pname}: layer {lname} handle {handle} {what}; the copy is "
                    f"left out (a wall drawn twice would push seeds with twice its stiffness)")
    for pname, lname, handle, entity, first, first_layer, metres in overlapping:
        where = "" if first_layer == lname else f" on layer {first_layer}"
        whom = "itself" if first == handle else f"handle {first}{where}"
        told.append(f"{scene.label}: parts.{pname}: layer {lname} handle {handle} ({entity}) runs over "
                    f"{whom} along {metres * 1e3:.4g} mm; that stretch is left out of it (two walls in "
                    f"one place would push seeds with twice the stiffness)")
    out = (np.asarray(kinds, dtype=np.int64), np.asarray(params, dtype=np.float64).reshape(-1, 8),
           np.asarray(part, dtype=np.int64), np.asarray(mat, dtype=np.int64), prims_by_part, told,
           tuple(names))
    _check_joints(scene, out[0], out[1], out[2], layer)
    return out


def _check_joints(scene: Scene, kinds, params, part, layer):
    """The engine links at most ``JOINT_MAX + 1`` wall ends at one point of a part (its
    convex / concave corner rule); refuse a drawing with more there, naming the part, the layers
    and the point, before any seed is placed."""
    from solver.walls import JOINT_MAX, JointError, wall_joints

    try:
        wall_joints(kinds, params, part)
    except JointError as exc:
        pname = list(scene.spec.parts)[exc.part]
        layers = ", ".join(dict.fromkeys(layer[w] for w in exc.walls))
        x, y = exc.point
        raise SceneError(f"{scene.label}: parts.{pname}: {len(exc.walls)} walls on layer(s) {layers} "
                         f"end at ({x:.9g}, {y:.9g}) m; at most {JOINT_MAX + 1} walls may meet at "
                         "one point: join or split them in the drawing") from None


def _bbox(prims):
    boxes = np.array([p.bbox() for p in prims])
    return (float(boxes[:, 0].min()), float(boxes[:, 1].min()), float(boxes[:, 2].max()),
            float(boxes[:, 3].max()))


def _parts(scene: Scene, prims_by_part: dict):
    kinds, centers, tables = [], [], []
    for pname, pspec in scene.spec.parts.items():
        kind, t, omega, vel = motion_table(pspec.motion)
        center = pspec.motion.center
        if center == "auto":
            if pspec.motion.kind == "rotate":
                arcs = [p for p in prims_by_part[pname] if type(p).__name__ == "Arc"]
                found = detect_center(arcs)
                if found is None:
                    raise SceneError(
                        f'{scene.label}: parts.{pname}.motion.center: "auto" found no circle (a '
                        f"CIRCLE, or arcs of one circle covering >= 180 deg) on layers "
                        f"{', '.join(scene.part_layers[pname])}; give center = [x, y] (m)")
                center = found[0]
            else:
                xmin, ymin, xmax, ymax = _bbox(prims_by_part[pname])
                center = ((xmin + xmax) / 2, (ymin + ymax) / 2)
        kinds.append(kind)
        centers.append(np.asarray(center, dtype=float))
        tables.append((t, omega, vel))
    k = max(len(t) for t, _, _ in tables)
    P = len(tables)
    part_t = np.zeros((P, k))
    part_omega = np.zeros((P, k))
    part_vel = np.zeros((P, k, 2))
    for p, (t, omega, vel) in enumerate(tables):
        n = len(t)
        part_t[p, :n], part_t[p, n:] = t, t[-1]
        part_omega[p, :n], part_omega[p, n:] = omega, omega[-1]
        part_vel[p, :n], part_vel[p, n:] = vel, vel[-1]
    return (np.asarray(kinds, dtype=np.int64), np.asarray(centers).reshape(-1, 2), part_t,
            part_omega, part_vel)


def _methods():
    try:
        from solver import contact

        names = getattr(contact, "METHODS", None) or getattr(contact, "METHOD_IDS", None)
        if names:
            return tuple(names)
    except ImportError:
        pass
    from modeler.scene import DEFAULT_METHODS

    return DEFAULT_METHODS


def _pair_tables(scene: Scene, mat_names: tuple, normal_law: int):
    """(kn, kt, restitution, friction, rolling_friction) (M, M) tables and per-pair details."""
    M = len(mat_names)
    idx = {n: i for i, n in enumerate(mat_names)}
    tabs = {k: np.zeros((M, M)) for k in ("kn", "kt", "restitution", "friction",
                                         "rolling_friction")}
    from solver.shapes import area

    # nominal mass, width and thickness of each seed material (the heaviest, narrowest, thinnest)
    nominal = {}
    for kind in scene.seeds.values():
        mat = scene.materials[kind.material]
        m = mat.density * kind.thickness * float(area(kind.shape[None, :])[0])
        w = 2.0 * min(kind.a, kind.b)
        prev = nominal.get(kind.material)
        if prev is None:
            nominal[kind.material] = (m, w, kind.thickness)
        else:
            nominal[kind.material] = (max(prev[0], m), min(prev[1], w), min(prev[2], kind.thickness))
    detail = {}
    for (a, b), pair in scene.pairs.items():
        name = f"{a}-{b}"
        seeds_here = [x for x in (a, b) if x in nominal]
        if pair.kn == "auto":
            kn = max(auto_kn(nominal[x][0], nominal[x][1], G_STANDARD) for x in seeds_here)
            if normal_law == NORMAL_LAWS["hertz"]:
                # equal force at the reference impact overlap: k_h delta^1.5 = kn delta
                d_ref = EPS_IMPACT * min(nominal[x][1] for x in seeds_here)
                kn = kn / math.sqrt(d_ref)
            how = "auto"
        elif pair.kn == "elastic":
            ma, mb = scene.materials[a], scene.materials[b]
            for m in (ma, mb):
                if m.youngs_modulus is None or m.poisson is None:
                    raise SceneError(
                        f'{scene.label}: interactions."{name}".kn: "elastic" needs youngs_modulus '
                        f'and poisson of material "{m.name}"')
            t = min(nominal[x][2] for x in seeds_here)
            kn = elastic_kn(ma.youngs_modulus, ma.poisson, mb.youngs_modulus, mb.poisson, t)
            how = "elastic"
        else:
            kn = float(pair.kn)
            how = "given"
        kt = pair.kt if pair.kt is not None else pair.kt_ratio * kn
        i, j = idx[a], idx[b]
        for key, val in (("kn", kn), ("kt", kt), ("restitution", pair.restitution),
                         ("friction", pair.friction), ("rolling_friction", pair.rolling_friction)):
            tabs[key][i, j] = tabs[key][j, i] = val
        detail[name] = {"kn": kn, "kn_rule": how, "kt": kt, "restitution": pair.restitution,
                        "friction": pair.friction, "rolling_friction": pair.rolling_friction,
                        "sources": dict(pair.sources)}
    return tabs, detail


def _drawing_summary(drawing) -> dict:
    try:
        from cadbridge.summary import summarize

        return summarize(drawing)
    except ImportError:
        layers = {}
        for name, layer in drawing.layers.items():
            prims = layer_primitives(layer)
            layers[name] = {"segments": len(layer.segments), "arcs": len(layer.arcs),
                            "elliptic_arcs": len(layer.elliptic_arcs),
                            "length": float(sum(p.length for p in prims)),
                            "bbox": list(_bbox(prims)) if prims else None,
                            "closed_loops": len(layer.loops)}
        return {"units": "m", "source_units": drawing.source_units, "layers": layers,
                "skipped": dict(drawing.skipped)}


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


def compile_scene(scene: Scene):
    """Build the solver's `Model` from a loaded scene.

    Args:
        scene: from `modeler.load_scene`.

    Returns:
        (model: `solver.model.Model`, info: `CompileInfo`).

    Raises:
        SceneError: a feed region that cannot hold its seeds, an undetectable rotation centre or cell
            count, seeds outside the domain, an explicit dt above the stable limit, an unknown method,
            a speed or gravity in the wrong unit (`SPEED_LIMIT`, `GRAVITY_LIMIT`).
    """
    from solver.model import Model
    from solver.shapes import area, bounding_radius, polar_moment
    from solver.timestep import AUTO_SAFETY, DT_SAFETY, hertz_stiffness, stable_dt

    spec, label = scene.spec, scene.label
    run = spec.run
    methods = _methods()
    if run.method not in methods:
        from modeler.validate import suggest

        raise SceneError(f'{label}: run.method: unknown method "{run.method}"'
                         f"{suggest(run.method, methods)} (methods: {', '.join(methods)})")
    normal_law = NORMAL_LAWS[run.normal_law]

    kind_names = tuple(spec.seeds)
    kind_index = {n: i for i, n in enumerate(kind_names)}
    mat_names = []
    for k in kind_names:
        if scene.seeds[k].material not in mat_names:
            mat_names.append(scene.seeds[k].material)
    for p in spec.parts.values():
        if p.material not in mat_names:
            mat_names.append(p.material)
    mat_names = tuple(mat_names)
    mat_index = {n: i for i, n in enumerate(mat_names)}

    (wall_kind, wall_params, wall_part, wall_material, prims_by_part, duplicates,
     wall_names) = _walls(scene, mat_index)
    part_motion, part_center, part_t, part_omega, part_vel = _parts(scene, prims_by_part)

    all_prims = [p for prims in prims_by_part.values() for p in prims]
    scale = _scale_warnings(scene, all_prims)
    hidden = getattr(scene.drawing, "hidden_layers", {})
    used = {n for names in scene.part_layers.values() for n in names}
    warnings = (list(scene.drawing.warnings)
                + [f"{label}: layer {n} is {hidden[n]} in the drawing; the scene maps it, so its walls "
                   f"are in the model" for n in sorted(used) if n in hidden]
                + _region_wall_warnings(scene, label)
                + _part_gap_warnings(scene, label) + duplicates)
    speed_warnings, speed_refusal = _speed_warnings(scene, label, prims_by_part, part_center,
                                                    part_omega, part_vel)
    warnings += speed_warnings
    # domain (before the feeds: a region outside it is the mistake to name, not its capacity)
    every = [p for layer in scene.drawing.layers.values() for p in layer_primitives(layer)]
    if spec.domain.box is not None:
        domain = np.array(spec.domain.box, dtype=float)
    else:
        margin = spec.domain.margin if spec.domain.margin is not None else 0.05
        xmin, ymin, xmax, ymax = _bbox(every)
        domain = np.array([xmin - margin, ymin - margin, xmax + margin, ymax + margin])
    for k, feed in enumerate(spec.feeds):
        rx0, ry0, rx1, ry1 = region_polygon(feed.region, scene.drawing).bounds
        if rx1 < domain[0] or rx0 > domain[2] or ry1 < domain[1] or ry0 > domain[3]:
            raise SceneError(f"{label}: feeds[{k}].region: [{rx0:.4g}, {ry0:.4g}, {rx1:.4g}, "
                             f"{ry1:.4g}] m lies outside the domain box "
                             f"{[round(float(v), 6) for v in domain]} (lengths are in metres)")
    warnings += [f"{label}: {w}" for w in scale]
    warnings += _plausibility_warnings(scene, label, mat_names, domain, all_prims)
    try:
        placed = place_feeds(spec.feeds, scene.seeds, kind_index, scene.drawing,
                             wall_lines(all_prims), run.seed, label, area, bounding_radius)
    except SceneError as exc:
        if scale and "check the drawing's unit" not in str(exc):  # a region too small: say why
            raise SceneError(f"{exc}; {scale[0]}") from None
        raise
    if speed_refusal is not None:  # with the drawing's extent, if that says its unit is wrong
        raise SceneError(speed_refusal + (f"; {scale[0]}" if scale else ""))
    warnings += _feed_across_loop_warnings(scene, label, placed.pos, getattr(placed, "feed", None))
    warnings += [f"{label}: feeds[{k}].start: {f.start:g} s is not before the end of the run "
                 f"(run.duration = {run.duration:g} s): none of its seeds is born"
                 for k, f in enumerate(spec.feeds) if f.start >= run.duration]
    n = len(placed.kind)
    density = np.array([scene.materials[scene.seeds[kind_names[k]].material].density
                        for k in placed.kind])
    material = np.array([mat_index[scene.seeds[kind_names[k]].material] for k in placed.kind],
                        dtype=np.int64)
    mass = density * placed.thickness * area(placed.shape)
    inertia = density * placed.thickness * polar_moment(placed.shape)

    tabs, pair_detail = _pair_tables(scene, mat_names, normal_law)
    sensor_line, sensor_remove, sensor_names = sensor_arrays(spec.sensors, scene.drawing)
    warnings += _sensor_warnings(scene, label, sensor_line, domain)

    outside = ((placed.pos[:, 0] < domain[0]) | (placed.pos[:, 0] > domain[2])
               | (placed.pos[:, 1] < domain[1]) | (placed.pos[:, 1] > domain[3]))
    if np.any(outside):
        i = int(np.argmax(outside))
        raise SceneError(f"{label}: domain: feed seed {i} at ({placed.pos[i, 0]:.4g}, "
                         f"{placed.pos[i, 1]:.4g}) m is outside the domain box "
                         f"{[round(float(v), 6) for v in domain]}")

    # time step
    kn_max = float(tabs["kn"].max())
    kn_dt = kn_max
    if normal_law == NORMAL_LAWS["hertz"]:
        kn_dt = hertz_stiffness(kn_max, HERTZ_MAX_OVERLAP * float(placed.shape[:, :2].min()))
    elif normal_law == NORMAL_LAWS["area"]:
        # the area law is stiffer along flat faces; the engine checks dt against this same bound
        from solver.timestep import area_law_stiffness

        kn_dt = max(kn_max, area_law_stiffness(placed.shape, kn_max))
    limit = stable_dt(placed.shape, mass, inertia, kn_dt, safety=DT_SAFETY)
    if run.dt == "auto":
        dt = stable_dt(placed.shape, mass, inertia, kn_dt,
                       safety=run.dt_safety if run.dt_safety is not None else AUTO_SAFETY)
    else:
        dt = float(run.dt)
        if dt > limit:
            raise SceneError(f"{label}: run.dt: {dt:.4g} s is above the stable limit {limit:.4g} s "
                             f"for this scene (stiffest contact kn = {kn_max:.4g} N/m, lightest "
                             f"seed {float(mass.min()):.4g} kg); use dt <= {limit:.4g} or \"auto\"")
    if run.output_interval < dt:
        raise SceneError(f"{label}: run.output_interval: {run.output_interval:g} s is shorter than "
                         f"the time step {dt:.4g} s")

    model = Model(
        shape=np.ascontiguousarray(placed.shape, dtype=np.float64),
        thickness=np.ascontiguousarray(placed.thickness, dtype=np.float64),
        mass=np.ascontiguousarray(mass, dtype=np.float64),
        inertia=np.ascontiguousarray(inertia, dtype=np.float64),
        material=material,
        kind=np.ascontiguousarray(placed.kind, dtype=np.int64),
        pos=np.ascontiguousarray(placed.pos, dtype=np.float64),
        theta=np.ascontiguousarray(placed.theta, dtype=np.float64),
        vel=np.ascontiguousarray(placed.vel, dtype=np.float64),
        omega=np.zeros(n),
        t_birth=np.ascontiguousarray(placed.t_birth, dtype=np.float64),
        wall_kind=wall_kind, wall_params=wall_params, wall_part=wall_part,
        wall_material=wall_material,
        part_motion=part_motion, part_center=np.ascontiguousarray(part_center, dtype=np.float64),
        part_t=part_t, part_omega=part_omega, part_vel=part_vel,
        kn=tabs["kn"], kt=tabs["kt"], restitution=tabs["restitution"], friction=tabs["friction"],
        rolling_friction=tabs["rolling_friction"],
        sensor_line=np.ascontiguousarray(sensor_line, dtype=np.float64),
        sensor_remove=np.ascontiguousarray(sensor_remove, dtype=bool),
        domain=domain,
        gravity=np.array(run.gravity, dtype=np.float64),
        dt=float(dt), duration=float(run.duration), output_interval=float(run.output_interval),
        method=run.method, tol=float(run.tol), max_iter=int(run.max_iter), normal_law=normal_law,
        threads=int(run.threads), seed=int(run.seed), on_jam=str(run.on_jam),
        kind_names=kind_names, material_names=mat_names, part_names=tuple(spec.parts),
        sensor_names=sensor_names, wall_names=wall_names,
        wall_compliant=np.ascontiguousarray(np.array(
            [1 if p.compliant else 0 for p in spec.parts.values()], dtype=np.uint8)[wall_part]),
    )

    # report settings
    wheel = spec.report.wheel
    release_rate = spec.report.release_rate
    if wheel is None:
        rotating = [p for p, ps in spec.parts.items() if ps.motion.kind == "rotate"]
        if len(rotating) > 1:  # its speed and cells set the theoretical spacing: never guess
            raise SceneError(f"{label}: report.wheel: several rotating parts "
                             f"({', '.join(rotating)}); say which one is the seed wheel")
        wheel = rotating[0] if rotating else None
        if wheel is None and release_rate is None:
            warnings.append(f"{label}: no rotating part: the report's spacing statistics are judged "
                            f"by a seed wheel's speed and cells (Xr = v / (rpm/60 cells)), so this "
                            f"run's report will have none; give report.release_rate [seeds/s] for a "
                            f"meter without a seed wheel")
    cells = spec.report.cells
    if cells == "auto":
        if wheel is None:
            cells = None
        else:
            # cells repeat about the wheel's own circle (which a given centre need not be)
            p = list(spec.parts).index(wheel)
            arcs = [q for q in prims_by_part[wheel] if type(q).__name__ == "Arc"]
            found = detect_center(arcs)
            cells = count_cells(prims_by_part[wheel],
                                found[0] if found is not None else part_center[p])
            if cells is None and release_rate is None:
                raise SceneError(f'{label}: report.cells: "auto" found no repeated cell feature on '
                                 f'part "{wheel}" (layers {", ".join(scene.part_layers[wheel])}); '
                                 "give cells = <number of cells>")
    wheel_rpm = steady_rpm(spec.parts[wheel].motion) if wheel is not None else None
    motion = spec.parts[wheel].motion if wheel is not None else None
    if motion is not None and motion.kind == "rotate" and motion.table is not None:
        # a start from rest is not named (its end speed is meant); another speed on the way is
        speeds = [abs(r) for _, r in motion.table]
        if any(v > 0.0 and abs(v - wheel_rpm) > 1e-9 * max(speeds) for v in speeds) or (
                wheel_rpm == 0.0 and max(speeds) > 0.0):
            warnings.append(f"{label}: parts.{wheel}.motion: the report judges every spacing by the "
                            f"wheel's speed after its last knot, {wheel_rpm:g} r/min (Xr = v / (rpm/60 "
                            f"cells)); seeds sown while it ran at another speed are judged by it too")
    if release_rate is not None and wheel_rpm and cells:
        wheel_rate = wheel_rpm / 60.0 * cells
        if abs(release_rate - wheel_rate) > 1e-6 * wheel_rate:
            warnings.append(f"{label}: report.release_rate = {release_rate:g} seeds/s is not the "
                            f"wheel's {wheel_rpm:g} r/min × {cells} cells / 60 = {wheel_rate:g} "
                            f"seeds/s; the report judges the spacings by report.release_rate")

    scene_dict = scene.to_dict()
    scene_dict["drawing"]["file"] = str(scene.drawing_path)
    scene_dict["resolved"] = {
        "scene_file": str(scene.path),
        "overrides": scene.overrides,
        "dt": dt, "dt_limit": limit, "kn_max": kn_max,
        "materials": {m: {"density": scene.materials[m].density,
                          "youngs_modulus": scene.materials[m].youngs_modulus,
                          "poisson": scene.materials[m].poisson,
                          "preset": scene.materials[m].preset,
                          "sources": scene.materials[m].sources} for m in mat_names},
        "seeds": {k: {"material": s.material, "shape": [s.a, s.b, s.n1, s.n2],
                      "thickness": s.thickness, "size_cv": s.size_cv,
                      "size_range": list(s.size_range), "preset": s.preset,
                      "sources": s.sources} for k, s in scene.seeds.items()},
        "interactions": pair_detail,
        "parts": {p: {"layers": scene.part_layers[p], "center": part_center[i].tolist(),
                      "walls": int(np.sum(wall_part == i)),
                      "compliant": bool(spec.parts[p].compliant)}
                  for i, p in enumerate(spec.parts)},
        "feeds": [{"seeds": int(np.sum(placed.feed == i)), "capacity": placed.capacity[i]}
                  for i in range(len(spec.feeds))],
        "domain": domain.tolist(),
        "cells": cells, "wheel": wheel, "wheel_rpm": wheel_rpm, "release_rate": release_rate,
    }
    report_sensor = spec.report.sensor
    if report_sensor is None and len(sensor_names) == 1:
        report_sensor = sensor_names[0]
    info = CompileInfo(
        cells=cells, wheel_rpm=wheel_rpm, release_rate=release_rate, wheel_part=wheel,
        report_sensor=report_sensor,
        forward_speed_kmh=spec.report.forward_speed_kmh, formats=list(spec.report.formats),
        standard=spec.report.standard, direction=spec.report.direction,
        flow_window=spec.report.flow_window,
        drawing_summary=_jsonable(_drawing_summary(scene.drawing)),
        scene_dict=_jsonable(scene_dict),
        dt=dt, dt_limit=limit, kn_max=kn_max, part_layers=dict(scene.part_layers),
        feed_capacity=list(placed.capacity),
        presets=sorted({m.preset for m in scene.materials.values() if m.preset}
                       | {s.preset for s in scene.seeds.values() if s.preset}),
        warnings=warnings,
    )
    return model, info
