"""Parameter files: every shipped config loads; bad input gives errors that name the key."""

import dataclasses
import math

import pytest
import yaml

from conftest import CONFIG_DIR, config
from trum_ros.model.parameter import Plausible, default_of, param, spec_of
from trum_ros.model.params import (_SECTION_TYPES, ModelParams, ParameterError, default_config_yaml, load_params,
                                   parameter_sources, params_from_dict, params_to_dict, params_to_yaml,
                                   uncertain_parameters)

CONFIGS = sorted(p.stem for p in CONFIG_DIR.glob("*.yaml"))


def test_all_required_configs_exist():
    assert {"hdd_pull_spring", "hdd_cylinder_spring", "thesis_case1", "thesis_case2", "thesis_case3",
            "thesis_case4"} <= set(CONFIGS)


@pytest.mark.parametrize("name", CONFIGS)
def test_config_loads_and_round_trips(name, tmp_path):
    p = load_params(config(name))
    assert p.name == name
    copy = tmp_path / "copy.yaml"
    copy.write_text(params_to_yaml(p))
    assert load_params(copy) == p


@pytest.mark.parametrize("name", CONFIGS)
def test_every_value_in_a_config_says_where_it_comes_from(name):
    lines = [ln for ln in config(name).read_text().splitlines() if ln.startswith("  ") and ":" in ln]
    assert lines
    for line in lines:
        assert "#" in line, f"{name}: no source comment on {line.strip()!r}"
    assert all(parameter_sources().values())


def test_thesis_cases_follow_table_6_1():
    cases = {n: load_params(config(f"thesis_case{n}")) for n in (1, 2, 3, 4)}
    assert [cases[n].spring.preset for n in (1, 2, 3, 4)] == ["pull", "cylinder", "pull", "cylinder"]
    assert all(cases[n].imperfection.initial_tilt_y_rad == 1e-5 for n in cases)
    assert cases[1].load.bias_torque_y_Nm == cases[2].load.bias_torque_y_Nm == 0.0
    assert cases[3].load.bias_torque_y_Nm != 0.0 and cases[4].load.bias_torque_y_Nm != 0.0
    perfect = load_params(config("hdd_pull_spring"))
    assert perfect.imperfection.initial_tilt_y_rad == 0.0 and perfect.teeth.height_error_rms_m == 0.0
    assert perfect.drive.amplitude_A_V == perfect.drive.amplitude_B_V == 50.0  # 100 V peak-to-peak
    assert math.isclose(perfect.drive.phase_rad, math.pi / 2)


def test_out_of_range_names_key_value_and_range():
    with pytest.raises(ParameterError, match=r"spring\.preload_N = -1\.0 is outside the allowed range \[0\.0, 2000\.0\]"):
        load_params(config("hdd_pull_spring"), ["spring.preload_N=-1"])


def test_unknown_keys_are_rejected():
    with pytest.raises(ParameterError, match=r"unknown key spring\.preload \(allowed: "):
        load_params(config("hdd_pull_spring"), ["spring.preload=1"])
    with pytest.raises(ParameterError, match="unknown key motor"):
        params_from_dict({"motor": {}})


def test_wrong_types_and_malformed_yaml(tmp_path):
    with pytest.raises(ParameterError, match=r"teeth\.count = 3\.5 must be an integer"):
        load_params(config("hdd_pull_spring"), ["teeth.count=3.5"])
    with pytest.raises(ParameterError, match=r"drive\.frequency_Hz = 'fast' must be a number"):
        load_params(config("hdd_pull_spring"), ["drive.frequency_Hz=fast"])
    with pytest.raises(ParameterError, match=r"drive\.frequency_Hz = nan is outside"):
        load_params(config("hdd_pull_spring"), ["drive.frequency_Hz=.nan"])
    bad = tmp_path / "bad.yaml"
    bad.write_text("stator: [1, 2\n")
    with pytest.raises(ParameterError, match="malformed YAML"):
        load_params(bad)
    with pytest.raises(ParameterError, match="must look like section.key=value"):
        load_params(config("hdd_pull_spring"), ["spring.preload_N"])


def test_cross_field_checks():
    with pytest.raises(ParameterError, match="teeth.inner_radius_m"):
        load_params(config("hdd_pull_spring"), ["teeth.outer_radius_m=0.01"])
    with pytest.raises(ParameterError, match="height_errors_m has 2 entries"):
        load_params(config("hdd_pull_spring"), ["teeth.height_errors_m=[1e-9, 2e-9]"])


@pytest.mark.parametrize("section", list(_SECTION_TYPES))
def test_every_parameter_says_what_it_means_its_unit_and_its_source(section):
    for f in dataclasses.fields(_SECTION_TYPES[section]):
        spec, key = spec_of(f), f"{section}.{f.name}"
        assert spec.description.strip(), f"{key}: no description"
        assert spec.source.strip(), f"{key}: no source"
        default = default_of(f)
        if isinstance(default, (int, float, list)) and not isinstance(default, bool):
            assert spec.unit_of(f.name), f"{key}: a number without a unit (unit='1' if dimensionless)"


def test_uncertain_parameters_have_a_plausible_range_around_their_default_inside_the_allowed_one():
    uncertain = uncertain_parameters()
    # the unmeasured ones issue 17 names; none of them has a thesis or datasheet value
    assert {"contact.stiffness_N_m3", "contact.damping_Pa_s_m", "spring.damping_ratio", "rotor.com_height_m",
            "stator.quality_factor"} <= set(uncertain)
    sources = parameter_sources()
    defaults = params_to_dict(ModelParams())
    for key, plausible in uncertain.items():
        section, name = key.split(".")
        spec = spec_of(next(f for f in dataclasses.fields(_SECTION_TYPES[section]) if f.name == name))
        assert plausible.lo <= defaults[section][name] <= plausible.hi, key
        assert (spec.lo is None or spec.lo <= plausible.lo) and (spec.hi is None or plausible.hi <= spec.hi), key
        assert plausible.why.strip() and "Table" not in sources[key], key
    assert uncertain["contact.stiffness_N_m3"].log_uniform and not uncertain["rotor.com_height_m"].log_uniform
    assert uncertain["contact.damping_Pa_s_m"].from_unit(0.5) == pytest.approx(math.sqrt(5e4 * 2e6))


def test_a_plausible_range_must_be_a_range_inside_the_allowed_one():
    with pytest.raises(ValueError, match="lo < hi"):
        Plausible(2.0, 1.0, "why")
    with pytest.raises(ValueError, match="reason"):
        Plausible(1.0, 2.0, "")
    with pytest.raises(ValueError, match="leaves the allowed range"):
        param(1.0, 0.0, 10.0, source="assumed", plausible=Plausible(0.5, 20.0, "why"))


def test_the_default_config_is_the_defaults_as_the_code_writes_them():
    text = config("hdd_pull_spring").read_text()
    assert text == default_config_yaml(), (
        "config/hdd_pull_spring.yaml is out of date: python -c 'from trum_ros.model.params import "
        "default_config_yaml; print(default_config_yaml(), end=\"\")' > config/hdd_pull_spring.yaml")
    assert load_params(config("hdd_pull_spring")) == ModelParams(name="hdd_pull_spring")


@pytest.mark.parametrize("name", [n for n in CONFIGS if n != "hdd_pull_spring"])
def test_other_configs_list_only_the_keys_that_differ_from_the_defaults(name):
    data = yaml.safe_load(config(name).read_text())
    defaults = params_to_dict(ModelParams())
    loaded = params_to_dict(load_params(config(name)))
    for section, values in data.items():
        if section == "name":
            continue
        for key in values:
            assert loaded[section][key] != defaults[section][key], f"{name}: {section}.{key} is the default"
