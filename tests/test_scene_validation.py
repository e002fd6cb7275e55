"""Scene validation: every user error is one SceneError line naming file, key path and expectation."""

from __future__ import annotations

import re

import pytest

from modeler import SceneError, load_scene
from test_modeler_support import BASE, edit, make_scene


def error_of(tmp_path, text, overrides=None, **meter) -> str:
    path = make_scene(tmp_path, text, **meter)
    with pytest.raises(SceneError) as exc:
        load_scene(path, overrides)
    msg = str(exc.value)
    assert "\n" not in msg
    assert msg.startswith(str(path)), msg  # names the file
    return msg


def test_base_scene_is_valid(tmp_path):
    scene = load_scene(make_scene(tmp_path))
    assert scene.spec.parts["wheel"].motion.rpm == 30.0
    assert scene.part_layers["housing"] == ["HOUSING", "HOPPER", "BAFFLE"]  # case-insensitive


def test_wrong_type_names_key_and_value(tmp_path):
    msg = error_of(tmp_path, edit(BASE, "rpm = 30.0", 'rpm = "fast"'))
    assert msg.endswith('scene.toml: parts.wheel.motion.rpm: expected a number, got "fast"')


def test_boolean_is_not_a_number(tmp_path):
    msg = error_of(tmp_path, edit(BASE, "density = 1200.0", "density = true"))
    assert msg.endswith("materials.soy.density: expected a number, got true")


def test_unknown_key_suggests_closest(tmp_path):
    text = edit(BASE, 'motion = { kind = "rotate"', 'moton = { kind = "rotate"')
    msg = error_of(tmp_path, text)
    assert msg.endswith('scene.toml: parts.wheel.moton: unknown key; did you mean "motion"?')


def test_swapped_letters_suggest_the_key_they_spell(tmp_path):
    """"rmp" is "rpm" with two letters swapped; difflib's ratio alone preferred "ramp"."""
    msg = error_of(tmp_path, edit(BASE, "rpm = 30.0", "rmp = 30.0"))
    assert msg.endswith('scene.toml: parts.wheel.motion.rmp: unknown key; did you mean "rpm"?')


def test_unknown_top_level_table(tmp_path):
    msg = error_of(tmp_path, edit(BASE, "[report]", "[reprot]"))
    assert msg.endswith('reprot: unknown key; did you mean "report"?')


def test_missing_required_key(tmp_path):
    msg = error_of(tmp_path, edit(BASE, "duration = 0.5\n", ""))
    assert msg.endswith("run.duration: missing required key")


@pytest.mark.parametrize("value,expect", [
    ("-5.0", "materials.soy.density: expected a number > 0, got -5.0"),
    ("0", "materials.soy.density: expected a number > 0, got 0.0"),
])
def test_density_must_be_positive(tmp_path, value, expect):
    msg = error_of(tmp_path, edit(BASE, "density = 1200.0", f"density = {value}"))
    assert msg.endswith(expect)


@pytest.mark.parametrize("value", ["1.5", "0.0", "-0.1"])
def test_restitution_outside_unit_interval(tmp_path, value):
    text = edit(BASE, "restitution = 0.6\nfriction = 0.30",
                f"restitution = {value}\nfriction = 0.30")
    msg = error_of(tmp_path, text)
    assert msg.endswith(f'interactions."soy-steel".restitution: expected a number in (0, 1], '
                        f"got {float(value)!r}")


def test_restitution_one_is_allowed(tmp_path):
    text = edit(BASE, "restitution = 0.6\nfriction = 0.30", "restitution = 1.0\nfriction = 0.30")
    scene = load_scene(make_scene(tmp_path, text))
    assert scene.pairs[("soy", "steel")].restitution == 1.0


@pytest.mark.parametrize("value", ["1.0", "0.5"])
def test_exponent_must_exceed_one(tmp_path, value):
    text = edit(BASE, "b = 3.4e-3, n = 2.2 }\nsize_cv", f"b = 3.4e-3, n = {value} }}\nsize_cv")
    msg = error_of(tmp_path, text)
    assert msg.endswith(f"seeds.soy.shape.n: expected a number > 1, got {float(value)!r}")


def test_layer_not_in_drawing_lists_layers(tmp_path):
    msg = error_of(tmp_path, edit(BASE, 'layers = ["WHEEL"]', 'layers = ["WHEL"]'))
    assert 'parts.wheel.layers[0]: layer "WHEL" not in drawing meter.dxf; did you mean "WHEEL"?' \
        in msg
    assert msg.endswith("(layers: BAFFLE, FILL, HOPPER, HOUSING, SENSOR, WHEEL)")


@pytest.mark.parametrize("typed", ["wheel ", " Wheel", "whele"])
def test_a_layer_typed_with_spaces_or_another_case_is_suggested(tmp_path, typed):
    """"m-rotor " (a trailing space) got no suggestion, although layers match without case."""
    msg = error_of(tmp_path, edit(BASE, 'layers = ["WHEEL"]', f'layers = ["{typed}"]'))
    assert f'layer "{typed}" not in drawing meter.dxf; did you mean "WHEEL"?' in msg, msg


def test_layer_in_two_parts(tmp_path):
    msg = error_of(tmp_path, edit(BASE, '"hopper", "BAFFLE"', '"hopper", "WHEEL"'))
    assert 'parts.housing.layers[2]: layer "WHEEL" is already used by part "wheel"' in msg


def test_undefined_material(tmp_path):
    text = edit(BASE, 'layers = ["HOUSING", "hopper", "BAFFLE"]\nmaterial = "steel"',
                'layers = ["HOUSING", "hopper", "BAFFLE"]\nmaterial = "stel"')
    msg = error_of(tmp_path, text)
    assert 'parts.housing.material: undefined material "stel"; did you mean "steel"?' in msg
    assert "presets: brush, maize, pmma, rubber, soybean, steel, wheat" in msg


def test_undefined_seed_kind_in_feed(tmp_path):
    msg = error_of(tmp_path, edit(BASE, 'seeds = "soy"', 'seeds = "soya"'))
    assert msg.endswith('feeds[0].seeds: undefined seed kind "soya"; did you mean "soy"? '
                        "(seeds: soy)")


def test_undefined_report_wheel(tmp_path):
    msg = error_of(tmp_path, edit(BASE, 'cells = "auto"', 'cells = "auto"\nwheel = "wheal"'))
    assert 'report.wheel: undefined part "wheal"; did you mean "wheel"?' in msg


def test_undefined_report_sensor(tmp_path):
    msg = error_of(tmp_path, edit(BASE, 'cells = "auto"', 'cells = "auto"\nsensor = "outlt"'))
    assert msg.endswith('report.sensor: undefined sensor "outlt"; did you mean "outlet"? '
                        "(sensors: outlet)")


def test_unknown_key_without_close_match_lists_keys(tmp_path):
    msg = error_of(tmp_path, edit(BASE, "seed = 7", "seed = 7\nzzz = 1"))
    assert "run.zzz: unknown key; expected one of: dt, dt_safety, duration, gravity," in msg


def test_kt_and_kt_ratio_exclusive(tmp_path):
    msg = error_of(tmp_path, edit(BASE, "friction = 0.45\n", "friction = 0.45\nkt = 10.0\n"
                                                             "kt_ratio = 0.3\n"))
    assert msg.endswith('interactions."soy-soy".kt_ratio: give kt or kt_ratio, not both')


def test_motion_center_type(tmp_path):
    msg = error_of(tmp_path, edit(BASE, 'center = "auto"', 'center = "middle"'))
    assert msg.endswith('parts.wheel.motion.center: expected [x, y] (m) or "auto", got "middle"')


def test_ramp_needs_time(tmp_path):
    msg = error_of(tmp_path, edit(BASE, "rpm = 30.0 }", "ramp = { rpm = 30.0 } }"))
    assert msg.endswith("parts.wheel.motion.ramp: ramp.time: expected a number, got nothing")


def test_missing_interaction_pair(tmp_path):
    text = edit(BASE, '[interactions."soy-steel"]\nrestitution = 0.6\nfriction = 0.30\n'
                'rolling_friction = 0.05\n', "")
    msg = error_of(tmp_path, text)
    assert msg.endswith('interactions: missing pair "soy-steel" (restitution, friction); add '
                        '[interactions."soy-steel"] with restitution and friction, or give them '
                        "in [defaults]")


def test_defaults_fill_a_missing_pair(tmp_path):
    text = edit(BASE, '[interactions."soy-steel"]\nrestitution = 0.6\nfriction = 0.30\n'
                'rolling_friction = 0.05\n', "[defaults]\nrestitution = 0.4\nfriction = 0.25\n")
    scene = load_scene(make_scene(tmp_path, text))
    pair = scene.pairs[("soy", "steel")]
    assert (pair.restitution, pair.friction, pair.rolling_friction) == (0.4, 0.25, 0.0)
    assert pair.sources["friction"] == "scene [defaults]"
    # the explicit pair keeps its own values
    assert scene.pairs[("soy", "soy")].friction == 0.45


def test_pair_with_unknown_material(tmp_path):
    msg = error_of(tmp_path, edit(BASE, '[interactions."soy-soy"]', '[interactions."soy-sto"]'))
    assert 'interactions."soy-sto": undefined material "sto"' in msg


def test_pair_given_twice(tmp_path):
    text = BASE + '\n[interactions."steel-soy"]\nrestitution = 0.5\nfriction = 0.3\n'
    # the duplicate table comes after [report]: TOML puts it back under interactions
    msg = error_of(tmp_path, text)
    assert "pair given twice" in msg


def test_toml_syntax_error_has_line(tmp_path):
    msg = error_of(tmp_path, edit(BASE, "duration = 0.5", "duration = = 0.5"))
    line = BASE.splitlines().index("duration = 0.5") + 1
    assert re.search(rf"scene\.toml: line {line}, column \d+: TOML syntax error: ", msg), msg


def test_a_scene_saved_with_a_byte_order_mark_loads(tmp_path):
    """Windows Notepad writes a UTF-8 byte-order mark; TOML called line 1 an invalid statement."""
    path = make_scene(tmp_path, BASE)
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
    assert load_scene(path).spec.feeds[0].count == 20


def test_a_misspelt_seed_preset_is_named_as_the_preset(tmp_path):
    """It was reported as an undefined material under seeds.soy.material, a key not in the file."""
    text = edit(BASE, '[seeds.soy]\nmaterial = "soy"\n', '[seeds.soy]\npreset = "soyabean"\n')
    msg = error_of(tmp_path, text)
    assert msg.endswith('seeds.soy.preset: unknown preset "soyabean"; did you mean "soybean"? (presets: '
                        'brush, maize, pmma, rubber, soybean, steel, wheat)'), msg


def test_a_layer_without_walls_is_not_called_missing(tmp_path):
    """A layer that holds only text, or only a zero-length line, was "not in drawing"."""
    import ezdxf

    path = make_scene(tmp_path, edit(BASE, 'layers = ["HOUSING", "hopper", "BAFFLE"]',
                                     'layers = ["HOUSING", "hopper", "BAFFLE", "BRUSH", "GUIDE"]'))
    dxf = tmp_path / "meter.dxf"
    doc = ezdxf.readfile(dxf)
    doc.modelspace().add_text("brush to be drawn", dxfattribs={"layer": "BRUSH"})
    doc.modelspace().add_line((0, 0), (0, 0), dxfattribs={"layer": "GUIDE"})
    doc.saveas(dxf)
    with pytest.raises(SceneError) as exc:
        load_scene(path)
    assert str(exc.value).endswith('parts.housing.layers[3]: layer "BRUSH" of drawing meter.dxf holds no '
                                   "wall geometry (1 TEXT); draw it with lines, arcs, circles, polylines, "
                                   "ellipses or splines"), str(exc.value)
    doc.modelspace().delete_entity(next(iter(doc.modelspace().query("TEXT[layer=='BRUSH']"))))
    doc.modelspace().add_line((0, 0), (10, 0), dxfattribs={"layer": "BRUSH"})
    doc.saveas(dxf)
    with pytest.raises(SceneError, match=r'layer "GUIDE" of drawing meter.dxf holds no wall geometry '
                                         r"\(1 degenerate LINE\)"):
        load_scene(path)


def test_integer_required(tmp_path):
    msg = error_of(tmp_path, edit(BASE, "count = 20", "count = 30.5"))
    assert msg.endswith("feeds[0].count: expected an integer, got 30.5")


def test_count_must_be_positive(tmp_path):
    msg = error_of(tmp_path, edit(BASE, "count = 20", "count = 0"))
    assert msg.endswith("feeds[0].count: expected an integer >= 1, got 0")


def test_table_instead_of_array_of_tables(tmp_path):
    msg = error_of(tmp_path, edit(BASE, "[[feeds]]", "[feeds]"))
    assert msg.endswith("feeds: expected a list of tables (write [[feeds]]), got a table")


def test_format_not_known(tmp_path):
    msg = error_of(tmp_path, edit(BASE, 'formats = ["mp4"]', 'formats = ["avi"]'))
    assert msg.endswith('report.formats[0]: expected "mp4" or "gif", got "avi"')


@pytest.mark.parametrize("value, shown", [('"up"', '"up"'), ("2", "2"), ("true", "true")])
def test_report_direction_not_known(tmp_path, value, shown):
    """Was a pydantic union path: report.direction."literal['down','majority','both']": ..."""
    msg = error_of(tmp_path, edit(BASE, 'formats = ["mp4"]', f'formats = ["mp4"]\ndirection = {value}'))
    assert msg.endswith(f'report.direction: expected "down", "majority", "both", 1 or -1, got {shown}')


def test_region_layer_without_loop(tmp_path):
    msg = error_of(tmp_path, edit(BASE, 'region = "FILL"', 'region = "SENSOR"'))
    assert msg.endswith('feeds[0].region: layer "SENSOR" has 0 closed loops, expected exactly one '
                        "(the fill region)")


def test_a_fill_region_left_open_by_a_gap_names_the_gap(tmp_path):
    """inspect warns of the 0.01 mm gap; run used to say only "0 closed loops"."""
    import ezdxf

    path = make_scene(tmp_path, BASE)
    dxf = tmp_path / "meter.dxf"
    doc = ezdxf.readfile(dxf)
    msp = doc.modelspace()
    for e in list(msp.query("LWPOLYLINE[layer=='FILL']")):
        msp.delete_entity(e)
    line = msp.add_lwpolyline([(0, 100), (50, 100), (50, 140), (0, 140), (0, 100.01)],
                              dxfattribs={"layer": "FILL"})  # 0.01 mm short of closing
    doc.saveas(dxf)
    with pytest.raises(SceneError) as exc:
        load_scene(path)
    assert str(exc.value).endswith(
        'feeds[0].region: layer "FILL" has 0 closed loops, expected exactly one (the fill region); it '
        f"nearly closes: a gap of 0.01 mm at (0, 100.005) mm between handles {line.dxf.handle} and "
        f"{line.dxf.handle}: close it in the drawing"), str(exc.value)


def test_region_box_must_be_ordered(tmp_path):
    msg = error_of(tmp_path, edit(BASE, 'region = "FILL"', "region = [0.1, 0.0, 0.0, 0.1]"))
    assert "feeds[0].region: expected a box [xmin, ymin, xmax, ymax] with xmin < xmax" in msg


def test_sensor_layer_must_hold_one_line(tmp_path):
    msg = error_of(tmp_path, edit(BASE, 'layer = "SENSOR"', 'layer = "HOPPER"'))
    assert msg.endswith('sensors[0].layer: layer "HOPPER" has 2 lines, 0 arcs and 0 elliptic arcs, '
                        "expected exactly one line")


def test_motion_needs_one_speed(tmp_path):
    msg = error_of(tmp_path, edit(BASE, "rpm = 30.0 }", "rpm = 30.0, ramp = { rpm = 30.0, "
                                                         "time = 0.5 } }"))
    assert msg.endswith("parts.wheel.motion.rpm: a rotating part needs exactly one of rpm, ramp, "
                        "table; got rpm, ramp")


def test_motion_table_times_increase(tmp_path):
    msg = error_of(tmp_path, edit(BASE, "rpm = 30.0 }", "table = [[0.0, 0.0], [0.5, 30.0], "
                                                         "[0.4, 30.0]] }"))
    assert "parts.wheel.motion.table: times must increase, got [0.0, 0.5, 0.4]" in msg


def test_motion_kind_literal(tmp_path):
    msg = error_of(tmp_path, edit(BASE, 'kind = "rotate"', 'kind = "spin"'))
    assert msg.endswith('parts.wheel.motion.kind: expected "fixed", "rotate" or "translate", '
                        'got "spin"')


def test_one_sided_walls_refused(tmp_path):
    msg = error_of(tmp_path, edit(BASE, 'material = "steel"\nmotion',
                                  'material = "steel"\ntwo_sided = false\nmotion'))
    assert "parts.wheel.two_sided: one-sided walls are not supported" in msg


def test_names_must_be_identifiers(tmp_path):
    text = BASE.replace("[seeds.soy]", '[seeds."soy-bean"]')
    msg = error_of(tmp_path, text)
    assert 'seeds."soy-bean": names use letters, digits and _ only' in msg


def test_missing_drawing_file(tmp_path):
    msg = error_of(tmp_path, edit(BASE, 'file = "meter.dxf"', 'file = "nope.dxf"'))
    assert "drawing.file: drawing not found: " in msg and msg.endswith("nope.dxf")


def test_relative_drawing_path_resolves_against_scene_folder(tmp_path, monkeypatch):
    sub = tmp_path / "deep"
    sub.mkdir()
    path = make_scene(sub)
    monkeypatch.chdir(tmp_path)
    scene = load_scene("deep/scene.toml")
    assert scene.drawing_path == (sub / "meter.dxf").resolve()


def test_unitless_drawing_needs_units(tmp_path):
    msg = error_of(tmp_path, BASE, units=0)
    assert "drawing.file:" in msg and "units" in msg
    scene = load_scene(make_scene(tmp_path, edit(BASE, 'file = "meter.dxf"',
                                                 'file = "meter.dxf"\nunits = "mm"'), units=0))
    hub = [a for a in scene.drawing.layer("WHEEL").arcs if abs(a.radius - 0.015) < 1e-12]
    assert len(hub) == 1 and abs(hub[0].center[0] - 0.030) < 1e-12  # mm -> m


def test_seed_without_shape_or_preset(tmp_path):
    text = edit(BASE, "shape = { a = 3.8e-3, b = 3.4e-3, n = 2.2 }\n", "")
    msg = error_of(tmp_path, text)
    assert msg.endswith("seeds.soy.shape: missing required key (or set preset = a seed preset)")


def test_wall_preset_as_seed_preset(tmp_path):
    msg = error_of(tmp_path, edit(BASE, 'material = "soy"\nshape', 'preset = "steel"\n'
                                  'material = "soy"\nshape'))
    assert 'seeds.soy.preset: "steel" is a wall preset, expected a seed preset' in msg


def test_override_type_error_is_marked(tmp_path):
    msg = error_of(tmp_path, BASE, overrides={"parts.wheel.motion.rpm": "fast"})
    assert msg.endswith('parts.wheel.motion.rpm (override): expected a number, got "fast"')


def test_override_into_missing_list_item(tmp_path):
    msg = error_of(tmp_path, BASE, overrides={"feeds.3.count": 5})
    assert 'override "feeds.3.count": feeds has no item 3 (the list has 1)' in msg


def test_a_seed_size_typed_in_millimetres(tmp_path):
    msg = error_of(tmp_path, edit(BASE, "a = 3.8e-3", "a = 3.8"))
    assert msg.endswith("seeds.soy.shape.a: 3.8 m is larger than any seed (scene lengths are in "
                        "metres: 3.8 mm is 0.0038)")


def test_a_thickness_in_millimetres_and_a_count_beyond_memory(tmp_path):
    """A 6 m thick seed (6.0 for 6 mm) is 1000x too heavy; 1e11 seeds used to end in a
    MemoryError traceback with exit 1."""
    msg = error_of(tmp_path, BASE, overrides={"seeds.soy.thickness": 6.0})
    assert msg.endswith("seeds.soy.thickness (override): 6.0 m is thicker than any seed (scene lengths "
                        "are in metres: 6 mm is 0.006)")
    msg = error_of(tmp_path, BASE, overrides={"feeds.0.count": 10 ** 11})
    assert msg.endswith("feeds[0].count (override): 100000000000 seeds are more than the engine can hold "
                        "(at most 1,000,000 per feed)")


def test_override_of_a_part_or_seed_that_is_not_there(tmp_path):
    """A misspelt part name used to create a new part and fail on its missing layers."""
    msg = error_of(tmp_path, BASE, overrides={"parts.wheeel.motion.rpm": 40})
    assert msg.endswith('override "parts.wheeel.motion.rpm": no part "wheeel" in the scene; '
                        'did you mean "wheel"?')
    msg = error_of(tmp_path, BASE, overrides={"seeds.soya.size_cv": 0.1})
    assert msg.endswith('override "seeds.soya.size_cv": no seed kind "soya" in the scene; '
                        'did you mean "soy"?')
    # a preset is a whole seed kind: that one may be new
    from modeler.scene import apply_overrides

    raw = {"seeds": {"soy": {"preset": "soybean"}}}
    data, paths = apply_overrides(raw, {"seeds.maize.preset": "maize"}, "scene.toml")
    assert data["seeds"] == {"soy": {"preset": "soybean"}, "maize": {"preset": "maize"}}
    assert paths == ["seeds.maize.preset"] and raw == {"seeds": {"soy": {"preset": "soybean"}}}


def test_overrides_apply(tmp_path):
    scene = load_scene(make_scene(tmp_path), {"parts.wheel.motion.rpm": 40, "run.duration": 0.1,
                                              "feeds.0.count": 12,
                                              'interactions."soy-steel".friction': 0.2})
    assert scene.spec.parts["wheel"].motion.rpm == 40.0
    assert scene.spec.run.duration == 0.1
    assert scene.spec.feeds[0].count == 12
    assert scene.pairs[("soy", "steel")].friction == 0.2
    assert scene.overrides["run.duration"] == 0.1
