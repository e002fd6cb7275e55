"""Feeds: exact counts, no overlap, inside curved regions, clear of every wall, deterministic.

The references are independent of the modeler: seed outlines are dense shapely polygons of the
parametric superellipse, and the walls and the fill region are read back from the DXF with ezdxf
(`ezdxf.path` flattening), not with cadbridge.
"""

from __future__ import annotations

import math
import re

import ezdxf
import ezdxf.path
import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Polygon

from modeler import SceneError, load_scene
from modeler.compile import compile_scene
from modeler.seeds import outline
from test_modeler_support import BASE, CELL_DEPTH, FILL_CENTER, R_FILL, edit, make_scene

WALL_LAYERS = ("WHEEL", "HOUSING", "HOPPER", "BAFFLE")


def ezdxf_lines(dxf_path, layers, scale=1e-3):
    """Entities of the given layers read with ezdxf, as point lists [m] ON the true curves
    (polylines exploded to LINE / ARC, curves flattened with a 1e-5 mm sagitta)."""
    doc = ezdxf.readfile(dxf_path)
    out = {}
    for e in doc.modelspace():
        layer = e.dxf.layer.upper()
        if layer not in layers:
            continue
        for v in (e.virtual_entities() if e.dxftype() == "LWPOLYLINE" else [e]):
            if v.dxftype() == "LINE":
                pts = [v.dxf.start, v.dxf.end]
            else:
                pts = list(v.flattening(1e-5))
            out.setdefault(layer, []).append([(p.x * scale, p.y * scale) for p in pts])
    return out


def half_disc():
    """The FILL region (a half disc above its diameter) with vertices on the true circle [m]."""
    cx, cy = (c * 1e-3 for c in FILL_CENTER)
    t = np.linspace(0.0, math.pi, 20001)
    r = R_FILL * 1e-3
    return Polygon(np.column_stack([cx + r * np.cos(t), cy + r * np.sin(t)]))


def seed_polygons(model, n=400):
    return [Polygon(outline(model.shape[i], model.pos[i], model.theta[i], n))
            for i in range(model.n_particles)]


def check_placement(model, region: Polygon, walls: list):
    polys = seed_polygons(model)
    tree = shapely.STRtree(polys)
    pairs = tree.query(polys, predicate="intersects")
    assert np.all(pairs[0] == pairs[1]), "two seed outlines overlap"
    assert all(region.contains(p) for p in polys), "a seed sticks out of the region"
    wall_tree = shapely.STRtree(walls)
    hits = wall_tree.query(polys, predicate="intersects")
    assert hits.size == 0, "a seed outline crosses a wall"
    return polys


def test_exact_count_in_curved_region_clear_of_walls(tmp_path):
    path = make_scene(tmp_path, edit(BASE, "count = 20", "count = 28"))
    model, info = compile_scene(load_scene(path))
    assert model.n_particles == 28
    assert np.all(model.t_birth == 0.0)
    lines = ezdxf_lines(tmp_path / "meter.dxf", WALL_LAYERS)
    region = half_disc()
    walls = [LineString(p) for layer in lines.values() for p in layer]
    polys = check_placement(model, region, walls)
    # the baffle line really crosses the region, so avoiding it was a real constraint
    assert any(region.intersects(w) for w in walls)
    assert len(polys) == 28
    # bottom-up filling: 10 seeds take the 10 lowest of those places
    few, _ = compile_scene(load_scene(path, {"feeds.0.count": 10}))
    full = {tuple(p) for p in np.round(model.pos, 12)}
    assert {tuple(p) for p in np.round(few.pos, 12)} <= full
    rest = [p for p in full if p not in {tuple(q) for q in np.round(few.pos, 12)}]
    assert few.pos[:, 1].max() <= min(p[1] for p in rest) + 1e-12


def test_box_region_and_two_kinds(tmp_path):
    text = edit(BASE, 'seeds = "soy"\nregion = "FILL"\ncount = 20',
                'seeds = ["soy", "small"]\nfractions = [0.25, 0.75]\n'
                "region = [-0.02, 0.09, 0.08, 0.14]\ncount = 40")
    text = edit(text, "[[feeds]]", "[seeds.small]\nmaterial = \"soy\"\n"
                "shape = { a = 2.5e-3, b = 1.5e-3, n1 = 2.0, n2 = 4.0 }\nthickness = 2e-3\n"
                "orientation = 30.0\n\n[[feeds]]")
    model, _ = compile_scene(load_scene(make_scene(tmp_path, text)))
    assert model.n_particles == 40
    kinds = list(model.kind_names)
    assert np.sum(model.kind == kinds.index("soy")) == 10
    assert np.sum(model.kind == kinds.index("small")) == 30
    small = model.kind == kinds.index("small")
    assert np.allclose(model.theta[small], math.radians(30.0))
    assert np.all(model.shape[small, 2] == 2.0) and np.all(model.shape[small, 3] == 4.0)
    lines = ezdxf_lines(tmp_path / "meter.dxf", WALL_LAYERS)
    walls = [LineString(p) for layer in lines.values() for p in layer]
    check_placement(model, shapely.box(-0.02, 0.09, 0.08, 0.14), walls)


def test_two_feeds_do_not_overlap_each_other(tmp_path):
    text = BASE + ('\n[[feeds]]\nseeds = "soy"\nregion = [-0.01, 0.085, 0.07, 0.16]\ncount = 8\n')
    text = text.replace("count = 20", "count = 16")
    model, info = compile_scene(load_scene(make_scene(tmp_path, text)))
    assert model.n_particles == 24
    polys = seed_polygons(model)
    pairs = shapely.STRtree(polys).query(polys, predicate="intersects")
    assert np.all(pairs[0] == pairs[1])


def test_region_too_small_says_how_many_fit(tmp_path):
    path = make_scene(tmp_path, edit(BASE, "count = 20", "count = 500"))
    with pytest.raises(SceneError) as exc:
        compile_scene(load_scene(path))
    msg = str(exc.value)
    m = re.search(r'feeds\[0\]: region "FILL" holds only (\d+) seeds of this size', msg)
    assert m, msg
    assert msg.endswith("500 requested; enlarge the region or lower the count")
    fit = int(m.group(1))
    # the number is real: that many can be placed, and it respects the hexagonal packing bound
    model, info = compile_scene(load_scene(path, {"feeds.0.count": fit}))
    assert model.n_particles == fit == info.feed_capacity[0]
    r = float(np.max(model.shape[:, 0]))  # a >= b here: bounding radius >= a
    assert fit <= (math.pi * R_FILL ** 2 / 2 * 1e-6) / (2 * math.sqrt(3) * r ** 2)
    with pytest.raises(SceneError, match=rf"holds only {fit} seeds"):
        compile_scene(load_scene(path, {"feeds.0.count": fit + 1}))


def test_fill_fraction_count(tmp_path):
    text = edit(BASE, "count = 20", "fill_fraction = 0.2")
    text = edit(text, "size_cv = 0.05", "size_cv = 0.0")
    model, _ = compile_scene(load_scene(make_scene(tmp_path, text)))
    a, b, n = 3.8e-3, 3.4e-3, 2.2
    seed_area = Polygon(outline([a, b, n, n], (0, 0), 0.0, 20000)).area
    region_area = math.pi * (R_FILL * 1e-3) ** 2 / 2
    assert model.n_particles == math.floor(0.2 * region_area / seed_area)


def test_inflow_birth_times_and_positions(tmp_path):
    text = edit(BASE, "count = 20", "rate = 100.0\nstart = 0.1\nstop = 0.3\n"
                                    "velocity = [0.0, -0.5]")
    path = make_scene(tmp_path, text)
    model, _ = compile_scene(load_scene(path))
    assert model.n_particles == 20
    assert np.allclose(model.t_birth, 0.1 + np.arange(20) / 100.0)
    assert np.allclose(model.vel, [[0.0, -0.5]] * 20)
    lines = ezdxf_lines(tmp_path / "meter.dxf", WALL_LAYERS)
    region = half_disc()
    walls = [LineString(p) for layer in lines.values() for p in layer]
    for poly in seed_polygons(model):
        assert region.contains(poly)
        assert not any(poly.intersects(w) for w in walls)
    # random spots, not one place
    assert len({tuple(np.round(p, 6)) for p in model.pos}) > 10


def test_a_batch_feed_drops_in_at_its_start_and_a_late_one_is_named(tmp_path):
    """`start` on a count feed was ignored silently (its seeds were there at t = 0); a feed
    starting after the run's end gave no word; stop beside count on a rate feed was ignored."""
    model, info = compile_scene(load_scene(make_scene(tmp_path), {"feeds.0.start": 0.25}))
    base, _ = compile_scene(load_scene(make_scene(tmp_path)))
    assert np.array_equal(model.t_birth, np.full(20, 0.25)) and np.array_equal(model.pos, base.pos)
    assert not [w for w in info.warnings if "feeds[0].start" in w]
    scene = load_scene(make_scene(tmp_path), {"feeds.0.start": 2.0, "run.duration": 0.5})
    _, info = compile_scene(scene)
    assert [w for w in info.warnings if "feeds[0].start" in w] == [
        f"{scene.label}: feeds[0].start: 2 s is not before the end of the run (run.duration = 0.5 s): "
        f"none of its seeds is born"]
    text = edit(BASE, "count = 20", "count = 20\nrate = 100.0\nstop = 0.3")
    with pytest.raises(SceneError, match=r"feeds\[0\]\.stop: a feed with a rate takes stop \(s\) or "
                                         r"count, not both"):
        load_scene(make_scene(tmp_path, text))


def test_same_seed_same_model_other_seed_other_model(tmp_path):
    path = make_scene(tmp_path)
    m1, _ = compile_scene(load_scene(path))
    m2, _ = compile_scene(load_scene(path))
    for name in ("shape", "thickness", "mass", "inertia", "pos", "theta", "kind", "t_birth",
                 "wall_params", "kn"):
        assert np.array_equal(getattr(m1, name), getattr(m2, name)), name
    m3, _ = compile_scene(load_scene(path, {"run.seed": 8}))
    assert not np.array_equal(m1.pos, m3.pos)
    assert not np.array_equal(m1.theta, m3.theta)


def test_size_distribution_truncated(tmp_path):
    text = edit(BASE, 'region = "FILL"\ncount = 20', "region = [-0.03, 0.09, 0.09, 0.2]\ncount = 60")
    text = edit(text, "size_cv = 0.05", "size_cv = 0.1\nsize_range = [0.9, 1.2]")
    model, _ = compile_scene(load_scene(make_scene(tmp_path, text)))
    scale = model.shape[:, 0] / 3.8e-3
    assert np.all(scale >= 0.9 - 1e-12) and np.all(scale <= 1.2 + 1e-12)
    assert np.allclose(model.shape[:, 1] / 3.4e-3, scale)
    assert np.allclose(model.thickness / 6.0e-3, scale)  # thickness scales with the seed
    assert np.std(scale) > 0.03  # really distributed


def test_seed_in_cell_region_avoids_wheel(tmp_path):
    # a box straddling the wheel rim and its cells: seeds must not cross the wheel outline
    text = edit(BASE, 'region = "FILL"\ncount = 20',
                "region = [-0.04, 0.05, 0.1, 0.1]\ncount = 15")
    path = make_scene(tmp_path, text)
    model, _ = compile_scene(load_scene(path))
    lines = ezdxf_lines(tmp_path / "meter.dxf", WALL_LAYERS)
    walls = [LineString(p) for layer in lines.values() for p in layer]
    check_placement(model, shapely.box(-0.04, 0.05, 0.1, 0.1), walls)
    assert CELL_DEPTH > 0
