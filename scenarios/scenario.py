"""Scenario files: one TOML file describes one episode (world, start, currents, task, controller).

Sections (every key optional unless noted; unknown keys, wrong types and out-of-range or
non-finite values are rejected with the file, the dotted key and the reason)::

    name = "calm"                      # defaults to the file's stem
    description = "..."

    [robot]       arm ("eca_5e_micro" or an example-robot-data arm, robot_model.arm_names),
                  thrusters ("girona500_5" | "girona500_8")
    [world]       tank_size_m, timestep_s, hydro_update_steps, control_period_s
    [panel]       wall, offset_m, depth_m, size_m, target_valve
    [[panel.valves]]  position_m, handle_angle_deg, resistance_nm, blocked, turn_direction,
                      travel_deg
    [start]       vehicle_dofs, vehicle_half_range, joint_angles_deg, joint_half_range_deg,
                  distribution
    [current]     uniform_m_s, schedule, power_band
    [current.jet] power_percent, direction_deg, nozzle_m, core_length_m, ramp_m, core_radius_m,
                  decay_length_m, margin, speed_at_full_power_m_s
    [current.turbulence]  absolute_std_m_s, jet_relative_std, correlation_time_s, gust_rate_hz,
                          gust_speed_m_s, gust_duration_s
    [plant]       linear_damping_scale, quadratic_damping_scale, added_mass_scale,
                  mass_offset_kg, volume_scale, damping_axis_scale, added_mass_axis_scale,
                  thruster_health, thruster_gain, thruster_lag_scale,
                  thruster_dead_band_fraction
    [plant.mismatch]  damping, added_mass, mass_kg, volume, thruster_gain, thruster_lag,
                      thruster_dead_band   (per-episode draw ranges; see scenarios.plant)
    [sensing]     mode ("truth" | "modelled" | "rendered"), and the sensors' tables
                  [sensing.ahrs], [sensing.dvl], [sensing.depth], [sensing.usbl],
                  [sensing.camera], [sensing.arm], [sensing.thrusters]
                  (see scenarios.sensors.config)
    [occlusion]   intervals_s ([[start, end], ...] from the episode start), distance_m, size_m
                  (a plate that hides the panel, scenarios.world.OcclusionConfig)
    [task]        see :class:`scenarios.task.TaskConfig`
    [approach]    duration_s, vehicle_goal, ee_goal   (the scripted approach, used without [dmp])
    [controller]  name, params = { ... }   (params are checked by the controller itself)
    [dmp]         kind ("grouped" | "parametric"), alpha, mode, and for "grouped":
                  demonstrations (path, relative to the file), groups ("5.1", "5.6", "5.7" or
                  [[dmp.groups]] tables of dofs, n_gaussians, kp_min, kp_max); for
                  "parametric": parameter_margin_n and [[dmp.strategies]] tables of
                  demonstrations and groups (as above, [[dmp.strategies.groups]])

Angles in files are degrees (``*_deg``); the start and goal vehicle DOFs are
(x, y, z [m], yaw [deg]) in the target frame and the tool goal (x, y, z [m], roll, pitch,
yaw [deg]). With another arm than the ECA ARM 5E Micro, ``start.joint_angles_deg`` defaults
to the posture that holds the tool where the ECA holds it at the default start
(:func:`robot_model.arm_posture.posture_like_eca`), with a 2° half range per joint.
``current.power_band`` (a thesis band name, Table 5.3) draws the jet power
uniformly in that band from the episode seed instead of using ``current.jet.power_percent``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from robot_model.arm_catalogue import ECA_ARM, arm_names
from robot_model.arm_posture import posture_like_eca
from robot_model.description import THRUSTER_LAYOUTS, UvmsDescription, robot_description
from robot_model.errors import UvmsError
from robot_model.external_arms import mounted_arm_joints
from scenarios._fields import check_fields, from_mapping, param, resolve_from, to_mapping
from scenarios.catalogue import catalogue, catalogue_path
from scenarios.currents import BANDS_PERCENT, CurrentConfig, JetConfig, TurbulenceConfig
from scenarios.errors import ScenarioError
from scenarios.plant import PlantConfig
from scenarios.sensors.config import SensingConfig
from scenarios.task import TaskConfig
from scenarios.world import OcclusionConfig, PanelConfig, WorldConfig

_BANDS = tuple(name for name, _, _ in BANDS_PERCENT)


@dataclasses.dataclass(frozen=True)
class RobotConfig:
    """Which robot: the arm on the GIRONA 500 and its thruster layout.

    Attributes:
        arm: The mounted arm (:func:`robot_model.arm_catalogue.arm_names`).
        thrusters: The thruster layout (:data:`robot_model.description.THRUSTER_LAYOUTS`).
    """

    arm: str = param(ECA_ARM, choices=arm_names())
    thrusters: str = param("girona500_5", choices=tuple(THRUSTER_LAYOUTS))

    def __post_init__(self) -> None:
        check_fields(self)

    def description(self) -> UvmsDescription:
        """The nominal robot description of this choice."""
        return robot_description(self.arm, self.thrusters)


EXTERNAL_ARM_HALF_RANGE_DEG = 2.0
"""Default start half range of each joint of an arm other than the ECA [deg]."""


@dataclasses.dataclass(frozen=True)
class StartConfig:
    """Distribution of the start pose (vehicle in the target frame, arm joints).

    Attributes:
        vehicle_dofs: Mean (x, y, z [m], yaw [deg]) of the vehicle in the target frame.
        vehicle_half_range: Half-width (uniform) or standard deviation (normal) of each.
        joint_angles_deg: Mean arm joint angles [deg].
        joint_half_range_deg: Their half-width or standard deviation [deg].
        distribution: ``uniform`` or ``normal`` (normal draws are clipped at 3 σ).
    """

    vehicle_dofs: tuple[float, float, float, float] = param(
        (0.0, -0.05, 2.3, 0.0), lo=-50.0, hi=50.0, length=4
    )
    vehicle_half_range: tuple[float, float, float, float] = param(
        (0.1, 0.05, 0.1, 3.0), lo=0.0, hi=20.0, length=4
    )
    joint_angles_deg: tuple[float, ...] = param((5.0, 25.0, 35.0, 0.0), lo=-360.0, hi=360.0)
    joint_half_range_deg: tuple[float, ...] = param((2.0, 2.0, 2.0, 5.0), lo=0.0, hi=90.0)
    distribution: str = param("uniform", choices=("uniform", "normal"))

    def __post_init__(self) -> None:
        check_fields(self)
        if len(self.joint_angles_deg) != len(self.joint_half_range_deg):
            raise ScenarioError(
                f"joint_half_range_deg = {list(self.joint_half_range_deg)}: needs one value per "
                f"joint in joint_angles_deg ({len(self.joint_angles_deg)})"
            )


@dataclasses.dataclass(frozen=True)
class ApproachConfig:
    """The scripted approach (used when the scenario has no ``[dmp]``).

    Attributes:
        duration_s: Duration of the minimum-jerk motion [s].
        vehicle_goal: Vehicle goal (x, y, z [m], yaw [deg]) in the target frame.
        ee_goal: Tool goal (x, y, z [m], roll, pitch, yaw [deg]) in the target frame.
    """

    duration_s: float = param(60.0, lo=1.0, hi=1800.0, unit="s")
    vehicle_goal: tuple[float, float, float, float] = param(
        (0.0, -0.02, 1.36, 0.0), lo=-50.0, hi=50.0, length=4
    )
    ee_goal: tuple[float, float, float, float, float, float] = param(
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), lo=-180.0, hi=180.0, length=6
    )

    def __post_init__(self) -> None:
        check_fields(self)

    def goal_dofs(self) -> tuple[float, ...]:
        """The ten goal DOFs [m, rad] in :data:`robot_model.task_frames.DOF_NAMES` order."""
        v, e = self.vehicle_goal, self.ee_goal
        return (
            v[0], v[1], v[2], math.radians(v[3]),
            e[0], e[1], e[2], math.radians(e[3]), math.radians(e[4]), math.radians(e[5]),
        )  # fmt: skip


@dataclasses.dataclass(frozen=True)
class ControllerConfig:
    """Which controller, by its registered name, with its parameters (checked by it)."""

    name: str = param("reference")
    params: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        check_fields(self)
        if not self.name:
            raise ScenarioError("name = '': a controller name is required")


@dataclasses.dataclass(frozen=True)
class DmpGroupConfig:
    """One DOF group of a grouped DMP (thesis 3.3.2)."""

    dofs: tuple[str, ...] = param(())
    n_gaussians: int = param(15, lo=1, hi=200)
    kp_min: float = param(0.5, lo=0.0, hi=100.0)
    kp_max: float = param(2.5, lo=0.0, hi=100.0)

    def __post_init__(self) -> None:
        check_fields(self)
        if not self.dofs:
            raise ScenarioError("dofs = []: a group needs at least one DOF")


_THESIS_TABLES = ("5.1", "5.6", "5.7")


def _check_groups(groups: str | tuple[DmpGroupConfig, ...]) -> None:
    if isinstance(groups, str) and groups not in _THESIS_TABLES:
        raise ScenarioError(
            f"groups = {groups!r}: must be a thesis table ('5.1', '5.6', '5.7') or a "
            "list of [[dmp.groups]] tables"
        )


@dataclasses.dataclass(frozen=True)
class DmpStrategyConfig:
    """One strategy of a p-DMP: its demonstration set and its DOF groups (thesis 5.8).

    Attributes:
        demonstrations: A folder (or file) of the strategy's demonstrations, relative to the
            scenario file; every demonstration carries its ``parameter`` (the current force
            [N] estimated at its start) and the strategy's label.
        groups: A thesis table (``"5.1"``, ``"5.6"``, ``"5.7"``) or explicit groups.
    """

    demonstrations: str = param("")
    groups: str | tuple[DmpGroupConfig, ...] = "5.1"

    def __post_init__(self) -> None:
        check_fields(self)
        if not self.demonstrations:
            raise ScenarioError("demonstrations = '': the path of a demonstration set is required")
        _check_groups(self.groups)


DMP_KINDS = ("grouped", "parametric")
"""``[dmp] kind``: one grouped DMP (3.3.2) or a p-DMP over strategies (3.16–3.19)."""


@dataclasses.dataclass(frozen=True)
class DmpConfig:
    """The learned approach: demonstrations and DMP parameters.

    Attributes:
        kind: ``grouped`` (one :class:`dmp.GroupedDMP` on ``demonstrations``) or ``parametric``
            (a :class:`dmp.ParametricDMP` over ``strategies``, mixed by the current force
            estimated before the attempt).
        demonstrations: A demonstration file or folder (``dmp`` CSV format), relative to the
            scenario file (``grouped`` only).
        groups: A thesis table (``"5.1"``, ``"5.6"``, ``"5.7"``) or explicit groups
            (``grouped`` only).
        strategies: The p-DMP's strategies, at least two (``parametric`` only).
        parameter_margin_n: How far beyond the convex hull of the strategies' parameters an
            estimate is used as it is [N]; farther ones are brought back to that distance
            (``parametric`` only; see :class:`scenarios.references.DmpReference`).
        alpha: Speed scaling of the canonical system.
        mode: ``closed_loop`` (thesis 3.9) or ``tracking`` (an open-loop rollout).
    """

    kind: str = param("grouped", choices=DMP_KINDS)
    demonstrations: str = param("")
    groups: str | tuple[DmpGroupConfig, ...] = "5.1"
    strategies: tuple[DmpStrategyConfig, ...] = ()
    parameter_margin_n: float = param(0.0, lo=0.0, hi=1000.0, unit="N")
    alpha: float = param(1.0, lo=0.05, hi=20.0)
    mode: str = param("closed_loop", choices=("closed_loop", "tracking"))

    def __post_init__(self) -> None:
        check_fields(self)
        _check_groups(self.groups)
        if self.kind == "grouped":
            if not self.demonstrations:
                raise ScenarioError(
                    "demonstrations = '': the path of a demonstration set is required"
                )
            if self.strategies:
                raise ScenarioError(
                    "strategies: only for kind = 'parametric' (this DMP is 'grouped'; give "
                    "demonstrations and groups instead)"
                )
            if self.parameter_margin_n:
                raise ScenarioError(
                    f"parameter_margin_n = {self.parameter_margin_n!r}: only for kind = "
                    "'parametric'"
                )
            return
        if self.demonstrations:
            raise ScenarioError(
                f"demonstrations = {self.demonstrations!r}: kind = 'parametric' takes one set "
                "per strategy, in [[dmp.strategies]] tables"
            )
        if self.groups != "5.1":
            raise ScenarioError(
                "groups: kind = 'parametric' takes the groups per strategy, in "
                "[[dmp.strategies]] tables"
            )
        if len(self.strategies) < 2:
            raise ScenarioError(
                f"strategies: kind = 'parametric' mixes at least 2 strategies, got "
                f"{len(self.strategies)} (one set is kind = 'grouped')"
            )
        paths = [s.demonstrations for s in self.strategies]
        for i, path in enumerate(paths):
            if path in paths[:i]:
                raise ScenarioError(
                    f"strategies[{i}].demonstrations = {path!r}: the same set as "
                    f"strategies[{paths.index(path)}]"
                )


@dataclasses.dataclass(frozen=True)
class CurrentSection(CurrentConfig):
    """``[current]``: :class:`CurrentConfig` plus an optional thesis band to draw the power in."""

    power_band: str = param("", choices=("", *_BANDS))


@dataclasses.dataclass(frozen=True)
class Scenario:
    """One episode's complete description (see the module docstring for the file format)."""

    name: str = "scenario"
    description: str = ""
    robot: RobotConfig = dataclasses.field(default_factory=RobotConfig)
    world: WorldConfig = dataclasses.field(default_factory=WorldConfig)
    panel: PanelConfig = dataclasses.field(default_factory=PanelConfig)
    start: StartConfig = dataclasses.field(default_factory=StartConfig)
    current: CurrentSection = dataclasses.field(default_factory=CurrentSection)
    plant: PlantConfig = dataclasses.field(default_factory=PlantConfig)
    sensing: SensingConfig = dataclasses.field(default_factory=SensingConfig)
    occlusion: OcclusionConfig = dataclasses.field(default_factory=OcclusionConfig)
    task: TaskConfig = dataclasses.field(default_factory=TaskConfig)
    approach: ApproachConfig = dataclasses.field(default_factory=ApproachConfig)
    controller: ControllerConfig = dataclasses.field(default_factory=ControllerConfig)
    dmp: DmpConfig | None = None
    source: str = dataclasses.field(default="", compare=False)
    """The file the scenario was read from ("" when built in code)."""

    def __post_init__(self) -> None:
        check_name(self.name, "name")

    def to_dict(self) -> dict[str, Any]:
        """Plain data of the scenario (for summaries and logs)."""
        data = to_mapping(self)
        if self.dmp is None:
            data.pop("dmp")
        if self.robot == RobotConfig():
            data.pop("robot")  # the reference robot: files (and job fingerprints) as before
        return data

    def resolve(self, path: str) -> Path:
        """A path from the scenario file, relative to the file's folder."""
        return resolve_from(self.source, path)


_SECTIONS = {
    "robot": RobotConfig,
    "world": WorldConfig,
    "panel": PanelConfig,
    "start": StartConfig,
    "current": CurrentSection,
    "plant": PlantConfig,
    "sensing": SensingConfig,
    "occlusion": OcclusionConfig,
    "task": TaskConfig,
    "approach": ApproachConfig,
    "controller": ControllerConfig,
}


def _parse_groups(groups: Any, path: str) -> str | tuple[DmpGroupConfig, ...]:
    if isinstance(groups, str):
        return groups
    if not isinstance(groups, list):
        raise ScenarioError(f"{path} = {groups!r}: must be a string or a list of tables")
    out = []
    for i, g in enumerate(groups):
        if not isinstance(g, dict):
            raise ScenarioError(f"{path}[{i}] = {g!r}: must be a table")
        out.append(from_mapping(DmpGroupConfig, g, f"{path}[{i}]"))
    return tuple(out)


def _check_keys(raw: dict, cls: type, path: str) -> None:
    allowed = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(raw) - allowed)
    if unknown:
        raise ScenarioError(
            f"{path}: unknown key(s) {', '.join(map(repr, unknown))}; valid keys: "
            f"{', '.join(sorted(allowed))}"
        )
    for key in ("demonstrations", "mode", "kind"):
        if key in raw and not isinstance(raw[key], str):
            raise ScenarioError(f"{path}.{key} = {raw[key]!r}: must be a string")
    for key in ("alpha", "parameter_margin_n"):
        if key in raw and (isinstance(raw[key], bool) or not isinstance(raw[key], int | float)):
            raise ScenarioError(f"{path}.{key} = {raw[key]!r}: must be a number")


def _parse_strategy(data: Any, path: str) -> DmpStrategyConfig:
    if not isinstance(data, dict):
        raise ScenarioError(f"{path} = {data!r}: must be a table")
    raw = dict(data)
    _check_keys(raw, DmpStrategyConfig, path)
    if "groups" in raw:
        raw["groups"] = _parse_groups(raw["groups"], f"{path}.groups")
    try:
        return DmpStrategyConfig(**raw)
    except ScenarioError as exc:
        raise ScenarioError(f"{path}.{exc}") from None


def _parse_dmp(data: Any) -> DmpConfig:
    if not isinstance(data, dict):
        raise ScenarioError(f"dmp = {data!r}: must be a table")
    raw = dict(data)
    _check_keys(raw, DmpConfig, "dmp")
    if raw.get("kind") == "parametric" and "groups" in raw:
        raise ScenarioError(
            "dmp.groups: kind = 'parametric' takes the groups per strategy, in "
            "[[dmp.strategies]] tables"
        )
    if "groups" in raw:
        raw["groups"] = _parse_groups(raw["groups"], "dmp.groups")
    if "strategies" in raw:
        if not isinstance(raw["strategies"], list):
            raise ScenarioError(
                f"dmp.strategies = {raw['strategies']!r}: must be a list of "
                "[[dmp.strategies]] tables"
            )
        raw["strategies"] = tuple(
            _parse_strategy(item, f"dmp.strategies[{i}]")
            for i, item in enumerate(raw["strategies"])
        )
    try:
        return DmpConfig(**raw)
    except ScenarioError as exc:
        raise ScenarioError(f"dmp.{exc}") from None


def scenario_from_dict(
    data: dict[str, Any], source: str = "", description: UvmsDescription | None = None
) -> Scenario:
    """Build and validate a :class:`Scenario` from plain data (a parsed TOML document).

    Args:
        data: The document.
        source: Where it came from (prefixes every error).
        description: The robot the scenario is checked against (:func:`check_robot`; the
            reference robot by default).

    Raises:
        ScenarioError: ``<source>: <dotted key> = <value>: <reason>``.
    """
    prefix = f"{source}: " if source else ""
    try:
        top = {"name", "description", "dmp", *_SECTIONS}
        unknown = sorted(set(data) - top)
        if unknown:
            raise ScenarioError(
                f"unknown section or key(s) {', '.join(map(repr, unknown))}; valid: "
                f"{', '.join(sorted(top))}"
            )
        plant = data.get("plant")
        if isinstance(plant, dict) and "noise" in plant:
            raise ScenarioError(
                "plant.noise: the sensors moved to [sensing] (each sensor's noise, bias, rate, "
                "latency and dropouts: [sensing.ahrs], [sensing.dvl], [sensing.usbl], "
                "[sensing.arm], ...; see scenarios.sensors.config)"
            )
        kwargs: dict[str, Any] = {}
        for key in ("name", "description"):
            if key in data:
                if not isinstance(data[key], str):
                    raise ScenarioError(f"{key} = {data[key]!r}: must be a string")
                kwargs[key] = data[key]
        if "name" not in kwargs and source:
            kwargs["name"] = Path(source).stem
        for key, cls in _SECTIONS.items():
            if key in data:
                if not isinstance(data[key], dict):
                    raise ScenarioError(f"{key} = {data[key]!r}: must be a table ([{key}])")
                table = data[key]
                if key == "start" and kwargs.get("robot", RobotConfig()).arm != ECA_ARM:
                    table = _external_arm_half_range(table)
                kwargs[key] = from_mapping(cls, table, key)
        if "dmp" in data:
            kwargs["dmp"] = _parse_dmp(data["dmp"])
        scenario = Scenario(**kwargs, source=source)
        _check_consistency(scenario)
        if description is None:
            description = scenario.robot.description()
            scenario = _start_for_arm(scenario, description, data.get("start", {}))
        _check_robot(scenario, description)
    except ScenarioError as exc:
        raise ScenarioError(f"{prefix}{exc}") from None
    return scenario


NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}")
"""A scenario name: it names files and folders (logs, ``uvms run``'s default output), so it is
1–100 letters, digits, ``_``, ``-`` or ``.``, not starting with ``.`` — never a path."""


def check_name(name: str, key: str) -> None:
    """Raise :class:`ScenarioError` unless ``name`` matches :data:`NAME_PATTERN`."""
    if not isinstance(name, str) or NAME_PATTERN.fullmatch(name) is None:
        raise ScenarioError(
            f"{key} = {name!r}: a name is 1-100 letters, digits, '_', '-' or '.', starting with "
            'a letter or digit (it names files; set name = "..." in the file)'
        )


def check_robot(scenario: Scenario, description: UvmsDescription) -> None:
    """Check the scenario's per-joint and per-thruster values against a robot description.

    The start's joint angles (and half ranges) need one value per arm joint, the plant's
    thruster health, gain and dead band one per thruster, in the description's order.

    Raises:
        ScenarioError: ``<source>: <dotted key> = <value>: expected n values (names)``.
    """
    prefix = f"{scenario.source}: " if scenario.source else ""
    try:
        _check_robot(scenario, description)
    except ScenarioError as exc:
        raise ScenarioError(f"{prefix}{exc}") from None


def with_robot(s: Scenario, robot: RobotConfig) -> Scenario:
    """The scenario on another robot.

    Another arm starts from the posture that holds the tool as the ECA does at the default
    start (see the module docstring).
    """
    return _start_for_arm(dataclasses.replace(s, robot=robot), robot.description(), {})


def _external_arm_half_range(start: dict) -> dict:
    """Another arm's start table: 2° per given joint angle unless the half range is given."""
    angles = start.get("joint_angles_deg")
    if "joint_half_range_deg" in start or not isinstance(angles, list):
        return start
    return {**start, "joint_half_range_deg": [EXTERNAL_ARM_HALF_RANGE_DEG] * len(angles)}


def _start_for_arm(s: Scenario, description: UvmsDescription, start: dict) -> Scenario:
    """The start posture of another arm, unless the file gives one (see the module docstring)."""
    if description.mounted_arm == ECA_ARM or "joint_angles_deg" in start:
        return s
    eca_default = StartConfig().joint_angles_deg
    try:
        angles = posture_like_eca(description, np.radians(eca_default))
    except UvmsError as exc:
        raise ScenarioError(f"robot.arm = {s.robot.arm!r}: {exc}") from None
    half = start.get("joint_half_range_deg", (EXTERNAL_ARM_HALF_RANGE_DEG,) * len(angles))
    return dataclasses.replace(
        s,
        start=dataclasses.replace(
            s.start,
            joint_angles_deg=tuple(float(a) for a in np.degrees(angles)),
            joint_half_range_deg=tuple(half),
        ),
    )


def _check_robot(s: Scenario, description: UvmsDescription) -> None:
    joints = tuple(j.name for j in mounted_arm_joints(description))
    for key in ("joint_angles_deg", "joint_half_range_deg"):
        value = getattr(s.start, key)
        if len(value) != len(joints):
            raise ScenarioError(
                f"start.{key} = {list(value)}: expected {len(joints)} angles ({', '.join(joints)})"
            )
    thrusters = description.thruster_names
    for key in ("thruster_health", "thruster_gain", "thruster_dead_band_fraction"):
        value = getattr(s.plant, key)
        if value and len(value) != len(thrusters):
            raise ScenarioError(
                f"plant.{key} = {list(value)}: expected {len(thrusters)} values, one per "
                f"thruster ({', '.join(thrusters)})"
            )


def _check_consistency(s: Scenario) -> None:
    if s.current.power_band and s.current.jet.power_percent:
        raise ScenarioError(
            f"current.power_band = {s.current.power_band!r}: give either power_band or "
            "current.jet.power_percent, not both"
        )


def load_scenario(path: str | os.PathLike, description: UvmsDescription | None = None) -> Scenario:
    """Read and validate a scenario TOML file.

    Its per-joint and per-thruster values are checked against ``description`` (the reference
    robot by default, :func:`check_robot`).
    """
    path = Path(path)
    try:
        text = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read scenario file: {exc.strerror}") from None
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    return scenario_from_dict(data, str(path), description)


def load_catalogue(name: str) -> Scenario:
    """Load a catalogue scenario by name."""
    return load_scenario(catalogue_path(name))


__all__ = [
    "ApproachConfig",
    "ControllerConfig",
    "CurrentConfig",
    "CurrentSection",
    "DmpConfig",
    "DmpGroupConfig",
    "DmpStrategyConfig",
    "JetConfig",
    "Scenario",
    "StartConfig",
    "TurbulenceConfig",
    "catalogue",
    "catalogue_path",
    "load_catalogue",
    "load_scenario",
    "scenario_from_dict",
]
