"""Compliant parts (brushes, flaps): `[parts.x] compliant = true` -> Model.wall_compliant -> the
engine skips the deep-overlap and tunnelling watchdogs for those walls, with the force law unchanged.

Real simulations (solver.engine.simulate), no mocks.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from modeler import SceneError, load_scene
from modeler.compile import compile_scene
from modeler.materials import BRUSH_WEIGHTS, brush_kn, load_preset
from solver.engine import DEEP_OVERLAP_FRACTION, simulate
from solver.model import Model
from test_engine_scenes import R, disc_props, make_model
from test_modeler_support import BASE, edit, make_scene


def _with(model: Model, **changes) -> Model:
    fields = {f: getattr(model, f) for f in model.__dataclass_fields__}
    fields.update(changes)
    return Model(**fields)


def _last_frame(model):
    frames = []
    result = simulate(model, on_frame=frames.append, checkpoint_every_frame=False)
    return result, frames[-1]


# ------------------------------------------------------------------------ (a) the watchdog skip

def _squeeze(compliant: bool) -> Model:
    """A disc between a fixed wall at x = +R (material 2, soft: kn 20 N/m) and a wall at x = -R
    (material 1, stiff) that moves +x at 0.1 m/s for 0.02 s: it pushes the disc 2 mm (2/3 R) into
    the soft wall, three times the deep-overlap limit (20 % of R = 0.6 mm)."""
    shape, m, i = disc_props(1)
    kn = np.array([[1e4, 2e4, 20.0], [2e4, 0.0, 0.0], [20.0, 0.0, 0.0]])
    tab = lambda v: np.full((3, 3), v)  # noqa: E731
    base = make_model([(0.0, 0.0)], walls=[(0, R, -0.02, R, 0.02), (0, -R, -0.02, -R, 0.02)],
                      wall_part=[0, 1],
                      parts=[dict(motion=0), dict(motion=2, t=[0.0, 0.02, 0.0201],
                                                  vel=[[0.1, 0.0], [0.1, 0.0], [0.0, 0.0]])],
                      gravity=(0.0, 0.0), dt=5e-6, duration=0.04, output_interval=0.01)
    return _with(base, kn=kn, kt=2.0 / 7.0 * kn, restitution=tab(0.5), friction=tab(0.3),
                 rolling_friction=tab(0.0), material=np.zeros(1, np.int64),
                 wall_material=np.array([2, 1], np.int64),
                 wall_compliant=np.array([1 if compliant else 0, 0], np.uint8))


def test_model_default_is_all_rigid():
    model = make_model([(0.0, 0.0)], walls=[(0, -0.01, -R, 0.01, -R)])
    assert model.wall_compliant.dtype == np.uint8 and model.wall_compliant.tolist() == [0]


def test_compliant_wall_takes_a_deflection_far_beyond_the_deep_overlap_limit():
    result, frame = _last_frame(_squeeze(True))
    assert result.status == "finished", result.message
    assert result.t_end == pytest.approx(0.04)
    # the disc was pushed 2 mm (the stiff wall's own overlap is 1e-3 of that) and held there
    x = frame.pos[0, 0]
    assert 1.99e-3 < x < 2.01e-3
    deflection = (x + R) - R   # the disc edge is at x + R, the soft wall at x = R
    assert deflection > 3 * DEEP_OVERLAP_FRACTION * R


def test_the_same_scene_with_a_rigid_wall_stops_on_the_deep_overlap_watchdog():
    result = simulate(_squeeze(False), checkpoint_every_frame=False)
    assert result.status == "failed"
    assert "seed 0: overlap with wall 0 deeper than 20% of its smaller semi-axis" in result.message


def test_a_seed_pushed_through_a_compliant_strip_is_not_a_tunnelling_failure():
    # a disc flung at 1 m/s at a soft strip (kn = 0.5 N/m) passes through it
    shape, m, i = disc_props(1)
    model = make_model([(-2 * R, 0.0)], vel=[(1.0, 0.0)], walls=[(0, 0.0, -0.02, 0.0, 0.02)],
                       kn=0.5, gravity=(0.0, 0.0), dt=1e-5, duration=0.02,
                       output_interval=0.01)
    rigid = simulate(model, checkpoint_every_frame=False)
    assert rigid.status == "failed" and ("tunnelled" in rigid.message or "deeper" in rigid.message)
    result, frame = _last_frame(_with(model, wall_compliant=np.ones(1, np.uint8)))
    assert result.status == "finished", result.message
    assert frame.pos[0, 0] > R  # through the strip, slowed a little


# ------------------------------------------------------------------------ (b) force law unchanged

@pytest.mark.parametrize("k", [2.0, 20.0])
def test_a_seed_resting_on_a_compliant_floor_sinks_m_g_over_k(k):
    shape, m, i = disc_props(1)
    model = make_model([(0.0, R)], walls=[(0, -0.02, 0.0, 0.02, 0.0)], kn=k, e=0.5, mu=0.3,
                       dt=2e-5, duration=1.5, output_interval=0.5)
    model = _with(model, wall_compliant=np.ones(1, np.uint8))
    result, frame = _last_frame(model)
    assert result.status == "finished", result.message
    sink = R - frame.pos[0, 1]
    assert sink == pytest.approx(m[0] * 9.81 / k, rel=0.01)
    if k == 2.0:  # 0.67 mm: deeper than the rigid-wall limit, 0.6 mm
        assert sink > DEEP_OVERLAP_FRACTION * R


# ------------------------------------------------------------------------ (c) scene validation

def _compliant_housing(value: str) -> str:
    return edit(BASE, 'layers = ["HOUSING", "hopper", "BAFFLE"]\nmaterial = "steel"',
                f'layers = ["HOUSING", "hopper", "BAFFLE"]\nmaterial = "steel"\ncompliant = {value}')


def test_compliant_must_be_a_boolean(tmp_path):
    path = make_scene(tmp_path, _compliant_housing('"yes"'))
    with pytest.raises(SceneError) as exc:
        load_scene(path)
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(str(path))
    assert "parts.housing.compliant:" in msg and '"yes"' in msg


def test_compliant_is_spelt_right(tmp_path):
    text = _compliant_housing("true").replace("compliant = true", "complient = true")
    with pytest.raises(SceneError, match=r'parts\.housing\.complient: unknown key; did you mean '
                                         r'"compliant"\?'):
        load_scene(make_scene(tmp_path, text))


# ------------------------------------------------------------------------ (d) scene -> Model

def test_the_flag_reaches_the_model_from_a_scene_file(tmp_path):
    model, info = compile_scene(load_scene(make_scene(tmp_path, _compliant_housing("true"))))
    housing = list(model.part_names).index("housing")
    assert model.wall_compliant.dtype == np.uint8
    assert model.wall_compliant.shape == (model.n_walls,)
    assert np.array_equal(model.wall_compliant, (model.wall_part == housing).astype(np.uint8))
    assert model.wall_compliant.sum() > 0
    assert info.scene_dict["resolved"]["parts"]["housing"]["compliant"] is True
    assert info.scene_dict["resolved"]["parts"]["wheel"]["compliant"] is False
    (tmp_path / "b").mkdir()
    rigid, _ = compile_scene(load_scene(make_scene(tmp_path / "b", BASE)))
    assert rigid.wall_compliant.sum() == 0


def test_a_compliant_rotating_part_compiles(tmp_path):
    text = edit(BASE, 'material = "steel"\nmotion', 'material = "steel"\ncompliant = true\nmotion')
    model, _ = compile_scene(load_scene(make_scene(tmp_path, text)))
    wheel = list(model.part_names).index("wheel")
    assert np.array_equal(model.wall_compliant, (model.wall_part == wheel).astype(np.uint8))


# ------------------------------------------------------------------------ the brush preset

@pytest.mark.parametrize("seed", ["soybean", "maize", "wheat"])
def test_brush_pair_stiffness_follows_the_brush_rule(seed):
    from solver.shapes import area

    p = load_preset(seed)
    v = p.values
    n = v.get("seed.n") or 2.0
    m = v["material.density"] * v["seed.thickness"] * float(
        area(np.array([[v["seed.a"], v["seed.b"], n, n]]))[0])
    d = 2 * min(v["seed.a"], v["seed.b"])
    kn = p.pairs["brush"]["kn"]
    assert kn == pytest.approx(brush_kn(m, d), rel=2e-3)
    assert kn == pytest.approx(BRUSH_WEIGHTS * m * 9.81 / d, rel=2e-3)
    assert set(p.pairs["brush"]) == {"restitution", "friction", "rolling_friction", "kn"}
    # the other values are the rubber ones
    for f in ("restitution", "friction", "rolling_friction"):
        assert p.pairs["brush"][f] == p.pairs["rubber"][f]
    assert load_preset("brush").kind == "wall"
    assert "youngs_modulus" not in " ".join(load_preset("brush").values)
    if seed == "wheat":
        assert kn == pytest.approx(93.7, abs=0.05)
        assert math.isclose(kn * d, BRUSH_WEIGHTS * m * 9.81, rel_tol=2e-3)
