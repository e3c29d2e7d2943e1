"""Station-hold labels of a sweep: the demonstrated station, labels by jet power, no station."""

import dataclasses
import math

import numpy as np
import pytest

import dmp
from robot_model.pinocchio_model import UvmsModel
from scenarios.errors import ScenarioError
from scenarios.experiments.compare import (
    CompareSettings,
    approach_references,
    default_demonstrations,
    default_scenario,
    station_holds,
)
from scenarios.experiments.holding import SweepHolds, demonstrated_station, mean_flow_at
from scenarios.world import target_frame


@pytest.fixture(scope="module")
def shipped():
    folder = default_demonstrations()
    if folder is None:
        pytest.skip("no shipped close set in this installation")
    return default_scenario(), dmp.load_demonstrations(folder)


@pytest.fixture(scope="module")
def holds(shipped):
    return SweepHolds.of(*shipped)


def test_the_station_faces_the_valve_and_pushes_along_the_panel_normal(shipped, holds):
    scenario, _ = shipped
    (close,) = holds.stations  # the shipped close set: one strategy
    station, target = close.station, target_frame(scenario.world, scenario.panel)
    facing_yaw = math.atan2(-target.rotation[1, 2], -target.rotation[0, 2])  # body x = −panel z
    assert abs(math.remainder(station.yaw_rad - facing_yaw, 2 * math.pi)) < math.radians(10)
    assert 0.3 < np.linalg.norm(station.position_m - target.origin) < 2.0
    assert station.tool_force_world_n == pytest.approx(
        scenario.task.push_force_n * target.rotation[:, 2]
    )


def test_labels_follow_the_jet_power(holds):
    labels = [holds.label("band", int(p), float(p)) for p in range(0, 101, 5)]
    first_other = labels.index("other")
    assert set(labels[:first_other]) == {"station"}
    assert set(labels[first_other:]) == {"other"}  # facing the jet holds the strongest one
    # the side-on limit is near the calibration's: 70 % power is 1.1 × the sway limit
    assert 55 <= 5 * first_other <= 70
    position = holds.stations[0].station.position_m
    assert holds.speeds[("band", 100)] == pytest.approx(
        [np.linalg.norm(mean_flow_at(holds.scenario, 100.0, position))]
    )
    record = holds.record()
    assert [e["hold"] for e in record["episodes"]] == [
        holds.labels[k] for k in sorted(holds.labels)
    ]


def test_demonstrations_without_the_vehicle_dofs_are_refused(shipped):
    scenario, demos = shipped
    keep = [demos[0].dofs.index(name) for name in ("ee_x", "ee_y", "ee_z")]
    arm_only = [
        dataclasses.replace(
            demos[0],
            dofs=("ee_x", "ee_y", "ee_z"),
            positions=demos[0].positions[:, keep],
            angle_dofs=(),
        )
    ]
    with pytest.raises(ScenarioError, match="auv_x"):
        demonstrated_station(scenario, arm_only, UvmsModel())
    with pytest.raises(ScenarioError, match="no demonstrations"):
        demonstrated_station(scenario, [], UvmsModel())


def test_a_sweep_without_a_station_records_why(shipped):
    scenario, _ = shipped
    scripted = dataclasses.replace(scenario, dmp=None)
    settings = CompareSettings(
        scripted, approach_references(scripted, ("hqp",)), controllers=("hqp",), episodes=1
    )
    summary = {"key": "hqp_0-20_seed0", "seed": 0, "labels": {"band": "0-20"}, "metrics": {}}
    labels, record = station_holds(settings, [summary])
    assert labels is None and "no demonstrations" in record["error"]
    current = dataclasses.replace(scenario.current, schedule=((0.0, 0.1, 0.0, 0.0),))
    tidal = dataclasses.replace(scenario, current=current)
    settings = CompareSettings(
        tidal, approach_references(tidal, ("hqp",)), controllers=("hqp",), episodes=1
    )
    labels, record = station_holds(settings, [summary])
    assert labels is None and "scheduled uniform current" in record["error"]
