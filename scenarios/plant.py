"""The true plant: MuJoCo physics of the I-AUV in the panel world, its fluid forces and sensors.

One :class:`Plant` per episode. It owns the MuJoCo model and data and hands out only what a real
vehicle's sensors give (:class:`uvms_opt.UvmsState`); ground truth for metrics is a separate,
explicit :class:`Truth`.

**Model mismatch.** The plant is built from its own description (:func:`plant_description`):
the nominal one with scaled damping and added-mass coefficients, a vehicle mass offset (an
untrimmed vehicle: mass changes, displaced volume does not), a displaced-volume scale
(buoyancy) and scaled thruster time constants; each thruster's force can be scaled (its thrust
coefficient) and it has a dead band (a command below it does not spin the propeller).
Controllers keep the nominal description, so their model is not the plant. The runner draws a
:class:`PlantConfig` per episode from the scenario's :class:`MismatchConfig` ranges.

**Physics loop.** Per control period (``control_period_s``) the command is written to the
actuators (thruster forces, clamped by the health-scaled limits; arm joint velocity commands
to the integrated-velocity servos), then ``mj_step`` runs in batches of ``hydro_update_steps``
steps; before each batch the water velocity at the vehicle origin is evaluated and
:class:`robot_model.MujocoHydrodynamics` writes the fluid wrench (damping, added-mass remainder
and Coriolis on the velocity relative to the water), held over the batch. With the default
20 ms batch this zero-order hold is accurate to about 2 % of the fastest fluid time constant of
the vehicle (≈ 0.5 s, quadratic sway damping at 1 m/s); the explicit added-mass remainder stays
stable for any batch length because |Δ| is below a third of the inertia on every axis. The jet's
spatial shape is evaluated at the vehicle once per control period (the vehicle moves < 5 cm in
it, the jet varies over ≥ 0.6 m); its time fluctuation is applied every batch.

**What it exposes.** :meth:`Plant.state` is the *exact* sensed quantities (pose, velocities,
joints, the F/T wrench, the thrusters' forces) for :mod:`scenarios.sensors` to measure, with
their errors, for the robot; :meth:`Plant.truth` is ground truth for the evaluator. MuJoCo's
sensors are computed only on the last physics step of each control period. The F/T wrench is
the one the environment exerts on the tool, at the sensor origin and in the sensor frame,
compensated for the tool's weight (pushing the tool into the valve reads a negative z force,
as in thesis Fig. 5.24): F = −F_mujoco − m_tool g_s, τ = −τ_mujoco − r_com × (m_tool g_s).

**Divergence.** MuJoCo checks positions and velocities before each step and accelerations after
the forward pass (NaN or beyond 1e10); its automatic reset is left on, so a bad state never
reaches the collision stage (MuJoCo 4.1.0's capsule–box collision recurses without end on NaN
positions and kills the process: ``mj_forward`` on a capsule with NaN ``qpos`` above a box is
enough). On a non-finite fluid wrench, or any of those warnings, the period's integration stops,
the state saved at its start is restored and :class:`StepReport` names the cause; the runner ends
the episode as F (``divergence``).

**Target-valve friction.** MuJoCo's dry-friction constraint costs a solver pass at every step
even when nothing touches the handle. The target valve's ``frictionloss`` is therefore switched
on only while the tool tip is within :data:`VALVE_FRICTION_RADIUS_M` of the valve or the robot
touches its handle (checked every batch); elsewhere nothing can turn it. Non-target valves
keep their configured hinge and friction.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from robot_model.conventions import quat_wxyz_to_xyzw
from robot_model.currents import CurrentModel
from robot_model.description import UvmsDescription
from robot_model.external_arms import mounted_arm_joints
from robot_model.mujoco_hydro import MujocoHydrodynamics
from robot_model.task_frames import TargetFrame
from scenarios._fields import check_fields, param
from scenarios.currents import CurrentConfig, CurrentField
from scenarios.errors import ScenarioError
from scenarios.mismatch import NO_MISMATCH, MismatchConfig
from scenarios.world import (
    OCCLUDER_PARKED_M,
    OcclusionConfig,
    PanelConfig,
    World,
    WorldConfig,
    build_world,
    occluder_pose,
    panel_transform,
)
from uvms_opt.types import Command, UvmsState

VALVE_FRICTION_RADIUS_M = 0.5
WARNING_NAMES = {
    mujoco.mjtWarning.mjWARN_BADQACC: "bad qacc (NaN or > 1e10)",
    mujoco.mjtWarning.mjWARN_BADQVEL: "bad qvel (NaN or > 1e10)",
    mujoco.mjtWarning.mjWARN_BADQPOS: "bad qpos (NaN or > 1e10)",
    mujoco.mjtWarning.mjWARN_BADCTRL: "bad ctrl",
    mujoco.mjtWarning.mjWARN_CNSTRFULL: "constraint buffer full",
    mujoco.mjtWarning.mjWARN_CONTACTFULL: "contact buffer full",
    mujoco.mjtWarning.mjWARN_INERTIA: "bad inertia",
}
_MAX_SPEED = 50.0
"""A vehicle or joint speed beyond this [m/s, rad/s] is divergence (10× anything physical)."""


@dataclasses.dataclass(frozen=True)
class PlantConfig:
    """How the true plant differs from the nominal robot (scenario ``[plant]``).

    The scalar scales are the scenario's fixed differences; the per-axis and per-thruster
    tuples (empty: all 1, or 0 for the dead band) are what an episode's draw from ``mismatch``
    adds (:func:`draw_plant`), and may be given in a file too.

    Attributes:
        linear_damping_scale: Plant linear damping / nominal.
        quadratic_damping_scale: Plant quadratic damping / nominal.
        added_mass_scale: Plant added mass / nominal.
        mass_offset_kg: Extra vehicle mass at its centre of gravity, volume unchanged [kg]
            (positive: heavy).
        volume_scale: Plant displaced volume / nominal (buoyancy).
        damping_axis_scale: Per-axis (surge, sway, heave, roll, pitch, yaw) factor on both
            damping terms (6,).
        added_mass_axis_scale: Per-axis factor on the added mass (6,).
        thruster_health: Per-thruster health in [0, 1] in allocation order (empty: all 1):
            the force limits are scaled (a weak or dead thruster).
        thruster_gain: Per-thruster thrust coefficient / nominal.
        thruster_lag_scale: Per-thruster time constant / nominal.
        thruster_dead_band_fraction: Per-thruster dead band, a fraction of its force limit.
        mismatch: The ranges an episode's plant is drawn in (:class:`MismatchConfig`).
    """

    linear_damping_scale: float = param(1.0, lo=0.1, hi=10.0)
    quadratic_damping_scale: float = param(1.0, lo=0.1, hi=10.0)
    added_mass_scale: float = param(1.0, lo=0.1, hi=10.0)
    mass_offset_kg: float = param(0.0, lo=-20.0, hi=20.0, unit="kg")
    volume_scale: float = param(1.0, lo=0.9, hi=1.1)
    damping_axis_scale: tuple[float, ...] = param((), lo=0.1, hi=10.0)
    added_mass_axis_scale: tuple[float, ...] = param((), lo=0.1, hi=10.0)
    thruster_health: tuple[float, ...] = param((), lo=0.0, hi=1.0)
    thruster_gain: tuple[float, ...] = param((), lo=0.2, hi=2.0)
    thruster_lag_scale: tuple[float, ...] = param((), lo=0.1, hi=10.0)
    thruster_dead_band_fraction: tuple[float, ...] = param((), lo=0.0, hi=0.5)
    mismatch: MismatchConfig = dataclasses.field(default_factory=MismatchConfig)

    def __post_init__(self) -> None:
        check_fields(self)
        for name in ("damping_axis_scale", "added_mass_axis_scale"):
            value = getattr(self, name)
            if value and len(value) != 6:
                raise ScenarioError(
                    f"{name} = {list(value)}: expected 6 values (surge, sway, heave, roll, "
                    "pitch, yaw)"
                )


def draw_plant(config: PlantConfig, n_thrusters: int, rng: np.random.Generator) -> PlantConfig:
    """One episode's plant: ``config`` with a draw within its ``mismatch`` ranges applied.

    Per-axis and per-thruster factors multiply those already given; the result's ``mismatch``
    is :data:`NO_MISMATCH` (it is a concrete plant). The draws always consume the generator in
    the same order, so a seed gives the same plant whatever the ranges.
    """
    m = config.mismatch
    u = rng.uniform(-1.0, 1.0, 6 + 6 + 2 + 3 * n_thrusters)

    def times(given: tuple[float, ...], n: int, draw: np.ndarray) -> tuple[float, ...]:
        base = np.asarray(given, dtype=float) if given else np.ones(n)
        return tuple(float(v) for v in base * draw)

    thr = u[14:].reshape(3, n_thrusters)
    dead = np.asarray(config.thruster_dead_band_fraction or [0.0] * n_thrusters, dtype=float)
    return dataclasses.replace(
        config,
        mass_offset_kg=config.mass_offset_kg + m.mass_kg * float(u[12]),
        volume_scale=config.volume_scale * (1.0 + m.volume * float(u[13])),
        damping_axis_scale=times(config.damping_axis_scale, 6, 1.0 + m.damping * u[0:6]),
        added_mass_axis_scale=times(config.added_mass_axis_scale, 6, 1.0 + m.added_mass * u[6:12]),
        thruster_gain=times(config.thruster_gain, n_thrusters, 1.0 + m.thruster_gain * thr[0]),
        thruster_lag_scale=times(
            config.thruster_lag_scale, n_thrusters, 1.0 + m.thruster_lag * thr[1]
        ),
        thruster_dead_band_fraction=tuple(
            float(v) for v in dead + m.thruster_dead_band * 0.5 * (1.0 + thr[2])
        ),
        mismatch=NO_MISMATCH,
    )


def plant_description(nominal: UvmsDescription, config: PlantConfig) -> UvmsDescription:
    """The plant's description: the nominal robot with the configured mismatch applied."""
    veh = nominal.vehicle
    axis_d = config.damping_axis_scale or (1.0,) * 6
    axis_m = config.added_mass_axis_scale or (1.0,) * 6
    scaled = dataclasses.replace(
        veh,
        mass_kg=veh.mass_kg + config.mass_offset_kg,
        displaced_volume_m3=veh.displaced_volume_m3 * config.volume_scale,
        linear_damping=tuple(
            config.linear_damping_scale * a * c
            for a, c in zip(axis_d, veh.linear_damping, strict=True)
        ),
        quadratic_damping=tuple(
            config.quadratic_damping_scale * a * c
            for a, c in zip(axis_d, veh.quadratic_damping, strict=True)
        ),
        added_mass=tuple(
            config.added_mass_scale * a * c for a, c in zip(axis_m, veh.added_mass, strict=True)
        ),
    )
    thrusters = nominal.thrusters
    if config.thruster_lag_scale:
        thrusters = tuple(
            dataclasses.replace(t, time_constant_s=t.time_constant_s * k)
            for t, k in zip(thrusters, config.thruster_lag_scale, strict=True)
        )
    return dataclasses.replace(nominal, vehicle=scaled, thrusters=thrusters)


@dataclasses.dataclass(frozen=True)
class Truth:
    """Ground truth for metrics and outcomes (never given to a controller).

    Attributes:
        t_s: Simulated time [s].
        transform_vehicle_to_world: Vehicle pose (4, 4).
        transform_ee_to_world: V-tool tip pose (4, 4).
        valve_angle_rad: Target valve's turn from its start stop, signed along its turning
            direction (0 for a blocked valve) [rad].
        current_at_vehicle_m_s: Water velocity at the vehicle [m/s] (3,).
    """

    t_s: float
    transform_vehicle_to_world: np.ndarray
    transform_ee_to_world: np.ndarray
    valve_angle_rad: float
    current_at_vehicle_m_s: np.ndarray


@dataclasses.dataclass
class StepReport:
    """What happened in the physics during one control period.

    Attributes:
        peak_contact_force_n: Largest robot–environment contact normal force seen [N].
        peak_contact_pair: Geom names of that contact ("" when none).
        divergence: Why the simulation is no longer trustworthy ("" when fine).
    """

    peak_contact_force_n: float = 0.0
    peak_contact_pair: str = ""
    divergence: str = ""


class Plant:
    """The simulated I-AUV in the panel world for one episode.

    Args:
        nominal: The nominal robot description (what controllers know).
        world: Tank and rates.
        panel: Panel and valves.
        current: Currents: the scenario's ``[current]`` (built into a
            :class:`~scenarios.currents.CurrentField`) or any
            :class:`~robot_model.currents.CurrentModel`, called at the vehicle at every
            hydrodynamic update.
        config: The plant's differences from the nominal robot (a concrete one: its
            ``mismatch`` ranges are not drawn here, see :func:`draw_plant`).
        duration_s: Longest episode to prepare the currents for [s].
        rng: The generator of the currents' random parts.
        occlusion: A plate that hides the panel for set intervals (None: never).
    """

    def __init__(
        self,
        nominal: UvmsDescription,
        world: WorldConfig,
        panel: PanelConfig,
        current: CurrentConfig | CurrentModel,
        config: PlantConfig,
        duration_s: float,
        rng: np.random.Generator,
        occlusion: OcclusionConfig | None = None,
    ) -> None:
        self.config = config
        self.description = plant_description(nominal, config)
        self.world_config = world
        self.n_thr = len(self.description.thrusters)
        self.n_arm = len(mounted_arm_joints(self.description))
        field = (
            CurrentField(
                current,
                panel_transform(world, panel),
                self.description,
                world.timestep_s * world.hydro_update_steps,
                duration_s,
                rng,
            )
            if isinstance(current, CurrentConfig)
            else None
        )
        if field is None and not isinstance(current, CurrentModel):
            raise ScenarioError(
                f"plant current: a CurrentConfig or a CurrentModel (velocity(point, t)), "
                f"got {type(current).__name__}"
            )
        self.current: CurrentModel = field or current
        self._field = field
        self.world: World = build_world(
            self.description,
            world,
            panel,
            jet_nozzle_world=None if field is None else field.nozzle_world,
            jet_direction_world=None if field is None else field.jet_direction_world,
            occlusion=occlusion,
        )
        self.model = self.world.model
        self.data = mujoco.MjData(self.model)
        self.ix = self.world.index
        self.hydro = MujocoHydrodynamics(self.model, self.description)
        self.target: TargetFrame = self.world.target_frame()
        self._set_thrusters(config)
        self._wrist_actuator = int(self.ix.arm_actuators[-1])
        self._wrist_nominal_range = self.model.actuator_forcerange[self._wrist_actuator].copy()
        k = panel.target_valve
        self._valve_qpos = self.ix.valve_qpos[k]
        self._valve_sign = float(panel.valves[k].turn_direction)
        self._valves = _ValveFriction.of_world(self.world)
        self._env_geoms = self.ix.env_geom_mask.tolist()
        self._geom_names = [self.model.geom(g).name or str(g) for g in range(self.model.ngeom)]
        self._pyramidal = self.model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
        self._contact_force = np.zeros(6)
        self._opt = self.model.opt
        self._sensor_bit = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
        self._opt.disableflags |= self._sensor_bit
        self._tool_mass = float(self.model.body_mass[self.ix.tool_body])
        self._tool_com = tuple(self.model.body_ipos[self.ix.tool_body].tolist())
        self._gravity = self.model.opt.gravity.copy()
        self._warnings = self.data.warning.number
        self._warning_kinds = [(int(kind), label) for kind, label in WARNING_NAMES.items()]
        self._ctrl_index = 0
        self._jet_at_vehicle = (0.0, 0.0, 0.0)
        self._state_spec = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
        self._period_start = np.empty(mujoco.mj_stateSize(self.model, self._state_spec))
        self._batch = world.hydro_update_steps
        self._batches = world.control_steps // world.hydro_update_steps
        self._control_period_s = world.control_period_s
        self.steps_taken = 0
        self._occlusion = occlusion if occlusion is not None and occlusion.intervals_s else None
        if self._occlusion is not None:
            self._occluder = int(self.model.body("occluder").mocapid[0])
            self._occluder_pose = occluder_pose(world, panel, self._occlusion)
            self._t0_s = 0.0

    # ----- set-up -------------------------------------------------------------------------
    def _set_thrusters(self, config: PlantConfig) -> None:
        """Health (force limits), thrust coefficient (the force per unit command) and dead band.

        A thruster's force is ``gain × act`` (``act`` the lagged command, within the health-
        scaled limits), clamped at ``gain × health × limit``.
        """
        n, names = self.n_thr, ", ".join(self.description.thruster_names)
        for key in ("thruster_health", "thruster_gain", "thruster_dead_band_fraction"):
            value = getattr(config, key)
            if value and len(value) != n:
                raise ScenarioError(
                    f"plant.{key} = {list(value)!r}: expected {n} values, one per thruster "
                    f"({names})"
                )
        health = config.thruster_health or (1.0,) * n
        gain = config.thruster_gain or (1.0,) * n
        m = self.model
        for a, h, g in zip(self.ix.thruster_actuators, health, gain, strict=True):
            m.actuator_ctrlrange[a] = h * m.actuator_ctrlrange[a]
            m.actuator_actrange[a] = h * m.actuator_actrange[a]
            m.actuator_forcerange[a] = g * h * m.actuator_forcerange[a]
            m.actuator_gainprm[a, 0] = g
        limits = np.array([t.max_force_n for t in self.description.thrusters])
        band = np.asarray(config.thruster_dead_band_fraction or (0.0,) * n, dtype=float)
        self._dead_band_n = (band * limits).tolist() if np.any(band > 0) else None
        self._thruster_act = [int(m.actuator_actadr[a]) for a in self.ix.thruster_actuators]

    def reset(
        self,
        vehicle_position_m: np.ndarray,
        vehicle_quat_wxyz: np.ndarray,
        joint_angles_rad: np.ndarray,
    ) -> None:
        """Place the vehicle (at rest) and the arm (servo references at the joint angles)."""
        d, ix = self.data, self.ix
        mujoco.mj_resetData(self.model, d)
        d.qpos[ix.vehicle_qpos : ix.vehicle_qpos + 3] = vehicle_position_m
        d.qpos[ix.vehicle_qpos + 3 : ix.vehicle_qpos + 7] = vehicle_quat_wxyz
        d.qpos[ix.arm_qpos] = joint_angles_rad
        d.act[ix.arm_act] = joint_angles_rad
        self.model.opt.disableflags &= ~self._sensor_bit
        mujoco.mj_forward(self.model, d)
        self.model.opt.disableflags |= self._sensor_bit
        self.hydro.reset()
        self._ctrl_index = 0
        if self._occlusion is not None:
            self._t0_s = float(d.time)
            self._place_occluder()
        self.steps_taken = 0
        self._update_jet()
        self._valves.update(self.model, self.data.site_xpos[self.ix.ee_site], ())
        self._sense()

    def set_wrist_torque_limit(self, limit_nm: float | None) -> None:
        """Limit the wrist drive's torque (the arm driver's current limit); None restores it."""
        a = self._wrist_actuator
        if limit_nm is None:
            self.model.actuator_forcerange[a] = self._wrist_nominal_range
        else:
            lim = min(float(limit_nm), float(self._wrist_nominal_range[1]))
            self.model.actuator_forcerange[a] = (-lim, lim)

    # ----- the loop -----------------------------------------------------------------------
    def _update_jet(self) -> None:
        field = self._field
        if field is None or field.jet_speed_m_s == 0.0:  # no jet: 0 everywhere
            return
        jet = field.jet_velocity(self.data.xpos[self.ix.vehicle_body])
        self._jet_at_vehicle = (float(jet[0]), float(jet[1]), float(jet[2]))

    def _water_sampler(self):
        """u(b) [m/s], the water at the vehicle for the period's hydrodynamic update b.

        A :class:`CurrentField` by its fast path (the mean jet at the vehicle once per control
        period, the random parts per update); any other model called at the vehicle's position
        and time of each update.
        """
        field, d = self._field, self.data
        if field is None:
            model, body = self.current, self.ix.vehicle_body

            def water(_b: int) -> tuple[float, float, float]:
                return tuple(np.asarray(model.velocity(d.xpos[body], d.time), float).tolist())

            return water
        self._update_jet()
        jx, jy, jz = self._jet_at_vehicle
        k0, last = field.sample_index(d.time), field.n_samples - 1

        def water(b: int) -> tuple[float, float, float]:
            return field.velocity_tuple(min(k0 + b, last), jx, jy, jz)

        return water

    def advance(self, command: Command) -> StepReport:
        """Apply a command and integrate one control period.

        Args:
            command: Thruster forces (n_thr,) and arm joint velocity commands (n_arm,).
        """
        m, d, ix = self.model, self.data, self.ix
        report = StepReport()
        if self._occlusion is not None:
            self._place_occluder()
        thrust = command.thrust_n
        if self._dead_band_n is not None:
            pairs = zip(thrust.tolist(), self._dead_band_n, strict=True)
            thrust = [0.0 if abs(f) < band else f for f, band in pairs]
        d.ctrl[ix.thruster_actuators] = thrust
        d.ctrl[ix.arm_actuators] = command.joint_velocities_rad_s
        water = self._water_sampler()
        last = self._batches - 1
        mujoco.mj_getState(m, d, self._period_start, self._state_spec)
        t0 = d.time
        for b in range(self._batches):
            u = water(b)
            wrench = self.hydro.apply(d, u).tolist()
            if not all(map(math.isfinite, wrench)):
                report.divergence = f"non-finite fluid wrench at t = {d.time:.3f} s"
                break
            if b == last:
                mujoco.mj_step(m, d, nstep=self._batch - 1)
                self._opt.disableflags &= ~self._sensor_bit
                mujoco.mj_step(m, d)
                self._opt.disableflags |= self._sensor_bit
            else:
                mujoco.mj_step(m, d, nstep=self._batch)
            self.steps_taken += self._batch
            if any(self._warnings.tolist()):
                break
            if d.ncon:
                self._scan_contacts(report)
        report.divergence = report.divergence or self._check_divergence(t0)
        self._ctrl_index += 1
        if report.divergence:
            self._restore_period_start()
        else:
            self._sense()
        return report

    def _place_occluder(self) -> None:
        """The occluding plate in front of the panel during its intervals, parked otherwise."""
        d = self.data
        if self._occlusion.active(float(d.time) - self._t0_s):
            position, quat = self._occluder_pose
            d.mocap_pos[self._occluder] = position
            d.mocap_quat[self._occluder] = quat
        else:
            d.mocap_pos[self._occluder] = OCCLUDER_PARKED_M

    def _restore_period_start(self) -> None:
        """Back to the last sane state (MuJoCo may have reset the data to the model's defaults)."""
        m, d = self.model, self.data
        mujoco.mj_setState(m, d, self._period_start, self._state_spec)
        mujoco.mj_forward(m, d)

    def _scan_contacts(self, report: StepReport) -> None:
        """Peak contact normal force of the batch (every contact is robot–environment).

        With pyramidal cones and condim 3 (every geom here) the normal force of a contact is the
        sum of its four pyramid-edge forces; other contacts fall back to ``mj_contactForce``.
        Plain Python: there are only a few contacts, and numpy's per-call cost dominates.
        """
        m, d = self.model, self.data
        n = d.ncon
        contact = d.contact
        geoms = contact.geom[:n].tolist()
        if self._pyramidal and all(dim == 3 for dim in contact.dim[:n].tolist()):
            f = d.efc_force.tolist()
            adr = contact.efc_address[:n].tolist()
            normals = [f[a] + f[a + 1] + f[a + 2] + f[a + 3] for a in adr]
        else:
            normals = []
            for i in range(n):
                mujoco.mj_contactForce(m, d, i, self._contact_force)
                normals.append(float(self._contact_force[0]))
        magnitudes = [abs(f) for f in normals]
        peak = max(magnitudes)
        # As with np.argmax, a NaN anywhere would be the peak, and NaN > x is false.
        if peak > report.peak_contact_force_n and not any(map(math.isnan, magnitudes)):
            g1, g2 = geoms[magnitudes.index(peak)]
            report.peak_contact_pair = f"{self._geom_names[g1]}/{self._geom_names[g2]}"
            report.peak_contact_force_n = peak
        env = self._env_geoms
        touched = [g for pair in geoms for g in pair if env[g]]
        self._valves.update(m, d.site_xpos[self.ix.ee_site], touched)

    def _check_divergence(self, t0_s: float) -> str:
        """Why the period that started at ``t0_s`` is not trustworthy ("" when it is).

        MuJoCo's warnings first: after one, MuJoCo has reset the data, so its time is not the
        period's.
        """
        d = self.data
        if any(self._warnings.tolist()):
            counts = self._warnings
            for kind, label in self._warning_kinds:
                if counts[kind] > 0:
                    return f"MuJoCo warning: {label} in the period from t = {t0_s:.3f} s"
        qvel = d.qvel.tolist()
        if not (all(map(math.isfinite, d.qpos.tolist())) and all(map(math.isfinite, qvel))):
            return f"non-finite state at t = {d.time:.3f} s"
        if max(map(abs, qvel)) > _MAX_SPEED:
            return f"speed above {_MAX_SPEED} m/s or rad/s at t = {d.time:.3f} s"
        return ""

    # ----- sensing --------------------------------------------------------------------------
    def _sense(self) -> None:
        d, ix = self.data, self.ix
        self._valves.update(self.model, d.site_xpos[ix.ee_site], ())
        r_site = d.site_xmat[ix.ft_site].reshape(3, 3)
        g_site = r_site.T @ self._gravity
        weight = self._tool_mass * g_site
        f_mj = d.sensordata[ix.ft_force_adr : ix.ft_force_adr + 3]
        t_mj = d.sensordata[ix.ft_torque_adr : ix.ft_torque_adr + 3]
        # Tool COM in the site frame (the site is the tool body's origin with identity rotation).
        self._ft_force = -f_mj - weight
        cx, cy, cz = self._tool_com
        wx, wy, wz = weight.tolist()
        self._ft_torque = -t_mj - np.array(
            [cy * wz - cz * wy, cz * wx - cx * wz, cx * wy - cy * wx]
        )

    def state(self) -> UvmsState:
        """The exact sensed quantities now (for :mod:`scenarios.sensors`; never for a robot).

        Pose, body velocity over the ground, joints, the tool-weight-compensated F/T wrench and
        the thrusters' actual forces.
        """
        d, ix = self.data, self.ix
        q0 = ix.vehicle_qpos
        rot = d.xmat[ix.vehicle_body].reshape(3, 3)
        v0 = ix.vehicle_qvel
        lin_body = rot.T @ d.qvel[v0 : v0 + 3]
        return UvmsState(
            t_s=float(d.time),
            vehicle_position_m=d.qpos[q0 : q0 + 3].copy(),
            vehicle_quat_xyzw=quat_wxyz_to_xyzw(d.qpos[q0 + 3 : q0 + 7]),
            vehicle_velocity=np.concatenate([lin_body, d.qvel[v0 + 3 : v0 + 6]]),
            joint_angles_rad=d.qpos[ix.arm_qpos].copy(),
            joint_velocities_rad_s=d.qvel[ix.arm_qvel].copy(),
            ft_force_n=self._ft_force,
            ft_torque_nm=self._ft_torque,
            thrust_n=d.actuator_force[ix.thruster_actuators].copy(),
        )

    def thruster_commands_n(self) -> np.ndarray:
        """Each thruster's lagged command (its speed, in nominal force units) (n_thr,) [N].

        What the robot's nominal speed → force map makes of the measured speeds: with a thrust
        coefficient other than nominal, the actual force differs.
        """
        return self.data.act[self._thruster_act].copy()

    def truth(self) -> Truth:
        """Ground truth now (metrics and outcomes only)."""
        d, ix = self.data, self.ix
        tv = np.eye(4)
        tv[:3, :3] = d.xmat[ix.vehicle_body].reshape(3, 3)
        tv[:3, 3] = d.xpos[ix.vehicle_body]
        te = np.eye(4)
        te[:3, :3] = d.site_xmat[ix.ee_site].reshape(3, 3)
        te[:3, 3] = d.site_xpos[ix.ee_site]
        return Truth(
            t_s=float(d.time),
            transform_vehicle_to_world=tv,
            transform_ee_to_world=te,
            valve_angle_rad=self.valve_angle_rad,
            current_at_vehicle_m_s=np.array(self.current_at_vehicle()),
        )

    @property
    def valve_angle_rad(self) -> float:
        """True turn of the target valve from its start stop along its turning direction [rad]."""
        if self._valve_qpos is None:
            return 0.0
        return self._valve_sign * float(self.data.qpos[self._valve_qpos])

    def current_at_vehicle(self) -> tuple[float, float, float]:
        """Water velocity at the vehicle now, world frame [m/s]."""
        if self._field is None:
            u = self.current.velocity(self.data.xpos[self.ix.vehicle_body], self.data.time)
            return tuple(np.asarray(u, float).tolist())
        k = self._field.sample_index(self.data.time)
        jx, jy, jz = self._jet_at_vehicle
        return self._field.velocity_tuple(k, jx, jy, jz)

    @property
    def thrust_limits_n(self) -> tuple[np.ndarray, np.ndarray]:
        """The plant's (lower, upper) thruster forces at full speed (n_thr,).

        Health and thrust coefficient applied: what saturation is measured against.
        """
        r = self.model.actuator_forcerange[self.ix.thruster_actuators]
        return r[:, 0].copy(), r[:, 1].copy()


class _ValveFriction:
    """Switches each valve's dry friction on only while the robot can touch its handle."""

    def __init__(
        self, dofs: list[int], friction: list[float], origins: np.ndarray, handles: list[set[int]]
    ) -> None:
        self.dofs, self.friction, self.origins, self.handles = dofs, friction, origins, handles
        self._origins = [tuple(o) for o in origins.tolist()]
        self.on = [True] * len(dofs)

    @classmethod
    def of_world(cls, world: World) -> _ValveFriction:
        m = world.model
        dofs, friction, origins, handles = [], [], [], []
        for i, qpos in enumerate(world.index.valve_qpos):
            if qpos is None:
                continue
            dof = int(m.joint(f"valve_{i}").dofadr[0])
            dofs.append(dof)
            friction.append(float(m.dof_frictionloss[dof]))
            origins.append(world.target_frame(i).origin)
            handles.append({m.geom(f"valve_{i}_stem").id, m.geom(f"valve_{i}_crossbar").id})
        return cls(dofs, friction, np.array(origins).reshape(-1, 3), handles)

    def update(self, model: mujoco.MjModel, ee_world: np.ndarray, touched_geoms) -> None:
        """Friction on near the tool tip or on contact with the handle, off otherwise."""
        ex, ey, ez = ee_world.tolist()
        radius2 = VALVE_FRICTION_RADIUS_M**2
        for j, (ox, oy, oz) in enumerate(self._origins):
            dx, dy, dz = ox - ex, oy - ey, oz - ez
            near = dx * dx + dy * dy + dz * dz < radius2
            on = near or not self.handles[j].isdisjoint(touched_geoms)
            if on != self.on[j]:
                model.dof_frictionloss[self.dofs[j]] = self.friction[j] if on else 0.0
                self.on[j] = on
