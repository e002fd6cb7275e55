"""cadbridge.summary (the `seedsim inspect --json` form and its table) and cadbridge.preview."""

import json
import math

import numpy as np
import pytest

import cadbridge
from cad_fixtures import new_doc, save
from cadbridge.preview import write_png
from cadbridge.summary import format_table, summarize


@pytest.fixture()
def drawing(tmp_path):
    doc = new_doc(4)
    msp = doc.modelspace()
    msp.add_circle((0, 0), 40, dxfattribs={"layer": "Wheel"})
    msp.add_arc((0, 0), 45, 80, 100, dxfattribs={"layer": "Wheel"})
    msp.add_line((-50, -50), (50, -50), dxfattribs={"layer": "SENSOR"})
    msp.add_ellipse((0, 60), (20, 0), 0.5, dxfattribs={"layer": "HOPPER"})
    msp.add_text("t")
    msp.add_text("u")
    return cadbridge.load(save(doc, tmp_path))


def test_summary_exact_json_form(drawing):
    s = summarize(drawing)
    assert set(s) == {"units", "source_units", "layers", "skipped", "hidden_layers", "warnings"}
    assert s["hidden_layers"] == {}
    assert s["warnings"] == list(drawing.warnings)
    assert s["units"] == "m" and s["source_units"] == "mm"
    assert s["skipped"] == {"TEXT": 2}
    assert list(s["layers"]) == ["Wheel", "SENSOR", "HOPPER"]
    for entry in s["layers"].values():
        assert set(entry) == {"segments", "arcs", "elliptic_arcs", "length", "bbox",
                              "closed_loops"}
        assert all(isinstance(entry[k], int) for k in
                   ("segments", "arcs", "elliptic_arcs", "closed_loops"))
        assert isinstance(entry["length"], float) and len(entry["bbox"]) == 4
    w = s["layers"]["Wheel"]
    assert (w["segments"], w["arcs"], w["elliptic_arcs"], w["closed_loops"]) == (0, 2, 0, 1)
    assert w["length"] == pytest.approx((2 * math.pi * 40 + 45 * math.radians(20)) * 1e-3)
    # the 80°-100° arc reaches y = 45 mm at 90°, inside its span
    assert w["bbox"] == pytest.approx([-0.04, -0.04, 0.04, 0.045])
    h = s["layers"]["HOPPER"]
    assert h["bbox"] == pytest.approx([-0.02, 0.05, 0.02, 0.07])
    assert h["elliptic_arcs"] == 1 and h["closed_loops"] == 1
    assert json.loads(json.dumps(s)) == s


def test_format_table_lists_layers_units_and_skipped(drawing):
    table = format_table(summarize(drawing))
    lines = table.splitlines()
    assert "mm" in lines[0]
    assert lines[1].split()[0] == "layer"
    wheel = next(line for line in lines if line.startswith("Wheel"))
    cols = wheel.split()
    assert cols[1:5] == ["0", "2", "0", "1"]
    assert float(cols[5]) == pytest.approx(2 * math.pi * 40 + 45 * math.radians(20), abs=1e-3)
    assert [float(c) for c in cols[6:]] == pytest.approx([-40, -40, 40, 45], abs=1e-3)
    assert lines[-1] == "skipped: TEXT 2"


def test_write_png(drawing, tmp_path):
    from matplotlib.image import imread

    out = write_png(drawing, tmp_path / "p.png", dpi=60)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = imread(out)
    assert img.shape[0] > 200 and img.shape[1] > 200
    rgb = img[..., :3].reshape(-1, 3)
    # the three layers' colours (tab10 blue, red, green) appear: layers are coloured. Lines are
    # anti-aliased, so classify every saturated pixel by its nearest layer colour.
    colours = np.array([[0x1F, 0x77, 0xB4], [0xD6, 0x27, 0x28], [0x2C, 0xA0, 0x2C]]) / 255
    sat = rgb.max(axis=1) - rgb.min(axis=1) > 0.25
    nearest = np.argmin(np.abs(rgb[sat, None, :] - colours[None]).sum(axis=2), axis=1)
    counts = np.bincount(nearest, minlength=3)
    assert (counts > 20).all(), counts

def test_format_table_aligns_wide_layer_names(tmp_path):
    """A Chinese layer name takes two terminal columns per character: the columns after it line up
    with those of an ASCII name (the column of "segments" ends at the same terminal column)."""
    from cadbridge.summary import _width

    doc = new_doc(4)
    msp = doc.modelspace()
    msp.add_circle((0, 0), 40, dxfattribs={"layer": "种子轮"})
    msp.add_line((0, 0), (10, 0), dxfattribs={"layer": "Wall"})
    lines = format_table(summarize(cadbridge.load(save(doc, tmp_path)))).splitlines()
    head = lines[1]
    end = _width(head[:head.index("segments") + len("segments")])
    for name in ("种子轮", "Wall"):
        row = next(line for line in lines if line.startswith(name))
        first_number = row[len(name):].split()[0]
        cut = row.index(first_number, len(name)) + len(first_number)
        assert _width(row[:cut]) == end, row
    assert _width("种子轮") == 6 and _width("Straße") == 6
