"""Scene files: the TOML schema (pydantic v2), `load_scene`, and the frozen `Scene` it returns.

A scene says which drawing to use, which of its layers move and how, what the seeds are, where
they start, where they are counted, and how long to run. Units in a scene file are SI with two
exceptions a designer expects: wheel speed in rpm, angles (seed orientation) in degrees, forward
speed in km/h. Coordinates (boxes, lines, centres) are metres in the drawing's frame after its unit
conversion (a drawing in mm has been scaled by 1e-3 by `cadbridge`).

Tables (every key below is optional unless marked *required*):

``[drawing]``       ``file`` *required* (relative to the scene file's folder), ``units`` ("mm", ...
                    for unitless drawings, passed to `cadbridge.load`), ``spline_tol`` [m].
``[materials.N]``   ``preset`` (name of a file in ``modeler/presets``), ``density`` [kg/m³],
                    ``youngs_modulus`` [Pa], ``poisson`` [-]. A material used but not defined
                    resolves to the preset of the same name (``material = "steel"`` just works).
``[defaults]``      pair values used where a pair gives none: ``kn`` ("auto" | "elastic" | N/m),
                    ``kt`` [N/m], ``kt_ratio``, ``restitution``, ``friction``, ``rolling_friction``.
``[interactions."a-b"]``  the same keys for one pair of materials (order of a, b irrelevant).
``[parts.N]``       ``layers`` *required* (a name or a list, case-insensitive), ``material``
                    *required*, ``motion`` (see `modeler.motion`), ``two_sided`` (true),
                    ``compliant`` (false; true: a brush or flap whose surface yields, see
                    modeler/README.md "Compliant parts").
``[seeds.N]``       ``preset``, ``material``, ``shape = {a, b, n}`` or ``{a, b, n1, n2}`` [m],
                    ``thickness`` [m], ``size_cv``, ``size_range = [lo, hi]``, ``orientation``
                    ("random" or degrees). Missing values come from the seed preset ``preset``.
``[[feeds]]``       ``seeds`` *required* (a kind or a list, with ``fractions``), ``region``
                    *required* (a layer with one closed loop, or [xmin, ymin, xmax, ymax] [m]),
                    one of ``count`` / ``fill_fraction`` / ``rate`` [seeds/s] (with ``start``,
                    ``stop`` [s]), ``velocity = [vx, vy]`` [m/s].
``[[sensors]]``     ``name`` *required*, ``layer`` (one line) or ``line = [x0, y0, x1, y1]`` [m],
                    ``remove`` (true: a counted seed leaves the simulation).
``[domain]``        ``box = [xmin, ymin, xmax, ymax]`` [m] or ``margin`` [m] around the drawing (0.05).
``[run]``           ``duration`` *required* [s], ``dt`` ("auto" or s), ``dt_safety``,
                    ``output_interval`` [s], ``seed``, ``method``, ``tol``, ``max_iter``, ``threads``,
                    ``normal_law`` ("linear" | "hertz" | "area"), ``gravity = [gx, gy]`` [m/s²],
                    ``on_jam`` ("stop" | "remove": a seed squeezed deeper than 20 % of its size
                    between parts stops the run, or is taken out as jammed and logged).
``[report]``        ``forward_speed_kmh``, ``cells`` ("auto" or an integer), ``formats``
                    (subset of "mp4", "gif"), ``wheel`` (the part whose rpm and cells the report uses;
                    default: the only rotating part), ``sensor`` (the sensor whose events the report
                    uses; default: the only sensor).

`load_scene(path, overrides)` parses, applies dotted-key overrides, validates the schema, loads the
drawing with `cadbridge.load`, resolves presets and references (`modeler.materials`) and checks
layers; every failure is a one-line `SceneError`. The result is a frozen `Scene`; turning it into
arrays is `modeler.compile.compile_scene`.
"""

from __future__ import annotations

import json
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Optional, Union

from pydantic import Field, ValidationError, field_validator, model_validator
from pydantic_core import PydanticCustomError

from modeler.errors import SceneError
from modeler.validate import (
    NAME_RE, Num, Spec, format_path, int_ranged, num_or, ranged, scene_error_from_pydantic,
    show, suggest, vec,
)

__all__ = [
    "Scene",
    "SceneSpec",
    "DrawingSpec",
    "MaterialSpec",
    "PairSpec",
    "MotionSpec",
    "PartSpec",
    "ShapeSpec",
    "SeedSpec",
    "FeedSpec",
    "SensorSpec",
    "DomainSpec",
    "RunSpec",
    "ReportSpec",
    "load_scene",
    "apply_overrides",
    "parse_toml",
    "FORMATS",
    "NORMAL_LAWS",
    "DEFAULT_METHODS",
]

#: Animation formats the report can write.
FORMATS = ("mp4", "gif")
#: Normal force laws by scene name -> solver.model.NORMAL_* value.
NORMAL_LAWS = {"linear": 0, "hertz": 1, "area": 2}
#: Narrow-phase method names used when `solver.contact` does not (yet) publish its own list.
DEFAULT_METHODS = ("intersection", "paper", "mtd")
#: Default margin [m] of the simulation domain around the drawing's box.
DEFAULT_DOMAIN_MARGIN = 0.05

Positive = ranged(0, lo_open=True)
NonNeg = ranged(0)
Fraction01 = ranged(0, 1, lo_open=True)


# ----------------------------------------------------------------------------------------- schema

class DrawingSpec(Spec):
    """``[drawing]``: file (relative to the scene's folder), units for unitless drawings."""

    file: str
    units: Optional[str] = None
    spline_tol: Optional[ranged(1e-7)] = None  # cadbridge.SPLINE_TOL_MIN


class MaterialSpec(Spec):
    """``[materials.NAME]``: density [kg/m³], Young's modulus [Pa], Poisson's ratio, or a preset."""

    preset: Optional[str] = None
    density: Optional[Positive] = None
    youngs_modulus: Optional[Positive] = None
    poisson: Optional[ranged(0, 0.5, hi_open=True)] = None


class PairSpec(Spec):
    """One pair of materials (or ``[defaults]``): stiffness, restitution and friction."""

    kn: num_or("auto", "elastic", lo=0, lo_open=True) = None
    kt: Optional[Positive] = None
    kt_ratio: Optional[ranged(0, 1, lo_open=True)] = None
    restitution: Optional[Fraction01] = None
    friction: Optional[NonNeg] = None
    rolling_friction: Optional[NonNeg] = None
    source: Optional[str] = None

    @model_validator(mode="after")
    def _one_kt(self):
        if self.kt is not None and self.kt_ratio is not None:
            raise PydanticCustomError("keyed", "give kt or kt_ratio, not both", {"key": "kt_ratio"})
        return self


class MotionSpec(Spec):
    """A part's prescribed motion (see `modeler.motion`): fixed, rotate or translate.

    rotate: ``center = [x, y] | "auto"`` [m], one of ``rpm`` [rev/min], ``ramp = {rpm, time}``
    (linear from rest to rpm over time [s], then constant), ``table = [[t, rpm], ...]``;
    ``direction = "ccw" | "cw"`` (the sense: ``rpm`` and the ramp's rpm are speeds >= 0; a
    table's rpm may change sign, relative to the direction). translate: ``velocity = [vx, vy]`` [m/s] or
    ``table = [[t, vx, vy], ...]``.
    """

    kind: Literal["fixed", "rotate", "translate"] = "fixed"
    center: Any = "auto"
    rpm: Optional[Num] = None
    ramp: Optional[dict] = None
    table: Optional[list] = None
    direction: Literal["ccw", "cw"] = "ccw"
    velocity: Optional[vec(2, "numbers [vx, vy] (m/s)")] = None

    @field_validator("center", mode="before")
    @classmethod
    def _center(cls, value):
        if value == "auto":
            return value
        if (isinstance(value, (list, tuple)) and len(value) == 2
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
            return tuple(float(v) for v in value)
        raise PydanticCustomError("center", 'expected [x, y] (m) or "auto", got {got}',
                                  {"got": show(value)})

    @field_validator("ramp", mode="before")
    @classmethod
    def _ramp(cls, value):
        if not isinstance(value, dict):
            raise PydanticCustomError("ramp", "expected a table {{rpm = .., time = ..}}, got {got}",
                                      {"got": show(value)})
        for key in value:
            if key not in ("rpm", "time"):
                raise PydanticCustomError(
                    "ramp", 'unknown key "{key}" in ramp{hint}; expected rpm and time',
                    {"key": key, "hint": suggest(str(key), ("rpm", "time"))})
        for key in ("rpm", "time"):
            v = value.get(key)
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise PydanticCustomError("ramp", "ramp.{key}: expected a number, got {got}",
                                          {"key": key, "got": show(v) if key in value else "nothing"})
        if value["time"] <= 0:
            raise PydanticCustomError("ramp", "ramp.time: expected a number > 0, got {got}",
                                      {"got": show(value["time"])})
        return {"rpm": float(value["rpm"]), "time": float(value["time"])}

    @field_validator("table", mode="before")
    @classmethod
    def _table(cls, value):
        if not isinstance(value, list) or not value:
            raise PydanticCustomError("table", "expected a non-empty list of rows, got {got}",
                                      {"got": show(value)})
        width = len(value[0]) if isinstance(value[0], list) else 0
        rows = []
        for i, row in enumerate(value):
            if (not isinstance(row, list) or len(row) != width or width not in (2, 3)
                    or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in row)):
                raise PydanticCustomError(
                    "table", "row {i}: expected [t, rpm] or [t, vx, vy] numbers, got {got}",
                    {"i": i, "got": show(row)})
            rows.append([float(v) for v in row])
        times = [r[0] for r in rows]
        if times[0] != 0.0:
            raise PydanticCustomError("table", "the first row's time must be 0, got {got}",
                                      {"got": show(times[0])})
        if any(b <= a for a, b in zip(times, times[1:])):
            raise PydanticCustomError("table", "times must increase, got {got}",
                                      {"got": show(times)})
        return rows

    @model_validator(mode="after")
    def _consistent(self):
        kind = self.kind
        if kind == "rotate":
            given = [k for k in ("rpm", "ramp", "table") if getattr(self, k) is not None]
            if len(given) != 1:
                raise PydanticCustomError(
                    "keyed", "a rotating part needs exactly one of rpm, ramp, table; got {got}",
                    {"key": "rpm", "got": ", ".join(given) or "none"})
            if self.table is not None and len(self.table[0]) != 2:
                raise PydanticCustomError("keyed", "a rotation table has rows [t, rpm]",
                                          {"key": "table"})
            if self.velocity is not None:
                raise PydanticCustomError("keyed", "velocity is for kind = \"translate\"",
                                          {"key": "velocity"})
            # the sense of turning is `direction`; a negative speed beside it would contradict it
            # (a table may reverse: its sign is relative to `direction`)
            speed = self.rpm if self.rpm is not None else (self.ramp or {}).get("rpm")
            if speed is not None and speed < 0.0:
                raise PydanticCustomError(
                    "keyed", 'expected a speed >= 0, got {got}; the sense of turning is '
                    'direction = "ccw" | "cw"', {"key": "rpm" if self.rpm is not None else "ramp",
                                                 "got": show(speed)})
        elif kind == "translate":
            given = [k for k in ("velocity", "table") if getattr(self, k) is not None]
            if len(given) != 1:
                raise PydanticCustomError(
                    "keyed", "a translating part needs exactly one of velocity, table; got {got}",
                    {"key": "velocity", "got": ", ".join(given) or "none"})
            if self.table is not None and len(self.table[0]) != 3:
                raise PydanticCustomError("keyed", "a translation table has rows [t, vx, vy]",
                                          {"key": "table"})
            for k in ("rpm", "ramp"):
                if getattr(self, k) is not None:
                    raise PydanticCustomError("keyed", 'only for kind = "rotate"', {"key": k})
        else:
            for k in ("rpm", "ramp", "table", "velocity"):
                if getattr(self, k) is not None:
                    raise PydanticCustomError("keyed", 'not used by kind = "fixed"; set kind',
                                              {"key": k})
        return self


class PartSpec(Spec):
    """``[parts.NAME]``: the layers that form one rigid body, its material and motion."""

    layers: Union[str, list[str]]
    material: str
    motion: MotionSpec = MotionSpec()
    two_sided: bool = True
    #: a brush or flap whose surface yields: its seed overlaps are the bristles' deflection, so its
    #: contacts are exempt from the engine's deep-overlap and tunnelling watchdogs
    compliant: bool = False

    @field_validator("layers", mode="before")
    @classmethod
    def _layers(cls, value):
        if isinstance(value, str):
            value = [value]
        if (not isinstance(value, list) or not value
                or not all(isinstance(v, str) and v for v in value)):
            raise PydanticCustomError("layers", "expected a layer name or a non-empty list of "
                                      "layer names, got {got}", {"got": show(value)})
        return list(value)

    @field_validator("two_sided")
    @classmethod
    def _two_sided(cls, value):
        if not value:
            raise PydanticCustomError(
                "two_sided", "one-sided walls are not supported by the solver (its walls are "
                "two-sided); remove two_sided or set it to true", {})
        return value


#: largest semi-axis [m] taken for a seed (a 10 cm half-length: beyond any seed a meter sows)
SEED_SEMI_AXIS_MAX = 0.1


class ShapeSpec(Spec):
    """Superellipse ``|x/a|^n1 + |y/b|^n2 = 1``: semi-axes a, b [m], exponent n or n1, n2 (> 1).
    Complete without a preset; beside a seed preset any key left out is the preset's (a sweep
    varies ``seeds.X.shape.a`` alone)."""

    a: Optional[Positive] = None
    b: Optional[Positive] = None
    n: Optional[ranged(1, lo_open=True)] = None
    n1: Optional[ranged(1, lo_open=True)] = None
    n2: Optional[ranged(1, lo_open=True)] = None

    @model_validator(mode="after")
    def _exponents(self):
        for key in ("a", "b"):  # a length typed in millimetres is a thousand times too large
            v = getattr(self, key)
            if v is not None and v > SEED_SEMI_AXIS_MAX:
                raise PydanticCustomError(
                    "keyed", "{got} m is larger than any seed (scene lengths are in metres: "
                    "{mm} mm is {si})", {"key": key, "got": show(v), "mm": f"{v:g}",
                                         "si": f"{v * 1e-3:g}"})
        if self.n is not None and (self.n1 is not None or self.n2 is not None):
            raise PydanticCustomError("keyed", "give n, or n1 and n2, not both", {"key": "n"})
        return self

    def missing(self) -> Optional[tuple[str, str]]:
        """The first key a shape without a preset lacks and what to say, or None."""
        for key in ("a", "b"):
            if getattr(self, key) is None:
                return key, "missing required key"
        if self.n is None and (self.n1 is None or self.n2 is None):
            return ("n" if self.n1 is None and self.n2 is None else ("n1" if self.n1 is None else "n2"),
                    "missing required key (n, or both n1 and n2)")
        return None

    @property
    def exponents(self) -> tuple[Optional[float], Optional[float]]:
        """(n1, n2), None where not given."""
        return (self.n, self.n) if self.n is not None else (self.n1, self.n2)


class SeedSpec(Spec):
    """``[seeds.NAME]``: one kind of seed (missing values from its ``preset``)."""

    preset: Optional[str] = None
    material: Optional[str] = None
    shape: Optional[ShapeSpec] = None
    thickness: Optional[Positive] = None
    size_cv: Optional[ranged(0, 1.0 / 3.0, hi_open=True)] = None
    size_range: Optional[vec(2, "scale factors [lo, hi]")] = None
    orientation: num_or("random") = "random"

    @field_validator("thickness")
    @classmethod
    def _thickness(cls, value):
        if value is not None and value > SEED_SEMI_AXIS_MAX:  # millimetres typed as metres
            raise PydanticCustomError(
                "thickness", "{got} m is thicker than any seed (scene lengths are in metres: "
                "{mm} mm is {si})", {"got": show(value), "mm": f"{value:g}", "si": f"{value * 1e-3:g}"})
        return value

    @field_validator("size_range")
    @classmethod
    def _range(cls, value):
        if value is not None and not (0.0 < value[0] <= 1.0 <= value[1]):
            raise PydanticCustomError("size_range", "expected [lo, hi] with 0 < lo <= 1 <= hi, "
                                      "got {got}", {"got": show(list(value))})
        return value

    @model_validator(mode="after")
    def _whole_shape(self):
        gap = self.shape.missing() if self.shape is not None and self.preset is None else None
        if gap is not None:
            raise PydanticCustomError("keyed", gap[1], {"key": ("shape", gap[0])})
        return self


#: most seeds one feed places (a hopper of a seed meter holds thousands; the engine's arrays for
#: 1e8 would not fit in memory)
FEED_COUNT_MAX = 1_000_000


class FeedSpec(Spec):
    """``[[feeds]]``: seeds placed at the start (count / fill_fraction) or flowing in (rate)."""

    seeds: Union[str, list[str]]
    fractions: Optional[list[Num]] = None
    region: Any
    count: Optional[int_ranged(1)] = None
    fill_fraction: Optional[ranged(0, 1, lo_open=True, hi_open=True)] = None
    rate: Optional[Positive] = None
    start: NonNeg = 0.0
    stop: Optional[Positive] = None
    velocity: vec(2, "numbers [vx, vy] (m/s)") = (0.0, 0.0)

    @field_validator("count")
    @classmethod
    def _count_cap(cls, value):
        if value is not None and value > FEED_COUNT_MAX:
            raise PydanticCustomError(
                "count", "{got} seeds are more than the engine can hold (at most {cap} per feed)",
                {"got": str(value), "cap": f"{FEED_COUNT_MAX:,}"})
        return value

    @field_validator("seeds", mode="before")
    @classmethod
    def _seeds(cls, value):
        if isinstance(value, str):
            value = [value]
        if (not isinstance(value, list) or not value
                or not all(isinstance(v, str) and v for v in value)):
            raise PydanticCustomError("seeds", "expected a seed kind or a list of seed kinds, "
                                      "got {got}", {"got": show(value)})
        return list(value)

    @field_validator("region", mode="before")
    @classmethod
    def _region(cls, value):
        if isinstance(value, str) and value:
            return value
        if (isinstance(value, list) and len(value) == 4
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
            box = tuple(float(v) for v in value)
            if box[2] <= box[0] or box[3] <= box[1]:
                raise PydanticCustomError("region", "expected a box [xmin, ymin, xmax, ymax] "
                                          "with xmin < xmax and ymin < ymax, got {got}",
                                          {"got": show(value)})
            return box
        raise PydanticCustomError("region", "expected a layer name or a box [xmin, ymin, xmax, "
                                  "ymax] (m), got {got}", {"got": show(value)})

    @model_validator(mode="after")
    def _how_many(self):
        given = [k for k in ("count", "fill_fraction", "rate") if getattr(self, k) is not None]
        if self.rate is not None and "count" in given:
            given.remove("count")  # rate + count: that many seeds at that rate
        if len(given) != 1:
            raise PydanticCustomError(
                "keyed", "give one of count, fill_fraction, rate; got {got}",
                {"key": "count", "got": ", ".join(given) or "none"})
        if self.rate is not None:
            if self.stop is None and self.count is None:
                raise PydanticCustomError("keyed", "a feed with a rate needs stop (s) or count",
                                          {"key": "stop"})
            if self.stop is not None and self.count is not None:  # the count would ignore stop
                raise PydanticCustomError(
                    "keyed", "a feed with a rate takes stop (s) or count, not both: count seeds at "
                    "that rate end at start + count / rate", {"key": "stop"})
            if self.stop is not None and self.stop <= self.start:
                raise PydanticCustomError("keyed", "expected stop > start ({start} s), got {got}",
                                          {"key": "stop", "start": self.start,
                                           "got": show(self.stop)})
        elif self.stop is not None:
            raise PydanticCustomError("keyed", "stop is only used with rate", {"key": "stop"})
        if self.fractions is not None:
            if len(self.fractions) != len(self.seeds):
                raise PydanticCustomError("keyed", "expected {n} fractions (one per seed kind), "
                                          "got {got}", {"key": "fractions", "n": len(self.seeds),
                                                        "got": show(self.fractions)})
            if any(f < 0 for f in self.fractions) or sum(self.fractions) <= 0:
                raise PydanticCustomError("keyed", "expected non-negative fractions with a "
                                          "positive sum, got {got}",
                                          {"key": "fractions", "got": show(self.fractions)})
        return self


class SensorSpec(Spec):
    """``[[sensors]]``: a counting line from a layer (one line on it) or given as coordinates."""

    name: str
    layer: Optional[str] = None
    line: Optional[vec(4, "numbers [x0, y0, x1, y1] (m)")] = None
    remove: bool = True

    @model_validator(mode="after")
    def _where(self):
        if (self.layer is None) == (self.line is None):
            raise PydanticCustomError("keyed", "give layer or line (exactly one)", {"key": "layer"})
        if self.line is not None and self.line[:2] == self.line[2:]:
            raise PydanticCustomError("keyed", "the line has zero length", {"key": "line"})
        return self


class DomainSpec(Spec):
    """``[domain]``: an explicit box [m] or a margin [m] around the drawing's box."""

    box: Optional[vec(4, "numbers [xmin, ymin, xmax, ymax] (m)")] = None
    margin: Optional[NonNeg] = None

    @model_validator(mode="after")
    def _box(self):
        if self.box is not None and self.margin is not None:
            raise PydanticCustomError("keyed", "give box or margin, not both", {"key": "margin"})
        if self.box is not None and (self.box[2] <= self.box[0] or self.box[3] <= self.box[1]):
            raise PydanticCustomError("keyed", "expected xmin < xmax and ymin < ymax, got {got}",
                                      {"key": "box", "got": show(list(self.box))})
        return self


class RunSpec(Spec):
    """``[run]``: duration [s], time step, output interval [s], random seed, solver options."""

    duration: Positive
    dt: num_or("auto", lo=0, lo_open=True) = "auto"
    dt_safety: Optional[ranged(0, 1, lo_open=True)] = None
    output_interval: Positive = 0.01
    seed: int_ranged(0) = 0
    method: str = "intersection"
    tol: Positive = 1e-10
    max_iter: int_ranged(1) = 50
    # One thread by default: on the 2-core machines we measure on, the engine's threaded path was
    # slower in wall time than one thread (BENCHMARKS.md); 0 means every core.
    threads: int_ranged(0) = 1
    normal_law: Literal["linear", "hertz", "area"] = "linear"
    gravity: vec(2, "numbers [gx, gy] (m/s^2)") = (0.0, -9.81)
    # "remove": a seed caught between a moving part and the casing (a deep overlap or a seed pushed
    # through a wall) is taken out as jammed, as a real meter crushes or cuts it, and logged in
    # run.json "jams"; "stop": the run fails there (solver.model.Model.on_jam)
    on_jam: Literal["stop", "remove"] = "stop"


class ReportSpec(Spec):
    """``[report]``: forward speed [km/h], cells per revolution, nominal release rate [seeds/s]
    (default the wheel's rpm/60 × cells), animation formats, wheel part,
    sensor, the standard whose limits the indices are judged by (a name of
    `reports.standards.STANDARDS`, checked by the pipeline; default JB/T 10293), the crossing
    direction counted (``"down"``, ``"majority"``, ``"both"``, +1 or -1; see `reports.stats`) and
    the flow-rate window [s]."""

    forward_speed_kmh: Positive = 8.0
    cells: Union[Literal["auto"], int_ranged(1)] = "auto"
    # nominal seeds per second [1/s] (one per cell): Xr = v / release_rate. Default: the seed
    # wheel's rpm/60 × cells; needed for a meter without one (a belt: speed / hole pitch)
    release_rate: Optional[Positive] = None
    formats: list[Literal["mp4", "gif"]] = ["mp4", "gif"]
    wheel: Optional[str] = None
    sensor: Optional[str] = None
    standard: Optional[str] = None
    direction: Union[Literal["down", "majority", "both"], Literal[1, -1]] = "down"
    flow_window: Optional[Positive] = None

    @field_validator("cells", mode="before")
    @classmethod
    def _cells(cls, value):
        if value == "auto" or (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
            return value
        raise PydanticCustomError("cells", 'expected "auto" or an integer >= 1, got {got}',
                                  {"got": show(value)})

    @field_validator("direction", mode="before")
    @classmethod
    def _direction(cls, value):
        if (value in ("down", "majority", "both") and isinstance(value, str)) or (
                value in (1, -1) and isinstance(value, int) and not isinstance(value, bool)):
            return value
        raise PydanticCustomError("direction", 'expected "down", "majority", "both", 1 or -1, got {got}',
                                  {"got": show(value)})


class SceneSpec(Spec):
    """The whole scene file, validated (no drawing loaded, no presets resolved)."""

    drawing: DrawingSpec
    materials: dict[str, MaterialSpec] = {}
    defaults: PairSpec = PairSpec()
    interactions: dict[str, PairSpec] = {}
    parts: dict[str, PartSpec]
    seeds: dict[str, SeedSpec]
    feeds: list[FeedSpec] = Field(min_length=1)
    sensors: list[SensorSpec] = []
    domain: DomainSpec = DomainSpec()
    run: RunSpec
    report: ReportSpec = ReportSpec()

    @field_validator("materials", "parts", "seeds")
    @classmethod
    def _names(cls, value, info):
        for name in value:
            if not NAME_RE.match(name):
                raise PydanticCustomError(
                    "keyed", "names use letters, digits and _ only (\"-\" separates the two "
                    "materials of a pair), got {got}", {"key": name, "got": show(name)})
        return value

    @field_validator("parts", "seeds")
    @classmethod
    def _non_empty(cls, value, info):
        if not value:
            raise PydanticCustomError("empty", "expected at least one entry", {})
        return value


# ----------------------------------------------------------------------------------------- parsing

_TOML_POS = re.compile(r"\(at line (\d+), column (\d+)\)")


def parse_toml(path: Path, label: str) -> dict:
    """Read a TOML file; a syntax error becomes ``<file>: line L, column C: TOML syntax error: ...``."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise SceneError(f"{label}: scene file not found") from None
    except IsADirectoryError:
        raise SceneError(f"{label}: is a directory, expected a scene file (.toml)") from None
    except UnicodeDecodeError as exc:
        raise SceneError(f"{label}: not a UTF-8 text file ({exc.reason})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = _TOML_POS.search(msg)
        where = f" line {m.group(1)}, column {m.group(2)}:" if m else ""
        msg = _TOML_POS.sub("", msg).strip()
        raise SceneError(f"{label}:{where} TOML syntax error: {msg}") from None


def _split_key(key: str) -> list:
    """Dotted override key -> parts; quoted parts keep their dots; integers index lists."""
    parts, buf, quoted, i = [], "", False, 0
    while i < len(key):
        ch = key[i]
        if ch == '"':
            quoted = not quoted
        elif ch == "." and not quoted:
            parts.append(buf)
            buf = ""
        else:
            buf += ch
        i += 1
    parts.append(buf)
    if quoted or any(p == "" for p in parts):
        raise ValueError("malformed key")
    return [int(p) if p.isdigit() else p for p in parts]


#: tables of named entries an override may change but not create (their entries need more than
#: one key), and what an entry is called in messages
_NAMED_BY_OVERRIDE = {"parts": "part", "seeds": "seed kind"}


def apply_overrides(raw: dict, overrides: dict | None, label: str) -> tuple[dict, list[str]]:
    """Set dotted keys in a copy of the parsed scene, e.g. ``{"parts.wheel.motion.rpm": 40}``.

    Missing intermediate tables are created, except a new part or seed kind (its other keys
    would be missing: a typo of a name, refused with a suggestion; ``seeds.NAME.preset`` alone is
    a whole seed kind and may be new); list items are addressed by index
    (``"feeds.0.count"``). Returns the new dict and the key paths set (for error messages).
    """
    data = json.loads(json.dumps(raw))  # deep copy of plain TOML data
    paths = []
    for key, value in (overrides or {}).items():
        try:
            parts = _split_key(str(key))
        except ValueError:
            raise SceneError(f"{label}: override {show(key)}: expected a dotted key like "
                             f'"run.duration" or "parts.wheel.motion.rpm"') from None
        node = data
        for depth, part in enumerate(parts[:-1]):
            here = format_path(parts[:depth + 1])
            if isinstance(node, list):
                if not isinstance(part, int) or part >= len(node):
                    raise SceneError(f"{label}: override {show(key)}: "
                                     f"{format_path(parts[:depth])} has no item {part} "
                                     f"(the list has {len(node)})")
                node = node[part]
            elif isinstance(node, dict):
                name = part if isinstance(part, str) else str(part)
                preset_only = parts[0] == "seeds" and list(parts[2:]) == ["preset"]
                if depth == 1 and parts[0] in _NAMED_BY_OVERRIDE and name not in node \
                        and not preset_only:  # seeds.maize.preset = "maize" is a whole seed kind
                    # a part or seed kind needs more than one value: a new name is a typo
                    what = _NAMED_BY_OVERRIDE[parts[0]]
                    hint = suggest(name, node) or (f"; the scene's: {', '.join(sorted(node))}"
                                                   if node else "")
                    raise SceneError(f"{label}: override {show(key)}: no {what} {show(name)} in "
                                     f"the scene{hint}")
                node = node.setdefault(name, {})
            else:
                raise SceneError(f"{label}: override {show(key)}: {here} is a value, not a table")
        last = parts[-1]
        if isinstance(node, list):
            if not isinstance(last, int) or last >= len(node):
                raise SceneError(f"{label}: override {show(key)}: "
                                 f"{format_path(parts[:-1])} has no item {last} "
                                 f"(the list has {len(node)})")
            node[last] = value
        elif isinstance(node, dict):
            node[str(last)] = value
        else:
            raise SceneError(f"{label}: override {show(key)}: {format_path(parts[:-1])} is a value, "
                             "not a table")
        paths.append(format_path(parts))
    return data, paths


# ----------------------------------------------------------------------------------------- Scene

@dataclass(frozen=True)
class Scene:
    """A validated scene with its drawing loaded and every reference resolved.

    Attributes:
        path: the scene file (absolute).
        label: the file name as the user gave it (used in messages).
        spec: the validated `SceneSpec` (frozen pydantic model, after overrides).
        raw: the parsed TOML after overrides (plain dict).
        overrides: the overrides applied, as given.
        drawing_path: the drawing file (absolute).
        drawing: the `cadbridge.Drawing`.
        materials: name -> `modeler.materials.Material` (resolved, presets applied), every material
            used by a part or a seed.
        seeds: name -> `modeler.seeds.SeedKind` (resolved).
        pairs: (name_a, name_b) sorted -> `modeler.materials.Pair` for every pair that can touch
            (seed-seed and seed-wall), with kn still possibly "auto"/"elastic" (compile resolves it).
        part_layers: part -> the drawing's layer names (as written) it uses.
    """

    path: Path
    label: str
    spec: SceneSpec
    raw: dict
    overrides: dict
    drawing_path: Path
    drawing: Any
    materials: dict
    seeds: dict
    pairs: dict
    part_layers: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The validated scene as plain JSON-serialisable data (defaults filled in)."""
        return self.spec.model_dump(mode="json")


def load_scene(path, overrides: dict | None = None) -> Scene:
    """Parse, override, validate and resolve a scene file.

    Args:
        path: the scene TOML file.
        overrides: dotted keys to set before validation, e.g.
            ``{"parts.wheel.motion.rpm": 40, "run.duration": 0.1}`` (used by sweeps).

    Returns:
        A frozen `Scene`.

    Raises:
        SceneError: one line naming the file, the key path and what was expected.
    """
    from modeler.checks import check_drawing_refs, load_drawing
    from modeler.materials import resolve_materials, resolve_pairs
    from modeler.seeds import resolve_seeds

    label = str(path)
    path = Path(path)
    raw = parse_toml(path, label)
    if "sweep" in raw and "drawing" not in raw:
        raise SceneError(f"{label}: a sweep file ([sweep] and [[variants]]), not a scene: "
                         f"run it with `seedsim sweep {label}`")
    data, set_paths = apply_overrides(raw, overrides, label)
    try:
        spec = SceneSpec.model_validate(data)
    except ValidationError as exc:
        raise scene_error_from_pydantic(exc, label, set_paths) from None
    path = path.resolve()
    drawing_path, drawing = load_drawing(spec, path, label)
    part_layers = check_drawing_refs(spec, drawing, label, drawing_path)
    materials = resolve_materials(spec, label)
    seeds = resolve_seeds(spec, materials, label)
    pairs = resolve_pairs(spec, materials, seeds, label)
    return Scene(path=path, label=label, spec=spec, raw=data, overrides=dict(overrides or {}),
                 drawing_path=drawing_path, drawing=drawing, materials=materials, seeds=seeds,
                 pairs=pairs, part_layers=part_layers)
