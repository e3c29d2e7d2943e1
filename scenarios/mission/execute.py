"""Run a long-term mission (thesis 5.7): plan, act, observe, replan, one configuration at a time.

**Planner.** A STRIPS forward A* planner (:mod:`uvms_opt.decision.task_planner`, Fikes & Nilsson
1971; Hart, Nilsson & Raphael 1968) on the valve-panel domain of
:mod:`uvms_opt.decision.panel_domain` — goto, inspect, check_state, turn — with optimistic
determinised outcomes and replanning after every action (the executor-monitor scheme that
ROSPlan, the thesis's planning framework [Cashmore et al. 2015], uses, with a classical instead
of a temporal planner). Only the first action of each plan is executed; what it observed updates
the robot's :class:`~uvms_opt.decision.panel_domain.Belief` and the next plan starts from there.

**What is simulated and what is modelled.**

* Each turning attempt is a real closed-loop episode: :func:`scenarios.runner.run_episode` on the
  mission's scenario with the panel where the mission world has it, its valves' handles at the
  stops of their current states, the seized valves of the configuration blocked, the jet in the
  configuration's band, the chosen controller. Its S/B/F and reason are the attempt's; the valve's
  new state is the stop nearer its final angle (a quarter-turn valve rests at a stop). A turn
  requested towards the stop the handle already rests at (a misread) is simulated as a seized
  valve: the handle cannot move that way.
* The looks are real renders and real vision: every camera frame of an inspection or a check is
  rendered in MuJoCo (:class:`scenarios.sensors.view_rig.ViewRig`) from the vehicle's true pose
  and read onboard (:class:`uvms_opt.perception.panel_reading.PanelReader`: the robot's detector;
  a detection becomes a panel pose through the pose the robot *believes* the vehicle has, a
  handle angle a state — the nearer stop, by majority over the frames).
* The legs between places are modelled kinematically, not simulated: a leg lasts distance /
  speed + |Δyaw| / yaw rate and leaves the vehicle off its goal by a drawn navigation error
  (:class:`scenarios.mission.config.NavigationConfig`); a look lasts ``look_s``; the leg from the
  observation place to an episode's start and back lasts ``leg_to_episode_s``. An episode's start
  pose and its prior on the panel are the runner's (drawn around the true target from the
  episode's seed), not the mission's estimate.
* The panel is moved between configurations by the world (``random``: a seeded placement on a
  wall the inspection points see), never told to the robot: it finds out when a check does not
  see the panel where it believes it is, and searches the inspection points.
* Drawn configurations (targets, seized valves, the jet's band) and occlusions of the attempts
  come from :class:`scenarios.mission.config.DrawsConfig`; an occluded attempt's episode has an
  object in front of the panel for the drawn interval (the episode's ``[occlusion]``), which
  its safety evaluator answers by pausing or moving back (thesis 5.7, Fig. 5.28).

Everything is seeded (``[mission] seed``): placements, navigation errors, draws and each
episode's seed. With an :class:`~scenarios.experiments.sweep.EpisodeStore` every attempt's
summary and log are saved as it ends (``episodes/``, ``logs/``), and a mission run again into the
same folder takes the attempts already there instead of re-running them: the mission resumes
where it was interrupted and ends as it would have (the looks are rendered again).
"""

from __future__ import annotations

import collections
import dataclasses
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from robot_model.task_frames import homogeneous
from scenarios.errors import ScenarioError
from scenarios.experiments.jobs import EpisodeJob, run_job
from scenarios.experiments.sweep import EpisodeStore
from scenarios.mission.config import (
    ConfigurationConfig,
    MissionConfig,
    check_against,
    draw_configurations,
)
from scenarios.scenario import Scenario
from scenarios.world import PanelConfig, panel_geometry, panel_transform
from uvms_opt.decision.panel_domain import (
    OBSERVATION,
    START,
    Belief,
    Costs,
    RetryRule,
    plan_configuration,
)
from uvms_opt.errors import PlanningError
from uvms_opt.perception.panel_reading import LookResult, PanelReader

Pose = tuple[float, float, float, float]
"""(x, y, z [m], yaw [rad]) in the world frame."""
_FACING_YAW = {"east": 0.0, "west": math.pi, "north": math.pi / 2, "south": -math.pi / 2}
"""Heading of a vehicle facing each wall."""
_RANDOM_MARGIN_M = 1.0
"""How far beyond the outermost inspection point of a wall a random panel may be [m]."""


def _rz(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def pose_matrix(pose: Pose) -> np.ndarray:
    """The 4 × 4 transform of a level vehicle at ``pose``."""
    return homogeneous(_rz(pose[3]), np.array(pose[:3], dtype=float))


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


def _wall_points(wall: str, tank: tuple[float, ...], standoff: float, spacing: float):
    """The (u along the wall, pose) of the generated inspection points of one wall."""
    half_x, half_y = tank[0] / 2, tank[1] / 2
    along = half_y if wall in ("east", "west") else half_x
    span = max(along - standoff, 0.0)
    n = 1 if span == 0 else math.ceil(2 * span / spacing) + 1
    us = np.linspace(-span, span, n) if n > 1 else np.zeros(1)
    points = []
    for u in us:
        x, y = {
            "east": (half_x - standoff, u),
            "west": (-(half_x - standoff), u),
            "north": (u, half_y - standoff),
            "south": (u, -(half_y - standoff)),
        }[wall]
        points.append((float(u), (float(x), float(y), _FACING_YAW[wall])))
    return span, points


def inspection_places(config: MissionConfig, scenario: Scenario) -> dict[str, Pose]:
    """The inspection places by name (given ones ``i0``..., else generated: ``east0``...)."""
    if config.inspection_points:
        return {
            f"i{k}": (p[0], p[1], p[2], math.radians(p[3]))
            for k, p in enumerate(config.inspection_points)
        }
    places: dict[str, Pose] = {}
    for wall in ("east", "north", "west", "south"):
        _, points = _wall_points(
            wall,
            scenario.world.tank_size_m,
            config.inspection_standoff_m,
            config.inspection_spacing_m,
        )
        for k, (_, (x, y, yaw)) in enumerate(points):
            places[f"{wall}{k}"] = (x, y, -config.inspection_depth_m, yaw)
    return places


def random_placement(
    config: MissionConfig, scenario: Scenario, rng: np.random.Generator
) -> tuple[str, float, float]:
    """A seeded (wall, offset, depth) the generated inspection points see (module docstring)."""
    wall = str(rng.choice(("east", "north", "west", "south")))
    tank, panel = scenario.world.tank_size_m, scenario.panel
    span, _ = _wall_points(wall, tank, config.inspection_standoff_m, config.inspection_spacing_m)
    along = tank[1] / 2 if wall in ("east", "west") else tank[0] / 2
    limit = min(span + _RANDOM_MARGIN_M, along - panel.size_m[0] / 2 - 0.05)
    offset = float(rng.uniform(-limit, limit))
    lo = max(panel.size_m[1] / 2 + 0.1, config.inspection_depth_m - 1.0)
    hi = min(tank[2] - panel.size_m[1] / 2 - 0.1, config.inspection_depth_m + 1.0)
    depth = float(rng.uniform(lo, hi))
    return wall, round(offset, 3), round(depth, 3)


# ----- the world (truth) ---------------------------------------------------------------------


class MissionWorld:
    """The tank as the mission leaves it: where the panel is, each valve's state, seized valves.

    Only the world side reads it (the renders, the episodes' scenarios, the log's truth).
    """

    def __init__(self, scenario: Scenario, states: list[str]) -> None:
        self.scenario = scenario
        self.valves = scenario.panel.valves
        self.states = list(states)
        self.blocked: set[int] = set()
        p = scenario.panel
        self.placement = (p.wall, p.offset_m, p.depth_m)
        self._rigs: dict[tuple, Any] = {}

    def drawing(self, placement: tuple[str, float, float] | None = None) -> PanelConfig:
        """The panel at ``placement`` with every handle at its closed stop, none seized."""
        wall, offset, depth = placement or self.placement
        valves = tuple(dataclasses.replace(v, blocked=False) for v in self.valves)
        return dataclasses.replace(
            self.scenario.panel, wall=wall, offset_m=offset, depth_m=depth, valves=valves
        )

    def valve_turns_rad(self) -> tuple[float, ...]:
        """Each handle's hinge angle from its closed stop (the open stop: travel × direction)."""
        return tuple(
            math.radians(v.travel_deg) * v.turn_direction if s == "open" else 0.0
            for v, s in zip(self.valves, self.states, strict=True)
        )

    def rig(self):
        """The render rig of the current placement (built once per placement)."""
        from scenarios.sensors.view_rig import ViewRig

        if self.placement not in self._rigs:
            for old in self._rigs.values():
                old.close()
            self._rigs = {self.placement: ViewRig(self.drawing(), world=self.scenario.world)}
        return self._rigs[self.placement]

    def look(self, transform_vehicle_to_world: np.ndarray):
        """Render one frame from the vehicle's true pose."""
        return self.rig().look_from_vehicle(transform_vehicle_to_world, self.valve_turns_rad())

    def transform_panel_to_world(self) -> np.ndarray:
        """The panel's true pose."""
        return panel_transform(self.scenario.world, self.drawing())

    def episode_scenario(
        self, name: str, valve: int, want: str, band: str
    ) -> tuple[Scenario, bool]:
        """The scenario of one attempt to turn ``valve`` to ``want``; and whether it is seized."""
        valves = []
        for k, v in enumerate(self.valves):
            closed = v.handle_angle_deg
            is_open = self.states[k] == "open"
            start = closed + v.travel_deg * v.turn_direction if is_open else closed
            direction = -v.turn_direction if is_open else v.turn_direction
            blocked = k in self.blocked or (k == valve and self.states[k] == want)
            valves.append(
                dataclasses.replace(
                    v,
                    handle_angle_deg=math.degrees(_wrap(math.radians(start))),
                    turn_direction=direction,
                    blocked=blocked,
                )
            )
        panel = dataclasses.replace(self.drawing(), valves=tuple(valves), target_valve=valve)
        current = self.scenario.current
        if band:
            jet = dataclasses.replace(current.jet, power_percent=0.0)
            current = dataclasses.replace(current, jet=jet, power_band=band)
        scenario = dataclasses.replace(self.scenario, name=name, panel=panel, current=current)
        return scenario, valves[valve].blocked

    def after_episode(self, valve: int, seized: bool, final_angle_deg: float) -> None:
        """The valve rests at the stop nearer its final angle (a seized one did not move)."""
        travel = self.valves[valve].travel_deg
        if not seized and math.isfinite(final_angle_deg) and final_angle_deg >= travel / 2:
            self.states[valve] = "open" if self.states[valve] == "closed" else "closed"

    def close(self) -> None:
        """Free the renderers."""
        for rig in self._rigs.values():
            rig.close()
        self._rigs = {}


# ----- the robot's side of the looks ---------------------------------------------------------


def robot_reader(drawing: PanelConfig, rig) -> PanelReader:
    """The robot's :class:`PanelReader`: the drawing, the calibrated camera and its mounting."""
    return PanelReader(
        rig.camera.intrinsics,
        panel_geometry(drawing),
        rig.transform_camera_to_vehicle,
        [math.radians(v.handle_angle_deg) for v in drawing.valves],
        [
            math.radians(v.handle_angle_deg + v.travel_deg * v.turn_direction)
            for v in drawing.valves
        ],
    )


# ----- the mission ---------------------------------------------------------------------------


@dataclasses.dataclass
class _Vehicle:
    believed: Pose
    error: np.ndarray  # true − believed: (dx, dy, dz, dyaw)

    def true_matrix(self, jitter: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(believed, true) transforms of one frame with hover ``jitter``."""
        b = np.array(self.believed) + jitter
        t = b + self.error
        return pose_matrix(tuple(b)), pose_matrix(tuple(t))


class Mission:
    """One mission run (module docstring); :meth:`run` returns the mission log (plain data)."""

    def __init__(
        self,
        config: MissionConfig,
        scenario: Scenario,
        controller: str | None = None,
        progress: Callable[[str], None] | None = None,
        store: EpisodeStore | None = None,
    ) -> None:
        check_against(config, scenario)
        self.config, self.scenario = config, scenario
        self.controller = controller or scenario.controller.name
        self.store = store
        self.resumed = 0
        """Attempts taken from the store instead of run."""
        self.nav = config.navigation
        self.rule = RetryRule(**dataclasses.asdict(config.retry))
        self.progress = progress or (lambda _: None)
        self.rng = np.random.default_rng(np.random.SeedSequence([config.seed, 5_7]))
        self.occlusion_rng = np.random.default_rng(np.random.SeedSequence([config.seed, 5_7, 2]))
        n = len(scenario.panel.valves)
        self.n_valves = n
        self.configurations = draw_configurations(config, n)
        self.world = MissionWorld(scenario, list(config.initial_states or ["closed"] * n))
        self.places = inspection_places(config, scenario)
        start = config.start_pose
        self.start: Pose = (start[0], start[1], start[2], math.radians(start[3]))
        self.vehicle = _Vehicle(self.start, np.zeros(4))
        self.belief = Belief(n_valves=n)
        self.panel_estimate: np.ndarray | None = None
        self.clock_s = 0.0
        self.attempt_index = 0
        self._reader: PanelReader | None = None
        self.costs = Costs(self.nav.look_s, self.nav.expected_attempt_s, self._travel_s)

    # -- places and legs (modelled) --
    def _observation(self) -> Pose | None:
        if self.panel_estimate is None:
            return None
        from scenarios.sensors.view_rig import View

        cam_in_panel = View(distance_m=self.nav.observation_distance_m).transform_camera_to_panel()
        vehicle = (
            self.panel_estimate
            @ cam_in_panel
            @ np.linalg.inv(self._robot_reader().transform_camera_to_vehicle)
        )
        yaw = math.atan2(vehicle[1, 0], vehicle[0, 0])
        return (*(float(c) for c in vehicle[:3, 3]), yaw)

    def _pose(self, place: str) -> Pose | None:
        if place == START:
            return self.start
        if place == OBSERVATION:
            return self._observation()
        return self.places[place]

    def _travel_s(self, a: str, b: str) -> float:
        pa, pb = self._pose(a), self._pose(b)
        if pa is None or pb is None:  # the panel never seen: about a standoff from the point
            known = pa or pb
            if known is None:
                return 0.0
            return self.config.inspection_standoff_m / self.nav.speed_m_s
        dist = math.dist(pa[:3], pb[:3])
        turn = abs(math.degrees(_wrap(pb[3] - pa[3])))
        return dist / self.nav.speed_m_s + turn / self.nav.yaw_rate_deg_s

    def _arrive(self, pose: Pose) -> None:
        n = self.nav
        error = np.concatenate(
            [
                n.position_std_m * self.rng.standard_normal(3),
                [math.radians(n.yaw_std_deg) * self.rng.standard_normal()],
            ]
        )
        self.vehicle = _Vehicle(pose, error)

    def _robot_reader(self) -> PanelReader:
        if self._reader is None:
            self._reader = robot_reader(self.world.drawing(), self.world.rig())
        return self._reader

    def _look(self, n: int, handles: bool) -> LookResult:
        """Take ``n`` frames where the vehicle hovers; the robot's reading of them."""
        reader, nav, frames = self._robot_reader(), self.nav, []
        for _ in range(n):
            jitter = np.concatenate(
                [
                    nav.hover_std_m * self.rng.standard_normal(3),
                    [math.radians(nav.hover_yaw_std_deg) * self.rng.standard_normal()],
                ]
            )
            believed, true = self.vehicle.true_matrix(jitter)
            image = self.world.look(true).image
            frames.append(reader.read_frame(image, believed, handles))
        return reader.combine(frames)

    # -- actions --
    def _goto(self, origin: str, place: str) -> dict:
        duration = self._travel_s(origin, place)
        pose = self._pose(place)
        if pose is None:
            raise PlanningError(f"goto({origin}, {place}): the place has no pose")
        self._arrive(pose)
        self.belief.place = place
        return {"duration_s": duration, "reason": f"{duration:.0f} s leg (modelled)"}

    def _inspect(self, place: str) -> dict:
        look = self._look(self.nav.look_frames, handles=False)
        found = look.transform_panel_to_world is not None
        if found:
            self.panel_estimate = look.transform_panel_to_world
        self.belief.inspected(place, found, list(self.places))
        entry: dict[str, Any] = {"duration_s": self.nav.look_s, "found": found}
        if found:
            true = self.world.transform_panel_to_world()[:3, 3]
            error = float(np.linalg.norm(self.panel_estimate[:3, 3] - true))
            entry["reason"] = f"panel found in {look.frames_seen}/{look.frames} frames"
            entry["panel_estimate_m"] = self.panel_estimate[:3, 3].round(3).tolist()
            entry["panel_estimate_error_m"] = round(error, 3)
        else:
            entry["reason"] = f"no panel: {look.reason}"
        return entry

    def _check(self, goal: list[str]) -> dict:
        look = self._look(self.nav.check_frames, handles=True)
        entry: dict[str, Any] = {"duration_s": self.nav.look_s}
        if look.transform_panel_to_world is None:
            self.belief.checked(None, goal, self.rule)
            entry["readings"] = None
            entry["reason"] = f"panel not where it was believed: {look.reason}"
            return entry
        self.panel_estimate = look.transform_panel_to_world
        readings = look.states
        self.belief.checked(readings, goal, self.rule)
        wrong = [v for v, r in enumerate(readings) if r is not None and r != self.world.states[v]]
        entry["readings"] = readings
        entry["true_states"] = list(self.world.states)
        entry["misread_valves"] = wrong
        entry["reason"] = (
            f"read {sum(r is not None for r in readings)}/{self.n_valves} valves in "
            f"{look.frames_seen}/{look.frames} frames"
        )
        return entry

    def _occlusion(self, scenario: Scenario) -> tuple[Scenario, list[float] | None]:
        """The attempt's scenario with its drawn occlusion (three draws every attempt)."""
        draws = self.config.draws
        chance, start, length = self.occlusion_rng.random(3)
        if chance >= draws.occlusion_probability:
            return scenario, None
        lo, hi = draws.occlusion_start_s
        t0 = lo + start * (hi - lo)
        lo, hi = draws.occlusion_duration_s
        interval = (round(t0, 3), round(t0 + lo + length * (hi - lo), 3))
        occlusion = dataclasses.replace(scenario.occlusion, intervals_s=(interval,))
        return dataclasses.replace(scenario, occlusion=occlusion), list(interval)

    def _episode(self, job: EpisodeJob) -> dict:
        """The attempt's episode summary: from the store when it is there, else run (saved)."""
        if self.store is not None:
            summary = self.store.load(job)
            if summary is not None:
                self.resumed += 1
                return summary
        outcome = run_job(job)
        if self.store is not None:
            self.store.save(job, outcome)
        return outcome.summary

    def _turn(self, valve: int, want: str, index: int, conf: ConfigurationConfig) -> dict:
        seed = int(
            np.random.SeedSequence([self.config.seed, self.attempt_index]).generate_state(1)[0]
        )
        seed &= 0x7FFFFFFF
        attempt = self.attempt_index
        self.attempt_index += 1
        name = f"{self.config.name}_c{index + 1}_a{attempt + 1}_v{valve}"
        scenario, seized = self.world.episode_scenario(name, valve, want, conf.current_band)
        scenario, occluded = self._occlusion(scenario)
        entry: dict[str, Any] = {"seed": seed, "valve": valve, "to": want, "episode": name}
        if occluded is not None:
            entry["occluded_s"] = occluded
        job = EpisodeJob(name, scenario, self.controller, seed, keep_log=self.store is not None)
        summary = self._episode(job)
        m = summary["metrics"]
        if m is None:  # a recorded outcome: the mission goes on
            why = " ".join(summary["reason"].split())
            entry.update(outcome="F", reason=f"episode could not run: {why}")
            entry["duration_s"] = self.nav.leg_to_episode_s
            self.belief.turned(valve, want, "F")
            return entry
        before = self.world.states[valve]
        final = m["final_valve_angle_deg"]
        self.world.after_episode(valve, seized, math.nan if final is None else final)
        self.belief.turned(valve, want, summary["outcome"])
        vehicle_pose = self._observation()
        if vehicle_pose is not None:
            self._arrive(vehicle_pose)  # back at the observation place (modelled leg)
        entry.update(
            outcome=summary["outcome"],
            reason=" ".join(summary["reason"].split()),
            controller=summary["controller"],
            episode_sim_time_s=m["sim_time_s"],
            episode_wall_time_s=m["wall_time_s"],
            jet_power_percent=m["jet_power_percent"],
            valve_angle_deg=m["valve_angle_deg"],
            final_valve_angle_deg=final,
            seized=seized,
            state_before=before,
            state_after=self.world.states[valve],
            duration_s=self.nav.leg_to_episode_s + m["sim_time_s"],
        )
        return entry

    # -- the loop --
    def _configuration(self, index: int, conf: ConfigurationConfig) -> dict:
        world, belief = self.world, self.belief
        before = world.placement
        if conf.panel == "random":
            world.placement = random_placement(self.config, self.scenario, self.rng)
        elif conf.panel == "place":
            world.placement = (conf.wall, conf.offset_m, conf.depth_m)
        world.drawing()  # validates the placement
        panel_transform(self.scenario.world, world.drawing())
        world.blocked = set(conf.blocked)
        belief.new_configuration()
        goal = list(conf.target)
        record: dict[str, Any] = {
            "configuration": index + 1,
            "target": goal,
            "panel": dict(zip(("wall", "offset_m", "depth_m"), world.placement, strict=True)),
            "panel_moved": world.placement != before,
            "blocked": sorted(world.blocked),
            "current_band": conf.current_band or self.scenario.current.power_band,
            "initial_states": list(world.states),
            "start_s": self.clock_s,
            "actions": [],
        }
        self.progress(
            f"configuration {index + 1}/{len(self.configurations)}: target {goal}, panel "
            f"{world.placement}{' (moved)' if record['panel_moved'] else ''}"
        )
        reason, searched = "", False
        while True:
            if belief.panel_lost(self.rule):
                reason = (
                    f"panel not found after {belief.search_rounds} rounds over "
                    f"{len(self.places)} inspection points"
                )
                break
            if len(record["actions"]) >= self.config.max_actions_per_configuration:
                reason = f"stopped after {len(record['actions'])} actions (the action budget)"
                break
            try:
                found = plan_configuration(belief, goal, list(self.places), self.costs)
            except PlanningError as exc:
                reason = f"planning failed: {exc}"
                break
            if not found.actions:
                break
            action = found.actions[0]
            wall0 = time.perf_counter()
            if action.name == "goto":
                entry = self._goto(*action.args)
            elif action.name == "inspect":
                entry = self._inspect(action.args[0])
                searched = True
            elif action.name == "check_state":
                entry = self._check(goal)
            else:
                entry = self._turn(*action.args, index, conf)
                entry["panel_pose_unknown"] = searched
            entry = {
                "action": str(action),
                "name": action.name,
                "start_s": round(self.clock_s, 3),
                "plan": [str(a) for a in found.actions],
                "plan_cost_s": round(found.cost_s, 1),
                **entry,
                "wall_time_s": round(time.perf_counter() - wall0, 3),
            }
            self.clock_s += entry["duration_s"]
            record["actions"].append(entry)
            line = f"  {self.clock_s:8.0f} s  {entry['action']:<24}"
            if "outcome" in entry:
                line += f" {entry['outcome']}: {entry['reason']}"
            else:
                line += f" {entry['reason']}"
            self.progress(line)
        reached = list(world.states) == goal
        believed = [belief.states[v] for v in range(self.n_valves)]
        if not reason:
            if reached:
                reason = "reached"
            elif belief.given_up:
                reason = "given up: " + "; ".join(
                    f"valve {v} {why}" for v, why in sorted(belief.given_up.items())
                )
            else:
                reason = "the robot believes it reached the target; the valves differ"
        turns = [a for a in record["actions"] if a["name"] == "turn"]
        counts = collections.Counter(a["outcome"] for a in turns)
        record.update(
            reached=reached,
            reason=reason,
            final_states=list(world.states),
            believed_states=believed,
            given_up={str(v): why for v, why in sorted(belief.given_up.items())},
            counts={k: counts.get(k, 0) for k in ("S", "B", "F")},
            attempts=len(turns),
            duration_s=self.clock_s - record["start_s"],
        )
        self.progress(
            f"  → {'reached' if reached else 'not reached'}: {reason} "
            f"(S {record['counts']['S']}, B {record['counts']['B']}, F {record['counts']['F']})"
        )
        return record

    def run(self) -> dict:
        """Run every configuration in order; the mission log (module docstring)."""
        wall0 = time.perf_counter()
        records = []
        try:
            for i, conf in enumerate(self.configurations):
                records.append(self._configuration(i, conf))
        finally:
            self.world.close()
        wall = time.perf_counter() - wall0
        counts = {k: sum(r["counts"][k] for r in records) for k in ("S", "B", "F")}
        episode_sim = sum(a.get("episode_sim_time_s", 0.0) for r in records for a in r["actions"])
        return {
            "mission": self.config.name,
            "description": self.config.description,
            "source": self.config.source,
            "scenario": self.scenario.name,
            "controller": self.controller or self.scenario.controller.name,
            "seed": self.config.seed,
            "sensing": self.scenario.sensing.mode,
            "planner": "STRIPS forward A* (uvms_opt.decision.task_planner), replanning after "
            "every action (uvms_opt.decision.panel_domain)",
            "inspection_points": {k: [round(c, 3) for c in p] for k, p in self.places.items()},
            "config": self.config.to_dict(),
            "configurations": records,
            "totals": {
                "configurations": len(records),
                "reached": sum(r["reached"] for r in records),
                "actions": sum(len(r["actions"]) for r in records),
                "attempts": sum(r["attempts"] for r in records),
                **counts,
                "mission_time_s": self.clock_s,
                "episode_sim_time_s": episode_sim,
                "wall_time_s": wall,
                "occluded_attempts": sum("occluded_s" in a for r in records for a in r["actions"]),
                "panel_unknown_attempts": sum(
                    bool(a.get("panel_pose_unknown")) for r in records for a in r["actions"]
                ),
                "resumed_attempts": self.resumed,
            },
        }


def run_mission(
    config: MissionConfig,
    scenario: Scenario | None = None,
    controller: str | None = None,
    progress: Callable[[str], None] | None = None,
    store: EpisodeStore | None = None,
) -> dict:
    """Run a mission and return its log (plain data; :func:`write_mission` saves it).

    With ``store`` every attempt's episode is saved as it ends and taken from there when the
    mission runs again (module docstring: resuming).

    Raises:
        ScenarioError: The mission does not fit its scenario (valve counts, indices), or a
            placement does not fit the tank — before anything runs where it can be checked.
    """
    from scenarios.mission.config import load_base_scenario

    scenario = scenario or load_base_scenario(config)
    for i, conf in enumerate(config.configurations):
        if conf.panel == "place":
            try:
                panel_transform(
                    scenario.world,
                    dataclasses.replace(
                        scenario.panel, wall=conf.wall, offset_m=conf.offset_m, depth_m=conf.depth_m
                    ),
                )
            except ScenarioError as exc:
                where = f"{config.source}: " if config.source else ""
                raise ScenarioError(f"{where}mission.configurations[{i}]: {exc}") from None
    return Mission(config, scenario, controller, progress, store).run()


__all__ = [
    "Mission",
    "MissionWorld",
    "inspection_places",
    "pose_matrix",
    "random_placement",
    "robot_reader",
    "run_mission",
]
