"""Material presets: every value sourced and tagged, complete pair tables, plausible numbers."""

from __future__ import annotations

import math
import tomllib

import pytest

from modeler import SceneError
from modeler.materials import (PRESET_DIR, auto_kn, elastic_kn, load_preset, preset_names)

SEEDS = ("maize", "soybean", "wheat")
WALLS = ("brush", "pmma", "rubber", "steel")


def test_the_presets_the_brief_asks_for():
    assert preset_names() == sorted(SEEDS + WALLS)
    for name in SEEDS:
        assert load_preset(name).kind == "seed"
    for name in WALLS:
        assert load_preset(name).kind == "wall"


@pytest.mark.parametrize("name", SEEDS + WALLS)
def test_every_value_has_a_source_and_an_honest_flag(name):
    raw = tomllib.loads((PRESET_DIR / f"{name}.toml").read_text())
    items = []
    for section in ("material", "seed"):
        items += list(raw.get(section, {}).items())
    for other, table in raw.get("pairs", {}).items():
        items += list(table.items())
    assert items
    for key, item in items:
        assert set(item) >= {"value", "tag", "verified", "source"}, key
        assert len(item["source"]) > 15, key
        if item["tag"] in ("U", "D"):
            assert item["verified"] is False, (name, key)


@pytest.mark.parametrize("seed", SEEDS)
def test_seed_presets_pair_with_every_material(seed):
    p = load_preset(seed)
    assert set(p.pairs) == {seed} | set(WALLS)
    for other, values in p.pairs.items():
        assert 0 < values["restitution"] <= 1
        assert 0 <= values["friction"] < 1.5
        assert 0 <= values["rolling_friction"] < 0.5
    v = p.values
    assert 800 < v["material.density"] < 1600  # seed true densities, kg/m^3
    assert 1e-3 < v["seed.a"] < 1e-2 and 1e-3 < v["seed.b"] <= v["seed.a"]
    assert 1e-3 < v["seed.thickness"] < 1e-2


def test_wall_densities():
    assert load_preset("steel").values["material.density"] == 7850.0
    assert 1000 < load_preset("pmma").values["material.density"] < 1300


def test_unknown_preset():
    with pytest.raises(SceneError, match=r'unknown preset "soybeen"; did you mean "soybean"\?'):
        load_preset("soybeen")


def test_auto_stiffness_rule_by_hand():
    # soybean preset: m = rho t pi a b (an ellipse), d = 2 b
    p = load_preset("soybean").values
    m = p["material.density"] * p["seed.thickness"] * math.pi * p["seed.a"] * p["seed.b"]
    d = 2 * p["seed.b"]
    kn = auto_kn(m, d)
    assert kn == pytest.approx(m * (1.5 / (0.05 * d)) ** 2)  # the impact term governs here
    assert 2e3 <= kn <= 5e3  # the reduced stiffness DEM practice uses (brief 2.3)
    # undamped impact at 1.5 m/s overlaps 5 % of the width; a 20-deep pile far less
    assert 1.5 * math.sqrt(m / kn) == pytest.approx(0.05 * d)
    assert 20 * m * 9.81 / kn < 0.002 * d
    # the two terms cross at d = v^2 eps_pile / (eps_imp^2 N g) = 22.9 mm: a big seed (a bean
    # or a nut, d = 50 mm) is governed by the pile term
    assert auto_kn(1e-2, 0.05) == pytest.approx(20 * 1e-2 * 9.81 / (0.005 * 0.05))


def test_elastic_stiffness_formula():
    # two identical materials: E* = E / (2 (1 - nu^2))
    e, nu, t = 1.0e8, 0.3, 5e-3
    assert elastic_kn(e, nu, e, nu, t) == pytest.approx(math.pi / 4 * e / (2 * (1 - nu ** 2)) * t)
    # a rigid wall: E* -> E / (1 - nu^2)
    assert elastic_kn(e, nu, 1e30, 0.0, t) == pytest.approx(math.pi / 4 * e / (1 - nu ** 2) * t)
