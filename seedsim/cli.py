"""The `seedsim` command: a thin typer layer over the library API.

Every command body imports what it needs (ezdxf, numba kernels, matplotlib) only when it runs, so
`seedsim --help` and `seedsim --version` answer instantly. A user's mistake (a bad drawing, scene or
run directory) ends in one line on stderr, `seedsim: error: ...`, and exit code 2 — never a
traceback. Exit code 1 means the simulation itself stopped on an instability (its run directory is
kept and says why); 130 an interrupted run.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import List, Optional

import typer

from seedsim import __version__

__all__ = ["app", "main"]

app = typer.Typer(
    name="seedsim",
    help="Seed-meter DEM: DXF drawing in, seeds flowing and a seeding-uniformity report out.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
bench_app = typer.Typer(help="Benchmarks: contact methods, run accuracy against time, engine speed.",
                        no_args_is_help=True)
app.add_typer(bench_app, name="bench")

EXIT_USER_ERROR = 2
EXIT_UNSTABLE = 1
EXIT_INTERRUPTED = 130


def _fail(message: str, code: int = EXIT_USER_ERROR) -> "typer.Exit":
    typer.echo(f"seedsim: error: {message}", err=True)
    return typer.Exit(code)


def _user_errors() -> tuple:
    """The exception types that mean 'the user's input is wrong' (imported lazily)."""
    kinds: list[type] = [FileNotFoundError, FileExistsError, NotADirectoryError, IsADirectoryError]
    for mod, name in (("cadbridge", "CadError"), ("modeler", "SceneError"),
                      ("reports", "ReportError"), ("seedsim.pipeline", "PipelineError"),
                      ("seedsim.sweep", "SweepError")):
        try:
            kinds.append(getattr(__import__(mod, fromlist=[name]), name))
        except (ImportError, AttributeError):
            pass
    return tuple(kinds)


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return " ".join(text.split())


def _run_guarded(fn, *args, on_interrupt: Optional[str] = None, **kwargs):
    """Call fn; turn the user's mistakes into one-line errors with exit code 2, and a Ctrl-C into
    ``seedsim: interrupted`` (plus ``on_interrupt``: what was left and how to go on), exit 130.
    Typer would turn that Ctrl-C into a silent exit 130."""
    try:
        return fn(*args, **kwargs)
    except typer.Exit:
        raise
    except KeyboardInterrupt:
        typer.echo("seedsim: interrupted" + (f"; {on_interrupt}" if on_interrupt else ""), err=True)
        raise typer.Exit(EXIT_INTERRUPTED) from None
    except Exception as exc:  # noqa: BLE001 - classified just below
        if isinstance(exc, OSError) and exc.filename is not None and exc.strerror:
            # the file system refused a path the user gave (no permission, a file where a folder
            # is expected, a full disk): the path and the reason, without Python's errno prefix
            raise _fail(f"{exc.filename}: {exc.strerror}") from None
        if isinstance(exc, _user_errors()):
            raise _fail(_one_line(exc)) from None
        raise


def _version_callback(value: bool) -> None:
    if value:
        typer.echo(f"seedsim {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", "-V", callback=_version_callback,
                                 is_eager=True, help="Print the version and exit."),
) -> None:
    """seedsim: simulate a precision seed meter from its CAD drawing."""


# ---------------------------------------------------------------------------------------- inspect
def _check_png(path: Path, option: str) -> None:
    """A picture is written as PNG: refuse another name before any work is done."""
    if path.suffix.lower() != ".png" or path.is_dir():
        raise _fail(f"{option} {path}: expected the name of a .png file to write")


def _not_a_drawing(path: Path) -> str:
    """The one-line error for a TOML file given to ``inspect``, naming the drawing a scene uses."""
    import tomllib

    try:
        data = tomllib.loads(path.read_text(encoding="utf-8-sig"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        data = {}
    file = data.get("drawing", {}).get("file") if isinstance(data.get("drawing"), dict) else None
    if isinstance(file, str):
        return (f"{path}: a scene file, not a DXF drawing: inspect its drawing with "
                f"`seedsim inspect {path.parent / file}`")
    return f"{path}: a TOML file, not a DXF drawing (inspect reads .dxf drawings)"


@app.command()
def inspect(
    drawing: Path = typer.Argument(..., help="DXF drawing of a seed meter."),
    units: Optional[str] = typer.Option(None, "--units", "-u",
                                        help="Units of a unitless drawing: mm, cm, m, in, ft (also um, yd, mi, km, mil)."),
    as_json: bool = typer.Option(False, "--json", help="Print the per-layer summary as JSON."),
    png: Optional[Path] = typer.Option(None, "--png", help="Write a picture of the drawing."),
) -> None:
    """Per-layer counts, lengths and boxes of a drawing (the table in mm, --json in metres)."""

    def body():
        import cadbridge
        from cadbridge.summary import format_table, summarize

        if drawing.suffix.lower() == ".toml" and drawing.is_file():
            raise _fail(_not_a_drawing(drawing))
        if png is not None:
            _check_png(png, "--png")
        dwg = cadbridge.load(drawing, units=units)
        for w in dwg.warnings:
            typer.echo(f"seedsim: warning: {w}", err=True)
        summary = summarize(dwg)
        if as_json:
            typer.echo(json.dumps(summary, indent=2))
        else:
            typer.echo(format_table(summary))
        if png is not None:
            from cadbridge.preview import write_png

            try:
                write_png(dwg, png)
            except OSError as exc:
                raise _fail(f"--png {png}: cannot write the picture ({exc.strerror or exc})") from None
            if not as_json:
                typer.echo(f"picture: {png}")

    _run_guarded(body)


# -------------------------------------------------------------------------------------------- run
def _parse_sets(items: Optional[List[str]]) -> dict:
    out: dict = {}
    for item in items or []:
        if "=" not in item:
            raise _fail(f"--set {item!r}: expected KEY=VALUE, e.g. parts.wheel.motion.rpm=40")
        key, raw = item.split("=", 1)
        try:
            import tomllib

            value = tomllib.loads(f"v = {raw}")["v"]
        except Exception:  # noqa: BLE001 - a bare word is a string
            value = raw
        out[key.strip()] = value
    return out


@app.command()
def run(
    scene: Optional[Path] = typer.Argument(None, help="Scene file (TOML)."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Run directory to create."),
    duration: Optional[float] = typer.Option(None, "--duration", help="Simulated time, seconds."),
    max_steps: Optional[int] = typer.Option(None, "--max-steps", min=1, help="Stop after N steps (with --resume, N more)."),
    no_report: bool = typer.Option(False, "--no-report", help="Do not build the report."),
    no_output: bool = typer.Option(False, "--no-output",
                                   help="Run in a temporary directory and discard it (smoke tests)."),
    seed: Optional[int] = typer.Option(None, "--seed",
                                       help="Random seed (overrides the scene's run.seed)."),
    sets: Optional[List[str]] = typer.Option(None, "--set",
                                             help="Override a scene value: KEY=VALUE (dotted key)."),
    resume: Optional[Path] = typer.Option(None, "--resume",
                                          help="Continue an interrupted run directory."),
    overwrite: bool = typer.Option(False, "--overwrite",
                                   help="Replace an existing run directory (only a run directory: it holds run.json)."),
    quiet: bool = typer.Option(False, "--quiet", "-q",
                               help="No progress bar and no summary: only the run directory."),
) -> None:
    """Run a scene: compile it, simulate, write the run directory and its report."""
    from seedsim import pipeline

    if resume is None and scene is None:
        raise _fail("give a SCENE file, or --resume RUN_DIR")
    if no_output and out is not None:
        raise _fail(f"--no-output and --out {out}: choose one (--no-output keeps nothing)")
    if resume is not None:
        given = [name for name, value in (("SCENE file", scene is not None), ("--out", out is not None),
                                          ("--duration", duration is not None), ("--seed", seed is not None),
                                          ("--set", bool(sets)), ("--no-output", no_output),
                                          ("--overwrite", overwrite)) if value]
        if given:
            raise _fail(f"--resume {resume}: a resumed run continues as it was started, with its own "
                        f"scene, settings and directory; it takes no {', '.join(given)}")
    overrides = _parse_sets(sets)
    if seed is not None:
        overrides["run.seed"] = seed
    if duration is not None:
        overrides["run.duration"] = duration
    result = _run_guarded(
        pipeline.run_scene, scene, out=out, overrides=overrides, max_steps=max_steps,
        report=not no_report, quiet=quiet, resume=resume, overwrite=overwrite, keep=not no_output,
        warn=True,
    )
    if result.status == "failed":
        typer.echo(f"seedsim: simulation stopped: {result.message}", err=True)
        if result.run_dir:
            typer.echo(f"run directory kept: {result.run_dir}", err=True)
        raise typer.Exit(EXIT_UNSTABLE)
    if result.status == "interrupted":
        if result.run_dir is None:  # --no-output: nothing was kept to resume
            typer.echo("interrupted (--no-output: nothing kept)", err=True)
        else:
            typer.echo(f"interrupted; resume with: seedsim run --resume {result.run_dir}", err=True)
        raise typer.Exit(EXIT_INTERRUPTED)
    if quiet and result.run_dir is not None:  # a script still needs to know where it went
        typer.echo(f"run directory: {result.run_dir}")
    if result.report_interrupted:
        if result.run_dir is not None:
            typer.echo(f"report interrupted; rebuild it with: seedsim report {result.run_dir}",
                       err=True)
        raise typer.Exit(EXIT_INTERRUPTED)


# ----------------------------------------------------------------------------------------- report
def _parse_size(size: Optional[str]):
    if size is None:
        return None
    try:
        w, h = size.lower().split("x")
        return int(w), int(h)  # the bounds: `pipeline.build_report`
    except ValueError:
        raise _fail(f"--size {size!r}: expected WIDTHxHEIGHT in pixels, e.g. 960x720") from None


def _standard_option(name: str) -> str:
    """--standard NAME checked, its mistake named as the option (not the scene's key); the
    standard's full name."""
    from reports import ReportError
    from reports.standards import get_standard

    try:
        return get_standard(name).name
    except ReportError as exc:
        raise _fail(f"--standard: {str(exc).removeprefix('report.standard: ')}") from None


@app.command()
def report(
    run_dir: Path = typer.Argument(..., help="A run directory."),
    formats: Optional[str] = typer.Option(None, "--formats",
                                          help="Animation formats, comma separated: mp4,gif."),
    fps: Optional[int] = typer.Option(None, "--fps", help="Animation frames per second."),
    size: Optional[str] = typer.Option(None, "--size", help="Animation size WxH in pixels."),
    standard: Optional[str] = typer.Option(
        None, "--standard",
        help="Judge the indices by this standard's limits, e.g. 'GB/T 6973', 'NY/T 1628', "
             "'Kachman & Smith 1995' (default the scene's report.standard, else JB/T 10293)."),
) -> None:
    """Rebuild a run's statistics, plots, animations and report.html from its directory."""
    from seedsim import pipeline

    fmts = None if formats is None else tuple(f.strip() for f in formats.split(",") if f.strip())
    if standard is not None:
        _standard_option(standard)
    problems: list = []
    path = _run_guarded(pipeline.build_report, run_dir, formats=fmts, fps=fps,
                        size=_parse_size(size), standard=standard, problems=problems,
                        on_interrupt=f"the report may be incomplete: build it again with "
                                     f"seedsim report {run_dir}")
    for p in problems:  # the page says it too; a damaged file should not pass unseen
        typer.echo(f"seedsim: warning: report: {p}", err=True)
    summary = pipeline.seeding_summary(run_dir)
    if summary:
        typer.echo(summary)
    typer.echo(f"report: {path}")


@app.command()
def compare(
    run_dirs: List[Path] = typer.Argument(..., help="Two or more run directories."),
    out: Path = typer.Option(Path("comparison"), "--out", "-o", help="Output directory."),
    replicates: bool = typer.Option(
        False, "--replicates",
        help="Group runs named <variant>.seed<k> (a sweep's replicates) by variant: each "
             "variant's mean and spread over its runs."),
    standard: Optional[str] = typer.Option(
        None, "--standard",
        help="Judge every run by this standard's limits (default each run's report.standard, "
             "else JB/T 10293)."),
) -> None:
    """Compare runs side by side: one table, overlaid histograms, bar charts of each index."""
    if standard is not None:
        standard = _standard_option(standard)

    def body():
        from reports.compare import write_comparison
        from seedsim.sweep import replicate_group

        from seedsim.pipeline import require_run_dir

        # a typo is the user's mistake; a failed run is a row of the table
        paths = [require_run_dir(p) for p in run_dirs]
        if len(paths) < 2:
            raise _fail(f"compare: expected two or more run directories, got {len(paths)}")
        groups = [replicate_group(p.resolve().name) for p in paths] if replicates else None
        return write_comparison(paths, out, groups=groups, standard=standard)

    path = _run_guarded(body)
    typer.echo(f"comparison: {path}")


@app.command()
def export(
    run_dir: Path = typer.Argument(..., help="A run directory."),
    vtk: bool = typer.Option(False, "--vtk", help="ParaView time series (.pvd + one .vtu per frame)."),
    csv: bool = typer.Option(False, "--csv", help="Per-frame seed table (CSV)."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Output directory."),
) -> None:
    """Export a run for ParaView (--vtk) or spreadsheets (--csv)."""
    if not (vtk or csv):
        raise _fail("choose --vtk and/or --csv")

    target = Path(out) if out else Path(run_dir) / "export"

    def body():
        from reports import export as ex

        from seedsim.pipeline import require_run_dir

        require_run_dir(run_dir)  # before any directory is made
        written = []
        if vtk:
            written.append(ex.export_vtk(run_dir, target))
        if csv:
            target.mkdir(parents=True, exist_ok=True)
            written.append(ex.export_csv(run_dir, target / "seeds.csv"))
        return written

    for p in _run_guarded(body, on_interrupt=f"{target} holds the files written so far (no run.pvd "
                                             f"before the last frame): export again to complete it"):
        typer.echo(f"wrote {p}")


# ------------------------------------------------------------------------------------------ sweep
@app.command()
def sweep(
    sweep_file: Path = typer.Argument(..., help="Sweep file (TOML): a base scene and variants."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Sweep directory."),
    workers: Optional[int] = typer.Option(None, "--workers", "-j",
                                          help="Local worker processes (default: the sweep file's "
                                               "workers, else the cores)."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler",
                                            help="Dask scheduler address, e.g. tcp://host:8786."),
    max_steps: Optional[int] = typer.Option(None, "--max-steps", min=1, help="Stop each run after N steps."),
    no_report: bool = typer.Option(False, "--no-report", help="No per-variant reports."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Less output."),
) -> None:
    """Run design variants in parallel and write one comparison report."""
    from seedsim import sweep as sw

    summary = _run_guarded(sw.run_sweep, sweep_file, out=out, workers=workers,
                           scheduler=scheduler, max_steps=max_steps, report=not no_report,
                           quiet=quiet)
    failed = [v for v in summary.variants if v.status != "finished"]
    for v in summary.variants:
        typer.echo(f"{v.name:<24} {v.status:<12} {v.message}")
    if summary.comparison:
        _echo_variants(Path(summary.comparison).with_name("comparison.json"))
        typer.echo(f"comparison: {summary.comparison}")
    if failed:
        raise typer.Exit(EXIT_UNSTABLE)


def _echo_variants(comparison_json: Path) -> None:
    """A sweep with replicates: each variant's QFI, miss and multiples as mean ± SD over its runs."""
    try:
        variants = json.loads(comparison_json.read_text()).get("variants")
    except (OSError, ValueError):
        return
    if not variants:
        return

    def spread(s) -> str:
        if s["mean"] is None:
            return "—"
        return f"{s['mean']:.0f}" + ("" if s["sd"] is None else f" ± {s['sd']:.0f}")

    typer.echo("variants over their replicates: runs with statistics (3 seeds or more) of those "
               "run, seeds counted per run, indices as mean ± SD over the runs with statistics")
    typer.echo(f"{'variant':<24} {'runs':>8} {'seeds/run':>10} {'QFI [%]':>10} {'miss [%]':>10} "
               f"{'mult. [%]':>10}")
    for v in variants:
        ix = v["indices"]
        typer.echo(f"{v['label']:<24} {v['n_meaningful']:>2} of {v['n_runs']:<2} "
                   f"{v['events_per_run']['mean'] or 0.0:>10.1f} {spread(ix['quality_of_feed_index']):>10} "
                   f"{spread(ix['miss_index']):>10} {spread(ix['multiples_index']):>10}")


# ------------------------------------------------------------------------------------------ bench
@bench_app.command("speed")
def bench_speed(
    as_json: bool = typer.Option(False, "--json", help="Print rows as JSON."),
    threads: Optional[List[int]] = typer.Option(None, "--threads", min=1, help="Thread counts."),
    n: Optional[List[int]] = typer.Option(None, "--n", min=1,
                                          help="Particle counts (default 1000 4000)."),
    quick: bool = typer.Option(False, "--quick", help="Short windows, for a smoke test."),
    repeat: int = typer.Option(1, "--repeat", min=1,
                               help="Time each window this many times from the same state; "
                                    "report the least (for a shared, noisy machine)."),
) -> None:
    """Particle-steps per CPU-second on the peers' disc-settling scene (and superellipses)."""

    def body():
        from seedsim import bench_speed

        kwargs = {"quick": quick, "repeat": repeat}
        if threads:
            kwargs["threads"] = tuple(threads)
        if n:
            kwargs["n"] = tuple(n)
        return bench_speed.run(**kwargs)

    rows = _run_guarded(body)
    _print_rows(rows, as_json)


@bench_app.command("contact")
def bench_contact(
    as_json: bool = typer.Option(False, "--json", help="Print rows as JSON."),
    n_pairs: int = typer.Option(20000, "--pairs", min=1, help="Random overlapping pairs."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write the time-against-error plot."),
    engine: bool = typer.Option(False, "--engine",
                                help="Instead: the warm start as the engine uses it, on the settled pile "
                                     "of `bench speed` (its own pairs: no --pairs, --mix, --plot)."),
    mix: str = typer.Option("full", "--mix",
                            help="Pairs: 'full' (n 1.3-25, n1 != n2, aspect 1:5) or 'seeds' (the presets' shapes)."),
    by_family: bool = typer.Option(False, "--families",
                                   help="Instead: cold intersection (tol 1e-10) per shape family of i and j."),
) -> None:
    """Every narrow-phase method x tolerance: ns per contact, error, failures."""
    from seedsim.bench_contact import MIXES

    if mix not in MIXES:
        raise _fail(f"--mix: expected one of {', '.join(MIXES)}, got {mix!r}")
    if engine and by_family:
        raise _fail("--engine and --families: choose one")
    if engine and (n_pairs != 20000 or mix != "full" or plot is not None):
        raise _fail("--engine measures the contacts of the settled pile of `bench speed` "
                    "(superellipses, N = 1000); it takes no --pairs, --mix or --plot")
    if plot is not None:
        _check_png(plot, "--plot")

    def body():
        from seedsim import bench_contact

        if engine:
            return [bench_contact.engine_warm()]
        if by_family:
            return bench_contact.families(n_pairs=n_pairs, mix=mix)
        rows = bench_contact.run(n_pairs=n_pairs, mix=mix)
        if plot is not None:
            bench_contact.plot(rows, plot)
        return rows

    _print_rows(_run_guarded(body), as_json)


@bench_app.command("run")
def bench_run(
    as_json: bool = typer.Option(False, "--json", help="Print rows as JSON."),
    quick: bool = typer.Option(False, "--quick", help="Smaller scene, for a smoke test."),
) -> None:
    """A standard scene at several dt / tolerance / method settings against a converged run."""

    def body():
        from seedsim import bench_run as br

        return br.run(quick=quick)

    _print_rows(_run_guarded(body), as_json)


def _json_safe(value):
    """`value` with every non-finite float as None (null): JSON has no NaN or Infinity, and a strict
    parser (a browser's, Node's) refuses them."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def _print_rows(rows: list, as_json: bool) -> None:
    if as_json:
        typer.echo(json.dumps(_json_safe(rows), indent=2, allow_nan=False))
        return
    if not rows:
        typer.echo("(no rows)")
        return
    keys: list = []
    for r in rows:  # the union of the rows' keys, in first-seen order
        keys += [k for k in r if k not in keys]

    def fmt(v):
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v)

    widths = [max(len(k), *(len(fmt(r.get(k, ""))) for r in rows)) for k in keys]
    typer.echo("  ".join(k.ljust(w) for k, w in zip(keys, widths)))
    for r in rows:
        typer.echo("  ".join(fmt(r.get(k, "")).ljust(w) for k, w in zip(keys, widths)))


def main() -> None:
    """Console-script entry point. A mistake on the command line (an unknown option, a value out
    of range, a missing argument) is one line, as every other input mistake: click's usage box
    would be several."""
    try:  # typer vendors click (typer._click) since 0.2x; click itself before
        from typer._click.exceptions import UsageError
    except ImportError:  # pragma: no cover - older typer
        from click.exceptions import UsageError

    try:
        code = app(prog_name="seedsim", standalone_mode=False)
    except UsageError as exc:  # BadParameter, NoSuchOption, MissingParameter, no such command
        if type(exc).__name__ == "NoArgsIsHelpError":  # the help is printed already
            sys.exit(EXIT_USER_ERROR)
        where = exc.ctx.command_path if exc.ctx is not None else "seedsim"
        hint = f" (see {where} --help)" if exc.ctx is not None else ""
        typer.echo(f"seedsim: error: {where}: {_one_line(exc.format_message())}{hint}", err=True)
        sys.exit(EXIT_USER_ERROR)
    except typer.Abort:
        typer.echo("seedsim: aborted", err=True)
        sys.exit(1)
    except KeyboardInterrupt:
        typer.echo("seedsim: interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED)
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    main()
