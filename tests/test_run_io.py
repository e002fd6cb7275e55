"""Run-directory format: round trip, refusal to clobber, interrupted writers, resume truncation."""

import json
import os
import subprocess
import sys
import textwrap

import h5py
import numpy as np
import pytest

from reports import ReportError
from reports.run_io import EVENTS_HEADER, RunDir, RunWriter, open_run

N, P, W, S = 5, 2, 3, 1


def _statics(rng):
    return dict(
        shape=np.column_stack([rng.uniform(1e-3, 4e-3, N), rng.uniform(1e-3, 3e-3, N),
                               rng.uniform(2, 6, N), rng.uniform(2, 6, N)]),
        kind=np.arange(N) % 2,
        kind_names=["soy", "maize"],
        wall_kind=np.array([0, 1, 2]),
        wall_params=rng.normal(size=(W, 8)),
        wall_part=np.array([0, 0, 1]),
        part_center=rng.normal(size=(P, 2)),
        part_names=["wheel", "housing"],
        sensor_line=np.array([[-0.1, -0.1, 0.1, -0.1]]),
        sensor_names=["outlet"],
    )


def _frame(rng, t):
    return dict(
        t=t,
        pos=rng.normal(size=(N, 2)),
        theta=rng.normal(size=N),
        vel=rng.normal(size=(N, 2)),
        omega=rng.normal(size=N),
        alive=rng.uniform(size=N) > 0.3,
        part_angle=rng.normal(size=P),
        part_offset=rng.normal(size=(P, 2)),
    )


def _assert_frame(fr, ref):
    assert fr.t == ref["t"]
    np.testing.assert_array_equal(fr.pos, ref["pos"])
    np.testing.assert_array_equal(fr.theta, ref["theta"])
    np.testing.assert_array_equal(fr.vel, ref["vel"])
    np.testing.assert_array_equal(fr.omega, ref["omega"])
    np.testing.assert_array_equal(fr.alive, ref["alive"])
    np.testing.assert_array_equal(fr.part_angle, ref["part_angle"])
    np.testing.assert_array_equal(fr.part_offset, ref["part_offset"])


def test_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    st = _statics(rng)
    meta = {"dt": np.float64(1e-5), "seed": np.int64(3), "bad": float("nan"),
            "report": {"forward_speed_kmh": 8.0, "cells": 20, "wheel_rpm": 30.0}}
    w = RunWriter(tmp_path / "run", meta=meta, **st)
    frames = [_frame(rng, 0.01 * k) for k in range(7)]
    for f in frames:
        w.append_frame(**f)
    events = [(0.0123, 2, 0, 0.01, -0.1, 0.0, -1.5, 1), (0.0234, 4, 0, -0.02, -0.1, 0.1, -1.2, -1)]
    w.append_events(events)
    state = {"pos": rng.normal(size=(N, 2)), "history": rng.normal(size=(11, 4)), "step": 42}
    w.save_checkpoint(state)
    w.finish("finished", "ok", steps=600, counters={"pp_fallbacks": 2})

    run = open_run(tmp_path / "run")
    assert run.status == "finished" and run.message == "ok"
    assert run.meta["steps"] == 600 and run.meta["counters"] == {"pp_fallbacks": 2}
    assert run.meta["dt"] == 1e-5 and run.meta["seed"] == 3 and run.meta["bad"] is None
    assert run.meta["n_frames"] == 7 and run.meta["n_events"] == 2
    for key in ("shape", "kind", "wall_kind", "wall_params", "wall_part", "part_center",
                "sensor_line"):
        np.testing.assert_array_equal(getattr(run, key), st[key])
    assert run.kind_names == ["soy", "maize"] and run.part_names == ["wheel", "housing"]
    assert run.sensor_names == ["outlet"]
    assert run.n_frames == 7
    np.testing.assert_array_equal(run.times, [f["t"] for f in frames])
    for fr, ref in zip(run.frames(), frames):
        _assert_frame(fr, ref)
    _assert_frame(run.frame(-1), frames[-1])
    assert [fr.index for fr in run.frames(1, 6, 2)] == [1, 3, 5]
    np.testing.assert_array_equal(run.read("x"), np.array([f["pos"][:, 0] for f in frames]))
    ev = run.events()
    assert ev.shape == (2,)
    for row, ref in zip(ev, events):
        assert tuple(row) == pytest.approx(ref, abs=0, rel=0)
    assert run.events(as_dict=True)["direction"].tolist() == [1, -1]
    ck = run.checkpoint()
    assert set(ck) == set(state)
    for k in state:
        np.testing.assert_array_equal(ck[k], state[k])
    assert run.checkpoint_time() == frames[-1]["t"]
    # strict JSON on disk (NaN became null)
    json.loads((tmp_path / "run" / "run.json").read_text(), parse_constant=pytest.fail)
    # the h5 layout is the documented one
    with h5py.File(tmp_path / "run" / "trajectory.h5", "r") as h5:
        assert h5["x"].shape == (7, N) and h5["alive"].dtype == np.uint8
        assert h5["part_offset"].shape == (7, P, 2)
        assert json.loads(h5.attrs["sensor_names"]) == ["outlet"]


def test_refuses_existing_directory(tmp_path):
    rng = np.random.default_rng(2)
    st = _statics(rng)
    RunWriter(tmp_path / "run", meta={}, **st).finish("finished")
    with pytest.raises(FileExistsError, match="not empty"):
        RunWriter(tmp_path / "run", meta={}, **st)
    w = RunWriter(tmp_path / "run", meta={"x": 1}, overwrite=True, **st)
    w.finish("failed", "boom")
    assert RunDir(tmp_path / "run").status == "failed"
    other = tmp_path / "notes"
    other.mkdir()
    (other / "important.txt").write_text("keep me")
    with pytest.raises(FileExistsError, match="not a run directory"):
        RunWriter(other, meta={}, overwrite=True, **st)
    assert (other / "important.txt").exists()


def test_bad_input_and_state(tmp_path):
    rng = np.random.default_rng(3)
    st = _statics(rng)
    w = RunWriter(tmp_path / "run", meta={}, **st)
    w.append_frame(**_frame(rng, 0.1))
    with pytest.raises(ValueError, match="earlier"):
        w.append_frame(**_frame(rng, 0.05))
    with pytest.raises(ValueError, match="8 values"):
        w.append_events([(0.1, 1, 0)])
    with pytest.raises(ValueError, match="status"):
        w.finish("running")
    w.finish("interrupted", "Ctrl-C")
    with pytest.raises(ValueError, match="closed"):
        w.append_frame(**_frame(rng, 0.2))
    bad = dict(st, wall_params=np.zeros((W, 7)))
    with pytest.raises(ValueError, match="wall_params"):
        RunWriter(tmp_path / "run2", meta={}, **bad)


def test_same_time_frame_replaces_last(tmp_path):
    rng = np.random.default_rng(4)
    w = RunWriter(tmp_path / "run", meta={}, **_statics(rng))
    w.append_frame(**_frame(rng, 0.0))
    w.append_frame(**_frame(rng, 0.1))
    again = _frame(rng, 0.1)
    w.append_frame(**again)
    w.finish("finished")
    run = RunDir(tmp_path / "run")
    assert run.n_frames == 2
    _assert_frame(run.frame(1), again)


INTERRUPTED = textwrap.dedent(
    """
    import os, sys
    import numpy as np
    from reports.run_io import RunWriter
    path = sys.argv[1]
    n = 4
    w = RunWriter(path, shape=np.full((n, 4), [1e-3, 1e-3, 2, 2]), kind=np.zeros(n),
                  wall_kind=[0], wall_params=np.zeros((1, 8)), wall_part=[0],
                  part_center=np.zeros((1, 2)), sensor_line=np.zeros((1, 4)),
                  meta={"report": {"cells": 10}})
    for k in range(6):
        t = 0.01 * k
        w.append_frame(t, np.full((n, 2), float(k)), np.zeros(n), np.zeros((n, 2)),
                       np.zeros(n), np.ones(n, bool), [0.5 * k], [[0.0, 0.0]])
        w.append_events([(t + 0.005, k % n, 0, 0.0, 0.0, 0.0, -1.0, 1)])
        w.save_checkpoint({"k": np.array(k)})
    # killed in the middle of writing an event row: no newline, files never closed
    w._events.write("0.0999,3,0,0.0")
    w._events.flush()
    os._exit(1)
    """
)


def test_interrupted_writer_leaves_readable_directory(tmp_path):
    path = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-c", INTERRUPTED, str(path)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 1, proc.stderr
    run = RunDir(path)
    assert run.status == "running"  # never finished
    assert run.n_frames == 6
    np.testing.assert_array_equal(run.times, 0.01 * np.arange(6))
    assert run.frame(5).pos[0].tolist() == [5.0, 5.0]
    ev = run.events()  # the partial last row is ignored
    assert ev.shape == (6,)
    np.testing.assert_allclose(ev["time"], 0.01 * np.arange(6) + 0.005)
    assert int(run.checkpoint()["k"]) == 5


def test_reopen_truncates_to_checkpoint(tmp_path):
    rng = np.random.default_rng(5)
    path = tmp_path / "run"
    w = RunWriter(path, meta={"report": {"cells": 3}}, **_statics(rng))
    frames = [_frame(rng, 0.1 * k) for k in range(10)]
    for k, f in enumerate(frames):
        w.append_frame(**f)
        w.append_events([(f["t"] + 0.05, 1, 0, 0, 0, 0, 0, 1)])
        if k == 5:
            w.save_checkpoint({"k": np.array(k), "arr": np.arange(4.0)})
    w.close()  # interrupted after frame 9, checkpoint at frame 5 (t = 0.5)

    w2 = RunWriter.reopen(path)
    assert w2.resume_t == pytest.approx(0.5)
    assert int(w2.resume_state["k"]) == 5
    np.testing.assert_array_equal(w2.resume_state["arr"], np.arange(4.0))
    run = RunDir(path)
    assert run.n_frames == 6 and run.status == "running"
    # events up to the checkpoint time only: 0.05 … 0.45 (the one at 0.55 came later)
    np.testing.assert_allclose(run.events()["time"], 0.1 * np.arange(5) + 0.05)
    run.close()
    # the resumed engine re-emits its starting frame, then continues
    w2.append_frame(**frames[5])
    for f in frames[6:]:
        w2.append_frame(**f)
        w2.append_events([(f["t"] - 0.05, 1, 0, 0, 0, 0, 0, 1)])
    w2.finish("finished")
    run = RunDir(path)
    assert run.n_frames == 10
    np.testing.assert_allclose(run.times, 0.1 * np.arange(10))
    for fr, ref in zip(run.frames(), frames):
        _assert_frame(fr, ref)
    times = run.events()["time"]
    assert np.all(np.diff(times) > 0) and times.size == 9
    assert run.meta["resumed"][0]["from_t"] == pytest.approx(0.5)


def test_reopen_without_checkpoint(tmp_path):
    rng = np.random.default_rng(6)
    w = RunWriter(tmp_path / "run", meta={}, **_statics(rng))
    w.append_frame(**_frame(rng, 0.0))
    w.close()
    with pytest.raises(ReportError, match="no checkpoint.npz"):
        RunWriter.reopen(tmp_path / "run")


def test_clear_errors(tmp_path):
    with pytest.raises(ReportError, match="no such run directory"):
        RunDir(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ReportError, match="no run.json"):
        RunDir(tmp_path / "empty")
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "run.json").write_text('{"status": "finished",')
    with pytest.raises(ReportError, match=r"run.json: corrupt JSON"):
        RunDir(bad)
    (bad / "run.json").write_text('{"status": "finished"}')
    run = RunDir(bad)
    with pytest.raises(ReportError, match="trajectory.h5: missing"):
        run.n_frames
    with pytest.raises(ReportError, match="events.csv: missing"):
        run.events()
    (bad / "trajectory.h5").write_bytes(b"not an hdf5 file at all")
    with pytest.raises(ReportError, match="unreadable HDF5"):
        RunDir(bad).n_frames
    (bad / "events.csv").write_text("when,who\n1,2\n")
    with pytest.raises(ReportError, match="bad header"):
        RunDir(bad).events()
    (bad / "events.csv").write_text(EVENTS_HEADER + "\n0.1,2,0,x,0,0,0,1\n")
    with pytest.raises(ReportError, match="line 2"):
        RunDir(bad).events()
    (bad / "checkpoint.npz").write_bytes(b"garbage")  # numpy took it for a pickle: "allow_pickle"
    with pytest.raises(ReportError, match=r"unreadable checkpoint \(not an .npz archive: cut off or "
                                          r"overwritten\)$"):
        RunDir(bad).checkpoint()
    assert str(ReportError("x")).count("\n") == 0
    assert os.path.exists(bad / "run.json")


def test_engine_callbacks_and_model_constructor(tmp_path):
    from types import SimpleNamespace

    rng = np.random.default_rng(8)
    st = _statics(rng)
    model = SimpleNamespace(**st)
    w = RunWriter.from_model(tmp_path / "run", model, meta={"seed": 1})
    f = _frame(rng, 0.25)
    state = {"pos": f["pos"], "t": np.float64(0.25)}
    w.on_frame(SimpleNamespace(**f, state=state))
    w.on_events([(0.2, 1, 0, 0, 0, 0, 0, -1)])
    with pytest.raises(ValueError, match="not a plain"):
        w.save_checkpoint({"bad": {"nested": 1}})
    w.finish("finished")
    run = RunDir(tmp_path / "run")
    _assert_frame(run.frame(0), f)
    assert run.checkpoint_time() == 0.25
    np.testing.assert_array_equal(run.checkpoint()["pos"], f["pos"])
    assert run.part_names == ["wheel", "housing"] and run.events().shape == (1,)


LIVE_WRITER = textwrap.dedent(
    """
    import sys
    import numpy as np
    from reports.run_io import RunWriter
    n = 3
    w = RunWriter(sys.argv[1], shape=np.full((n, 4), [1e-3, 1e-3, 2, 2]), kind=np.zeros(n),
                  wall_kind=[0], wall_params=np.zeros((1, 8)), wall_part=[0],
                  part_center=np.zeros((1, 2)), sensor_line=np.zeros((1, 4)), meta={})
    for k in range(3):
        w.append_frame(0.1 * k, np.full((n, 2), float(k)), np.zeros(n), np.zeros((n, 2)),
                       np.zeros(n), np.ones(n, bool), [0.0], [[0.0, 0.0]])
    print("ready", flush=True)
    sys.stdin.readline()  # keep the file open (and HDF5-locked) until the test has read it
    w.finish("finished")
    """
)


def test_read_while_another_process_writes(tmp_path):
    path = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-c", LIVE_WRITER, str(path)],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        run = RunDir(path)
        assert run.status == "running" and run.n_frames == 3
        assert run.frame(2).pos[0].tolist() == [2.0, 2.0]
        run.close()
    finally:
        proc.communicate("go\n", timeout=60)
    assert proc.returncode == 0
    assert RunDir(path).status == "finished"
