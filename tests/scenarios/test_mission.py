"""The long-term mission (thesis 5.7): files, the world's bookkeeping, the loop and its log."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import types

import pytest

import scenarios.runner
from robot_model.errors import UvmsError
from scenarios.cli import main
from scenarios.errors import ScenarioError
from scenarios.logs import EpisodeLog
from scenarios.mission.config import (
    DrawsConfig,
    check_against,
    default_mission_path,
    draw_configurations,
    load_base_scenario,
    load_mission,
)
from scenarios.mission.execute import (
    MissionWorld,
    inspection_places,
    random_placement,
    run_mission,
)
from scenarios.mission.report import summary_table, write_mission

TINY = """
[mission]
name = "tiny"
scenario = "{scenario}"
seed = 3
inspection_points = [[5.5, -1.5, -2.5, 0.0], [0.0, 1.5, -2.5, 90.0]]

[mission.retry]
max_blocked_reports = 1

[[mission.configurations]]
target = ["closed", "open", "closed", "closed"]
panel = "place"
wall = "east"
offset_m = 1.0
depth_m = 2.5

[[mission.configurations]]
target = ["closed", "open", "open", "closed"]
blocked = [2]
"""


def _write(tmp_path, text, name="m.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.fixture
def tiny(tmp_path):
    scenario = default_mission_path().with_name("mission_panel.toml")
    return load_mission(_write(tmp_path, TINY.format(scenario=scenario.as_posix())))


# ----- files ---------------------------------------------------------------------------------


def test_the_shipped_mission_loads_and_fits_its_scenario():
    config = load_mission(default_mission_path())
    scenario = load_base_scenario(config)
    check_against(config, scenario)
    drawn = draw_configurations(config, len(scenario.panel.valves))
    assert len(drawn) == 9
    assert all(len(c.target) == len(scenario.panel.valves) == 4 for c in drawn)
    assert all(a.target != b.target for a, b in itertools.pairwise(drawn))


def test_drawn_configurations_follow_the_seed_and_leave_the_listed_ones(tiny):
    config = dataclasses.replace(
        tiny,
        draws=DrawsConfig(configurations=6, blocked_probability=0.5, current_bands=("", "low")),
    )
    drawn = draw_configurations(config, 4)
    assert drawn[:2] == tiny.configurations and len(drawn) == 8
    assert drawn == draw_configurations(config, 4)
    assert drawn != draw_configurations(dataclasses.replace(config, seed=4), 4)
    assert {c.current_band for c in drawn[2:]} == {"", "low"}
    assert any(c.blocked for c in drawn[2:]) and all(c.panel == "random" for c in drawn[2:])


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("atempts = 3\n", "mission: unknown key(s) 'atempts'"),
        ("[mission.navigation]\nsped_m_s = 1.0\n", "mission.navigation: unknown key(s) 'sped_m_s'"),
        ("[mission.navigation]\nspeed_m_s = -1.0\n", "mission.navigation.speed_m_s = -1.0"),
        ("seed = 'one'\n", "mission.seed = 'one': must be an integer"),
        (
            '[mission.draws]\ncurrent_bands = ["lo"]\n',
            "mission.draws.current_bands[0] = 'lo': must be one of",
        ),
        (
            "[mission.draws]\nocclusion_start_s = [50.0, 10.0]\n",
            "mission.draws.occlusion_start_s = [50.0, 10.0]: the range must be",
        ),
    ],
)
def test_bad_keys_name_the_file_and_the_key(tmp_path, body, message):
    text = '[mission]\n[[mission.configurations]]\ntarget = ["open"]\n'
    if body.startswith("[mission."):
        text += body
    else:
        text = text.replace("[mission]\n", "[mission]\n" + body)
    path = _write(tmp_path, text)
    with pytest.raises(ScenarioError) as err:
        load_mission(path)
    assert str(err.value).startswith(str(path)) and message in str(err.value)


def test_bad_configuration_values_name_the_entry(tmp_path):
    path = _write(tmp_path, '[mission]\n[[mission.configurations]]\ntarget = ["open", "ajar"]\n')
    with pytest.raises(ScenarioError, match=r"mission.configurations\[0\].target\[1\] = 'ajar'"):
        load_mission(path)
    path = _write(tmp_path, '[mission]\n[[mission.configurations]]\ntarget = ["open"]\n')
    config = load_mission(path)
    with pytest.raises(ScenarioError, match=r"configurations\[0\].target = \['open'\]: needs 4"):
        check_against(config, load_base_scenario(config))
    path = _write(tmp_path, "[mission]\nname = 'x'\n")
    with pytest.raises(ScenarioError, match="at least one"):
        load_mission(path)


def test_cli_bad_mission_file_is_one_line_exit_2(tmp_path, capsys):
    path = _write(tmp_path, '[mission]\nspeed = 1\n[[mission.configurations]]\ntarget = ["open"]\n')
    code = main(["mission", "--config", str(path), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert str(path) in err[0] and "unknown key(s) 'speed'" in err[0]
    assert not (tmp_path / "o").exists()


# ----- the world's bookkeeping ---------------------------------------------------------------


def test_inspection_points_are_2_to_3_m_from_the_walls(tiny):
    scenario = load_base_scenario(tiny)
    config = dataclasses.replace(tiny, inspection_points=())
    places = inspection_places(config, scenario)
    half_x, half_y = (s / 2 for s in scenario.world.tank_size_m[:2])
    for x, y, _, _ in places.values():
        nearest = min(half_x - abs(x), half_y - abs(y))
        assert 2.0 <= nearest <= 3.0
    assert {name.rstrip("0123456789") for name in places} == {"east", "west", "north", "south"}


def test_random_placements_fit_the_tank(tiny):
    import numpy as np

    scenario = load_base_scenario(tiny)
    rng = np.random.default_rng(0)
    for _ in range(50):
        wall, offset, depth = random_placement(tiny, scenario, rng)
        world = MissionWorld(scenario, ["closed"] * 4)
        world.placement = (wall, offset, depth)
        world.transform_panel_to_world()  # raises if the panel does not fit


def test_episode_scenarios_follow_the_valves_states(tiny):
    world = MissionWorld(load_base_scenario(tiny), ["closed", "open", "closed", "closed"])
    world.blocked = {3}
    s, seized = world.episode_scenario("x", 1, "closed", "low")
    v = s.panel.valves
    assert s.panel.target_valve == 1 and not seized
    assert v[1].handle_angle_deg == pytest.approx(45.0) and v[1].turn_direction == -1
    assert v[0].handle_angle_deg == pytest.approx(-45.0) and v[0].turn_direction == 1
    assert v[3].blocked and s.current.power_band == "low"
    _, seized = world.episode_scenario("x", 0, "closed", "")  # already closed: into its stop
    assert seized
    world.after_episode(1, False, 88.0)
    world.after_episode(0, False, 30.0)
    assert world.states == ["closed", "closed", "closed", "closed"]


# ----- the loop and its log ------------------------------------------------------------------


def _check_log(log):
    totals = log["totals"]
    assert totals["configurations"] == len(log["configurations"])
    assert totals["actions"] == sum(len(r["actions"]) for r in log["configurations"])
    attempts = 0
    clock = 0.0
    for r in log["configurations"]:
        turns = [a for a in r["actions"] if a["name"] == "turn"]
        assert r["attempts"] == len(turns) == sum(r["counts"].values())
        for k in "SBF":
            assert r["counts"][k] == sum(a["outcome"] == k for a in turns)
        for a in r["actions"]:
            assert a["start_s"] == pytest.approx(clock, abs=1e-2)
            assert a["reason"] and "\n" not in a["reason"]
            clock += a["duration_s"]
        for a in turns:
            assert a["outcome"] in ("S", "B", "F") and a["reason"]
        assert r["reached"] == (r["final_states"] == r["target"])
        assert r["reason"] == "reached" if r["reached"] else r["reason"]
        attempts += len(turns)
    assert totals["attempts"] == attempts
    assert sum(totals[k] for k in "SBF") == attempts
    assert totals["mission_time_s"] == pytest.approx(clock)
    assert totals["reached"] == sum(r["reached"] for r in log["configurations"])


def _fake_result(scenario, seed, outcome, angle):
    """What run_episode returns for a scripted outcome and valve angle [deg]."""
    metrics = {
        "sim_time_s": 80.0,
        "wall_time_s": 0.0,
        "jet_power_percent": 0.0,
        "valve_angle_deg": angle,
        "final_valve_angle_deg": angle,
    }
    reason = {"S": "turned", "B": "blocked", "F": "not turned"}[outcome]
    summary = {"scenario": scenario.name, "seed": seed, "controller": "fake", "outcome": outcome}
    summary.update(reason=reason, metrics=metrics)
    log = EpisodeLog(2, ["joint"], ["thruster"])  # what a mission with a store saves
    return types.SimpleNamespace(summary=lambda: dict(summary), log=log)


def _fake_episodes(monkeypatch, outcomes):
    """Replace the closed-loop episode by scripted outcomes (outcome, valve angle [deg])."""
    calls = []

    def fake(scenario, controller=None, seed=0, **_):
        if not outcomes:
            raise AssertionError("more attempts than scripted")
        outcome, angle = outcomes.pop(0)
        calls.append((scenario.panel.target_valve, scenario.panel.valves))
        if outcome == "raise":
            raise UvmsError("episode refused")
        return _fake_result(scenario, seed, outcome, angle)

    monkeypatch.setattr(scenarios.runner, "run_episode", fake)
    return calls


def test_failed_attempts_are_recorded_and_the_mission_replans(tiny, monkeypatch, tmp_path):
    # configuration 1: a crash before the episode, an F, then an S; configuration 2: valve 2
    # seized → one B (max_blocked_reports = 1), given up, the mission still ends normally
    calls = _fake_episodes(monkeypatch, [("raise", 0.0), ("F", 20.0), ("S", 90.0), ("B", 0.0)])
    log = run_mission(tiny)
    _check_log(log)
    first, second = log["configurations"]
    assert [a["outcome"] for a in first["actions"] if a["name"] == "turn"] == ["F", "F", "S"]
    assert (
        "episode could not run: error: UvmsError: episode refused"
        in first["actions"][[a["name"] for a in first["actions"]].index("turn")]["reason"]
    )
    assert first["reached"] and first["reason"] == "reached"
    looks = [(a["action"], a["found"]) for a in first["actions"] if a["name"] == "inspect"]
    assert looks == [("inspect(i1)", False), ("inspect(i0)", True)]  # the nearer point first
    assert not second["reached"] and second["counts"] == {"S": 0, "B": 1, "F": 0}
    assert second["given_up"] == {"2": "reported blocked 1 times"}
    assert "given up: valve 2" in second["reason"]
    assert len(calls) == 4 and calls[-1][1][2].blocked
    files = write_mission(log, tmp_path / "out")
    assert [f.name for f in files] == ["mission.json", "summary.txt", "timeline.png"]
    assert files[2].stat().st_size > 10_000
    assert json.loads(files[0].read_text())["totals"]["attempts"] == 4
    table = summary_table(log)
    assert "1/2 configurations reached" in table and "S 1, B 1, F 2" in table


def test_moved_panel_is_searched_for_again(tiny, monkeypatch):
    _fake_episodes(monkeypatch, [("S", 90.0), ("S", 90.0)])
    confs = list(tiny.configurations)
    confs[1] = dataclasses.replace(confs[1], blocked=(), panel="place", wall="north", offset_m=0.5)
    config = dataclasses.replace(tiny, configurations=tuple(confs))
    log = run_mission(config)
    _check_log(log)
    second = log["configurations"][1]
    assert second["panel_moved"] and second["reached"]
    names = [a["name"] for a in second["actions"]]
    assert names[0] == "check_state" and second["actions"][0]["readings"] is None
    assert "inspect" in names
    turn = next(a for a in second["actions"] if a["name"] == "turn")
    assert turn["panel_pose_unknown"]


def test_a_tiny_mission_with_real_episodes(tiny):
    config = dataclasses.replace(tiny, configurations=tiny.configurations[:1])
    log = run_mission(config)
    _check_log(log)
    (record,) = log["configurations"]
    turns = [a for a in record["actions"] if a["name"] == "turn"]
    assert turns and all(a["episode_sim_time_s"] > 0 for a in turns if "seed" in a)
    assert record["reached"] or record["reason"] != "reached"
    assert log["totals"]["episode_sim_time_s"] > 0
    assert math.isfinite(log["totals"]["wall_time_s"])


def test_cli_mission_writes_the_log_and_the_summary(tiny, monkeypatch, tmp_path, capsys):
    _fake_episodes(monkeypatch, [("S", 90.0), ("B", 0.0)])
    out = tmp_path / "out"
    code = main(["mission", "--config", tiny.source, "--seed", "4", "--out", str(out)])
    stdout = capsys.readouterr().out
    assert code == 0
    log = json.loads((out / "mission.json").read_text())
    _check_log(log)
    assert log["seed"] == 4 and log["totals"]["attempts"] == 2
    assert (out / "summary.txt").read_text() in stdout
    assert "totals: 1/2 configurations reached" in stdout


def test_occluded_attempts_get_the_drawn_plate(tiny, monkeypatch):
    seen = []

    def fake(scenario, controller=None, seed=0, **_):
        seen.append(scenario.occlusion.intervals_s)
        return _fake_result(scenario, seed, "S", 90.0)

    monkeypatch.setattr(scenarios.runner, "run_episode", fake)
    draws = DrawsConfig(occlusion_probability=1.0, occlusion_start_s=(10.0, 20.0))
    config = dataclasses.replace(tiny, configurations=tiny.configurations[:1], draws=draws)
    log = run_mission(config)
    turns = [a for a in log["configurations"][0]["actions"] if a["name"] == "turn"]
    assert turns and len(seen) == len(turns)
    for a, intervals in zip(turns, seen, strict=True):
        ((t0, t1),) = intervals
        assert 10.0 <= t0 <= 20.0 and 5.0 <= t1 - t0 <= 20.0
        assert a["occluded_s"] == [t0, t1]
    assert log["totals"]["occluded_attempts"] == len(turns)
    assert "occluded" in summary_table(log)


def test_an_interrupted_mission_resumes_where_it_stopped(tiny, monkeypatch, tmp_path):
    """Ctrl-C in the second attempt; the same command again takes the first from the folder
    and ends as an uninterrupted mission does."""
    from scenarios.experiments.sweep import EpisodeStore

    outcomes = {"n": 0}

    def fake(scenario, controller=None, seed=0, **_):
        outcomes["n"] += 1
        if outcomes["n"] == 2:
            raise KeyboardInterrupt
        return _fake_result(scenario, seed, "S" if scenario.panel.target_valve == 1 else "B", 90.0)

    monkeypatch.setattr(scenarios.runner, "run_episode", fake)
    store = EpisodeStore(tmp_path / "out")
    with pytest.raises(KeyboardInterrupt):
        run_mission(tiny, store=store)
    assert store.count() == 1
    log = run_mission(tiny, store=store)
    assert log["totals"]["resumed_attempts"] == 1
    whole = run_mission(tiny)
    assert whole["totals"]["resumed_attempts"] == 0
    strip = lambda lg: [  # noqa: E731
        [{k: v for k, v in a.items() if k != "wall_time_s"} for a in r["actions"]]
        for r in lg["configurations"]
    ]
    assert strip(log) == strip(whole)
    assert outcomes["n"] == 2 + (whole["totals"]["attempts"] - 1) + whole["totals"]["attempts"]


def test_a_two_configuration_mission_with_draws_and_real_episodes(tiny, tmp_path):
    """The reduced mission CI runs: two configurations, one drawn, occlusions, real episodes,
    saved attempts and the three outputs."""
    from scenarios.experiments.sweep import EpisodeStore

    draws = DrawsConfig(configurations=1, occlusion_probability=0.5, current_bands=("low",))
    config = dataclasses.replace(tiny, configurations=tiny.configurations[:1], draws=draws)
    store = EpisodeStore(tmp_path / "out")
    log = run_mission(config, store=store)
    _check_log(log)
    assert len(log["configurations"]) == 2 and log["configurations"][1]["current_band"] == "low"
    turns = [a for r in log["configurations"] for a in r["actions"] if a["name"] == "turn"]
    assert turns and store.count() == len(turns)
    assert all(store.log_path(a["episode"]).exists() for a in turns)
    files = write_mission(log, tmp_path / "out")
    assert [f.name for f in files] == ["mission.json", "summary.txt", "timeline.png"]
