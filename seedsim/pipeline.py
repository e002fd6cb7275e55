"""The one-scene pipeline: scene file -> Model -> simulation -> run directory -> report.

`run_scene` is what `seedsim run` calls, and what every sweep worker calls for one variant. It
writes frames and events as the engine produces them (through `reports.run_io.RunWriter`), so a run
that is interrupted (Ctrl-C, SIGTERM) or stopped by an instability keeps everything it computed;
`run.json` then says `interrupted` or `failed`, and `run_scene(resume=DIR)` continues an
interrupted run from its last checkpoint to the same result as an uninterrupted run.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import shutil
import signal
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["PipelineError", "RunOutcome", "run_scene", "build_report", "model_fingerprint",
           "report_settings", "require_run_dir"]


class PipelineError(ValueError):
    """A user's mistake at the pipeline level (an output directory in the way, a bad resume)."""


@dataclass
class RunOutcome:
    """What one run ended with. `run_dir` is None for a `keep=False` run."""

    status: str
    message: str = ""
    run_dir: Path | None = None
    steps: int = 0
    t_end: float = 0.0
    counters: dict = field(default_factory=dict)
    wall_s: float = 0.0
    report_interrupted: bool = False  # Ctrl-C while the report was being built


def _versions() -> dict:
    import importlib.metadata as md

    out = {"python": platform.python_version()}
    for pkg in ("seedsim", "numpy", "numba", "ezdxf", "shapely", "h5py"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = None
    return out


#: Model fields added after run directories were first written, oldest first, with the value that
#: leaves the model as it was before (`model_fingerprints` lets older runs resume).
_ADDED_FIELDS = (("wall_compliant", lambda v: not v.any()), ("on_jam", lambda v: v == "stop"))


#: Model fields that only label things for messages (where a wall was drawn): not the model
_LABEL_FIELDS = ("wall_names",)


def model_fingerprint(model, omit=()) -> str:
    """SHA-256 over the Model's arrays and scalars: a resumed run must use the very same model.
    `omit`: field names left out (see `model_fingerprints`); `_LABEL_FIELDS` always are."""
    import dataclasses

    import numpy as np

    h = hashlib.sha256()
    for f in dataclasses.fields(model):
        if f.name in omit or f.name in _LABEL_FIELDS:
            continue
        v = getattr(model, f.name)
        h.update(f.name.encode())
        if isinstance(v, np.ndarray):
            h.update(str(v.dtype).encode())
            h.update(str(v.shape).encode())
            h.update(np.ascontiguousarray(v).tobytes())
        else:
            h.update(repr(v).encode())
    return h.hexdigest()


def model_fingerprints(model) -> set:
    """The fingerprints a run of `model` may carry: this one, and those written before each of
    `_ADDED_FIELDS` existed, as long as the model leaves the newer fields at their old values."""
    out = {model_fingerprint(model)}
    for k in range(len(_ADDED_FIELDS)):
        newer = _ADDED_FIELDS[k:]
        if all(same(getattr(model, name)) for name, same in newer):
            out.add(model_fingerprint(model, omit=tuple(name for name, _ in newer)))
    return out


def _default_out(scene_path: Path) -> Path:
    base = Path("runs") / scene_path.stem
    candidate, k = base, 2
    while candidate.exists():
        candidate = base.with_name(f"{base.name}-{k}")
        k += 1
    return candidate


#: a stop signal repeated within this many seconds is the same request (a sweep's worker gets the
#: terminal's Ctrl-C and the one its sweep forwards), not a second Ctrl-C
STOP_REPEAT_S = 0.5


class _StopFlag:
    """Set by SIGINT/SIGTERM; the engine polls it between chunks and returns cleanly. A second
    signal (more than STOP_REPEAT_S after the first) raises KeyboardInterrupt: stop at once."""

    def __init__(self, quiet: bool = True, also=None) -> None:
        self.raised = False
        self._t_raised = 0.0
        self.quiet = quiet
        self.also = also  # another stop request to honour (a sweep worker's Ctrl-C)
        self._old: dict = {}

    def __call__(self) -> bool:
        return self.raised or (self.also is not None and bool(self.also()))

    def _handler(self, signum, frame):  # noqa: ARG002 - signal signature
        if self.raised:
            if time.monotonic() - self._t_raised < STOP_REPEAT_S:
                return  # the same stop, delivered twice
            raise KeyboardInterrupt  # a second Ctrl-C: the user insists
        self.raised = True
        self._t_raised = time.monotonic()
        if not self.quiet:  # the engine may still be compiling (minutes from an empty cache)
            print("\nseedsim: stopping at the next chunk of steps (after compiling, on a first run); "
                  "Ctrl-C again stops at once", file=sys.stderr, flush=True)

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._old[sig] = signal.signal(sig, self._handler)
            except ValueError:  # not the main thread (e.g. a Dask worker): no handlers
                pass
        return self

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        return False


class _Progress:
    """A rich progress bar: simulated time, seeds alive, steps/s and ETA."""

    def __init__(self, duration: float, quiet: bool, label: str):
        self.quiet = quiet
        self.duration = duration
        self._bar = None
        self._label = None
        self._t0 = time.perf_counter()
        if quiet:
            return
        from rich.progress import (BarColumn, Progress, TextColumn, TimeRemainingColumn)

        self._bar = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            TextColumn("t = {task.fields[t]:.3f} / {task.total:.3f} s"),
            TextColumn("seeds {task.fields[alive]}"),
            TextColumn("{task.fields[sps]:.0f} steps/s"),
            TimeRemainingColumn(),
            transient=False,
        )
        self._label = label
        # until the first frame the engine loads, or compiles (~1.5 min on a first run)
        self._task = self._bar.add_task(f"{label} (loading the engine; a machine's first run "
                                        f"compiles it, ~1.5 min)", total=duration, t=0.0, alive=0,
                                        sps=0.0)

    def __enter__(self):
        if self._bar is not None:
            self._bar.__enter__()
        return self

    def __exit__(self, *exc):
        if self._bar is not None:
            self._bar.__exit__(*exc)
        return False

    def update(self, t: float, alive: int, steps: int) -> None:
        if self._bar is None:
            return
        if self._label is not None:  # the first frame: the engine is loaded
            self._bar.update(self._task, description=self._label)
            self._label = None
        if steps == 0:  # the first frame: time the rate from here, after kernel loading
            self._t0 = time.perf_counter()
        elapsed = max(time.perf_counter() - self._t0, 1e-9)
        self._bar.update(self._task, completed=min(t, self.duration), t=t, alive=alive,
                         sps=steps / elapsed)


def report_settings(info) -> dict:
    """run.json's "report" block from a compiled scene's info: how the run is reported (forward
    speed [km/h], cells per turn, wheel rpm, release rate [seeds/s] if given, animation formats,
    sensor, standard, direction, flow window [s]). None of it is in the model, so a finished run can be reported again under new
    settings without running it again; `report` and `compare` read them from run.json. The values
    are as run.json holds them (``reports.run_io.to_jsonable``), so that they compare equal."""
    from reports.run_io import to_jsonable

    settings = {
        "forward_speed_kmh": info.get("forward_speed_kmh"),
        "cells": info.get("cells"),
        "wheel_rpm": info.get("wheel_rpm"),
        "formats": list(info.get("formats", ("mp4", "gif"))),
        "sensor": info.get("report_sensor"),
        "standard": info.get("standard"),
        "direction": info.get("direction", "down"),
        "flow_window": info.get("flow_window"),
    }
    if info.get("release_rate") is not None:  # absent otherwise, as in runs made before it was
        settings["release_rate"] = info["release_rate"]
    return to_jsonable(settings)


def _writer_meta(scene, info, model, scene_path: Path | None, overrides: dict) -> dict:
    return {
        "status": "running",
        "scene_file": str(Path(scene_path).resolve()) if scene_path else None,
        "scene_label": scene.label,  # as the scene's warnings name it
        "overrides": overrides,
        "scene": info["scene_dict"],
        "versions": _versions(),
        "seed": int(model.seed),
        "dt": float(model.dt),
        "duration": float(model.duration),
        "output_interval": float(model.output_interval),
        "method": model.method,
        "n_seeds": int(model.n_particles),
        "model_sha256": model_fingerprint(model),
        "warnings": list(info.get("warnings", ())),
        "report": report_settings(info),
        "machine": _machine(),
    }


def _machine() -> dict:
    """run.json's "machine" block; ``host`` and ``pid`` name the process writing the run, so that
    another command can tell a live run from one that stopped (`_being_written`)."""
    return {"cpus": os.cpu_count(), "platform": platform.platform(), "host": platform.node(),
            "pid": os.getpid()}


def _compile(scene_path: Path, overrides: dict, warn: bool = False):
    """Load and compile a scene, and check its report standard (the modeler does not know the
    reports' tables). With `warn`, a scene that does not compile first prints its drawing's
    warnings (an overridden unit or a near gap is often why its feed finds no room)."""
    from modeler import load_scene
    from modeler.compile import compile_scene
    from reports.standards import get_standard

    scene = load_scene(scene_path, overrides=overrides or None)
    try:
        model, info = compile_scene(scene)
    except Exception:
        if warn:
            _print_warnings(scene.drawing.warnings)
        raise
    if info.get("standard") is not None:
        try:
            get_standard(info["standard"])
        except Exception as exc:  # ReportError: name the scene file
            raise PipelineError(f"{scene.label}: {exc}") from None
    return scene, model, info


def _print_warnings(warnings) -> None:
    for w in warnings:
        print(f"seedsim: warning: {w}", file=sys.stderr)


def _being_written(run_dir: Path) -> bool:
    """True if run.json says "running" and the process it names is alive on this machine (a run
    killed without a chance to finish its run.json leaves "running" and a dead pid: not live)."""
    from reports import ReportError
    from reports.run_io import open_run

    try:
        meta = open_run(run_dir).meta
        machine = meta.get("machine") or {}
        pid = int(machine.get("pid"))
    except (ReportError, ValueError, TypeError, AttributeError):
        return False
    if meta.get("status") != "running" or machine.get("host") != platform.node() or pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        return True
    return True


def run_scene(scene_path, *, out=None, overrides=None, max_steps=None, report=True, quiet=False,
              resume=None, overwrite=False, keep=True, warn=None, stop=None) -> RunOutcome:
    """Run one scene end to end.

    Args:
        scene_path: scene TOML file (ignored when `resume` is given: the run directory knows it).
        out: run directory to create (default `runs/<scene name>`, never an existing one).
        overrides: dotted scene keys to override, e.g. {"parts.wheel.motion.rpm": 40}.
        max_steps: stop after this many steps (the run is then "finished" early, and says so).
        report: build stats, plots, animations and report.html afterwards.
        quiet: no progress bar.
        resume: an interrupted run directory to continue (with its own scene and overrides; not with
            keep=False).
        overwrite: replace an existing `out` run directory (one holding run.json; any other folder is
            refused, as is one holding the scene file).
        keep: False runs in a temporary directory that is deleted afterwards (smoke tests).
        warn: print the drawing's and the scene's warnings to stderr (default: unless quiet);
            they are in run.json "warnings" and the report either way.
        stop: a callable polled with the run's own Ctrl-C flag; True stops the run as
            "interrupted" (a sweep worker's Ctrl-C that came before the simulation started).
    """
    from reports.run_io import RunWriter, open_run, stopped_early
    from solver.engine import simulate

    overrides = dict(overrides or {})
    warn = (not quiet) if warn is None else bool(warn)
    resume_state = None
    tmp_root = None  # the temporary directory of a keep=False run: the only thing ever removed here
    if resume is not None:
        if not keep:
            raise PipelineError(f"{resume}: a resumed run continues its own directory; it cannot be "
                                f"run in a temporary one (--no-output)")
        run_dir = require_run_dir(resume)
        meta = open_run(run_dir).meta  # a damaged run.json is one line, as for report and export
        if _being_written(run_dir):
            raise PipelineError(f"{run_dir}: a run is still writing it; stop that run before resuming")
        if meta.get("status") == "finished" and not stopped_early(meta):
            raise PipelineError(f"{run_dir}: the run has already finished; nothing to resume")
        if not meta.get("scene_file"):
            raise PipelineError(f"{run_dir}/run.json: no scene_file recorded; cannot resume")
        scene_path = Path(meta["scene_file"])
        overrides = meta.get("overrides") or {}
        scene, model, info = _compile(scene_path, overrides, warn)
        if meta.get("model_sha256") not in model_fingerprints(model):
            raise PipelineError(
                f"{run_dir}: the scene or its drawing changed since the run started "
                f"({scene_path}); resume needs the same model")
        if meta.get("status") == "failed" and meta.get("failed_in") == "engine":
            raise PipelineError(
                f"{run_dir}: the run failed at t = {float(meta.get('t_end') or 0.0):.6g} s "
                f"({meta.get('message')}); the engine is deterministic, so the same model fails "
                f"the same way again: change the scene and start a new run")
        rd = open_run(run_dir)
        resume_state = rd.checkpoint()
        if resume_state is None:
            raise PipelineError(f"{run_dir}: no checkpoint.npz to resume from")
        writer = RunWriter.reopen(run_dir)
        writer.update(report=report_settings(info), machine=_machine())  # as they are now; the pid is ours
        _drop_report_files(run_dir)  # they describe the run as it was when it stopped
    else:
        if scene_path is None:
            raise PipelineError("no scene file given")
        scene_path = Path(scene_path)
        if not scene_path.exists():
            raise FileNotFoundError(f"{scene_path}: scene file not found")
        scene, model, info = _compile(scene_path, overrides, warn)
        steps = model.duration / model.dt
        if max_steps is None and steps > MAX_RUN_STEPS:
            raise PipelineError(
                f"{scene.label}: run.duration = {model.duration:g} s at dt = {model.dt:.3g} s is "
                f"{steps:.2g} steps (more than {MAX_RUN_STEPS:.0e}): a seed size, stiffness or "
                f"run.dt_safety is likely in the wrong unit; pass --max-steps to run it anyway")
        if not keep:
            tmp_root = Path(tempfile.mkdtemp(prefix="seedsim-run-"))
            run_dir = tmp_root / "run"
        elif out is None:
            run_dir = _default_out(scene_path)
        else:
            run_dir = Path(out)
            if run_dir.exists() and not run_dir.is_dir():
                raise PipelineError(f"{run_dir}: --out is a file, not a directory")
            if run_dir.exists() and any(run_dir.iterdir()):
                if not overwrite:
                    raise PipelineError(
                        f"{run_dir}: output directory exists and is not empty; choose another "
                        f"--out or pass --overwrite")
                # --overwrite replaces a run, never a folder of the user's own files
                if not (run_dir / "run.json").is_file():
                    raise PipelineError(
                        f"{run_dir}: not a run directory (no run.json); --overwrite replaces only "
                        f"a run directory: choose another --out")
                if run_dir.resolve() in scene_path.resolve().parents:
                    raise PipelineError(f"{run_dir}: holds the scene file {scene_path}; --overwrite "
                                        f"would delete it: choose another --out")
                if _being_written(run_dir):
                    raise PipelineError(f"{run_dir}: a run is still writing it; --overwrite would "
                                        f"destroy its data: stop that run first or choose another --out")
                shutil.rmtree(run_dir)
        writer = RunWriter(
            run_dir,
            shape=model.shape, kind=model.kind, kind_names=list(model.kind_names),
            wall_kind=model.wall_kind, wall_params=model.wall_params, wall_part=model.wall_part,
            part_center=model.part_center, part_names=list(model.part_names),
            sensor_line=model.sensor_line, sensor_names=list(model.sensor_names),
            meta=_writer_meta(scene, info, model, scene_path, overrides),
        )

    if warn:  # the drawing's and the scene's; run.json "warnings" and the report keep them
        _print_warnings(info.get("warnings", ()))

    t_wall = time.perf_counter()
    steps_seen = [-1]

    def on_frame(frame):
        writer.append_frame(frame.t, frame.pos, frame.theta, frame.vel, frame.omega, frame.alive,
                            frame.part_angle, frame.part_offset)
        if getattr(frame, "state", None) is not None:
            writer.save_checkpoint(frame.state)
        step = getattr(frame, "step", None)  # frames carry t; the step count follows from dt
        step = int(step) if step is not None else int(round(float(frame.t) / model.dt))
        if steps_seen[0] < 0:
            steps_seen[0] = step  # a resumed run: rate from the steps this process made
        progress.update(float(frame.t), int(frame.alive.sum()), step - steps_seen[0])

    def on_events(rows):
        writer.append_events(rows)

    label = Path(scene_path).stem if scene_path else run_dir.name
    result = None
    try:
        with _StopFlag(quiet, stop) as stop_flag, _Progress(model.duration, quiet, label) as progress:
            result = simulate(model, on_frame=on_frame, on_events=on_events, max_steps=max_steps,
                              stop=stop_flag, resume=resume_state)
    except KeyboardInterrupt:
        before = float(meta.get("wall_s") or 0.0) if resume is not None else 0.0
        more = {"segments": int(meta.get("segments") or 1) + 1} if resume is not None else {}
        writer.finish("interrupted", "interrupted by the user (second Ctrl-C)",
                      wall_s=before + time.perf_counter() - t_wall, **more)
        raise
    except Exception as exc:
        writer.finish("failed", f"{type(exc).__name__}: {exc}", wall_s=time.perf_counter() - t_wall)
        from solver.errors import SolverError

        if isinstance(exc, SolverError):  # the scene or its drawing asks what the engine cannot run
            raise PipelineError(f"{scene_path or run_dir}: {exc}") from None
        raise
    wall = time.perf_counter() - t_wall
    status = result.status
    message = result.message
    if status == "finished" and max_steps is not None and result.t_end < model.duration - 0.5 * model.dt:
        message = message or f"stopped after --max-steps {max_steps} at t = {result.t_end:.6g} s"
    jams = [dict(j) for j in getattr(result, "jams", ())]
    timings = dict(result.timings)
    extra = {}
    if resume is not None:  # a resumed run took all its segments' time, not only the last one's
        before = meta.get("timings") or {}
        for key in ("compile_s", "loop_s", "loop_cpu_s", "total_s"):
            if isinstance(before.get(key), (int, float)) and key in timings:
                timings[key] = float(before[key]) + float(timings[key])
        wall += float(meta.get("wall_s") or 0.0)
        extra["segments"] = int(meta.get("segments") or 1) + 1
    # the label the run started with: a resume compiles the scene by its absolute path
    unborn = _unborn_warning(writer.meta.get("scene_label") or scene.label, model, info, result)
    earlier = [w for w in writer.meta.get("warnings") or [] if "were not born:" not in w]
    if unborn is not None or len(earlier) < len(writer.meta.get("warnings") or []):
        # the report shows run.json's warnings too: a resumed run's count replaces its last one,
        # and a shortfall made good since is no longer told
        extra["warnings"] = earlier + ([unborn] if unborn is not None else [])
    if unborn is not None and not quiet:
        print(f"seedsim: warning: {unborn}", file=sys.stderr)
    if status == "failed":  # a watchdog's stop, not an error around it: `resume` refuses it
        extra["failed_in"] = "engine"
    writer.finish(status, message, steps=int(result.steps), t_end=float(result.t_end),
                  counters=dict(result.counters), timings=timings, wall_s=wall, jams=jams, **extra)
    outcome = RunOutcome(status=status, message=message, run_dir=run_dir, steps=int(result.steps),
                         t_end=float(result.t_end), counters=dict(result.counters), wall_s=wall)
    summary = None
    if report and status in ("finished", "failed", "interrupted"):
        try:
            # Ctrl-C asks to stop now: the interrupted run's report skips the animation (seconds
            # of rendering); `seedsim report DIR` renders it later
            if status == "interrupted":
                build_report(run_dir, quiet=quiet, formats=(), anim_note=(
                    f"Not rendered for an interrupted run: seedsim report {run_dir} renders it "
                    "(and so does the run's --resume)."))
            else:
                build_report(run_dir, quiet=quiet)
            summary = seeding_summary(run_dir)
        except KeyboardInterrupt:
            outcome.report_interrupted = True
    if tmp_root is not None:
        shutil.rmtree(tmp_root, ignore_errors=True)
        outcome.run_dir = None
    elif not quiet:
        early = status == "finished" and result.t_end < model.duration - 0.5 * model.dt
        shown = "stopped by --max-steps" if early else status  # run.json keeps "finished"
        print(f"run directory: {run_dir}  ({shown} at t = {result.t_end:.4g} s; {result.steps} "
              f"steps in {wall:.1f} s)")
        if early:
            print(f"stopped at t = {result.t_end:.4g} s of {model.duration:g} s (--max-steps); "
                  f"continue with: seedsim run --resume {run_dir}")
    if summary and not quiet:
        print(summary)
    if jams and not quiet:
        from reports.run_io import jam_summary

        print(f"{len(jams)} seed(s) jammed and taken out ({jam_summary(jams)}; run.json "
              f"\"jams\"); first: {jams[0]['message']}")
    left = int(outcome.counters.get("left_domain", 0))
    if left and not quiet:  # a closed meter loses none: a gap in the walls, or seeds flung out
        print(f"{left} of {int(outcome.counters.get('born', 0))} seed(s) left the domain without "
              f"being counted (run.json counters.left_domain): a gap in the walls, or seeds too fast")
    return outcome


def _unborn_warning(label: str, model, info, result) -> str | None:
    """A feed that asks for more seeds than its region can take at a time (a rate feed whose birth
    places are still taken, a batch dropped onto seeds) delivers fewer, silently: the engine holds
    each seed until its place is free. The shortfall by the end of the run, or None."""
    import numpy as np

    # the engine's rule (solver.engine): born at the start of step ceil(t_birth / dt), if before the end
    birth_step = np.ceil(np.asarray(model.t_birth, dtype=float) / model.dt - 1e-9)
    due = int(np.sum(birth_step < round(float(result.t_end) / model.dt)))
    born = int(result.counters.get("born", due))
    if born >= due:
        return None
    caps = ", ".join(str(c) for c in (info.get("feed_capacity") or ()))
    return (f"{label}: {due - born} of the {due} seeds due by t = {float(result.t_end):.4g} s were not "
            f"born: their places in the feed region were still taken, by seeds or by a moving part "
            f"(usable places per feed: {caps}); lower the rate, enlarge the region or start later")


def require_run_dir(path) -> Path:
    """`path` as a Path if it is a run directory (it holds run.json), else PipelineError: the
    one check every command that reads a run makes before it writes anything."""
    run_dir = Path(path)
    if not (run_dir / "run.json").is_file():
        raise PipelineError(f"{run_dir}: not a run directory (no run.json)")
    return run_dir


#: a run longer than this many steps is taken for a unit mistake unless --max-steps bounds it: the
#: samples take 1.5e5-4.3e5 steps for 3 s; 1e9 steps would take weeks
MAX_RUN_STEPS = 1e9
#: animation formats `build_report` writes
ANIMATION_FORMATS = ("mp4", "gif")
#: the largest animation frame [px] (8K UHD): a frame is held in memory as RGB, 100 MB at this size
MAX_ANIMATION_SIZE = (7680, 4320)


def _drop_report_files(run_dir: Path) -> None:
    """Delete a run directory's report outputs (stats, plots, animations, report.html), which
    `build_report` writes from the run's data: a resumed run's old ones describe the run as it was
    when it stopped, and a run resumed with --no-report must not keep them."""
    from reports.html import REPORT_HTML
    from reports.plots import PLOT_FILES
    from reports.stats import STATS_JSON

    names = [REPORT_HTML, STATS_JSON, *PLOT_FILES.values()]
    names += [f"animation.{f}" for f in ANIMATION_FORMATS]
    for name in names:
        (run_dir / name).unlink(missing_ok=True)


def seeding_summary(run_dir) -> str | None:
    """One line of the report's figures for the terminal, from stats.json (None without one):
    seeds counted, the three indices, the CV of the qualified spacings (as the page gives it) and
    the standard's verdict; a check that could not be made ("n/a" on the page) is not a failure.
    Too few seeds for statistics: the count and stats.json's status."""
    from reports.html import fmt_against
    from reports.stats import FEW_SPACINGS

    p = Path(run_dir) / "stats.json"
    try:
        st = json.loads(p.read_text())
        n = int(st["n_events"])
        if st.get("status", "ok") != "ok" or st.get("quality_of_feed_index") is None:
            return (f"seeding: {n} seed{'' if n == 1 else 's'} counted: "
                    f"{st.get('status', 'no statistics')}"
                    + (f"; no seed in the last {st['tail_gap_s']:.3g} s of the run"
                       if st.get("tail_gap_s") else ""))
        checks = st.get("checks") or ()
        failed = [_check_name(c) for c in checks if c.get("pass") is False]
        passed = [c for c in checks if c.get("pass") is True]
        unknown = [_check_name(c) for c in checks if c.get("pass") is None]
        standard = (st.get("thresholds") or {}).get("standard", "")
        verdict = f"{standard}: " + (f"fails on {', '.join(failed)}" if failed else
                                     "passes" if passed else "not judged")
        if unknown:
            verdict += f"; {', '.join(unknown)} n/a"
        k = int(st.get("n_spacings") or 0)
        if 0 < k < FEW_SPACINGS:
            verdict += f"; only {k} spacings, one seed moves an index ~{100.0 / k:.0f} points"
        if st.get("tail_gap_s"):
            verdict += (f"; no seed in the last {st['tail_gap_s']:.3g} s: the meter stopped "
                        f"delivering")
        limits = {c.get("index"): c.get("limit") for c in checks}

        def shown(key, value):  # never the very limit a failing value was judged against
            return f"{fmt_against(value, limits.get(key), 1)} %"

        cv = (st.get("gbt6973") or {}).get("cv_qualified")
        cv_text = "n/a" if cv is None else shown("gbt6973.cv_qualified", cv)
        return (f"seeding: {n} seeds counted, "
                f"QFI {shown('quality_of_feed_index', st['quality_of_feed_index'])}, "
                f"miss {shown('miss_index', st['miss_index'])}, "
                f"multiples {shown('multiples_index', st['multiples_index'])}, CV of "
                f"qualified spacings {cv_text} ({verdict})")
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None


def _check_name(check: dict) -> str:
    """A stats.json check's index as a short name: "miss_index" -> "miss",
    "gbt6973.cv_qualified" -> "cv qualified", "flow.cv" -> "flow cv"."""
    name = str(check["index"]).removeprefix("gbt6973.").replace("_index", "")
    return name.replace(".", " ").replace("_", " ")


def build_report(run_dir, *, formats=None, fps=None, size=None, quiet=True, standard=None,
                 anim_note=None, problems=None) -> Path:
    """Statistics, plots, animations and report.html from a run directory alone; ``problems``
    (a list) receives the reasons of the parts not built (`reports.html.write_report`)."""
    from reports.html import write_report

    if formats is not None:
        bad = [f for f in formats if str(f).lower() not in ANIMATION_FORMATS]
        if bad:
            raise PipelineError(f"--formats {','.join(map(str, formats))}: unknown animation "
                                f"format {bad[0]!r}; expected mp4, gif or both (mp4,gif)")
    if fps is not None and not (fps > 0):
        raise PipelineError(f"--fps {fps}: expected a frame rate > 0")
    if size is not None and not (16 <= size[0] <= MAX_ANIMATION_SIZE[0] and 16 <= size[1] <= MAX_ANIMATION_SIZE[1]):
        raise PipelineError(f"--size {size[0]}x{size[1]}: expected 16x16 to "
                            f"{MAX_ANIMATION_SIZE[0]}x{MAX_ANIMATION_SIZE[1]} pixels")
    run_dir = require_run_dir(run_dir)  # after the options: a wrong option is named first
    kwargs = {}
    if anim_note is not None:
        kwargs["anim_note"] = anim_note
    if standard is not None:
        from reports.standards import get_standard

        kwargs["standard"] = get_standard(standard).name  # an unknown name: one line, exit 2
    if formats is not None:
        kwargs["formats"] = formats
        if formats:  # an animation of a format not asked for now is an older one: not beside it
            for f in set(ANIMATION_FORMATS) - {str(f).lower() for f in formats}:
                (run_dir / f"animation.{f}").unlink(missing_ok=True)
    if fps is not None:
        kwargs["fps"] = fps
    if size is not None:
        kwargs["size"] = size
    return Path(write_report(run_dir, problems=problems, **kwargs))
