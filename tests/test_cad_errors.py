"""Bad input: every failure is a one-line CadError naming the file (and the entity handle), or a
warning for a degenerate entity that is skipped. Plus the ezdxf.recover fallback."""

import math
import os
import subprocess
import sys

import pytest

import cadbridge
from cad_fixtures import new_doc, save
from cadbridge import CadError


def _raises(path, pattern, **kw):
    with pytest.raises(CadError, match=pattern) as exc:
        cadbridge.load(path, **kw)
    msg = str(exc.value)
    assert "\n" not in msg and str(path) in msg
    assert isinstance(exc.value, ValueError)
    return msg


def _good_text(tmp_path):
    doc = new_doc(4)
    msp = doc.modelspace()
    msp.add_line((0, 0), (10, 0), dxfattribs={"layer": "A"})
    msp.add_circle((0, 0), 5, dxfattribs={"layer": "A"})
    return open(save(doc, tmp_path, "good.dxf")).read()


def test_missing_file(tmp_path):
    _raises(tmp_path / "nope.dxf", r"nope\.dxf: no such file")


def test_directory(tmp_path):
    _raises(tmp_path, r": is a directory, expected a DXF file")


def test_text_junk(tmp_path):
    p = tmp_path / "junk.dxf"
    p.write_text("hello world\nthis is not a drawing\n")
    _raises(p, r"junk\.dxf: is not a DXF file")


def test_binary_junk(tmp_path):
    p = tmp_path / "bin.dxf"
    p.write_bytes(bytes(range(256)) * 8)
    _raises(p, r"bin\.dxf: is not a DXF file \(binary data\)")


def test_random_bytes_without_nul(tmp_path):
    import random

    rng = random.Random(3)
    p = tmp_path / "noise.dxf"
    p.write_bytes(bytes(rng.randrange(1, 256) for _ in range(3000)))
    _raises(p, r"noise\.dxf: is not a (readable )?DXF file")


def test_binary_dxf_is_read(tmp_path):
    doc = new_doc(4)
    doc.modelspace().add_circle((1, 2), 3, dxfattribs={"layer": "C"})
    p = tmp_path / "bin.dxf"
    doc.saveas(p, fmt="bin")
    assert p.read_bytes().startswith(b"AutoCAD Binary DXF")
    arc = cadbridge.load(p).layer("C").arcs[0]
    assert arc.radius == pytest.approx(3e-3)


def test_dwg_is_refused_with_advice(tmp_path):
    p = tmp_path / "meter.dwg"
    p.write_bytes(b"AC1032" + bytes(200))
    _raises(p, r"meter\.dwg: is a DWG file \(AC1032\); DWG is not supported, export the drawing "
               r"as DXF")


def test_empty_file(tmp_path):
    p = tmp_path / "empty.dxf"
    p.write_text("")
    _raises(p, r"empty\.dxf: is empty")


def test_drawing_without_geometry(tmp_path):
    doc = new_doc(4)
    doc.modelspace().add_text("only a note")
    doc.modelspace().add_point((0, 0))
    _raises(save(doc, tmp_path), r"drawing has no geometry .*skipped: POINT 1, TEXT 1\)")


def test_degenerate_entities_are_skipped_with_warnings_naming_handles(tmp_path):
    doc = new_doc(4)
    msp = doc.modelspace()
    line = msp.add_line((1, 1), (1, 1))
    arc = msp.add_arc((0, 0), 0.0, 0, 90)
    circ = msp.add_circle((0, 0), 0.0)
    poly = msp.add_lwpolyline([(2, 2), (2, 2)])
    ell = msp.add_ellipse((0, 0), (5, 0), 1e-15)
    msp.add_line((0, 0), (10, 0), dxfattribs={"layer": "OK"})
    path = save(doc, tmp_path)
    d = cadbridge.load(path)
    assert list(d.layers) == ["OK"]
    for e, what in [(line, "zero-length line"), (arc, "zero-radius arc"),
                    (circ, "zero-radius circle"), (poly, "zero-length piece"),
                    (ell, "degenerate ellipse")]:
        hits = [w for w in d.warnings if f"{e.dxftype()} handle {e.dxf.handle}" in w]
        assert hits and what in hits[0] and path in hits[0], (what, d.warnings)
    assert all("\n" not in w for w in d.warnings)


def test_only_degenerate_entities_is_an_empty_drawing(tmp_path):
    doc = new_doc(4)
    doc.modelspace().add_line((1, 1), (1, 1))
    _raises(save(doc, tmp_path), r"drawing has no geometry")


def test_a_non_finite_coordinate_names_its_entity(tmp_path):
    """A LINE with a NaN end used to pass the reader (inspect printed nan lengths, run failed with
    a traceback in the compiler); it is now refused with its handle."""
    doc = new_doc(4)
    line = doc.modelspace().add_line((0, 0), (10, 0), dxfattribs={"layer": "HOUSING"})
    line.dxf.start = (math.nan, 0.0, 0.0)
    _raises(save(doc, tmp_path), rf"LINE handle {line.dxf.handle}: non-finite p0 \(\[nan 0\.\]\); expected finite")


def test_bad_tolerances(tmp_path):
    path = save(new_doc(4), tmp_path)
    _raises(path, r"spline_tol must be a positive length in metres", spline_tol=0.0)
    # a tolerance of 1e-12 m subdivided a sample's splines for minutes: refused, naming the floor
    _raises(path, r"spline_tol 1e-12 m is finer than 1e-07 m \(0.1 um\)", spline_tol=1e-12)
    _raises(path, r"gap_tol must be a positive length", gap_tol=-1.0)


@pytest.mark.parametrize("damage,finding", [
    ("noeof", "missing EOF"),
    ("noendsec", "missing ENDSEC"),
    ("badfloat", "Invalid floating point"),
])
def test_damaged_file_is_recovered_with_warnings(tmp_path, damage, finding):
    text = _good_text(tmp_path)
    if damage == "noeof":
        text = text.replace("  0\nEOF\n", "")
    elif damage == "noendsec":
        text = text.replace("ENDTAB\n  0\nENDSEC", "ENDTAB", 1)
    else:  # a damaged number in the LINE's end point
        i = text.index("AcDbLine")
        j = text.index(" 11\n", i)
        k = text.index("\n", j + 4)
        text = text[: j + 4] + "10.0x" + text[k:]
    p = tmp_path / f"{damage}.dxf"
    p.write_text(text)
    d = cadbridge.load(p)
    assert d.warnings[0].startswith(f"{p}: damaged DXF (")
    assert finding in d.warnings[0] and "ezdxf.recover" in d.warnings[0]
    layer = d.layer("A")
    assert len(layer.arcs) == 1 and len(layer.segments) == 1
    assert layer.segments[0].length == pytest.approx(10e-3)
    if damage == "badfloat":  # ezdxf's own recovery messages are reported, not printed
        assert any("recover:" in w and "10.0x" in w for w in d.warnings)


def test_unrecoverable_structure_error(tmp_path):
    text = _good_text(tmp_path).replace("  0\nLINE\n", "  0\nLINE\nxx\nyy\n", 1)
    p = tmp_path / "broken.dxf"
    p.write_text(text)
    _raises(p, r"broken\.dxf: is not a readable DXF file \(.*Invalid group code")


def test_undefined_block_is_warned_and_counted(tmp_path):
    doc = new_doc(4)
    msp = doc.modelspace()
    msp.add_line((0, 0), (1, 0))
    doc.blocks.new("GONE")
    ins = msp.add_blockref("GONE", (0, 0))
    path = save(doc, tmp_path)
    text = open(path).read()
    # rename the reference to a block that does not exist
    open(path, "w").write(text.replace("  2\nGONE\n 10\n", "  2\nNOTHERE\n 10\n"))
    d = cadbridge.load(path)
    assert d.skipped.get("INSERT") == 1
    assert any(f"INSERT handle {ins.dxf.handle}" in w and "NOTHERE" in w for w in d.warnings)


@pytest.mark.parametrize("cycle", [["LOOP"], ["A", "B"]], ids=["itself", "through-another"])
def test_a_block_that_contains_itself_is_named(tmp_path, cycle):
    """A block referencing itself, directly or through another block, ran into Python's recursion
    limit: one 2 KB "maximum recursion depth" line that never named the block."""
    doc = new_doc(4)
    for k, name in enumerate(cycle):
        blk = doc.blocks.new(name)
        blk.add_line((0, 0), (10, 0))
        blk.add_blockref(cycle[(k + 1) % len(cycle)], (1, 1))
    outer = doc.modelspace().add_blockref(cycle[0], (0, 0))
    chain = " -> ".join(repr(b) for b in cycle + cycle[:1])
    msg = _raises(save(doc, tmp_path), rf"block '{cycle[0]}' contains itself \({chain}\); remove "
                                       r"that reference from the block in CAD")
    assert f": INSERT handle {outer.dxf.handle}/" in msg and len(msg) < 300, msg


def test_skipped_shapes_are_warned_annotations_only_counted(tmp_path):
    doc = new_doc(4)
    msp = doc.modelspace()
    msp.add_line((0, 0), (1, 0))
    solid = msp.add_solid([(0, 0), (1, 0), (1, 1)])
    xl = msp.add_xline((0, 0), (1, 1))
    mesh = msp.add_polymesh((2, 2))
    msp.add_text("note")
    d = cadbridge.load(save(doc, tmp_path))
    assert d.skipped == {"POLYLINE": 1, "SOLID": 1, "TEXT": 1, "XLINE": 1}
    for e in (solid, xl, mesh):
        assert any(f"{e.dxftype()} entity (handle {e.dxf.handle}) skipped" in w
                   for w in d.warnings), d.warnings
    assert not any("TEXT" in w for w in d.warnings)


def test_import_is_fast_and_lazy():
    """`import cadbridge` must not import ezdxf or matplotlib (both are imported inside
    functions)."""
    code = ("import sys, cadbridge; "
            "print('ezdxf' in sys.modules, 'matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})
    assert out.stdout.split() == ["False", "False"]
