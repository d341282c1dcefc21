"""Presets and configuration validation."""

import filecmp
from pathlib import Path

import pytest

from tcenv.config import ConfigError, DrivelineConfig, EngineConfig, load_preset, load_preset_with_provenance
from tcenv.config.presets import available_presets
from tcenv.paths import DATA_DIR, PRESETS_DIR

SHARED_DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"


def test_shipped_presets_load_and_build():
    assert {"paper-14t", "fmtv"} <= set(available_presets())
    for name in available_presets():
        cfg = load_preset(name)
        d = cfg.build()
        assert d.gearbox.n_gears == 6
        assert d.engine.p_max > 0


def test_paper_values_are_marked_as_the_papers():
    cfg, prov = load_preset_with_provenance("paper-14t")
    assert cfg.vehicle.mass_kg == 14000.0 and prov["vehicle.mass_kg"].startswith("paper:")
    assert cfg.engine.max_power_kw == 195.0 and prov["engine.max_power_kw"].startswith("paper:")
    assert cfg.engine.rated_speed_rpm == 2300.0 and prov["engine.rated_speed_rpm"].startswith("paper:")
    assert prov["converter.c_cpl"].startswith("paper:")
    assert prov["gearbox.ratios"].startswith("assumption:")
    # every field that the models use is set explicitly in the preset, so nothing hides in a default
    table_only = {"engine.table_interpolation", "engine.table_torque", "converter.torque_ratio_interpolation",
                  "converter.absorption_interpolation", "converter.k_scale"}
    for section in ("engine", "converter", "gearbox", "vehicle"):
        sub = getattr(cfg, section)
        for name in sub.field_names():
            if getattr(sub, name) is not None and f"{section}.{name}" not in table_only:
                assert f"{section}.{name}" in prov, f"{section}.{name} not set and marked in paper-14t.toml"


@pytest.mark.skipif(not SHARED_DATA.is_dir(), reason="shared/data not beside the checkout")
@pytest.mark.parametrize("name", ["engine_chrono_fmtv.csv", "tc_chrono_fmtv.csv", "tc_vehicleinterfaces_lambda.csv"])
def test_packaged_data_equal_shared_originals(name):
    assert filecmp.cmp(DATA_DIR / name, SHARED_DATA / name, shallow=False)


def test_misspelled_key_is_rejected_with_suggestion():
    with pytest.raises(ConfigError, match=r"unknown key 'engine.max_pwer_kw'; did you mean 'max_power_kw'"):
        DrivelineConfig.from_mapping({"engine": {"max_pwer_kw": 100}})
    with pytest.raises(ConfigError, match="unknown key 'vehicel'"):
        DrivelineConfig.from_mapping({"vehicel": {}})


@pytest.mark.parametrize("mapping,key,allowed", [
    ({"vehicle": {"mass_kg": -5}}, "vehicle.mass_kg", "500"),
    ({"vehicle": {"wheel_radius_m": 5}}, "vehicle.wheel_radius_m", "2.0"),
    ({"gearbox": {"ratios": [3, 2, 1]}}, "gearbox.ratios", "6"),
    ({"gearbox": {"ratios": [1, 2, 3, 4, 5, 6]}}, "gearbox.ratios", "decreasing"),
    ({"converter": {"model": "cubic", "eta1": 1.3, "i1": 0.8, "kh0": 2, "k0": 40}}, "converter.eta1", "1.0"),
    ({"converter": {"model": "cubic", "eta1": 0.86, "i1": 0.83, "kh0": 3.5, "k0": 40}}, "kh0", "3*eta1/i1"),
    ({"converter": {"model": "quadratic", "eta1": 0.86, "i1": 0.83}}, "converter.k0", "required"),
    ({"converter": {"absorption": "papr", "eta1": 0.86, "i1": 0.83, "kh0": 2, "k0": 40}}, "converter.absorption",
     "paper_normalised"),
    ({"engine": {"model": "leiderman", "max_power_kw": 195}}, "engine.rated_speed_rpm", "required"),
    ({"engine": {"idle_rpm": "fast"}}, "engine.idle_rpm", "number"),
    ({"soils": {"road": {"adhesion": 3}}}, "soils.road.adhesion", "1.5"),
])
def test_out_of_range_values_name_key_and_range(mapping, key, allowed):
    with pytest.raises(ConfigError) as exc:
        DrivelineConfig.from_mapping(mapping).build()
    assert key in str(exc.value) and allowed in str(exc.value)


def test_config_is_frozen_and_round_trips():
    cfg = load_preset("paper-14t")
    with pytest.raises(AttributeError):
        cfg.vehicle.mass_kg = 1.0  # type: ignore[misc]
    again = DrivelineConfig.from_mapping(cfg.to_mapping())
    assert again.to_mapping() == cfg.to_mapping()
    assert EngineConfig.from_mapping(cfg.engine.to_mapping()) == cfg.engine


def test_preset_without_provenance_or_malformed_is_rejected(tmp_path):
    text = (PRESETS_DIR / "paper-14t.toml").read_text()
    missing = text.replace('"vehicle.mass_kg" = "paper: 14 tonnes vehicle"\n', "")
    (tmp_path / "a.toml").write_text(missing)
    with pytest.raises(ConfigError, match=r"vehicle\.mass_kg.*no \[provenance\]"):
        load_preset(tmp_path / "a.toml")
    bad_kind = text.replace('"paper: 14 tonnes vehicle"', '"guess: 14 t"')
    (tmp_path / "b.toml").write_text(bad_kind)
    with pytest.raises(ConfigError, match=r"provenance of 'vehicle\.mass_kg'"):
        load_preset(tmp_path / "b.toml")
    (tmp_path / "c.toml").write_text("[engine\nmodel = 1")
    with pytest.raises(ConfigError, match="malformed TOML"):
        load_preset(tmp_path / "c.toml")
    with pytest.raises(ConfigError, match="not found"):
        load_preset("no-such-preset")
