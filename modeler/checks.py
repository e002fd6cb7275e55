"""Checks of a scene against its drawing and itself: layers exist and are usable, names resolve.

Called by `modeler.scene.load_scene` after the schema validation. Every failure is a one-line
`SceneError` naming the scene file, the key path and what was expected; a missing layer lists the
drawing's layers.
"""

from __future__ import annotations

from pathlib import Path

from modeler.errors import SceneError
from modeler.validate import suggest

__all__ = ["load_drawing", "check_drawing_refs", "find_layer", "layer_primitives"]


def load_drawing(spec, scene_path: Path, label: str):
    """Load the scene's drawing with `cadbridge.load` (path relative to the scene's folder).

    Returns:
        (absolute drawing path, Drawing).
    """
    import cadbridge

    file = Path(spec.drawing.file)
    if not file.is_absolute():
        file = (scene_path.parent / file).resolve()
    if not file.exists():
        raise SceneError(f"{label}: drawing.file: drawing not found: {file}")
    kwargs = {}
    if spec.drawing.spline_tol is not None:
        kwargs["spline_tol"] = spec.drawing.spline_tol
    try:
        drawing = cadbridge.load(file, units=spec.drawing.units, **kwargs)
    except cadbridge.CadError as exc:
        raise SceneError(f"{label}: drawing.file: {exc}") from None
    return file, drawing


def find_layer(drawing, name: str):
    """The drawing's layer whose name matches case-insensitively (``cadbridge.layer_key``), or None."""
    return drawing.layer(name) if drawing.has_layer(name) else None


def layer_primitives(layer) -> list:
    """Wall primitives of a layer: segments, arcs, elliptic arcs (in that order)."""
    return list(layer.segments) + list(layer.arcs) + list(layer.elliptic_arcs)


def _missing_layer(label, where, name, drawing, drawing_path):
    from cadbridge.primitives import layer_key

    held = {layer_key(k): (k, v) for k, v in getattr(drawing, "empty_layers", {}).items()}
    if layer_key(name) in held:  # in the drawing, but nothing there is a wall
        written, what = held[layer_key(name)]
        raise SceneError(f'{label}: {where}: layer "{written}" of drawing {Path(drawing_path).name} '
                         f"holds no wall geometry ({what}); draw it with lines, arcs, circles, "
                         f"polylines, ellipses or splines")
    names = sorted(drawing.layers)
    raise SceneError(f'{label}: {where}: layer "{name}" not in drawing {Path(drawing_path).name}'
                     f"{suggest(name, names)} (layers: {', '.join(names) or 'none'})")


def check_drawing_refs(spec, drawing, label: str, drawing_path) -> dict:
    """Check every layer and name reference of the scene.

    Returns:
        part -> list of the drawing's layer names (as written) of that part.
    """
    part_layers = {}
    owner = {}
    for pname, part in spec.parts.items():
        names = []
        for i, lname in enumerate(part.layers):
            where = f"parts.{pname}.layers[{i}]"
            layer = find_layer(drawing, lname)
            if layer is None:
                _missing_layer(label, where, lname, drawing, drawing_path)
            if not layer_primitives(layer):
                raise SceneError(f'{label}: {where}: layer "{layer.name}" has no lines, arcs or '
                                 "elliptic arcs to use as walls")
            if layer.name in owner:
                raise SceneError(f'{label}: {where}: layer "{layer.name}" is already used by part '
                                 f'"{owner[layer.name]}"; a layer belongs to one part')
            owner[layer.name] = pname
            names.append(layer.name)
        part_layers[pname] = names
    for i, feed in enumerate(spec.feeds):
        for j, kind in enumerate(feed.seeds):
            if kind not in spec.seeds:
                raise SceneError(f'{label}: feeds[{i}].seeds: undefined seed kind "{kind}"'
                                 f"{suggest(kind, spec.seeds)} (seeds: {', '.join(spec.seeds)})")
        if isinstance(feed.region, str):
            where = f"feeds[{i}].region"
            layer = find_layer(drawing, feed.region)
            if layer is None:
                _missing_layer(label, where, feed.region, drawing, drawing_path)
            if len(layer.loops) != 1:
                gap = ""
                if not layer.loops and layer.near_gaps:  # what keeps it open, as inspect says
                    g = min(layer.near_gaps, key=lambda g: g.size)
                    gap = (f"; it nearly closes: a gap of {g.size * 1e3:.4g} mm at "
                           f"({g.location[0] * 1e3:.6g}, {g.location[1] * 1e3:.6g}) mm between handles "
                           f"{g.handles[0]} and {g.handles[1]}: close it in the drawing")
                raise SceneError(f'{label}: {where}: layer "{layer.name}" has {len(layer.loops)} '
                                 f"closed loops, expected exactly one (the fill region){gap}")
    names = set()
    for i, sensor in enumerate(spec.sensors):
        if sensor.name in names:
            raise SceneError(f'{label}: sensors[{i}].name: sensor "{sensor.name}" defined twice')
        names.add(sensor.name)
        if sensor.layer is not None:
            where = f"sensors[{i}].layer"
            layer = find_layer(drawing, sensor.layer)
            if layer is None:
                _missing_layer(label, where, sensor.layer, drawing, drawing_path)
            if len(layer.segments) != 1 or layer.arcs or layer.elliptic_arcs:
                raise SceneError(
                    f'{label}: {where}: layer "{layer.name}" has {len(layer.segments)} lines, '
                    f"{len(layer.arcs)} arcs and {len(layer.elliptic_arcs)} elliptic arcs, "
                    "expected exactly one line")
    if spec.report.sensor is not None and spec.report.sensor not in names:
        raise SceneError(f'{label}: report.sensor: undefined sensor "{spec.report.sensor}"'
                         f"{suggest(spec.report.sensor, names)} (sensors: "
                         f"{', '.join(s.name for s in spec.sensors) or 'none'})")
    if spec.report.wheel is not None and spec.report.wheel not in spec.parts:
        raise SceneError(f'{label}: report.wheel: undefined part "{spec.report.wheel}"'
                         f"{suggest(spec.report.wheel, spec.parts)} (parts: "
                         f"{', '.join(spec.parts)})")
    if spec.report.wheel is not None and spec.parts[spec.report.wheel].motion.kind != "rotate":
        raise SceneError(f'{label}: report.wheel: part "{spec.report.wheel}" does not rotate '
                         f'(motion.kind = "{spec.parts[spec.report.wheel].motion.kind}"); the seed '
                         f"wheel is a rotating part")
    return part_layers
