"""report.html, plots and the comparison report: self-contained pages with every section."""

import base64
import json
import math
import re
from pathlib import Path

import imageio.v3 as iio3
import numpy as np
import pytest

from reports import ReportError, write_comparison, write_report
from reports.plots import write_plots
from reports.run_io import RunWriter
from reports.stats import compute_stats
from reports.synthetic import write_synthetic_run

T = 0.1  # 3.6 km/h, 60 rpm, 10 cells → T = 0.1 s, Xr = 0.1 m
REPORT = {"forward_speed_kmh": 3.6, "cells": 10, "wheel_rpm": 60.0, "formats": ["mp4", "gif"]}
SECTIONS = ("status", "summary", "animation", "statistics", "cells", "plots", "counters")


def _event_run(path, ratios, *, status="finished", message="", report=REPORT, frames=4, jams=None):
    """A run with 1 seed moving through `frames` frames and events at gaps ratios · T."""
    times = 1.0 + T * np.concatenate([[0.0], np.cumsum(ratios)]) if ratios is not None else []
    w = RunWriter(path, shape=np.array([[0.01, 0.006, 2.5, 2.5]]), kind=[0], kind_names=["soy"],
                  wall_kind=[0, 1], wall_params=np.array([[-0.1, -0.1, 0.1, -0.1, 0, 0, 0, 0],
                                                          [0, 0, 0.05, 0, np.pi, 0, 0, 0]]),
                  wall_part=[0, 1], part_center=np.zeros((2, 2)), part_names=["housing", "wheel"],
                  sensor_line=np.array([[-0.1, -0.08, 0.1, -0.08]]), sensor_names=["outlet"],
                  meta={"scene": {"name": "test scene", "drawing": "meter.dxf",
                                  "citation": "see https://example.org/soy"}, "dt": 2e-5,
                        "steps": 1234, "report": report,
                        "timings": {"compile_s": 1.5, "loop_s": 2.5}})
    w.append_events([(t, k, 0, 0, -0.08, 0, -1, -1) for k, t in enumerate(times)])  # downward, one each
    for k in range(frames):
        w.append_frame(0.05 * k, [[0.01 * k, 0.0]], [0.3 * k], [[0.2, 0.0]], [1.0], [True],
                       [0.0, 0.4 * k], np.zeros((2, 2)))
    if status == "running":
        w.close()
    else:
        extra = {} if jams is None else {"jams": jams}
        w.finish(status, message, counters={"pp_fallbacks": 3, "wall_failures": 0,
                                            "removed_sensor": 1, "left_domain": 0}, **extra)
    return path


def _assert_self_contained(html, images=True):
    assert "http" not in html
    assert "<script" not in html and "<link" not in html and "@import" not in html
    srcs = re.findall(r'src="([^"]*)"', html)
    assert all(s.startswith("data:") for s in srcs)
    assert bool(srcs) == images
    assert "url(" not in html


def test_report_holds_every_section_self_contained(tmp_path):
    run = _event_run(tmp_path / "run", [1, 1, 0.2, 0.8, 2, 1, 1])
    path = write_report(run, size=(160, 120), fps=5)
    html = path.read_text(encoding="utf-8")
    for sid in SECTIONS:
        assert f'id="{sid}"' in html
    _assert_self_contained(html)
    # the animation is embedded as MP4 video, which decodes to the 4 frames; the GIF (~10x larger)
    # stays a file beside the page and is named there
    mp4 = re.search(r'<video[^>]*src="data:video/mp4;base64,([^"]+)"', html)
    assert mp4 and 'src="data:image/gif' not in html and "animation.gif" in html
    frames = iio3.imread(base64.b64decode(mp4.group(1)), index=None, extension=".mp4")
    assert len(frames) == 4
    assert len(iio3.imread(run / "animation.gif", index=None)) == 4
    assert len(re.findall(r'src="data:image/png;base64,', html)) == 4
    # the statistics on the page are those of stats.json: spacings 1 1 0.2 0.8 2 1 1 Xr →
    # multiples 1/7, miss 1/7, QFI 5/7
    stats = json.loads((run / "stats.json").read_text())
    assert stats["quality_of_feed_index"] == pytest.approx(500 / 7)
    assert f"{500 / 7:.2f}" in html and f"{100 / 7:.2f}" in html
    assert "JB/T 10293" in html and "pass" in html and "fail" in html
    assert "合格指数" in html
    # counters
    assert "pp_fallbacks" in html and "1234" in html and "4.000" in html  # wall time 1.5 + 2.5
    assert "test scene" in html and "meter.dxf" in html
    assert "&#104;ttps://example.org/soy" in html  # user text kept, rendered the same, no link
    for name in ("spacing_hist", "discharge", "cell_fill", "flow"):
        assert (run / f"{name}.png").stat().st_size > 1000
    assert (run / "animation.mp4").exists() and (run / "animation.gif").exists()


def test_report_of_interrupted_run_with_one_seed(tmp_path):
    run = _event_run(tmp_path / "run", [], status="interrupted", message="stopped by Ctrl-C")
    html = write_report(run, formats=["gif"], size=(96, 64)).read_text(encoding="utf-8")
    assert 'class="banner interrupted"' in html and "stopped by Ctrl-C" in html
    assert "too few seeds crossed the sensor (1)" in html
    for sid in SECTIONS:
        assert f'id="{sid}"' in html
    _assert_self_contained(html)
    assert "<video" not in html


def test_report_without_report_settings_or_frames(tmp_path):
    run = _event_run(tmp_path / "run", [1, 1], status="running", frames=0,
                     report={"forward_speed_kmh": 3.6})
    html = write_report(run).read_text(encoding="utf-8")
    assert 'class="banner running"' in html
    assert "report.cells missing" in html
    assert "no frames" in html
    _assert_self_contained(html, images=False)
    with pytest.raises(ReportError, match="no such run directory"):
        write_report(tmp_path / "nope")


def test_plots_without_data_still_render(tmp_path):
    st = compute_stats({"time": np.array([]), "sensor": np.array([], int),
                        "direction": np.array([], int)},
                       forward_speed_kmh=3.6, cells=10, wheel_rpm=60.0)
    paths = write_plots(st, tmp_path)
    for p in paths.values():
        img = iio3.imread(p)
        assert img.ndim == 3 and img.shape[0] > 100


def test_comparison(tmp_path):
    a = _event_run(tmp_path / "a", [1.0] * 10)
    jam = {"seed": 7, "t": 0.5, "x": 0.01, "y": 0.02, "cause": "wall", "wall": 1, "other": -1,
           "parts": ["wheel", "housing"], "message": "seed 7 jammed at t = 0.5 s"}
    b = _event_run(tmp_path / "b", [1, 0.3, 0.7, 2, 1, 1, 1, 1, 3, 1],
                   jams=[jam, dict(jam, seed=9, message="seed 9 jammed at t = 0.9 s")])
    (tmp_path / "broken").mkdir()
    path = write_comparison([a, b, tmp_path / "broken"], tmp_path / "cmp",
                            labels=["ideal", "worn", "broken"])
    data = json.loads((tmp_path / "cmp" / "comparison.json").read_text())
    runs = {r["label"]: r for r in data["runs"]}
    assert runs["ideal"]["quality_of_feed_index"] == pytest.approx(100.0)
    # worn: 10 spacings, multiple 0.3; misses 2 and 3 → D 10 %, M 20 %, A 70 %
    assert runs["worn"]["multiples_index"] == pytest.approx(10.0)
    assert runs["worn"]["miss_index"] == pytest.approx(20.0)
    assert runs["worn"]["quality_of_feed_index"] == pytest.approx(70.0)
    assert runs["ideal"]["all_pass"] is True and runs["worn"]["all_pass"] is False
    assert runs["worn"]["jammed"] == 2 and runs["ideal"]["jammed"] is None  # a run without the log
    assert "no run.json" in runs["broken"]["error"]
    html = path.read_text(encoding="utf-8")
    _assert_self_contained(html)
    for label in ("ideal", "worn", "broken"):
        assert label in html
    assert len(re.findall(r'src="data:image/png;base64,', html)) == 2
    assert (tmp_path / "cmp" / "comparison_hist.png").exists()
    with pytest.raises(ReportError, match="no run directories"):
        write_comparison([], tmp_path / "cmp2")
    # a run of two seeds has one spacing: its "QFI 100 %" is shown in brackets, uncoloured, and
    # its row says why (the single-run page did, the table read as a perfect run)
    two = _event_run(tmp_path / "two", [1.0])
    html = write_comparison([a, two], tmp_path / "cmp3", labels=["ideal", "two"]).read_text(
        encoding="utf-8")
    row = next(r for r in html.split("<tr>") if r.startswith("<td>two</td>"))
    assert "finished; too few seeds crossed the sensor (2)" in row and "not meaningful" in row
    assert '<td class="num note">(100.00)</td>' in row and "pass" not in row
    ideal = next(r for r in html.split("<tr>") if r.startswith("<td>ideal</td>"))
    assert 'class="num pass"' in ideal


def test_synthetic_run_report_end_to_end(tmp_path):
    run = tmp_path / "syn"
    info = write_synthetic_run(run, n_seeds=16, n_frames=15, dt_frame=0.02)
    path = write_report(run, formats=["mp4"], size=(128, 96), max_frames=5)
    stats = json.loads((run / "stats.json").read_text())
    assert stats["n_events"] == int(np.isfinite(info["t_cross"]).sum())
    np.testing.assert_allclose(stats["event_times"],
                               np.sort(info["t_cross"][np.isfinite(info["t_cross"])]))
    _assert_self_contained(path.read_text(encoding="utf-8"))


def test_report_lists_jammed_seeds(tmp_path):
    jam = {"seed": 7, "t": 0.5, "x": 0.01, "y": 0.02, "cause": "wall", "wall": 1, "other": -1,
           "parts": ["wheel", "housing"],
           "message": "seed 7 jammed at t = 0.5 s at (10.00, 20.00) mm: caught between 'wheel' and 'housing'"}
    run = _event_run(tmp_path / "run", [1, 1, 1, 1], jams=[jam])
    html = write_report(run, formats=[], size=(160, 120)).read_text(encoding="utf-8")
    assert 'id="jams"' in html and "Jammed seeds (1: 1 between parts)" in html
    assert "caught between &#x27;wheel&#x27; and &#x27;housing&#x27;" in html or "caught between 'wheel'" in html
    stats = json.loads((tmp_path / "run" / "stats.json").read_text())
    assert stats["jammed"]["count"] == 1
    clean = _event_run(tmp_path / "clean", [1, 1, 1, 1])
    assert 'id="jams"' not in write_report(clean, formats=[], size=(160, 120)).read_text(encoding="utf-8")


def test_comparison_of_replicates_by_group(tmp_path):
    """Replicates of two designs: per group the indices' mean, sample SD, min and max over its
    runs, by hand: QFI of (100, 70) -> mean 85, SD sqrt((15² + 15²) / 1) = 21.21; a group of one
    meaningful run has no SD; an unreadable replicate is listed but enters no figure, and one
    that counted 2 seeds enters the seeds per run only."""
    a1 = _event_run(tmp_path / "a1", [1.0] * 10)                                  # QFI 100
    a2 = _event_run(tmp_path / "a2", [1, 0.3, 0.7, 2, 1, 1, 1, 1, 3, 1])          # QFI 70, mult 10
    b1 = _event_run(tmp_path / "b1", [1, 1, 1, 1, 2, 1, 1, 1, 1, 1])              # QFI 90, miss 10
    (tmp_path / "b2").mkdir()                                                     # unreadable
    b3 = _event_run(tmp_path / "b3", [1.0])                  # 2 seeds: a stalled run, no indices
    path = write_comparison([a1, a2, b1, tmp_path / "b2", b3], tmp_path / "cmp",
                            labels=["a.seed1", "a.seed2", "b.seed1", "b.seed2", "b.seed3"],
                            groups=["a", "a", "b", "b", "b"])
    data = json.loads((tmp_path / "cmp" / "comparison.json").read_text())
    assert [r["label"] for r in data["runs"]] == ["a.seed1", "a.seed2", "b.seed1", "b.seed2", "b.seed3"]
    va, vb = data["variants"]
    assert (va["label"], va["n_runs"], va["n_usable"], va["n_meaningful"], va["n_events"]) == ("a", 2, 2, 2, 22)
    q = va["indices"]["quality_of_feed_index"]
    assert q["values"] == pytest.approx([100.0, 70.0]) and q["n"] == 2
    assert q["mean"] == pytest.approx(85.0) and q["sd"] == pytest.approx(math.sqrt(450.0))
    assert (q["min"], q["max"]) == pytest.approx((70.0, 100.0))
    m = va["indices"]["multiples_index"]
    assert m["mean"] == pytest.approx(5.0) and m["sd"] == pytest.approx(math.sqrt(50.0))
    assert (vb["n_runs"], vb["n_usable"], vb["n_meaningful"], vb["n_events"]) == (3, 2, 1, 13)
    e = vb["events_per_run"]  # 11 and 2 seeds: mean 6.5, SD sqrt(2 * 4.5²) = 6.36
    assert e["values"] == [11.0, 2.0] and e["sd"] == pytest.approx(math.sqrt(40.5))
    qb = vb["indices"]["quality_of_feed_index"]  # b1 only: b3's 1 spacing is no statistic
    assert qb["mean"] == pytest.approx(90.0) and qb["sd"] is None and qb["n"] == 1
    assert vb["indices"]["miss_index"]["mean"] == pytest.approx(10.0)
    html = path.read_text(encoding="utf-8")
    _assert_self_contained(html)
    assert 'id="variants"' in html and "85.00 ± 21.21 [70.00–100.00]" in html
    assert "6.5 ± 6.4 [2.0–11.0]" in html and "1 of 3" in html
    assert len(re.findall(r'src="data:image/png;base64,', html)) == 2
    # without groups: no variants table, as before
    write_comparison([a1, a2], tmp_path / "cmp2")
    assert "variants" not in json.loads((tmp_path / "cmp2" / "comparison.json").read_text())
    with pytest.raises(ReportError, match="3 groups for 2 runs"):
        write_comparison([a1, a2], tmp_path / "cmp3", groups=["a", "a", "b"])


def test_a_run_that_fails_one_check_fails_even_if_another_is_not_computable():
    """A run failing the QFI limit whose CV could not be computed is a fail, not "n/a"."""
    from reports.compare import _all_pass

    assert _all_pass([{"pass": False}, {"pass": None}, {"pass": True}]) is False
    assert _all_pass([{"pass": True}, {"pass": None}]) is None
    assert _all_pass([{"pass": True}, {"pass": True}]) is True
    assert _all_pass([]) is None


def test_a_report_that_cannot_read_the_events_drops_the_old_statistics(tmp_path):
    """stats.json and the plots of an earlier report must not outlive the events they came from."""
    run = _event_run(tmp_path / "run", [1, 1, 0, 1, 2, 1, 1, 1], frames=0)
    write_report(run, formats=[])
    assert (run / "stats.json").exists() and (run / "spacing_hist.png").exists()
    (run / "events.csv").write_text("not,the,header\n1,2,3\n")
    html = write_report(run, formats=[]).read_text(encoding="utf-8")
    assert "events.csv" in html
    assert not (run / "stats.json").exists() and not (run / "spacing_hist.png").exists()


def test_comparison_rows_never_read_the_same(tmp_path):
    """Two sweeps' "rpm45" runs used to be two identical rows; a run given twice and a comparison
    written into a run directory were accepted."""
    a = _event_run(tmp_path / "sweepA" / "rpm45", [1.0] * 6)
    b = _event_run(tmp_path / "sweepB" / "rpm45", [1.0, 2.0, 1.0, 1.0, 1.0, 1.0])
    write_comparison([a, b], tmp_path / "cmp")
    data = json.loads((tmp_path / "cmp" / "comparison.json").read_text())
    assert [r["label"] for r in data["runs"]] == ["rpm45 (sweepA)", "rpm45 (sweepB)"]
    with pytest.raises(ReportError, match=r"is given twice"):
        write_comparison([a, tmp_path / "sweepA" / ".." / "sweepA" / "rpm45"], tmp_path / "cmp2")
    with pytest.raises(ReportError, match=r"is a run directory; write the comparison elsewhere"):
        write_comparison([a, b], a)
    assert not (Path(a) / "comparison.html").exists()
    # a folder of the designer's own files is not written into; an earlier comparison is replaced
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("mine")
    with pytest.raises(ReportError, match=r"mine is a folder of other files \(no comparison.json\)"):
        write_comparison([a, b], tmp_path / "mine")
    assert sorted(p.name for p in (tmp_path / "mine").iterdir()) == ["notes.txt"]
    write_comparison([b, a], tmp_path / "cmp")
    data = json.loads((tmp_path / "cmp" / "comparison.json").read_text())
    assert [r["label"] for r in data["runs"]] == ["rpm45 (sweepB)", "rpm45 (sweepA)"]


def test_spacing_histogram_bins_close_on_the_right_as_the_classes_do():
    """Spacings of exactly 0.5 and 1.5 Xr are a multiple and a single (stats.classify_spacings):
    the histogram drew them right of the 0.5 and 1.5 lines, in the singles and misses bands,
    beside labels that said 25 % multiples and 0 % misses. Each band's bars now hold its class."""
    from reports.plots import spacing_counts
    from reports.stats import classify_spacings

    xr = 0.125
    times = np.array([0.0, 0.0625, 0.25, 0.375, 0.5])  # exact in binary: ratios 0.5, 1.5, 1, 1
    r = np.diff(times) * 1.0 / xr  # 1 m/s
    assert list(r) == [0.5, 1.5, 1.0, 1.0]
    rng = np.random.default_rng(3)
    r = np.concatenate([r, rng.uniform(0.0, 3.4, 200), 0.5 * (1 + 1e-12) * np.ones(3),
                        0.5 * (1 + 1e-6) * np.ones(2), [9.0]])
    edges, counts = spacing_counts(r, 0.1, 3.5)
    assert len(edges) == 36 and edges[5] == pytest.approx(0.5) and counts.sum() == len(r)
    cls = classify_spacings(r)
    assert counts[:5].sum() == np.sum(cls == 0)      # left of the 0.5 line: the multiples
    assert counts[5:15].sum() == np.sum(cls == 1)    # between the lines: the singles
    assert counts[15:].sum() == np.sum(cls == 2)     # right of 1.5: the misses (9 Xr in the last)
    assert counts[-1] >= 1


def test_a_value_beside_its_limit_is_never_printed_as_the_limit():
    """A CV of 30.004 % failing "≤ 30 %" read "30.00 | ≤ 30 % | fail" on the page and "30.0 %"
    on the terminal: it now gets the digits that tell it from the limit."""
    from reports.html import fmt_against

    assert fmt_against(30.004, 30.0) == "30.004" and fmt_against(29.996, 30.0) == "29.996"
    assert fmt_against(30.004, 30.0, 1) == "30.004" and fmt_against(30.04, 30.0, 1) == "30.04"
    assert fmt_against(30.0, 30.0) == "30.00" and fmt_against(31.2, 30.0) == "31.20"
    assert fmt_against(30.0000001, 30.0) == "30.000000"  # no more than 6 decimals
    assert fmt_against(None, 30.0) == "—" and fmt_against(12.5, None) == "12.50"
