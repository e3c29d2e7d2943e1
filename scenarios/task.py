"""The valve-turning state machine (thesis 5.6, Figs. 5.22 and 5.24).

Stages, each with its own timeout:

0. ``localise`` — hold the start pose until the panel has been detected and the estimate of
   its position is within ``localise_std_m`` (1σ); then the approach reference starts from the
   measured DOFs. With an exact (``truth``) estimate this ends in the first period.
   ``hold`` — for a reference that needs a parameter (a p-DMP, thesis 5.8), keep holding for
   ``current_hold_s``: the onboard current estimator
   (:class:`uvms_opt.estimation.current_estimator.CurrentHold`) compares the mean reported
   thrust force of the last ``current_average_s`` with the stored calm-water hold; the
   estimated force of the water is the parameter the reference is reset with (Fig. 5.30).
1. ``approach`` — follow the approach reference (the DMP or a scripted motion), its phase
   driven by the safety evaluator (``phase_control = "safety"``, thesis 3.4.1, 5.7:
   :class:`uvms_opt.decision.SafetyEvaluator` from the time since the last panel detection,
   the panel's 1σ, the AHRS rate, the tool's distance to the panel and the F/T): it goes on,
   slows, pauses or moves back along the learned path. When it ends
   without contact, a guarded move (``search``) continues the tool along the valve axis at
   ``search_speed_m_s`` for at most ``search_distance_m``.
2. ``contact`` — the F/T sensor's axial force −F_z exceeds ``contact_force_n``: the reference is
   stopped (thesis: "the learning was stopped") and the push force ramps up to ``push_force_n``
   over ``push_ramp_s`` (Fig. 5.24, yellow). From here to the release the reference presses: an
   admittance law moves it along the valve axis by the force error, so that a controller that
   tracks positions pushes with the desired force (see ``_pressing``).
3. ``push`` — constant push (default 15 N) until the measured force, low-passed with the time
   constant ``push_force_filter_s`` (f̄ ← f̄ + (f − f̄) Δt / (τ + Δt)), has stayed within
   ``push_tolerance_n`` for ``push_settle_s`` (orange). The filter is the robot's judgement of a
   settled push, not the world's: with a 10 Hz velocity-commanded arm the contact force rings
   at about 5 Hz, ± 6–8 N (standard deviation, every controller, oracle sensing included), and
   one instantaneous sample per period aliases it; unfiltered, ``hqp`` timed out on pushes whose
   mean was 17 N.
4. ``turn`` — roll the wrist in the valve's turning direction at ``turn_rate_rad_s`` while pushing
   (red). The torque limit τ_lim = ``expected_resistance_nm`` + ``torque_margin_nm`` (thesis:
   0.5 N m above the resistance the valve is expected to have; the task never reads the valve's
   true resistance) is enforced twice, as on the real arm: the wrist drive's torque is limited
   to τ_lim and the roll rate is reduced linearly over the last 30 % below it,
   ω = ω_turn · clip((τ_lim − τ_r) / (0.3 τ_lim), 0, 1), with τ_r ≥ 0 the measured torque that
   resists the roll direction. "At the limit" means τ_r ≥ ``limit_fraction`` τ_lim. The turn is
   complete when the wrist has rolled ≥ ``complete_angle_deg`` and is stalled at the limit (the
   end stop): at the limit while rolling less than ``stall_rotation_deg`` for ``end_stop_s``
   (friction of the V on the panel face can hold the torque near the limit while the wrist still
   turns the handle, slowly, towards its stop), or has rolled ``travel_deg`` +
   ``overtravel_deg`` in all (the V holds the crossbar with play: the wrist rolls 15–20° before
   the handle moves, so the safeguard must exceed the travel by more than that). The valve is
   **blocked** when the torque has been at the limit for ``blocked_time_s`` while the wrist
   rolled less than ``blocked_rotation_deg`` — and only with evidence that the tool is seated on
   the handle all that time: the axial force between half and twice the push force, the tool's
   tilt off the valve axis (its pitch and yaw DOFs) below ``seated_tilt_deg`` (beyond ~10° the
   0.069 m deep V rides off the 0.01 m crossbar, an estimate), and the tip within
   ``seated_across_m`` of the valve axis across the handle (the V centres itself on the crossbar
   when pushed: what remains is the estimate's error, ~1 cm) and ``seated_along_m`` along it
   (the 0.11 m crossbar carries the V up to ±0.05 m). A stalled turn with the tool not seated is
   not a blocked valve: the task re-seats (back to the push, at most ``reseat_attempts``
   times), then fails naming what was off.
5. ``release`` — stop pushing, back the tool and the vehicle off along the valve axis by
   ``backoff_distance_m`` (green); the drive's torque limit is restored once clear.

The target frame is the robot's current estimate, given every period: a re-detection that moves
it moves the references stored in it (contact, search and release poses are target-frame DOFs).

Failures the task itself detects (the runner adds collision, divergence, controller errors and
leaving the water): the panel not localised in time, stage timeouts, lost contact (axial force
below ``lost_contact_force_n`` for ``lost_contact_time_s`` once the push has settled: see
``_lost_contact``) and joint limits
(a bounded arm joint within ``joint_limit_margin_deg`` of a limit for ``joint_limit_time_s``).
"""

from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from robot_model.conventions import wrap_angle
from robot_model.task_frames import DOF_NAMES, TargetFrame, thesis_dofs
from scenarios._fields import check_fields, param
from scenarios.errors import ScenarioError
from scenarios.references import ReferenceSource
from uvms_opt.decision.safety_evaluator import SafetyEvaluator, SafetyInputs
from uvms_opt.dofs import DofMeasurement
from uvms_opt.estimation.current_estimator import CurrentHold
from uvms_opt.types import Preview, Reference, ReferenceMode, UvmsState

_EE_Z = DOF_NAMES.index("ee_z")
_AUV_Z = DOF_NAMES.index("auv_z")
_EE_ROLL = DOF_NAMES.index("ee_roll")
_EE_X, _EE_Y = DOF_NAMES.index("ee_x"), DOF_NAMES.index("ee_y")
_EE_TILT = [DOF_NAMES.index("ee_pitch"), DOF_NAMES.index("ee_yaw")]
_SEATED = [_EE_X, _EE_Y, *_EE_TILT]
_ALL = np.ones(len(DOF_NAMES), dtype=bool)


class Stage(enum.IntEnum):
    """Stages of the task (the integer is logged; ``LOCALISE`` comes first, numbered last)."""

    APPROACH = 0
    SEARCH = 1
    CONTACT = 2
    PUSH = 3
    TURN = 4
    RELEASE = 5
    DONE = 6
    LOCALISE = 7
    HOLD = 8


_HANDLERS = {
    Stage.LOCALISE: "_localise",
    Stage.HOLD: "_hold",
    Stage.APPROACH: "_approach",
    Stage.SEARCH: "_search",
    Stage.CONTACT: "_contact",
    Stage.PUSH: "_push",
    Stage.TURN: "_turn",
    Stage.RELEASE: "_release",
}
"""The method that handles each stage."""


@dataclasses.dataclass(frozen=True)
class TaskConfig:
    """Parameters of the valve-turning task (scenario ``[task]``)."""

    localise_std_m: float = param(0.05, lo=0.001, hi=5.0, unit="m")
    localise_timeout_s: float = param(20.0, lo=0.1, hi=600.0, unit="s")
    expected_resistance_nm: float = param(0.5, lo=0.0, hi=20.0, unit="N m")
    current_hold_s: float = param(12.0, lo=1.0, hi=120.0, unit="s")
    current_average_s: float = param(8.0, lo=0.5, hi=120.0, unit="s")
    phase_control: str = param("safety", choices=("safety", "none"))
    contact_force_n: float = param(4.0, lo=0.5, hi=50.0, unit="N")
    push_force_n: float = param(15.0, lo=1.0, hi=60.0, unit="N")
    push_ramp_s: float = param(1.0, lo=0.0, hi=10.0, unit="s")
    push_tolerance_n: float = param(4.0, lo=0.1, hi=30.0, unit="N")
    push_settle_s: float = param(1.0, lo=0.0, hi=10.0, unit="s")
    push_force_filter_s: float = param(0.5, lo=0.0, hi=10.0, unit="s")
    admittance_m_s_n: float = param(0.001, lo=0.0, hi=0.05, unit="m/(s N)")
    admittance_speed_m_s: float = param(0.02, lo=0.001, hi=0.2, unit="m/s")
    press_depth_m: float = param(0.08, lo=0.0, hi=0.5, unit="m")
    torque_margin_nm: float = param(0.5, lo=0.05, hi=10.0, unit="N m")
    turn_rate_rad_s: float = param(0.3, lo=0.01, hi=1.0, unit="rad/s")
    limit_fraction: float = param(0.85, lo=0.3, hi=1.0)
    complete_angle_deg: float = param(80.0, lo=5.0, hi=180.0, unit="deg")
    end_stop_s: float = param(0.5, lo=0.1, hi=10.0, unit="s")
    stall_rotation_deg: float = param(1.0, lo=0.05, hi=10.0, unit="deg")
    overtravel_deg: float = param(35.0, lo=0.0, hi=180.0, unit="deg")
    blocked_time_s: float = param(3.0, lo=0.2, hi=30.0, unit="s")
    blocked_rotation_deg: float = param(3.0, lo=0.1, hi=45.0, unit="deg")
    seated_tilt_deg: float = param(10.0, lo=0.5, hi=45.0, unit="deg")
    seated_across_m: float = param(0.025, lo=0.001, hi=0.2, unit="m")
    seated_along_m: float = param(0.045, lo=0.001, hi=0.2, unit="m")
    reseat_attempts: int = param(2, lo=0, hi=10)
    lost_contact_force_n: float = param(1.0, lo=0.0, hi=20.0, unit="N")
    lost_contact_time_s: float = param(1.0, lo=0.1, hi=10.0, unit="s")
    backoff_distance_m: float = param(0.3, lo=0.05, hi=2.0, unit="m")
    backoff_speed_m_s: float = param(0.05, lo=0.005, hi=0.5, unit="m/s")
    search_distance_m: float = param(0.15, lo=0.0, hi=1.0, unit="m")
    search_speed_m_s: float = param(0.02, lo=0.001, hi=0.2, unit="m/s")
    joint_limit_margin_deg: float = param(0.5, lo=0.0, hi=10.0, unit="deg")
    joint_limit_time_s: float = param(1.0, lo=0.0, hi=10.0, unit="s")
    damage_force_n: float = param(150.0, lo=10.0, hi=5000.0, unit="N")
    success_angle_deg: float = param(85.0, lo=1.0, hi=180.0, unit="deg")
    approach_timeout_s: float = param(150.0, lo=1.0, hi=3600.0, unit="s")
    contact_timeout_s: float = param(10.0, lo=0.5, hi=600.0, unit="s")
    push_timeout_s: float = param(15.0, lo=0.5, hi=600.0, unit="s")
    turn_timeout_s: float = param(40.0, lo=0.5, hi=600.0, unit="s")
    release_timeout_s: float = param(20.0, lo=0.5, hi=600.0, unit="s")
    episode_timeout_s: float = param(300.0, lo=1.0, hi=7200.0, unit="s")

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass(frozen=True)
class TaskStep:
    """The task's output for one control period.

    Attributes:
        reference: What the controller should do.
        wrist_torque_limit_nm: Torque limit of the wrist drive (None: nominal).
        stage: The stage the reference belongs to.
        failure: Why the task failed ("" while it has not); the episode ends with F.
        finished: The task ended (released after a turn or a blocked report, or failed).
    """

    reference: Reference
    wrist_torque_limit_nm: float | None
    stage: Stage
    failure: str = ""
    finished: bool = False


class ValveTurningTask:
    """The state machine of one valve-turning attempt.

    Args:
        config: Task parameters.
        source: The approach reference.
        target: The target valve frame as estimated at the start (updated by :meth:`step`).
        turn_direction: +1/−1, the valve's opening direction about its z axis (the drawing).
        joint_lower_rad: Lower limits of the arm joints (NaN for continuous ones).
        joint_upper_rad: Upper limits.
        travel_deg: The valve's travel between its stops [deg].
        preview_horizon_s: Attach the approach reference's preview over this horizon to every
            approach reference (0: none; predictive controllers ask for it).
        allocation_matrix: The nominal thruster allocation (6, n_thr), for the current hold.
        calm_hold: The stored calm-water hold (``HoldForce``) a p-DMP's parameter is
            measured against (None: the reference needs none).
    """

    def __init__(
        self,
        config: TaskConfig,
        source: ReferenceSource,
        target: TargetFrame,
        turn_direction: int,
        joint_lower_rad: np.ndarray,
        joint_upper_rad: np.ndarray,
        travel_deg: float = 90.0,
        preview_horizon_s: float = 0.0,
        allocation_matrix: np.ndarray | None = None,
        calm_hold=None,
    ) -> None:
        self.config = config
        self.source = source
        self.target = target
        # The tool's z axis points into the panel (−z_valve): the wrist rolls the opposite way.
        self.roll_sign = -float(turn_direction)
        self.torque_limit_nm = config.expected_resistance_nm + config.torque_margin_nm
        self.travel_rad = math.radians(travel_deg)
        self.preview_horizon_s = float(preview_horizon_s)
        if source.needs_parameter and (calm_hold is None or allocation_matrix is None):
            raise ScenarioError(
                "the approach reference needs a parameter (a p-DMP): the task needs the "
                "calm-water hold and the allocation matrix to estimate the current"
            )
        self.allocation_matrix, self.calm_hold = allocation_matrix, calm_hold
        self.current_estimate = None
        self.safety = SafetyEvaluator() if config.phase_control == "safety" else None
        self.phase_e = 1.0
        self._last_detection_s = -math.inf
        self.lower = np.asarray(joint_lower_rad, dtype=float)
        self.upper = np.asarray(joint_upper_rad, dtype=float)
        self._bounded_limits = [
            (j, lo, hi)
            for j, (lo, hi) in enumerate(zip(self.lower.tolist(), self.upper.tolist(), strict=True))
            if math.isfinite(lo)
        ]
        self.stage = Stage.APPROACH
        self.reseats = 0
        self._mask = _ALL
        self.stage_times_s: dict[str, float] = {}
        self.blocked = False
        self.contact_dofs: np.ndarray | None = None
        self.approach_end_dofs: np.ndarray | None = None
        self._last_ref: tuple | None = None

    # ----- helpers ------------------------------------------------------------------------
    def _enter(self, stage: Stage, t_s: float) -> None:
        self.stage = stage
        self._axial_mean: float | None = None  # the push's low-passed force (``_push``)
        self.stage_times_s.setdefault(stage.name.lower(), t_s)
        self._stage_start = t_s

    def _reference(
        self,
        t_s: float,
        dofs: np.ndarray,
        rates: np.ndarray | None = None,
        acc: np.ndarray | None = None,
        mask: np.ndarray | None = None,
        mode: ReferenceMode = ReferenceMode.TRACKING,
        push: float = 0.0,
        preview: Preview | None = None,
    ) -> Reference:
        zeros = np.zeros(len(DOF_NAMES))
        return Reference(
            t_s=t_s,
            target=self.target,
            dofs=dofs,
            dof_rates=zeros if rates is None else rates,
            dof_accelerations=zeros if acc is None else acc,
            mask=self._mask if mask is None else mask,
            mode=mode,
            push_force_n=push,
            preview=preview,
        )

    def _held(self, condition: bool, t_s: float, name: str) -> float:
        """How long ``condition`` has held continuously (per named timer) [s]."""
        timers = self._timers
        if not condition:
            timers.pop(name, None)
            return 0.0
        start = timers.setdefault(name, t_s)
        return t_s - start

    # ----- API ----------------------------------------------------------------------------
    def reset(self, meas: DofMeasurement, t_s: float) -> None:
        """Start the attempt (localising first) from the measured DOFs."""
        self._timers: dict[str, float] = {}
        self.stage_times_s = {}
        self.blocked = False
        self.reseats = 0
        self._mask = _ALL
        self.t0_s = t_s
        self._hold_world = (
            meas.transform_vehicle_to_world.copy(),
            meas.transform_ee_to_world.copy(),
        )
        self._enter(Stage.LOCALISE, t_s)

    def step(
        self,
        state: UvmsState,
        meas: DofMeasurement,
        dt_s: float,
        target: TargetFrame | None = None,
        panel_std_m: float = 0.0,
        panel_updated: bool = True,
    ) -> TaskStep:
        """Advance the state machine with the latest estimate and give the next reference.

        Args:
            state: The state estimate.
            meas: Its DOFs relative to ``target``.
            dt_s: Control period [s].
            target: The current target-frame estimate (None: keep the last).
            panel_std_m: 1σ of the panel position estimate (largest axis) [m].
            panel_updated: A panel detection was used this period.
        """
        if target is not None:
            self.target = target
        self._panel_std_m = float(panel_std_m)
        if panel_updated:
            self._last_detection_s = state.t_s
        cfg, t = self.config, state.t_s
        axial = float(-state.ft_force_n[2])
        failure = self._check_joint_limits(state, t)
        if not failure and t - self.t0_s > cfg.episode_timeout_s:
            stage = self.stage.name.lower()
            failure = f"timeout: episode longer than {cfg.episode_timeout_s} s in {stage}"
        if failure:
            return self._fail(failure, t, meas)

        if self.stage in (Stage.APPROACH, Stage.SEARCH) and axial >= cfg.contact_force_n:
            self.approach_end_dofs = meas.dofs.copy()
            self.contact_dofs = meas.dofs.copy()
            self._press_m = 0.0
            self._push_settled = False
            self._enter(Stage.CONTACT, t)
        handler = getattr(self, _HANDLERS[self.stage])
        return handler(state, meas, t, dt_s, axial)

    def _fail(self, reason: str, t_s: float, meas: DofMeasurement) -> TaskStep:
        ref = self._reference(t_s, meas.dofs)
        return TaskStep(ref, None, self.stage, failure=reason, finished=True)

    def _timeout(self, t_s: float, limit_s: float) -> bool:
        return t_s - self._stage_start > limit_s

    def _check_joint_limits(self, state: UvmsState, t_s: float) -> str:
        cfg = self.config
        q = state.joint_angles_rad.tolist()
        margin = math.radians(cfg.joint_limit_margin_deg)
        near = [
            j for j, lo, hi in self._bounded_limits if q[j] - lo <= margin or hi - q[j] <= margin
        ]
        held = self._held(bool(near), t_s, "joint_limit")
        if held >= cfg.joint_limit_time_s and near:
            j = near[0]
            return (
                f"joint limit: arm joint {j} at {math.degrees(q[j]):.1f}° within "
                f"{cfg.joint_limit_margin_deg}° of its limit for {held:.1f} s"
            )
        return ""

    # ----- stages -------------------------------------------------------------------------
    def _localise(self, state, meas, t, dt, axial) -> TaskStep:
        cfg = self.config
        if self._panel_std_m <= cfg.localise_std_m:
            if self.source.needs_parameter:
                self._current_hold = CurrentHold(
                    self.allocation_matrix, cfg.current_hold_s, cfg.current_average_s
                )
                self._enter(Stage.HOLD, t)
                return self._hold(state, meas, t, dt, axial)
            self.source.reset(meas.dofs, meas.rates)
            self._enter(Stage.APPROACH, t)
            return self._approach(state, meas, t, dt, axial)
        if self._timeout(t, cfg.localise_timeout_s):
            return self._fail(
                f"panel not localised: position 1σ {self._panel_std_m:.3f} m > "
                f"{cfg.localise_std_m} m after localise_timeout_s = {cfg.localise_timeout_s} s",
                t,
                meas,
            )
        return self._hold_pose(t, Stage.LOCALISE)

    def _hold_pose(self, t: float, stage: Stage) -> TaskStep:
        """Hold the start pose in the world, whatever the target estimate does meanwhile."""
        vehicle, tool = self._hold_world
        ref = self._reference(t, thesis_dofs(vehicle, tool, self.target), mask=_ALL)
        return TaskStep(ref, None, stage)

    def _hold(self, state, meas, t, dt, axial) -> TaskStep:
        hold = self._current_hold
        hold.update(t, self.target.rotation, state.vehicle_rotation, state.thrust_n)
        if hold.done:
            self.current_estimate = hold.estimate(self.calm_hold)
            self.source.reset(meas.dofs, meas.rates, parameter=self.current_estimate.force_n)
            self._enter(Stage.APPROACH, t)
            return self._approach(state, meas, t, dt, axial)
        return self._hold_pose(t, Stage.HOLD)

    def _phase(self, state, meas, t, axial) -> float:
        """The safety evaluator's phase command e (1 without one)."""
        if self.safety is None:
            return 1.0
        decision = self.safety.evaluate(
            SafetyInputs(
                time_since_detection_s=t - self._last_detection_s,
                navigation_std_m=self._panel_std_m,
                angular_rate_rad_s=float(np.linalg.norm(state.vehicle_velocity[3:])),
                tool_distance_m=max(0.0, float(meas.dofs[_EE_Z])),
                axial_force_n=abs(axial),
            )
        )
        return decision.e

    def _approach(self, state, meas, t, dt, axial) -> TaskStep:
        cfg = self.config
        if self._timeout(t, cfg.approach_timeout_s):
            return self._fail(
                f"timeout: no contact within approach_timeout_s = {cfg.approach_timeout_s} s",
                t,
                meas,
            )
        if self.source.finished:
            self.approach_end_dofs = meas.dofs.copy()
            self._search_start = (self._last_ref[0] if self._last_ref else meas.dofs).copy()
            self._enter(Stage.SEARCH, t)
            return self._search(state, meas, t, dt, axial)
        self.phase_e = self._phase(state, meas, t, axial)
        pos, vel, acc, mask = self.source.step(meas.dofs, meas.rates, dt, e=self.phase_e)
        # The stages after the approach command the DOFs the approach did (the learned ones).
        self._mask = mask
        self._last_ref = (pos, vel)
        preview = None
        if self.preview_horizon_s > 0:
            ahead = self.source.preview(meas.dofs, meas.rates, self.preview_horizon_s, dt)
            preview = Preview(t + ahead.t_s, ahead.dofs, ahead.dof_rates)
        ref = self._reference(t, pos, vel, acc, mask, self.source.mode, preview=preview)
        return TaskStep(ref, None, Stage.APPROACH)

    def _search(self, state, meas, t, dt, axial) -> TaskStep:
        cfg = self.config
        travelled = cfg.search_speed_m_s * (t - self._stage_start + dt)
        if travelled > cfg.search_distance_m + 1e-9:
            return self._fail(
                f"timeout: no contact after the reference ended and a {cfg.search_distance_m} m "
                "guarded move along the valve axis",
                t,
                meas,
            )
        dofs = self._search_start.copy()
        dofs[_EE_Z] -= travelled
        dofs[_AUV_Z] -= travelled
        rates = np.zeros(len(DOF_NAMES))
        rates[_EE_Z] = rates[_AUV_Z] = -cfg.search_speed_m_s
        return TaskStep(self._reference(t, dofs, rates), None, Stage.SEARCH)

    def _pressing(
        self, meas: DofMeasurement, axial: float, push_n: float, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Contact reference with the admittance law that makes any controller push.

        Holding the contact pose would leave a position-controlled robot at the threshold
        force, so the reference advances into the panel along the valve axis (tool and vehicle
        together, as the thesis's vehicle pushed, 5.6) while the measured axial force is below
        the desired one and backs off above it:
        ż_ref = −clip(k_a (F_des − F_z), ±v_max), the total advance within [−2 cm, press depth].

        The DOFs the handle constrains once the V is on it (``ee_x``, ``ee_y``, ``ee_pitch``,
        ``ee_yaw``) follow the measurement instead of holding their values at contact: the V
        centres itself on the crossbar when pushed, so the tool's true place across the handle
        is set by the contact, while the estimate of it carries the estimator's centimetre
        error and drifts with it. Holding the contact values would make the controller push
        the tool sideways by that drift, off the 0.01 m crossbar; following the measurement
        leaves those DOFs compliant (only the reference's zero rate damps them), the handle
        holds them, and the push acts along the valve axis only. The seated test
        (:meth:`_unseated`) still checks them against the handle.
        """
        cfg = self.config
        speed = cfg.admittance_m_s_n * (push_n - axial)
        speed = min(max(speed, -cfg.admittance_speed_m_s), cfg.admittance_speed_m_s)
        advance = min(max(self._press_m + speed * dt, -0.02), cfg.press_depth_m)
        speed = (advance - self._press_m) / dt if dt > 0 else 0.0
        self._press_m = advance
        dofs = self.contact_dofs.copy()
        dofs[_SEATED] = meas.dofs[_SEATED]
        dofs[_EE_Z] -= advance
        dofs[_AUV_Z] -= advance
        rates = np.zeros(len(DOF_NAMES))
        rates[_EE_Z] = rates[_AUV_Z] = -speed
        return dofs, rates

    def _contact(self, state, meas, t, dt, axial) -> TaskStep:
        cfg = self.config
        if self._timeout(t, cfg.contact_timeout_s):
            return self._fail(
                f"timeout: contact not confirmed within {cfg.contact_timeout_s} s", t, meas
            )
        ramp = (
            1.0
            if cfg.push_ramp_s <= 0
            else min(1.0, (t - self._stage_start + dt) / cfg.push_ramp_s)
        )
        if ramp >= 1.0:
            self._enter(Stage.PUSH, t)
        dofs, rates = self._pressing(meas, axial, ramp * cfg.push_force_n, dt)
        ref = self._reference(t, dofs, rates, push=ramp * cfg.push_force_n)
        return TaskStep(ref, None, Stage.CONTACT)

    def _lost_contact(self, axial: float, t: float) -> str:
        """The lost-contact failure ("" while the contact holds).

        Counted once the push has settled (the turn, and a re-seat's push after it): only then
        is the contact established. Contact is detected at the first touch of the V on the
        crossbar, which need not be the seat: with the estimator's centimetre errors the first
        touch can be a flank of the 0.069 m deep V, after which the V slides onto the crossbar
        at almost no axial force (in realistic ``calm`` episodes the force fell to ~0 N while
        the tool went some 4 cm deeper before the push built up, 2-3 s at the pressing
        reference's ``admittance_speed_m_s``, with a transient at the first touch that can
        pass through the push band). That is the tool seating, not losing the handle; a push
        that never settles, the handle missed, is the push timeout.
        """
        cfg = self.config
        held = self._held(
            self._push_settled and axial < cfg.lost_contact_force_n, t, "lost_contact"
        )
        if held >= cfg.lost_contact_time_s:
            return (
                f"lost contact: axial force {axial:.1f} N below {cfg.lost_contact_force_n} N for "
                f"{held:.1f} s in {self.stage.name.lower()}"
            )
        return ""

    def _push(self, state, meas, t, dt, axial) -> TaskStep:
        cfg = self.config
        lost = self._lost_contact(axial, t)
        if lost:
            return self._fail(lost, t, meas)
        if self._timeout(t, cfg.push_timeout_s):
            return self._fail(
                f"timeout: push force not within ±{cfg.push_tolerance_n} N of "
                f"{cfg.push_force_n} N within {cfg.push_timeout_s} s (last {axial:.1f} N)",
                t,
                meas,
            )
        mean = axial if self._axial_mean is None else self._axial_mean
        self._axial_mean = mean + (axial - mean) * dt / (cfg.push_force_filter_s + dt)
        settled = self._held(
            abs(self._axial_mean - cfg.push_force_n) <= cfg.push_tolerance_n, t, "push"
        )
        if settled >= cfg.push_settle_s:
            self._enter(Stage.TURN, t)
            self._push_settled = True  # the contact is established (see _lost_contact)
            if self.reseats == 0:  # a re-seat resumes the turn: the roll counts from the first
                self._roll_start = float(state.joint_angles_rad[-1])
                self._roll_ref = float(meas.dofs[_EE_ROLL])
            self._window = None
            self._stall = (
                self.roll_sign * float(wrap_angle(state.joint_angles_rad[-1] - self._roll_start)),
                t,
            )
        dofs, rates = self._pressing(meas, axial, cfg.push_force_n, dt)
        ref = self._reference(t, dofs, rates, push=cfg.push_force_n)
        return TaskStep(ref, None, self.stage)

    def _turn(self, state, meas, t, dt, axial) -> TaskStep:
        cfg = self.config
        lost = self._lost_contact(axial, t)
        if lost:
            return self._fail(lost, t, meas)
        if self._timeout(t, cfg.turn_timeout_s):
            return self._fail(
                f"timeout: valve turn not finished within {cfg.turn_timeout_s} s", t, meas
            )
        wrist = float(state.joint_angles_rad[-1])
        rolled = self.roll_sign * float(wrap_angle(wrist - self._roll_start))
        # The torque that resists the turn (the handle on the tool, against the roll direction);
        # a servo wound up the other way (e.g. during the push) must not read as resistance.
        torque = max(0.0, -self.roll_sign * float(state.ft_torque_nm[2]))
        limit = self.torque_limit_nm
        at_limit = torque >= cfg.limit_fraction * limit
        at_limit_s = self._held(at_limit, t, "at_limit")
        if at_limit and self._window is None:
            self._window = rolled
        elif not at_limit:
            self._window = None
        # Stalled: the roll has stayed within stall_rotation_deg of where it was at the limit.
        if not at_limit or rolled - self._stall[0] > math.radians(cfg.stall_rotation_deg):
            self._stall = (rolled, t)
        stalled_s = t - self._stall[1]
        done = rolled >= self.travel_rad + math.radians(cfg.overtravel_deg) or (
            rolled >= math.radians(cfg.complete_angle_deg)
            and min(at_limit_s, stalled_s) >= cfg.end_stop_s
        )
        unseated = self._unseated(axial, meas)
        seated_s = self._held(at_limit and not unseated, t, "seated")
        stuck = (
            not done
            and at_limit_s >= cfg.blocked_time_s
            and self._window is not None
            and rolled - self._window < math.radians(cfg.blocked_rotation_deg)
        )
        if stuck and seated_s >= cfg.blocked_time_s:
            self.blocked = True
            done = True
        elif stuck and unseated:
            if self.reseats >= cfg.reseat_attempts:
                return self._fail(
                    f"not seated: stalled at the torque limit with the tool off the handle "
                    f"({unseated}) after {self.reseats} re-seats",
                    t,
                    meas,
                )
            self.reseats += 1
            self._timers.pop("push", None)
            self._enter(Stage.PUSH, t)
            dofs, rates = self._pressing(meas, axial, cfg.push_force_n, dt)
            return TaskStep(
                self._reference(t, dofs, rates, push=cfg.push_force_n), limit, Stage.PUSH
            )
        if done:
            self._enter(Stage.RELEASE, t)
            self._release_start = meas.dofs.copy()
            return self._release(state, meas, t, dt, axial)
        scale = min(max((limit - torque) / (0.3 * limit), 0.0), 1.0)
        rate = self.roll_sign * cfg.turn_rate_rad_s * scale
        self._roll_ref = float(wrap_angle(self._roll_ref + rate * dt))
        dofs, rates = self._pressing(meas, axial, cfg.push_force_n, dt)
        dofs[_EE_ROLL] = self._roll_ref
        rates[_EE_ROLL] = rate
        ref = self._reference(t, dofs, rates, push=cfg.push_force_n)
        return TaskStep(ref, limit, Stage.TURN)

    def _unseated(self, axial: float, meas: DofMeasurement) -> str:
        """What keeps the tool from being seated on the handle ("" when it is seated)."""
        cfg = self.config
        push = cfg.push_force_n
        if not 0.5 * push <= axial <= 2.0 * push:
            return f"axial force {axial:.1f} N, not within {0.5 * push:g}–{2.0 * push:g} N"
        tilt = math.degrees(max(abs(float(meas.dofs[j])) for j in _EE_TILT))
        if tilt > cfg.seated_tilt_deg:
            return f"tool tilted {tilt:.1f}° off the valve axis (> {cfg.seated_tilt_deg}°)"
        # The handle runs along (−sin θ, cos θ) in the target frame's (x, y).
        x, y = float(meas.dofs[_EE_X]), float(meas.dofs[_EE_Y])
        theta = self.target.handle_angle_rad
        along = -math.sin(theta) * x + math.cos(theta) * y
        across = math.cos(theta) * x + math.sin(theta) * y
        if abs(across) > cfg.seated_across_m or abs(along) > cfg.seated_along_m:
            return (
                f"tool tip {across * 100:.1f} cm across and {along * 100:.1f} cm along the "
                f"handle from the valve axis (limits {cfg.seated_across_m * 100:g} and "
                f"{cfg.seated_along_m * 100:g} cm)"
            )
        return ""

    def _release(self, state, meas, t, dt, axial) -> TaskStep:
        cfg = self.config
        if self._timeout(t, cfg.release_timeout_s):
            return self._fail(
                f"timeout: release not finished within {cfg.release_timeout_s} s", t, meas
            )
        backed = min(cfg.backoff_speed_m_s * (t - self._stage_start + dt), cfg.backoff_distance_m)
        dofs = self._release_start.copy()
        dofs[_EE_Z] += backed
        dofs[_AUV_Z] += backed
        rates = np.zeros(len(DOF_NAMES))
        if backed < cfg.backoff_distance_m:
            rates[_EE_Z] = rates[_AUV_Z] = cfg.backoff_speed_m_s
        clear = meas.dofs[_EE_Z] - self._release_start[_EE_Z] >= 0.9 * cfg.backoff_distance_m
        if clear and axial < cfg.lost_contact_force_n:
            self._enter(Stage.DONE, t)
            return TaskStep(self._reference(t, dofs), None, Stage.DONE, finished=True)
        # The drive keeps its torque limit until the tool is clear of the handle: restoring it
        # while engaged would let the wound-up wrist servo twist the (possibly blocked) handle.
        return TaskStep(self._reference(t, dofs, rates), self.torque_limit_nm, Stage.RELEASE)
