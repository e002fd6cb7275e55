"""Every sample scene and sweep variant compiles to a consistent Model.

Checks per scene: shapes (N, 4); masses = ρ·t·area against dense shapely polygons; walls inside the
drawing's box (ezdxf's own extents); every part has walls; dt > 0 and below the limit; the wheel
centre at the origin and the cell count of the generator's parameters (the samples' contract);
overlap under a 20-seed-deep pile < 1 % of the seed width.
"""

from __future__ import annotations

import inspect
import math
import tomllib
from pathlib import Path

import ezdxf
import ezdxf.bbox
import numpy as np
import pytest
from shapely.geometry import Polygon

from modeler import load_scene
from modeler.compile import compile_scene
from modeler.seeds import outline

SAMPLES = Path(__file__).resolve().parent.parent / "samples"
SCENES = {
    "inner_cell_soybean.toml": ("inner_cell_meter", 500),
    "inner_cell_maize.toml": ("inner_cell_meter", 180),
    "inner_cell_wheat.toml": ("inner_cell_meter", 500),
    "outer_cell_a_soybean.toml": ("outer_cell_wheel", 500),
    "outer_cell_b_soybean.toml": ("outer_cell_wheel", 500),
    "outer_cell_maize.toml": ("outer_cell_wheel", 250),
    "outer_cell_wheat.toml": ("outer_cell_wheel", 500),
    "outer_cell_b_maize.toml": ("outer_cell_wheel", 250),
    "outer_cell_b_wheat.toml": ("outer_cell_wheel", 500),
}


def generator_default(generator: str, name: str):
    import samples.generate as gen

    return inspect.signature(getattr(gen, f"make_{generator}")).parameters[name].default


def check_model(model, info, dxf_path, n_expected, generator):
    n = model.n_particles
    assert n == n_expected
    assert model.shape.shape == (n, 4) and model.pos.shape == (n, 2)
    for arr in (model.shape, model.mass, model.pos, model.wall_params, model.kn):
        assert arr.dtype == np.float64 and arr.flags.c_contiguous
    for i in range(0, n, max(1, n // 15)):
        mat = model.material_names[model.material[i]]
        rho = info.scene_dict["resolved"]["materials"][mat]["density"]
        area = Polygon(outline(model.shape[i], (0, 0), 0.0, 8000)).area
        assert model.mass[i] == pytest.approx(rho * model.thickness[i] * area, rel=1e-4)
    doc = ezdxf.readfile(dxf_path)
    ext = ezdxf.bbox.extents(doc.modelspace())
    lo = np.array(ext.extmin)[:2] * 1e-3 - 1e-6
    hi = np.array(ext.extmax)[:2] * 1e-3 + 1e-6
    pts = []
    for kind, w in zip(model.wall_kind, model.wall_params):
        if kind == 0:
            pts += [w[0:2], w[2:4]]
        elif kind == 1:
            t = np.linspace(w[3], w[4], 64)
            pts += list(np.column_stack([w[0] + w[2] * np.cos(t), w[1] + w[2] * np.sin(t)]))
        else:
            t = np.linspace(w[5], w[6], 64)
            major, minor = w[2:4], w[4] * np.array([-w[3], w[2]])
            pts += list(w[0:2] + np.outer(np.cos(t), major) + np.outer(np.sin(t), minor))
    pts = np.array(pts)
    assert np.all(pts >= lo) and np.all(pts <= hi)
    for p in range(len(model.part_names)):
        assert np.sum(model.wall_part == p) > 0, model.part_names[p]
    assert np.all(model.pos >= model.domain[:2]) and np.all(model.pos <= model.domain[2:])
    assert 0 < model.dt <= info.dt_limit
    wheel = model.part_names.index(info.wheel_part)
    assert np.allclose(model.part_center[wheel], 0.0, atol=1e-9)  # drawings: wheel at the origin
    assert info.cells == generator_default(generator, "n_cells")
    assert model.part_omega[wheel, -1] == pytest.approx(-math.pi)  # 30 r/min clockwise
    # practical stiffness: a 20-seed-deep pile squeezes a contact by < 1 % of the seed width
    width = 2 * model.shape[:, :2].min(axis=1)
    soft = np.max(20 * model.mass * 9.81 / model.kn[model.material, model.material] / width)
    assert soft < 0.01
    assert model.sensor_names == ("outlet",) and model.sensor_remove.tolist() == [True]


@pytest.mark.parametrize("name", sorted(SCENES))
def test_sample_scene_compiles(name):
    scene = load_scene(SAMPLES / name)
    model, info = compile_scene(scene)
    generator, count = SCENES[name]
    check_model(model, info, scene.drawing_path, count, generator)
    assert set(info.formats) == {"mp4", "gif"} and info.forward_speed_kmh == 8.0


def test_demo_time_step_in_the_planned_window():
    model, info = compile_scene(load_scene(SAMPLES / "inner_cell_soybean.toml"))
    assert 2e-5 <= model.dt <= 5e-5
    assert model.duration == 3.0
    steps = model.duration / model.dt
    assert steps < 200_000


def test_fig11_sweep_variants_compile():
    sweep = tomllib.loads((SAMPLES / "fig11_shapes.sweep.toml").read_text())
    base = SAMPLES / sweep["sweep"]["base"]
    for variant in sweep["variants"]:
        model, info = compile_scene(load_scene(base, variant["set"]))
        shape = variant["set"]["seeds.soybean.shape"]
        assert model.n_particles == variant["set"]["feeds.0.count"]
        assert np.allclose(model.shape[:, 2], shape["n"])
        # equal seed area in every variant (so equal mass at equal thickness)
        area = Polygon(outline([shape["a"], shape["b"], shape["n"], shape["n"]], (0, 0), 0.0,
                               8000)).area
        assert area == pytest.approx(4.22e-5, rel=2e-3)
        assert 0 < model.dt <= info.dt_limit
    assert len({v["name"] for v in sweep["variants"]}) == len(sweep["variants"]) >= 3


@pytest.mark.parametrize("sweep_file,cells", [("fig12_wheel_diameter.sweep.toml", 36),
                                              ("fig12_outer_wheel_diameter.sweep.toml", 16)])
def test_fig12_sweep_variants_compile(tmp_path, sweep_file, cells):
    import samples.generate as gen

    sweep = tomllib.loads((SAMPLES / sweep_file).read_text())
    base = SAMPLES / sweep["sweep"]["base"]
    rims = []
    for variant in sweep["variants"]:
        d = variant["drawing"]
        path = tmp_path / f"{variant['name']}.dxf"
        getattr(gen, f"make_{d['generator']}")(path, **d["params"])
        overrides = dict(variant.get("set", {}))
        overrides["drawing.file"] = str(path)
        model, info = compile_scene(load_scene(base, overrides))
        wheel = model.wall_part == model.part_names.index("wheel")
        arcs = model.wall_params[wheel & (model.wall_kind == 1)]
        rims.append(arcs[:, 2].max())
        assert rims[-1] == pytest.approx(d["params"]["wheel_diameter"] / 2 * 1e-3, rel=1e-9)
        assert model.n_particles == overrides.get("feeds.0.count", 500) and info.cells == cells
    assert rims == sorted(rims) and len(set(np.round(rims, 9))) == len(rims)
