"""Stability watchdogs: refused time steps, deep overlap, NaN, tunnelling, a long blocky pile."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.engine import simulate
from solver.errors import SolverError
from solver.model import WALL_SEGMENT

from test_engine_scenes import R, make_model

FLOOR = (WALL_SEGMENT, -0.1, 0.0, 0.1, 0.0)


def test_dt_above_limit_is_refused_with_the_limit():
    m = make_model([[0.0, 0.01]], kn=1e8, dt=1e-4)
    with pytest.raises(SolverError, match=r"dt = 0\.0001 s is above the stable limit .* s for this "
                                          r"scene \(stiffest contact kn = 1e\+08 N/m, lightest "
                                          r"effective mass"):
        simulate(m)


def test_deep_overlap_stops_with_the_seeds_named():
    frames = []
    m = make_model([[0.0, 0.0], [1.2 * R, 0.0]], gravity=(0, 0), duration=1e-3)
    res = simulate(m, on_frame=frames.append)
    assert res.status == "failed"
    assert "seeds 0 and 1" in res.message and "deeper than 20%" in res.message
    assert "t = 0 s" in res.message and "dt too large or stiffness too low" in res.message
    assert frames == []  # no good frame to emit


def test_nan_state_is_detected():
    frames = []
    m = make_model([[0.0, 0.01], [0.02, 0.01]], vel=[[0.0, 0.0], [np.nan, 0.0]], duration=1e-3,
                   output_interval=1e-4)
    res = simulate(m, on_frame=frames.append)
    assert res.status == "failed"
    assert res.message.startswith("seed 1: non-finite position or velocity at t = ")


def test_tunnelling_through_a_wall_is_detected():
    """A seed in contact with the floor moving 1.5 radii per step crosses its centre through
    the segment: stopped with the tunnelling message (soft wall, large dt)."""
    frames = []
    m = make_model([[0.0, 0.9 * R]], vel=[[0.0, -45.0]], walls=[FLOOR], kn=1.0, dt=1e-4,
                   duration=1e-2, output_interval=1e-2)
    res = simulate(m, on_frame=frames.append)
    assert res.status == "failed"
    assert res.message.startswith("seed 0: its centre tunnelled through wall 0 at t = 0.0001 s")
    assert len(frames) == 1 and frames[0].t == 0.0  # the last good frame was emitted


def test_no_nan_in_a_dense_pile_of_flat_blocky_seeds():
    """30 seeds, n = 8-10, aspect up to 1:3, poured into a small box: 1e5 steps, no failure."""
    rng = np.random.default_rng(7)
    n = 30
    A = rng.uniform(0.0024, 0.003, n)
    asp = rng.uniform(1.0, 3.0, n)
    ex = rng.uniform(8.0, 10.0, n)
    shape = np.column_stack([A, A / asp, ex, ex])
    W = 0.03
    pos = np.array([[0.004 + 0.0065 * (k % 4), 0.004 + 0.0065 * (k // 4)] for k in range(n)])
    walls = [(WALL_SEGMENT, 0, 0, W, 0), (WALL_SEGMENT, 0, 0, 0, 0.3), (WALL_SEGMENT, W, 0, W, 0.3)]
    m = make_model(pos, shape=shape, theta=rng.uniform(0, np.pi, n), walls=walls, kn=2e3, e=0.3,
                   mu=0.5, dt=1e-5, duration=1.0, output_interval=0.25)
    frames = []
    res = simulate(m, on_frame=frames.append, checkpoint_every_frame=False)
    assert res.status == "finished", res.message
    assert res.steps == 100000
    f = frames[-1]
    assert np.all(np.isfinite(f.pos)) and f.alive.all()
    assert f.pos[:, 1].max() < 0.05 and np.abs(f.vel).max() < 0.05  # settled in the box
    assert res.counters["pp_failures"] == 0 and res.counters["wall_failures"] == 0


def test_area_law_is_accepted_now_wired():
    """NORMAL_AREA used to be refused; it is wired in (tests/test_area_law.py checks the law)."""
    m = make_model([[0.0, 0.01]], normal_law=2)
    assert simulate(m).status == "finished"
