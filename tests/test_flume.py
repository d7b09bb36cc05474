"""Flume profiles: every bundled profile loads; bad profiles fail with the file and the key named."""

import pytest

from labwave.errors import ConfigError
from labwave.flume import available_flumes, load_flume, profiles_dir

PROFILE = profiles_dir() / "iitb_hr_wallingford.toml"


@pytest.mark.parametrize("name", available_flumes())
def test_every_bundled_profile_loads(name):
    flume = load_flume(name)
    assert flume.total_stroke > 0 and flume.max_velocity > 0 and flume.max_acceleration > 0
    assert flume.controller_rate > 0 and flume.sample_rate > 0
    assert all(0 <= g.position <= flume.length for g in flume.gauges)
    assert load_flume(profiles_dir() / f"{name}.toml") == flume  # by path too


def test_seed_flume_values(flume):
    # seed §4: 50 m x 1 m x 1 m, 800 mm stroke, gauges at 10d, 30d, 50d, 80d for d = 0.3 m, 80 Hz
    assert (flume.length, flume.width, flume.height) == (50.0, 1.0, 1.0)
    assert flume.half_stroke == pytest.approx(0.4)
    assert list(flume.gauge_positions / 0.3) == pytest.approx([10, 30, 50, 80])
    assert flume.sample_rate == 80.0
    assert (flume.ramp, flume.hold_before, flume.hold_after, flume.retract) == (60, 30, 30, 240)
    assert flume.gauges[0].range == pytest.approx(0.6) and flume.gauges[0].resolution == pytest.approx(1e-4)


def _variant(tmp_path, old, new):
    text = PROFILE.read_text()
    assert old in text
    path = tmp_path / "lab.toml"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize("old,new,key", [
    ('total_stroke = "800 mm"', 'total_strok = "800 mm"', "total_strok"),     # misspelt
    ('total_stroke = "800 mm"', '', "total_stroke"),                         # missing
    ('total_stroke = "800 mm"', 'total_stroke = 800', "total_stroke"),       # unit-less
    ('total_stroke = "800 mm"', 'total_stroke = "-800 mm"', "total_stroke"),  # negative
    ('total_stroke = "800 mm"', 'total_stroke = "800 Hz"', "total_stroke"),  # wrong dimension
    ('sample_rate = "80 Hz"', 'sample_rate = "80"', "sample_rate"),
    ('position = "3.0 m"', 'position = "3.0"', "position"),
])
def test_bad_profile_names_file_and_key(tmp_path, old, new, key):
    path = _variant(tmp_path, old, new)
    with pytest.raises(ConfigError) as err:
        load_flume(path)
    assert str(path) in str(err.value) and key in str(err.value)


def test_misspelt_key_gets_a_suggestion(tmp_path):
    path = _variant(tmp_path, 'max_velocity = "1.0 m/s"', 'max_velocty = "1.0 m/s"')
    with pytest.raises(ConfigError, match="did you mean 'wavemaker.max_velocity'"):
        load_flume(path)


def test_unknown_name_lists_profiles():
    with pytest.raises(ConfigError, match="iitb_hr_wallingford"):
        load_flume("no_such_flume")


def test_units_convert_to_si(tmp_path):
    path = _variant(tmp_path, 'total_stroke = "800 mm"', 'total_stroke = "0.8 m"')
    assert load_flume(path).total_stroke == pytest.approx(load_flume(PROFILE).total_stroke)


# An unknown key is refused whatever its value: a scalar, a list, a table, a nested table or an array of
# tables, at the top level, in a section and in a gauge; the message names the file, the key's dotted path
# and the closest known key.
@pytest.mark.parametrize("old,new,key,closest", [
    ('name = ', 'nmae = "x"\nname = ', "nmae", "name"),                                   # top level: scalar
    ('name = ', 'nmae = ["x", "y"]\nname = ', "nmae", "name"),                            # top level: list
    ('[tank]\n', '[tnak]\nlength = "50 m"\n\n[tank]\n', "tnak", "tank"),                  # top level: table
    ('[tank]\n', '[tnak.bed]\nslope = "0 m"\n\n[tank]\n', "tnak", "tank"),                # top level: nested table
    ('[[gauges]]\n', '[[gauge]]\nname = "WG0"\n\n[[gauges]]\n', "gauge", "gauges"),       # top level: array of tables
    ('[tank]\n', '[tank]\nlenght = "50 m"\n', "tank.lenght", "tank.length"),              # section: scalar
    ('[tank]\n', '[tank]\nwidths = ["1 m", "1 m"]\n', "tank.widths", "tank.width"),       # section: list
    ('[tank]\n', '[tank]\nbedd = [["0 m", "0 m"]]\n', "tank.bedd", "tank.bed"),           # section: list
    ('[daq]\n', '[tank.heights]\nfront = "1 m"\n\n[daq]\n', "tank.heights", "tank.height"),            # section: table
    ('[daq]\n', '[tank.heights.front]\nleft = "1 m"\n\n[daq]\n', "tank.heights", "tank.height"),      # section: nested
    ('[daq]\n', '[[programme.ramps]]\nramp = "60 s"\n\n[daq]\n', "programme.ramps", "programme.ramp"),  # section: array
    ('offset = "0 mm"\n', 'offset = "0 mm"\noffsets = { a = "0 mm" }\n', "gauges[0].offsets", "gauges[0].offset"),
    ('offset = "0 mm"\n', 'offset = "0 mm"\nranges = ["1 mm"]\n', "gauges[0].ranges", "gauges[0].range"),
])
def test_unknown_key_of_any_kind_is_refused(tmp_path, old, new, key, closest):
    path = _variant(tmp_path, old, new)
    with pytest.raises(ConfigError) as err:
        load_flume(path)
    message = str(err.value)
    assert str(path) in message and f"unknown key '{key}'" in message and f"did you mean '{closest}'?" in message


def test_unknown_key_with_no_close_match_lists_the_known_keys(tmp_path):
    path = _variant(tmp_path, '[daq]\n', '[daq]\nbed = [1, 2]\n')
    with pytest.raises(ConfigError, match=r"unknown key 'daq.bed' \(a list; the known keys of \[daq\] are "
                                          r"sample_rate, units\)"):
        load_flume(path)


def test_gauges_must_be_tables_with_a_name(tmp_path):
    path = _variant(tmp_path, 'name = ', 'gauges = ["WG1", "WG2"]\nname = ')
    text = path.read_text()
    path.write_text(text[:text.index("[[gauges]]")])
    with pytest.raises(ConfigError, match=r"key 'gauges' is a list; write each gauge as a \[\[gauges\]\] table"):
        load_flume(path)
    path = _variant(tmp_path, 'name = "WG1"', 'name = 1')
    with pytest.raises(ConfigError, match=r"key 'gauges\[0\].name' must be a non-empty string, got 1"):
        load_flume(path)


def test_reader_tables_keep_their_free_form_names_and_are_checked(tmp_path):
    # [readers.*] channels takes the lab's own channel names (any key) mapped to the profile's gauges
    path = tmp_path / "lab.toml"
    path.write_text(PROFILE.read_text() + '\n[readers.tdms]\nchannels = { "Dev1/ai0" = "WG1", "any name" = "WG2" }\n')
    assert load_flume(path).reader_map("tdms") == {"channels": {"Dev1/ai0": "WG1", "any name": "WG2"}}
    path.write_text(PROFILE.read_text() + '\n[readers.tdms]\nchannels = { "Dev1/ai0" = "WG5" }\n')
    with pytest.raises(ConfigError, match=r"key 'readers.tdms.channels.Dev1/ai0' = 'WG5' is not a gauge of the "
                                          r"profile \(did you mean 'WG4'\? gauges: WG1, WG2, WG3, WG4\)"):
        load_flume(path)
    path.write_text(PROFILE.read_text() + '\n[readers.mat]\nvariables = { tim = "t" }\n')
    with pytest.raises(ConfigError, match=r"maps 'tim' \(did you mean 'readers.mat.variables.time'\?\)"):
        load_flume(path)
    path.write_text(PROFILE.read_text() + '\n[readers.mat]\n[readers.mat.channel]\na = "WG1"\n')
    with pytest.raises(ConfigError, match=r"unknown key 'readers.mat.channel' \(did you mean 'channels'\?\)"):
        load_flume(path)


def _bed(tmp_path, points):
    return _variant(tmp_path, 'default_depth = "0.3 m"\n', f'default_depth = "0.3 m"\nbed = {points}\n')


def test_a_bed_loads_in_si_and_is_linear_between_its_points_and_flat_beyond(tmp_path):
    flume = load_flume(_bed(tmp_path, '[["0 m", "0 m"], ["20 m", "0 m"], ["40 m", "250 mm"]]'))
    assert flume.bed == ((0.0, 0.0), (20.0, 0.0), (40.0, 0.25)) and not flume.flat_bed
    # a 1:80 slope from 20 m to 40 m: 0.125 m at 30 m, 0.25 m from 40 m on, 0 before the toe
    assert list(flume.bed_height([-0.2, 10.0, 30.0, 40.0, 45.0])) == pytest.approx([0.0, 0.0, 0.125, 0.25, 0.25])
    flat = load_flume(PROFILE)
    assert flat.bed == () and flat.flat_bed and list(flat.bed_height([0.0, 30.0])) == [0.0, 0.0]


@pytest.mark.parametrize("points,match", [
    ('[["0 m", "0 m"], ["20 m", "0 m"], ["10 m", "0.1 m"]]', r"tank.bed\[2\]': x = 10 m does not follow the previous "
                                                             r"point's x = 20 m"),
    ('[["1 m", "0 m"], ["20 m", "0.1 m"]]', r"tank.bed\[0\]' = \(1 m, 0 m\): the first point is the bed at mid-stroke"),
    ('[["0 m", "0 m"], ["20 m"]]', r"tank.bed\[1\]' = \['20 m'\] must be a pair"),
    ('[["0 m", "0 m"], ["20 m", "0.1"]]', r"tank.bed\[1\] height' = '0.1' has no unit|tank.bed\[1\] height"),
    ('[["0 m", "0 m"], ["60 m", "0.1 m"]]', r"tank.bed': the point at x = 60 m lies beyond the tank \(tank.length = 50 m\)"),
    ('"flat"', r"tank.bed' must be a list of \[x, height\] points"),
])
def test_a_bad_bed_is_refused_naming_the_file_and_the_point(tmp_path, points, match):
    path = _bed(tmp_path, points)
    with pytest.raises(ConfigError, match=match) as err:
        load_flume(path)
    assert str(path) in str(err.value)


def test_a_bed_above_the_water_or_a_gauge_on_dry_bed_is_refused_at_the_scenes_depth(tmp_path):
    flume = load_flume(_bed(tmp_path, '[["0 m", "0 m"], ["20 m", "0 m"], ["40 m", "0.25 m"]]'))
    flume.check_bed(0.3)                                 # the profile's own depth holds it
    with pytest.raises(ConfigError, match=r"the bed at x = 40 m is 0.25 m high, at or above the still water "
                                          r"\(0.2 m deep at the paddle\)"):
        flume.check_bed(0.2)
    gauge_on_the_slope = load_flume(_bed(tmp_path, '[["0 m", "0 m"], ["9 m", "0.1 m"], ["24 m", "0.29 m"]]'))
    with pytest.raises(ConfigError, match=r"gauge WG3 at x = 15 m stands on dry bed \(the bed is 0.176 m high"):
        gauge_on_the_slope.check_bed(0.17)
