"""Sweeps: many design variants of one scene, run in parallel, compared in one report.

A sweep file (TOML) names a base scene and its variants::

    [sweep]
    base = "inner_cell_soybean.toml"      # relative to the sweep file
    name = "rpm"                           # optional; the sweep directory's default name
    seeds = [1, 2, 3]                      # optional: every variant once per run.seed (replicates)
    set = { "run.duration" = 2.0 }         # optional: overrides every variant starts from

    [sweep.grid]                           # optional: the cartesian product of these values
    "parts.wheel.motion.rpm" = [20.0, 30.0, 40.0]

    [[variants]]                           # optional: explicit variants
    name = "small-wheel"
    set = { "run.duration" = 2.0 }         # dotted scene keys -> values
    drawing = { generator = "outer_cell_wheel", params = { wheel_diameter = 80.0 } }

The variants are the grid's points and the `[[variants]]`, one after the other (not their
product); `[sweep] set` applies to all of them, each variant's own values taking precedence.
`drawing.generator` names a generator of `samples.generate` (`make_<generator>`); the variant's
drawing is generated into `<sweep dir>/drawings/<variant>/` and replaces `[drawing] file`.

`seeds` runs every variant once per value of `run.seed` (the seed of the feeds' random positions,
sizes and orientations), as `<variant>.seed<k>`: one run of a few seconds counts 10-20 seeds, and
its indices move by a seed or two with any rounding-level change, so a comparison of designs
needs replicates. The comparison then gives each variant's mean and spread over its replicates
(``reports.compare``). A variant may not set `run.seed` itself when `seeds` is given.

Variants run on local processes (one Numba thread each) by default, or on a Dask cluster with
`scheduler="tcp://host:8786"` (the run directories must then be on a file system the workers share).
Before any variant runs, every variant's overrides (and its generated drawing) are checked
against the base scene and the variant's model is compiled (`check_variants`): a mistake there
(a key, a value, a time step above the stable limit, ...) is the sweep file's, a `SweepError`
naming the file and the variant, and nothing runs. A failed variant is reported and does not stop
the others. A variant whose run directory says `finished` is not rerun as long as its model is the
one the sweep would run now (the fingerprint that `run_scene(resume=...)` checks,
`pipeline.model_fingerprints`), one the engine stopped as `failed` is reported again without
running it (the engine is deterministic: the same model fails the same way), and an interrupted
one is resumed on the same condition; a run of
another model (the base scene, the variant's settings or its drawing changed since) is replaced by
a new run from the start, and its result says why. A kept run whose report settings changed
(`[report]`: forward speed, cells, standard, ...; not part of the model) gets them in its run.json
and its report written again, without running it again. Variants that differ only in `[report]`
settings (a grid over the forward speed, say) have one model: the first of them runs, and the
others get a copy of its finished run, reported with their own settings (`share_variant`). One
comparison report closes the sweep.
Ctrl-C, or SIGTERM to the sweep's process, stops it: no queued variant starts, the running ones
stop "interrupted", and sweep_results.json keeps what is known (the same command resumes them).
"""

from __future__ import annotations

import itertools
import json
import os
import re
import sys
import tomllib
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["SweepError", "Variant", "VariantResult", "SweepSummary", "load_sweep", "check_variants",
           "run_sweep", "run_variant", "share_variant", "replicate_group"]

_SWEEP_KEYS = {"base", "name", "grid", "workers", "seeds", "set"}
#: how long [s] a sweep waits for the Dask scheduler it is given to answer
SCHEDULER_TIMEOUT_S = 10
_VARIANT_KEYS = {"name", "set", "drawing"}


class SweepError(ValueError):
    """A mistake in a sweep file: the message names the file and the key."""


@dataclass(frozen=True)
class Variant:
    """One run of a sweep: its name (the run directory's), scene overrides, an optional drawing
    generator with its parameters, ``group``: the design variant a replicate belongs to (its
    name without ``.seed<k>``; None without ``seeds``), and ``where``: where the sweep file writes
    it, for messages (``variants[1] (name)``, ``sweep.grid (rpm=20.0)``)."""

    name: str
    overrides: dict = field(default_factory=dict)
    generator: str | None = None
    generator_params: dict = field(default_factory=dict)
    group: str | None = None
    where: str = ""


@dataclass
class VariantResult:
    name: str
    status: str
    message: str = ""
    run_dir: str = ""
    wall_s: float = 0.0


@dataclass
class SweepSummary:
    sweep_dir: Path
    variants: list
    comparison: Path | None = None


def _slug(text: str) -> str:
    """A variant's name as a directory name: other characters become "_", and no leading "." (a
    hidden folder, or "..")."""
    return re.sub(r"[^A-Za-z0-9_.=-]+", "_", text).strip("_").lstrip(".").strip("_") or "variant"


def load_sweep(path) -> tuple[Path, str, list[Variant], int | None, dict]:
    """Read and check a sweep file: (base scene path, sweep name, variants, workers, the overrides
    of `[sweep] set` that every variant starts from)."""
    path = Path(path)
    if not path.exists():
        raise SweepError(f"{path}: sweep file not found")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8-sig"))
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"{path}: not valid TOML: {exc}") from None
    unknown = set(data) - {"sweep", "variants"}
    if "sweep" not in data and "drawing" in data:
        raise SweepError(f"{path}: a scene file, not a sweep ([sweep] and [[variants]]): "
                         f"run it with `seedsim run {path}`")
    if unknown:
        raise SweepError(f"{path}: {sorted(unknown)[0]}: unknown key; expected [sweep] and [[variants]]")
    sw = data.get("sweep")
    if not isinstance(sw, dict):
        raise SweepError(f"{path}: sweep: missing table [sweep] with base = \"scene.toml\"")
    for key in sw:
        if key not in _SWEEP_KEYS:
            raise SweepError(f"{path}: sweep.{key}: unknown key; expected one of {sorted(_SWEEP_KEYS)}")
    if not isinstance(sw.get("base"), str):
        raise SweepError(f"{path}: sweep.base: expected the base scene file name (a string)")
    base = (path.parent / sw["base"]).resolve()
    if not base.exists():
        raise SweepError(f"{path}: sweep.base: scene file {base} not found")
    name = str(sw.get("name") or path.stem.replace(".sweep", ""))
    workers = sw.get("workers")
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise SweepError(f"{path}: sweep.workers: expected a positive integer, got {workers!r}")

    common = sw.get("set", {})
    if not isinstance(common, dict):
        raise SweepError(f"{path}: sweep.set: expected a table of \"dotted.key\" = value for every "
                         f"variant")
    variants: list[Variant] = []
    grid = sw.get("grid") or {}
    if not isinstance(grid, dict):
        raise SweepError(f"{path}: sweep.grid: expected a table of key = [values]")
    if grid:
        keys = list(grid)
        for k in keys:
            if not isinstance(grid[k], list) or not grid[k]:
                raise SweepError(f"{path}: sweep.grid.{k}: expected a non-empty list of values")
        for combo in itertools.product(*(grid[k] for k in keys)):
            ov = dict(zip(keys, combo))
            label = ",".join(f"{k.split('.')[-1]}={v}" for k, v in ov.items())
            variants.append(Variant(name=_slug(label), overrides={**common, **ov},
                                    where=f"sweep.grid ({label})"))
    for idx, v in enumerate(data.get("variants", [])):
        where = f"{path}: variants[{idx}]"
        if not isinstance(v, dict):
            raise SweepError(f"{where}: expected a table")
        for key in v:
            if key not in _VARIANT_KEYS:
                raise SweepError(f"{where}.{key}: unknown key; expected one of {sorted(_VARIANT_KEYS)}")
        vname = v.get("name")
        if not isinstance(vname, str) or not vname:
            raise SweepError(f"{where}.name: expected a non-empty string")
        ov = v.get("set", {})
        if not isinstance(ov, dict):
            raise SweepError(f"{where}.set: expected a table of \"dotted.key\" = value")
        gen, params = None, {}
        if "drawing" in v:
            d = v["drawing"]
            if not isinstance(d, dict) or not isinstance(d.get("generator"), str):
                raise SweepError(f"{where}.drawing: expected {{ generator = \"name\", params = {{...}} }}")
            gen, params = d["generator"], dict(d.get("params", {}))
            _generator(gen, where)  # fail early on an unknown generator
        variants.append(Variant(name=_slug(vname), overrides={**common, **ov}, generator=gen,
                                generator_params=params, where=f"variants[{idx}] ({vname})"))
    if not variants:
        raise SweepError(f"{path}: no variants: give [sweep.grid] or [[variants]]")
    if "seeds" in sw:
        if "run.seed" in common:
            raise SweepError(f"{path}: sweep.set sets run.seed, which sweep.seeds sets for every "
                             "variant; remove one of them")
        variants = _replicates(path, sw["seeds"], variants)
    names = [v.name for v in variants]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise SweepError(f"{path}: variants: duplicate name {sorted(dup)[0]!r}")
    return base, name, variants, workers, dict(common)


def replicate_group(run_name: str) -> str:
    """The variant a replicate's run directory name belongs to: ``<variant>.seed<k>`` -> variant;
    any other name is its own group (``seedsim compare --replicates``)."""
    return re.sub(r"\.seed\d+$", "", run_name) or run_name


def _replicates(path: Path, seeds, variants: list[Variant]) -> list[Variant]:
    """Each variant once per run.seed of ``seeds`` (``<name>.seed<k>``, group = the name)."""
    if (not isinstance(seeds, list) or not seeds
            or not all(isinstance(k, int) and not isinstance(k, bool) and k >= 0 for k in seeds)):
        raise SweepError(f"{path}: sweep.seeds: expected a non-empty list of run seeds "
                         f"(integers >= 0), got {seeds!r}")
    if len(set(seeds)) != len(seeds):
        raise SweepError(f"{path}: sweep.seeds: {seeds!r} repeats a seed; replicates need distinct seeds")
    out = []
    for v in variants:
        if "run.seed" in v.overrides:
            raise SweepError(f"{path}: variant {v.name!r} sets run.seed, which sweep.seeds sets for "
                             "every variant; remove one of them")
        for k in seeds:
            out.append(Variant(name=f"{v.name}.seed{k}", overrides={**v.overrides, "run.seed": k},
                               generator=v.generator, generator_params=v.generator_params,
                               group=v.name, where=v.where))
    return out


def _generator(name: str, where: str = "drawing.generator"):
    import samples.generate as gen

    fn = getattr(gen, f"make_{name}", None)
    if fn is None:
        known = sorted(n[5:] for n in dir(gen) if n.startswith("make_"))
        raise SweepError(f"{where}.drawing.generator: unknown generator {name!r}; known: {known}")
    return fn


def _generate_drawing(variant: Variant, gen_dir: Path) -> Path:
    """Write the variant's generated drawing into ``gen_dir``; the path of the DXF file."""
    gen_dir.mkdir(parents=True, exist_ok=True)
    dxf = gen_dir / f"{variant.generator}.dxf"
    _generator(variant.generator)(dxf, **variant.generator_params)
    return dxf


def _set_where(variant: Variant) -> str:
    """Where the sweep file gives a variant's overrides: ``variants[1] (name).set``, or the grid."""
    return f"{variant.where}.set" if variant.where.startswith("variants[") else variant.where


def check_variants(sweep_file, base: Path, variants: list[Variant], common=None) -> None:
    """Check every variant against the base scene before any of them runs: the generator's
    parameters (the drawing is generated into a temporary folder) and the overrides, validated with
    the scene as `modeler.load_scene` does (schema, references, layers of the drawing), then
    compiled as a run compiles it (`modeler.compile.compile_scene`: a time step above the stable
    limit, a feed region too small for its seeds, a speed in the wrong unit; 0.2-1 s a variant),
    so that what only the engine can find (a jam, say) is all that fails a variant once it runs. A
    mistake raises `SweepError`, one line naming the sweep file and the variant (and the run.seed
    of a replicate: how many seeds a feed region takes depends on the sizes drawn)."""
    import inspect
    import tempfile

    from cadbridge import CadError
    from modeler import SceneError, load_scene
    from modeler.compile import compile_scene
    from modeler.validate import suggest
    from reports import ReportError
    from reports.standards import get_standard

    label = str(base)
    if common:  # `[sweep] set` first: its mistake is the sweep's, not the first variant's
        try:
            load_scene(label, overrides=common)
        except (SceneError, CadError) as exc:
            msg = " ".join(str(exc).split())
            rest = msg[len(label) + 2:] if msg.startswith(f"{label}: ") else msg
            rest = rest.removeprefix("override ").replace(" (override)", "", 1)
            raise SweepError(f"{sweep_file}: sweep.set: {rest}") from None
    seen = set()
    compiled = set()  # the groups of replicates one of which compiled
    with tempfile.TemporaryDirectory(prefix="seedsim-sweep-check-") as tmp:
        for k, v in enumerate(variants):
            key = json.dumps([v.overrides, v.generator, v.generator_params], sort_keys=True,
                             default=str)
            if key in seen:
                continue
            seen.add(key)
            where = f"{sweep_file}: {v.where or v.name}"
            overrides = dict(v.overrides)
            if v.generator:
                fn = _generator(v.generator, where)
                params = list(inspect.signature(fn).parameters.values())[1:]  # after the path
                known = [q.name for q in params
                         if q.kind in (q.KEYWORD_ONLY, q.POSITIONAL_OR_KEYWORD)]
                takes_any = any(q.kind == q.VAR_KEYWORD for q in params)
                for n in v.generator_params:
                    if n not in known and not takes_any:
                        hint = suggest(n, known).removeprefix("; ") or f"expected one of {known}"
                        raise SweepError(f"{where}.drawing.params.{n}: unknown parameter of "
                                         f"generator {v.generator!r}; {hint}")
                try:
                    dxf = _generate_drawing(v, Path(tmp) / str(k))
                except Exception as exc:  # noqa: BLE001 - the generator refused these params
                    msg = " ".join(f"{type(exc).__name__}: {exc}".split())
                    raise SweepError(f"{where}.drawing.params: generator {v.generator!r} failed: "
                                     f"{msg}") from None
                overrides["drawing.file"] = str(dxf)
            try:
                scene = load_scene(label, overrides=overrides)
                if scene.spec.report.standard is not None:  # the reports' table, not the modeler's
                    try:
                        get_standard(scene.spec.report.standard)
                    except ReportError as exc:
                        raise SweepError(f"{where}: {exc}") from None
            except (SceneError, CadError) as exc:
                msg = " ".join(str(exc).split())
                rest = msg[len(label) + 2:] if msg.startswith(f"{label}: ") else None
                if rest is not None and rest.startswith("override "):  # a key that cannot be set
                    raise SweepError(f"{sweep_file}: {_set_where(v)}: {rest[len('override '):]}") \
                        from None
                if rest is not None and " (override)" in rest:  # a value the variant sets
                    raise SweepError(f"{sweep_file}: {_set_where(v)}: "
                                     f"{rest.replace(' (override)', '', 1)}") from None
                # the scene (or its drawing) with these overrides: the message names the file
                raise SweepError(f"{where}: {msg}") from None
            try:  # the model this variant would run: what the engine refuses, before anything runs
                compile_scene(scene)
            except (SceneError, CadError) as exc:
                msg = " ".join(str(exc).split())
                if msg.startswith(f"{label}: "):
                    msg = f"{msg[len(label) + 2:]} (base scene {Path(label).name})"
                if v.group is not None and v.group in compiled:  # the sizes drawn set the room
                    where += (f" with run.seed = {v.overrides.get('run.seed')} (its other seeds "
                              f"compile)")
                raise SweepError(f"{where}: {msg}") from None
            if v.group is not None:
                compiled.add(v.group)


def _show(value) -> str:
    """A scene value in a one-line message, as the scene file writes it (long ones shortened)."""
    from modeler.validate import show

    text = show(value) if value is not None else "(none)"
    return text if len(text) <= 40 else text[:37] + "..."


def _first_difference(old, new, path: str = "") -> str | None:
    """The first dotted key where two scene dicts (run.json ``scene``) differ, as
    ``key: old -> new``; None when they are equal."""
    if isinstance(old, dict) and isinstance(new, dict):
        for k in [*new, *(k for k in old if k not in new)]:
            d = _first_difference(old.get(k), new.get(k), f"{path}.{k}" if path else str(k))
            if d:
                return d
        return None
    if isinstance(old, list) and isinstance(new, list) and len(old) == len(new):
        for i, (x, y) in enumerate(zip(old, new)):
            d = _first_difference(x, y, f"{path}.{i}" if path else str(i))
            if d:
                return d
        return None
    if old == new:
        return None
    return f"{path}: {_show(old)} -> {_show(new)}"


def _model_changed(base: str, overrides: dict, meta: dict, since: str) -> tuple[str | None, dict]:
    """Why the model of a run directory (its run.json ``meta``) is not the one ``base`` with
    ``overrides`` compiles to now (None when it is), and the compile's info (its report settings:
    `pipeline.report_settings`). The test is the pipeline's own for
    ``run_scene(resume=...)``: the run's ``model_sha256`` among `pipeline.model_fingerprints` of the
    model compiled now (`pipeline._compile`, as `run_scene` compiles). The reason names the first
    scene key that differs: one the scene file or the variant sets, else one the modeler derived
    (``resolved``: from the drawing, the presets)."""
    from seedsim import pipeline

    _, model, info = pipeline._compile(Path(base), overrides)
    if meta.get("model_sha256") in pipeline.model_fingerprints(model):
        return None, info
    old = meta.get("scene") or {}
    now = json.loads(json.dumps(info["scene_dict"], default=str))
    given = _first_difference({k: v for k, v in old.items() if k != "resolved"},
                              {k: v for k, v in now.items() if k != "resolved"})
    if given is not None:
        was, set_now = meta.get("overrides") or {}, json.loads(json.dumps(overrides, default=str))
        key = given.split(": ", 1)[0]
        mine = any(key == k or key.startswith(f"{k}.") for k in {*was, *set_now}
                   if was.get(k) != set_now.get(k))
        who = "the variant's settings" if mine else "the scene"
        return f"{who} changed since it {since} ({given})", info
    derived = _first_difference(old, now)
    return (f"the drawing or the model built from the scene changed since it {since}"
            + (f" ({derived})" if derived else "")), info


def _rereport(run_path: Path, meta: dict, info: dict, report: bool) -> str | None:
    """A finished run kept by the sweep whose report settings (`pipeline.report_settings`: forward
    speed, cells, standard, ...) are no longer the scene's: run.json gets the new ones (the
    comparison reads them there) and, with ``report``, its report is written again; no simulation.
    Returns what changed, or None when nothing did."""
    from reports.run_io import write_json_atomic
    from seedsim import pipeline

    now = pipeline.report_settings(info)
    diff = _first_difference(meta.get("report") or {}, now, "report")
    if diff is None:
        return None
    meta["report"] = now
    if isinstance(meta.get("scene"), dict) and "report" in (info.get("scene_dict") or {}):
        meta["scene"]["report"] = info["scene_dict"]["report"]  # the page shows the scene too
    write_json_atomic(run_path / "run.json", meta)
    pipeline._drop_report_files(run_path)  # they were made under the old settings
    if report:
        pipeline.build_report(run_path)
    return diff


#: a local worker process of `run_sweep` (``pool``), and whether a variant of it was interrupted
#: (``stopped``: Ctrl-C; the variants still queued for it then do not start)
_LOCAL_WORKER = {"pool": False, "stopped": False}


def _worker_stopped() -> bool:
    """True once this local worker got a Ctrl-C (`_init_worker`)."""
    return _LOCAL_WORKER["stopped"]


def _variant_overrides(variant: Variant, run_path: Path) -> dict:
    """The variant's scene overrides, with ``drawing.file`` set to its generated drawing (written
    now) if it has a generator."""
    overrides = dict(variant.overrides)
    if variant.generator:
        # beside the runs, not as <run>.drawing: a glob over the runs (`*.seed*`) must not catch
        # the drawings
        dxf = _generate_drawing(variant, run_path.parent / "drawings" / run_path.name)
        overrides["drawing.file"] = str(dxf.resolve())
    return overrides


def _model_key(variant: Variant) -> str:
    """Variants with one key compile to one model: they differ at most in `[report]` settings,
    which are not in the model (`pipeline.report_settings`)."""
    kept = {k: x for k, x in variant.overrides.items() if k != "report" and not k.startswith("report.")}
    return json.dumps([kept, variant.generator, variant.generator_params], sort_keys=True, default=str)


def share_variant(base: str, variant: Variant, run_dir: str, leader: str, leader_dir: str,
                  max_steps=None, report=True) -> VariantResult:
    """A variant with the model of `leader` (`_model_key`), whose run in `leader_dir` finished: its
    own finished run of that model is kept as `_run_variant` keeps one; otherwise the leader's run
    directory is copied to `run_dir` (replacing what is there: an older run of this variant) and
    reported with this variant's `[report]` settings (`_rereport`), with no simulation. Never
    raises: a failure is a result."""
    import shutil
    import time

    from reports.run_io import stopped_early, write_json_atomic

    t0 = time.perf_counter()
    run_path = Path(run_dir)
    if _LOCAL_WORKER["stopped"]:
        return VariantResult(variant.name, "not run", "the sweep was interrupted before it started",
                             run_dir, 0.0)
    try:
        overrides = _variant_overrides(variant, run_path)
        meta = json.loads((run_path / "run.json").read_text()) if (run_path / "run.json").is_file() else {}
        own = meta.get("status") == "finished" and not stopped_early(meta)
        if own:
            own = _model_changed(base, overrides, meta, "ran")[0] is None
        if not own:
            if run_path.exists():
                shutil.rmtree(run_path)
            shutil.copytree(leader_dir, run_path)
            meta = json.loads((run_path / "run.json").read_text())
            meta["overrides"] = overrides  # as its own run would record them; the report's
            meta["copied_from"] = leader     # scene is set by _rereport
            write_json_atomic(run_path / "run.json", meta)
    except Exception as exc:  # noqa: BLE001 - a failed variant must not stop the sweep
        return VariantResult(variant.name, "failed", f"copying the run of {leader!r}: "
                             f"{type(exc).__name__}: {exc}", run_dir, time.perf_counter() - t0)
    result = _run_variant(base, variant, run_dir, max_steps, report)
    if not own and result.status == "finished":
        rest = result.message.removeprefix("already finished; not rerun").lstrip("; ")
        result.message = "; ".join(m for m in (
            f"the run of {leader!r} copied, not simulated again (the same model: the variants "
            f"differ only in [report] settings)", rest) if m)
        result.wall_s = time.perf_counter() - t0
    return result


def run_variant(base: str, variant: Variant, run_dir: str, max_steps=None, report=True) -> VariantResult:
    """`_run_variant` in a sweep's worker: once one of its variants was interrupted (Ctrl-C), the
    variants still queued for a local worker come back "not run" without starting."""
    if _LOCAL_WORKER["stopped"]:
        return VariantResult(variant.name, "not run", "the sweep was interrupted before it started",
                             run_dir, 0.0)
    result = _run_variant(base, variant, run_dir, max_steps, report)
    if _LOCAL_WORKER["pool"] and result.status == "interrupted":
        _LOCAL_WORKER["stopped"] = True
    return result


def _run_variant(base: str, variant: Variant, run_dir: str, max_steps=None, report=True) -> VariantResult:
    """Run one variant in this process. Never raises: a failure is a result.

    A run directory that says ``finished`` is kept (not rerun), one the engine stopped as
    ``failed`` is reported again (the same model fails the same way) and an ``interrupted`` one
    with a checkpoint is resumed, all only while their model is the one this variant compiles to
    now (`_model_changed`); otherwise, and for any other status, the variant runs from the start
    into a fresh run directory."""
    import time

    t0 = time.perf_counter()
    run_path = Path(run_dir)
    try:
        from reports.run_io import stopped_early
        from seedsim import pipeline

        overrides = _variant_overrides(variant, run_path)
        why = ""
        status_file = run_path / "run.json"
        if status_file.exists():
            meta = json.loads(status_file.read_text())
            status = meta.get("status")
            # a run cut short by an earlier --max-steps is not the result this call asks for
            early = stopped_early(meta)
            if status == "finished" and early and (max_steps is None
                                                   or int(meta.get("steps") or 0) < max_steps):
                why = (f"it stopped at t = {float(meta.get('t_end') or 0.0):.6g} s (an earlier "
                       f"--max-steps); rerun")
            elif status == "finished":
                changed, info = _model_changed(base, overrides, meta, "ran")
                if changed is None:
                    told = _rereport(run_path, meta, info, report)
                    note = ("already finished; not rerun" if told is None else
                            f"already finished; not rerun; report settings changed ({told}), "
                            f"{'report written again' if report else 'run.json updated'}")
                    if told is None and report and not (run_path / "report.html").exists():
                        pipeline.build_report(run_path)  # kept by an earlier --no-report sweep
                        note += "; report written"
                    return VariantResult(variant.name, "finished", note, str(run_path),
                                         time.perf_counter() - t0 if told else 0.0)
                why = f"{changed}; rerun"
            elif status == "failed" and meta.get("failed_in") == "engine":
                changed, _ = _model_changed(base, overrides, meta, "ran")
                if changed is None:  # deterministic: the same model fails the same way again
                    return VariantResult(variant.name, "failed", f"failed earlier with this same "
                                         f"model; not rerun: {meta.get('message')} (change the "
                                         f"variant, or delete {run_path.name} to run it again)",
                                         str(run_path), 0.0)
                why = f"{changed}; rerun"
            elif status == "interrupted" and (run_path / "checkpoint.npz").exists():
                changed, _ = _model_changed(base, overrides, meta, "started")
                if changed is None:
                    out = pipeline.run_scene(None, resume=run_path, max_steps=max_steps,
                                             report=report, quiet=True, stop=_worker_stopped)
                    return VariantResult(variant.name, out.status, out.message or "resumed",
                                         str(run_path), time.perf_counter() - t0)
                why = f"{changed}; rerun from the start"
        out = pipeline.run_scene(base, out=run_path, overrides=overrides, max_steps=max_steps,
                                 report=report, quiet=True, overwrite=True, stop=_worker_stopped)
        message = "; ".join(m for m in (why, out.message) if m)
        return VariantResult(variant.name, out.status, message, str(run_path),
                             time.perf_counter() - t0)
    except Exception as exc:  # noqa: BLE001 - a failed variant must not stop the sweep
        from cadbridge import CadError
        from modeler import SceneError
        from seedsim.pipeline import PipelineError

        # the input's own errors speak for themselves; anything else says what it is
        told = isinstance(exc, (CadError, SceneError, PipelineError))
        msg = " ".join((str(exc) if told else f"{type(exc).__name__}: {exc}").split())
        return VariantResult(variant.name, "failed", msg, str(run_path), time.perf_counter() - t0)


def _init_worker() -> None:
    # One Numba thread per worker process: the sweep's parallelism is across variants.
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    os.environ.setdefault("MPLBACKEND", "Agg")
    # Ctrl-C reaches the workers too: a simulating variant stops as "interrupted" (run_scene's own
    # handler); one still compiling or loading stops at its first chunk (the flag below, which
    # run_scene polls), and no variant starts after it
    import signal

    def _stop(signum, frame):  # noqa: ARG001 - signal signature
        _LOCAL_WORKER["stopped"] = True

    signal.signal(signal.SIGINT, _stop)
    _LOCAL_WORKER["pool"] = True


def _sigint_raises():
    """Make Ctrl-C raise KeyboardInterrupt in this (main) process, whatever it inherited: a shell
    starts background jobs with SIGINT ignored, and Python then installs no handler, so the sweep
    ran on to the end while its workers (which set their own handler) stopped. Returns the old
    handler for `_restore_sigint` (None off the main thread, where nothing is changed)."""
    import signal

    try:
        return signal.signal(signal.SIGINT, signal.default_int_handler)
    except ValueError:  # not the main thread
        return None


def _signal_workers(pool) -> None:
    """A SIGINT to each of the pool's worker processes: the Ctrl-C they act on."""
    import signal

    for pid in list(getattr(pool, "_processes", None) or ()):
        try:
            os.kill(pid, signal.SIGINT)
        except OSError:  # already gone
            pass


def _sigterm_stops() -> object:
    """SIGTERM (``kill``, a batch system's time limit) to this main process stops the sweep as
    Ctrl-C does (KeyboardInterrupt here; that path tells the workers). It used to kill only this
    process: its workers ran on, orphaned, and no sweep_results.json was written. Returns the old
    handler (None off the main thread)."""
    import signal

    def _term(signum, frame):  # noqa: ARG001 - signal signature
        raise KeyboardInterrupt

    try:
        return signal.signal(signal.SIGTERM, _term)
    except ValueError:  # not the main thread
        return None


def _restore_sigint(old, old_term=None) -> None:
    import signal

    if old is not None:
        signal.signal(signal.SIGINT, old)
    if old_term is not None:
        signal.signal(signal.SIGTERM, old_term)


def _write_results(sweep_dir: Path, variants, results: list) -> None:
    """sweep_results.json: the variants' results in the sweep file's order (sorted in place)."""
    order = {v.name: i for i, v in enumerate(variants)}
    results.sort(key=lambda r: order[r.name])
    (sweep_dir / "sweep_results.json").write_text(json.dumps([r.__dict__ for r in results], indent=2))


def _connect(scheduler: str):
    """A Dask client of the scheduler at `scheduler`, or SweepError in one line after
    ``SCHEDULER_TIMEOUT_S`` when there is none."""
    from dask.distributed import Client

    try:
        return Client(scheduler, timeout=SCHEDULER_TIMEOUT_S)
    except (OSError, ValueError, TypeError) as exc:  # no scheduler there, or not an address
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise SweepError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler "
                         f"({msg}); expected the address it prints, e.g. "
                         f"tcp://host:8786") from None


def _stale_runs(sweep_dir: Path, variants) -> list[str]:
    """The run directories in a sweep directory that no variant of the sweep file names now (an
    earlier version of the file ran them), sorted."""
    if not sweep_dir.is_dir():
        return []
    names = {v.name for v in variants}
    return sorted(d.name for d in sweep_dir.iterdir()
                  if d.is_dir() and d.name not in names and (d / "run.json").is_file())


def _check_sweep_dir(sweep_dir: Path, sweep_file) -> None:
    """A sweep writes into a new or empty folder, or into its own earlier sweep directory (whose
    finished runs it keeps); never into a run directory, a folder of other files, or another sweep
    file's directory (its runs would be mixed with these and its comparison replaced)."""
    if sweep_dir.exists() and not sweep_dir.is_dir():
        raise SweepError(f"{sweep_dir}: -o is a file, not a directory")
    if not sweep_dir.is_dir() or not any(sweep_dir.iterdir()):
        return
    if (sweep_dir / "run.json").exists():
        raise SweepError(f"{sweep_dir}: a run directory, not a sweep's; choose another -o")
    record = sweep_dir / "sweep.json"
    if not record.is_file():
        raise SweepError(f"{sweep_dir}: a folder of other files (no sweep.json); a sweep writes into "
                         f"a new or empty folder or its own earlier one: choose another -o")
    try:
        earlier = json.loads(record.read_text()).get("sweep_file")
    except (OSError, ValueError, AttributeError):
        earlier = None
    mine = str(Path(sweep_file).resolve())
    if earlier is not None and earlier != mine:
        raise SweepError(f"{sweep_dir}: holds the sweep of {earlier}, not of {sweep_file}; its runs "
                         f"and comparison would be mixed with these: choose another -o")


def run_sweep(sweep_file, *, out=None, workers=None, scheduler=None, max_steps=None, report=True,
              quiet=False) -> SweepSummary:
    """Run every variant of a sweep file and write the comparison report.

    ``workers``: local processes (a whole number >= 1; default the file's ``workers``, else the
    cores). The sweep file and every variant are checked (`load_sweep`, `check_variants`) before
    anything is written or run."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise SweepError(f"--workers/-j: expected a whole number >= 1, got {workers!r}")
    base, name, variants, file_workers, common = load_sweep(sweep_file)
    check_variants(sweep_file, base, variants, common)
    sweep_dir = Path(out) if out else Path("runs") / name
    _check_sweep_dir(sweep_dir, sweep_file)
    client = _connect(scheduler) if scheduler else None  # before anything is written
    try:
        sweep_dir.mkdir(parents=True, exist_ok=True)
        (sweep_dir / "sweep.json").write_text(json.dumps({
            "sweep_file": str(Path(sweep_file).resolve()), "base": str(base),
            "variants": [v.__dict__ for v in variants]}, indent=2, default=str))
    except BaseException:
        if client is not None:
            client.close()
        raise
    jobs = [(v, str((sweep_dir / v.name).resolve())) for v in variants]
    results: list[VariantResult] = []
    stale = _stale_runs(sweep_dir, variants)
    if stale and not quiet:
        shown = ", ".join(stale[:4]) + (f" and {len(stale) - 4} more" if len(stale) > 4 else "")
        print(f"seedsim: warning: {sweep_dir} holds {len(stale)} run{'s' if len(stale) > 1 else ''} "
              f"of variants no longer in {sweep_file} ({shown}): left as they are and not in the "
              f"comparison; a glob such as {sweep_dir}/*.seed* still finds them", file=sys.stderr,
              flush=True)
    # variants of one model (they differ only in [report]): the first runs, the others follow it
    leaders, followers = {}, {}
    for v, d in jobs:
        lead = leaders.setdefault(_model_key(v), v)
        if lead is not v:
            followers.setdefault(lead.name, []).append((v, d))
    first = [(v, d) for v, d in jobs if leaders[_model_key(v)] is v]

    def note(r: VariantResult) -> None:
        results.append(r)
        if not quiet:
            print(f"[{len(results)}/{len(jobs)}] {r.name}: {r.status} {r.message}", flush=True)

    def follow(r: VariantResult) -> list:
        """The jobs (fn, variant, run dir, args) of the followers of a leader's result `r`; the
        followers of a leader that did not finish are noted as not run."""
        out = []
        for v, d in followers.get(r.name, ()):
            if r.status == "finished":
                out.append((share_variant, v, d, (r.name, r.run_dir)))
            else:
                note(VariantResult(v.name, "failed" if r.status == "failed" else "not run",
                                   f"not run: the same model as {r.name!r} (they differ only in "
                                   f"[report] settings), which {r.status}: {r.message}", d, 0.0))
        return out

    if client is not None:
        from dask.distributed import as_completed as dask_completed

        with client:
            def submit(fn, v, d, extra=()):
                return client.submit(fn, str(base), v, d, *extra, max_steps, report, pure=False,
                                     key=f"seedsim-{name}-{v.name}")

            pending = dask_completed([submit(run_variant, v, d) for v, d in first])
            for fut in pending:
                r = fut.result()
                note(r)
                for fn, v, d, extra in follow(r):
                    pending.add(submit(fn, v, d, extra))
    else:
        n = workers or file_workers or os.cpu_count() or 1
        n = max(1, min(n, len(jobs)))
        import multiprocessing as mp

        pool = ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("spawn"),
                                   initializer=_init_worker)
        submitted = []  # (variant, run dir, future)
        old_sigint = _sigint_raises()
        old_sigterm = _sigterm_stops()

        def submit(fn, v, d, extra=()):
            fut = pool.submit(fn, str(base), v, d, *extra, max_steps, report)
            submitted.append((v, d, fut))
            return fut

        try:
            pending = {submit(run_variant, v, d) for v, d in first}
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    r = fut.result()
                    note(r)
                    pending |= {submit(fn, v, d, extra) for fn, v, d, extra in follow(r)}
        except KeyboardInterrupt:
            # Ctrl-C: no queued variant starts; the running ones stop as "interrupted" or finish,
            # and what is known is kept. The workers are told here: a terminal's Ctrl-C reaches
            # them too, but a SIGINT or SIGTERM sent to this process alone does not (a repeat
            # within STOP_REPEAT_S is one request to them)
            _signal_workers(pool)
            if not quiet:
                print("\nseedsim: stopping the sweep: no queued variant starts, the running ones stop at "
                      "their next chunk of steps (after compiling, on a first run); Ctrl-C again stops "
                      "at once", file=sys.stderr, flush=True)
            try:
                pool.shutdown(wait=True, cancel_futures=True)
            except KeyboardInterrupt:  # a second Ctrl-C: the workers stop at once, as asked
                _signal_workers(pool)
                pool.shutdown(wait=False, cancel_futures=True)
            done = {r.name for r in results}
            for v, d, fut in submitted:
                if v.name in done or not fut.done() or fut.cancelled():
                    continue
                if fut.exception() is None:
                    note(fut.result())
                else:  # the worker itself died (a Ctrl-C before it was ready): say so
                    exc = fut.exception()
                    note(VariantResult(v.name, "failed", f"{type(exc).__name__}: {exc}", d, 0.0))
            _write_results(sweep_dir, variants, results)
            if not quiet:
                print(f"sweep interrupted: {len(results)} of {len(jobs)} variants reported; run the same "
                      f"command again to resume the interrupted ones and run the rest", file=sys.stderr,
                      flush=True)
            raise
        finally:
            _restore_sigint(old_sigint, old_sigterm)
        pool.shutdown(wait=True)
    _write_results(sweep_dir, variants, results)
    comparison = None
    finished = [r for r in results if r.status == "finished"]
    if finished:
        from reports.compare import write_comparison

        group = {v.name: v.group for v in variants}
        groups = [group[r.name] for r in finished] if any(group.values()) else None
        comparison = Path(write_comparison([Path(r.run_dir) for r in finished], sweep_dir / "comparison",
                                           labels=[r.name for r in finished], groups=groups))
    return SweepSummary(sweep_dir=sweep_dir, variants=results, comparison=comparison)
