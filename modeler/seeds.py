"""Seed kinds: resolved shapes, size distribution and orientation, and sampling of individual seeds.

A seed kind is a superellipse ``|x/a|^n1 + |y/b|^n2 = 1`` (a, b [m] along the seed's local axes)
with an out-of-plane thickness t [m] and a material. Individual seeds differ by a size factor
``s``: each seed is the kind scaled by s in all three dimensions (a·s, b·s, t·s), so a bigger seed
of the same kind is also thicker and its mass scales with s³. ``s`` is normal with mean 1 and
standard deviation ``size_cv`` (default 0 without a preset), truncated (redrawn, not clipped, so no probability piles up at the
bounds) to ``[1 - 3 cv, 1 + 3 cv]`` or to the kind's ``size_range = [lo, hi]``. Orientation is
uniform on [0, 2π) for ``"random"``, or a fixed angle given in degrees.

Sampling is deterministic: the caller passes a `numpy.random.Generator`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from modeler.errors import SceneError
from modeler.materials import load_preset, preset_names
from modeler.validate import suggest

__all__ = ["SeedKind", "resolve_seeds", "sample_seeds", "outline"]


@dataclass(frozen=True)
class SeedKind:
    """A resolved seed kind.

    Attributes:
        name: kind name; material: material name.
        a, b: nominal semi-axes [m]; n1, n2: exponents (> 1); thickness: nominal thickness [m].
        size_cv: standard deviation of the size factor; size_range: (lo, hi) truncation bounds.
        orientation: None for random, else the angle [rad].
        preset: preset name or None; sources: value -> origin.
    """

    name: str
    material: str
    a: float
    b: float
    n1: float
    n2: float
    thickness: float
    size_cv: float
    size_range: tuple
    orientation: Optional[float]
    preset: Optional[str] = None
    sources: dict = field(default_factory=dict)

    @property
    def shape(self) -> np.ndarray:
        """(4,) float64 nominal [a m, b m, n1, n2]."""
        return np.array([self.a, self.b, self.n1, self.n2])


def resolve_seeds(spec, materials: dict, label: str) -> dict[str, SeedKind]:
    """Seed kinds of the scene with preset values filled in.

    Raises:
        SceneError: a missing shape / thickness without a seed preset, an unknown or non-seed preset.
    """
    out = {}
    for name, s in spec.seeds.items():
        where = f"seeds.{name}"
        preset = None
        if s.preset is not None:
            if s.preset not in preset_names():
                raise SceneError(f'{label}: {where}.preset: unknown preset "{s.preset}"'
                                 f"{suggest(s.preset, preset_names())} (presets: "
                                 f"{', '.join(preset_names())})")
            preset = load_preset(s.preset)
            if preset.kind != "seed":
                seeds = [p for p in preset_names() if load_preset(p).kind == "seed"]
                raise SceneError(f'{label}: {where}.preset: "{s.preset}" is a {preset.kind} '
                                 f"preset, expected a seed preset ({', '.join(seeds)})")
        sources = {}

        def pick(key, value, preset_key, default=None):
            if value is not None:
                sources[key] = "scene"
                return value
            if preset is not None and preset_key in preset.values:
                sources[key] = f"preset {preset.name}: {preset.sources[preset_key]}"
                return preset.values[preset_key]
            if default is not None:
                sources[key] = "built-in default"
                return default
            raise SceneError(f"{label}: {where}.{key}: missing required key (or set preset = "
                             "a seed preset)")

        material = s.material or (preset.name if preset else None)
        if material is None:
            raise SceneError(f"{label}: {where}.material: missing required key (or set preset = "
                             "a seed preset)")
        if s.shape is not None and s.shape.missing() is None:
            a, b = s.shape.a, s.shape.b
            n1, n2 = s.shape.exponents
            sources["shape"] = "scene"
        elif s.shape is not None:  # the keys given, the rest the preset's (SeedSpec checks it has one)
            v = preset.values
            given = s.shape.exponents
            a = s.shape.a if s.shape.a is not None else v["seed.a"]
            b = s.shape.b if s.shape.b is not None else v["seed.b"]
            n1 = given[0] if given[0] is not None else v.get("seed.n1", v.get("seed.n"))
            n2 = given[1] if given[1] is not None else v.get("seed.n2", v.get("seed.n"))
            keys = [k for k in ("a", "b", "n", "n1", "n2") if getattr(s.shape, k) is not None]
            sources["shape"] = (f"scene ({', '.join(keys)}), the rest preset {preset.name}" if keys
                                else f"preset {preset.name}")
        elif preset is not None:
            v = preset.values
            a, b = v["seed.a"], v["seed.b"]
            n1 = v.get("seed.n1", v.get("seed.n"))
            n2 = v.get("seed.n2", v.get("seed.n"))
            sources["shape"] = f"preset {preset.name}"
        else:
            raise SceneError(f"{label}: {where}.shape: missing required key (or set preset = "
                             "a seed preset)")
        thickness = pick("thickness", s.thickness, "seed.thickness")
        cv = pick("size_cv", s.size_cv, "seed.size_cv", 0.0)
        rng = s.size_range if s.size_range is not None else (1.0 - 3.0 * cv, 1.0 + 3.0 * cv)
        orient = None if s.orientation == "random" else math.radians(s.orientation)
        out[name] = SeedKind(name=name, material=material, a=float(a), b=float(b), n1=float(n1),
                             n2=float(n2), thickness=float(thickness), size_cv=float(cv),
                             size_range=(float(rng[0]), float(rng[1])), orientation=orient,
                             preset=preset.name if preset else None, sources=sources)
    return out


def sample_seeds(kind: SeedKind, count: int, rng: np.random.Generator):
    """Draw `count` seeds of one kind.

    Args:
        kind: the seed kind.
        count: number of seeds.
        rng: random generator (consumed in a fixed order: sizes, then angles).

    Returns:
        (shape (count, 4) float64 [a m, b m, n1, n2], thickness (count,) [m],
        theta (count,) [rad], scale (count,) [-]).
    """
    lo, hi = kind.size_range
    scale = np.ones(count)
    if kind.size_cv > 0.0 and count > 0:
        todo = np.arange(count)
        draws = 0
        while todo.size:
            s = rng.normal(1.0, kind.size_cv, todo.size)
            ok = (s >= lo) & (s <= hi)
            scale[todo[ok]] = s[ok]
            todo = todo[~ok]
            draws += 1
            if draws > 1000:  # a range far in the tails: fall back to clipping (documented edge)
                scale[todo] = np.clip(rng.normal(1.0, kind.size_cv, todo.size), lo, hi)
                break
    shape = np.empty((count, 4))
    shape[:, 0] = kind.a * scale
    shape[:, 1] = kind.b * scale
    shape[:, 2] = kind.n1
    shape[:, 3] = kind.n2
    thickness = kind.thickness * scale
    if kind.orientation is None:
        theta = rng.uniform(0.0, 2.0 * math.pi, count)
    else:
        theta = np.full(count, kind.orientation)
    return shape, thickness, theta, scale


def outline(shape_row, pos, theta, n: int = 256) -> np.ndarray:
    """Boundary points (n, 2) [m] of a posed superellipse (parametric form, for shapely tests/plots).

    Args:
        shape_row: (4,) [a m, b m, n1, n2]; pos: (2,) [m]; theta: [rad]; n: number of points.
    """
    a, b, n1, n2 = (float(v) for v in shape_row)
    t = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    c, s = np.cos(t), np.sin(t)
    x = a * np.sign(c) * np.abs(c) ** (2.0 / n1)
    y = b * np.sign(s) * np.abs(s) ** (2.0 / n2)
    ct, st = math.cos(theta), math.sin(theta)
    return np.column_stack([pos[0] + ct * x - st * y, pos[1] + st * x + ct * y])
