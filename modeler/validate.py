"""Validation helpers shared by the scene schema: value types with one-line messages, and the
translation of pydantic's errors into `SceneError` lines.

Terms:
    key path   the dotted location of a value in the scene file, list items as ``[i]`` and keys that
               are not plain identifiers quoted: ``parts.wheel.motion.rpm``, ``feeds[0].count``,
               ``interactions."soybean-steel".friction``.
    message    ``<file>: <key path>: <what was expected>, got <value as written in TOML>``.

The schema (`modeler.scene`) is strict: a string is never read as a number, a float never as an
integer, true/false never as a number. Unknown keys are errors, with the closest valid key
suggested (`difflib.get_close_matches`).
"""

from __future__ import annotations

import difflib
import json
import math
import re
from typing import Annotated, Any, Iterable

from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, ValidationError
from pydantic import model_validator
from pydantic_core import PydanticCustomError

from modeler.errors import SceneError

__all__ = [
    "Spec",
    "Num",
    "Int",
    "ranged",
    "int_ranged",
    "num_or",
    "vec",
    "show",
    "format_path",
    "suggest",
    "scene_error_from_pydantic",
    "NAME_RE",
]

#: Names of materials, seeds and parts: letters, digits and underscores ("-" separates pair names).
NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def show(value: Any) -> str:
    """A value as the user would write it in TOML (strings in double quotes, true/false)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {show(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(show(v) for v in value) + "]"
    return str(value)


def format_path(loc: Iterable) -> str:
    """Key path of a pydantic `loc` tuple: ``("feeds", 0, "count")`` -> ``feeds[0].count``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
            continue
        text = str(part)
        if not _IDENT.match(text):
            text = json.dumps(text)
        out += ("." if out else "") + text
    return out


def suggest(word: str, choices: Iterable[str]) -> str:
    """'; did you mean "x"?' for the closest choice, or an empty string. Case and spaces around
    the word are ignored ("m-rotor " for "M-ROTOR"); a choice with the same letters (two swapped:
    "rmp" for "rpm") comes first, since difflib's ratio alone would prefer "ramp"."""
    choices = sorted(choices)
    key = word.lower().strip()
    letters = sorted(key)
    close = [c for c in choices if c.lower().strip() == key]
    close = close or [c for c in choices if sorted(c.lower().strip()) == letters]
    if not close:
        lower = {c.lower(): c for c in choices}
        close = [lower[c] for c in difflib.get_close_matches(key, list(lower), n=1)]
    return f'; did you mean "{close[0]}"?' if close else ""


class Spec(BaseModel):
    """Base of every scene table: strict types, frozen, unknown keys rejected with a suggestion."""

    model_config = ConfigDict(strict=True, extra="forbid", frozen=True)

    @model_validator(mode="before")
    @classmethod
    def _reject_unknown_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            known = set(cls.model_fields)
            for key in data:
                if key not in known:
                    hint = suggest(str(key), known)
                    if not hint:
                        hint = "; expected one of: " + ", ".join(sorted(known))
                    raise PydanticCustomError("unknown_key", "unknown key{hint}",
                                              {"key": key, "hint": hint})
        return data


def _num(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise PydanticCustomError("num", "expected a number, got {got}", {"got": show(value)})
    value = float(value)
    if not math.isfinite(value):
        raise PydanticCustomError("num", "expected a finite number, got {got}", {"got": show(value)})
    return value


def _int(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise PydanticCustomError("int", "expected an integer, got {got}", {"got": show(value)})
    return int(value)


#: A float [unit given by the field]; ints accepted, strings and booleans refused.
Num = Annotated[float, BeforeValidator(_num)]
#: An integer; floats, strings and booleans refused.
Int = Annotated[int, BeforeValidator(_int)]


def _interval_text(lo, hi, lo_open, hi_open) -> str:
    if hi is None:
        return f"> {lo:g}" if lo_open else f">= {lo:g}"
    if lo is None:
        return f"< {hi:g}" if hi_open else f"<= {hi:g}"
    return f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def _range_check(lo, hi, lo_open, hi_open, what):
    text = _interval_text(lo, hi, lo_open, hi_open)

    def check(value):
        bad = (lo is not None and (value < lo or (lo_open and value == lo))) or (
            hi is not None and (value > hi or (hi_open and value == hi)))
        if bad:
            raise PydanticCustomError("range", "expected {what} {text}, got {got}",
                                      {"what": what, "text": text, "got": show(value)})
        return value

    return check


def ranged(lo=None, hi=None, *, lo_open=False, hi_open=False):
    """A number constrained to an interval, e.g. ``ranged(0, 1, lo_open=True)`` for (0, 1]."""
    return Annotated[float, BeforeValidator(_num),
                     AfterValidator(_range_check(lo, hi, lo_open, hi_open, "a number"))]


def int_ranged(lo=None, hi=None):
    """An integer in [lo, hi]."""
    return Annotated[int, BeforeValidator(_int),
                     AfterValidator(_range_check(lo, hi, False, False, "an integer"))]


def num_or(*choices: str, lo=None, lo_open=False):
    """A number (optionally > / >= lo) or one of the given words, e.g. ``num_or("auto", lo=0)``."""
    words = " or ".join(json.dumps(c) for c in choices)
    bound = "" if lo is None else " " + _interval_text(lo, None, lo_open, False)

    def check(value):
        if isinstance(value, str) and value in choices:
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise PydanticCustomError("num_or", "expected a number{bound} or {words}, got {got}",
                                      {"bound": bound, "words": words, "got": show(value)})
        if lo is not None and (value < lo or (lo_open and value == lo)):
            raise PydanticCustomError("num_or", "expected a number{bound} or {words}, got {got}",
                                      {"bound": bound, "words": words, "got": show(value)})
        return float(value)

    return Annotated[Any, BeforeValidator(check)]


def vec(n: int, what: str = "numbers"):
    """A list of exactly n numbers, e.g. ``vec(2)`` for ``[x, y]``; returned as a tuple of floats."""

    def check(value):
        if (not isinstance(value, (list, tuple)) or len(value) != n
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)
                or not all(math.isfinite(v) for v in value)):
            raise PydanticCustomError("vec", "expected a list of {n} {what}, got {got}",
                                      {"n": n, "what": what, "got": show(value)})
        return tuple(float(v) for v in value)

    return Annotated[tuple, BeforeValidator(check)]


_MESSAGES = {
    "missing": "missing required key",
    "string_type": "expected a string, got {got}",
    "bool_type": "expected true or false, got {got}",
    "list_type": "expected a list, got {got}",
    "tuple_type": "expected a list, got {got}",
    "dict_type": "expected a table, got {got}",
    "model_type": "expected a table, got {got}",
    "model_attributes_type": "expected a table, got {got}",
    "float_type": "expected a number, got {got}",
    "int_type": "expected an integer, got {got}",
    "too_short": "expected at least {min_length} item(s), got {got}",
    "too_long": "expected at most {max_length} item(s), got {got}",
    "string_too_short": "expected a non-empty string, got {got}",
}


def _one(err: dict) -> tuple[str, str]:
    loc = list(err.get("loc", ()))
    ctx = dict(err.get("ctx") or {})
    kind = err.get("type", "")
    if "key" in ctx and kind in ("unknown_key", "keyed"):  # a key, or a (key, subkey, ...) path
        key = ctx["key"]
        loc.extend(key if isinstance(key, (list, tuple)) else [key])
    if kind == "list_type" and isinstance(err.get("input"), dict) and loc:
        return format_path(loc), (f"expected a list of tables (write [[{loc[-1]}]]), got a table"
                                  if isinstance(loc[-1], str) else "expected a list, got a table")
    if kind == "literal_error":
        expected = str(ctx.get("expected", "")).replace("'", '"')
        return format_path(loc), f"expected {expected}, got {show(err.get('input'))}"
    template = _MESSAGES.get(kind)
    if template is None:
        return format_path(loc), str(err.get("msg", kind))
    return format_path(loc), template.format(got=show(err.get("input")), **ctx)


def scene_error_from_pydantic(exc: ValidationError, file: str,
                              overridden: Iterable[str] = ()) -> SceneError:
    """One `SceneError` line for the first error of a pydantic validation (and how many more).

    Args:
        exc: the pydantic error.
        file: scene file name as the user gave it.
        overridden: key paths set by overrides (marked "(override)" in the message).
    """
    errors = exc.errors(include_url=False)
    path, text = _one(errors[0])
    mark = " (override)" if path in set(overridden) else ""
    more = f" (and {len(errors) - 1} more error(s))" if len(errors) > 1 else ""
    where = f"{path}{mark}: " if path else ""
    return SceneError(f"{file}: {where}{text}{more}")
