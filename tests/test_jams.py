"""Jammed seeds (`[run] on_jam`, `solver.model.Model.on_jam`): a seed squeezed between a moving
part and a fixed one stops the run ("stop", the default) or is taken out as jammed, logged and
counted, while the run goes on for the others ("remove").

Real simulations (solver.engine.simulate and `seedsim run` through the pipeline), no mocks.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from modeler import SceneError, load_scene
from modeler.compile import compile_scene
from solver.engine import DEEP_OVERLAP_FRACTION, JAM_MIN, simulate
from solver.errors import SolverError
from solver.model import Model
from test_engine_scenes import R, make_model
from test_modeler_support import BASE, edit, make_scene


def _with(model: Model, **changes) -> Model:
    fields = {f: getattr(model, f) for f in model.__dataclass_fields__}
    fields.update(changes)
    return Model(**fields)


def _piston(ys, *, free=None, on_jam="remove", duration=0.04) -> Model:
    """Discs at (0, y) for y in ys between a fixed wall at x = +R (part 0) and a wall at x = -R
    (part 1, "piston") that moves +x at 0.1 m/s for 0.02 s, 2 mm: with the same stiffness on both
    walls each disc overlaps each wall by 1 mm, beyond the deep-overlap limit (20 % of R =
    0.6 mm). `free`: one more
    disc at that (x, y), clear of both walls, falling freely."""
    pos = [(0.0, y) for y in ys]
    if free is not None:
        pos.append(free)
    model = make_model(pos, walls=[(0, R, -0.05, R, 0.05), (0, -R, -0.05, -R, 0.05)],
                       wall_part=[0, 1],
                       parts=[dict(motion=0), dict(motion=2, t=[0.0, 0.02, 0.0201],
                                                   vel=[[0.1, 0.0], [0.1, 0.0], [0.0, 0.0]])],
                       gravity=(0.0, 0.0) if free is None else (0.0, -9.81), dt=5e-6,
                       duration=duration, output_interval=0.01, domain=(-0.2, -0.5, 0.2, 0.2))
    return _with(model, on_jam=on_jam, part_names=("casing", "piston"))


def _run(model, **kw):
    frames = []
    result = simulate(model, on_frame=frames.append, **kw)
    return result, frames


def test_a_jam_stops_the_run_by_default():
    result = simulate(_piston([0.0], on_jam="stop"), checkpoint_every_frame=False)
    assert result.status == "failed"
    assert "seed 0: overlap with wall 0 deeper than 20% of its smaller semi-axis" in result.message
    # the message names what pinched it and the way out, not the time step
    assert result.message.endswith(
        "(caught between 'casing' and 'piston': a gap of the drawing narrower than the seed there; "
        '[run] on_jam = "remove" takes such seeds out as jammed and goes on)')
    assert result.jams == ()


def test_a_seed_pressed_against_a_moving_part_alone_is_named_as_a_likely_jam():
    """Two discs in a row between the piston and the casing (moved to x = 3 R): the first one
    touches only the moving piston and the other disc, so the stop (the discs' overlap) names the
    piston and on_jam rather than only the time step."""
    model = _piston([0.0], free=(2.0 * R, 0.0), on_jam="stop")
    params = model.wall_params.copy()
    params[0, [0, 2]] = 3.0 * R
    result = simulate(_with(model, wall_params=params), checkpoint_every_frame=False)
    assert result.status == "failed"
    assert result.message.startswith("seeds 0 and 1: overlap")   # the two discs squeezed together
    assert "(pressed against the moving part 'piston', likely by other seeds" in result.message
    assert 'on_jam = "remove"' in result.message


def test_a_jam_against_one_part_is_told_apart_from_a_pinch():
    """The same two discs with on_jam = "remove": the jam is seed 0 driven by the piston into seed
    1, which the casing holds. No second part touched seed 0, so the log says it was pressed
    against the piston by other seeds, not caught in a gap of the drawing; the counts by kind
    (`reports.run_io.jam_counts`) say so too, and judge a run logged before the kinds by the
    parts each jam touched."""
    from reports.run_io import jam_counts, jam_summary
    from solver.engine import JAM_PRESSED

    model = _piston([0.0], free=(2.0 * R, 0.0))
    params = model.wall_params.copy()
    params[0, [0, 2]] = 3.0 * R
    result, _ = _run(_with(model, wall_params=params))
    assert result.status == "finished", result.message
    jam = result.jams[0]
    assert jam["cause"] == "seed" and jam["parts"] == ["piston"] and jam["kind"] == JAM_PRESSED
    assert jam["message"].endswith(
        "pressed into seed 1 deeper than 20% of the smaller semi-axis, pressed against 'piston' "
        "by other seeds (no second part touched it)"), jam["message"]
    pinch, _ = _run(_piston([0.0]))
    logged = [*result.jams, *pinch.jams, {"parts": ["a", "b"]}, {"parts": []}, {"parts": ["a"]}]
    assert jam_counts(logged) == {"between parts": 2, "against one part": 2, "between seeds": 1}
    assert jam_summary(result.jams) == "1 against one part"


def test_remove_takes_the_jammed_seed_out_logs_it_and_finishes():
    result, frames = _run(_piston([0.0]))
    assert result.status == "finished", result.message
    assert result.t_end == pytest.approx(0.04)
    assert len(result.jams) == 1
    jam = result.jams[0]
    assert jam["seed"] == 0 and jam["cause"] == "wall" and jam["wall"] == 0 and jam["other"] == -1
    assert "seed 0 jammed" in jam["message"] and "part 'casing' (wall 0)" in jam["message"]
    assert jam["parts"] == ["casing", "piston"] and jam["kind"] == "between parts"
    assert jam["message"].endswith("caught between 'casing' and 'piston'")
    # the two equal walls share the squeeze: each overlap reaches 20 % of R (0.6 mm) when the piston
    # has moved 1.2 mm, at 12 ms, with the disc's centre moved half of that
    assert 0.0118 < jam["t"] < 0.0125
    assert jam["x"] == pytest.approx(DEEP_OVERLAP_FRACTION * R, abs=2e-5)
    c = result.counters
    assert c["jammed"] == 1 and c["born"] == 1
    assert c["born"] == c["alive"] + c["removed_sensor"] + c["left_domain"] + c["jammed"]
    # frames before the jam have the seed alive, frames after it do not
    assert frames[0].alive[0] and not frames[-1].alive[0]

    # a model that knows where its walls were drawn names the entity too (the modeler's models
    # do), and runs the same
    model = _piston([0.0])
    names = tuple(f"LINE {k + 1:X} on layer W{k}" for k in range(model.n_walls))
    named, _ = _run(_with(model, wall_names=names))
    assert "part 'casing' (wall 0, LINE 1 on layer W0)" in named.jams[0]["message"]
    assert named.jams[0]["message"].endswith(
        "caught between 'casing' (LINE 1 on layer W0) and 'piston' (LINE 2 on layer W1)")
    assert {k: v for k, v in named.jams[0].items() if k != "message"} == {
        k: v for k, v in jam.items() if k != "message"}
    stopped = simulate(_with(_piston([0.0], on_jam="stop"), wall_names=names),
                       checkpoint_every_frame=False)
    assert "seed 0: overlap with wall 0 (LINE 1 on layer W0) deeper than 20%" in stopped.message
    # the stop says where the seed was, as the jam log does (the same step of the same motion)
    j = named.jams[0]
    assert f"at t = {j['t']:.6g} s, at ({j['x'] * 1e3:.2f}, {j['y'] * 1e3:.2f}) mm" in stopped.message
    assert ("caught between 'casing' (LINE 1 on layer W0) and 'piston' (LINE 2 on layer W1)"
            in stopped.message), stopped.message


def test_the_other_seeds_run_on_exactly_as_without_the_jammed_one():
    free = (0.05, 0.0)  # clear of the piston and the casing
    with_jam, frames_a = _run(_piston([0.0], free=free))
    alone, frames_b = _run(_piston([], free=free))
    assert with_jam.status == alone.status == "finished"
    assert len(with_jam.jams) == 1 and alone.jams == ()
    np.testing.assert_array_equal(frames_a[-1].pos[1], frames_b[-1].pos[0])
    np.testing.assert_array_equal(frames_a[-1].vel[1], frames_b[-1].vel[0])


def test_too_many_jams_fail_the_run():
    ys = [0.007 * (k - 3) for k in range(JAM_MIN + 2)]   # 7 discs, 7 mm apart along the piston
    result = simulate(_piston(ys), checkpoint_every_frame=False)
    assert result.status == "failed"
    assert f"{JAM_MIN + 1} of the {JAM_MIN + 2} seeds fed jammed (more than 10%)" in result.message
    assert result.counters["jammed"] == JAM_MIN + 1


def test_a_resumed_run_keeps_its_jams_and_ends_as_the_uninterrupted_one():
    model = _piston([0.0, 0.02], free=(0.05, 0.0))
    full, frames_full = _run(model)
    first, frames_first = _run(model, max_steps=3000)   # stops at t = 15 ms, after the jams
    assert first.t_end == pytest.approx(0.015) and len(first.jams) == 2
    rest, frames_rest = _run(model, resume=frames_first[-1].state)
    assert rest.status == full.status == "finished"
    assert rest.jams == full.jams and len(full.jams) == 2
    np.testing.assert_array_equal(frames_rest[-1].pos, frames_full[-1].pos)
    assert rest.counters == {**full.counters, "overflow_regrowths": rest.counters["overflow_regrowths"]}

    # a checkpoint written before the walls of the pinching parts were logged (9 columns) resumes:
    # its jams keep their seeds, times and parts, and say "caught between" without the walls
    old = dict(frames_first[-1].state)
    old["jam_log"] = np.asarray(old["jam_log"])[:, :9]
    named = _with(model, wall_names=("LINE 1 on layer A", "LINE 2 on layer B"))
    resumed, _ = _run(named, resume=old)
    assert len(resumed.jams) == 2 and resumed.t_end == full.t_end
    for before, after in zip(full.jams, resumed.jams):
        assert {k: v for k, v in after.items() if k != "message"} == {
            k: v for k, v in before.items() if k != "message"}
        assert after["message"].endswith("caught between 'casing' and 'piston'")


def test_model_on_jam_is_validated():
    with pytest.raises(SolverError, match=r"Model.on_jam = 'ignore': expected \"stop\" or \"remove\""):
        simulate(_piston([0.0], on_jam="ignore"))


def test_scene_on_jam_is_validated(tmp_path):
    path = make_scene(tmp_path, edit(BASE, "seed = 7\n", 'seed = 7\non_jam = "crush"\n'))
    with pytest.raises(SceneError) as err:
        load_scene(path)
    msg = str(err.value)
    assert "run.on_jam" in msg and "stop" in msg and "remove" in msg and "\n" not in msg


def test_seedsim_run_writes_the_jams_to_run_json(tmp_path):
    """The pipeline: `[run] on_jam = "remove"` reaches the engine, and run.json and stats.json
    carry the log and the count."""
    from reports.stats import write_stats
    from seedsim.pipeline import run_scene

    text = edit(BASE, "seed = 7\n", 'seed = 7\non_jam = "remove"\n')
    path = make_scene(tmp_path, text)
    out = run_scene(path, out=tmp_path / "run", quiet=True, report=False, max_steps=200)
    meta = json.loads((out.run_dir / "run.json").read_text())
    assert meta["jams"] == [] and meta["counters"]["jammed"] == 0
    model = compile_scene(load_scene(path))
    model = model[0] if isinstance(model, tuple) else model
    assert model.on_jam == "remove"
    stats = write_stats(out.run_dir)
    assert stats["jammed"]["count"] == 0


def _hash_as_before(model, fields):
    """The run fingerprint as `seedsim.pipeline` wrote it when the Model had only `fields`."""
    import hashlib

    h = hashlib.sha256()
    for name in fields:
        v = getattr(model, name)
        h.update(name.encode())
        if isinstance(v, np.ndarray):
            h.update(str(v.dtype).encode())
            h.update(str(v.shape).encode())
            h.update(np.ascontiguousarray(v).tobytes())
        else:
            h.update(repr(v).encode())
    return h.hexdigest()


def test_runs_written_before_on_jam_existed_can_still_resume():
    from seedsim.pipeline import _LABEL_FIELDS, model_fingerprints

    names = [f for f in Model.__dataclass_fields__ if f not in _LABEL_FIELDS]
    session3 = [f for f in names if f != "on_jam"]
    session2 = [f for f in session3 if f != "wall_compliant"]
    stop = _piston([0.0], on_jam="stop")
    assert {_hash_as_before(stop, session3), _hash_as_before(stop, session2),
            _hash_as_before(stop, names)} == model_fingerprints(stop)
    # where the walls were drawn is a label, not the model: a run made before wall_names existed
    # (or from a drawing whose layers were renamed) resumes
    labelled = _with(stop, wall_names=tuple(f"LINE {k} on layer A" for k in range(stop.n_walls)))
    assert model_fingerprints(labelled) == model_fingerprints(stop)
    # a model that uses the new field is not the model an older run was made with
    remove = _piston([0.0], on_jam="remove")
    assert model_fingerprints(remove) == {_hash_as_before(remove, names)}
