"""Vehicle sets: the shipped files load, and a bad file's error names the key and what is allowed."""

import pytest

from tcenv.config.fields import ConfigError
from tcenv.config.vehicle_sets import VehicleRanges, available_vehicle_sets, load_vehicle_set


def test_the_shipped_sets_load_and_refer_to_the_training_ranges():
    assert available_vehicle_sets() == ["extrapolation", "haulers", "interpolation", "train", "train-mix",
                                        "train-wide"]
    train, inter, extra = (load_vehicle_set(n) for n in ("train", "interpolation", "extrapolation"))
    assert train.ranges == VehicleRanges()  # the file states the dataclass's defaults
    assert inter.ranges == train.ranges and inter.seed != train.seed and inter.outside is None
    assert extra.outside == train.ranges
    # the extrapolation ranges hold the training ones: outside the box is still inside its own ranges
    for name in train.ranges.drawn_names():
        (lo, hi), (wlo, whi) = getattr(train.ranges, name), getattr(extra.ranges, name)
        assert wlo <= lo and hi <= whi, name
    assert train.key == "train@1" and (train.count, inter.count, extra.count) == (256, 8, 8)


def test_the_wide_set_holds_the_train_set_and_reaches_the_haulers():
    train, wide = load_vehicle_set("train").ranges, load_vehicle_set("train-wide").ranges
    for name in train.drawn_names():
        (lo, hi), (wlo, whi) = getattr(train, name), getattr(wide, name)
        assert wlo <= lo and hi <= whi, name
    assert train.final_drive_load_exponent is None and wide.final_drive_load_exponent == (0.6, 1.1)
    assert wide.log_uniform == ("mass_scale",) and train.log_uniform == ()
    # vi-heavy's 120 t and 364 kW from paper-14t's 14 t and 195 kW
    assert wide.mass_scale[0] <= 1.0 and wide.mass_scale[1] >= 120.0 / 14.0
    assert wide.power_scale[1] >= 364.0 / 195.0
    assert wide.drawn_names()[-1] == "final_drive_load_exponent"
    assert "final_drive_load_exponent" not in train.drawn_names()


def test_the_test_haulers_lie_inside_the_wide_ranges_and_outside_the_train_box():
    wide, haulers = load_vehicle_set("train-wide").ranges, load_vehicle_set("haulers")
    assert haulers.outside == load_vehicle_set("train").ranges and haulers.seed != load_vehicle_set("train-wide").seed
    for name in wide.drawn_names():
        (lo, hi), (hlo, hhi) = getattr(wide, name), getattr(haulers.ranges, name)
        assert lo <= hlo and hhi <= hi, name
    assert haulers.ranges.mass_scale[0] > load_vehicle_set("train").ranges.mass_scale[1]


def _write(tmp_path, text):
    p = tmp_path / "my-set.toml"
    p.write_text(text)
    return p


HEAD = 'name = "mine"\nversion = "1"\ndescription = "x"\ncount = 4\nseed = 3\n'


def test_a_file_of_its_own_loads(tmp_path):
    s = load_vehicle_set(_write(tmp_path, HEAD + "[ranges]\nmass_scale = [0.9, 1.1]\n"))
    assert s.ranges.mass_scale == (0.9, 1.1) and s.ranges.power_scale == VehicleRanges().power_scale


@pytest.mark.parametrize(("body", "match"), [
    ("[ranges]\nmass_scal = [0.9, 1.1]\n", r"unknown key 'ranges.mass_scal'; did you mean 'mass_scale'"),
    ("[ranges]\nmass_scale = [1.2, 0.9]\n", r"ranges.mass_scale = \[1.2, 0.9\] is out of range: allowed low <= high"),
    ("[ranges]\nmass_scale = [0.1, 1.0]\n", r"ranges.mass_scale\[0\] = 0.1 is out of range: allowed 0.2 <= value"),
    ("[ranges]\ntorque_curves = ['two-stroke']\n", r"ranges.torque_curves .* allowed a non-empty list of"),
    ("", r"exactly one of \[ranges\] and ranges_from"),
    ('ranges_from = "train"\n[ranges]\n', r"exactly one of \[ranges\] and ranges_from"),
    ('ranges_from = "nowhere"\n', r"vehicle set 'nowhere' not found"),
    ('ranges_from = "interpolation"\n', r"has no \[ranges\] table of its own"),
    ('outside_off = "train"\n', r"unknown key 'outside_off'; did you mean 'outside_of'"),
    ("[ranges]\nlog_uniform = ['mass_scal']\n",
     r"ranges.log_uniform = \['mass_scal'\] is not allowed: allowed a list of \['mass_scale'"),
    ("[ranges]\nlog_uniform = ['final_drive_load_exponent']\n", r"ranges.log_uniform .* is not allowed"),
    ("[ranges]\nfinal_drive_load_exponent = [0.0, 1.0]\nlog_uniform = ['final_drive_load_exponent']\n",
     r"ranges.final_drive_load_exponent = \[0.0, 1.0\] is out of range for a log-uniform draw .*allowed 0 < low"),
    ("[ranges]\nfinal_drive_load_exponent = [0.5, 2.5]\n",
     r"ranges.final_drive_load_exponent\[1\] = 2.5 is out of range: allowed 0.0 <= value <= 2.0"),
])
def test_a_bad_file_names_the_key(tmp_path, body, match):
    with pytest.raises(ConfigError, match=match) as err:
        load_vehicle_set(_write(tmp_path, HEAD + body))
    assert "my-set.toml" in str(err.value) or "unknown key" in str(err.value)


def test_a_set_needs_its_count_and_seed(tmp_path):
    with pytest.raises(ConfigError, match="a vehicle set needs 'count'"):
        load_vehicle_set(_write(tmp_path, 'name = "m"\nversion = "1"\nseed = 0\nranges_from = "train"\n'))
    with pytest.raises(ConfigError, match=r"count = 0 is out of range: allowed 1 <= value"):
        load_vehicle_set(_write(tmp_path, HEAD.replace("count = 4", "count = 0") + 'ranges_from = "train"\n'))


def test_a_union_holds_its_parts():
    mix = load_vehicle_set("train-mix")
    assert [p.key for p in mix.parts] == ["train@1", "train-wide@1"] and mix.count == 512 and mix.ranges is None
    assert mix.key == "train-mix@1"


@pytest.mark.parametrize(("body", "match"), [
    ('parts = []\n', r"parts = \[\] is not allowed: allowed a non-empty list of vehicle sets"),
    ('parts = "train"\n', r"parts = 'train' is not allowed"),
    ('parts = ["train-mix"]\n', r"a part is a union itself"),
    ('parts = ["nowhere"]\n', r"vehicle set 'nowhere' not found"),
    ('parts = ["train"]\ncount = 3\n', r"unknown key 'count'"),
])
def test_a_bad_union_names_the_key(tmp_path, body, match):
    with pytest.raises(ConfigError, match=match):
        load_vehicle_set(_write(tmp_path, 'name = "u"\nversion = "1"\ndescription = "x"\n' + body))
