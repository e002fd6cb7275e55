"""Drawing units: `$INSUNITS` codes and user-given unit names → metres.

DXF coordinates are unitless numbers; the header variable `$INSUNITS` says what they mean. Every
length code of `ezdxf.units.InsertUnits` is accepted (1..24). The factors are the exact unit
definitions, which agree with `ezdxf.units.conversion_factor` to its ~10 printed digits (checked
by the tests) but are exact where ezdxf's table is truncated, and cover the codes ezdxf cannot
convert (micro-inches, mils, US survey units).
A unitless drawing (`$INSUNITS` 0 or missing) is never guessed: the caller must pass `units=`.

Terms:
    code    the integer `$INSUNITS` value (4 = mm, 6 = m, 1 = inch, ...)
    name    the short name used in messages and `Drawing.source_units` ("mm", "in", "ft", ...)
    factor  metres per drawing unit, e.g. 0.001 for "mm"
"""

from __future__ import annotations

__all__ = [
    "UNIT_CODES",
    "METRES_PER_UNIT",
    "unit_factor_for_code",
    "unit_name_for_code",
    "parse_units",
    "resolve_units",
]

# $INSUNITS code -> short name (lengths only; 0 = unitless).
UNIT_CODES: dict[int, str] = {
    1: "in",
    2: "ft",
    3: "mi",
    4: "mm",
    5: "cm",
    6: "m",
    7: "km",
    8: "uin",
    9: "mil",
    10: "yd",
    11: "angstrom",
    12: "nm",
    13: "um",
    14: "dm",
    15: "dam",
    16: "hm",
    17: "Gm",
    18: "au",
    19: "ly",
    20: "pc",
    21: "us_ft",
    22: "us_in",
    23: "us_yd",
    24: "us_mi",
}

_INCH = 0.0254  # exact (international inch, 1959)
_US_FT = 1200.0 / 3937.0  # exact (US survey foot)
_AU = 149_597_870_700.0  # exact (IAU 2012)
# Exact factors [m per unit] by definition. ezdxf's own table (`ezdxf.units.METER_FACTOR`) is
# truncated to ~10 digits (miles are off by 3.6e-9 relative, light years by 8e-5, parsecs by
# 1.4e-3) and has no factor for codes 8, 9, 21-24, so the definitions are used here; the tests
# check that they agree with `ezdxf.units.conversion_factor` wherever ezdxf has a usable value.
_FACTORS: dict[int, float] = {
    1: _INCH,
    2: 12 * _INCH,
    3: 63360 * _INCH,
    4: 1e-3,
    5: 1e-2,
    6: 1.0,
    7: 1e3,
    8: 1e-6 * _INCH,
    9: 1e-3 * _INCH,
    10: 36 * _INCH,
    11: 1e-10,
    12: 1e-9,
    13: 1e-6,
    14: 1e-1,
    15: 1e1,
    16: 1e2,
    17: 1e9,
    18: _AU,
    19: 9_460_730_472_580_800.0,  # IAU light year (Julian year × c)
    20: 648000.0 / 3.141592653589793 * _AU,
    21: _US_FT,
    22: _US_FT / 12,
    23: 3 * _US_FT,
    24: 5280 * _US_FT,
}
METRES_PER_UNIT = _FACTORS

# Accepted spellings of `units=` (case-insensitive) -> code.
_ALIASES: dict[str, int] = {
    "in": 1, "inch": 1, "inches": 1, '"': 1,
    "ft": 2, "foot": 2, "feet": 2, "'": 2,
    "mi": 3, "mile": 3, "miles": 3,
    "mm": 4, "millimeter": 4, "millimeters": 4, "millimetre": 4, "millimetres": 4,
    "cm": 5, "centimeter": 5, "centimeters": 5, "centimetre": 5, "centimetres": 5,
    "m": 6, "meter": 6, "meters": 6, "metre": 6, "metres": 6,
    "km": 7, "kilometer": 7, "kilometers": 7, "kilometre": 7, "kilometres": 7,
    "uin": 8, "µin": 8, "microinch": 8, "microinches": 8,
    "mil": 9, "mils": 9, "thou": 9,
    "yd": 10, "yard": 10, "yards": 10,
    "angstrom": 11, "å": 11,
    "nm": 12, "nanometer": 12, "nanometers": 12,
    "um": 13, "µm": 13, "micron": 13, "microns": 13, "micrometer": 13, "micrometers": 13,
    "dm": 14, "decimeter": 14, "decimeters": 14,
    "dam": 15, "decameter": 15,
    "hm": 16, "hectometer": 16,
    "gm": 17, "gigameter": 17,
    "au": 18,
    "ly": 19, "lightyear": 19,
    "pc": 20, "parsec": 20,
    "us_ft": 21, "survey_ft": 21,
    "us_in": 22,
    "us_yd": 23,
    "us_mi": 24,
}

# casefold() maps the micro sign "µ" (U+00B5) to the Greek "μ" (U+03BC): fold the keys too.
_ALIASES = {k.casefold(): v for k, v in _ALIASES.items()}

_SHORT_LIST = "mm|cm|m|in|ft"
#: how to give a drawing its units, wherever it is read (load's units=, the command, the scene)
_HOW = (f'pass units= ({_SHORT_LIST}): seedsim inspect --units mm, or [drawing] units = "mm" in '
        f'the scene')


def unit_factor_for_code(code: int) -> float:
    """Metres per drawing unit for a length `$INSUNITS` code (1..24). KeyError for 0/unknown."""
    return _FACTORS[code]


def unit_name_for_code(code: int) -> str:
    """Short name ("mm", "in" ...) of a length `$INSUNITS` code."""
    return UNIT_CODES[code]


def parse_units(units: str, path: str = "") -> int:
    """The `$INSUNITS` code of a unit name such as "mm", "inch", "ft" (case-insensitive).

    Raises:
        CadError naming the file and the accepted names.
    """
    from cadbridge.errors import CadError

    key = str(units).strip().casefold()
    if key not in _ALIASES:
        raise CadError(
            f"{path}: unknown units {units!r}; expected one of {_SHORT_LIST}, um, yd, mi, km, mil"
        )
    return _ALIASES[key]


def resolve_units(insunits, units: str | None, path: str) -> tuple[float, str, list[str]]:
    """Decide the drawing's units.

    Args:
        insunits: the file's `$INSUNITS` value (int, or None when missing).
        units: the caller's `units=` ("mm", ...) or None.
        path: file name for messages.

    Returns:
        (factor [m per drawing unit], source unit name, warnings)

    Policy: an explicit `units=` wins, with a warning if the file says something else; a file
    without units and no `units=` is a CadError (refuse to guess).
    """
    from cadbridge.errors import CadError

    warnings: list[str] = []
    try:
        code = int(insunits) if insunits is not None else 0
    except (TypeError, ValueError):
        code = 0
    file_known = code in UNIT_CODES
    if units is not None:
        ucode = parse_units(units, path)
        if file_known and unit_factor_for_code(code) != unit_factor_for_code(ucode):
            warnings.append(
                f"{path}: units={units!r} overrides the drawing's own units "
                f"($INSUNITS = {code}, {UNIT_CODES[code]})"
            )
        return unit_factor_for_code(ucode), UNIT_CODES[ucode], warnings
    if code == 0:
        why = ("no $INSUNITS in its header (DXF R12 files never have one)" if insunits is None
               else "$INSUNITS = 0")
        raise CadError(f"{path}: drawing has no units ({why}); {_HOW}")
    if not file_known:
        raise CadError(
            f"{path}: $INSUNITS = {code} is not a length unit; {_HOW}"
        )
    return unit_factor_for_code(code), UNIT_CODES[code], warnings
