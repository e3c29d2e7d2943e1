"""Scenario files: the catalogue loads; bad values are rejected naming file, key and reason."""

import json
import math

import pytest

from scenarios import ScenarioError, catalogue, load_catalogue, load_scenario

BASE = 'name = "t"\n'


@pytest.mark.parametrize("name", catalogue())
def test_catalogue_scenarios_load(name):
    s = load_catalogue(name)
    assert s.name == name


def test_catalogue_has_every_band_and_the_special_cases():
    names = set(catalogue())
    for band in ("none", "low", "medium", "high", "maximum"):
        assert f"band_{band}" in names
    assert {"calm", "blocked_valve", "moved_panel", "far_manipulation"} <= names


@pytest.mark.parametrize(
    ("text", "key", "reason"),
    [
        ("[world]\ntimestep = 0.002\n", "world", "unknown key(s) 'timestep'"),
        ("[wrld]\n", "", "unknown section or key(s) 'wrld'"),
        ("[current.jet]\npower = 10\n", "current.jet", "unknown key(s) 'power'"),
        ('[world]\ntimestep_s = "fast"\n', "world.timestep_s", "must be a number"),
        ("[sensing.dvl]\nrate_hz = true\n", "sensing.dvl.rate_hz", "must be a number"),
        ("[plant.noise]\nposition_m = 0.1\n", "plant.noise", "moved to [sensing]"),
        ('[sensing]\nmode = "oracle"\n', "sensing.mode", "must be one of"),
        (
            '[sensing]\nthrust_aided_navigation = "yes"\n',
            "sensing.thrust_aided_navigation",
            "must be true or false",
        ),
        ("[plant.mismatch]\ndamping = 2.0\n", "plant.mismatch.damping", "must be ≤ 0.9"),
        ("[plant]\ndamping_axis_scale = [1.0, 1.0]\n", "damping_axis_scale", "expected 6"),
        ("[world]\nhydro_update_steps = 2.5\n", "world.hydro_update_steps", "must be an integer"),
        ("[current.jet]\npower_percent = 120.0\n", "current.jet.power_percent", "must be ≤ 100"),
        ("[task]\npush_force_n = -1.0\n", "task.push_force_n", "must be ≥ 1.0"),
        ("[task]\npush_force_n = nan\n", "task.push_force_n", "must be finite"),
        ("[current]\nuniform_m_s = [0.0, inf, 0.0]\n", "current.uniform_m_s[1]", "must be finite"),
        ("[current]\nuniform_m_s = [0.0, 0.1]\n", "current.uniform_m_s", "must have 3 elements"),
        ('[panel]\nwall = "roof"\n', "panel.wall", "must be one of"),
        (
            "[panel]\ntarget_valve = 2\n[[panel.valves]]\nposition_m = [0.0, 0.0]\n",
            "panel",
            "target_valve = 2",
        ),
        (
            "[panel]\ntarget_valve = 0\n[[panel.valves]]\nposition_m = [0.38, 0.0]\n",
            "panel.valves[0]",
            "must fit on the",
        ),
        ('[current]\npower_band = "huge"\n', "current.power_band", "must be one of"),
        ("[world]\ncontrol_period_s = 0.13\n", "world", "whole multiple"),
        (
            "[start]\njoint_angles_deg = [0.0, 1.0]\njoint_half_range_deg = [1.0, 1.0]\n",
            "start.joint_angles_deg",
            "expected 4 angles",
        ),
        ("[controller]\nname = 5\n", "controller.name", "must be a string"),
        ('[dmp]\ngroups = "9.9"\ndemonstrations = "d"\n', "dmp.groups", "thesis table"),
        (
            "[current]\nschedule = [[0.0, 0.1, 0.0, 0.0], [0.0, 0.2, 0.0, 0.0]]\n",
            "current.schedule[1]",
            "strictly increasing",
        ),
        ("world = 3\n", "world", "must be a table"),
    ],
)
def test_bad_values_name_the_file_the_key_and_the_reason(tmp_path, text, key, reason):
    path = tmp_path / "bad.toml"
    path.write_text(BASE + text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert message.startswith(f"{path}: "), message
    assert key in message and reason in message, message


def test_not_toml_and_missing_file(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[world\n")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(path)
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(tmp_path / "missing.toml")


def test_unknown_controller_lists_the_registered_ones(tmp_path):
    from scenarios import run_episode

    path = tmp_path / "c.toml"
    path.write_text('[controller]\nname = "nope"\n')
    with pytest.raises(ScenarioError, match=r"unknown controller 'nope'.*reference"):
        run_episode(path)


def test_bad_controller_params_are_rejected_before_the_episode(tmp_path):
    from scenarios import run_episode

    path = tmp_path / "p.toml"
    path.write_text('[controller]\nname = "reference"\nparams = { kp_gain = 1.0 }\n')
    with pytest.raises(
        ScenarioError,
        match=r"controller 'reference': reference: unknown key 'kp_gain'; valid keys: .*kp_pos",
    ):
        run_episode(path)


def test_scenario_round_trips_to_plain_data():
    s = load_catalogue("moved_panel")
    data = s.to_dict()
    assert data["panel"]["wall"] == "north"
    assert math.isclose(data["panel"]["valves"][2]["handle_angle_deg"], 30.0)


@pytest.mark.parametrize("name", ["../escape_x", "a/b", "x" * 300, "a\x00b", ".hidden", ""])
def test_a_scenario_name_is_never_a_path(name, tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(f"name = {json.dumps(name)}\n")
    with pytest.raises(ScenarioError, match=rf"{path}: name = .*a name is 1-100 letters"):
        load_scenario(path)
