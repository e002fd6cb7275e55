"""End to end through the `seedsim` command: inspect, run, report, export, compare, sweep, resume.

Scenes here are small versions of the samples (a few seeds, a few milliseconds) so the whole file
runs in well under a minute once Numba's cache is warm. The sweep runs on real local processes and
on a real Dask cluster (a LocalCluster on this machine); nothing is mocked.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "samples"
SAMPLE_SCENES = sorted(p for p in SAMPLES.glob("*.toml") if not p.name.endswith(".sweep.toml"))
SAMPLE_SWEEPS = sorted(SAMPLES.glob("*.sweep.toml"))


def seedsim(*args, cwd=None, timeout=900, env_extra=None):
    env = dict(os.environ, MPLBACKEND="Agg")
    env.update(env_extra or {})
    return subprocess.run([sys.executable, "-m", "seedsim.cli", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout, env=env)


def tiny_scene(tmp_path: Path, *, count=12, duration=0.02, rpm=30.0, name="tiny") -> Path:
    """The outer-cell sample meter with a handful of seeds and a short duration."""
    text = f"""
[drawing]
file = "{(SAMPLES / 'outer_cell_wheel_a.dxf').as_posix()}"

[parts.wheel]
layers = ["WHEEL"]
material = "steel"
motion = {{ kind = "rotate", center = "auto", rpm = {rpm}, direction = "cw" }}

[parts.casing]
layers = ["HOUSING", "HOPPER", "BRUSH"]
material = "steel"

[seeds.soybean]
preset = "soybean"

[[feeds]]
seeds = "soybean"
region = "FILL"
count = {count}

[[sensors]]
name = "outlet"
layer = "SENSOR"
remove = true

[run]
duration = {duration}
dt = "auto"
output_interval = 0.002
seed = 4

[report]
forward_speed_kmh = 8.0
cells = "auto"
formats = ["gif"]
"""
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


# ------------------------------------------------------------------------------------- inspect
@pytest.mark.parametrize("dxf", sorted(SAMPLES.glob("*.dxf")), ids=lambda p: p.name)
def test_inspect_json_matches_the_library_summary(dxf, tmp_path):
    import cadbridge
    from cadbridge.summary import summarize

    png = tmp_path / "d.png"
    r = seedsim("inspect", dxf, "--json", "--png", png)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    want = summarize(cadbridge.load(dxf))
    assert got == json.loads(json.dumps(want))
    assert got["units"] == "m" and got["source_units"] == "mm"
    assert {"WHEEL", "HOUSING", "HOPPER", "FILL", "SENSOR"} <= set(got["layers"])
    assert got["layers"]["FILL"]["closed_loops"] == 1
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"


def test_inspect_table_and_unitless_refusal(tmp_path):
    import ezdxf

    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 0
    doc.modelspace().add_line((0, 0), (10, 0), dxfattribs={"layer": "WALL"})
    f = tmp_path / "nounits.dxf"
    doc.saveas(f)
    r = seedsim("inspect", f)
    assert r.returncode == 2 and "units" in r.stderr and str(f.name) in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    r = seedsim("inspect", f, "--units", "mm")
    assert r.returncode == 0, r.stderr
    assert "WALL" in r.stdout


def test_inspect_marks_the_layers_cad_hides(tmp_path):
    """Frozen and off layers were listed as any other: their geometry is read (a scene that maps
    one is warned), and the table and the JSON now say which they are."""
    import ezdxf

    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    doc.layers.add("CONSTR").freeze()
    doc.layers.add("OLD").off()
    msp = doc.modelspace()
    msp.add_circle((0, 0), 50, dxfattribs={"layer": "WHEEL"})
    msp.add_line((0, 0), (10, 0), dxfattribs={"layer": "CONSTR"})
    msp.add_line((0, 5), (10, 5), dxfattribs={"layer": "OLD"})
    f = tmp_path / "hidden.dxf"
    doc.saveas(f)
    r = seedsim("inspect", f)
    assert r.returncode == 0, r.stderr
    rows = {ln.split()[0]: ln for ln in r.stdout.splitlines()[3:] if ln and ln[0] != " "}
    assert rows["CONSTR"].startswith("CONSTR (frozen) ") and rows["OLD"].startswith("OLD (off) ")
    assert rows["WHEEL"].split()[1:4] == ["0", "1", "0"]
    assert r.stdout.rstrip().endswith("hidden in CAD (read all the same; a scene that maps one is "
                                      "warned): CONSTR frozen, OLD off")
    got = json.loads(seedsim("inspect", f, "--json").stdout)
    assert got["hidden_layers"] == {"CONSTR": "frozen", "OLD": "off"}
    assert set(got["layers"]) == {"WHEEL", "CONSTR", "OLD"}


# ---------------------------------------------------------------------------------------- run
@pytest.mark.parametrize("scene", SAMPLE_SCENES, ids=lambda p: p.name)
def test_every_sample_scene_runs_a_few_steps(scene):
    r = seedsim("run", scene, "--max-steps", 2, "--no-output", "--no-report", "-q")
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("sweep", SAMPLE_SWEEPS, ids=lambda p: p.name)
def test_every_sample_sweep_runs_a_few_steps(sweep, tmp_path):
    r = seedsim("sweep", sweep, "-o", tmp_path / "sw", "--max-steps", 2, "--no-report", "-q")
    assert r.returncode == 0, r.stdout + r.stderr
    results = json.loads((tmp_path / "sw" / "sweep_results.json").read_text())
    assert len(results) >= 2 and all(v["status"] == "finished" for v in results)
    # `seedsim compare <sweep>/*.seed* --replicates` (README) catches run directories only
    replicas = list((tmp_path / "sw").glob("*.seed*"))
    assert len(replicas) == len(results) and all((p / "run.json").exists() for p in replicas)


def test_run_report_export_compare(tmp_path):
    scene = tiny_scene(tmp_path)
    out = tmp_path / "run"
    r = seedsim("run", scene, "-o", out, "-q")
    assert r.returncode == 0, r.stderr
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "finished"
    for f in ("trajectory.h5", "events.csv", "stats.json", "report.html", "animation.gif"):
        assert (out / f).exists(), f

    import h5py

    with h5py.File(out / "trajectory.h5", "r") as h5:
        t = h5["t"][:]
        alive = h5["alive"][:]
        assert t[0] == 0.0 and t[-1] == pytest.approx(0.02, abs=1e-4)
        assert h5["x"].shape == alive.shape == (len(t), 12)
    # conservation: fed = alive + removed at a sensor + left the domain
    c = meta["counters"]
    assert c["born"] == 12 == alive[-1].sum() + c["removed_sensor"] + c["left_domain"]

    # an existing directory is never overwritten silently
    r = seedsim("run", scene, "-o", out, "-q")
    assert r.returncode == 2 and "exists" in r.stderr

    # the report is rebuilt from the directory alone
    (out / "report.html").unlink()
    r = seedsim("report", out, "--formats", "gif", "--fps", 10, "--size", "320x240")
    assert r.returncode == 0, r.stderr
    html = (out / "report.html").read_text()
    assert "http://" not in html and "https://" not in html
    # 20 ms: no seed reaches the sensor yet, so the terminal says so (and the page says why)
    st = json.loads((out / "stats.json").read_text())
    assert st["n_events"] == 0
    assert [ln for ln in r.stdout.splitlines() if ln.startswith("seeding: ")] == [
        f"seeding: 0 seeds counted: {st['status']}"], r.stdout

    r = seedsim("export", out, "--vtk", "--csv", "-o", tmp_path / "exp")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "exp" / "seeds.csv").exists()
    assert list((tmp_path / "exp").rglob("*.pvd"))

    scene2 = tiny_scene(tmp_path, rpm=45.0, name="tiny45")
    out2 = tmp_path / "run45"
    assert seedsim("run", scene2, "-o", out2, "-q", "--no-report").returncode == 0
    r = seedsim("compare", out, out2, "-o", tmp_path / "cmp")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "cmp" / "comparison.html").exists()


def test_bad_scene_value_is_one_line(tmp_path):
    scene = tiny_scene(tmp_path)
    text = scene.read_text().replace("rpm = 30.0", 'rpm = "fast"')
    scene.write_text(text)
    r = seedsim("run", scene, "-q", "--no-output")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "parts.wheel.motion.rpm" in lines[0] and scene.name in lines[0]


def test_too_many_walls_at_one_point_is_one_line(tmp_path):
    """Ten lines of the casing ending at one point (the engine's joint rule links at most nine
    walls there): `seedsim run` refuses the scene with one line naming it, the part, the layer,
    the point and the limit, not a traceback."""
    import ezdxf

    doc = ezdxf.readfile(SAMPLES / "outer_cell_wheel_a.dxf")
    msp = doc.modelspace()
    for k in range(10):
        a = 2.0 * math.pi * k / 10
        msp.add_line((150.0, 150.0), (150.0 + 20.0 * math.cos(a), 150.0 + 20.0 * math.sin(a)),
                     dxfattribs={"layer": "HOUSING"})
    dxf = tmp_path / "star.dxf"
    doc.saveas(dxf)
    scene = tiny_scene(tmp_path)
    scene.write_text(scene.read_text().replace((SAMPLES / "outer_cell_wheel_a.dxf").as_posix(),
                                               dxf.as_posix()))
    r = seedsim("run", scene, "-q", "--no-output")
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert scene.name in lines[0] and "(0.15, 0.15) m" in lines[0] and "at most 9 walls" in lines[0]
    assert "layer(s) HOUSING" in lines[0] and "parts.casing" in lines[0] and "10 walls" in lines[0]


def _final_state(run_dir: Path):
    import h5py

    with h5py.File(run_dir / "trajectory.h5", "r") as h5:
        return {k: h5[k][-1] for k in ("x", "y", "theta", "vx", "vy", "omega", "alive")}, h5["t"][:]


def test_interrupt_and_resume_give_the_uninterrupted_result(tmp_path):
    scene = tiny_scene(tmp_path, count=20, duration=0.15)
    ref = tmp_path / "ref"
    assert seedsim("run", scene, "-o", ref, "-q", "--no-report").returncode == 0

    out = tmp_path / "cut"
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.Popen([sys.executable, "-m", "seedsim.cli", "run", str(scene), "-o", str(out),
                             "-q"], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    # wait until a few frames are on disk, then interrupt as Ctrl-C would
    deadline = time.time() + 300
    while time.time() < deadline:
        if (out / "checkpoint.npz").exists() and (out / "trajectory.h5").stat().st_size > 40_000:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    meta = json.loads((out / "run.json").read_text())
    if meta["status"] == "finished":
        pytest.skip("the run finished before the interrupt arrived (machine too fast)")
    assert proc.returncode == 130, err
    assert meta["status"] == "interrupted"
    _, t_cut = _final_state(out)          # readable, and shorter than the full run
    assert t_cut[-1] < 0.15
    # Ctrl-C means stop now: the interrupted run's report skips the animation and says so
    assert (out / "stats.json").exists() and not list(out.glob("animation*"))
    assert "Not rendered for an interrupted run" in (out / "report.html").read_text()

    # a report setting edited meanwhile (not in the model): the resumed run takes it
    assert meta["report"]["forward_speed_kmh"] == 8.0
    scene.write_text(scene.read_text().replace("forward_speed_kmh = 8.0", "forward_speed_kmh = 6.0"))
    r = seedsim("run", "--resume", out, "-q", "--no-report")
    assert r.returncode == 0, r.stderr
    cut_meta = meta
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "finished" and meta["report"]["forward_speed_kmh"] == 6.0
    # the times are of both segments
    assert meta["segments"] == 2 and meta["wall_s"] > cut_meta["wall_s"]
    assert meta["timings"]["loop_cpu_s"] > cut_meta["timings"]["loop_cpu_s"] > 0
    # the interrupted run's statistics and report described it as it was: gone, not stale
    assert not (out / "stats.json").exists() and not (out / "report.html").exists()
    a, ta = _final_state(ref)
    b, tb = _final_state(out)
    np.testing.assert_array_equal(ta, tb)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


# -------------------------------------------------------------------------------------- sweep
def _sweep_file(tmp_path: Path) -> Path:
    scene = tiny_scene(tmp_path, count=8, duration=0.01)
    sw = tmp_path / "rpm.sweep.toml"
    sw.write_text(f"""
[sweep]
base = "{scene.name}"

[sweep.grid]
"parts.wheel.motion.rpm" = [20.0, 40.0]

[[variants]]
name = "bad"
set = {{ "feeds.0.velocity" = [0.0, -20.0] }}
""")
    return sw


def test_sweep_local_processes_skip_finished_and_report_failures(tmp_path):
    sw = _sweep_file(tmp_path)
    out = tmp_path / "sw"
    r = seedsim("sweep", sw, "-o", out, "-j", 2, "--no-report")
    assert r.returncode == 1, r.stdout + r.stderr          # one variant fails ...
    results = {v["name"]: v for v in json.loads((out / "sweep_results.json").read_text())}
    # thrown at 20 m/s, a seed is driven into a wall: a failure only the run finds
    assert results["bad"]["status"] == "failed" and "deeper than 20%" in results["bad"]["message"]
    good = [k for k in results if k != "bad"]
    assert len(good) == 2 and all(results[k]["status"] == "finished" for k in good)  # ... alone
    assert (out / "comparison" / "comparison.html").exists()
    # finished variants are not rerun
    r = seedsim("sweep", sw, "-o", out, "-j", 2, "--no-report")
    results = {v["name"]: v for v in json.loads((out / "sweep_results.json").read_text())}
    assert all("not rerun" in results[k]["message"] for k in good)
    # nor is the failed one: the engine is deterministic, the same model fails the same way
    bad = results["bad"]
    assert bad["status"] == "failed" and r.returncode == 1
    assert bad["message"].startswith("failed earlier with this same model; not rerun: seed ")
    assert "deeper than 20%" in bad["message"]
    assert bad["message"].endswith("(change the variant, or delete bad to run it again)")
    # and its run directory is not resumed either: one line, exit 2, the run left as it was
    run_json = Path(bad["run_dir"]) / "run.json"
    before = run_json.read_text()
    r = seedsim("run", "--resume", bad["run_dir"])
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "the run failed at t = " in r.stderr and "deeper than 20%" in r.stderr
    assert "the same model fails the same way again" in r.stderr
    assert run_json.read_text() == before


def test_sweep_on_a_dask_cluster(tmp_path):
    from dask.distributed import LocalCluster

    sw = _sweep_file(tmp_path)
    out = tmp_path / "swd"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        r = seedsim("sweep", sw, "-o", out, "--scheduler", cluster.scheduler_address,
                    "--no-report", env_extra={"NUMBA_NUM_THREADS": "1"})
    results = {v["name"]: v for v in json.loads((out / "sweep_results.json").read_text())}
    assert results["bad"]["status"] == "failed"
    assert sum(v["status"] == "finished" for v in results.values()) == 2, r.stdout + r.stderr


def test_sweep_seeds_run_replicates_and_compare_them_by_variant(tmp_path):
    scene = tiny_scene(tmp_path, count=8, duration=0.01)
    sw = tmp_path / "rep.sweep.toml"
    sw.write_text(f"""
[sweep]
base = "{scene.name}"
seeds = [3, 5]

[sweep.grid]
"parts.wheel.motion.rpm" = [20.0, 40.0]
""")
    out = tmp_path / "rep"
    r = seedsim("sweep", sw, "-o", out, "-j", 2, "--no-report")
    assert r.returncode == 0, r.stdout + r.stderr
    results = json.loads((out / "sweep_results.json").read_text())
    names = [v["name"] for v in results]
    assert names == ["rpm=20.0.seed3", "rpm=20.0.seed5", "rpm=40.0.seed3", "rpm=40.0.seed5"]
    assert all(v["status"] == "finished" for v in results)
    for name in names:  # each replicate ran with its own feed seed
        assert json.loads((out / name / "run.json").read_text())["seed"] == int(name[-1])
    cmp = json.loads((out / "comparison" / "comparison.json").read_text())
    assert [v["label"] for v in cmp["variants"]] == ["rpm=20.0", "rpm=40.0"]
    assert all(v["runs"] == [f"{v['label']}.seed3", f"{v['label']}.seed5"] for v in cmp["variants"])
    assert 'id="variants"' in (out / "comparison" / "comparison.html").read_text(encoding="utf-8")
    # the terminal gets the variants' summary too
    table = [ln for ln in r.stdout.splitlines() if ln.startswith(("variant ", "rpm=20.0 ", "rpm=40.0 "))]
    assert len(table) == 3 and "QFI [%]" in table[0], r.stdout
    assert all(" of 2" in ln for ln in table[1:]), r.stdout


@pytest.mark.parametrize("line, message", [
    ("seeds = []", "sweep.seeds: expected a non-empty list"),
    ("seeds = [1, 1]", "repeats a seed"),
    ("seeds = [1.5]", "sweep.seeds: expected a non-empty list"),
    ("seeds = [1, 2]\n[[variants]]\nname = \"s\"\nset = { \"run.seed\" = 4 }", "sets run.seed"),
])
def test_sweep_seeds_errors_name_the_key(tmp_path, line, message):
    scene = tiny_scene(tmp_path, count=8, duration=0.01)
    sw = tmp_path / "bad.sweep.toml"
    sw.write_text(f'[sweep]\nbase = "{scene.name}"\n{line}\n\n[[variants]]\nname = "v"\n')
    r = seedsim("sweep", sw, "-o", tmp_path / "o", "--no-report")
    assert r.returncode == 2, r.stdout + r.stderr
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and message in err[0] and "bad.sweep.toml" in err[0], r.stderr


def test_compare_replicates_groups_runs_by_variant(tmp_path):
    from reports.synthetic import write_synthetic_run

    names = ["v.seed1", "v.seed2", "w.seed1"]
    for k, name in enumerate(names):
        write_synthetic_run(tmp_path / name, n_seeds=12 + 2 * k, n_frames=15, dt_frame=0.02)
    runs = [tmp_path / n for n in names]
    r = seedsim("compare", *runs, "--replicates", "-o", tmp_path / "cmp")
    assert r.returncode == 0, r.stderr
    data = json.loads((tmp_path / "cmp" / "comparison.json").read_text())
    assert [(v["label"], v["runs"]) for v in data["variants"]] == [("v", names[:2]), ("w", names[2:])]
    assert data["variants"][0]["events_per_run"]["n"] == 2
    r = seedsim("compare", *runs, "-o", tmp_path / "plain")
    assert r.returncode == 0, r.stderr
    assert "variants" not in json.loads((tmp_path / "plain" / "comparison.json").read_text())


def test_a_solver_error_during_the_run_is_one_line_and_the_run_says_failed(tmp_path, monkeypatch):
    """The modeler refuses every scene the engine is known to refuse, so this path is reached
    only by a SolverError from inside ``simulate``: here one raised on the first frame, after
    the run directory exists. The pipeline turns it into one line naming the scene and keeps the
    run directory with status "failed", the message and the frame already written."""
    import solver.engine
    from seedsim.pipeline import PipelineError, run_scene
    from solver.errors import SolverError

    real = solver.engine.simulate

    def simulate_then_fail(model, *, on_frame=None, **kw):
        def first_frame_then_fail(frame):
            on_frame(frame)
            raise SolverError("Model walls: the engine refuses this drawing (test)")
        return real(model, on_frame=first_frame_then_fail, **kw)

    monkeypatch.setattr(solver.engine, "simulate", simulate_then_fail)
    scene = tiny_scene(tmp_path)
    out = tmp_path / "run"
    with pytest.raises(PipelineError) as err:
        run_scene(scene, out=out, report=False, quiet=True)
    msg = str(err.value)
    assert msg == f"{scene}: Model walls: the engine refuses this drawing (test)" and "\n" not in msg
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "failed" and "SolverError" in meta["message"]
    from reports.run_io import open_run

    assert open_run(out).n_frames >= 1  # what was written before the error is kept
