"""compile_scene: walls, parts, motions, masses, pair tables, time step, sensors, domain, info.

References are hand-worked formulas, dense shapely polygons, and the DXF read back with ezdxf.
"""

from __future__ import annotations

import json
import math

import ezdxf
import ezdxf.bbox
import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from modeler import SceneError, load_scene
from modeler.compile import compile_scene
from modeler.seeds import outline
from solver.model import MOTION_FIXED, MOTION_ROTATE, WALL_ARC, WALL_ELLIPSE_ARC, WALL_SEGMENT
from test_modeler_support import BASE, CENTER, R_HUB, R_RIM, CELL_DEPTH, edit, make_scene

DISC = 'shape = { a = 3.0e-3, b = 3.0e-3, n = 2.0 }\nsize_cv = 0.0'


def compiled(tmp_path, text=BASE, overrides=None, **meter):
    return compile_scene(load_scene(make_scene(tmp_path, text, **meter), overrides))


def polygon_moments(pts):
    """Area and polar second moment about the origin of a closed polygon (shoelace formulas)."""
    x, y = pts[:, 0], pts[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    area = 0.5 * cross.sum()
    ixx = (cross * (y * y + y * y1 + y1 * y1)).sum() / 12.0
    iyy = (cross * (x * x + x * x1 + x1 * x1)).sum() / 12.0
    return area, ixx + iyy


def test_walls_match_the_drawing(tmp_path):
    model, info = compiled(tmp_path)
    wheel = model.part_names.index("wheel")
    on_wheel = model.wall_part == wheel
    # 8 cells x (rim arc, side line, bottom arc, side line) + the hub circle
    assert np.sum(on_wheel) == 33
    assert np.sum(model.wall_kind[on_wheel] == WALL_ARC) == 17
    assert np.sum(model.wall_kind[on_wheel] == WALL_SEGMENT) == 16
    radii = np.round(model.wall_params[on_wheel & (model.wall_kind == WALL_ARC), 2], 12)
    assert sorted(set(radii)) == [R_HUB * 1e-3, (R_RIM - CELL_DEPTH) * 1e-3, R_RIM * 1e-3]
    assert np.sum(model.wall_kind == WALL_ELLIPSE_ARC) == 1
    ell = model.wall_params[model.wall_kind == WALL_ELLIPSE_ARC][0]
    assert ell[:5] == pytest.approx([CENTER[0] * 1e-3, CENTER[1] * 1e-3, (R_RIM + 12) * 1e-3,
                                     0.0, 0.8])
    # every part has walls; every wall lies in the drawing's box (ezdxf's own extents)
    for p in range(len(model.part_names)):
        assert np.any(model.wall_part == p)
    doc = ezdxf.readfile(tmp_path / "meter.dxf")
    ext = ezdxf.bbox.extents(doc.modelspace())
    lo, hi = np.array(ext.extmin)[:2] * 1e-3, np.array(ext.extmax)[:2] * 1e-3
    seg = model.wall_params[model.wall_kind == WALL_SEGMENT]
    for pts in (seg[:, 0:2], seg[:, 2:4], model.wall_params[model.wall_kind == WALL_ARC, 0:2]):
        assert np.all(pts >= lo - 1e-9) and np.all(pts <= hi + 1e-9)
    assert model.wall_material.tolist() == [model.material_names.index("steel")] * model.n_walls
    # domain: the drawing's box plus the 0.05 m default margin
    assert model.domain == pytest.approx([lo[0] - 0.05, lo[1] - 0.05, hi[0] + 0.05,
                                          hi[1] + 0.05], abs=1e-6)
    # each wall names the entity it was drawn as, on a layer of its own part (for messages)
    assert len(model.wall_names) == model.n_walls
    layers_of = {p: {ln.lower() for ln in ls} for p, ls in info.part_layers.items()}
    for w, name in enumerate(model.wall_names):
        entity, handle, on, layer_word, layer = name.split(" ")
        assert (on, layer_word) == ("on", "layer")
        found = doc.entitydb[handle]
        assert found.dxftype() == entity and found.dxf.layer == layer
        assert layer.lower() in layers_of[model.part_names[model.wall_part[w]]]
        kind = {"LINE": WALL_SEGMENT, "ARC": WALL_ARC, "CIRCLE": WALL_ARC,
                "ELLIPSE": WALL_ELLIPSE_ARC}.get(entity)
        assert kind is None or model.wall_kind[w] == kind


def test_rotation_centre_is_the_largest_circle_off_origin(tmp_path):
    # hub circle at the origin, rim (largest circle, arcs covering 280 deg) centred at CENTER
    model, _ = compiled(tmp_path, hub_center=(0.0, 0.0))
    wheel = model.part_names.index("wheel")
    assert model.part_center[wheel] == pytest.approx(np.array(CENTER) * 1e-3, abs=1e-12)
    assert model.part_motion[wheel] == MOTION_ROTATE
    assert model.part_motion[model.part_names.index("housing")] == MOTION_FIXED


def test_rotation_centre_needs_a_half_circle(tmp_path):
    # HOUSING has a 160 deg arc and an elliptic arc: no circle
    text = edit(BASE, 'layers = ["WHEEL"]', 'layers = ["WHEEL", "HOUSING"]')
    text = edit(text, 'layers = ["HOUSING", "hopper", "BAFFLE"]', 'layers = ["hopper", "BAFFLE"]')
    model, _ = compiled(tmp_path, text)  # the wheel's own circle is found
    text = edit(BASE, 'layers = ["WHEEL"]', 'layers = ["HOUSING"]')
    text = edit(text, 'layers = ["HOUSING", "hopper", "BAFFLE"]',
                'layers = ["WHEEL", "hopper", "BAFFLE"]')
    with pytest.raises(SceneError) as exc:
        compiled(tmp_path, text)
    assert str(exc.value).endswith('parts.wheel.motion.center: "auto" found no circle (a CIRCLE, '
                                   "or arcs of one circle covering >= 180 deg) on layers HOUSING; "
                                   "give center = [x, y] (m)")


def test_explicit_centre(tmp_path):
    text = edit(BASE, 'center = "auto"', "center = [0.01, -0.02]")
    model, _ = compiled(tmp_path, text)
    assert model.part_center[0].tolist() == [0.01, -0.02]


@pytest.mark.parametrize("n_cells,half_deg", [(8, 4.0), (13, 4.0), (8, 11.25), (16, 5.625)])
def test_cells_auto_counts_the_pockets(tmp_path, n_cells, half_deg):
    """Half-angles of a quarter pitch (11.25 deg of 45, 5.625 of 22.5) put every side wall half a
    pitch from the next: the mirrored left and right walls then look like one 2n-fold feature
    unless their handedness tells them apart."""
    _, info = compiled(tmp_path, n_cells=n_cells, cell_half_deg=half_deg)
    assert info.cells == n_cells
    assert info.wheel_part == "wheel" and info.wheel_rpm == 30.0


def test_cells_given(tmp_path):
    _, info = compiled(tmp_path, edit(BASE, 'cells = "auto"', "cells = 24"))
    assert info.cells == 24


@pytest.mark.parametrize("motion,knots", [
    ("rpm = 30.0", ([0.0], [math.pi])),
    ('rpm = 30.0, direction = "cw"', ([0.0], [-math.pi])),
    ("ramp = { rpm = 60.0, time = 0.25 }", ([0.0, 0.25], [0.0, 2 * math.pi])),
    ("table = [[0.0, 0.0], [0.1, 30.0], [0.3, 15.0]]", ([0.0, 0.1, 0.3],
                                                        [0.0, math.pi, math.pi / 2])),
])
def test_motion_tables(tmp_path, motion, knots):
    model, info = compiled(tmp_path, edit(BASE, "rpm = 30.0", motion))
    t, w = knots
    k = len(t)
    assert model.part_t.shape == (2, k) and model.part_omega.shape == (2, k)
    assert model.part_t[0].tolist() == pytest.approx(t)
    assert model.part_omega[0].tolist() == pytest.approx(w)
    # the fixed housing is padded by repeating its single knot
    assert model.part_t[1].tolist() == [0.0] * k and model.part_omega[1].tolist() == [0.0] * k
    assert model.part_vel.shape == (2, k, 2)
    assert info.wheel_rpm == pytest.approx(abs(w[-1]) * 60 / (2 * math.pi))


def test_translating_part(tmp_path):
    text = edit(BASE, 'layers = ["HOUSING", "hopper", "BAFFLE"]\nmaterial = "steel"',
                'layers = ["HOUSING", "hopper", "BAFFLE"]\nmaterial = "steel"\n'
                'motion = { kind = "translate", table = [[0.0, 0.0, 0.0], [0.2, 0.1, -0.05]] }')
    model, _ = compiled(tmp_path, text)
    assert model.part_motion[1] == 2
    assert model.part_vel[1].tolist() == [[0.0, 0.0], [0.1, -0.05]]
    assert model.part_t[1].tolist() == [0.0, 0.2]
    assert model.part_t[0].tolist() == [0.0, 0.0]  # the wheel's one knot, padded


def test_mass_and_inertia_from_dense_polygons(tmp_path):
    model, _ = compiled(tmp_path)
    assert model.shape.shape == (20, 4) and model.shape.flags.c_contiguous
    for i in range(model.n_particles):
        pts = outline(model.shape[i], (0.0, 0.0), 0.0, 20000)
        area, j = polygon_moments(pts)
        assert model.mass[i] == pytest.approx(1200.0 * model.thickness[i] * area, rel=1e-5)
        assert model.inertia[i] == pytest.approx(1200.0 * model.thickness[i] * j, rel=1e-5)
    assert model.material.tolist() == [model.material_names.index("soy")] * 20


def test_auto_stiffness_by_hand(tmp_path):
    text = edit(BASE, "shape = { a = 3.8e-3, b = 3.4e-3, n = 2.2 }\nsize_cv = 0.05",
                "shape = { a = 3.8e-3, b = 3.4e-3, n = 2.2 }\nsize_cv = 0.0")
    model, info = compiled(tmp_path, text)
    area = Polygon(outline([3.8e-3, 3.4e-3, 2.2, 2.2], (0, 0), 0.0, 20000)).area
    m = 1200.0 * 6.0e-3 * area
    d = 2 * 3.4e-3
    kn = max(m * (1.5 / (0.05 * d)) ** 2, 20 * m * 9.81 / (0.005 * d))
    soy, steel = model.material_names.index("soy"), model.material_names.index("steel")
    assert model.kn[soy, soy] == pytest.approx(kn, rel=1e-5)
    assert model.kn[soy, steel] == model.kn[steel, soy] == pytest.approx(kn, rel=1e-5)
    assert model.kn[steel, steel] == 0.0  # walls never touch walls
    assert model.kt[soy, steel] == pytest.approx(2.0 / 7.0 * kn, rel=1e-5)
    assert model.restitution[soy, steel] == 0.6 and model.friction[soy, soy] == 0.45
    assert model.rolling_friction[steel, soy] == 0.05
    # a 20-seed-deep pile compresses a contact by < 1 % of the seed size
    assert 20 * m * 9.81 / kn < 0.01 * d
    assert info.kn_max == pytest.approx(kn, rel=1e-5)


def test_elastic_and_given_stiffness(tmp_path):
    text = edit(BASE, "[materials.steel]\ndensity = 7850.0",
                "[materials.steel]\ndensity = 7850.0\nyoungs_modulus = 2.0e11\npoisson = 0.3")
    text = edit(text, "[materials.soy]\ndensity = 1200.0",
                "[materials.soy]\ndensity = 1200.0\nyoungs_modulus = 1.0e6\npoisson = 0.25")
    text = edit(text, "friction = 0.30\n", 'friction = 0.30\nkn = "elastic"\nkt = 100.0\n')
    text = edit(text, "friction = 0.45\n", "friction = 0.45\nkn = 1234.0\nkt_ratio = 0.5\n")
    model, _ = compiled(tmp_path, text)
    soy, steel = model.material_names.index("soy"), model.material_names.index("steel")
    e_star = 1.0 / ((1 - 0.25 ** 2) / 1.0e6 + (1 - 0.3 ** 2) / 2.0e11)
    assert model.kn[soy, steel] == pytest.approx(math.pi / 4 * e_star * 6.0e-3, rel=1e-12)
    assert model.kt[soy, steel] == 100.0
    assert model.kn[soy, soy] == 1234.0 and model.kt[soy, soy] == 617.0


def test_elastic_needs_moduli(tmp_path):
    text = edit(BASE, "friction = 0.30\n", 'friction = 0.30\nkn = "elastic"\n')
    with pytest.raises(SceneError, match=r'interactions."soy-steel".kn: "elastic" needs '
                                         r'youngs_modulus and poisson of material "s'):
        compiled(tmp_path, text)


def test_dt_auto_and_limit_for_discs(tmp_path):
    text = edit(BASE, "shape = { a = 3.8e-3, b = 3.4e-3, n = 2.2 }\nsize_cv = 0.05", DISC)
    text = edit(text, "friction = 0.45\n", "friction = 0.45\nkn = 5000.0\n")
    text = edit(text, "friction = 0.30\n", "friction = 0.30\nkn = 2000.0\n")
    model, info = compiled(tmp_path, text)
    m = 1200.0 * 6.0e-3 * math.pi * 3.0e-3 ** 2  # a disc: no lever arm, m_eff = m
    limit = 0.2 * math.pi * math.sqrt(m / 2 / 5000.0)
    assert info.dt_limit == pytest.approx(limit, rel=1e-12)
    assert model.dt == pytest.approx(0.05 * math.pi * math.sqrt(m / 2 / 5000.0), rel=1e-12)
    with pytest.raises(SceneError) as exc:
        compiled(tmp_path, edit(text, 'dt = "auto"', "dt = 1e-3"))
    msg = str(exc.value)
    assert f"run.dt: 0.001 s is above the stable limit {limit:.4g} s for this scene " \
           "(stiffest contact kn = 5000 N/m" in msg
    ok, _ = compiled(tmp_path, edit(text, 'dt = "auto"', f"dt = {0.9 * limit!r}"))
    assert ok.dt == 0.9 * limit
    safer, _ = compiled(tmp_path, edit(text, 'dt = "auto"', 'dt = "auto"\ndt_safety = 0.1'))
    assert safer.dt == pytest.approx(0.1 * math.pi * math.sqrt(m / 2 / 5000.0), rel=1e-12)


def test_sensor_and_run_settings(tmp_path):
    text = edit(BASE, "seed = 7", 'seed = 7\nmethod = "paper"\nnormal_law = "area"\n'
                "threads = 2\nmax_iter = 30\ntol = 1e-9\ngravity = [0.0, -9.0]")
    text = text + '\n[[sensors]]\nname = "probe"\nline = [0.0, 0.0, 0.1, 0.0]\nremove = false\n'
    model, _ = compiled(tmp_path, text)
    cx, cy = CENTER
    assert model.sensor_line[0] == pytest.approx(np.array([cx - 30, cy - 90, cx + 30, cy - 90])
                                                 * 1e-3)
    assert model.sensor_line[1].tolist() == [0.0, 0.0, 0.1, 0.0]
    assert model.sensor_remove.tolist() == [True, False]
    assert model.sensor_names == ("outlet", "probe")
    assert (model.method, model.normal_law, model.threads, model.max_iter, model.tol) == \
        ("paper", 2, 2, 30, 1e-9)
    assert model.gravity.tolist() == [0.0, -9.0] and model.seed == 7
    assert (model.duration, model.output_interval) == (0.5, 0.01)


def test_unknown_method(tmp_path):
    with pytest.raises(SceneError, match=r'run.method: unknown method "papr"; did you mean '
                                         r'"paper"\?'):
        compiled(tmp_path, edit(BASE, "seed = 7", 'seed = 7\nmethod = "papr"'))


def test_explicit_domain_must_hold_the_seeds(tmp_path):
    model, _ = compiled(tmp_path, BASE + "\n[domain]\nbox = [-0.2, -0.2, 0.3, 0.3]\n")
    assert model.domain.tolist() == [-0.2, -0.2, 0.3, 0.3]
    # the region (y 0.09-0.14 m) wholly outside: named before its capacity is tried
    with pytest.raises(SceneError, match=r"feeds\[0\]\.region: \[-0.02, 0.09, 0.08, 0.14\] m lies "
                                         r"outside the domain box \[-0.2, -0.2, 0.05, 0.05\]"):
        compiled(tmp_path, BASE + "\n[domain]\nbox = [-0.2, -0.2, 0.05, 0.05]\n")
    # partly outside: the first seed placed beyond the box is named
    with pytest.raises(SceneError, match=r"domain: feed seed \d+ at .* is outside the domain box"):
        compiled(tmp_path, BASE + "\n[domain]\nbox = [-0.2, -0.2, 0.05, 0.3]\n")


def test_presets_by_name(tmp_path):
    text = edit(BASE, '[seeds.soy]\nmaterial = "soy"\nshape = { a = 3.8e-3, b = 3.4e-3, n = 2.2 }'
                '\nsize_cv = 0.05\nthickness = 6.0e-3', '[seeds.soy]\npreset = "soybean"')
    text = text.replace('"soy-soy"', '"soybean-soybean"').replace('"soy-steel"', '"soybean-steel"')
    text = edit(text, "[materials.steel]\ndensity = 7850.0\n[materials.soy]\ndensity = 1200.0\n", "")
    scene = load_scene(make_scene(tmp_path, text))
    assert scene.materials["steel"].density == 7850.0 and scene.materials["steel"].preset == "steel"
    assert scene.materials["soybean"].density == 950.0
    assert "Kibar" in scene.materials["soybean"].sources["density"]
    kind = scene.seeds["soy"]
    assert (kind.a, kind.b, kind.n1, kind.thickness) == (3.86e-3, 3.48e-3, 2.0, 6.0e-3)
    model, info = compile_scene(scene)
    assert info.presets == ["soybean", "steel"]
    # the scene's pair table wins; without it the preset's Boac et al. values are used
    text2 = text.split('[interactions."soybean-soybean"]')[0] + "[parts" + \
        text.split("[parts", 1)[1]
    scene2 = load_scene(make_scene(tmp_path, text2, name="scene2.toml"))
    pair = scene2.pairs[("soybean", "steel")]
    assert (pair.restitution, pair.friction, pair.rolling_friction) == (0.6, 0.30, 0.05)
    assert "Boac" in pair.sources["friction"]
    # a sweep varies one key of a preset's shape: the rest stays the preset's
    scene3 = load_scene(make_scene(tmp_path, text, name="scene3.toml"), {"seeds.soy.shape.a": 4.2e-3})
    kind = scene3.seeds["soy"]
    assert (kind.a, kind.b, kind.n1, kind.n2) == (4.2e-3, 3.48e-3, 2.0, 2.0)
    assert kind.sources["shape"] == "scene (a), the rest preset soybean"
    scene4 = load_scene(make_scene(tmp_path, text, name="scene4.toml"), {"seeds.soy.shape.n1": 3.0})
    assert (scene4.seeds["soy"].a, scene4.seeds["soy"].n1, scene4.seeds["soy"].n2) == (3.86e-3, 3.0, 2.0)
    # without a preset the shape is whole
    for shape, key, what in [("{ a = 3.8e-3, n = 2.2 }", "b", "missing required key"),
                             ("{ a = 3.8e-3, b = 3.4e-3 }", "n", "missing required key (n, or both n1 and n2)"),
                             ("{ a = 3.8e-3, b = 3.4e-3, n1 = 3.0 }", "n2",
                              "missing required key (n, or both n1 and n2)")]:
        bad = edit(BASE, "shape = { a = 3.8e-3, b = 3.4e-3, n = 2.2 }", f"shape = {shape}")
        with pytest.raises(SceneError) as exc:
            load_scene(make_scene(tmp_path, bad, name="bad.toml"))
        assert str(exc.value) == f"{tmp_path / 'bad.toml'}: seeds.soy.shape.{key}: {what}"


def test_compile_info_is_json(tmp_path):
    model, info = compiled(tmp_path, overrides={"parts.wheel.motion.rpm": 40})
    assert model.part_omega[0, 0] == pytest.approx(40 * 2 * math.pi / 60)
    text = json.dumps(dict(info))
    back = json.loads(text)
    assert back["scene_dict"]["parts"]["wheel"]["motion"]["rpm"] == 40.0
    assert back["scene_dict"]["resolved"]["dt"] == model.dt
    assert back["scene_dict"]["resolved"]["overrides"] == {"parts.wheel.motion.rpm": 40}
    assert back["scene_dict"]["drawing"]["file"] == str((tmp_path / "meter.dxf").resolve())
    assert back["forward_speed_kmh"] == 8.0 and back["formats"] == ["mp4"]
    assert back["report_sensor"] == "outlet"
    assert back["drawing_summary"]["layers"]["WHEEL"]["arcs"] == 17
    assert info.part_layers == {"wheel": ["WHEEL"], "housing": ["HOUSING", "HOPPER", "BAFFLE"]}


def test_hertz_auto_coefficient(tmp_path):
    text = edit(BASE, "shape = { a = 3.8e-3, b = 3.4e-3, n = 2.2 }\nsize_cv = 0.05", DISC)
    lin, _ = compiled(tmp_path, text)
    hz, info = compiled(tmp_path, edit(text, "seed = 7", 'seed = 7\nnormal_law = "hertz"'))
    d = 2 * 3.0e-3
    # equal force at the reference impact overlap delta = 5 % of the width
    assert hz.kn[0, 0] * (0.05 * d) ** 1.5 == pytest.approx(lin.kn[0, 0] * 0.05 * d, rel=1e-12)
    assert hz.normal_law == 1
    # the time step uses the Hertz tangent stiffness 1.5 k sqrt(delta) at 20 % of the semi-axis
    k_tan = 1.5 * hz.kn[0, 0] * math.sqrt(0.2 * 3.0e-3)
    m = 1200.0 * 6.0e-3 * math.pi * 3.0e-3 ** 2
    assert info.dt_limit == pytest.approx(0.2 * math.pi * math.sqrt(m / 2 / k_tan), rel=1e-12)


def test_auto_dt_respects_the_area_law_stiffness():
    """Under normal_law = "area" flat faces are stiffer than kn; dt = "auto" must follow."""
    from pathlib import Path

    from modeler import load_scene
    from modeler.compile import compile_scene
    from solver.timestep import AUTO_SAFETY, area_law_stiffness, stable_dt

    scene = Path(__file__).resolve().parents[1] / "samples" / "inner_cell_maize.toml"
    lin, _ = compile_scene(load_scene(scene))
    area, _ = compile_scene(load_scene(scene, overrides={"run.normal_law": "area"}))
    k_area = area_law_stiffness(area.shape, float(area.kn.max()))
    assert k_area > float(area.kn.max())
    assert area.dt == pytest.approx(stable_dt(area.shape, area.mass, area.inertia, k_area,
                                              safety=AUTO_SAFETY))
    assert area.dt < lin.dt


def test_layers_of_one_part_that_nearly_meet_are_a_warning(tmp_path):
    """A BAFFLE line drawn 0.2 mm short of the hopper wall (a T-junction of two layers of the
    housing part) is named; one ending on the hopper's end, and the wheel's clearance to the
    housing (another part), are not."""
    path = make_scene(tmp_path)
    doc = ezdxf.readfile(tmp_path / "meter.dxf")
    msp = doc.modelspace()
    cx, cy = CENTER
    a, b = np.array([cx - 70, cy + 130]), np.array([cx - 25, cy + 62])  # the left hopper line
    t = (b - a) / np.linalg.norm(b - a)
    n = np.array([t[1], -t[0]])  # its left-hand side, away from the fill region
    mid = 0.5 * (a + b)
    short = msp.add_line(tuple(mid + 0.2 * n), tuple(mid + 20 * n), dxfattribs={"layer": "BAFFLE"})
    msp.add_line(tuple(b), tuple(b + (-10.0, 0.0)), dxfattribs={"layer": "BAFFLE"})
    doc.saveas(tmp_path / "meter.dxf")
    scene = load_scene(path)
    _, info = compile_scene(scene)
    gaps = [w for w in info.warnings if "not joined" in w]
    end = (mid + 0.2 * n)
    assert gaps == [f"{scene.label}: parts.housing: layer BAFFLE ends 0.2 mm from layer HOPPER at "
                    f"({end[0]:.6g}, {end[1]:.6g}) mm (handle {short.dxf.handle}), not joined; join "
                    f"them in the drawing if they should meet"]
    # the base meter has none
    (tmp_path / "base").mkdir()
    _, base = compiled(tmp_path / "base")
    assert not [w for w in base.warnings if "not joined" in w]


def test_a_wall_drawn_twice_is_one_wall(tmp_path):
    """A line copied in place (or the symmetry-axis piece of a mirrored half, drawn by both halves)
    would push a seed with twice the stiffness: the copy is left out and named. A segment drawn the
    other way round is the same wall (one drawn over part of another: the next test)."""
    path = make_scene(tmp_path)
    doc = ezdxf.readfile(tmp_path / "meter.dxf")
    msp = doc.modelspace()
    first = next(e for e in msp.query("LINE") if e.dxf.layer == "HOPPER")
    copy = msp.add_line(first.dxf.end, first.dxf.start, dxfattribs={"layer": "BAFFLE"})  # reversed
    twice = msp.add_line(first.dxf.start, first.dxf.end, dxfattribs={"layer": "HOPPER"})
    doc.saveas(tmp_path / "meter.dxf")
    scene = load_scene(path)
    model, info = compile_scene(scene)
    (tmp_path / "base").mkdir()
    base_model, base = compiled(tmp_path / "base")
    assert model.n_walls == base_model.n_walls
    dup = [w for w in info.warnings if "draws the same LINE" in w]
    assert dup == [  # the drawing tells a copy on one layer, the part one across its layers
        f"{scene.drawing.path}: layer HOPPER: handle {twice.dxf.handle} draws the same LINE as "
        f"handle {first.dxf.handle}; the copy is left out (of the layer's outlines, and of its "
        f"walls: a wall drawn twice would push seeds with twice its stiffness)",
        f"{scene.label}: parts.housing: layer BAFFLE handle {copy.dxf.handle} draws the same LINE as "
        f"handle {first.dxf.handle} on layer HOPPER; the copy is left out (a wall drawn twice would "
        f"push seeds with twice its stiffness)"]
    assert not [w for w in base.warnings if "draws the same" in w]


def _walls_on(model, part):
    p = model.part_names.index(part)
    return model.wall_kind[model.wall_part == p], model.wall_params[model.wall_part == p]


def test_a_wall_drawn_over_part_of_another_keeps_one_wall_there(tmp_path):
    """A line drawn over part of a collinear line, a short line lying on a long one, an arc over
    part of an arc of the same circle and an elliptic arc over part of the same ellipse (its major
    axis given the other way round) pushed seeds with twice the stiffness along the shared stretch.
    The later one now keeps only what the earlier one leaves uncovered; hand-worked lengths."""
    path = make_scene(tmp_path)
    doc = ezdxf.readfile(tmp_path / "meter.dxf")
    msp = doc.modelspace()
    hop = next(e for e in msp.query("LINE") if e.dxf.layer == "HOPPER")
    p0, p1 = np.array(hop.dxf.start)[:2], np.array(hop.dxf.end)[:2]
    u = (p1 - p0) / np.linalg.norm(p1 - p0)
    length = float(np.linalg.norm(p1 - p0))  # mm
    off = 4e-5 * np.array([-u[1], u[0]])  # mm: 40 nm off the line, as a CAD round-off leaves it
    over = msp.add_line(p0 + 0.5 * length * u + off, p1 + 10.0 * u + off, dxfattribs={"layer": "BAFFLE"})
    msp.add_line(p0 + 0.1 * length * u, p0 + 0.3 * length * u, dxfattribs={"layer": "HOPPER"})
    cx, cy = CENTER
    r = R_RIM + 20.0  # a circle of its own, clear of the meter's arcs
    first = msp.add_arc((cx, cy), r, 10.0, 100.0, dxfattribs={"layer": "HOPPER"})
    second = msp.add_arc((cx, cy), r, 60.0, 30.0, dxfattribs={"layer": "HOPPER"})  # wraps through 0
    ell = msp.add_ellipse((cx, cy), major_axis=(R_RIM + 30.0, 0.0), ratio=0.5, start_param=0.0,
                          end_param=1.0, dxfattribs={"layer": "HOPPER"})
    flip = msp.add_ellipse((cx, cy), major_axis=(-(R_RIM + 30.0), 0.0), ratio=0.5,
                           start_param=math.pi + 0.5, end_param=math.pi + 2.0, dxfattribs={"layer": "HOPPER"})
    doc.saveas(tmp_path / "meter.dxf")
    scene = load_scene(path)
    model, info = compile_scene(scene)
    (tmp_path / "base").mkdir()
    base_model, base = compiled(tmp_path / "base")
    kind, par = _walls_on(model, "housing")
    bkind, bpar = _walls_on(base_model, "housing")
    # the line: the later one keeps 10 mm past the end; the short one nothing
    seg = par[kind == WALL_SEGMENT]
    new = [s for s in seg.tolist() if not any(np.allclose(s, b) for b in bpar[bkind == WALL_SEGMENT].tolist())]
    assert len(new) == 1
    assert new[0][:2] == pytest.approx(p1 * 1e-3, abs=1e-12)  # snapped onto the first line's end
    assert new[0][2:4] == pytest.approx((p1 + 10.0 * u + off) * 1e-3, abs=1e-12)
    arcs = sorted(tuple(a) for a in par[kind == WALL_ARC, 2:5] if abs(a[0] - r * 1e-3) < 1e-9)
    # the arcs: 10-100 deg kept; the second (60 deg -> 30 deg through 0) loses 60-100 and 10-30
    assert arcs == [pytest.approx((r * 1e-3, math.radians(10.0), math.radians(100.0)), abs=1e-12),
                    pytest.approx((r * 1e-3, math.radians(100.0), math.radians(370.0)), abs=1e-12)]
    # the ellipse: [0, 1] kept; the flipped one covers [0.5, 2] in the first's parameter: [1, 2] left
    ells = sorted(tuple(e) for e in par[kind == WALL_ELLIPSE_ARC] if abs(e[4] - 0.5) < 1e-12)
    assert len(ells) == 2
    spans = sorted(((e[5] - (math.pi if e[2] < 0 else 0.0)) % (2 * math.pi),
                    (e[6] - (math.pi if e[2] < 0 else 0.0)) % (2 * math.pi)) for e in ells)
    assert spans == [pytest.approx((0.0, 1.0), abs=1e-12), pytest.approx((1.0, 2.0), abs=1e-12)]
    told = [w for w in info.warnings if "runs over" in w]
    assert len(told) == 4, told
    assert (f"{scene.label}: parts.housing: layer BAFFLE handle "
            f"{over.dxf.handle} (LINE) runs over handle {hop.dxf.handle} on layer HOPPER along "
            f"{0.5 * length:.4g} mm; that stretch is left out of it") in "\n".join(told)
    assert any(f"handle {second.dxf.handle} (ARC) runs over handle {first.dxf.handle} along "
               f"{r * math.radians(60.0):.4g} mm" in w for w in told), told
    t = np.linspace(0.5, 1.0, 200001)  # the shared stretch, parameters 0.5 to 1 of the first ellipse
    a_mm, b_mm = R_RIM + 30.0, 0.5 * (R_RIM + 30.0)
    speed = np.hypot(a_mm * np.sin(t), b_mm * np.cos(t))
    shared = float(np.sum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t)))  # mm, trapezoids
    assert any(f"handle {flip.dxf.handle} (ELLIPSE) runs over handle {ell.dxf.handle} along "
               f"{shared:.4g} mm" in w for w in told), told
    assert not [w for w in base.warnings if "runs over" in w]
    # every stretch once: the walls' total length is the union's, worked by hand
    def total(k, pr):
        segs = pr[k == WALL_SEGMENT]
        arcs_ = pr[k == WALL_ARC]
        return (np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1]).sum()
                + (arcs_[:, 2] * (arcs_[:, 4] - arcs_[:, 3])).sum())
    added = (10.0 + r * math.radians(360.0)) * 1e-3  # the line's 10 mm and the whole circle
    assert total(kind, par) - total(bkind, bpar) == pytest.approx(added, rel=1e-12)


def test_a_circle_drawn_again_as_an_ellipse_of_ratio_one_is_one_wall(tmp_path):
    """Some exports write a circle as an ELLIPSE of ratio 1. Drawn over a CIRCLE of the same part it
    pushed seeds twice along the whole ring (an elliptic arc was never compared with a circle);
    it is now the circle's arc and is trimmed like an ARC over it: one wall, one warning."""
    path = make_scene(tmp_path)
    doc = ezdxf.readfile(tmp_path / "meter.dxf")
    msp = doc.modelspace()
    cx, cy = CENTER
    r = R_RIM + 20.0  # clear of the meter's arcs
    circle = msp.add_circle((cx, cy), r, dxfattribs={"layer": "HOPPER"})
    again = msp.add_ellipse((cx, cy), major_axis=(0.0, r), ratio=1.0, start_param=0.0, end_param=2 * math.pi,
                            dxfattribs={"layer": "HOPPER"})
    doc.saveas(tmp_path / "meter.dxf")
    scene = load_scene(path)
    model, info = compile_scene(scene)
    kind, par = _walls_on(model, "housing")
    ring = par[(kind == WALL_ARC) & (np.abs(par[:, 2] - r * 1e-3) < 1e-12)]
    assert len(ring) == 1 and ring[0, 4] - ring[0, 3] == pytest.approx(2 * math.pi, abs=1e-12)
    ell = par[kind == WALL_ELLIPSE_ARC]
    assert not (np.abs(np.hypot(ell[:, 2], ell[:, 3]) - r * 1e-3) < 1e-9).any()
    told = [w for w in info.warnings if "runs over" in w]
    assert len(told) == 1 and f"handle {again.dxf.handle} (ELLIPSE) runs over handle {circle.dxf.handle}" in told[0]
    assert f"along {2 * math.pi * r:.4g} mm" in told[0]
    # its major axis along +x: the same arc exactly, so the exact-copy check names it
    (tmp_path / "copy").mkdir()
    path = make_scene(tmp_path / "copy")
    doc = ezdxf.readfile(tmp_path / "copy" / "meter.dxf")
    msp = doc.modelspace()
    circle = msp.add_circle((cx, cy), r, dxfattribs={"layer": "HOPPER"})
    again = msp.add_ellipse((cx, cy), major_axis=(r, 0.0), ratio=1.0, dxfattribs={"layer": "HOPPER"})
    doc.saveas(tmp_path / "copy" / "meter.dxf")
    _, info = compile_scene(load_scene(path))
    assert any(f"handle {again.dxf.handle} draws the same curve as handle {circle.dxf.handle} (CIRCLE); "
               "the copy is left out" in w for w in info.warnings), info.warnings


def test_a_drawing_read_in_the_wrong_unit_is_named(tmp_path):
    """The test meter is drawn in mm (about 0.2 m across). Marked as inches it is 25.4 times too big,
    a 5 m meter, and ran without a word; marked as metres its 100 m fill region took minutes and
    gigabytes building a lattice of 7e7 sites before any message. In millimetres nothing is said."""
    _, mm = compiled(tmp_path)
    assert not [w for w in mm.warnings if "the walls span" in w]
    doc = ezdxf.readfile(tmp_path / "meter.dxf")
    walls = ("WHEEL", "HOUSING", "HOPPER", "BAFFLE")
    box = ezdxf.bbox.extents(e for e in doc.modelspace() if e.dxf.layer in walls)
    span_mm = max(box.size.x, box.size.y)
    (tmp_path / "in").mkdir()
    _, info = compiled(tmp_path / "in", units=1)  # the fill region scales with the walls: seeds fit
    label = tmp_path / "in" / "scene.toml"
    assert [w for w in info.warnings if "the walls span" in w] == [
        f"{label}: the walls span {span_mm * 25.4e-3:.4g} m across; a seed meter is well under 1 m: "
        f"check the drawing's unit (read as in: $INSUNITS, or [drawing] units for a drawing without it)"]
    (tmp_path / "m").mkdir()
    with pytest.raises(SceneError, match=r'feeds\[0\]: region "FILL" spans 100 m x 50 m, 6\.9\de\+07 places '
                                         r"for seeds .* mm across \(at most 2e\+06\); a seed meter's hopper "
                                         r"is far smaller: check the drawing's unit \(read as m: "):
        compiled(tmp_path / "m", units=6)
    (tmp_path / "um").mkdir()  # micrometres: the region holds no seed, and the error says why
    with pytest.raises(SceneError, match=r"holds only 0 seeds .* lower the count; the walls span "
                                         rf"{span_mm * 1e-3:.4g} mm across, less than 4 seeds of 7\.6 mm: "
                                         r"check the drawing's unit \(read as um: "):
        compiled(tmp_path / "um", units=13)


def test_the_report_never_guesses_the_seed_wheel_or_hides_its_speed(tmp_path):
    """Two rotating parts: the first listed used to set the report's rpm (cells given) with no
    word; a speed table: the report's Xr uses the speed after the last knot, which is said."""
    text = BASE + '\n[parts.agitator]\nlayers = ["BAFFLE"]\nmaterial = "steel"\n' \
                  'motion = { kind = "rotate", center = [0.0, 0.0], rpm = 10.0 }\n'
    text = edit(text, 'layers = ["HOUSING", "hopper", "BAFFLE"]', 'layers = ["HOUSING", "hopper"]')
    with pytest.raises(SceneError, match=r"report\.wheel: several rotating parts \(wheel, agitator\); "
                                         r"say which one is the seed wheel"):
        compiled(tmp_path, text)
    _, info = compiled(tmp_path, edit(BASE, "rpm = 30.0", "table = [[0.0, 20.0], [1.0, 20.0], [1.5, 60.0]]"))
    assert info.wheel_rpm == 60.0
    assert any("the report judges every spacing by the wheel's speed after its last knot, 60 r/min"
               in w for w in info.warnings)
    _, info = compiled(tmp_path, BASE)
    assert not any("after its last knot" in w for w in info.warnings)
    _, info = compiled(tmp_path, edit(BASE, "rpm = 30.0", "table = [[0.0, 0.0], [0.5, 30.0]]"))  # a start-up
    assert not any("after its last knot" in w for w in info.warnings)


def test_a_feed_region_across_a_part_outline_is_named(tmp_path):
    """A fill box drawn over the wheel's rim put seeds inside the solid wheel with no word."""
    box = [0.0, 0.05, 0.06, 0.1]  # m: y 50-100 mm crosses the rim (top at y = 80 mm)
    model, info = compiled(tmp_path, overrides={"feeds.0.region": box, "feeds.0.count": 12})
    crossing = [w for w in info.warnings if "crosses the closed wall loop" in w]
    assert len(crossing) == 1 and "of part wheel (layer WHEEL)" in crossing[0]
    rim = max(load_scene(tmp_path / "scene.toml").drawing.layer("WHEEL").loops, key=lambda g: g.area)
    inside = sum(rim.contains(Point(p)) for p in model.pos)
    assert inside > 0 and f"that wall, {inside} of them inside it" in crossing[0], crossing
    _, base = compiled(tmp_path)
    assert not [w for w in base.warnings if "crosses the closed wall loop" in w]


def test_a_sensor_no_seed_can_cross_is_named(tmp_path):
    """A counting line in millimetres typed as metres, or drawn on a wall layer, counted nothing and
    the report said only "0 crossed"."""
    text = edit(BASE, 'layer = "SENSOR"\nremove', 'line = [-100.0, -80.0, 100.0, -80.0]\nremove')
    _, info = compiled(tmp_path, text)
    assert any("sensors[0]: the line (-100, -80) - (100, -80) m lies outside the domain box" in w
               for w in info.warnings), info.warnings
    text = edit(BASE, 'layers = ["HOUSING", "hopper", "BAFFLE"]', 'layers = ["HOUSING", "hopper", "BAFFLE", "SENSOR"]')
    _, info = compiled(tmp_path, text)
    assert any("sensors[0].layer: layer SENSOR is also a wall of part housing" in w for w in info.warnings)
    _, info = compiled(tmp_path)
    assert not any("sensors[0]" in w for w in info.warnings)


def test_a_part_on_a_frozen_layer_is_named(tmp_path):
    """Frozen or off in CAD, mapped by the scene: its walls are in the model, and the run says so;
    a hidden layer the scene does not use is not named."""
    path = make_scene(tmp_path)
    doc = ezdxf.readfile(tmp_path / "meter.dxf")
    for name, hide in (("HOPPER", "freeze"), ("NOTES", "off")):  # NOTES: not a wall of the scene
        table = doc.layers.get(name) if doc.layers.has_entry(name) else doc.layers.add(name)
        getattr(table, hide)()
    doc.saveas(tmp_path / "meter.dxf")
    scene = load_scene(path)
    _, info = compile_scene(scene)
    hidden = [w for w in info.warnings if "in the drawing; the scene maps it" in w]
    assert hidden == [f"{scene.label}: layer HOPPER is frozen in the drawing; the scene maps it, so its "
                      "walls are in the model"]


@pytest.mark.parametrize("motion, says", [
    ("rpm = 3000.0", "its walls move at up to"),
    ("table = [[0.0, 0.0], [0.5, 30.0], [1.0, 2500.0]]", "its walls move at up to"),
    ('velocity = [7.0, 0.0]', "it moves at up to 7 m/s"),  # a belt or slide typed in mm/ms
])
def test_a_wheel_speed_a_seed_meter_never_runs_is_named(tmp_path, motion, says):
    """3000 rpm typed for 30 ran without a word, seeds flung off or through the cells. The rim
    speed is worked by hand from the drawing: the wheel's farthest wall point from its centre
    times the largest |omega| of the table; 30 rpm (the test meter's) says nothing."""
    _, ok = compiled(tmp_path)
    assert not [w for w in ok.warnings if "walls move" in w]
    (tmp_path / "fast").mkdir()
    text = (edit(BASE, 'kind = "rotate", center = "auto", rpm = 30.0', f'kind = "translate", {motion}')
            if "velocity" in motion else edit(BASE, "rpm = 30.0", motion))
    model, info = compiled(tmp_path / "fast", text)
    told = [w for w in info.warnings if "walls move" in w or "it moves at" in w]
    assert len(told) == 1 and f": parts.wheel.motion: {says}" in told[0], told
    if "velocity" in motion:
        return
    rpm = 3000.0 if "3000" in motion else 2500.0
    kind, par = _walls_on(model, "wheel")
    c = model.part_center[0]
    far = max(float(np.hypot(*(row[:2] - c)) + row[2]) if k == WALL_ARC else
              float(max(np.hypot(*(row[:2] - c)), np.hypot(*(row[2:4] - c)))) for k, row in zip(kind, par))
    assert f"{rpm * 2 * math.pi / 60 * far:.3g} m/s ({rpm:.4g} r/min at {far * 1e3:.4g} mm" in told[0], told


@pytest.mark.parametrize("override, key, says", [
    ({"feeds.0.velocity": [0.0, -1000.0]}, "feeds[0].velocity", "1000 m/s; seeds enter a meter"),
    ({"run.gravity": [0.0, -9810.0]}, "run.gravity", "9810 m/s^2 (1e+03 g); above 1000 m/s^2"),
    ({"parts.wheel.motion.rpm": 30000.0}, "parts.wheel.motion", "its walls move at up to"),
    ({"parts.wheel.motion.kind": "translate", "parts.wheel.motion.rpm": None,
      "parts.wheel.motion.velocity": [0.0, 120.0]}, "parts.wheel.motion", "it moves at up to 120 m/s"),
])
def test_a_speed_in_the_wrong_unit_is_refused(tmp_path, override, key, says):
    """A feed velocity of -1000 m/s (mm/s typed as m/s) ran to "finished", seeds flung out of the
    domain through the walls; gravity of -9810 likewise. Beyond SPEED_LIMIT or GRAVITY_LIMIT the
    scene is refused, naming the key; just past the warning level (7 m/s) it runs with a warning."""
    from modeler.compile import SPEED_LIMIT

    with pytest.raises(SceneError) as err:
        compiled(tmp_path, overrides=override)
    msg = str(err.value)
    assert f": {key}: " in msg and says in msg and "\n" not in msg, msg
    if key == "feeds[0].velocity":
        assert f"above {SPEED_LIMIT:g} m/s a unit is wrong" in msg
        (tmp_path / "slow").mkdir()
        _, info = compiled(tmp_path / "slow", overrides={"feeds.0.velocity": [0.0, -7.0]})
        told = [w for w in info.warnings if "feeds[0].velocity" in w]
        assert len(told) == 1 and "7 m/s; seeds enter a meter well under 5 m/s" in told[0], told


def test_a_feed_region_across_many_loops_of_a_layer_is_one_warning(tmp_path):
    """A fill box over a layer of many closed outlines gave one identical warning per outline (36
    for one box). Four square posts on one layer, a box across all of them: one warning, the count
    of loops crossed and of the seeds inside any of them (by hand from the placed seeds)."""
    import shapely

    text = BASE + '\n[parts.posts]\nlayers = ["POSTS"]\nmaterial = "steel"\n'
    path = make_scene(tmp_path, text)
    doc = ezdxf.readfile(tmp_path / "meter.dxf")
    posts = []
    for k in range(4):
        x0 = -30.0 + 15.0 * k
        pts = [(x0, 90.0), (x0 + 8.0, 90.0), (x0 + 8.0, 98.0), (x0, 98.0)]
        doc.modelspace().add_lwpolyline(pts, close=True, dxfattribs={"layer": "POSTS"})
        posts.append(Polygon([(x * 1e-3, y * 1e-3) for x, y in pts]))
    doc.saveas(tmp_path / "meter.dxf")
    scene = load_scene(path, {"feeds.0.region": [-0.04, 0.092, 0.04, 0.12], "feeds.0.count": 8})
    model, info = compile_scene(scene)
    told = [w for w in info.warnings if "feeds[0].region crosses" in w]
    inside = int(shapely.contains(shapely.union_all(posts), shapely.points(model.pos)).sum())
    assert told == [f"{scene.label}: feeds[0].region crosses 4 closed "
                    f"wall loops of part posts (layer POSTS): seeds are placed on both sides of those "
                    f"walls, {inside} of them inside them (draw the region clear of the part, or "
                    f"wholly inside it for a drum)"], told


def test_a_scene_without_a_seed_wheel_is_told_its_report_has_no_spacing(tmp_path):
    """A meter with no rotating part ran without a word and its report said only "run.json:
    report.cells missing"; report.wheel naming a fixed part was taken silently."""
    from reports import ReportError
    from reports.stats import report_settings
    from seedsim.pipeline import report_settings as run_json_report

    text = edit(BASE, 'motion = { kind = "rotate", center = "auto", rpm = 30.0 }', "")
    scene = load_scene(make_scene(tmp_path, text))
    _, info = compile_scene(scene)
    assert [w for w in info.warnings if "no rotating part" in w] == [
        f"{scene.label}: no rotating part: the report's spacing statistics are judged by a seed "
        f"wheel's speed and cells (Xr = v / (rpm/60 cells)), so this run's report will have none; "
        f"give report.release_rate [seeds/s] for a meter without a seed wheel"]
    (tmp_path / "wheel").mkdir()
    _, ok = compiled(tmp_path / "wheel")  # the test meter with its wheel: no such warning
    assert not [w for w in ok.warnings if "no rotating part" in w]
    run = type("Run", (), {"report": run_json_report(info), "path": tmp_path})()
    with pytest.raises(ReportError, match=r"run.json: the scene has no seed wheel \(no rotating part, "
                                        r"report.wheel\)"):
        report_settings(run)
    with pytest.raises(SceneError, match=r'report\.wheel: part "housing" does not rotate \(motion\.kind '
                                         r'= "fixed"\); the seed wheel is a rotating part'):
        load_scene(make_scene(tmp_path, BASE), {"report.wheel": "housing"})


@pytest.mark.parametrize("override, says", [
    ({"materials.soy.density": 1.2}, "materials.soy.density: 1.2 kg/m^3; seeds are about 500-1500"),
    ({"run.gravity": [0.0, 9.81]}, "run.gravity: [0, 9.81] m/s^2 points up (+y)"),
    ({"report.forward_speed_kmh": 800.0}, "report.forward_speed_kmh: 800 km/h; planters sow at 4-16"),
    ({"domain.box": [-100.0, -100.0, 200.0, 250.0]}, "domain.box spans 350 m, "),
    ({"sensors": []}, "no [[sensors]]: no seed is counted"),
    ({"run.output_interval": 5.0}, "run.output_interval: 5 s is longer than run.duration (0.5 s)"),
    ({"feeds.0.fractions": [0.5]}, "feeds[0].fractions sum to 0.5, not 1: they are taken as shares (1)"),
], ids=["density-g-cm3", "gravity-up", "forward-speed", "domain-in-mm", "no-sensor",
        "output-interval", "fractions"])
def test_values_that_run_but_are_likely_a_slip_are_named(tmp_path, override, says):
    """A density typed in g/cm³, gravity upwards, 800 km/h, a domain box in mm typed as m, or no
    sensor at all ran without a word (a designer's walk); the test meter itself says none of it."""
    _, base = compiled(tmp_path)
    slips = ("kg/m^3; seeds are", "points up", "planters sow", "domain.box spans", "no [[sensors]]",
             "is longer than run.duration", "fractions sum to")
    assert not [w for w in base.warnings if any(s in w for s in slips)], base.warnings
    (tmp_path / "slip").mkdir()
    _, info = compiled(tmp_path / "slip", overrides=override)
    told = [w for w in info.warnings if says in w]
    assert len(told) == 1, info.warnings
