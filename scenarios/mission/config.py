"""Mission files: the long-term mission of thesis 5.7 as one TOML table ``[mission]``.

Keys (every one optional but ``configurations``; unknown keys, wrong types and out-of-range
values are rejected with the file, the dotted key and the reason)::

    [mission]
    name, description
    scenario = "calm"            # the episodes' scenario: a catalogue name or a .toml file
                                 # (relative to this file); its panel's valves are the mission's
    seed = 0                     # placements, navigation errors, the episodes' seeds
    initial_states = [...]       # each valve's state at the start ("closed" | "open";
                                 # default: every valve closed)
    start_pose = [x, y, z, yaw_deg]          # where the vehicle starts (world frame)
    inspection_points = [[x, y, z, yaw_deg], ...]   # default: generated, see below
    inspection_standoff_m, inspection_spacing_m, inspection_depth_m
    max_actions_per_configuration
    [mission.navigation]         # the modelled legs and looks (NavigationConfig)
    [mission.retry]              # the retry rule (uvms_opt.decision.panel_domain.RetryRule)
    [mission.draws]              # configurations and perturbations drawn from the seed
    configurations = 9           #   drawn configurations after the listed ones (DrawsConfig)
    blocked_probability, current_bands, occlusion_probability, occlusion_start_s,
    occlusion_duration_s
    [[mission.configurations]]   # one per requested panel configuration, in order
    target = ["open", "closed", ...]   # one state per valve
    panel = "stay" | "random" | "place"  # where the panel is for it (moved unknown to the
    wall, offset_m, depth_m              #   robot); "place" uses these three
    blocked = [2]                # valves seized during this configuration
    current_band = "low"         # the jet's band in its episodes ("" = the scenario's)

Generated inspection points (thesis Fig. 5.27: between 2 and 3 m from the walls): along each
wall, ``inspection_standoff_m`` from it and at least that far from the walls at its ends, at most
``inspection_spacing_m`` apart, at ``inspection_depth_m``, facing the wall. A ``random`` panel
is placed on a wall where those points see it: its centre within 1 m beyond the outermost
points of that wall, at a depth within 1 m of ``inspection_depth_m``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from scenarios._fields import check_fields, from_mapping, param, resolve_from, to_mapping
from scenarios.currents import BANDS_PERCENT
from scenarios.errors import ScenarioError
from scenarios.scenario import Scenario
from scenarios.world import WALL_NORMAL_YAW_RAD
from uvms_opt.decision.panel_domain import VALVE_STATES

_BANDS = tuple(name for name, _, _ in BANDS_PERCENT)


@dataclasses.dataclass(frozen=True)
class NavigationConfig:
    """The modelled parts of the mission: legs between places and the camera's looks.

    Legs are not simulated: a leg takes distance / ``speed_m_s`` + |Δyaw| / ``yaw_rate_deg_s``
    and ends with the vehicle off its goal by a navigation error drawn once per leg (position
    ``position_std_m`` per axis, yaw ``yaw_std_deg``): the vehicle believes it is at the goal.
    Each camera frame of a look is taken with a hover jitter (``hover_std_m``,
    ``hover_yaw_std_deg``) on top. The frames are rendered in MuJoCo and read by the robot's
    detector (:class:`uvms_opt.perception.panel_detector.PanelDetector`).

    Attributes:
        speed_m_s: Cruise speed of the legs [m/s] (estimate: a slow, careful GIRONA 500 in
            a tank).
        yaw_rate_deg_s: Turning rate [deg/s] (estimate).
        position_std_m: Navigation error at the end of a leg, per axis [m] (estimate: the
            EKF-SLAM's drift near the panel, thesis 4.3.5).
        yaw_std_deg: Heading error at the end of a leg [deg] (AHRS, estimate).
        hover_std_m: Station-keeping jitter between frames [m] (estimate).
        hover_yaw_std_deg: Its heading jitter [deg] (estimate).
        look_s: Duration of one look (inspect or check) [s] (estimate: stop, settle, frames).
        look_frames: Frames taken by an inspection look.
        check_frames: Frames taken by a check of the valves (a handle is read by majority
            over the frames that measured it).
        observation_distance_m: Camera–panel distance of the observation place [m] (the
            handles are read reliably within about 1.3 m, :mod:`scenarios.sensors.vision_study`).
        expected_attempt_s: The planner's expected duration of a turning attempt [s].
        leg_to_episode_s: Leg from the observation place to an episode's start and back [s].
    """

    speed_m_s: float = param(0.3, lo=0.01, hi=3.0, unit="m/s")
    yaw_rate_deg_s: float = param(15.0, lo=0.1, hi=180.0, unit="deg/s")
    position_std_m: float = param(0.1, lo=0.0, hi=2.0, unit="m")
    yaw_std_deg: float = param(2.0, lo=0.0, hi=30.0, unit="deg")
    hover_std_m: float = param(0.03, lo=0.0, hi=1.0, unit="m")
    hover_yaw_std_deg: float = param(1.0, lo=0.0, hi=30.0, unit="deg")
    look_s: float = param(10.0, lo=0.0, hi=600.0, unit="s")
    look_frames: int = param(2, lo=1, hi=50)
    check_frames: int = param(5, lo=1, hi=50)
    observation_distance_m: float = param(1.3, lo=0.5, hi=5.0, unit="m")
    expected_attempt_s: float = param(120.0, lo=1.0, hi=3600.0, unit="s")
    leg_to_episode_s: float = param(10.0, lo=0.0, hi=600.0, unit="s")

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass(frozen=True)
class DrawsConfig:
    """``[mission.draws]``: what the world draws from the mission seed (thesis 5.7).

    ``configurations`` configurations are drawn after the listed ones: each valve's target
    state uniformly (redrawn until it differs from the previous target), the panel moved to a
    ``random`` place, each valve seized with ``blocked_probability``, the jet's band uniformly
    among ``current_bands`` ("" is the scenario's own current). Every turning attempt, listed
    configuration or drawn, is occluded with ``occlusion_probability``: an object in front of
    the panel (the episode's ``[occlusion]`` plate) from a start drawn uniformly in
    ``occlusion_start_s`` after the episode's start, for a duration drawn in
    ``occlusion_duration_s``.

    Attributes:
        configurations: Drawn configurations appended to the listed ones.
        blocked_probability: Chance that a valve is seized in a drawn configuration (the
            thesis's 10 B in 37 attempts: about one valve in four was seized).
        current_bands: The thesis bands a drawn configuration's jet is drawn from.
        occlusion_probability: Chance that an attempt is occluded.
        occlusion_start_s: Range of the occlusion's start in the episode [s].
        occlusion_duration_s: Range of its duration [s].
    """

    configurations: int = param(0, lo=0, hi=100)
    blocked_probability: float = param(0.1, lo=0.0, hi=1.0)
    current_bands: tuple[str, ...] = param(("",))
    occlusion_probability: float = param(0.0, lo=0.0, hi=1.0)
    occlusion_start_s: tuple[float, float] = param((15.0, 45.0), lo=0.0, hi=3600.0, length=2)
    occlusion_duration_s: tuple[float, float] = param((5.0, 20.0), lo=0.1, hi=3600.0, length=2)

    def __post_init__(self) -> None:
        check_fields(self)
        if not self.current_bands:
            raise ScenarioError('current_bands = []: at least one band ("" = the scenario\'s)')
        for i, band in enumerate(self.current_bands):
            if band not in ("", *_BANDS):
                raise ScenarioError(
                    f"current_bands[{i}] = {band!r}: must be one of {['', *_BANDS]}"
                )
        for key in ("occlusion_start_s", "occlusion_duration_s"):
            lo, hi = getattr(self, key)
            if lo > hi:
                raise ScenarioError(f"{key} = [{lo}, {hi}]: the range must be [low, high]")


@dataclasses.dataclass(frozen=True)
class RetryConfig:
    """``[mission.retry]``: :class:`uvms_opt.decision.panel_domain.RetryRule`'s fields."""

    max_attempts: int = param(3, lo=1, hi=100)
    max_blocked_reports: int = param(2, lo=1, hi=100)
    max_unread_checks: int = param(3, lo=1, hi=100)
    max_search_rounds: int = param(2, lo=1, hi=100)

    def __post_init__(self) -> None:
        check_fields(self)


PANEL_MOVES = ("stay", "random", "place")


@dataclasses.dataclass(frozen=True)
class ConfigurationConfig:
    """One requested panel configuration (module docstring).

    Attributes:
        target: Each valve's requested state.
        panel: Where the panel is while it is requested: ``stay`` (where it was), ``random``
            (a seeded placement the inspection points see), ``place`` (``wall``,
            ``offset_m``, ``depth_m``).
        wall: Its wall (``place``).
        offset_m: Its offset along the wall [m] (``place``).
        depth_m: Its depth [m] (``place``).
        blocked: Valves seized while it is requested.
        current_band: The jet's thesis band in its episodes ("" keeps the scenario's current).
    """

    target: tuple[str, ...] = param((), choices=None)
    panel: str = param("stay", choices=PANEL_MOVES)
    wall: str = param("east", choices=tuple(WALL_NORMAL_YAW_RAD))
    offset_m: float = param(0.0, lo=-7.0, hi=7.0, unit="m")
    depth_m: float = param(2.5, lo=0.3, hi=4.7, unit="m")
    blocked: tuple[int, ...] = param((), lo=0, hi=3)
    current_band: str = param("", choices=("", *_BANDS))

    def __post_init__(self) -> None:
        check_fields(self)
        if not self.target:
            raise ScenarioError("target = []: one state per valve is required")
        for i, state in enumerate(self.target):
            if state not in VALVE_STATES:
                raise ScenarioError(f"target[{i}] = {state!r}: must be one of {list(VALVE_STATES)}")


@dataclasses.dataclass(frozen=True)
class MissionConfig:
    """A mission (module docstring)."""

    name: str = "mission"
    description: str = ""
    scenario: str = param("calm")
    seed: int = param(0, lo=0, hi=2**31 - 1)
    initial_states: tuple[str, ...] = param(())
    start_pose: tuple[float, float, float, float] = param(
        (0.0, 0.0, -1.5, 0.0), lo=-360.0, hi=360.0, length=4
    )
    inspection_points: tuple[tuple[float, float, float, float], ...] = ()
    inspection_standoff_m: float = param(2.5, lo=0.5, hi=10.0, unit="m")
    inspection_spacing_m: float = param(3.0, lo=0.5, hi=20.0, unit="m")
    inspection_depth_m: float = param(2.5, lo=0.3, hi=4.7, unit="m")
    max_actions_per_configuration: int = param(80, lo=1, hi=10_000)
    navigation: NavigationConfig = dataclasses.field(default_factory=NavigationConfig)
    retry: RetryConfig = dataclasses.field(default_factory=RetryConfig)
    draws: DrawsConfig = dataclasses.field(default_factory=DrawsConfig)
    configurations: tuple[ConfigurationConfig, ...] = ()
    source: str = dataclasses.field(default="", compare=False)

    def __post_init__(self) -> None:
        check_fields(self)
        if not self.configurations and not self.draws.configurations:
            raise ScenarioError(
                "configurations: at least one [[mission.configurations]] table, or "
                "[mission.draws] configurations > 0"
            )
        for i, state in enumerate(self.initial_states):
            if state not in VALVE_STATES:
                raise ScenarioError(
                    f"initial_states[{i}] = {state!r}: must be one of {list(VALVE_STATES)}"
                )
        for i, point in enumerate(self.inspection_points):
            if not all(math.isfinite(v) for v in point):
                raise ScenarioError(f"inspection_points[{i}] = {list(point)}: must be finite")

    def to_dict(self) -> dict[str, Any]:
        """Plain data (for the mission log)."""
        data = to_mapping(self)
        data.pop("source")
        return data

    def resolve(self, path: str) -> Path:
        """A path relative to the mission file's folder."""
        return resolve_from(self.source, path)


def draw_configurations(config: MissionConfig, n_valves: int) -> tuple[ConfigurationConfig, ...]:
    """The listed configurations, then the drawn ones (:class:`DrawsConfig`), seeded.

    The draws have their own stream of the mission seed: adding drawn configurations leaves the
    listed ones' navigation errors and episode seeds as they were.
    """
    draws = config.draws
    rng = np.random.default_rng(np.random.SeedSequence([config.seed, 5_7, 1]))
    out = list(config.configurations)
    previous = tuple(config.initial_states or ("closed",) * n_valves)
    if out:
        previous = out[-1].target
    for _ in range(draws.configurations):
        target = previous
        while target == previous:
            target = tuple(VALVE_STATES[int(k)] for k in rng.integers(0, 2, n_valves))
        seized = rng.random(n_valves) < draws.blocked_probability
        band = draws.current_bands[int(rng.integers(len(draws.current_bands)))]
        out.append(
            ConfigurationConfig(
                target=target,
                panel="random",
                blocked=tuple(int(v) for v in np.flatnonzero(seized)),
                current_band=band,
            )
        )
        previous = target
    return tuple(out)


def load_base_scenario(config: MissionConfig) -> Scenario:
    """The episodes' scenario: a catalogue name or a file relative to the mission file."""
    from scenarios.catalogue import catalogue
    from scenarios.scenario import load_catalogue, load_scenario

    name = config.scenario
    if name in catalogue() and not name.endswith(".toml"):
        return load_catalogue(name)
    path = config.resolve(name)
    if path.suffix != ".toml" or not path.exists():
        where = f"{config.source}: " if config.source else ""
        raise ScenarioError(
            f"{where}mission.scenario = {name!r}: neither a catalogue scenario "
            f"({', '.join(catalogue())}) nor an existing .toml file"
        )
    return load_scenario(path)


def check_against(config: MissionConfig, scenario: Scenario) -> None:
    """Check the mission's per-valve keys against the scenario's panel (its valves)."""
    where = f"{config.source}: " if config.source else ""
    n = len(scenario.panel.valves)
    if config.initial_states and len(config.initial_states) != n:
        raise ScenarioError(
            f"{where}mission.initial_states = {list(config.initial_states)}: needs {n} states "
            f"(the valves of scenario {scenario.name!r})"
        )
    for i, c in enumerate(config.configurations):
        key = f"mission.configurations[{i}]"
        if len(c.target) != n:
            raise ScenarioError(
                f"{where}{key}.target = {list(c.target)}: needs {n} states (the valves of "
                f"scenario {scenario.name!r})"
            )
        bad = [v for v in c.blocked if v >= n]
        if bad:
            raise ScenarioError(f"{where}{key}.blocked = {list(c.blocked)}: valves 0..{n - 1}")
    if not config.inspection_points and config.inspection_standoff_m * 2 >= min(
        scenario.world.tank_size_m[:2]
    ):
        raise ScenarioError(
            f"{where}mission.inspection_standoff_m = {config.inspection_standoff_m}: the "
            f"points would not fit in the {scenario.world.tank_size_m[0]} × "
            f"{scenario.world.tank_size_m[1]} m tank"
        )


def mission_from_dict(data: dict[str, Any], source: str = "") -> MissionConfig:
    """Build and validate a mission from a parsed TOML document.

    Raises:
        ScenarioError: ``<source>: mission.<dotted key> = <value>: <reason>``.
    """
    prefix = f"{source}: " if source else ""
    try:
        unknown = sorted(set(data) - {"mission"})
        if unknown:
            raise ScenarioError(
                f"unknown section or key(s) {', '.join(map(repr, unknown))}; a mission file "
                "has one [mission] table"
            )
        if "mission" not in data or not isinstance(data["mission"], dict):
            raise ScenarioError("[mission]: the mission table is required")
        raw = dict(data["mission"])
        if "source" in raw:
            raise ScenarioError("mission: unknown key(s) 'source'")
        config = from_mapping(MissionConfig, raw, "mission")
    except ScenarioError as exc:
        raise ScenarioError(f"{prefix}{exc}") from None
    return dataclasses.replace(config, source=source)


def load_mission(path: str | os.PathLike) -> MissionConfig:
    """Read and validate a mission TOML file (not yet checked against its scenario)."""
    path = Path(path)
    try:
        text = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read mission file: {exc.strerror}") from None
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    return mission_from_dict(data, str(path))


def default_mission_path() -> Path:
    """The shipped default mission (``scenarios/mission/default.toml``)."""
    return Path(__file__).with_name("default.toml")


__all__ = [
    "PANEL_MOVES",
    "ConfigurationConfig",
    "DrawsConfig",
    "MissionConfig",
    "NavigationConfig",
    "RetryConfig",
    "check_against",
    "default_mission_path",
    "draw_configurations",
    "load_base_scenario",
    "load_mission",
    "mission_from_dict",
]
