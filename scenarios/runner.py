"""The episode runner: one valve-turning attempt from a scenario, a controller and a seed.

``run_episode`` composes the world — the plant (:mod:`scenarios.plant`) drawn from the scenario's
mismatch ranges, and the robot's sensors (:mod:`scenarios.sensors`) — and the robot — the
onboard estimator (:mod:`uvms_opt.estimation`), the reference source (:mod:`scenarios.references`),
the task state machine (:mod:`scenarios.task`) and a controller from the registry
(:func:`uvms_opt.make_controller`) — and returns an :class:`EpisodeResult` with the outcome (S, B
or F with a reason) and the metrics.

**What the robot knows.** The robot side is built from the nominal robot, the panel's drawing,
the task settings and the mission's prior on the panel pose; each control period it gets only
the sensors' readings (:class:`uvms_opt.readings.SensorReadings`). The state, the target frame
and the F/T the task and the controller use are the estimator's. Truth (the plant's state, the
true target, the current, the valves' resistance) is read only by the evaluator here: outcomes,
the Table 5.2 errors and the log's ``true_*`` columns. It never raises inside the loop: a
controller error, a bad command, a collision above the damage limit, a MuJoCo instability or
the vehicle leaving the water ends the episode as F with that reason, and the log up to that
point is kept. Bad input (scenario, controller name or parameters) raises
:class:`ScenarioError` before the episode starts.

Determinism: one ``numpy.random.SeedSequence(seed)`` is split into independent generators for
the start pose, the currents, the sensors, the jet power, the plant's mismatch draw and the
panel prior; nothing reads the wall clock except the ``wall_time_s`` metric.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from robot_model.conventions import matrix_to_quat_xyzw, quat_xyzw_to_wxyz
from robot_model.description import UvmsDescription
from robot_model.errors import UvmsError
from robot_model.pinocchio_model import UvmsModel
from robot_model.task_frames import TargetFrame, homogeneous, thesis_dofs, vehicle_pose_from_dofs
from robot_model.thrusters import allocation_matrix
from scenarios.controller_dmp import scenario_for_controller
from scenarios.currents import band_range
from scenarios.errors import ScenarioError
from scenarios.logs import EpisodeLog, write_json
from scenarios.plant import Plant, draw_plant
from scenarios.references import ReferenceSource, ScriptedApproach, reference_from_config
from scenarios.scenario import Scenario, check_robot, load_scenario
from scenarios.sensors.suite import SensorSuite
from scenarios.task import Stage, ValveTurningTask
from scenarios.world import panel_geometry, valve_base_angle_rad
from uvms_opt.budget import wall_clock_deadlines
from uvms_opt.capabilities import ThrusterHealthAware, preview_horizon_s
from uvms_opt.dofs import DofObserver
from uvms_opt.estimation.current_estimator import HoldForce
from uvms_opt.estimation.onboard import (
    ExactEstimator,
    FilteredEstimator,
    NavigationStart,
    PanelPrior,
)
from uvms_opt.readings import panel_observation
from uvms_opt.registry import make_controller
from uvms_opt.types import Command, CommandStatus, Controller

_STATUS_CODE = {s: i for i, s in enumerate(CommandStatus)}
_IN_CONTACT = frozenset({Stage.CONTACT, Stage.PUSH, Stage.TURN, Stage.RELEASE})
"""Stages in which the tool is on the valve (the estimator stops using the camera)."""


@dataclasses.dataclass(frozen=True)
class EpisodeMetrics:
    """What an episode achieved (Table 5.2 distances, saturation, margins, forces, timing).

    Attributes:
        ee_distance_to_demo_end_m: Tool tip distance to the average demonstration's end when
            the approach ended (contact or end of the reference) [m] (thesis Table 5.2).
        vehicle_distance_to_demo_end_m: Same for the vehicle origin [m].
        stage_times_s: Time each stage was entered, from the episode start [s].
        peak_thruster_saturation: Largest |f_i| / f_max,i of the achieved thrusts.
        mean_thruster_saturation: Mean over control periods of max_i |f_i| / f_max,i.
        joint_limit_margins_rad: Smallest distance of each arm joint to its limits (NaN for
            the continuous wrist) [rad].
        peak_contact_force_n: Largest robot–environment contact normal force [N].
        peak_contact_pair: The geoms of that contact.
        mean_push_force_n: Mean axial F/T force during the push and turn stages [N].
        peak_wrist_torque_nm: Largest |τ_z| at the F/T sensor during the turn [N m].
        valve_angle_deg: Largest turn of the target valve from its start stop [deg].
        final_valve_angle_deg: Its turn at the end [deg].
        jet_power_percent: The perturbation jet's power in this episode [%].
        sim_time_s: Simulated time [s].
        wall_time_s: Wall-clock time of the loop [s].
        real_time_factor: sim_time_s / wall_time_s.
        physics_steps: Number of ``mj_step`` calls' steps.
        target_valve_blocked: The target valve is seized (the evaluator's truth).
        success_angle_deg: The turn an S needs [deg].
    """

    ee_distance_to_demo_end_m: float
    vehicle_distance_to_demo_end_m: float
    stage_times_s: dict[str, float]
    peak_thruster_saturation: float
    mean_thruster_saturation: float
    joint_limit_margins_rad: tuple[float, ...]
    peak_contact_force_n: float
    peak_contact_pair: str
    mean_push_force_n: float
    peak_wrist_torque_nm: float
    valve_angle_deg: float
    final_valve_angle_deg: float
    jet_power_percent: float
    sim_time_s: float
    wall_time_s: float
    real_time_factor: float
    physics_steps: int
    target_valve_blocked: bool = False
    success_angle_deg: float = 85.0


@dataclasses.dataclass(frozen=True)
class EpisodeResult:
    """The outcome of one episode.

    Attributes:
        scenario: Scenario name.
        seed: The seed.
        controller: Controller name.
        outcome: ``"S"`` (turned ≥ success angle and released), ``"B"`` (reported blocked and
            released) or ``"F"`` (failed).
        reason: Why (always set; for F the failure reason).
        metrics: The metrics.
        log: The time series (``None`` if not kept).
        files: Files written (log, summary).
    """

    scenario: str
    seed: int
    controller: str
    outcome: str
    reason: str
    metrics: EpisodeMetrics
    log: EpisodeLog | None = None
    files: tuple[str, ...] = ()

    def summary(self) -> dict[str, Any]:
        """Plain-data summary (the summary JSON)."""
        return {
            "scenario": self.scenario,
            "seed": self.seed,
            "controller": self.controller,
            "outcome": self.outcome,
            "reason": self.reason,
            "metrics": dataclasses.asdict(self.metrics),
        }


def _rng_streams(seed: int) -> tuple[np.random.Generator, ...]:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ScenarioError(f"seed = {seed!r}: must be a non-negative integer")
    # Streams 0-3 (start, currents, sensors, jet power) are those of the earlier four-stream
    # runner: a seed keeps its start pose, currents and jet power.
    return tuple(np.random.default_rng(s) for s in np.random.SeedSequence(int(seed)).spawn(6))


def _draw(rng: np.random.Generator, mean: np.ndarray, spread: np.ndarray, kind: str) -> np.ndarray:
    if kind == "normal":
        return mean + np.clip(rng.standard_normal(mean.shape), -3.0, 3.0) * spread
    return mean + rng.uniform(-1.0, 1.0, mean.shape) * spread


def start_pose(
    scenario: Scenario, target: TargetFrame, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Draw the start: vehicle position, quaternion (w, x, y, z) and arm joint angles [rad]."""
    s = scenario.start
    vehicle = _draw(
        rng, np.asarray(s.vehicle_dofs), np.asarray(s.vehicle_half_range), s.distribution
    )
    vehicle[3] = math.radians(vehicle[3])
    joints = _draw(
        rng, np.asarray(s.joint_angles_deg), np.asarray(s.joint_half_range_deg), s.distribution
    )
    pose = vehicle_pose_from_dofs(vehicle, target)
    quat = quat_xyzw_to_wxyz(matrix_to_quat_xyzw(pose[:3, :3]))
    return pose[:3, 3], quat, np.radians(joints)


def _with_power(scenario: Scenario, rng: np.random.Generator) -> Scenario:
    band = scenario.current.power_band
    if not band:
        return scenario
    lo, hi = band_range(band)
    power = float(rng.uniform(lo, hi))
    jet = dataclasses.replace(scenario.current.jet, power_percent=power)
    current = dataclasses.replace(scenario.current, jet=jet, power_band="")
    return dataclasses.replace(scenario, current=current)


def build_reference(scenario: Scenario, dt_s: float) -> ReferenceSource:
    """The scenario's approach reference: its DMP (grouped or parametric), else the scripted one."""
    if scenario.dmp is None:
        return ScriptedApproach(scenario.approach.goal_dofs(), scenario.approach.duration_s)
    return reference_from_config(scenario.dmp, scenario.resolve, dt_s, scenario.source)


def calm_hold(scenario: Scenario) -> HoldForce | None:
    """The stored calm-water hold a p-DMP's parameter is measured against (thesis 5.8).

    The robot's own record from an earlier calm dive: the first strategy's set keeps it
    (``manifest.json``'s ``calm_force_n``, measured by the pilot at the strategy's start).
    None for a reference that needs no parameter.
    """
    dmp_config = scenario.dmp
    if dmp_config is None or dmp_config.kind != "parametric":
        return None
    from scenarios.demos import load_manifest

    folder = scenario.resolve(dmp_config.strategies[0].demonstrations)
    manifest = load_manifest(folder if folder.is_dir() else folder.parent)
    if "calm_force_n" not in manifest:
        raise ScenarioError(f"{folder}: its manifest.json has no calm_force_n (the calm hold)")
    return HoldForce(np.asarray(manifest["calm_force_n"], dtype=float))


class _Outcome(Exception):
    """Internal: ends the loop with an outcome."""

    def __init__(self, outcome: str, reason: str) -> None:
        super().__init__(reason)
        self.outcome, self.reason = outcome, reason


def run_episode(
    scenario: Scenario | str | os.PathLike,
    controller: str | Controller | None = None,
    seed: int = 0,
    *,
    reference: ReferenceSource | None = None,
    controller_params: dict | None = None,
    description: UvmsDescription | None = None,
    log_dir: str | os.PathLike | None = None,
    keep_log: bool = True,
) -> EpisodeResult:
    """Run one valve-turning episode.

    Args:
        scenario: A :class:`Scenario` or the path of a scenario TOML file.
        controller: A registered controller name, a controller instance, or None for the
            scenario's ``[controller]``.
        seed: The episode seed (start pose, currents, sensors, jet power in a band, the plant's
            mismatch draw, the panel prior).
        reference: An approach reference to use instead of the scenario's (DMP or scripted).
            Without it the scenario's ``[dmp]`` is learned with the controller's own DOF groups
            when it declares them (:func:`scenarios.controller_dmp.scenario_for_controller`;
            ``tpik``: the tool's six DOFs), and the log's scenario records that DMP.
        controller_params: Parameters for a controller given by name (default: the scenario's
            when the name matches it).
        description: The nominal robot (default: the scenario's ``[robot]``, the reference
            GIRONA 500 + ECA ARM 5E Micro unless it says otherwise).
        log_dir: Folder for ``<scenario>_seed<seed>.npz/.csv`` and ``..._summary.json``.
        keep_log: Keep the time series in the result.
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario, description)
    nominal = description or scenario.robot.description()
    check_robot(scenario, nominal)
    rng_start, rng_current, rng_sensors, rng_power, rng_plant, rng_prior = _rng_streams(seed)
    scenario = _with_power(scenario, rng_power)
    uvms = UvmsModel(nominal)
    world, task_cfg = scenario.world, scenario.task
    dt = world.control_period_s
    duration = task_cfg.episode_timeout_s + 2 * dt
    plant_config = draw_plant(scenario.plant, len(nominal.thrusters), rng_plant)
    plant = Plant(
        nominal,
        world,
        scenario.panel,
        scenario.current,
        plant_config,
        duration,
        rng_current,
        occlusion=scenario.occlusion,
    )
    ctrl = _make_controller(scenario, controller, controller_params, uvms, dt)
    if reference is None:
        # The controller's own DMP (tpik: the tool's six DOFs), from the scenario's demonstrations.
        scenario = scenario_for_controller(scenario, ctrl)
    source = reference or build_reference(scenario, dt)
    health = scenario.plant.thruster_health
    if health and isinstance(ctrl, ThrusterHealthAware):
        # The vehicle's fault detection tells the controller which thrusters are degraded.
        ctrl.set_thruster_health(health)
    position, quat, joints = start_pose(scenario, plant.target, rng_start)
    plant.reset(position, quat, joints)
    sensors = SensorSuite(plant, scenario.sensing, rng_sensors)
    estimator = _make_estimator(scenario, uvms, plant, rng_prior, sensors.intrinsics)
    valve = scenario.panel.valves[scenario.panel.target_valve]
    task = ValveTurningTask(
        task_cfg,
        source,
        estimator.prior_target,
        valve.turn_direction,
        np.where(uvms.arm_bounded, uvms.arm_lower_rad, np.nan),
        np.where(uvms.arm_bounded, uvms.arm_upper_rad, np.nan),
        valve.travel_deg,
        preview_horizon_s=preview_horizon_s(ctrl),
        allocation_matrix=allocation_matrix(nominal.thrusters),
        calm_hold=calm_hold(scenario) if source.needs_parameter else None,
    )
    observer = DofObserver.shared(uvms)
    n_rows = math.ceil(duration / dt) + 1
    log = EpisodeLog(n_rows, uvms.arm_joint_names, nominal.thruster_names)
    loop = _Loop(scenario, plant, sensors, estimator, task, ctrl, observer, log, source)
    wall0 = time.perf_counter()
    with wall_clock_deadlines(False):  # an outcome must not depend on the machine's load
        outcome, reason = loop.run()
    wall = time.perf_counter() - wall0
    metrics = loop.metrics(wall)
    result = EpisodeResult(scenario.name, int(seed), str(ctrl.name), outcome, reason, metrics, log)
    if log_dir is not None:
        result = _write(result, scenario, log_dir)
    if not keep_log:
        result = dataclasses.replace(result, log=None)
    return result


def _make_estimator(
    scenario: Scenario,
    uvms: UvmsModel,
    plant: Plant,
    rng: np.random.Generator,
    intrinsics,
) -> ExactEstimator | FilteredEstimator:
    """The robot's estimator, handed what the mission knew before the attempt.

    That knowledge is the world's doing, drawn around the truth from the episode's seed (exact in
    ``truth`` sensing): the prior on the panel pose (a survey before the episode) and the
    navigation state at the start (the filter has run since the dive: its position is off by
    ``start_position_std_m``). The robot's camera is calibrated: it knows ``intrinsics``.
    """
    sensing, panel = scenario.sensing, scenario.panel
    exact = sensing.mode == "truth"
    true_panel = plant.world.transform_panel_to_world
    offset = rng.standard_normal(6)
    if exact:
        prior_pose = true_panel
    else:
        rotation = _rotation_from_vector(sensing.prior_rotation_std_rad * offset[3:])
        prior_pose = homogeneous(
            rotation @ true_panel[:3, :3],
            true_panel[:3, 3] + sensing.prior_position_std_m * offset[:3],
        )
    prior = PanelPrior(
        transform_panel_to_world=prior_pose,
        position_std_m=0.0 if exact else sensing.prior_position_std_m,
        rotation_std_rad=0.0 if exact else sensing.prior_rotation_std_rad,
        handle_angles_rad=tuple(valve_base_angle_rad(v) for v in panel.valves),
    )
    drawing, valve, freeze = (
        panel_geometry(panel),
        panel.target_valve,
        sensing.camera.handle_search_distance_m,
    )
    if exact:
        return ExactEstimator(uvms, drawing, valve, prior, freeze)
    start = NavigationStart(
        t_s=float(plant.data.time),
        position_world_m=plant.state().vehicle_position_m
        + sensing.start_position_std_m * rng.standard_normal(3),
        position_std_m=sensing.start_position_std_m,
    )
    detector = _robot_detector(drawing, valve, intrinsics) if sensing.mode == "rendered" else None
    return FilteredEstimator(
        uvms,
        drawing,
        valve,
        prior,
        start,
        freeze,
        detector,
        thrust_aided=sensing.thrust_aided_navigation,
    )


def _robot_detector(geometry, target_valve: int, intrinsics):
    """The robot's vision on a camera frame (``rendered`` sensing), as the estimator calls it."""
    from uvms_opt.perception.panel_detector import PanelDetector

    detector = PanelDetector(intrinsics, geometry)

    def detect(image_bgr, t_s: float, handle_search: bool):
        found = detector.detect(image_bgr, find_handles=(target_valve,) if handle_search else False)
        return panel_observation(found, t_s)

    return detect


def _rotation_from_vector(rotvec: np.ndarray) -> np.ndarray:
    """exp([r]×): the rotation of a rotation vector."""
    import pinocchio as pin

    return pin.exp3(np.asarray(rotvec, dtype=float))


def _make_controller(
    scenario: Scenario,
    controller: str | Controller | None,
    params: dict | None,
    uvms: UvmsModel,
    dt_s: float,
) -> Controller:
    if controller is not None and not isinstance(controller, str):
        return controller
    name = controller or scenario.controller.name
    if params is None and name == scenario.controller.name:
        params = scenario.controller.params
    try:
        return make_controller(name, params or {}, model=uvms, dt_s=dt_s)
    except UvmsError as exc:
        where = f"{scenario.source}: " if scenario.source else ""
        raise ScenarioError(f"{where}controller {name!r}: {exc}") from None


def _write(result: EpisodeResult, scenario: Scenario, log_dir: str | os.PathLike) -> EpisodeResult:
    folder = Path(log_dir)
    stem = f"{scenario.name}_seed{result.seed}"
    files = result.log.save(folder, stem) if result.log is not None else []
    summary = result.summary()
    summary["scenario_config"] = scenario.to_dict()
    summary["columns"] = result.log.columns if result.log is not None else []
    files.append(write_json(folder / f"{stem}_summary.json", summary))
    return dataclasses.replace(result, files=tuple(str(f) for f in files))


class _Loop:
    """The control loop of one episode and its running metrics (the evaluator's, from truth)."""

    def __init__(
        self, scenario, plant, sensors, estimator, task, controller, observer, log, source
    ) -> None:
        self.scenario, self.plant, self.sensors, self.estimator = (
            scenario,
            plant,
            sensors,
            estimator,
        )
        self.task, self.controller, self.observer, self.log = task, controller, observer, log
        self.source = source
        self.true_target = plant.target
        self.dt = scenario.world.control_period_s
        lo, hi = plant.thrust_limits_n
        self._thrust_scale = np.where(
            np.maximum(hi, -lo) > 0, 1.0 / np.maximum(np.maximum(hi, -lo), 1e-12), 0.0
        )
        self._sat_peak = 0.0
        self._sat_sum = 0.0
        self._n = 0
        uvms = observer.uvms
        self._bounded_limits = [
            (j, float(uvms.arm_lower_rad[j]), float(uvms.arm_upper_rad[j]))
            for j in np.flatnonzero(uvms.arm_bounded).tolist()
        ]
        self._margins = [math.inf] * uvms.n_arm
        self._peak_contact = 0.0
        self._peak_pair = ""
        self._push_sum = 0.0
        self._push_n = 0
        self._peak_torque = 0.0
        self._valve_peak = 0.0
        self._approach_end: tuple[np.ndarray, np.ndarray] | None = None
        self._t0 = 0.0

    def _estimate(self):
        """The robot's turn to sense: readings in, the estimate out (nothing else crosses)."""
        return self.estimator.update(self.sensors.read(), self.task.stage in _IN_CONTACT)

    def run(self) -> tuple[str, str]:
        plant, task = self.plant, self.task
        est = self._estimate()
        self._t0 = est.state.t_s
        task.reset(self.observer.measure(est.state, est.target), est.state.t_s)
        self.controller.reset(est.state)
        limit: float | None = None
        try:
            while True:
                state = est.state
                meas = self.observer.measure(state, est.target)
                panel_std = float(np.max(est.panel_position_std_m))
                step = task.step(state, meas, self.dt, est.target, panel_std, est.panel_updated)
                self._track_approach(step.stage)
                if step.failure:
                    raise _Outcome("F", step.failure)
                if step.finished:
                    raise _Outcome(*self._judge())
                command = self._command(state, step.reference)
                if step.wrist_torque_limit_nm != limit:
                    limit = step.wrist_torque_limit_nm
                    plant.set_wrist_torque_limit(limit)
                self._record(est, meas, step, command)
                report = plant.advance(command)
                self._mark_contact(report.peak_contact_force_n)
                if report.peak_contact_force_n > self._peak_contact:
                    self._peak_contact = report.peak_contact_force_n
                    self._peak_pair = report.peak_contact_pair
                if report.divergence:
                    raise _Outcome("F", f"divergence: {report.divergence}")
                damage = self.scenario.task.damage_force_n
                if report.peak_contact_force_n > damage:
                    raise _Outcome(
                        "F",
                        f"collision: contact force {report.peak_contact_force_n:.0f} N "
                        f"({report.peak_contact_pair}) above the damage limit {damage:g} N",
                    )
                z = float(plant.data.xpos[plant.ix.vehicle_body][2])
                if z > 0.0:
                    raise _Outcome(
                        "F", f"left the water: vehicle at z = {z:.2f} m above the surface"
                    )
                est = self._estimate()
        except _Outcome as end:
            self._track_approach(Stage.DONE)
            return end.outcome, end.reason

    def _command(self, state, reference) -> Command:
        try:
            command = self.controller.step(state, reference)
        except Exception as exc:  # any controller failure is a recorded outcome
            raise _Outcome("F", f"controller error: {type(exc).__name__}: {exc}") from None
        if not isinstance(command, Command):
            raise _Outcome(
                "F", f"controller error: step returned {type(command).__name__}, not Command"
            )
        n_thr, n_arm = self.plant.n_thr, self.plant.n_arm
        if command.thrust_n.shape != (n_thr,) or command.joint_velocities_rad_s.shape != (n_arm,):
            raise _Outcome(
                "F",
                f"controller error: command shapes thrust {command.thrust_n.shape}, joints "
                f"{command.joint_velocities_rad_s.shape}; expected ({n_thr},) and ({n_arm},)",
            )
        return command

    def _judge(self) -> tuple[str, str]:
        task = self.task
        angle = math.degrees(self._valve_peak)
        if task.blocked:
            return "B", (
                f"blocked: torque at the {task.torque_limit_nm:.2f} N m limit without rotation "
                f"for {task.config.blocked_time_s} s; released (valve turned {angle:.1f}°)"
            )
        need = task.config.success_angle_deg
        if angle >= need:
            return "S", f"turned {angle:.1f}° (≥ {need}°) and released"
        return "F", f"not turned: valve turned only {angle:.1f}° (< {need}°) before release"

    def _track_approach(self, stage: Stage) -> None:
        if self._approach_end is None and stage not in (
            Stage.LOCALISE,
            Stage.APPROACH,
            Stage.SEARCH,
        ):
            truth = self.plant.truth()
            dofs = thesis_dofs(
                truth.transform_vehicle_to_world, truth.transform_ee_to_world, self.true_target
            )
            self._approach_end = (dofs, self.source.goal_dofs)

    def _record(self, est, meas, step, command) -> None:
        """One log row: the robot's estimate, its references and commands, and the truth."""
        plant, row, sl = self.plant, self.log.row(), self.log.slices
        state = est.state
        exact = plant.state()
        truth = plant.truth()
        row[0] = state.t_s - self._t0
        row[1] = int(step.stage)
        row[sl["vehicle_position_m"]] = state.vehicle_position_m
        row[sl["vehicle_quat_xyzw"]] = state.vehicle_quat_xyzw
        row[sl["vehicle_velocity"]] = state.vehicle_velocity
        row[sl["joint_angles_rad"]] = state.joint_angles_rad
        row[sl["joint_velocities_rad_s"]] = state.joint_velocities_rad_s
        row[sl["ft_force_n"]] = state.ft_force_n
        row[sl["ft_torque_nm"]] = state.ft_torque_nm
        row[sl["thrust_n"]] = state.thrust_n
        row[sl["dofs"]] = meas.dofs
        ref = step.reference
        row[sl["reference_dofs"]] = ref.dofs
        row[sl["reference_dof_rates"]] = ref.dof_rates
        row[sl["push_force_n"]] = ref.push_force_n
        row[sl["phase_e"]] = self.task.phase_e
        row[sl["command_thrust_n"]] = command.thrust_n
        row[sl["command_joint_velocities_rad_s"]] = command.joint_velocities_rad_s
        row[sl["command_status"]] = _STATUS_CODE.get(command.status, -1)
        row[sl["estimated_target_position_m"]] = est.target.origin
        row[sl["position_std_m"]] = est.position_std_m
        row[sl["panel_position_std_m"]] = est.panel_position_std_m
        row[sl["panel_updated"]] = float(est.panel_updated)
        row[sl["panel_nis"]] = est.panel_nis
        row[sl["true_vehicle_position_m"]] = truth.transform_vehicle_to_world[:3, 3]
        row[sl["true_vehicle_quat_xyzw"]] = exact.vehicle_quat_xyzw
        row[sl["true_ee_position_m"]] = truth.transform_ee_to_world[:3, 3]
        row[sl["true_joint_angles_rad"]] = exact.joint_angles_rad
        row[sl["true_ft_force_n"]] = exact.ft_force_n
        row[sl["true_thrust_n"]] = exact.thrust_n
        row[sl["true_dofs"]] = thesis_dofs(
            truth.transform_vehicle_to_world, truth.transform_ee_to_world, self.true_target
        )
        row[sl["true_target_position_m"]] = self.true_target.origin
        angle = plant.valve_angle_rad
        row[sl["true_valve_angle_rad"]] = angle
        row[sl["current_at_vehicle_m_s"]] = truth.current_at_vehicle_m_s
        row[sl["peak_contact_force_n"]] = 0.0
        self.log.commit()
        # running metrics, from the truth (plain floats: a handful of values per control period)
        sat = float((np.abs(exact.thrust_n) * self._thrust_scale).max())
        self._sat_peak = max(self._sat_peak, sat)
        self._sat_sum += sat
        self._n += 1
        q, margins = exact.joint_angles_rad.tolist(), self._margins
        for j, lo, hi in self._bounded_limits:
            margins[j] = min(margins[j], q[j] - lo, hi - q[j])
        if step.stage in (Stage.PUSH, Stage.TURN):
            self._push_sum += float(-exact.ft_force_n[2])
            self._push_n += 1
        if step.stage is Stage.TURN:
            self._peak_torque = max(self._peak_torque, abs(float(exact.ft_torque_nm[2])))
        self._valve_peak = max(self._valve_peak, angle)

    def _mark_contact(self, peak_n: float) -> None:
        """The period's peak contact force, into the row recorded before it."""
        self.log.data[self.log.n - 1, self.log.slices["peak_contact_force_n"]] = peak_n

    def metrics(self, wall_s: float) -> EpisodeMetrics:
        plant = self.plant
        ee_dist = veh_dist = math.nan
        if self._approach_end is not None:
            dofs, goal = self._approach_end
            ee_dist = _distance(dofs[4:7], goal[4:7])
            veh_dist = _distance(dofs[0:3], goal[0:3])
        sim = float(plant.data.time) - self._t0
        margins = tuple(m if math.isfinite(m) else math.nan for m in self._margins)
        return EpisodeMetrics(
            ee_distance_to_demo_end_m=ee_dist,
            vehicle_distance_to_demo_end_m=veh_dist,
            stage_times_s={k: v - self._t0 for k, v in self.task.stage_times_s.items()},
            peak_thruster_saturation=self._sat_peak,
            mean_thruster_saturation=self._sat_sum / self._n if self._n else 0.0,
            joint_limit_margins_rad=margins,
            peak_contact_force_n=self._peak_contact,
            peak_contact_pair=self._peak_pair,
            mean_push_force_n=self._push_sum / self._push_n if self._push_n else math.nan,
            peak_wrist_torque_nm=self._peak_torque,
            valve_angle_deg=math.degrees(self._valve_peak),
            final_valve_angle_deg=math.degrees(plant.valve_angle_rad),
            jet_power_percent=self.scenario.current.jet.power_percent,
            sim_time_s=sim,
            wall_time_s=wall_s,
            real_time_factor=sim / wall_s if wall_s > 0 else math.inf,
            physics_steps=plant.steps_taken,
            target_valve_blocked=bool(
                self.scenario.panel.valves[self.scenario.panel.target_valve].blocked
            ),
            success_angle_deg=self.scenario.task.success_angle_deg,
        )


def _distance(a: np.ndarray, b: np.ndarray) -> float:
    known = np.isfinite(b)
    if not np.any(known):
        return math.nan
    return float(np.linalg.norm((a - b)[known]))


__all__ = ["EpisodeMetrics", "EpisodeResult", "build_reference", "run_episode", "start_pose"]
