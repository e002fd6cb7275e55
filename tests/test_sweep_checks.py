"""`seedsim sweep` checks: a finished or interrupted variant is reused only while its model is the
one the sweep would run now; a mistake in a variant stops the sweep before anything runs; -j must
be a whole number >= 1.

Everything goes through the `seedsim` command on real local processes with a tiny scene (the
outer-cell sample meter, 8 seeds, 10 ms), as in tests/test_cli_pipeline.py; nothing is mocked.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from test_cli_pipeline import seedsim
from test_cli_pipeline import tiny_scene as _tiny


def tiny_scene(tmp_path: Path, *, count=8, duration=0.01) -> Path:
    """The outer-cell sample meter (`test_cli_pipeline.tiny_scene`) as tiny.toml: 8 seeds, 10 ms."""
    return _tiny(tmp_path, count=count, duration=duration)


def rpm_sweep(tmp_path: Path, rpm40=40.0, seeds="seeds = [1]") -> Path:
    """A sweep of two variants of the tiny scene: ``rpm20``, and ``rpm40`` at ``rpm40`` rpm."""
    sw = tmp_path / "rpm.sweep.toml"
    sw.write_text(f"""
[sweep]
base = "tiny.toml"
{seeds}

[[variants]]
name = "rpm20"
set = {{ "parts.wheel.motion.rpm" = 20.0 }}

[[variants]]
name = "rpm40"
set = {{ "parts.wheel.motion.rpm" = {rpm40} }}
""")
    return sw


def results(out: Path) -> dict:
    return {v["name"]: v for v in json.loads((out / "sweep_results.json").read_text())}


def run_json(run_dir: Path) -> dict:
    return json.loads((run_dir / "run.json").read_text())


# ------------------------------------------------------------------------- 1. stale results
def test_an_edited_variant_is_rerun_and_an_unchanged_one_is_not(tmp_path):
    tiny_scene(tmp_path)
    sw = rpm_sweep(tmp_path)
    out = tmp_path / "sw"
    r = seedsim("sweep", sw, "-o", out, "-j", 2, "--no-report")
    assert r.returncode == 0, r.stdout + r.stderr
    kept, edited = out / "rpm20.seed1", out / "rpm40.seed1"
    kept_bytes = (kept / "run.json").read_bytes()
    kept_mtime = (kept / "run.json").stat().st_mtime_ns
    kept_h5 = (kept / "trajectory.h5").stat().st_mtime_ns
    old_sha = run_json(edited)["model_sha256"]
    (edited / "marker").write_text("a new run replaces the old run directory")
    assert run_json(edited)["scene"]["parts"]["wheel"]["motion"]["rpm"] == 40.0

    rpm_sweep(tmp_path, rpm40=42.0)
    r = seedsim("sweep", sw, "-o", out, "-j", 2, "--no-report")
    assert r.returncode == 0, r.stdout + r.stderr
    res = results(out)
    why = ("the variant's settings changed since it ran (parts.wheel.motion.rpm: 40.0 -> 42.0); "
           "rerun")
    assert res["rpm40.seed1"]["status"] == "finished" and res["rpm40.seed1"]["message"] == why
    assert f"rpm40.seed1: finished {why}" in r.stdout, r.stdout
    meta = run_json(edited)  # a new run of the new setting, not the old one's directory
    assert meta["status"] == "finished" and meta["model_sha256"] != old_sha
    assert meta["scene"]["parts"]["wheel"]["motion"]["rpm"] == 42.0
    assert meta["overrides"]["parts.wheel.motion.rpm"] == 42.0
    assert meta["report"]["wheel_rpm"] == 42.0
    assert meta["t_end"] == pytest.approx(0.01, abs=1e-4) and not (edited / "marker").exists()
    # the unchanged variant was not rerun: its run directory is untouched
    assert res["rpm20.seed1"]["message"] == "already finished; not rerun"
    assert (kept / "run.json").read_bytes() == kept_bytes
    assert (kept / "run.json").stat().st_mtime_ns == kept_mtime
    assert (kept / "trajectory.h5").stat().st_mtime_ns == kept_h5
    # the comparison is of the runs now on disk
    cmp = json.loads((out / "comparison" / "comparison.json").read_text())
    assert len(cmp["runs"]) == 2


def test_an_edited_base_scene_reruns_every_variant(tmp_path):
    scene = tiny_scene(tmp_path, count=8)
    sw = rpm_sweep(tmp_path)
    out = tmp_path / "sw"
    r = seedsim("sweep", sw, "-o", out, "-j", 2, "--no-report")
    assert r.returncode == 0, r.stdout + r.stderr
    assert all(run_json(out / n)["n_seeds"] == 8 for n in ("rpm20.seed1", "rpm40.seed1"))

    scene.write_text(scene.read_text().replace("count = 8", "count = 6"))
    r = seedsim("sweep", sw, "-o", out, "-j", 2, "--no-report")
    assert r.returncode == 0, r.stdout + r.stderr
    for name, v in results(out).items():
        assert v["status"] == "finished"
        assert v["message"] == "the scene changed since it ran (feeds.0.count: 8 -> 6); rerun", v
        meta = run_json(out / name)
        assert meta["n_seeds"] == 6 and meta["counters"]["born"] == 6
        assert meta["scene"]["feeds"][0]["count"] == 6


def test_a_changed_report_setting_reports_a_kept_run_again_without_rerunning_it(tmp_path):
    """The forward speed is not in the model: the finished run is kept (its trajectory untouched),
    run.json takes the new speed, the report and the comparison are recomputed with it (the
    theoretical spacing Xr = v / (rpm/60 cells) halves with the speed)."""
    tiny_scene(tmp_path)
    sw = rpm_sweep(tmp_path, seeds="")
    out = tmp_path / "sw"
    r = seedsim("sweep", sw, "-o", out, "-j", 1)
    assert r.returncode == 0, r.stdout + r.stderr
    run = out / "rpm20"
    h5 = (run / "trajectory.h5").stat().st_mtime_ns
    xr_before = json.loads((run / "stats.json").read_text())["xr_m"]
    cmp_before = {row["label"]: row for row in
                  json.loads((out / "comparison" / "comparison.json").read_text())["runs"]}
    sw.write_text(sw.read_text().replace('{ "parts.wheel.motion.rpm" = 20.0 }',
                                         '{ "parts.wheel.motion.rpm" = 20.0, "report.forward_speed_kmh" = 4.0 }'))
    # first without reports: the old ones go (they were made at 8 km/h), run.json takes 4 km/h
    r = seedsim("sweep", sw, "-o", out, "-j", 1, "--no-report")
    assert r.returncode == 0, r.stdout + r.stderr
    assert results(out)["rpm20"]["message"] == ("already finished; not rerun; report settings changed "
                                                "(report.forward_speed_kmh: 8.0 -> 4.0), run.json updated")
    assert not (run / "stats.json").exists() and not (run / "report.html").exists()
    r = seedsim("sweep", sw, "-o", out, "-j", 1)
    assert r.returncode == 0, r.stdout + r.stderr
    res = results(out)
    assert res["rpm20"]["message"] == "already finished; not rerun; report written"
    assert res["rpm40"]["message"] == "already finished; not rerun"
    assert (run / "trajectory.h5").stat().st_mtime_ns == h5
    assert run_json(run)["report"]["forward_speed_kmh"] == 4.0
    # the resolved scene the page shows says 4 km/h too (it said 8 beside a table row of 4)
    assert run_json(run)["scene"]["report"]["forward_speed_kmh"] == 4.0
    assert json.loads((run / "stats.json").read_text())["xr_m"] == pytest.approx(0.5 * xr_before, rel=1e-12)
    cmp_after = {row["label"]: row for row in
                 json.loads((out / "comparison" / "comparison.json").read_text())["runs"]}
    assert cmp_after["rpm20"]["xr_m"] == pytest.approx(0.5 * cmp_before["rpm20"]["xr_m"], rel=1e-12)
    assert cmp_after["rpm40"]["xr_m"] == cmp_before["rpm40"]["xr_m"]


def test_variants_that_differ_only_in_report_settings_share_one_simulation(tmp_path):
    """A grid over the forward speed alone simulated the same model once per speed. The first
    variant of a model now runs and the others get a copy of its run, reported with their own
    settings: the same trajectory bytes, spacings scaled by the speed, and the run's own record of
    how long it took (copied, not a second simulation). A later sweep keeps all of them."""
    tiny_scene(tmp_path)
    sw = tmp_path / "speed.sweep.toml"
    sw.write_text("""
[sweep]
base = "tiny.toml"

[sweep.grid]
"report.forward_speed_kmh" = [4.0, 8.0, 4.0001]

[[variants]]
name = "rpm40"
set = { "parts.wheel.motion.rpm" = 40.0 }
""")
    out = tmp_path / "sw"
    r = seedsim("sweep", sw, "-o", out, "-j", 2, "--no-report")
    assert r.returncode == 0, r.stdout + r.stderr
    res = results(out)
    lead, copies = "forward_speed_kmh=4.0", ("forward_speed_kmh=8.0", "forward_speed_kmh=4.0001")
    assert res[lead]["status"] == res["rpm40"]["status"] == "finished"
    assert "copied" not in res[lead]["message"] + res["rpm40"]["message"]
    for name in copies:
        assert res[name]["status"] == "finished"
        assert res[name]["message"].startswith(
            f"the run of {lead!r} copied, not simulated again (the same model: the variants differ "
            f"only in [report] settings); report settings changed (report.forward_speed_kmh: 4.0 "
            f"-> "), res[name]["message"]
        meta, first = run_json(out / name), run_json(out / lead)
        assert meta["copied_from"] == lead and meta["model_sha256"] == first["model_sha256"]
        assert meta["wall_s"] == first["wall_s"] and meta["steps"] == first["steps"]
        assert meta["overrides"] == {"report.forward_speed_kmh": float(name.split("=")[1])}
        assert meta["report"]["forward_speed_kmh"] == meta["scene"]["report"]["forward_speed_kmh"]
        assert meta["report"]["forward_speed_kmh"] == float(name.split("=")[1])
        assert ((out / name / "trajectory.h5").read_bytes()
                == (out / lead / "trajectory.h5").read_bytes())
    rows = {row["label"]: row for row in
            json.loads((out / "comparison" / "comparison.json").read_text())["runs"]}
    assert rows[copies[0]]["xr_m"] == pytest.approx(2.0 * rows[lead]["xr_m"], rel=1e-12)
    r = seedsim("sweep", sw, "-o", out, "-j", 2, "--no-report")
    assert r.returncode == 0, r.stdout + r.stderr
    assert all(v["message"] == "already finished; not rerun" for v in results(out).values())


def test_a_run_cut_short_by_max_steps_is_rerun_by_a_full_sweep(tmp_path):
    """A smoke test of a sweep (--max-steps) leaves "finished" runs that stopped early; the full
    sweep after it must not take them for results."""
    tiny_scene(tmp_path)
    sw = rpm_sweep(tmp_path, seeds="")
    out = tmp_path / "sw"
    r = seedsim("sweep", sw, "-o", out, "-j", 1, "--no-report", "--max-steps", 100)
    assert r.returncode == 0, r.stdout + r.stderr
    short = run_json(out / "rpm20")
    assert short["status"] == "finished" and short["t_end"] < 0.009
    # the same smoke test again reuses them: they are what it asks for
    r = seedsim("sweep", sw, "-o", out, "-j", 1, "--no-report", "--max-steps", 100)
    assert r.returncode == 0, r.stdout + r.stderr
    assert all(v["message"] == "already finished; not rerun" for v in results(out).values())
    r = seedsim("sweep", sw, "-o", out, "-j", 1, "--no-report")
    assert r.returncode == 0, r.stdout + r.stderr
    for name, v in results(out).items():
        assert v["status"] == "finished"
        assert v["message"].startswith(f"it stopped at t = {short['t_end']:.6g} s (an earlier "
                                       "--max-steps); rerun"), v
        assert run_json(out / name)["t_end"] == pytest.approx(0.01, abs=1e-4)


def test_an_interrupted_variant_is_resumed_only_if_its_model_is_unchanged(tmp_path):
    """Both variants stop early (--max-steps: a checkpoint at their last frame, as a Ctrl-C leaves
    it); their run.json is then marked "interrupted", the state an interrupted sweep leaves. With
    rpm40 edited, the rerun resumes rpm20 from its checkpoint and runs rpm40 from the start with
    the new rpm in a new run directory (a resume would have continued the old model:
    run_scene(resume=DIR) takes the overrides recorded in the run directory)."""
    tiny_scene(tmp_path)
    sw = rpm_sweep(tmp_path, seeds="")
    out = tmp_path / "sw"
    r = seedsim("sweep", sw, "-o", out, "-j", 2, "--no-report", "--max-steps", 150)
    assert r.returncode == 0, r.stdout + r.stderr
    cut = {}
    for name in ("rpm20", "rpm40"):
        meta = run_json(out / name)
        assert meta["t_end"] < 0.009 and (out / name / "checkpoint.npz").exists()
        cut[name] = meta["t_end"]
        meta["status"] = "interrupted"
        (out / name / "run.json").write_text(json.dumps(meta, indent=2))
        (out / name / "marker").write_text("a resume keeps this; a new run replaces the directory")

    rpm_sweep(tmp_path, rpm40=42.0, seeds="")
    r = seedsim("sweep", sw, "-o", out, "-j", 2, "--no-report")
    assert r.returncode == 0, r.stdout + r.stderr
    res = results(out)
    assert res["rpm20"]["status"] == "finished" and res["rpm20"]["message"] == "resumed", res
    assert res["rpm40"]["status"] == "finished"
    assert res["rpm40"]["message"] == ("the variant's settings changed since it started "
                                       "(parts.wheel.motion.rpm: 40.0 -> 42.0); "
                                       "rerun from the start")
    resumed, rerun = run_json(out / "rpm20"), run_json(out / "rpm40")
    assert resumed["scene"]["parts"]["wheel"]["motion"]["rpm"] == 20.0
    assert rerun["scene"]["parts"]["wheel"]["motion"]["rpm"] == 42.0
    for meta in (resumed, rerun):
        assert meta["status"] == "finished" and meta["t_end"] == pytest.approx(0.01, abs=1e-4)
    # the resumed run carried on in its directory; the rerun replaced it
    assert (out / "rpm20" / "marker").exists() and not (out / "rpm40" / "marker").exists()


# --------------------------------------------------------------------- 2. variants checked first
@pytest.mark.parametrize("variant, message", [
    ('name = "badkey"\nset = { "parts.wheel.motion.rmp" = 40.0 }',
     "bad.sweep.toml: variants[1] (badkey).set: parts.wheel.motion.rmp: unknown key"),
    ('name = "fast"\nset = { "parts.wheel.motion.rpm" = "fast" }',
     'bad.sweep.toml: variants[1] (fast).set: parts.wheel.motion.rpm: expected a number, '
     'got "fast"'),
    ('name = "nofeed"\nset = { "feeds.3.count" = 5 }',
     'bad.sweep.toml: variants[1] (nofeed).set: "feeds.3.count": feeds has no item 3'),
    ('name = "gen"\n'
     'drawing = { generator = "outer_cell_wheel", params = { wheel_diamter = 80.0 } }',
     "bad.sweep.toml: variants[1] (gen).drawing.params.wheel_diamter: unknown parameter of "
     "generator 'outer_cell_wheel'; did you mean \"wheel_diameter\"?"),
    ('name = "gen"\n'
     'drawing = { generator = "outer_cell_wheel", params = { wheel_diameter = -80.0 } }',
     "bad.sweep.toml: variants[1] (gen).drawing.params: generator 'outer_cell_wheel' failed: "
     "ValueError:"),
    ('name = "std"\nset = { "report.standard" = "ISO 9999" }',
     "bad.sweep.toml: variants[1] (std): report.standard: unknown standard 'ISO 9999'"),
    ('name = "coarse"\nset = { "run.dt" = 1.0 }',
     "bad.sweep.toml: variants[1] (coarse): run.dt: 1 s is above the stable limit"),
    ('name = "crowded"\nset = { "feeds.0.count" = 50000 }',
     'bad.sweep.toml: variants[1] (crowded): feeds[0]: region "FILL" holds only'),
], ids=["unknown-key", "wrong-type", "no-such-item", "generator-param", "generator-value",
        "unknown-standard", "dt-above-limit", "feed-too-full"])
def test_a_mistake_in_a_variant_stops_the_sweep_before_any_run(tmp_path, variant, message):
    tiny_scene(tmp_path)
    sw = tmp_path / "bad.sweep.toml"
    sw.write_text(f"""
[sweep]
base = "tiny.toml"
seeds = [1, 2]

[[variants]]
name = "fine"
set = {{ "parts.wheel.motion.rpm" = 40.0 }}

[[variants]]
{variant}
""")
    out = tmp_path / "sw"
    r = seedsim("sweep", sw, "-o", out, "-j", 2, "--no-report")
    assert r.returncode == 2, r.stdout + r.stderr
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("seedsim: error: "), r.stderr
    assert message in err[0], err[0]
    assert str(tmp_path / "tiny.toml") not in err[0]  # the sweep's mistake, not the scene's
    assert not out.exists()  # nothing ran, not even the fine variant
    assert not list(tmp_path.rglob("run.json"))


def test_a_bad_grid_key_names_the_grid(tmp_path):
    tiny_scene(tmp_path)
    sw = tmp_path / "grid.sweep.toml"
    sw.write_text('[sweep]\nbase = "tiny.toml"\n\n[sweep.grid]\n'
                  '"parts.wheel.motion.rmp" = [20.0, 40.0]\n')
    out = tmp_path / "sw"
    r = seedsim("sweep", sw, "-o", out, "--no-report")
    assert r.returncode == 2, r.stdout + r.stderr
    err = r.stderr.strip().splitlines()
    assert len(err) == 1, r.stderr
    assert "grid.sweep.toml: sweep.grid (rmp=20.0): parts.wheel.motion.rmp: unknown key" in err[0]
    assert not out.exists()


# ------------------------------------------------------------------------------------ 3. -j
@pytest.mark.parametrize("jobs", [0, -2])
def test_jobs_must_be_a_whole_number_of_at_least_one(tmp_path, jobs):
    tiny_scene(tmp_path)
    sw = rpm_sweep(tmp_path)
    out = tmp_path / "sw"
    r = seedsim("sweep", sw, "-o", out, "-j", jobs, "--no-report")
    assert r.returncode == 2, r.stdout + r.stderr
    err = r.stderr.strip().splitlines()
    want = f"seedsim: error: --workers/-j: expected a whole number >= 1, got {jobs}"
    assert err == [want], r.stderr
    assert not out.exists()


def test_ctrl_c_stops_a_sweep_without_starting_the_queued_variants(tmp_path):
    """Ctrl-C (SIGINT to the process group, as a terminal sends it) used to let the queued variants
    start and run to the end, and the sweep then exited with nothing said. Now the running variant
    stops as interrupted, the queued one never starts, sweep_results.json keeps what is known, the
    sweep says how to go on, and rerunning the command resumes.

    The sweep starts with SIGINT ignored, as a shell starts a background job (and CI runs its
    tests): Python then installs no Ctrl-C handler, and the sweep ran on to the end (exit 1, no
    word) while its workers, which set their own, stopped. Its kernels are compiled first (a run
    of a few steps), so that the wait measures the stop, not an empty Numba cache."""
    import os
    import signal
    import subprocess
    import sys
    import time

    scene = tiny_scene(tmp_path, duration=0.4)
    assert seedsim("run", scene, "-o", tmp_path / "warm", "-q", "--no-report", "--max-steps", 5).returncode == 0
    sw = tmp_path / "three.sweep.toml"
    sw.write_text('[sweep]\nbase = "tiny.toml"\n[sweep.grid]\n"parts.wheel.motion.rpm" = [20.0, 30.0, 40.0]\n')
    out = tmp_path / "sw"

    def as_a_background_job():
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    proc = subprocess.Popen([sys.executable, "-m", "seedsim.cli", "sweep", str(sw), "-o", str(out), "-j", "1",
                             "--no-report"], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, env=dict(os.environ, MPLBACKEND="Agg"),
                            preexec_fn=as_a_background_job)
    deadline = time.time() + 300
    while time.time() < deadline and not (out / "sweep.json").exists():
        time.sleep(0.05)
    time.sleep(1.0)  # the first variant is loading or compiling: no simulation has started yet
    t0 = time.time()
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    assert time.time() - t0 < 60, "the sweep went on after Ctrl-C"
    assert "sweep interrupted:" in err and "run the same command again" in err, err
    started = sorted(p.name for p in out.iterdir() if (p / "run.json").exists())
    assert len(started) <= 1, started  # -j 1: at most the first variant began
    res = results(out)
    if any(v["status"] == "finished" for v in res.values()):
        pytest.skip("a variant finished before the interrupt arrived (machine too fast)")
    assert all(v["status"] in ("interrupted", "not run") for v in res.values()), res
    r = seedsim("sweep", sw, "-o", out, "-j", 2, "--no-report")
    assert r.returncode == 0, r.stdout + r.stderr
    assert all(v["status"] == "finished" for v in results(out).values()) and len(results(out)) == 3


def test_a_sweep_writes_only_into_its_own_directory(tmp_path):
    """`sweep -o` into a run directory, a folder of other files, or another sweep file's
    directory wrote its runs there and replaced that sweep's comparison. Each is refused before
    anything runs; the sweep's own directory is reused (its finished runs kept)."""
    tiny_scene(tmp_path)
    sw = rpm_sweep(tmp_path)
    other = tmp_path / "other.sweep.toml"
    other.write_text(sw.read_text())
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("mine")
    (tmp_path / "arun").mkdir()
    (tmp_path / "arun" / "run.json").write_text("{}")
    out = tmp_path / "sw"
    r = seedsim("sweep", sw, "-o", out, "-j", 2, "--no-report", "--max-steps", 5)
    assert r.returncode == 0, r.stdout + r.stderr
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    for target, says in ((tmp_path / "mine", "a folder of other files (no sweep.json)"),
                         (tmp_path / "arun", "a run directory, not a sweep's"),
                         (out, f"holds the sweep of {sw.resolve()}, not of {other}")):
        r = seedsim("sweep", other, "-o", target, "--no-report", "--max-steps", 5)
        assert r.returncode == 2, r.stdout + r.stderr
        err = r.stderr.strip().splitlines()
        assert len(err) == 1 and says in err[0] and "choose another -o" in err[0], r.stderr
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before
    r = seedsim("sweep", sw, "-o", out, "-j", 2, "--no-report", "--max-steps", 5)
    assert r.returncode == 0 and "not rerun" in r.stdout, r.stdout + r.stderr


@pytest.mark.parametrize("signame", ["SIGTERM", "SIGINT"])
def test_a_signal_to_the_sweep_alone_stops_it_and_its_workers(tmp_path, signame):
    """SIGTERM to the sweep alone (``kill``, a batch system's time limit) killed only the main
    process: its workers ran on, orphaned at ~80 % CPU each, and no sweep_results.json was
    written. A SIGINT to the main process alone (``kill -INT``, not a terminal's Ctrl-C to the
    group) let the running and the queued variants run to the end, and a second one left the
    sweep waiting for its workers. Now the workers are told to stop, the running variants end
    "interrupted", the queued one does not start, the results are kept, and no worker outlives
    the sweep."""
    import os
    import signal
    import subprocess
    import sys
    import time

    scene = tiny_scene(tmp_path, duration=60.0)  # minutes of wall time: it never finishes here
    assert seedsim("run", scene, "-o", tmp_path / "warm", "-q", "--no-report", "--max-steps", 5).returncode == 0
    sw = tmp_path / "three.sweep.toml"
    sw.write_text('[sweep]\nbase = "tiny.toml"\n[sweep.grid]\n"parts.wheel.motion.rpm" = [20.0, 25.0, 30.0]\n')
    out = tmp_path / "sw"
    proc = subprocess.Popen([sys.executable, "-m", "seedsim.cli", "sweep", str(sw), "-o", str(out), "-j", "2",
                             "--no-report"], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, env=dict(os.environ, MPLBACKEND="Agg"))

    def running(name):
        try:
            return json.loads((out / name / "run.json").read_text()).get("status") == "running"
        except (OSError, ValueError):
            return False

    deadline = time.time() + 300
    while time.time() < deadline and not (running("rpm=20.0") and running("rpm=25.0")):
        time.sleep(0.1)
    time.sleep(2.0)  # both simulating (a variant still loading stops at its first chunk all the same)
    workers = [int(p.name) for p in Path("/proc").iterdir() if p.name.isdigit()
               and _ppid(p) == proc.pid and "spawn_main" in _cmdline(p)]
    assert len(workers) == 2, workers
    t0 = time.time()
    proc.send_signal(getattr(signal, signame))  # to the sweep alone, not its process group
    try:
        _, err = proc.communicate(timeout=120)
        alive = [pid for pid in workers if Path(f"/proc/{pid}").exists()]
    finally:  # whatever happened, leave no process of this test behind
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert proc.returncode == 130 and time.time() - t0 < 60, err
    assert "sweep interrupted:" in err, err
    res = results(out)
    assert {k: v["status"] for k, v in res.items()} == {
        "rpm=20.0": "interrupted", "rpm=25.0": "interrupted", "rpm=30.0": "not run"}, res
    assert not alive, f"workers {alive} outlived the sweep"


def _ppid(proc_dir: Path) -> int:
    try:
        return int((proc_dir / "stat").read_text().rsplit(")", 1)[1].split()[1])
    except (OSError, ValueError, IndexError):
        return -1


def _cmdline(proc_dir: Path) -> str:
    try:
        return (proc_dir / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def test_sweep_set_applies_to_every_variant_and_its_mistake_is_named(tmp_path):
    """`[sweep] set` is what every variant starts from: a designer put a shorter duration in a
    [[variants]] entry beside a grid and got a 13th variant instead. The grid's points and the
    variants each take it, their own values win, and a bad key in it is the sweep's line."""
    from seedsim.sweep import SweepError, check_variants, load_sweep

    tiny_scene(tmp_path)
    sw = tmp_path / "set.sweep.toml"
    sw.write_text("""
[sweep]
base = "tiny.toml"
set = { "run.duration" = 0.02, "parts.wheel.motion.rpm" = 25.0 }

[sweep.grid]
"parts.wheel.motion.rpm" = [20.0, 30.0]

[[variants]]
name = "slow-long"
set = { "run.duration" = 0.05 }
""")
    base, _, variants, _, common = load_sweep(sw)
    got = {v.name: v.overrides for v in variants}
    assert got == {"rpm=20.0": {"run.duration": 0.02, "parts.wheel.motion.rpm": 20.0},
                   "rpm=30.0": {"run.duration": 0.02, "parts.wheel.motion.rpm": 30.0},
                   "slow-long": {"run.duration": 0.05, "parts.wheel.motion.rpm": 25.0}}
    check_variants(sw, base, variants, common)  # all of them compile
    sw.write_text(sw.read_text().replace('"run.duration" = 0.02', '"run.durration" = 0.02'))
    base, _, variants, _, common = load_sweep(sw)
    with pytest.raises(SweepError) as err:
        check_variants(sw, base, variants, common)
    msg = str(err.value)
    assert msg.startswith(f"{sw}: sweep.set: ") and "run.durration" in msg and "\n" not in msg
    sw.write_text(sw.read_text().replace("[sweep]\n", "[sweep]\nseeds = [1, 2]\n").replace(
        '"run.durration" = 0.02', '"run.seed" = 3'))
    with pytest.raises(SweepError, match=r"sweep.set sets run.seed, which sweep.seeds sets"):
        load_sweep(sw)


def test_runs_of_variants_no_longer_in_the_sweep_are_named(tmp_path):
    """After a sweep file is edited, the runs of its removed variants stay in the sweep folder,
    and `compare runs/x/*.seed*` mixed them with the new ones without a word. The sweep now
    names them (they are left as they are, and not in its comparison)."""
    tiny_scene(tmp_path)
    sw = rpm_sweep(tmp_path)
    out = tmp_path / "sw"
    r = seedsim("sweep", sw, "-o", out, "-j", 1, "--no-report", "--max-steps", 20)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "no longer in" not in r.stderr
    sw.write_text(sw.read_text().split("[[variants]]\nname = \"rpm40\"")[0])
    r = seedsim("sweep", sw, "-o", out, "-j", 1, "--no-report", "--max-steps", 20)
    assert r.returncode == 0, r.stdout + r.stderr
    said = [ln for ln in r.stderr.splitlines() if "no longer in" in ln]
    assert len(said) == 1 and f"{out} holds 1 run of variants no longer in {sw} (rpm40.seed1)" in said[0]
    assert list(results(out)) == ["rpm20.seed1"] and (out / "rpm40.seed1" / "run.json").exists()
    # the closing table says what its columns are
    table = r.stdout[r.stdout.index("variants over their replicates"):].splitlines()
    assert table[1].split()[:3] == ["variant", "runs", "seeds/run"]
    assert table[2].startswith("rpm20 ") and " 0 of 1 " in table[2], table


def test_every_replicate_is_checked_before_any_runs(tmp_path):
    """How many seeds a feed region holds depends on the run.seed (the lattice's random offset):
    the tiny meter's fill holds 775 seeds with seed 1 and 765 with seed 2. Replicates were checked
    once, so a count of 770 ran seed 1 and failed seed 2 mid-sweep; now the sweep stops first,
    naming the seed."""
    tiny_scene(tmp_path)
    sw = tmp_path / "full.sweep.toml"
    sw.write_text("""
[sweep]
base = "tiny.toml"
seeds = [1, 2]

[[variants]]
name = "full"
set = { "feeds.0.count" = 770 }
""")
    out = tmp_path / "sw"
    r = seedsim("sweep", sw, "-o", out, "-j", 1, "--no-report")
    assert r.returncode == 2, r.stdout + r.stderr
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and (f"{sw}: variants[0] (full) with run.seed = 2 (its other seeds "
                              f"compile): feeds[0]: region \"FILL\" holds only 765") in err[0], err
    assert not out.exists()
