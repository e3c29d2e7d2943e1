"""Which episodes of a sweep no heading could hold: the station-keeping check per episode.

A failure in a strong jet is the controller's only if the thrusters could have held the vehicle
at all. For each episode the check of :mod:`uvms_opt.feasibility.station_hold` asks it at the
**demonstrated station**: the end of the average demonstration (its vehicle x, y, z, yaw in the
target frame, level; the arm at the geometric IK (thesis 4.22–4.29) of its tool pose), the tool
pushing with the task's ``push_force_n`` (the panel's reaction along the panel's outward
normal), in the episode's mean jet at the station (its drawn power, the jet calibration of
:mod:`scenarios.currents` on the nominal robot, no turbulence). Every
:data:`~uvms_opt.feasibility.station_hold.HEADING_STEP_DEG` of heading is tried; the episode's
label is

* ``"station"`` — held at the demonstrated heading;
* ``"other"`` — held only at another heading (another strategy could hold it: thesis 5.8's 45°
  approach; the tool may not reach the valve from there);
* ``"none"`` — held at no heading: no controller can keep this station in this jet.

The labels depend on the scenario, the demonstrations and the drawn power only, so every
controller's episode of a seed and band shares one. The sweep's envelope (the strongest jet speed
held per heading) is kept with them for the report.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from robot_model.ik import GeometricIk
from robot_model.pinocchio_model import UvmsModel, arm_base_placement
from robot_model.task_frames import ee_pose_from_dofs, vehicle_pose_from_dofs
from scenarios.currents import CurrentField
from scenarios.errors import ScenarioError
from scenarios.references import average_end
from scenarios.scenario import Scenario
from scenarios.world import panel_transform, target_frame
from uvms_opt.feasibility.checks import arm_ik
from uvms_opt.feasibility.station_hold import (
    HEADING_STEP_DEG,
    HoldEnvelope,
    Station,
    StationHold,
    hold_envelope,
)

LABELS = ("station", "other", "none")


def demonstrated_station(scenario: Scenario, demonstrations: Sequence, uvms: UvmsModel) -> Station:
    """The station at the end of the average demonstration (module docstring).

    Raises:
        ScenarioError: No demonstrations, a DOF the station needs missing from them, or a tool
            pose the arm cannot reach from the vehicle pose.
    """
    if not demonstrations:
        raise ScenarioError("station hold: no demonstrations to take the station from")
    dofs = set(demonstrations[0].dofs)
    for demo in demonstrations[1:]:
        dofs &= set(demo.dofs)
    needed = ("auv_x", "auv_y", "auv_z", "auv_yaw", "ee_x", "ee_y", "ee_z", "ee_roll")
    missing = [name for name in needed if name not in dofs]
    if missing:
        raise ScenarioError(f"station hold: the demonstrations lack {', '.join(missing)}")
    end = np.nan_to_num(average_end(demonstrations, sorted(dofs)), nan=0.0)
    target = target_frame(scenario.world, scenario.panel)
    vehicle = vehicle_pose_from_dofs(end[0:4], target)
    base = arm_base_placement(uvms.description).homogeneous
    ik = arm_ik(GeometricIk(uvms.description), base, vehicle, ee_pose_from_dofs(end[4:10], target))
    if not ik.success:
        raise ScenarioError(
            f"station hold: the arm cannot reach the demonstrated tool pose ({ik.reason})"
        )
    return Station.pushing(
        vehicle, ik.joint_angles_rad, target.rotation, scenario.task.push_force_n
    )


def mean_flow_at(scenario: Scenario, power_percent: float, point_world_m: np.ndarray) -> np.ndarray:
    """The mean water velocity at a point with the jet at ``power_percent`` (world, m/s).

    Raises:
        ScenarioError: The uniform current follows a schedule (it has no single mean).
    """
    if scenario.current.schedule:
        raise ScenarioError(
            "station hold: a scheduled uniform current has no single mean flow to hold in"
        )
    jet = dataclasses.replace(scenario.current.jet, power_percent=float(power_percent))
    config = dataclasses.replace(scenario.current, jet=jet, power_band="")
    field = CurrentField(
        config,
        panel_transform(scenario.world, scenario.panel),
        scenario.robot.description(),
        scenario.world.timestep_s * scenario.world.hydro_update_steps,
        0.0,
        np.random.default_rng(0),
    )
    uniform = np.asarray(scenario.current.uniform_m_s, dtype=float)
    return uniform + field.jet_velocity(np.asarray(point_world_m, dtype=float))


@dataclasses.dataclass(frozen=True)
class StrategyStation:
    """One strategy's demonstrated station, its hold check and its envelope along the jet."""

    strategy: str
    station: Station
    hold: StationHold
    envelope: HoldEnvelope

    def record(self) -> dict[str, Any]:
        """Plain data of the station and its envelope."""
        st = self.station
        return {
            "strategy": self.strategy,
            "position_m": st.position_m.tolist(),
            "yaw_deg": math.degrees(st.yaw_rad),
            "joint_angles_deg": np.degrees(st.joint_angles_rad).tolist(),
            "tool_force_world_n": st.tool_force_world_n.tolist(),
            "envelope": self.envelope.to_dict(),
        }


@dataclasses.dataclass
class SweepHolds:
    """The station-hold labels of a sweep's episodes (module docstring).

    With demonstrations of several strategies (a p-DMP's sets) each strategy has its own
    station: an episode is held at a station when any strategy's station holds at its own
    heading, and at no heading when none holds at any heading.

    Attributes:
        stations: One per strategy of the demonstrations, in order of first appearance.
        scenario: The sweep's scenario (its jet, panel and task).
        labels: Label per (band label, seed), filled by :meth:`label`.
        speeds: The mean flow speed at each station per (band label, seed) [m/s].
    """

    stations: tuple[StrategyStation, ...]
    scenario: Scenario
    labels: dict[tuple[str, int], str] = dataclasses.field(default_factory=dict)
    speeds: dict[tuple[str, int], list[float]] = dataclasses.field(default_factory=dict)

    @classmethod
    def of(cls, scenario: Scenario, demonstrations: Sequence) -> SweepHolds:
        """Each strategy's station in ``scenario`` and its envelope along the jet there.

        Raises:
            ScenarioError: As :func:`demonstrated_station`.
        """
        uvms = UvmsModel(scenario.robot.description())
        groups: dict[str, list] = {}
        for demo in demonstrations:
            groups.setdefault(demo.strategy, []).append(demo)
        if not groups:
            raise ScenarioError("station hold: no demonstrations to take the station from")
        stations = []
        for strategy, demos in groups.items():
            station = demonstrated_station(scenario, demos, uvms)
            hold = StationHold(uvms, station)
            flow = mean_flow_at(scenario, 100.0, station.position_m)
            direction = flow if np.linalg.norm(flow) > 0 else np.array([1.0, 0.0, 0.0])
            envelope = hold_envelope(hold, direction)
            stations.append(StrategyStation(strategy, station, hold, envelope))
        return cls(tuple(stations), scenario)

    def label(self, band: str, seed: int, power_percent: float) -> str:
        """The label of an episode (its band and seed) at its drawn jet power [%]."""
        key = (band, seed)
        if key not in self.labels:
            flows = [
                mean_flow_at(self.scenario, power_percent, s.station.position_m)
                for s in self.stations
            ]
            offsets = np.radians(np.arange(-180.0, 180.0, HEADING_STEP_DEG))
            checks = list(zip(self.stations, flows, strict=True))
            if any(s.hold.hold(flow, 0.0).held for s, flow in checks):
                label = "station"
            elif any(s.hold.hold(flow, float(o)).held for s, flow in checks for o in offsets):
                label = "other"
            else:
                label = "none"
            self.labels[key] = label
            self.speeds[key] = [float(np.linalg.norm(flow)) for flow in flows]
        return self.labels[key]

    def record(self) -> dict[str, Any]:
        """What ``results.json`` keeps: the stations, their envelopes and each episode's label."""
        return {
            "stations": [s.record() for s in self.stations],
            "episodes": [
                {"band": band, "seed": seed, "flow_m_s": self.speeds[(band, seed)], "hold": label}
                for (band, seed), label in sorted(self.labels.items())
            ],
        }
