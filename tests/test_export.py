"""VTK and CSV export, read back with independent readers (meshio, ElementTree, numpy)."""

import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

from reports.export import CSV_HEADER, export_csv, export_vtk
from reports.run_io import RunDir
from reports.synthetic import G, write_synthetic_run


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("exp") / "run"
    info = write_synthetic_run(path, n_seeds=9, n_frames=12, dt_frame=0.02,
                               shape=(4e-3, 2e-3, 3.0, 2.0), y_sensor=-0.0)
    return path, info


def test_vtk_series_matches_trajectory(run, tmp_path):
    path, info = run
    pvd = export_vtk(path, tmp_path / "vtk", vertices=24)
    root = ET.parse(pvd).getroot()
    sets = root.find("Collection").findall("DataSet")
    rd = RunDir(path)
    assert len(sets) == 2 * rd.n_frames
    times = sorted({float(d.get("timestep")) for d in sets})
    np.testing.assert_array_equal(times, rd.times)
    seen_dead = False
    n_read = 0
    for k, fr in enumerate(rd.frames()):
        alive = np.flatnonzero(fr.alive)
        seen_dead |= alive.size < fr.alive.size
        if alive.size == 0:
            continue  # an empty grid: valid VTK, but meshio cannot read zero cells
        m = meshio.read(tmp_path / "vtk" / f"seeds_{k:05d}.vtu")
        n_read += 1
        assert [c.type for c in m.cells] == ["polygon"]
        poly = m.cells[0].data
        assert poly.shape == (alive.size, 24)
        np.testing.assert_array_equal(m.cell_data["particle_id"][0], alive)
        vel = m.cell_data["velocity"][0]
        np.testing.assert_array_equal(vel[:, :2], fr.vel[alive])
        np.testing.assert_array_equal(vel[:, 2], 0.0)
        # analytic free fall: vy = -g t
        np.testing.assert_allclose(vel[:, 1], -G * fr.t)
        np.testing.assert_array_equal(m.cell_data["omega"][0], fr.omega[alive])
        np.testing.assert_array_equal(m.cell_data["kind"][0], alive % 2)
        verts = m.points[poly]  # (K, 24, 3)
        # outline centroid = seed centre (symmetric sampling); vertices on the superellipse
        np.testing.assert_allclose(verts[..., :2].mean(axis=1), fr.pos[alive], atol=1e-12)
        d = verts[..., :2] - fr.pos[alive][:, None, :]
        c, s = np.cos(fr.theta[alive])[:, None], np.sin(fr.theta[alive])[:, None]
        lx, ly = c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]
        np.testing.assert_allclose(np.abs(lx / 4e-3) ** 3 + np.abs(ly / 2e-3) ** 2, 1.0,
                                   rtol=1e-9)
        np.testing.assert_array_equal(verts[..., 2], 0.0)
    assert n_read >= 3
    assert seen_dead  # seeds removed at the sensor are not exported


def test_vtk_walls_follow_the_part(run, tmp_path):
    path, _ = run
    export_vtk(path, tmp_path / "vtk", max_frames=4)
    rd = RunDir(path)
    w0 = meshio.read(tmp_path / "vtk" / "walls_00000.vtu")
    assert [c.type for c in w0.cells] == ["line"]
    for k in range(1, 4):
        wk = meshio.read(tmp_path / "vtk" / f"walls_{k:05d}.vtu")
        part = wk.cell_data["part"][0]
        ids = np.unique(wk.cells[0].data[part == 0])
        phi = rd.frame(k).part_angle[0]
        c = rd.part_center[0]
        R = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
        expect = (w0.points[ids, :2] - c) @ R.T + c
        np.testing.assert_allclose(wk.points[ids, :2], expect, atol=1e-12)
        fixed = np.unique(wk.cells[0].data[part == 1])
        np.testing.assert_array_equal(wk.points[fixed], w0.points[fixed])


def test_csv_table(run, tmp_path):
    path, _ = run
    out = export_csv(path, tmp_path / "t.csv")
    lines = out.read_text().splitlines()
    assert lines[0] == CSV_HEADER
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    rd = RunDir(path)
    n = rd.n_particles
    assert data.shape == (rd.n_frames * n, 10)
    for i, fr in enumerate(rd.frames()):
        block = data[i * n:(i + 1) * n]
        np.testing.assert_array_equal(block[:, 0], i)
        np.testing.assert_array_equal(block[:, 1], fr.t)
        np.testing.assert_array_equal(block[:, 2], np.arange(n))
        np.testing.assert_array_equal(block[:, 3], fr.alive)
        np.testing.assert_array_equal(block[:, 4:6], fr.pos)
        np.testing.assert_array_equal(block[:, 6], fr.theta)
        np.testing.assert_array_equal(block[:, 7:9], fr.vel)
        np.testing.assert_array_equal(block[:, 9], fr.omega)
    alive_only = np.loadtxt(export_csv(path, tmp_path / "a.csv", alive_only=True),
                            delimiter=",", skiprows=1)
    assert alive_only.shape[0] == int(rd.read("alive").sum())


def test_ctrl_c_during_an_export_leaves_whole_files_and_says_so(tmp_path):
    """Ctrl-C during `seedsim export` exited 130 with no word, and the .vtu being written was left
    half-written. Now the export says it was interrupted and what to do, and every file left is
    whole (read back by meshio), with no temporary file behind."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from reports.synthetic import write_synthetic_run

    run = tmp_path / "run"
    write_synthetic_run(run, n_seeds=200, n_frames=4000, dt_frame=0.001)
    out = tmp_path / "vtk"
    proc = subprocess.Popen([sys.executable, "-m", "seedsim.cli", "export", str(run), "--vtk", "-o", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, MPLBACKEND="Agg"))
    deadline = time.time() + 120
    while time.time() < deadline and not (out.is_dir() and len(list(out.glob("*.vtu"))) >= 20):
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err  # 20 of 8000 files written: the export cannot have ended
    assert err.strip().splitlines() == [
        f"seedsim: interrupted; {out} holds the files written so far (no run.pvd before the last "
        f"frame): export again to complete it"], err
    assert not (out / "run.pvd").exists()
    assert not [p for p in out.iterdir() if p.suffix != ".vtu"]  # no .tmp left
    files = sorted(out.glob("*.vtu"))
    assert len(files) >= 20
    for p in files[-4:]:  # the last ones written, the half-written one among them before
        m = meshio.read(p)
        assert m.points.shape[0] > 0
