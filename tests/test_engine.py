"""Engine loop: resume, conservation of seeds, sensor timing, births, threads, neighbour lists."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.broadphase import _build_pairs, pair_list_naive
from solver.engine import simulate
from solver.model import WALL_ARC, WALL_SEGMENT

from test_engine_scenes import R, make_model

BOX = [(WALL_SEGMENT, 0.0, 0.0, 0.06, 0.0), (WALL_SEGMENT, 0.0, 0.0, 0.0, 0.2),
       (WALL_SEGMENT, 0.06, 0.0, 0.06, 0.2)]


def _pile(n=24, shape=None, **kw):
    pos = np.array([[0.006 + 0.0075 * (k % 7), 0.005 + 0.0075 * (k // 7)] for k in range(n)])
    pos += np.random.default_rng(1).uniform(-5e-4, 5e-4, pos.shape)
    theta = np.random.default_rng(2).uniform(0, np.pi, n)
    return make_model(pos, shape=shape, theta=theta, walls=BOX, **kw)


@pytest.mark.parametrize("shape", [None, [[0.0035, 0.0025, 3.0, 3.0]]], ids=["discs", "superellipses"])
def test_resume_from_a_frame_is_bitwise_identical(shape):
    m = _pile(shape=shape, duration=0.03, output_interval=0.005)
    full = []
    r_full = simulate(m, on_frame=full.append)
    assert r_full.status == "finished"
    part = []
    calls = [0]

    def stop():
        calls[0] += 1
        return calls[0] > 3  # stop after three chunks (t = 0.015 s)

    r1 = simulate(m, on_frame=part.append, stop=stop)
    assert r1.status == "interrupted" and part[-1].t == pytest.approx(0.015)
    rest = []
    r2 = simulate(m, on_frame=rest.append, resume=part[-1].state)
    assert r2.status == "finished" and r2.steps == r_full.steps
    assert rest[0].t > part[-1].t  # the resume point's frame is not repeated
    a, b = full[-1], rest[-1]
    for k in ("pos", "theta", "vel", "omega"):
        assert np.array_equal(getattr(a, k), getattr(b, k)), k
    assert r2.counters["rebuilds"] == r_full.counters["rebuilds"]


def test_resuming_one_state_twice_repeats_the_same_run():
    """`seedsim bench speed --repeat` times the same window several times from one state: that
    is the same work only if a resume leaves the state (and the model) as they were."""
    import copy

    m = _pile(duration=0.02, output_interval=0.01)
    first = []
    simulate(m, on_frame=first.append, max_steps=int(round(0.01 / m.dt)))
    assert first[-1].t == pytest.approx(0.01)
    state = first[-1].state
    before = copy.deepcopy(state)
    pos0 = m.pos.copy()
    runs = []
    for _ in range(2):
        frames = []
        r = simulate(m, on_frame=frames.append, resume=state)
        assert r.status == "finished"
        runs.append(frames[-1])
    for k in ("pos", "theta", "vel", "omega"):
        assert np.array_equal(getattr(runs[0], k), getattr(runs[1], k)), k
    assert np.array_equal(m.pos, pos0)
    for k, v in before.items():
        if isinstance(v, np.ndarray):
            assert np.array_equal(state[k], v), k


def test_max_steps_on_a_resume_counts_from_the_resume_and_says_so():
    """`max_steps` is this call's: a resume with max_steps = k takes k more steps, and its message
    gives the total as the step counter does (it read as if k steps were all)."""
    m = _pile(duration=0.03, output_interval=0.005)
    k = int(round(0.01 / m.dt))
    frames = []
    first = simulate(m, on_frame=frames.append, max_steps=k)
    assert first.message == f"stopped after max_steps = {k} steps at t = 0.01 s"
    more = simulate(m, resume=frames[-1].state, max_steps=k)
    assert more.steps == 2 * k and more.t_end == pytest.approx(0.02)
    assert more.message == f"stopped after max_steps = {k} steps more ({2 * k} in all) at t = 0.02 s"


def test_two_threads_give_the_same_result_as_one():
    res = {}
    for th in (1, 2):
        frames = []
        simulate(_pile(duration=0.01, threads=th), on_frame=frames.append,
                 checkpoint_every_frame=False)
        res[th] = frames[-1]
    assert np.array_equal(res[1].pos, res[2].pos) and np.array_equal(res[1].omega, res[2].omega)


def test_discs_in_a_turning_drum_one_thread_as_two():
    """Discs against each other and a turning drum (moving-part frames, the disc pair loop, the
    kick's end-of-step screen): one thread and two give the same numbers, bit for bit."""
    pos = np.array([[0.007 * (k % 4 - 1.5), -0.012 + 0.007 * (k // 4)] for k in range(8)])
    res = {}
    for th in (1, 2):
        m = make_model(pos, walls=[(WALL_ARC, 0.0, 0.0, 0.02, 0.0, 2 * math.pi)],
                       parts=[dict(motion=1, center=(0, 0), t=[0.0], omega=[3.0])], mu=0.8,
                       duration=0.05, output_interval=0.05, threads=th)
        frames = []
        assert simulate(m, on_frame=frames.append, checkpoint_every_frame=False).status == "finished"
        res[th] = frames[-1]
    for k in ("pos", "vel", "omega", "theta"):
        assert np.array_equal(getattr(res[1], k), getattr(res[2], k)), k
    assert np.abs(res[1].omega).max() > 1.0  # the drum has set them turning


def test_conservation_births_sensor_removal_and_domain_exit():
    """Seeds born over time into a funnel-less drop: a removing sensor catches some, others leave
    the domain sideways; born = alive + removed_sensor + left_domain at every frame."""
    n = 30
    x = np.where(np.arange(n) % 3 == 0, 0.05, 0.0)          # every third seed falls outside
    pos = np.column_stack([x, np.full(n, 0.05)])
    vel = np.column_stack([np.where(np.arange(n) % 3 == 0, 2.0, 0.0), np.full(n, -1.0)])
    t_birth = np.arange(n) * 0.005                          # one seed every 5 ms at the same spot
    m = make_model(pos, vel=vel, t_birth=t_birth, sensors=[(-0.02, 0.0, 0.02, 0.0)],
                   sensor_remove=[True], domain=(-0.06, -0.5, 0.06, 0.2), duration=0.3,
                   output_interval=0.01)
    frames, events = [], []
    res = simulate(m, on_frame=frames.append, on_events=events.extend)
    assert res.status == "finished"
    c = res.counters
    assert c["born"] == n and c["removed_sensor"] > 0 and c["left_domain"] > 0
    assert c["born"] == c["alive"] + c["removed_sensor"] + c["left_domain"]
    for f in frames:
        st = f.state["status"]
        born = int((st != 0).sum())
        assert born == int(f.alive.sum()) + int((st == 2).sum()) + int((st == 3).sum())
        # seed k is born at its birth time or later (never earlier)
        assert np.all(t_birth[st != 0] <= f.t + 1e-12)
    assert len(events) == c["removed_sensor"]
    assert all(e[7] == -1 for e in events)  # crossed downwards: to the right of (-0.02,0)->(0.02,0)


@pytest.mark.parametrize("threads", [1, 2])
def test_domain_exit_without_sensors(threads):
    """Without sensors the end-of-step pass runs only when the kick's screen flags a seed (not
    finite, or outside the domain): four seeds in free flight leave through the four sides, each
    removed at the step its centre crossed, and a fifth stays."""
    p0 = np.array([[0.0, 0.0], [0.0, 0.02], [0.015, 0.0], [-0.015, 0.01], [-0.005, 0.03]])
    v = np.array([[1.0, 0.0], [-2.0, 0.0], [0.0, 1.4], [0.0, -0.9], [0.1, 0.1]])
    lo, hi = np.array([-0.0305, -0.0105]), np.array([0.0205, 0.0405])
    m = make_model(p0, vel=v, gravity=(0.0, 0.0), domain=(*lo, *hi), duration=0.03,
                   output_interval=1e-3, threads=threads)
    frames = []
    res = simulate(m, on_frame=frames.append)
    assert res.status == "finished" and res.counters["left_domain"] == 4
    # ballistic exits x = p0 + v t (paths more than two radii apart), none near a frame time
    with np.errstate(divide="ignore", invalid="ignore"):
        t_side = np.where(v > 0, (hi - p0) / v, np.where(v < 0, (lo - p0) / v, np.inf))
    t_exit = t_side.min(axis=1)
    assert np.all(t_exit[:4] < 0.03) and t_exit[4] > 0.03
    assert np.all(np.abs(t_exit[:4] / 1e-3 - np.round(t_exit[:4] / 1e-3)) > 0.02)
    for f in frames:
        assert np.array_equal(f.alive, f.t < t_exit), f.t


def test_birth_waits_while_the_spot_is_occupied():
    """Seed 1 is due at 1 ms on top of seed 0 (resting on the floor): it is born only once seed 0
    has been pushed away... here seed 0 never moves, so seed 1 stays unborn."""
    m = make_model([[0.0, R], [0.0, R + 0.5 * R]], t_birth=[0.0, 1e-3], walls=[BOX[0]],
                   duration=0.01, output_interval=0.005)
    frames = []
    res = simulate(m, on_frame=frames.append)
    assert res.status == "finished"
    assert res.counters["born"] == 1 and not frames[-1].alive[1]
    m2 = make_model([[0.0, R], [0.0, 4 * R]], t_birth=[0.0, 1e-3], walls=[BOX[0]],
                    duration=0.01, output_interval=0.005)
    res2 = simulate(m2)
    assert res2.counters["born"] == 2


@pytest.mark.parametrize("shape", [None, [[0.0035, 0.0025, 3.0, 3.0]]], ids=["disc", "superellipse"])
def test_birth_waits_while_a_moving_wall_covers_the_spot(shape):
    """A feed's places are checked against the walls at t = 0; a part that moves in later (a
    slide, a wheel's tooth) covered a place, and the seed due there was born across its wall and
    stopped the run as a "jam". A bar 20 mm long at the spot's height slides left at 1 m/s: it
    covers the spot (x = 0) from t = 10 ms to 30 ms, so the seed due at 15 ms waits until the
    bar's right end is a bounding radius past it (t = 30 ms + r_b / (1 m/s)), then is born on
    the first retry after that (every BIRTH_RETRY_STEPS = 1 ms here)."""
    from solver.engine import BIRTH_RETRY_STEPS
    from solver.model import MOTION_TRANSLATE
    from solver.shapes import bounding_radius

    y = 0.05
    bar = (WALL_SEGMENT, 0.01, y, 0.03, y)
    parts = [dict(motion=0), dict(motion=MOTION_TRANSLATE, t=[0.0], vel=[[-1.0, 0.0]])]
    m = make_model([[0.0, y]], shape=shape, t_birth=[0.015], walls=[bar], wall_part=[1], parts=parts,
                   gravity=(0.0, 0.0), duration=0.04, output_interval=0.0005)
    frames = []
    res = simulate(m, on_frame=frames.append)
    assert res.status == "finished" and res.counters["born"] == 1, res.message
    rb = R if shape is None else float(bounding_radius(np.asarray(shape))[0])
    born = min(f.t for f in frames if f.alive[0])
    clear = 0.03 + rb  # [s]: the bar's right end a bounding radius left of the spot
    retry = BIRTH_RETRY_STEPS * m.dt
    assert clear - 1e-9 < born <= clear + retry + m.output_interval + 1e-9, born
    assert all(np.hypot(*(f.pos[0] - [0.0, y])) < 1e-12 for f in frames if f.alive[0])  # untouched


@pytest.mark.parametrize("shape", [None, [[0.0035, 0.0025, 3.0, 3.0]]], ids=["disc", "superellipse"])
def test_birth_waits_while_a_moving_body_covers_the_spot(shape):
    """A closed outline sweeping over a birth place covers it with its body, clear of its walls:
    a square block 20 mm wide slides left at 1 m/s past the spot (x = 0) from t = 10 ms to 30 ms.
    At 15 ms, when the seed is due, the spot is 5 mm inside the block's left side and 10 mm from
    its top and bottom, farther than a bounding radius from every wall, so only the outline's
    inside tells it is taken. The seed waits as for a wall: born after the right side has passed
    by a bounding radius, untouched (it was born inside the block and shot out before)."""
    from solver.engine import BIRTH_RETRY_STEPS
    from solver.model import MOTION_TRANSLATE
    from solver.shapes import bounding_radius

    y = 0.05
    x0, x1, h = 0.01, 0.03, 0.01
    block = [(WALL_SEGMENT, x0, y - h, x1, y - h), (WALL_SEGMENT, x1, y - h, x1, y + h),
             (WALL_SEGMENT, x1, y + h, x0, y + h), (WALL_SEGMENT, x0, y + h, x0, y - h)]
    parts = [dict(motion=0), dict(motion=MOTION_TRANSLATE, t=[0.0], vel=[[-1.0, 0.0]])]
    m = make_model([[0.0, y]], shape=shape, t_birth=[0.015], walls=block, wall_part=[1] * 4,
                   parts=parts, gravity=(0.0, 0.0), duration=0.04, output_interval=0.0005)
    rb = R if shape is None else float(bounding_radius(np.asarray(shape))[0])
    assert rb + 0.1 * rb < 0.005  # the spot is clear of the walls at 15 ms
    frames = []
    res = simulate(m, on_frame=frames.append)
    assert res.status == "finished" and res.counters["born"] == 1, res.message
    born = min(f.t for f in frames if f.alive[0])
    clear = 0.03 + rb  # [s]: the block's right side a bounding radius left of the spot
    retry = BIRTH_RETRY_STEPS * m.dt
    assert clear - 1e-9 < born <= clear + retry + m.output_interval + 1e-9, born
    assert all(np.hypot(*(f.pos[0] - [0.0, y])) < 1e-12 for f in frames if f.alive[0])


def test_loop_walls_keeps_closed_outlines_only():
    """The walls the birth test counts as outlines: a square with a stick from one corner and a
    loose segment beside it keep the square's four sides; a full circle stays, a half one goes;
    walls of a part not asked about are left out."""
    from solver.engine import _loop_walls
    from solver.walls import wall_joints

    sq = [(0, 0, 1, 0), (1, 0, 1, 1), (1, 1, 0, 1), (0, 1, 0, 0)]
    rows = [(WALL_SEGMENT, *q) for q in sq]
    rows += [(WALL_SEGMENT, 1, 1, 2, 2), (WALL_SEGMENT, 2, 2, 3, 2), (WALL_SEGMENT, 5, 0, 6, 0)]
    rows += [(WALL_ARC, 8, 0, 1, 0, 2 * math.pi), (WALL_ARC, 8, 5, 1, 0, math.pi)]
    kind = np.array([r[0] for r in rows], dtype=np.int64)
    params = np.zeros((len(rows), 8))
    for k, r in enumerate(rows):
        params[k, :len(r) - 1] = r[1:]
    joint, _, _ = wall_joints(kind, params)
    got = _loop_walls(kind, params, joint, np.ones(len(rows), dtype=bool))
    assert got.tolist() == [True] * 4 + [False] * 3 + [True, False]
    among = np.array([False] + [True] * 8)
    assert not _loop_walls(kind, params, joint, among)[:4].any()  # one side alone is no loop
    # a spoke across the square (corner to corner) makes T joints: the even-odd count would take
    # it for an outline, so the square is left to the wall test
    spoke = np.vstack([params[:4], [[0, 0, 1, 1, 0, 0, 0, 0]]])
    jk = np.zeros(5, dtype=np.int64)
    j5, _, _ = wall_joints(jk, spoke)
    assert not _loop_walls(jk, spoke, j5, np.ones(5, dtype=bool)).any()


def test_birth_inside_a_turning_drum_is_not_delayed():
    """The chamber of a drum is inside its closed outline from the start: a turning drum (a full
    circle, and a polygon of eight sides) does not sweep over it, so a seed due there at 5 ms is
    born at 5 ms, while a closed part it is not inside of leaves it alone too."""
    from solver.model import MOTION_ROTATE

    r = 0.03
    octagon = [(WALL_SEGMENT, r * math.cos(k * math.pi / 4), r * math.sin(k * math.pi / 4),
                r * math.cos((k + 1) * math.pi / 4), r * math.sin((k + 1) * math.pi / 4))
               for k in range(8)]
    for walls in ([(WALL_ARC, 0.0, 0.0, r, 0.0, 2 * math.pi)], octagon):
        parts = [dict(motion=0), dict(motion=MOTION_ROTATE, center=(0, 0), t=[0.0], omega=[20.0])]
        m = make_model([[0.0, -0.02], [0.01, 0.0]], t_birth=[0.0, 0.005], walls=walls,
                       wall_part=[1] * len(walls), parts=parts, duration=0.01,
                       output_interval=0.0005)
        frames = []
        res = simulate(m, on_frame=frames.append)
        assert res.status == "finished" and res.counters["born"] == 2, res.message
        born = min(f.t for f in frames if f.alive[1])  # the first frame after its birth
        assert 0.005 - 1e-9 < born <= 0.005 + m.output_interval + 1e-9, born  # retry: 6 ms


def test_sensor_event_time_in_free_fall():
    h = 0.1
    m = make_model([[0.0, h]], sensors=[(-0.01, 0.0, 0.01, 0.0)], sensor_remove=[False],
                   duration=0.2, output_interval=0.05, dt=1e-5)
    events = []
    res = simulate(m, on_events=events.extend)
    assert len(events) == 1
    t, particle, sensor, x, y, vx, vy, direction = events[0]
    assert particle == 0 and sensor == 0 and direction == -1
    assert t == pytest.approx(math.sqrt(2 * h / 9.81), abs=2e-5)
    assert vy == pytest.approx(-math.sqrt(2 * 9.81 * h), rel=1e-3)
    assert y == pytest.approx(0.0, abs=1e-12)
    assert res.counters["removed_sensor"] == 0


def test_neighbour_list_matches_naive_reference():
    rng = np.random.default_rng(5)
    n = 300
    pos = rng.uniform(0, 0.1, (n, 2))
    rb = rng.uniform(0.001, 0.003, n)
    skin = 0.001
    alive = np.ones(n, np.uint8)
    cap = 20000
    z = lambda *s: np.zeros(s)  # noqa: E731
    ostart = np.zeros(n + 1, np.int64)
    nstart = np.zeros(n + 1, np.int64)
    nj = np.zeros(cap, np.int64)
    cnt, need = _build_pairs(n, pos, rb, alive, skin, ostart, np.zeros(1, np.int64), z(1, 2),
                             z(1, 4), nstart, nj, z(cap, 2), z(cap, 4))
    got = sorted((i, int(nj[e])) for i in range(n) for e in range(nstart[i], nstart[i + 1]))
    assert got == pair_list_naive(pos, rb, skin)
    small = np.zeros(5, np.int64)
    cnt2, need2 = _build_pairs(n, pos, rb, alive, skin, ostart, np.zeros(1, np.int64), z(1, 2),
                               z(1, 4), nstart, small, z(5, 2), z(5, 4))
    assert cnt2 == -1 and need2 == cnt  # overflow reports the size it needs


def test_capacity_regrowth_keeps_every_contact():
    """The engine starts with small lists and grows them x1.5 on overflow, rerunning the step:
    the result is bitwise that of a run that had the room from the start (resumed from the
    t = 0 frame, whose lists already have the grown capacity)."""
    pos = np.array([[0.005 + 0.0062 * (k % 8), 0.0031 + 0.0062 * (k // 8)] for k in range(48)])
    m = make_model(pos, walls=BOX, duration=0.01, output_interval=0.01)
    frames = []
    res = simulate(m, on_frame=frames.append)
    assert res.counters["overflow_regrowths"] >= 1
    assert frames[0].state["pair_cap"] > 64
    again = []
    res2 = simulate(m, on_frame=again.append, resume=frames[0].state)
    assert res2.counters["overflow_regrowths"] == res.counters["overflow_regrowths"]  # carried
    assert np.array_equal(again[-1].pos, frames[-1].pos)


def test_seed_in_a_rotating_drum_stays_inside():
    """Disc-arc path and moving-part frame: a seed in a full-circle drum rotating at 3 rad/s."""
    m = make_model([[0.0, -0.02 + R + 1e-5]], walls=[(WALL_ARC, 0.0, 0.0, 0.02, 0.0, 2 * math.pi)],
                   parts=[dict(motion=1, center=(0, 0), t=[0.0], omega=[3.0])], mu=0.8,
                   duration=0.3, output_interval=0.1)
    frames = []
    res = simulate(m, on_frame=frames.append)
    assert res.status == "finished", res.message
    r = np.hypot(*frames[-1].pos[0])
    assert r < 0.02 - 0.9 * R and r > 0.02 - 1.2 * R   # against the wall, inside the drum
    # friction spins the seed up until it rolls on the moving wall without slipping: the slip
    # velocity at the contact point, v + w_seed x (p - c) - W x p, vanishes (this needs the
    # wall velocity at the contact point in the force law)
    f = frames[-1]
    c = f.pos[0]
    p = c / np.hypot(*c) * 0.02
    wall_v = 3.0 * np.array([-p[1], p[0]])
    seed_v = f.vel[0] + f.omega[0] * np.array([-(p - c)[1], (p - c)[0]])
    assert np.hypot(*(seed_v - wall_v)) < 0.05 * np.hypot(*wall_v)
    assert f.omega[0] > 5.0
