"""What a designer meets through the `seedsim` command besides the happy path: the drawing's
warnings during a run, files cut off by a bad export, mistakes in `compare` and `report` options,
contradictory motion, a feed region that is also a wall, and a report cut short.

Each case was found by walking the README as a designer would; scenes are the small outer-cell
meter of `test_cli_pipeline` (a few seeds, a few hundred steps). Nothing is mocked: real DXF files,
real runs, real ffmpeg.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from test_cli_pipeline import SAMPLES, seedsim, tiny_scene

DXF = SAMPLES / "outer_cell_wheel_a.dxf"


def _with_near_gap(tmp_path: Path) -> Path:
    """The sample drawing plus an open guard on HOUSING whose two lines miss by 0.2 mm."""
    import ezdxf

    doc = ezdxf.readfile(DXF)
    msp = doc.modelspace()
    msp.add_line((150.0, 150.0), (160.0, 150.0), dxfattribs={"layer": "HOUSING"})
    msp.add_line((160.2, 150.0), (160.2, 160.0), dxfattribs={"layer": "HOUSING"})
    out = tmp_path / "gap.dxf"
    doc.saveas(out)
    return out


def _scene_on(tmp_path: Path, dxf: Path, **kw) -> Path:
    scene = tiny_scene(tmp_path, **kw)
    scene.write_text(scene.read_text().replace(DXF.as_posix(), dxf.as_posix()))
    return scene


def test_run_prints_the_drawing_warnings_and_keeps_them(tmp_path):
    """`inspect` warned of a near gap but `run` said nothing: now both do, and run.json, the
    inspect JSON and the report keep the warning."""
    dxf = _with_near_gap(tmp_path)
    r = seedsim("inspect", dxf, "--json")
    assert r.returncode == 0, r.stderr
    warned = [w for w in json.loads(r.stdout)["warnings"] if "nearly closes" in w]
    assert len(warned) == 1 and "layer HOUSING: gap of 0.2 mm" in warned[0]

    out = tmp_path / "run"
    r = seedsim("run", _scene_on(tmp_path, dxf), "-o", out, "-q", "--max-steps", 50)
    assert r.returncode == 0, r.stderr
    assert f"seedsim: warning: {warned[0]}" in r.stderr.splitlines()
    assert json.loads((out / "run.json").read_text())["warnings"] == [warned[0]]
    html = (out / "report.html").read_text()
    assert 'id="warnings"' in html and "gap of 0.2 mm" in html


def test_a_drawing_cut_off_in_its_entities_is_called_damaged(tmp_path):
    """A DXF truncated inside ENTITIES (a broken export or copy) is read by ezdxf's recovery;
    when no geometry survives, the error says the file is damaged, not that it is empty."""
    data = DXF.read_bytes()
    cut = tmp_path / "cut.dxf"
    cut.write_bytes(data[: data.index(b"ENTITIES") + 200])
    r = seedsim("inspect", cut)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and str(cut) in lines[0], r.stderr
    assert "damaged DXF" in lines[0] and "no wall geometry could be recovered" in lines[0]
    assert "has no geometry" not in lines[0]


def test_compare_and_report_refuse_what_they_cannot_do(tmp_path):
    """A typo in a run path, a single run, an unknown animation format or a frame rate of zero
    are the user's mistakes: one line, exit 2, nothing written."""
    out = tmp_path / "run"
    r = seedsim("run", tiny_scene(tmp_path), "-o", out, "-q", "--max-steps", 50, "--no-report")
    assert r.returncode == 0, r.stderr
    typo = tmp_path / "rnu"
    for args, expect in (((out, typo), f"{typo}: not a run directory (no run.json)"),
                         ((out, tmp_path), f"{tmp_path}: not a run directory (no run.json)"),
                         ((out,), "compare: expected two or more run directories, got 1")):
        r = seedsim("compare", *args, "-o", tmp_path / "cmp")
        assert r.returncode == 2, (args, r.stderr)
        assert r.stderr.strip().splitlines() == [f"seedsim: error: {expect}"], r.stderr
        assert not (tmp_path / "cmp").exists()
    for args, expect in ((("--formats", "avi"), "unknown animation format 'avi'"),
                         (("--fps", 0), "--fps 0: expected a frame rate > 0"),
                         (("--fps", -5), "--fps -5: expected a frame rate > 0")):
        r = seedsim("report", out, *args)
        assert r.returncode == 2, (args, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and expect in lines[0], r.stderr
        assert not (out / "report.html").exists()


def test_a_negative_speed_beside_a_direction_is_refused(tmp_path):
    scene = tiny_scene(tmp_path, rpm=-30.0)  # with direction = "cw": which way would it turn?
    r = seedsim("run", scene, "-q", "--no-output")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "parts.wheel.motion.rpm: expected a speed >= 0, got -30" in lines[0]
    assert 'direction = "ccw" | "cw"' in lines[0]


def test_a_feed_region_that_is_also_a_wall_is_a_warning(tmp_path):
    scene = tiny_scene(tmp_path)
    scene.write_text(scene.read_text().replace('layers = ["HOUSING", "HOPPER", "BRUSH"]',
                                               'layers = ["HOUSING", "HOPPER", "BRUSH", "FILL"]'))
    out = tmp_path / "run"
    r = seedsim("run", scene, "-o", out, "-q", "--max-steps", 20, "--no-report")
    assert r.returncode == 0, r.stderr
    msg = (f"{scene.name}: feeds[0].region: layer FILL is also a wall of part casing: its seeds "
           f"start inside that closed wall loop")
    warned = [line for line in r.stderr.splitlines() if msg in line]
    assert len(warned) == 1 and warned[0].startswith("seedsim: warning: "), r.stderr
    assert [w for w in json.loads((out / "run.json").read_text())["warnings"] if msg in w]


def test_an_animation_cut_off_leaves_no_file_behind(tmp_path, monkeypatch):
    """Rendering stopped part way (Ctrl-C while the report is built) leaves neither a truncated
    animation.gif nor its partial file; a whole rendering leaves only the finished files."""
    from reports import animate

    out = tmp_path / "run"
    r = seedsim("run", tiny_scene(tmp_path), "-o", out, "-q", "--no-report")
    assert r.returncode == 0, r.stderr
    done = animate.write_animations(out, formats=("gif", "mp4"), size=(160, 120))
    assert done["gif"] == out / "animation.gif" and done["mp4"] == out / "animation.mp4"
    assert done["frames"] > 3 and done["gif"].stat().st_size > 1000
    assert sorted(p.name for p in out.glob("animation*")) == ["animation.gif", "animation.mp4"]
    for p in out.glob("animation*"):
        p.unlink()

    calls = [0]
    render = animate.Animator.render

    def stop_at_the_fourth_frame(self, frame):
        calls[0] += 1
        if calls[0] == 4:
            raise KeyboardInterrupt
        return render(self, frame)

    monkeypatch.setattr(animate.Animator, "render", stop_at_the_fourth_frame)
    with pytest.raises(KeyboardInterrupt):
        animate.write_animations(out, formats=("gif", "mp4"), size=(160, 120))
    assert calls[0] == 4
    assert list(out.glob("animation*")) == []


def test_the_report_standard_comes_from_the_scene_or_the_command(tmp_path):
    """`[report] standard` (and `direction`, `flow_window`) were read from run.json but could not
    be set: every report was judged by JB/T 10293."""
    out = tmp_path / "run"
    r = seedsim("run", tiny_scene(tmp_path), "-o", out, "-q", "--max-steps", 50,
                "--set", 'report.standard="NY/T 1628"', "--set", 'report.direction="both"',
                "--set", "report.flow_window=0.05", "--set", "report.formats=[]")
    assert r.returncode == 0, r.stderr
    rep = json.loads((out / "run.json").read_text())["report"]
    assert (rep["standard"], rep["direction"], rep["flow_window"], rep["formats"]) == \
        ("NY/T 1628", "both", 0.05, [])
    stats = json.loads((out / "stats.json").read_text())
    assert stats["thresholds"]["standard"] == "NY/T 1628-2008"
    assert stats["sensor"]["direction_rule"] == "both directions"
    assert not list(out.glob("animation*"))  # formats = []: no animation, as the scene says
    r = seedsim("report", out, "--standard", "GB/T 6973")
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "stats.json").read_text())["thresholds"]["standard"] == "GB/T 6973-2005"

    for args, names in ((("run", tiny_scene(tmp_path), "-q", "--no-output", "--set",
                          'report.standard="ISO 9999"'), "tiny.toml: report.standard"),
                        (("report", out, "--standard", "ISO 9999"), "seedsim: error: --standard: ")):
        r = seedsim(*args)
        assert r.returncode == 2, r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "unknown standard 'ISO 9999' (known: JB/T 10293" in lines[0]
        assert names in lines[0], r.stderr


@pytest.mark.parametrize("args, expect", [
    (("run", "x.toml", "--max-steps", 0),
     "seedsim run: Invalid value for '--max-steps': Input should be greater than or equal to 1"),
    (("bench", "contact", "--pairs", 0),
     "seedsim bench contact: Invalid value for '--pairs': Input should be greater than or equal"),
    (("bench", "speed", "--threads", 0), "seedsim bench speed: Invalid value for '--threads'"),
    (("inspect",), "seedsim inspect: Missing argument 'drawing'"),
    (("sweep", "x.sweep.toml", "--max-steps", 0),
     "seedsim sweep: Invalid value for '--max-steps': Input should be greater than or equal to 1"),
    (("report", "x", "--size", "100000x100000"), "--size 100000x100000: expected 16x16 to 7680x4320 pixels"),
    (("run", "--bogus"), "seedsim run: No such option: --bogus"),
    (("run", "x.toml", "--no-output", "-o", "r"), "--no-output and --out r: choose one (--no-output keeps nothing)"),
    (("nosuchcommand",), "seedsim: No such command 'nosuchcommand'"),
])
def test_command_line_mistakes_are_one_line(args, expect):
    r = seedsim(*args)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"seedsim: error: {expect}"), r.stderr


def test_export_and_sweep_refuse_before_they_write(tmp_path):
    missing = tmp_path / "no_such_run"
    r = seedsim("export", missing, "--csv")
    assert r.returncode == 2
    assert r.stderr.strip() == f"seedsim: error: {missing}: not a run directory (no run.json)"
    assert not missing.exists()

    tiny_scene(tmp_path)
    sw = tmp_path / "s.sweep.toml"
    sw.write_text('[sweep]\nbase = "tiny.toml"\n[sweep.grid]\n"parts.wheel.motion.rpm" = [20.0]\n')
    r = seedsim("sweep", sw, "-o", tmp_path / "sw", "--scheduler", "notanaddress")
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        "seedsim: error: --scheduler notanaddress: cannot connect to a Dask scheduler"), r.stderr
    assert not (tmp_path / "sw").exists()  # nothing written for a sweep that could not start


def test_a_file_given_to_the_wrong_command_names_the_right_one():
    """A sweep file to `run`, a scene to `sweep` and a scene to `inspect` used to fail on the first
    unexpected key ("sweep: unknown key; did you mean "seeds"?", "not a DXF file"); each now says what
    the file is and which command reads it."""
    scene = SAMPLES / "inner_cell_maize.toml"
    sweep = SAMPLES / "fig11_shapes.sweep.toml"
    for args, expect in (
            (("run", sweep, "--no-output", "-q"),
             f"{sweep}: a sweep file ([sweep] and [[variants]]), not a scene: run it with `seedsim sweep {sweep}`"),
            (("sweep", scene), f"{scene}: a scene file, not a sweep ([sweep] and [[variants]]): "
                               f"run it with `seedsim run {scene}`"),
            (("inspect", scene), f"{scene}: a scene file, not a DXF drawing: inspect its drawing with "
                                 f"`seedsim inspect {SAMPLES / 'inner_cell_meter_maize.dxf'}`"),
            (("inspect", sweep), f"{sweep}: a TOML file, not a DXF drawing (inspect reads .dxf drawings)")):
        r = seedsim(*args)
        assert r.returncode == 2, r.stderr
        assert r.stderr.strip() == f"seedsim: error: {expect}", r.stderr


def test_paths_the_file_system_refuses_are_one_line(tmp_path):
    """An --out below a file, a picture name that is not a .png and an absurd animation size were
    tracebacks (NotADirectoryError with its errno, matplotlib's format list, std::bad_alloc)."""
    (tmp_path / "afile").write_text("x")
    cases = (
        (("run", tiny_scene(tmp_path), "-q", "--no-report", "-o", tmp_path / "afile" / "run"),
         f"{tmp_path / 'afile' / 'run'}: Not a directory"),
        (("inspect", DXF, "--png", tmp_path / "meter.jpgg"),
         f"--png {tmp_path / 'meter.jpgg'}: expected the name of a .png file to write"),
        (("inspect", DXF, "--png", tmp_path / "meter"),
         f"--png {tmp_path / 'meter'}: expected the name of a .png file to write"),
        (("bench", "contact", "--pairs", 4, "--plot", tmp_path / "t.foo"),
         f"--plot {tmp_path / 't.foo'}: expected the name of a .png file to write"),
    )
    for args, expect in cases:
        r = seedsim(*args)
        assert r.returncode == 2, r.stderr
        assert r.stderr.strip() == f"seedsim: error: {expect}", r.stderr
    assert not (tmp_path / "meter.jpgg").exists() and not (tmp_path / "meter.png").exists()


def test_a_run_of_absurdly_many_steps_is_taken_for_a_unit_mistake(tmp_path):
    """A seed size typed 1e-9 instead of 1e-3, or dt_safety 1e-9, made dt ~1e-12 s: a run of 1e11+
    steps whose progress bar showed only -:--:--. Refused unless --max-steps bounds it."""
    scene = tiny_scene(tmp_path, duration=3.0)
    r = seedsim("run", scene, "-q", "--no-output", "--set", "run.dt_safety=1e-9")
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"seedsim: error: {scene}: run.duration = 3 s at dt = "), r.stderr
    assert "(more than 1e+09): a seed size, stiffness or run.dt_safety is likely in the wrong unit" in lines[0]
    r = seedsim("run", scene, "-q", "--no-output", "--no-report", "--set", "run.dt_safety=1e-9", "--max-steps", 3)
    assert r.returncode == 0, r.stderr


def test_a_damaged_run_is_named_by_resume_before_anything_changes(tmp_path):
    """`run --resume` on a cut-off run.json, a run.json that is not an object, or an empty
    trajectory.h5 gave tracebacks (and the last rewrote the trajectory as a new, empty file);
    `report` on the last exited 0 with nothing on stderr."""
    import shutil

    base = tmp_path / "base"
    r = seedsim("run", tiny_scene(tmp_path), "-q", "--no-report", "-o", base, "--max-steps", 20)
    assert r.returncode == 0, r.stderr
    meta = json.loads((base / "run.json").read_text())
    meta["status"] = "interrupted"  # as a run stopped by Ctrl-C leaves it
    (base / "run.json").write_text(json.dumps(meta))
    damage = {
        "cut": ("run.json", '{"format": "seedsim-run", ', "run.json: corrupt JSON (Expecting property name"),
        "list": ("run.json", "[]", "run.json: expected a JSON object, got list"),
        "empty": ("trajectory.h5", "", "trajectory.h5: unreadable HDF5 file"),
    }
    for name, (file, text, expect) in damage.items():
        d = tmp_path / name
        shutil.copytree(base, d)
        (d / file).write_text(text)
        r = seedsim("run", "--resume", d, "-q", "--no-report")
        assert r.returncode == 2, r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"seedsim: error: {d / file.split('/')[0]}"), r.stderr
        assert expect in lines[0], r.stderr
        assert (d / file).read_text() == text  # nothing rewritten
    # `report` still builds the page around a damaged trajectory (it says what is missing), but
    # no longer in silence: one warning per part it could not build
    r = seedsim("report", tmp_path / "empty", "--formats", "gif")
    assert r.returncode == 0, r.stderr
    warned = r.stderr.strip().splitlines()
    assert [w.split(": ")[3] for w in warned] == ["statistics not built", "animation not built"], r.stderr
    assert all(w.startswith("seedsim: warning: report: ") and "trajectory.h5: unreadable HDF5 file" in w
               for w in warned), r.stderr


def test_a_live_run_is_neither_overwritten_nor_resumed(tmp_path):
    """`run --overwrite` on the directory of a run still writing it replaced its files under it
    (exit 0; the live run's frames were lost). A run directory whose run.json says "running" for
    a live process is now refused; once that process is gone, the same command replaces it."""
    import subprocess
    import sys

    scene = tiny_scene(tmp_path)
    out = tmp_path / "live"
    r = seedsim("run", scene, "-q", "--no-report", "-o", out, "--max-steps", 20)
    assert r.returncode == 0, r.stderr
    meta = json.loads((out / "run.json").read_text())
    assert meta["machine"]["pid"] > 0 and meta["machine"]["host"]
    writer = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
    try:
        meta["status"] = "running"
        meta["machine"]["pid"] = writer.pid  # a live process holds the run, as `seedsim run` does
        (out / "run.json").write_text(json.dumps(meta))
        for args in (("run", scene, "-o", out, "--overwrite"), ("run", "--resume", out)):
            r = seedsim(*args, "-q", "--no-report", "--max-steps", 5)
            assert r.returncode == 2, r.stderr
            assert r.stderr.strip().startswith(f"seedsim: error: {out}: a run is still writing it"), r.stderr
        assert json.loads((out / "run.json").read_text())["machine"]["pid"] == writer.pid
    finally:
        writer.kill()
        writer.wait()
    r = seedsim("run", scene, "-o", out, "--overwrite", "-q", "--no-report", "--max-steps", 5)
    assert r.returncode == 0, r.stderr  # the writer is gone: a stale "running" is replaced


def test_the_readme_scene_runs_as_written(tmp_path):
    """The README's scene (section 2) is what a designer copies first: it must run."""
    import re

    text = (SAMPLES.parent / "README.md").read_text()
    block = re.search(r"```toml\n(.*?)```", text, re.S).group(1)
    assert 'file = "inner_cell_meter.dxf"' in block
    scene = tmp_path / "readme.toml"
    scene.write_text(block.replace('file = "inner_cell_meter.dxf"',
                                   f'file = "{(SAMPLES / "inner_cell_meter.dxf").as_posix()}"'))
    r = seedsim("run", scene, "-q", "--no-output", "--max-steps", 5)
    assert r.returncode == 0, r.stderr


def test_nothing_of_the_users_is_ever_deleted(tmp_path):
    """--resume with --no-output used to delete the run directory's parent folder (every run and
    file beside it), and --overwrite any folder named by -o. Now both are refused in one line and
    every file stays; --overwrite still replaces a run directory."""
    runs = tmp_path / "runs"
    runs.mkdir()
    (runs / "my_notes.txt").write_text("field trial notes")
    scene = tiny_scene(tmp_path, duration=0.004)
    run = runs / "first"
    r = seedsim("run", scene, "-o", run, "-q", "--no-report")
    assert r.returncode == 0, r.stderr
    meta = json.loads((run / "run.json").read_text())
    meta["status"] = "interrupted"  # as a Ctrl-C leaves it (its checkpoint is on disk)
    (run / "run.json").write_text(json.dumps(meta))
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))

    for extra, named in ((["--no-output"], "--no-output"), (["--duration", "0.5"], "--duration"),
                         (["--set", "parts.wheel.motion.rpm=60"], "--set"), ([str(scene)], "SCENE file")):
        r = seedsim("run", "--resume", run, *extra, "-q")
        assert r.returncode == 2, (extra, r.stdout, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"seedsim: error: --resume {run}: ") and named in lines[0]
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before

    # --overwrite of a folder that is not a run directory (here: the one holding the scene)
    r = seedsim("run", scene, "-o", tmp_path, "--overwrite", "-q", "--no-report")
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip() == (f"seedsim: error: {tmp_path}: not a run directory (no run.json); "
                                "--overwrite replaces only a run directory: choose another --out")
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before
    # -o naming a file
    r = seedsim("run", scene, "-o", runs / "my_notes.txt", "-q", "--no-report")
    assert r.returncode == 2 and r.stderr.strip() == (
        f"seedsim: error: {runs / 'my_notes.txt'}: --out is a file, not a directory")
    # a run directory is replaced
    r = seedsim("run", scene, "-o", run, "--overwrite", "-q", "--no-report")
    assert r.returncode == 0, r.stderr
    assert json.loads((run / "run.json").read_text())["status"] == "finished"
    assert (runs / "my_notes.txt").read_text() == "field trial notes"
    # --no-output removes only its own temporary directory
    r = seedsim("run", scene, "--no-output", "-q", "--no-report")
    assert r.returncode == 0, r.stderr
    assert (runs / "my_notes.txt").exists() and (run / "run.json").exists()


def test_a_run_stopped_by_max_steps_resumes_to_the_full_run(tmp_path):
    """A run cut short by --max-steps says "finished" (its steps were all asked for), but its
    checkpoint is at the stop: `run --resume` continued nothing ("already finished"). It now runs
    on to the duration, to the result of the run made in one go; a run at its end is still refused."""
    from test_cli_pipeline import _final_state

    scene = tiny_scene(tmp_path, count=8, duration=0.01)
    ref, cut = tmp_path / "ref", tmp_path / "cut"
    assert seedsim("run", scene, "-o", ref, "-q", "--no-report").returncode == 0
    r = seedsim("run", scene, "-o", cut, "--no-report", "--max-steps", 50)
    assert r.returncode == 0, r.stderr
    assert json.loads((cut / "run.json").read_text())["steps"] == 50
    assert f"(--max-steps); continue with: seedsim run --resume {cut}" in r.stdout, r.stdout
    assert f"run directory: {cut}  (stopped by --max-steps at t = " in r.stdout, r.stdout
    r = seedsim("run", "--resume", cut, "-q", "--no-report")
    assert r.returncode == 0, r.stderr
    meta, full = (json.loads((d / "run.json").read_text()) for d in (cut, ref))
    assert meta["status"] == "finished" and meta["segments"] == 2
    assert meta["steps"] == full["steps"] and meta["t_end"] == full["t_end"]
    a, _ = _final_state(ref)
    b, _ = _final_state(cut)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    r = seedsim("run", "--resume", cut, "-q", "--no-report")
    assert r.returncode == 2 and "already finished; nothing to resume" in r.stderr, r.stderr


def test_seeds_that_leave_the_domain_are_named_after_the_run(tmp_path):
    """Seeds lost through a gap in the walls (here: a domain box cut off below the hopper, seeds
    thrown down into it) left the run without a word; the summary now counts them."""
    out = tmp_path / "leak"
    r = seedsim("run", tiny_scene(tmp_path, count=8, duration=0.01), "-o", out, "--no-report",
                "--set", "domain.box=[-0.15,0.07,0.15,0.39]", "--set", "feeds.0.velocity=[0.0,-3.0]")
    assert r.returncode == 0, r.stderr
    counters = json.loads((out / "run.json").read_text())["counters"]
    assert counters["left_domain"] > 0
    said = [ln for ln in r.stdout.splitlines() if "left the domain" in ln]
    assert said == [f"{counters['left_domain']} of 8 seed(s) left the domain without being counted "
                    "(run.json counters.left_domain): a gap in the walls, or seeds too fast"], r.stdout


def test_seeds_a_feed_could_not_place_are_named_after_the_run(tmp_path):
    """A rate feed faster than its region can take delivered a fraction of its seeds with no word
    (31 of 200 in a designer's scene): each waits for its place to clear. The shortfall is now a
    warning after the run, in run.json's warnings (so in the report) too."""
    out = tmp_path / "few"
    r = seedsim("run", tiny_scene(tmp_path, count=8, duration=0.01), "-o", out, "--no-report",
                "--set", "feeds.0.rate=5000", "--set", "feeds.0.region=[-0.01,0.2,0.01,0.215]")
    assert r.returncode == 0, r.stderr
    meta = json.loads((out / "run.json").read_text())
    born = meta["counters"]["born"]
    assert 0 < born < 8
    said = [ln for ln in r.stderr.splitlines() if "were not born" in ln]
    assert len(said) == 1 and f": {8 - born} of the 8 seeds due by t = 0.01 s were not born" in said[0], r.stderr
    assert said[0].removeprefix("seedsim: warning: ") in meta["warnings"]


def test_a_shortfall_made_good_after_a_resume_is_no_longer_warned_about(tmp_path):
    """A run stopped by --max-steps while its rate feed still waited for places warned that seeds
    were not born; resumed to the end, where all of them were, run.json kept the old warning (and
    so did the report). The resumed run's warnings are now those of the uninterrupted run."""
    out = tmp_path / "few"
    scene = tiny_scene(tmp_path, count=8, duration=0.1)
    sets = ("--set", "feeds.0.rate=5000", "--set", "feeds.0.region=[-0.012,0.19,0.012,0.22]")
    r = seedsim("run", scene, "-o", out, "--no-report", *sets, "--max-steps", 300)
    meta = json.loads((out / "run.json").read_text())
    assert r.returncode == 0 and meta["counters"]["born"] < 8, r.stderr
    assert [w for w in meta["warnings"] if "were not born" in w], meta["warnings"]
    r = seedsim("run", "--resume", out, "--no-report")
    meta = json.loads((out / "run.json").read_text())
    assert r.returncode == 0 and meta["counters"]["born"] == 8, r.stderr
    assert "were not born" not in r.stderr
    assert not [w for w in meta["warnings"] if "were not born" in w], meta["warnings"]
    whole = tmp_path / "whole"
    assert seedsim("run", scene, "-o", whole, "--no-report", *sets).returncode == 0
    assert json.loads((whole / "run.json").read_text())["warnings"] == meta["warnings"]


def test_run_and_report_print_the_seeding_figures(tmp_path):
    """`run` and `report` printed no figure: the seed count and the indices were only in
    stats.json and the page. Now one line gives them and the standard's verdict, the same
    numbers as stats.json."""
    from reports.synthetic import write_synthetic_run

    run = tmp_path / "syn"
    write_synthetic_run(run, n_seeds=40, n_frames=20, dt_frame=0.05)
    r = seedsim("report", run, "--formats", "gif", "--size", "160x120")
    assert r.returncode == 0, r.stderr
    st = json.loads((run / "stats.json").read_text())
    names = {"quality_of_feed_index": "quality of feed", "multiples_index": "multiples",
             "miss_index": "miss", "gbt6973.cv_qualified": "cv qualified", "precision": "precision"}
    failed = [names[c["index"]] for c in st["checks"] if c["pass"] is False]
    unknown = [names[c["index"]] for c in st["checks"] if c["pass"] is None]
    verdict = f"fails on {', '.join(failed)}" if failed else "passes"
    verdict += f"; {', '.join(unknown)} n/a" if unknown else ""
    # the synthetic run's frames go on after its last seed has fallen through (under 5 cell
    # periods: not a stop)
    if st["tail_gap_s"]:
        verdict += f"; no seed in the last {st['tail_gap_s']:.3g} s: the meter stopped delivering"
    assert st["n_spacings"] >= 20  # no "only N spacings"
    cv = st["gbt6973"]["cv_qualified"]
    assert r.stdout.splitlines()[0] == (
        f"seeding: {st['n_events']} seeds counted, QFI {st['quality_of_feed_index']:.1f} %, miss "
        f"{st['miss_index']:.1f} %, multiples {st['multiples_index']:.1f} %, CV of qualified "
        f"spacings {'n/a' if cv is None else f'{cv:.1f} %'} ({st['thresholds']['standard']}: "
        f"{verdict})"), r.stdout
    assert st["n_events"] > 10


def test_the_seeding_line_shows_a_check_not_made_as_n_a_and_too_few_seeds_as_such(tmp_path):
    """A check that could not be made (stats.json "pass": null, "n/a" on the page) was printed as
    a failure, and with 0-2 seeds counted the line vanished without a word."""
    from reports.stats import compute_stats
    from seedsim.pipeline import seeding_summary

    # spacings 1, 1.1 and 3 Xr: two singles and a miss (33 %), so JB/T 10293 fails on miss
    t = 0.1 * np.array([0.0, 1.0, 2.1, 5.1])
    ev = {"time": t, "sensor": np.zeros(4, int), "direction": np.ones(4, int)}
    st = compute_stats(ev, forward_speed_kmh=3.6, cells=10, wheel_rpm=60.0)
    st["checks"][-1]["pass"] = None  # as evaluate() leaves a check it cannot make
    na = st["checks"][-1]["index"].split(".")[-1].replace("_index", "").replace("_", " ")
    (tmp_path / "stats.json").write_text(json.dumps(st))
    line = seeding_summary(tmp_path)
    failed = [c for c in st["checks"] if c["pass"] is False]
    assert failed and na not in line.split("fails on ")[1].split(";")[0], line
    assert line.endswith(f"; {na} n/a; only 3 spacings, one seed moves an index ~33 points)"), line
    assert [n for n in st["notes"] if n.startswith(
        "only 3 spacings: one seed more or less moves each index by about 33 points")], st["notes"]

    # a standard none of whose limits could be checked does not "pass": DB32/T 1026's one limit
    # is the flow CV, which these 4 seeds do not give
    st = compute_stats(ev, forward_speed_kmh=3.6, cells=10, wheel_rpm=60.0, standard="DB32/T 1026")
    assert [c["pass"] for c in st["checks"]] == [None] and st["checks"][0]["index"] == "flow.cv"
    (tmp_path / "stats.json").write_text(json.dumps(st))
    assert seeding_summary(tmp_path).endswith(
        f"({st['thresholds']['standard']}: not judged; flow cv n/a; only 3 spacings, one seed "
        f"moves an index ~33 points)")

    for times in ([], [0.3], [0.3, 0.4]):
        ev = {"time": np.array(times), "sensor": np.zeros(len(times), int),
              "direction": np.ones(len(times), int)}
        st = compute_stats(ev, forward_speed_kmh=3.6, cells=10, wheel_rpm=60.0)
        (tmp_path / "stats.json").write_text(json.dumps(st))
        n = len(times)
        assert seeding_summary(tmp_path) == (
            f"seeding: {n} seed{'' if n == 1 else 's'} counted: {st['status']}")


def test_compare_takes_one_standard_for_all_and_marks_a_run_cut_short(tmp_path):
    """`compare` had no --standard (a run re-reported under NY/T 1628 was still compared under
    JB/T 10293, silently), and a run stopped by --max-steps read "finished" in the table."""
    from reports.synthetic import write_synthetic_run

    for k, name in enumerate(("a", "b")):
        write_synthetic_run(tmp_path / name, n_seeds=12 + 2 * k, n_frames=15, dt_frame=0.02)
    meta = json.loads((tmp_path / "b" / "run.json").read_text())
    meta["duration"] = 3.0  # it ran to t_end = 0.28 s of 3 s: a --max-steps stop
    (tmp_path / "b" / "run.json").write_text(json.dumps(meta))
    write_synthetic_run(tmp_path / "c", n_seeds=12, n_frames=15, dt_frame=0.02)
    meta = json.loads((tmp_path / "c" / "run.json").read_text())
    meta.update(status="failed", message="seed 3: overlap with wall 81 (LINE 4C on layer BELT) "
                                         "deeper than 20% of its smaller semi-axis")
    (tmp_path / "c" / "run.json").write_text(json.dumps(meta))

    r = seedsim("compare", tmp_path / "a", tmp_path / "b", tmp_path / "c", "-o", tmp_path / "cmp",
                "--standard", "NY/T 1628")
    assert r.returncode == 0, r.stderr
    data = json.loads((tmp_path / "cmp" / "comparison.json").read_text())
    assert [row["standard"] for row in data["runs"]] == ["NY/T 1628-2008"] * 3
    assert "stopped_at_s" not in data["runs"][0]
    assert data["runs"][1]["stopped_at_s"] == pytest.approx(0.28)
    assert data["runs"][1]["duration_s"] == 3.0
    html = (tmp_path / "cmp" / "comparison.html").read_text()
    assert "stopped at 0.28 s of 3 s (--max-steps)" in html
    # the table said "failed" and never why
    assert [row.get("message") for row in data["runs"]] == [None, None, meta["message"]]
    assert ("<li>c (failed): seed 3: overlap with wall 81 (LINE 4C on layer BELT) deeper than 20% "
            "of its smaller semi-axis</li>") in html

    r = seedsim("compare", tmp_path / "a", tmp_path / "b", "-o", tmp_path / "cmp2",
                "--standard", "ISO 9999")
    assert r.returncode == 2 and r.stderr.startswith("seedsim: error: --standard: "), r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "cmp2").exists()


@pytest.mark.parametrize("name, folder", [("../escape", "escape"), (".hidden", "hidden"),
                                          ("rpm 30", "rpm_30"), ("..", "variant")])
def test_a_variant_name_never_becomes_a_hidden_folder(name, folder):
    from seedsim.sweep import _slug

    assert _slug(name) == folder


def test_quiet_run_still_says_where_the_run_went(tmp_path):
    """`run -q` printed nothing, and a second run went to runs/<scene>-2 without a word."""
    scene = tiny_scene(tmp_path, count=4, duration=0.002)
    r = seedsim("run", scene, "-q", "--no-report", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r2 = seedsim("run", scene, "-q", "--no-report", cwd=tmp_path)
    assert r.stdout.splitlines() == ["run directory: runs/tiny"], r.stdout
    assert r2.stdout.splitlines() == ["run directory: runs/tiny-2"], r2.stdout


def test_a_report_in_one_format_takes_the_older_animation_of_the_other_away(tmp_path):
    """`report --formats gif` after a report with an mp4 left that mp4 beside the new GIF, an
    animation of the run as it was reported before; now only the formats asked for are there."""
    from reports.synthetic import write_synthetic_run

    run = tmp_path / "syn"
    write_synthetic_run(run, n_seeds=6, n_frames=6, dt_frame=0.05)
    assert seedsim("report", run, "--formats", "mp4,gif", "--size", "64x48").returncode == 0
    assert (run / "animation.mp4").is_file() and (run / "animation.gif").is_file()
    r = seedsim("report", run, "--formats", "gif", "--size", "64x48")
    assert r.returncode == 0, r.stderr
    assert (run / "animation.gif").is_file() and not (run / "animation.mp4").exists()
    html = (run / "report.html").read_text(encoding="utf-8")
    assert "animation.mp4" not in html
