"""Sweeps: many design variants of one scene, run in parallel, compared in one report.

A sweep file (TOML) names a base scene and its variants::

    [sweep]
    base = "inner_cell_soybean.toml"      # relative to the sweep file
    name = "rpm"                           # optional; the sweep directory's default name
    seeds = [1, 2, 3]                      # optional: every variant once per run.seed (replicates)

    [sweep.grid]                           # optional: the cartesian product of these values
    "parts.wheel.motion.rpm" = [20.0, 30.0, 40.0]

    [[variants]]                           # optional: explicit variants
    name = "small-wheel"
    set = { "run.duration" = 2.0 }         # dotted scene keys -> values
    drawing = { generator = "outer_cell_wheel", params = { wheel_diameter = 80.0 } }

`drawing.generator` names a generator of `samples.generate` (`make_<generator>`); the variant's
drawing is generated into `<sweep dir>/drawings/<variant>/` and replaces `[drawing] file`.

`seeds` runs every variant once per value of `run.seed` (the seed of the feeds' random positions,
sizes and orientations), as `<variant>.seed<k>`: one run of a few seconds counts 10-20 seeds, and
its indices move by a seed or two with any rounding-level change, so a comparison of designs
needs replicates. The comparison then gives each variant's mean and spread over its replicates
(``reports.compare``). A variant may not set `run.seed` itself when `seeds` is given.

Variants run on local processes (one Numba thread each) by default, or on a Dask cluster with
`scheduler="tcp://host:8786"` (the run directories must then be on a file system the workers share).
A failed variant is reported and does not stop the others; a variant whose run directory says
`finished` is not rerun, and an interrupted one is resumed. One comparison report closes the sweep.
"""

from __future__ import annotations

import itertools
import json
import os
import re
import tomllib
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["SweepError", "Variant", "VariantResult", "SweepSummary", "load_sweep", "run_sweep",
           "run_variant", "replicate_group"]

_SWEEP_KEYS = {"base", "name", "grid", "workers", "seeds"}
_VARIANT_KEYS = {"name", "set", "drawing"}


class SweepError(ValueError):
    """A mistake in a sweep file: the message names the file and the key."""


@dataclass(frozen=True)
class Variant:
    """One run of a sweep: its name (the run directory's), scene overrides, an optional drawing
    generator with its parameters, and ``group``: the design variant a replicate belongs to (its
    name without ``.seed<k>``; None without ``seeds``)."""

    name: str
    overrides: dict = field(default_factory=dict)
    generator: str | None = None
    generator_params: dict = field(default_factory=dict)
    group: str | None = None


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
    return re.sub(r"[^A-Za-z0-9_.=-]+", "_", text).strip("_") or "variant"


def load_sweep(path) -> tuple[Path, str, list[Variant], int | None]:
    """Read and check a sweep file: (base scene path, sweep name, variants, workers)."""
    path = Path(path)
    if not path.exists():
        raise SweepError(f"{path}: sweep file not found")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"{path}: not valid TOML: {exc}") from None
    unknown = set(data) - {"sweep", "variants"}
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
            variants.append(Variant(name=_slug(label), overrides=ov))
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
        variants.append(Variant(name=_slug(vname), overrides=dict(ov), generator=gen,
                                generator_params=params))
    if not variants:
        raise SweepError(f"{path}: no variants: give [sweep.grid] or [[variants]]")
    if "seeds" in sw:
        variants = _replicates(path, sw["seeds"], variants)
    names = [v.name for v in variants]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise SweepError(f"{path}: variants: duplicate name {sorted(dup)[0]!r}")
    return base, name, variants, workers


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
                               group=v.name))
    return out


def _generator(name: str, where: str = "drawing.generator"):
    import samples.generate as gen

    fn = getattr(gen, f"make_{name}", None)
    if fn is None:
        known = sorted(n[5:] for n in dir(gen) if n.startswith("make_"))
        raise SweepError(f"{where}.drawing.generator: unknown generator {name!r}; known: {known}")
    return fn


def run_variant(base: str, variant: Variant, run_dir: str, max_steps=None, report=True) -> VariantResult:
    """Run one variant in this process. Never raises: a failure is a result."""
    import time

    t0 = time.perf_counter()
    run_path = Path(run_dir)
    try:
        from seedsim import pipeline

        status_file = run_path / "run.json"
        if status_file.exists():
            meta = json.loads(status_file.read_text())
            if meta.get("status") == "finished":
                return VariantResult(variant.name, "finished", "already finished; not rerun",
                                     str(run_path), 0.0)
            if meta.get("status") == "interrupted" and (run_path / "checkpoint.npz").exists():
                out = pipeline.run_scene(None, resume=run_path, max_steps=max_steps, report=report,
                                         quiet=True)
                return VariantResult(variant.name, out.status, out.message or "resumed",
                                     str(run_path), time.perf_counter() - t0)
        overrides = dict(variant.overrides)
        if variant.generator:
            # beside the runs, not as <run>.drawing: a glob over the runs (`*.seed*`) must not
            # catch the drawings
            gen_dir = run_path.parent / "drawings" / run_path.name
            gen_dir.mkdir(parents=True, exist_ok=True)
            dxf = gen_dir / f"{variant.generator}.dxf"
            _generator(variant.generator)(dxf, **variant.generator_params)
            overrides["drawing.file"] = str(dxf.resolve())
        out = pipeline.run_scene(base, out=run_path, overrides=overrides, max_steps=max_steps,
                                 report=report, quiet=True, overwrite=True)
        return VariantResult(variant.name, out.status, out.message, str(run_path),
                             time.perf_counter() - t0)
    except Exception as exc:  # noqa: BLE001 - a failed variant must not stop the sweep
        msg = " ".join(f"{type(exc).__name__}: {exc}".split())
        return VariantResult(variant.name, "failed", msg, str(run_path), time.perf_counter() - t0)


def _init_worker() -> None:
    # One Numba thread per worker process: the sweep's parallelism is across variants.
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    os.environ.setdefault("MPLBACKEND", "Agg")


def run_sweep(sweep_file, *, out=None, workers=None, scheduler=None, max_steps=None, report=True,
              quiet=False) -> SweepSummary:
    """Run every variant of a sweep file and write the comparison report."""
    base, name, variants, file_workers = load_sweep(sweep_file)
    sweep_dir = Path(out) if out else Path("runs") / name
    sweep_dir.mkdir(parents=True, exist_ok=True)
    (sweep_dir / "sweep.json").write_text(json.dumps({
        "sweep_file": str(Path(sweep_file).resolve()), "base": str(base),
        "variants": [v.__dict__ for v in variants]}, indent=2, default=str))
    jobs = [(v, str((sweep_dir / v.name).resolve())) for v in variants]
    results: list[VariantResult] = []

    def note(r: VariantResult) -> None:
        results.append(r)
        if not quiet:
            print(f"[{len(results)}/{len(jobs)}] {r.name}: {r.status} {r.message}", flush=True)

    if scheduler:
        from dask.distributed import Client, as_completed as dask_completed

        with Client(scheduler) as client:
            futs = [client.submit(run_variant, str(base), v, d, max_steps, report, pure=False,
                                  key=f"seedsim-{name}-{v.name}") for v, d in jobs]
            for fut in dask_completed(futs):
                note(fut.result())
    else:
        n = workers or file_workers or os.cpu_count() or 1
        n = max(1, min(n, len(jobs)))
        import multiprocessing as mp

        with ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("spawn"),
                                 initializer=_init_worker) as pool:
            futs = [pool.submit(run_variant, str(base), v, d, max_steps, report) for v, d in jobs]
            for fut in as_completed(futs):
                note(fut.result())
    order = {v.name: i for i, v in enumerate(variants)}
    results.sort(key=lambda r: order[r.name])
    (sweep_dir / "sweep_results.json").write_text(
        json.dumps([r.__dict__ for r in results], indent=2))
    comparison = None
    finished = [r for r in results if r.status == "finished"]
    if finished:
        from reports.compare import write_comparison

        group = {v.name: v.group for v in variants}
        groups = [group[r.name] for r in finished] if any(group.values()) else None
        comparison = Path(write_comparison([Path(r.run_dir) for r in finished], sweep_dir / "comparison",
                                           labels=[r.name for r in finished], groups=groups))
    return SweepSummary(sweep_dir=sweep_dir, variants=results, comparison=comparison)
