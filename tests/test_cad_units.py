"""Units: every $INSUNITS length code to metres (exact factors by definition), the unitless
refusal, and the explicit `units=` override."""

import math

import pytest

import cadbridge
from cad_fixtures import new_doc, save
from cadbridge import CadError

INCH = 0.0254  # exact by definition (1959)
# (code, name, metres per unit) — from the unit definitions, not from ezdxf
CASES = [
    (1, "in", INCH),
    (2, "ft", 12 * INCH),
    (3, "mi", 5280 * 12 * INCH),
    (4, "mm", 1e-3),
    (5, "cm", 1e-2),
    (6, "m", 1.0),
    (7, "km", 1e3),
    (8, "uin", 1e-6 * INCH),
    (9, "mil", 1e-3 * INCH),
    (10, "yd", 36 * INCH),
    (11, "angstrom", 1e-10),
    (12, "nm", 1e-9),
    (13, "um", 1e-6),
    (14, "dm", 0.1),
    (15, "dam", 10.0),
    (16, "hm", 100.0),
    (17, "Gm", 1e9),
    (18, "au", 149597870700.0),
    (21, "us_ft", 1200 / 3937),
    (22, "us_in", 100 / 3937),
    (23, "us_yd", 3600 / 3937),
    (24, "us_mi", 6336000 / 3937),
]


def _drawing(tmp_path, units_code, name="u.dxf", k=1.0):
    """A 3-4-5 line and a circle r = 2 at (10, 0), coordinates multiplied by k."""
    doc = new_doc(units_code)
    msp = doc.modelspace()
    msp.add_line((0, 0), (3 * k, 4 * k), dxfattribs={"layer": "L"})
    msp.add_circle((10 * k, 0), 2 * k, dxfattribs={"layer": "C"})
    return save(doc, tmp_path, name)


@pytest.mark.parametrize("code,name,factor", CASES, ids=[c[1] for c in CASES])
def test_every_length_unit(tmp_path, code, name, factor):
    k = 1e-3 / factor  # a drawing a few mm in size, whatever its unit
    d = cadbridge.load(_drawing(tmp_path, code, k=k))
    assert d.source_units == name
    assert d.layer("L").length == pytest.approx(5e-3, rel=1e-9)
    arc = d.layer("C").arcs[0]
    assert arc.radius == pytest.approx(2e-3, rel=1e-9)
    assert arc.center[0] == pytest.approx(10e-3, rel=1e-9)
    s = cadbridge.summarize(d)
    assert s["units"] == "m" and s["source_units"] == name
    assert s["layers"]["C"]["length"] == pytest.approx(4 * math.pi * 1e-3, rel=1e-9)
    assert s["layers"]["C"]["bbox"] == pytest.approx([8e-3, -2e-3, 12e-3, 2e-3], rel=1e-9)


def test_same_numbers_scale_with_the_unit(tmp_path):
    mm = cadbridge.load(_drawing(tmp_path, 4, "mm.dxf"))
    inch = cadbridge.load(_drawing(tmp_path, 1, "in.dxf"))
    assert inch.layer("L").length / mm.layer("L").length == pytest.approx(25.4, rel=1e-12)


@pytest.mark.parametrize("header", ["missing", 0])
def test_unitless_drawing_is_refused(tmp_path, header):
    path = _drawing(tmp_path, None if header == "missing" else 0)
    with pytest.raises(CadError) as exc:
        cadbridge.load(path)
    msg = str(exc.value)
    why = "no $INSUNITS in its header (DXF R12 files never have one)" if header == "missing" else "$INSUNITS = 0"
    assert msg == (f"{path}: drawing has no units ({why}); "
                   f"pass units= (mm|cm|m|in|ft): seedsim inspect --units mm, "
                   f"or [drawing] units = \"mm\" in the scene")


@pytest.mark.parametrize("given,factor", [("mm", 1e-3), ("cm", 1e-2), ("m", 1.0), ("in", INCH),
                                          ("ft", 12 * INCH), ("inch", INCH), ("MM", 1e-3),
                                          ("µm", 1e-6)])
def test_unitless_drawing_with_explicit_units(tmp_path, given, factor):
    d = cadbridge.load(_drawing(tmp_path, 0), units=given)
    assert d.layer("L").length == pytest.approx(5 * factor, rel=1e-9)
    assert not d.warnings


def test_explicit_units_override_the_file_with_a_warning(tmp_path):
    path = _drawing(tmp_path, 4)
    d = cadbridge.load(path, units="in")
    assert d.source_units == "in"
    assert d.layer("L").length == pytest.approx(5 * INCH, rel=1e-9)
    assert any("overrides" in w and "$INSUNITS = 4" in w and path in w for w in d.warnings)
    # agreeing units: no warning
    assert not cadbridge.load(path, units="mm").warnings


def test_unknown_units_name(tmp_path):
    path = _drawing(tmp_path, 0)
    with pytest.raises(CadError, match=r"u\.dxf: unknown units 'furlong'; expected one of mm\|cm"):
        cadbridge.load(path, units="furlong")


def test_non_length_insunits_code_is_refused(tmp_path):
    doc = new_doc(4)
    doc.header["$INSUNITS"] = 25
    doc.modelspace().add_line((0, 0), (1, 0))
    path = save(doc, tmp_path)
    with pytest.raises(CadError, match=r"\$INSUNITS = 25 is not a length unit; pass units="):
        cadbridge.load(path)


def test_factors_agree_with_ezdxf_conversion_factor():
    """Our exact factors vs ezdxf's table, wherever ezdxf converts the code (ezdxf's values are
    printed to ~10 digits; light years and parsecs in ezdxf are rounded, checked loosely)."""
    from ezdxf import units as ezu

    from cadbridge.units import METRES_PER_UNIT, UNIT_CODES

    checked = 0
    for code in UNIT_CODES:
        try:
            theirs = ezu.conversion_factor(code, ezu.M)
        except (TypeError, ValueError):
            continue
        rel = 2e-3 if code in (19, 20) else 1e-8
        assert METRES_PER_UNIT[code] == pytest.approx(theirs, rel=rel), code
        checked += 1
    assert checked >= 18


def test_an_r12_drawing_is_told_it_has_no_units_field(tmp_path):
    """R12 has no $INSUNITS at all: the refusal says so instead of "$INSUNITS = 0"."""
    import ezdxf

    doc = ezdxf.new("R12")
    doc.modelspace().add_line((0, 0), (3, 4), dxfattribs={"layer": "L"})
    path = str(tmp_path / "r12.dxf")
    doc.saveas(path)
    with pytest.raises(CadError, match=r"no \$INSUNITS in its header \(DXF R12 files never have one\)"):
        cadbridge.load(path)
    assert cadbridge.load(path, units="mm").layer("L").length == pytest.approx(5e-3, rel=1e-12)
