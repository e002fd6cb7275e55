"""Seeding-uniformity statistics against hand-worked event sequences."""

import json

import numpy as np
import pytest

from reports import ReportError
from reports.run_io import RunWriter
from reports.standards import STANDARDS, evaluate, get_standard, thresholds_for
from reports.stats import classify_spacings, compute_stats, seed_flow, seeds_per_cell, write_stats

# 3.6 km/h = 1 m/s; 60 rpm = 1 rev/s; 10 cells → T = 0.1 s and Xr = 0.1 m.
SETTINGS = dict(forward_speed_kmh=3.6, cells=10, wheel_rpm=60.0)
T = 0.1
XR = 0.1


def _events(times, sensor=0, direction=1):
    times = np.asarray(times, dtype=float)
    return {
        "time": times,
        "sensor": np.full(times.size, sensor),
        "direction": np.full(times.size, direction),
    }


def _times_from_ratios(ratios, t0=5.0):
    """Arrival times whose successive gaps are ratios · T."""
    return t0 + T * np.concatenate([[0.0], np.cumsum(ratios)])


def _strict_json(stats):
    return json.loads(json.dumps(stats, allow_nan=False))


def test_theoretical_spacing_example():
    # seed-meter-domain.md §1.1: 8 km/h, 30 r/min, 20 cells → Xr = 0.222 m
    s = compute_stats(_events([]), forward_speed_kmh=8.0, cells=20, wheel_rpm=30.0)
    assert s["xr_m"] == pytest.approx((8 / 3.6) / (0.5 * 20))
    assert s["xr_m"] == pytest.approx(0.2222, abs=1e-4)
    assert s["cell_period_s"] == pytest.approx(0.1)


def test_perfect_singulation():
    s = compute_stats(_events(_times_from_ratios([1.0] * 20)), **SETTINGS)
    assert s["status"] == "ok"
    assert s["n_events"] == 21 and s["n_spacings"] == 20
    assert s["quality_of_feed_index"] == pytest.approx(100.0)
    assert s["multiples_index"] == 0.0 and s["miss_index"] == 0.0
    assert s["precision"] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(s["spacings"], XR, rtol=1e-9)
    assert s["gbt6973"]["qualified_index"] == pytest.approx(100.0)
    assert s["cells"]["counts"] == {"0": 0, "1": 21, "2": 0, "3+": 0}
    assert all(c["pass"] for c in s["checks"])


def test_one_double():
    # times 0, 1, 2, 2.1, 3, 4, 5 periods → spacings 1, 1, 0.1, 0.9, 1, 1 Xr:
    # one multiple of 6 spacings (16.67 %), no miss, QFI 83.33 %
    s = compute_stats(_events(_times_from_ratios([1, 1, 0.1, 0.9, 1, 1])), **SETTINGS)
    assert s["multiples_index"] == pytest.approx(100 / 6)
    assert s["miss_index"] == 0.0
    assert s["quality_of_feed_index"] == pytest.approx(500 / 6)
    # singles 1, 1, 0.9, 1, 1 Xr: mean 0.98, s = sqrt(0.008 / 4) = 0.044721 Xr
    assert s["precision"] == pytest.approx(4.4721360, rel=1e-6)
    assert s["precision_cv_mean"] == pytest.approx(4.4721360 / 0.98, rel=1e-6)
    # the two seeds of the double land in one cell window: 5 singles, 1 double
    assert s["cells"]["counts"] == {"0": 0, "1": 5, "2": 1, "3+": 0}


def test_one_miss():
    # times 0, 1, 2, 4, 5, 6 periods → spacings 1, 1, 2, 1, 1: miss 20 %, QFI 80 %
    s = compute_stats(_events(_times_from_ratios([1, 1, 2, 1, 1])), **SETTINGS)
    assert s["miss_index"] == pytest.approx(20.0)
    assert s["multiples_index"] == 0.0
    assert s["quality_of_feed_index"] == pytest.approx(80.0)
    assert s["divisions"] == {"I": 0, "II": 4, "III": 1, "IV": 0, "V": 0}
    assert s["cells"]["counts"] == {"0": 1, "1": 6, "2": 0, "3+": 0}


def test_mix_worked_by_hand():
    # spacings [Xr]: 1.0 S, 0.3 D, 0.7 S, 2.0 M, 1.1 S, 0.9 S, 3.0 M, 1.0 S, 0.5 D (boundary),
    # 1.5 S (boundary). N' = 10: D = 2/10 = 20 %, M = 2/10 = 20 %, A = 6/10 = 60 %.
    # singles [Xr] 1.0, 0.7, 1.1, 0.9, 1.0, 1.5: mean 6.2/6 = 1.033333; squared deviations sum
    # 0.001111 + 0.111111 + 0.004444 + 0.017778 + 0.001111 + 0.217778 = 0.353333; / 5 → s² =
    # 0.0706667, s = 0.265832 Xr → precision (K&S, s/Xr) 26.5832 %, CV about the mean
    # 0.265832 / 1.033333 = 25.7257 %.
    ratios = [1.0, 0.3, 0.7, 2.0, 1.1, 0.9, 3.0, 1.0, 0.5, 1.5]
    s = compute_stats(_events(_times_from_ratios(ratios, t0=1000.0)), **SETTINGS)
    assert s["multiples_index"] == pytest.approx(20.0)
    assert s["miss_index"] == pytest.approx(20.0)
    assert s["quality_of_feed_index"] == pytest.approx(60.0)
    assert s["precision"] == pytest.approx(26.5832, rel=1e-5)
    assert s["precision_cv_mean"] == pytest.approx(25.7257, rel=1e-5)
    g = s["gbt6973"]
    assert (g["qualified_index"], g["multiple_index"], g["miss_index"]) == pytest.approx(
        (60.0, 20.0, 20.0))
    assert g["cv_qualified"] == pytest.approx(25.7257, rel=1e-5)
    assert s["divisions"] == {"I": 2, "II": 6, "III": 1, "IV": 1, "V": 0}
    # Xr = 10 cm → JB/T 10293 row "Xr ≤ 10 cm": A ≥ 60 pass, D ≤ 30 pass, M ≤ 15 fail, C ≤ 40 pass
    checks = {c["index"]: c["pass"] for c in s["checks"]}
    assert checks == {"quality_of_feed_index": True, "multiples_index": True,
                      "miss_index": False, "gbt6973.cv_qualified": True}
    _strict_json(s)


def test_boundaries_as_the_standards_put_them():
    r = np.array([0.5, 0.5 + 1e-6, 1.0, 1.5, 1.5 + 1e-6, 0.5 - 1e-6, 0.0, 4.0])
    assert classify_spacings(r).tolist() == [0, 1, 1, 1, 2, 0, 0, 2]
    # the same through float event times far from t = 0
    s = compute_stats(_events(_times_from_ratios([0.5, 1.5, 1.5 + 1e-6], t0=12345.678)),
                      **SETTINGS)
    assert (s["multiples_index"], s["quality_of_feed_index"], s["miss_index"]) == pytest.approx(
        (100 / 3, 100 / 3, 100 / 3))


@pytest.mark.parametrize("n", [0, 1, 2])
def test_too_few_events(n):
    s = compute_stats(_events(_times_from_ratios([1.0, 1.0])[:n]), **SETTINGS)
    assert s["status"].startswith(f"too few seeds crossed the sensor ({n})")
    assert s["n_events"] == n
    assert s["precision"] is None
    if n < 2:
        assert s["spacings"] == [] and s["quality_of_feed_index"] is None
        assert all(c["pass"] is None for c in s["checks"])
    else:
        assert s["spacings"] == pytest.approx([XR]) and s["quality_of_feed_index"] == 100.0
    assert s["cells"]["n_windows"] == (1 if n == 1 else n)
    _strict_json(s)  # no NaN anywhere


def test_sensor_and_direction_selection():
    good = _times_from_ratios([1.0] * 5)
    ev = {
        "time": np.concatenate([good, good + 0.03, good + 0.05]),
        "sensor": np.concatenate([np.zeros(6), np.ones(6), np.zeros(6)]).astype(int),
        "direction": np.concatenate([np.ones(6), np.ones(6), -np.ones(6)]).astype(int),
    }
    s = compute_stats(ev, direction=1, **SETTINGS)  # sensor 0, direction +1 only
    assert s["n_events"] == 6 and s["quality_of_feed_index"] == pytest.approx(100.0)
    assert s["n_events_other_direction"] == 6
    s = compute_stats(ev, sensor="bottom", sensor_names=["top", "bottom"], **SETTINGS)
    assert s["n_events"] == 6 and s["sensor"]["index"] == 1 and s["sensor"]["name"] == "bottom"
    s = compute_stats(ev, direction=0, **SETTINGS)
    assert s["n_events"] == 12
    s = compute_stats(ev, direction="both", **SETTINGS)
    assert s["n_events"] == 12
    with pytest.raises(ReportError, match="report.sensor: unknown sensor 'side'"):
        compute_stats(ev, sensor="side", sensor_names=["top", "bottom"], **SETTINGS)
    with pytest.raises(ReportError, match="report.direction"):
        compute_stats(ev, direction="up", **SETTINGS)
    with pytest.raises(ReportError, match="report.cells"):
        compute_stats(ev, forward_speed_kmh=3.6, cells=0, wheel_rpm=60.0)
    with pytest.raises(ReportError, match="report.wheel_rpm"):
        compute_stats(ev, forward_speed_kmh=3.6, cells=10, wheel_rpm=float("nan"))


def test_downward_direction_from_the_sensor_geometry():
    # the engine's direction is the side of a -> b crossed to (+1 left). A seed falling through a
    # horizontal line drawn left-to-right ends on its right: −1; drawn right-to-left: +1.
    down = _times_from_ratios([1.0] * 4)
    up = down[:2] + 0.05  # two seeds bouncing back up through the line
    ev = {"time": np.concatenate([down, up]), "sensor": np.zeros(7, int),
          "direction": np.concatenate([-np.ones(5), np.ones(2)]).astype(int)}
    s = compute_stats(ev, sensor_lines=[[-0.1, 0.0, 0.1, 0.0]], **SETTINGS)
    assert s["n_events"] == 5 and s["settings"]["direction"] == -1
    assert s["quality_of_feed_index"] == pytest.approx(100.0)
    flipped = dict(ev, direction=-ev["direction"])
    s = compute_stats(flipped, sensor_lines=[[0.1, 0.0, -0.1, 0.0]], **SETTINGS)
    assert s["n_events"] == 5 and s["settings"]["direction"] == 1
    # a vertical sensor has no "down": the majority direction is taken, and said so
    s = compute_stats(ev, sensor_lines=[[0.0, -0.1, 0.0, 0.1]], **SETTINGS)
    assert s["n_events"] == 5 and "majority" in s["settings"]["direction_rule"]
    assert any("majority" in note for note in s["notes"])


@pytest.mark.parametrize("phase", [0.0, 0.37, 0.98])
def test_seeds_per_cell_constructed(phase):
    # per cell: 1 1 0 2 1 3 1 1 0 1 → cells with 0: 2, 1: 6, 2: 1, ≥3: 1 (10 windows);
    # arrivals spread ±0.15 T around the cell's release phase (also phase ≈ 0: a naive window
    # starting at t = 0 would split the clusters).
    pattern = [1, 1, 0, 2, 1, 3, 1, 1, 0, 1]
    rng = np.random.default_rng(7)
    times = []
    for k, m in enumerate(pattern):
        times += list(3.0 + (k + phase) * T + rng.uniform(-0.15, 0.15, m) * T)
    c = seeds_per_cell(np.array(times), T)
    assert c["per_window"] == pattern
    assert c["counts"] == {"0": 2, "1": 6, "2": 1, "3+": 1}
    assert c["shares"] == pytest.approx({"0": 0.2, "1": 0.6, "2": 0.1, "3+": 0.1})
    assert c["n_windows"] == 10


def test_seed_flow():
    # 2 seeds per period for 40 periods; windows of 10 T → 4 whole windows of 20 seeds:
    # rate 20 / 1 s = 20 seeds/s each, CV 0
    times = 0.05 * np.arange(81)
    f = seed_flow(times, 10 * T)
    assert f["n_windows"] == 4
    assert f["rate"] == pytest.approx([20.0] * 4) and f["cv"] == pytest.approx(0.0)
    # windows of 10, 30 seeds → mean 20, sample sd sqrt(200) = 14.142 → CV 70.71 %
    times = np.concatenate([np.linspace(0, 0.99, 10), np.linspace(1.0, 1.99, 30), [2.0]])
    f = seed_flow(times, 1.0)
    assert f["rate"] == pytest.approx([10.0, 30.0])
    assert f["cv"] == pytest.approx(100 * np.sqrt(200) / 20)
    assert seed_flow(np.array([0.0, 0.5]), 1.0)["cv"] is None


def test_standards_table():
    assert thresholds_for("JB/T 10293", 0.05)["band"] == "Xr ≤ 10 cm"
    assert thresholds_for("JB/T 10293", 0.15)["band"] == "10 cm < Xr ≤ 20 cm"
    # an Xr on an edge is on it, whatever floating point makes of it: 12.3 km/h, 41 r/min and 25
    # cells give 20 cm as 0.20000000000000004 m, which took the "Xr > 20 cm" row
    xr = (12.3 / 3.6) / (41 / 60 * 25)
    assert xr != 0.2 and xr == pytest.approx(0.2, rel=1e-15)
    assert thresholds_for("JB/T 10293", xr)["band"] == "10 cm < Xr ≤ 20 cm"
    assert thresholds_for("JB/T 10293", 0.2 * (1 + 1e-6))["band"] == "Xr > 20 cm"
    assert thresholds_for("JB/T 10293", 0.1 * (1 - 1e-15))["band"] == "Xr ≤ 10 cm"
    lim = {x["index"]: x["limit"] for x in thresholds_for("JB/T 10293", 0.25)["limits"]}
    assert lim == {"quality_of_feed_index": 80.0, "multiples_index": 15.0, "miss_index": 8.0,
                   "gbt6973.cv_qualified": 30.0}
    assert get_standard("gb/t 6973").name == "GB/T 6973-2005"
    assert get_standard("JB/T 10293-2013").name == "JB/T 10293"
    assert get_standard("NY/T 1628-2008").verified and not get_standard("JB/T 10293").verified
    for std in STANDARDS.values():
        assert std.source and "http" not in std.source
    with pytest.raises(ReportError, match="unknown standard 'ISO 9999'"):
        get_standard("ISO 9999")
    rows = evaluate({"quality_of_feed_index": 95.0, "multiples_index": 2.5, "miss_index": None},
                    thresholds_for("NY/T 1628", 0.2))
    assert [r["pass"] for r in rows] == [True, False, None]
    # two seeds, one spacing: the value is shown but passes nothing
    few = {"quality_of_feed_index": 100.0, "multiples_index": 0.0, "miss_index": 0.0,
           "status": "too few seeds crossed the sensor (2): 1 spacing, statistics not meaningful"}
    rows = evaluate(few, thresholds_for("NY/T 1628", 0.2))
    assert [r["pass"] for r in rows] == [None, None, None]
    assert [r["value"] for r in rows] == [100.0, 0.0, 0.0]


def _event_run(path, times, report):
    w = RunWriter(path, shape=np.full((1, 4), [1e-3, 1e-3, 2, 2]), kind=[0],
                  wall_kind=np.zeros(0), wall_params=np.zeros((0, 8)), wall_part=np.zeros(0),
                  part_center=np.zeros((1, 2)), sensor_line=np.array([[0, 0, 1, 0]]),
                  sensor_names=["outlet"], meta={"report": report})
    w.append_events([(t, k, 0, 0, 0, 0, -1, -1) for k, t in enumerate(times)])  # down through a -> b
    w.append_frame(0.0, [[0, 0]], [0], [[0, 0]], [0], [True], [0], [[0, 0]])
    w.finish("finished")


def test_write_stats_from_run_directory(tmp_path):
    report = {"forward_speed_kmh": 3.6, "cells": 10, "wheel_rpm": 60.0, "sensor": "outlet",
              "standard": "NY/T 1628"}
    _event_run(tmp_path / "run", _times_from_ratios([1, 1, 2, 1, 1]), report)
    s = write_stats(tmp_path / "run")
    on_disk = json.loads((tmp_path / "run" / "stats.json").read_text())
    assert on_disk["miss_index"] == pytest.approx(20.0) == s["miss_index"]
    assert on_disk["thresholds"]["standard"] == "NY/T 1628-2008"
    assert on_disk["sensor"]["name"] == "outlet"
    for key in ("xr_m", "spacings", "multiples_index", "miss_index", "quality_of_feed_index",
                "precision", "gbt6973", "cells", "flow", "thresholds", "n_events"):
        assert key in on_disk

    _event_run(tmp_path / "bad", [0.1, 0.2], {"forward_speed_kmh": 3.6, "wheel_rpm": 60.0})
    with pytest.raises(ReportError, match=r"run.json: report.cells missing"):
        write_stats(tmp_path / "bad")


def test_monte_carlo_cell_model_recovered():
    # Per-cell Monte-Carlo model (p0, p1, p2) = (0.04, 0.94, 0.02) as in the public
    # wzizimba/seed-metering-simulation; arrivals within ±0.3 T of the release instant, so each
    # seed stays in its own cell window and the generated counts must be recovered exactly.
    rng = np.random.default_rng(11)
    per_cell = rng.choice([0, 1, 2], size=2000, p=[0.04, 0.94, 0.02])
    per_cell[0] = per_cell[-1] = 1  # the record starts and ends with a seed
    times = np.concatenate([k * T + rng.uniform(-0.3, 0.3, m) * T
                            for k, m in enumerate(per_cell)])
    s = compute_stats(_events(np.sort(times)), **SETTINGS)
    assert s["cells"]["per_window"] == per_cell.tolist()
    for m in (0, 1, 2):
        assert s["cells"]["counts"][str(m)] == int(np.count_nonzero(per_cell == m))
    # an empty cell between two singles is a spacing of about 2 Xr (a miss); the denominators
    # differ (spacings vs cells), so compare counts, not shares
    n_miss_spacings = s["n_miss"]
    empties_between = sum(1 for k in range(1, per_cell.size - 1) if per_cell[k] == 0)
    assert abs(n_miss_spacings - empties_between) <= int(0.01 * per_cell.size)


def test_a_seed_that_bounces_back_across_the_sensor_is_counted_once():
    """Seed 0 crosses down at 0.1 s, back up at 0.12 s and down again at 0.14 s; seeds 1-4 follow
    a cell period apart. Five seeds, four spacings of one period: QFI 100 %. Counting seed 0's
    second downward crossing gave six seeds and a false multiple (QFI 80 %)."""
    times = [0.1, 0.12, 0.14, 0.2, 0.3, 0.4, 0.5]
    ev = {"time": np.array(times), "sensor": np.zeros(7, dtype=int),
          "direction": np.array([1, -1, 1, 1, 1, 1, 1]), "particle": np.array([0, 0, 0, 1, 2, 3, 4])}
    s = compute_stats(ev, direction=1, **SETTINGS)
    assert s["n_events"] == 5 and s["event_times"] == [0.1, 0.2, 0.3, 0.4, 0.5]
    assert s["quality_of_feed_index"] == pytest.approx(100.0) and s["multiples_index"] == 0.0
    assert s["sensor"]["repeat_crossings"] == 1 and s["n_events_other_direction"] == 1
    assert any("1 crossing by seeds already counted" in n for n in s["notes"])
    # without particle numbers (an older caller) every crossing counts, as before
    ev.pop("particle")
    assert compute_stats(ev, direction=1, **SETTINGS)["n_events"] == 6


def test_a_meter_that_stops_delivering_is_named_and_its_empty_cells_counted():
    """14 seeds one cell period apart (T = 0.1 s, the last at 1.35 s) in a run that goes on to
    2.1 s: every spacing is a single (QFI 100 %), and so it read, though the hopper had bridged
    and 7.5 cell periods passed with no seed. With the record's end the note says so, the
    seeds-per-cell table counts the 7 whole windows after the last seed as empty (14 of 21
    windows hold one seed), and the flow has its second window, 4 seeds against 10."""
    times = 0.05 + T * np.arange(14)
    old = compute_stats(_events(times), **SETTINGS)
    s = compute_stats(_events(times), t_end=2.1, **SETTINGS)
    assert s["quality_of_feed_index"] == old["quality_of_feed_index"] == pytest.approx(100.0)
    assert old["tail_gap_s"] is None and s["tail_gap_s"] == pytest.approx(0.75)
    assert any("no seed crossed the sensor in the last 0.75 s of the run (7.5 cell periods, "
               "after t = 1.35 s)" in n for n in s["notes"])
    assert old["cells"]["counts"] == {"0": 0, "1": 14, "2": 0, "3+": 0}
    assert s["cells"]["counts"] == {"0": 7, "1": 14, "2": 0, "3+": 0}
    assert s["cells"]["percent"]["0"] == pytest.approx(100 * 7 / 21)
    assert old["flow"]["n_windows"] == 1 and old["flow"]["cv"] is None
    assert s["flow"]["rate"] == pytest.approx([10.0, 4.0])
    assert s["flow"]["cv"] == pytest.approx(100 * np.std([10, 4], ddof=1) / 7)
    # a miss or two at the end is not a stop: under 5 periods the empty cells count, no more
    short = compute_stats(_events(times), t_end=1.35 + 4.9 * T, **SETTINGS)
    assert short["tail_gap_s"] is None and short["cells"]["counts"]["0"] == 4
    assert not [n for n in short["notes"] if "no seed crossed" in n]


def test_the_seeding_line_says_when_the_meter_stopped_delivering(tmp_path):
    """The terminal's seeding line carries stats.json's tail_gap_s: the indices of a meter that
    stopped half-way read as those of a good one."""
    from seedsim.pipeline import seeding_summary

    s = compute_stats(_events(0.05 + T * np.arange(25)), t_end=3.0, **SETTINGS)
    (tmp_path / "stats.json").write_text(json.dumps(_strict_json(s)))
    line = seeding_summary(tmp_path)
    assert line.startswith("seeding: 25 seeds counted, QFI 100.0 %"), line
    assert line.endswith(f"; no seed in the last {s['tail_gap_s']:.3g} s: the meter stopped "
                         f"delivering)"), line
    assert s["tail_gap_s"] == pytest.approx(3.0 - 2.45)
