"""A meter without a seed wheel: ``[report] release_rate`` sets the theoretical spacing.

A belt, slide or drop meter has no rotating part whose rpm and cells give the nominal rate, so
its report had no spacing statistics at all. Here a drop tube fed at a known rate is run through
the `seedsim` command and its statistics are checked against a recount of events.csv by hand.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import ezdxf
import numpy as np
import pytest

from modeler import SceneError, compile_scene, load_scene
from reports.stats import compute_stats
from test_cli_pipeline import seedsim
from test_modeler_support import BASE, edit, make_scene

RATE = 20.0  # seeds/s, the feed's and the report's
SPEED_KMH = 7.2  # 2 m/s: Xr = 2 / 20 = 0.1 m

SCENE = f"""
[drawing]
file = "drop.dxf"

[parts.tube]
layers = ["TUBE"]
material = "steel"

[seeds.soybean]
preset = "soybean"

[[feeds]]
seeds = "soybean"
region = [-0.01, 0.07, 0.01, 0.095]
rate = {RATE}
count = 8

[[sensors]]
name = "outlet"
line = [0.015, 0.02, -0.015, 0.02]

[run]
duration = 0.5
output_interval = 0.01

[report]
forward_speed_kmh = {SPEED_KMH}
release_rate = {RATE}
formats = []
"""


def _drop_tube(tmp_path: Path) -> Path:
    """A vertical tube 30 mm wide, 100 mm tall (drawn in mm), and the scene that feeds it."""
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    for x in (-15, 15):
        doc.modelspace().add_line((x, 0), (x, 100), dxfattribs={"layer": "TUBE"})
    doc.saveas(tmp_path / "drop.dxf")
    path = tmp_path / "drop.toml"
    path.write_text(SCENE)
    return path


def test_a_drop_meter_with_a_release_rate_gets_spacing_statistics(tmp_path):
    scene = _drop_tube(tmp_path)
    out = seedsim("run", scene, "-o", tmp_path / "run")
    assert out.returncode == 0, out.stderr
    assert "no rotating part" not in out.stderr
    st = json.loads((tmp_path / "run" / "stats.json").read_text())
    assert st["settings"]["release_rate_per_s"] == RATE
    assert st["settings"]["release_rate_rule"] == "report.release_rate"
    assert st["settings"]["cells"] is None and st["settings"]["wheel_rpm"] is None
    assert st["xr_m"] == pytest.approx(0.1, rel=1e-12)
    assert st["cell_period_s"] == pytest.approx(1.0 / RATE, rel=1e-12)

    # the recount: downward crossings of the outlet (drawn right to left, so +1 is down)
    with open(tmp_path / "run" / "events.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if int(r["direction"]) == 1]
    times = np.sort([float(r["time"]) for r in rows])
    assert times.size == 8  # every seed fed fell through
    gaps = (SPEED_KMH / 3.6) * np.diff(times) / 0.1  # spacings in Xr
    assert st["n_spacings"] == gaps.size
    assert st["multiples_index"] == pytest.approx(100.0 * np.mean(gaps <= 0.5))
    assert st["miss_index"] == pytest.approx(100.0 * np.mean(gaps > 1.5))
    assert st["quality_of_feed_index"] == pytest.approx(100.0 * np.mean((gaps > 0.5) & (gaps <= 1.5)))
    assert st["quality_of_feed_index"] == 100.0  # one seed per 1/20 s, all fall alike

    # the same events judged by a wheel of the same rate (120 r/min, 10 cells) agree exactly
    wheel = compute_stats({"time": times, "sensor": np.zeros(times.size, int),
                           "direction": np.ones(times.size, int)},
                          forward_speed_kmh=SPEED_KMH, cells=10, wheel_rpm=120.0)
    for key in ("xr_m", "multiples_index", "miss_index", "quality_of_feed_index", "precision"):
        assert st[key] == pytest.approx(wheel[key], rel=1e-12), key
    assert st["cells"]["counts"] == wheel["cells"]["counts"]


def test_a_release_rate_beside_a_wheel_takes_precedence_and_says_so(tmp_path):
    # the test meter's wheel: 30 r/min and 8 cells -> 4 seeds/s
    scene = load_scene(make_scene(tmp_path), {"report.release_rate": 9.0})
    _, info = compile_scene(scene)
    assert info.cells == 8 and info.wheel_rpm == 30.0 and info.release_rate == 9.0
    assert [w for w in info.warnings if "release_rate" in w] == [
        f"{scene.label}: report.release_rate = 9 seeds/s is not the wheel's 30 r/min × 8 cells / "
        f"60 = 4 seeds/s; the report judges the spacings by report.release_rate"]
    same = load_scene(make_scene(tmp_path), {"report.release_rate": 4.0})
    assert not [w for w in compile_scene(same)[1].warnings if "release_rate" in w]


def test_a_release_rate_must_be_positive(tmp_path):
    with pytest.raises(SceneError, match=r"report\.release_rate"):
        load_scene(make_scene(tmp_path), {"report.release_rate": 0})


def test_without_a_wheel_or_a_rate_the_warning_names_the_key(tmp_path):
    text = edit(BASE, 'motion = { kind = "rotate", center = "auto", rpm = 30.0 }', "")
    scene = load_scene(make_scene(tmp_path, text))
    warned = [w for w in compile_scene(scene)[1].warnings if "no rotating part" in w]
    assert len(warned) == 1 and "give report.release_rate [seeds/s]" in warned[0]
    scene = load_scene(make_scene(tmp_path, text), {"report.release_rate": 5.0})
    _, info = compile_scene(scene)
    assert not [w for w in info.warnings if "no rotating part" in w]
    assert info.cells is None and info.wheel_rpm is None and info.release_rate == 5.0
