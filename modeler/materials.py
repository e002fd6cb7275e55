"""Materials, presets and the pair (interaction) table; contact stiffness rules.

Presets (``modeler/presets/<name>.toml``) hold published seed and wall data, every value with its
source, the research brief's evidence tag (V verified, A abstract, U unverified, D derived) and
``verified`` (false for U and D values). Seed presets also give pair values
(``[pairs.<other preset>]``: restitution, friction, rolling_friction).

How a scene names a preset (the choice documented here):
    * ``material = "steel"`` where the scene defines no ``[materials.steel]`` resolves to the preset
      ``steel``; ``[materials.m] preset = "steel", density = 7800`` starts from the preset and
      overrides some values.
    * ``[seeds.k] preset = "soybean"`` takes the seed's shape, thickness, size CV and (unless given)
      its material ``soybean`` from the preset.

Pair values are looked up field by field: the scene's ``[interactions."a-b"]`` (either order), then
the presets' pair table, then the scene's ``[defaults]``, then the built-in defaults below
(kn "auto", kt = 2/7 kn, rolling friction 0). Restitution and friction have no built-in default:
a pair that can touch (seed-seed, seed-wall) without them is an error.

Stiffness ``kn`` [N/m] (force per overlap depth for the whole seed thickness, as `solver.model`):

* a number: used as it is.
* ``"elastic"``: from Young's moduli and Poisson's ratios. A plane-strain line contact of two
  cylinders has no closed-form force-overlap relation (the overlap depends logarithmically on the
  contact width), so we use the common 2D DEM practice

  .. math::  k_n = \\frac{\\pi}{4} E^* t,\\qquad
             E^* = \\Big(\\frac{1-\\nu_1^2}{E_1} + \\frac{1-\\nu_2^2}{E_2}\\Big)^{-1}

  with t the seed thickness (the thinner of two seeds). Real seed moduli give kn ~ 1e5-1e6 N/m and
  dt ~ 1e-6 s; that is why it is not the default.
* ``"auto"`` (default): the reduced, "practical" stiffness of DEM practice (research brief §2.3:
  reduced G is the usual speed-up). We take the smallest kn that keeps overlaps small in the two
  loadings a seed meter sees,

  .. math::  k_n = \\max\\Big(m\\,\\big(\\tfrac{v_{imp}}{\\epsilon_{imp}\\,d}\\big)^2,\\;
             \\frac{N_{pile}\\,m\\,g}{\\epsilon_{pile}\\,d}\\Big)

  an impact at v_imp = 1.5 m/s (a seed dropping ~0.11 m) reaching at most ε_imp = 5 % of the seed
  width d = 2 min(a, b) (the undamped peak overlap is v sqrt(m/k)), and the static overlap under a
  pile N_pile = 20 seeds deep at most ε_pile = 0.5 % of d. m is the nominal seed mass. For soybean
  (m = 2.4e-4 kg, d = 6.96 mm) this gives kn ≈ 4.5e3 N/m: dt ≈ 4.5e-5 s for the demo, a 20-deep
  pile overlap of 1.1e-5 m = 0.15 % of the seed size. A pair takes the larger kn of its seed
  materials. With ``normal_law = "hertz"`` the table holds the coefficient k_h of
  F = k_h δ^1.5 [N/m^1.5]; "auto" then gives k_h = kn / sqrt(ε_imp d), the same force at the
  reference impact overlap (`modeler.compile`).

``kt`` [N/m] defaults to 2/7 kn: for a linear spring-dashpot the tangential and normal oscillation
periods match at kt/kn = 2/7 (a solid sphere; Schäfer, Dippel & Wolf 1996), the usual DEM default.

Compliant parts (``[parts.x] compliant = true``: a brush or flap whose surface yields). The
seed-part overlap is then the bristles' deflection, not an interpenetration of solids, so it may be
as deep as a seed (the engine's deep-overlap and tunnelling watchdogs skip these contacts); the force
law is unchanged, and its stiffness comes from the pair table as usual. It has to be low: the
stiffness that lets a pocket drag a seed under the brush, not the "auto" one (which keeps overlaps
to 5 % of a seed and, against a pocket wall, locks the seed as a rigid brush does). A seed preset
therefore carries a default pair stiffness, but only for the ``brush`` wall preset
(``[pairs.brush] kn``), from the rule

.. math::  k_n = \\frac{N_{brush}\\, m\\, g}{d},\\qquad N_{brush} = 500

(`brush_kn`, `BRUSH_WEIGHTS`): the brush pushes with 500 seed weights when bent by one seed width
d = 2 min(a, b), m the preset's nominal seed mass. Wheat (m = 6.23e-5 kg, d = 3.26 mm):
kn = 93.7 N/m, 0.31 N at one grain width; soybean 169.5 N/m; maize 306 N/m. Why 500:

* enough to wipe: far more than the few seed weights by which the rim's friction and the seed mass
  drag a loose seed, so seeds that are not held by a pocket wall stay behind; in the outer-fill
  wheat scene a brush of 9.4 N/m (50 weights) let a grain half out of its pocket through, and the
  casing's leading corner then locked it (t = 0.25 s), while 93.7-100 N/m wiped or seated such
  grains (samples/outer_cell_wheat.toml, BENCHMARKS.md);
* soft enough to yield: the force at one seed width stays a tenth of the force at which the rigid
  seed-pocket contact ("auto" kn) reaches the deep-overlap limit (20 % of d/2): wheat 0.31 N
  against 1.7 N, so a pocket that drags its seed under the brush never trips the watchdog there;
* the order of a nylon strip brush: a PA6 bristle (E ≈ 3 GPa) of Ø 0.3 mm bends at
  3 E I / L³ ≈ 7 N/m for an 8 mm free length, and some 15 of them press on a wheat grain's 2.9 mm
  thickness, ≈ 100 N/m (an estimate, not a measurement: tag D).

The "auto" and "elastic" rules make no sense for a brush (the brush preset has no modulus, so
"elastic" is an error); a scene sets any other value with ``[interactions."wheat-brush"] kn = ...``.
With ``compliant = false`` such a soft wall trips the deep-overlap watchdog, so the brush preset is
for compliant parts.
"""

from __future__ import annotations

import functools
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, Optional

from pydantic import ValidationError

from modeler.errors import SceneError
from modeler.validate import Num, Spec, format_path, show, suggest

__all__ = [
    "PRESET_DIR",
    "Material",
    "Pair",
    "Preset",
    "preset_names",
    "load_preset",
    "resolve_materials",
    "resolve_pairs",
    "auto_kn",
    "elastic_kn",
    "pair_key",
    "KT_RATIO",
    "V_IMPACT",
    "EPS_IMPACT",
    "PILE_DEPTH",
    "EPS_PILE",
    "G_STANDARD",
    "BRUSH_WEIGHTS",
    "brush_kn",
]

PRESET_DIR = Path(__file__).parent / "presets"

#: Default kt / kn (equal normal and tangential periods for a solid sphere).
KT_RATIO = 2.0 / 7.0
#: Reference impact speed [m/s] of the "auto" stiffness rule.
V_IMPACT = 1.5
#: Largest impact overlap allowed by the "auto" rule, as a fraction of the seed width.
EPS_IMPACT = 0.05
#: Pile depth [seeds] of the "auto" rule's static check.
PILE_DEPTH = 20
#: Largest static overlap under that pile, as a fraction of the seed width.
EPS_PILE = 0.005
#: Standard gravity [m/s²] used by the "auto" rule.
G_STANDARD = 9.81
#: Brush rule: force of a compliant brush bent by one seed width, in seed weights.
BRUSH_WEIGHTS = 500.0


# ----------------------------------------------------------------------------------------- presets

class _Value(Spec):
    value: Num
    unit: Optional[str] = None
    tag: Literal["V", "A", "U", "D"]
    verified: bool
    source: str


class _MaterialValues(Spec):
    density: _Value
    youngs_modulus: Optional[_Value] = None
    poisson: Optional[_Value] = None


class _SeedValues(Spec):
    a: _Value
    b: _Value
    n: Optional[_Value] = None
    n1: Optional[_Value] = None
    n2: Optional[_Value] = None
    thickness: _Value
    size_cv: _Value


class _PairValues(Spec):
    restitution: _Value
    friction: _Value
    rolling_friction: _Value
    kn: Optional[_Value] = None     # only for a compliant wall (the brush rule, `brush_kn`)


class _PresetFile(Spec):
    name: str
    kind: Literal["seed", "wall"]
    description: str
    material: _MaterialValues
    seed: Optional[_SeedValues] = None
    pairs: dict[str, _PairValues] = {}


@dataclass(frozen=True)
class Preset:
    """A preset file, flattened: ``values["material.density"] = 950.0`` and the same key in
    ``sources`` ("<source> [tag, verified]")."""

    name: str
    kind: str
    description: str
    values: dict
    sources: dict
    verified: dict
    pairs: dict  # other preset -> {"restitution": .., "friction": .., "rolling_friction": ..}
    pair_sources: dict

    def get(self, key, default=None):
        return self.values.get(key, default)


def preset_names() -> list[str]:
    """Names of the shipped presets (file stems in `PRESET_DIR`)."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.toml"))


@functools.lru_cache(maxsize=None)
def load_preset(name: str) -> Preset:
    """Read and validate ``presets/<name>.toml``.

    Raises:
        SceneError: unknown preset (with the closest name) or a malformed preset file.
    """
    path = PRESET_DIR / f"{name}.toml"
    if not path.is_file():
        raise SceneError(f'unknown preset "{name}"{suggest(name, preset_names())} '
                         f"(presets: {', '.join(preset_names())})")
    try:
        spec = _PresetFile.model_validate(tomllib.loads(path.read_text(encoding="utf-8")))
    except (ValidationError, tomllib.TOMLDecodeError) as exc:
        raise SceneError(f"{path}: malformed preset: {' '.join(str(exc).split())}") from None
    values, sources, verified = {}, {}, {}
    for section in ("material", "seed"):
        table = getattr(spec, section)
        if table is None:
            continue
        for key in type(table).model_fields:
            item = getattr(table, key)
            if item is None:
                continue
            values[f"{section}.{key}"] = item.value
            sources[f"{section}.{key}"] = f"{item.source} [{item.tag}]"
            verified[f"{section}.{key}"] = item.verified
    pairs, pair_sources = {}, {}
    for other, table in spec.pairs.items():
        given = [k for k in _PairValues.model_fields if getattr(table, k) is not None]
        pairs[other] = {k: getattr(table, k).value for k in given}
        pair_sources[other] = {k: f"preset {name}: {getattr(table, k).source} "
                                  f"[{getattr(table, k).tag}]" for k in given}
        for k in given:
            verified[f"pairs.{other}.{k}"] = getattr(table, k).verified
    return Preset(name=spec.name, kind=spec.kind, description=spec.description, values=values,
                  sources=sources, verified=verified, pairs=pairs, pair_sources=pair_sources)


# ----------------------------------------------------------------------------------------- materials

@dataclass(frozen=True)
class Material:
    """A resolved material.

    Attributes:
        name: name used in the scene.
        density: [kg/m³].
        youngs_modulus: [Pa] or None.
        poisson: [-] or None.
        preset: preset name it came from (or None).
        roles: subset of {"seed", "wall"}.
        sources: value name -> where it came from ("scene" or the preset's citation).
    """

    name: str
    density: float
    youngs_modulus: Optional[float]
    poisson: Optional[float]
    preset: Optional[str]
    roles: frozenset
    sources: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Pair:
    """Resolved interaction values of two materials (names sorted).

    Attributes:
        a, b: material names.
        kn: [N/m] float, or "auto" / "elastic" (compile resolves these with the seeds' sizes).
        kt: [N/m] or None (then kt_ratio * kn).
        kt_ratio: [-].
        restitution, friction, rolling_friction: [-].
        sources: field -> where the value came from.
    """

    a: str
    b: str
    kn: object
    kt: Optional[float]
    kt_ratio: float
    restitution: float
    friction: float
    rolling_friction: float
    sources: dict = field(default_factory=dict)


def pair_key(a: str, b: str) -> tuple[str, str]:
    """The sorted (a, b) key of a pair."""
    return (a, b) if a <= b else (b, a)


def _preset_or_error(name: str, label: str, where: str) -> Preset:
    try:
        return load_preset(name)
    except SceneError as exc:
        raise SceneError(f"{label}: {where}: {exc}") from None


def _used_materials(spec) -> dict[str, tuple[set, str]]:
    used: dict[str, tuple[set, str]] = {}
    for pname, part in spec.parts.items():
        roles, _ = used.setdefault(part.material, (set(), f"parts.{pname}.material"))
        roles.add("wall")
    for sname, seed in spec.seeds.items():
        mat = seed.material or seed.preset
        if mat is None:
            continue  # reported by resolve_seeds
        key = "material" if seed.material else "preset"  # a material taken from the preset's name
        roles, _ = used.setdefault(mat, (set(), f"seeds.{sname}.{key}"))
        roles.add("seed")
    return used


def resolve_materials(spec, label: str) -> dict[str, Material]:
    """Every material used by a part or a seed, with presets applied.

    Args:
        spec: the validated `SceneSpec`.
        label: scene file name for messages.

    Returns:
        name -> `Material`.

    Raises:
        SceneError: an undefined material that is not a preset, a preset of the wrong kind, a
            material without density.
    """
    out = {}
    for name, (roles, where) in _used_materials(spec).items():
        mspec = spec.materials.get(name)
        if mspec is None:
            if name not in preset_names() and where.endswith(".preset"):
                raise SceneError(f'{label}: {where}: unknown preset "{name}"'
                                 f"{suggest(name, preset_names())} (presets: {', '.join(preset_names())})")
            if name not in preset_names():
                known = sorted(set(spec.materials) | set(preset_names()))
                raise SceneError(
                    f'{label}: {where}: undefined material "{name}"{suggest(name, known)} '
                    f"(defined: {', '.join(sorted(spec.materials)) or 'none'}; presets: "
                    f"{', '.join(preset_names())})")
            preset_name, values = name, {}
        else:
            preset_name = mspec.preset
            values = {k: v for k, v in mspec.model_dump().items() if v is not None and k != "preset"}
        preset = (_preset_or_error(preset_name, label, f"materials.{name}.preset")
                  if preset_name else None)
        sources = {}
        resolved = {}
        for key in ("density", "youngs_modulus", "poisson"):
            if key in values:
                resolved[key] = values[key]
                sources[key] = "scene"
            elif preset is not None and f"material.{key}" in preset.values:
                resolved[key] = preset.values[f"material.{key}"]
                sources[key] = f"preset {preset.name}: {preset.sources[f'material.{key}']}"
            else:
                resolved[key] = None
        if resolved["density"] is None:
            raise SceneError(f"{label}: materials.{name}.density: missing required key "
                             "(or set preset = ...)")
        out[name] = Material(name=name, density=resolved["density"],
                             youngs_modulus=resolved["youngs_modulus"], poisson=resolved["poisson"],
                             preset=preset.name if preset else None, roles=frozenset(roles),
                             sources=sources)
    return out


_PAIR_FIELDS = ("kn", "kt", "kt_ratio", "restitution", "friction", "rolling_friction")
_BUILTIN = {"kn": "auto", "kt_ratio": KT_RATIO, "rolling_friction": 0.0}


def _parse_pair_keys(spec, materials: dict, label: str) -> dict:
    pairs = {}
    known = set(spec.materials) | set(materials)
    for key, pspec in spec.interactions.items():
        where = f"interactions.{format_path([key])}"
        names = key.split("-")
        if len(names) != 2 or not all(names):
            raise SceneError(f'{label}: {where}: expected a pair name "a-b" of two materials, '
                             f"got {show(key)}")
        for n in names:
            if n not in known and n not in preset_names():
                raise SceneError(f'{label}: {where}: undefined material "{n}"'
                                 f"{suggest(n, known)} (materials: {', '.join(sorted(known))})")
        k = pair_key(*names)
        if k in pairs:
            raise SceneError(f"{label}: {where}: pair given twice (as "
                             f'"{pairs[k][1]}" and "{key}")')
        pairs[k] = (pspec, key)
    return pairs


def resolve_pairs(spec, materials: dict, seeds: dict, label: str) -> dict:
    """The pair table for every pair of materials that can touch: seed-seed and seed-wall.

    Args:
        spec: validated `SceneSpec`; materials: from `resolve_materials`; seeds: name -> SeedKind.
        label: scene file name.

    Returns:
        (a, b) sorted -> `Pair`.

    Raises:
        SceneError: a pair without restitution or friction after presets and defaults; a pair name
            that is malformed, repeated or names an unknown material.
    """
    given = _parse_pair_keys(spec, materials, label)
    seed_mats = sorted({s.material for s in seeds.values()})
    wall_mats = sorted({p.material for p in spec.parts.values()})
    needed = set()
    for i, a in enumerate(seed_mats):
        for b in seed_mats[i:]:
            needed.add(pair_key(a, b))
        for w in wall_mats:
            needed.add(pair_key(a, w))
    out = {}
    defaults = spec.defaults
    for a, b in sorted(needed):
        values, sources, level = {}, {}, {}

        def put(f, v, src, lvl):
            if f not in values:
                values[f], sources[f], level[f] = v, src, lvl

        scene_pair = given.get((a, b))
        if scene_pair is not None:
            pspec, key = scene_pair
            for f in _PAIR_FIELDS:
                if getattr(pspec, f) is not None:
                    put(f, getattr(pspec, f), pspec.source or f'scene [interactions."{key}"]', 0)
        pa, pb = materials[a].preset, materials[b].preset
        for first, second in ((pa, pb), (pb, pa)):
            if first is None or second is None:
                continue
            preset = load_preset(first)
            if second in preset.pairs:
                for f, v in preset.pairs[second].items():
                    put(f, v, preset.pair_sources[second][f], 1)
                break
        for f in _PAIR_FIELDS:
            if getattr(defaults, f) is not None:
                put(f, getattr(defaults, f), "scene [defaults]", 2)
        if "kt" in values and "kt_ratio" in values:
            # the more specific level wins (a pair's kt beats a default ratio and vice versa)
            values.pop("kt_ratio" if level["kt"] <= level["kt_ratio"] else "kt")
        for f, v in _BUILTIN.items():
            if f == "kt_ratio" and "kt" in values:
                continue
            put(f, v, "built-in default", 3)
        missing = [f for f in ("restitution", "friction") if f not in values]
        if missing:
            name = f"{a}-{b}"
            raise SceneError(
                f'{label}: interactions: missing pair "{name}" ({", ".join(missing)}); add '
                f'[interactions."{name}"] with {" and ".join(missing)}, or give them in [defaults]')
        out[(a, b)] = Pair(a=a, b=b, kn=values["kn"], kt=values.get("kt"),
                           kt_ratio=values.get("kt_ratio", KT_RATIO),
                           restitution=values["restitution"], friction=values["friction"],
                           rolling_friction=values["rolling_friction"], sources=sources)
    return out


# ----------------------------------------------------------------------------------------- stiffness

def auto_kn(mass: float, width: float, g: float = G_STANDARD) -> float:
    """Practical normal stiffness [N/m] of the "auto" rule (module docstring).

    Args:
        mass: nominal seed mass [kg].
        width: seed width d = 2 min(a, b) [m].
        g: gravity [m/s²].
    """
    impact = mass * (V_IMPACT / (EPS_IMPACT * width)) ** 2
    pile = PILE_DEPTH * mass * g / (EPS_PILE * width)
    return float(max(impact, pile))


def brush_kn(mass: float, width: float, g: float = G_STANDARD) -> float:
    """Default stiffness [N/m] of a seed against a compliant brush (module docstring, "Compliant
    parts"): kn = BRUSH_WEIGHTS m g / d, the brush pushing with 50 seed weights when bent by one
    seed width.

    Args:
        mass: nominal seed mass [kg].
        width: seed width d = 2 min(a, b) [m].
        g: gravity [m/s²].
    """
    return float(BRUSH_WEIGHTS * mass * g / width)


def elastic_kn(e1: float, nu1: float, e2: float, nu2: float, thickness: float) -> float:
    """kn = (π/4) E* t [N/m] with E* = 1 / ((1 - ν1²)/E1 + (1 - ν2²)/E2) (module docstring).

    Args:
        e1, e2: Young's moduli [Pa]; nu1, nu2: Poisson's ratios; thickness: seed thickness [m].
    """
    e_star = 1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2)
    return float(math.pi / 4.0 * e_star * thickness)
