"""The onboard estimator: sensor readings → the state and target-frame estimates the robot acts on.

Each control period the estimator takes :class:`~uvms_opt.readings.SensorReadings` and gives an
:class:`OnboardEstimate`: the vehicle state as a :class:`~uvms_opt.types.UvmsState` (position
and linear velocity from the navigation filter, attitude and angular rate from the AHRS, joints
from the encoders, the F/T and the thrusters' feedback as they read) and the **estimated**
target frame the DMP learns and executes in: the panel pose (the filter's landmark) composed
with the a-priori panel drawing (:class:`uvms_opt.perception.PanelGeometry`) and the
target valve's last measured handle angle. As in the thesis (4.3.4), the handle angle is no
longer taken from the camera once the tool is within ``handle_freeze_distance_m`` of the valve
(the tool occludes it); the panel pose keeps updating, so a re-detection after an occlusion
moves the target frame (thesis 5.7). Once the tool is in contact with the valve the camera's
detections are not used at all and the panel pose is held: the contact, not the camera,
then locates the valve, and millimetre jumps of the target at every frame would press the
tool into the rigid handle. The held pose is not fixed in the world, though: it moves with the
vehicle's position fixes (depth, USBL). Those fixes correct where the vehicle is believed to
be, not where it is relative to the panel, which the camera measured: in the EKF-SLAM the
panel landmark is correlated with the vehicle and would move with it. A panel held still in
the world while a 0.15 m USBL fix moves the vehicle's estimate would shift the tool's DOFs in
the target frame by the correction, and the controller would move the tool off the handle to
"correct" an error that is not there.

Before the first detection the target comes from the mission's prior on the panel pose.

:class:`ExactEstimator` is the ``truth``-sensing pass-through (exact readings every period);
:class:`FilteredEstimator` runs the EKF-SLAM of :mod:`uvms_opt.estimation.navigation`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from robot_model.conventions import quat_xyzw_to_matrix
from robot_model.pinocchio_model import UvmsModel, camera_placement
from robot_model.task_frames import TargetFrame, homogeneous
from uvms_opt.dofs import DofObserver
from uvms_opt.errors import ControllerError
from uvms_opt.perception.panel_geometry import PanelGeometry
from uvms_opt.readings import PanelObservation, SensorReadings
from uvms_opt.types import UvmsState

DVL_OUTAGE_S = 0.5
"""No DVL velocity for this long (2.5 pings at 5 Hz): the thrust's acceleration aids the filter."""


@dataclasses.dataclass(frozen=True)
class OnboardEstimate:
    """What the robot believes after one control period.

    Attributes:
        state: The vehicle + arm state estimate.
        target: The estimated target valve frame.
        panel_seen: The panel has been detected at least once.
        panel_updated: A panel detection was used this period.
        position_std_m: 1σ of the vehicle position estimate per world axis (3,) [m].
        panel_position_std_m: 1σ of the panel position estimate (3,) [m] (the prior's before
            the first detection).
        panel_nis: Normalised innovation squared of this period's panel update (NaN: none).
    """

    state: UvmsState
    target: TargetFrame
    panel_seen: bool
    panel_updated: bool
    position_std_m: np.ndarray
    panel_position_std_m: np.ndarray
    panel_nis: float = math.nan


@dataclasses.dataclass(frozen=True)
class PanelPrior:
    """The mission's prior on the panel pose (from the map of an earlier inspection).

    Attributes:
        transform_panel_to_world: Prior pose (4, 4).
        position_std_m: Its position 1σ [m].
        rotation_std_rad: Its orientation 1σ [rad].
        handle_angles_rad: The handles' expected angles (one per valve) [rad].
    """

    transform_panel_to_world: np.ndarray
    position_std_m: float
    rotation_std_rad: float
    handle_angles_rad: tuple[float, ...]


class _TargetKeeper:
    """The target frame from the panel pose, the drawing and the frozen-or-live handle angle."""

    def __init__(
        self,
        uvms: UvmsModel,
        drawing: PanelGeometry,
        target_valve: int,
        prior: PanelPrior,
        handle_freeze_distance_m: float,
    ) -> None:
        if len(prior.handle_angles_rad) != drawing.n_valves:
            raise ControllerError(
                f"panel prior: {len(prior.handle_angles_rad)} handle angles for the drawing's "
                f"{drawing.n_valves} valves"
            )
        self.drawing, self.target_valve = drawing, int(target_valve)
        drawing.valve_centre_in_panel(self.target_valve)  # validates the index
        self.freeze_distance_m = float(handle_freeze_distance_m)
        self.handle_angle_rad = float(prior.handle_angles_rad[self.target_valve])
        self.observer = DofObserver.shared(uvms)  # the loop measures the same (state, frame)
        self._tool_distance_m = math.inf

    def update_handle(self, panel: PanelObservation | None, state: UvmsState, target: TargetFrame):
        """Take the target valve's measured handle angle unless the tool is near the valve."""
        tool = self.observer.measure(state, target).transform_ee_to_world[:3, 3]
        self._tool_distance_m = float(np.linalg.norm(tool - target.origin))
        if panel is None or not panel.handle_angles_rad:
            return
        angle = panel.handle_angles_rad[self.target_valve]
        if not math.isfinite(angle) or self._tool_distance_m < self.freeze_distance_m:
            return
        self.handle_angle_rad = angle

    def handle_search_allowed(self) -> bool:
        """Whether the handle's angle is still read (the tool was not near the valve)."""
        return self._tool_distance_m >= self.freeze_distance_m

    def target(self, transform_panel_to_world: np.ndarray) -> TargetFrame:
        return self.drawing.target_frame(
            transform_panel_to_world, self.target_valve, self.handle_angle_rad
        )


class ExactEstimator:
    """``truth`` sensing: exact readings every period, taken as they are (ablations).

    Args:
        uvms: The robot's (nominal) model.
        drawing: The panel drawing.
        target_valve: Index of the valve to turn.
        prior: The mission's prior on the panel (used until the first detection).
        handle_freeze_distance_m: Tool-to-valve distance below which the handle angle is kept.
    """

    def __init__(
        self,
        uvms: UvmsModel,
        drawing: PanelGeometry,
        target_valve: int,
        prior: PanelPrior,
        handle_freeze_distance_m: float = 0.3,
    ) -> None:
        self._keeper = _TargetKeeper(uvms, drawing, target_valve, prior, handle_freeze_distance_m)
        self._camera_in_body = camera_placement(uvms.description).homogeneous
        self._panel_to_world = np.asarray(prior.transform_panel_to_world, dtype=float)
        self._prior_std = np.full(3, prior.position_std_m)
        self._seen = False
        self.prior_target = self._keeper.target(self._panel_to_world)

    def update(self, readings: SensorReadings, in_contact: bool = False) -> OnboardEstimate:
        """The estimate from this period's readings (every sensor must have read).

        ``in_contact`` is accepted for the estimators' common interface: exact readings need no
        care in contact.
        """
        r = readings
        if r.attitude is None or r.velocity is None or r.position is None:
            raise ControllerError(
                "exact estimator: truth sensing gives attitude, velocity and position every period"
            )
        state = UvmsState(
            t_s=r.t_s,
            vehicle_position_m=r.position.position_world_m,
            vehicle_quat_xyzw=r.attitude.quat_xyzw,
            vehicle_velocity=np.concatenate(
                [r.velocity.velocity_body_m_s, r.attitude.angular_velocity_body_rad_s]
            ),
            joint_angles_rad=r.arm.joint_angles_rad,
            joint_velocities_rad_s=r.arm.joint_velocities_rad_s,
            ft_force_n=r.wrench.force_n,
            ft_torque_nm=r.wrench.torque_nm,
            thrust_n=r.thrusters.thrust_n,
        )
        if r.panel is not None:
            vehicle = homogeneous(
                quat_xyzw_to_matrix(state.vehicle_quat_xyzw.tolist()), state.vehicle_position_m
            )
            self._panel_to_world = (
                vehicle @ self._camera_in_body @ r.panel.transform_panel_to_camera
            )
            self._seen = True
        keeper = self._keeper
        target, angle = keeper.target(self._panel_to_world), keeper.handle_angle_rad
        keeper.update_handle(r.panel, state, target)
        if keeper.handle_angle_rad != angle:
            target = keeper.target(self._panel_to_world)
        return OnboardEstimate(
            state=state,
            target=target,
            panel_seen=self._seen,
            panel_updated=r.panel is not None,
            position_std_m=np.zeros(3),
            panel_position_std_m=np.zeros(3) if self._seen else self._prior_std,
        )


@dataclasses.dataclass(frozen=True)
class NavigationStart:
    """The navigation state handed to the attempt (the filter has run since the dive).

    Attributes:
        t_s: Time [s].
        position_world_m: The vehicle position estimate then (3,) [m].
        position_std_m: Its 1σ per axis [m].
    """

    t_s: float
    position_world_m: np.ndarray
    position_std_m: float


class FilteredEstimator:
    """``modelled``/``rendered`` sensing: the EKF-SLAM of thesis 4.3.5 on every reading.

    Each period: predict to the period with the AHRS attitude; then the depth, the DVL, the
    (delayed) USBL and the panel detection, each gated by the filter (its NIS of the panel is
    reported). The panel's position uncertainty that decides the end of the localisation is
    that of the panel *relative to the vehicle* (what the manipulation depends on): a vehicle
    whose world position is only known to a USBL's 0.15 m still knows the panel to a few mm.

    Args:
        uvms: The robot's (nominal) model.
        drawing: The panel drawing.
        target_valve: Index of the valve to turn.
        prior: The mission's prior on the panel (used until the first detection).
        start: The navigation state at the start of the attempt.
        handle_freeze_distance_m: Tool-to-valve distance below which the handle angle is kept.
        detector: The vision detector for ``rendered`` sensing: ``detect(image_bgr, t_s,
            handle_search: bool) -> PanelObservation | None`` (None: images are not expected).
        noise: The filter's noise model (default: :class:`NavigationNoise`'s datasheet figures).
        thrust_aided: During a DVL outage (no velocity for :data:`DVL_OUTAGE_S`) and out of
            contact, give the filter's prediction the acceleration of the thrust's departure
            from its mean (:mod:`uvms_opt.estimation.thrust_acceleration`); the thesis's
            constant-velocity model otherwise.
    """

    def __init__(
        self,
        uvms: UvmsModel,
        drawing: PanelGeometry,
        target_valve: int,
        prior: PanelPrior,
        start: NavigationStart,
        handle_freeze_distance_m: float = 0.3,
        detector=None,
        noise=None,
        thrust_aided: bool = False,
    ) -> None:
        from uvms_opt.estimation.navigation_filter import NavigationFilter
        from uvms_opt.estimation.thrust_acceleration import ThrustAcceleration

        self._thrust = ThrustAcceleration(uvms.description) if thrust_aided else None
        self._last_dvl_s = -math.inf

        self._keeper = _TargetKeeper(uvms, drawing, target_valve, prior, handle_freeze_distance_m)
        self.filter = NavigationFilter.from_description(uvms.description, noise=noise)
        self._start = start
        self._prior_pose = np.asarray(prior.transform_panel_to_world, dtype=float)
        self._prior_std = np.full(3, prior.position_std_m)
        self._detector = detector
        self._last_pose = self._prior_pose
        self._last_target = self._keeper.target(self._prior_pose)
        self.prior_target = self._last_target
        self._contact_pose: np.ndarray | None = None
        self._contact_shift_m = np.zeros(3)
        self.gated_panel_detections = 0

    def _thrust_acceleration(self, r: SensorReadings, in_contact: bool) -> np.ndarray | None:
        """The thrust's acceleration to hold until the next period (None: not thrust-aided).

        Zero while the DVL measures the velocity (the model's error would only bias it) and in
        contact (the push's reaction, which the thrust balances, changes faster than the
        holding mean); the means run all the time.
        """
        model, nav = self._thrust, self.filter
        if model is None or r.thrusters is None:
            return None
        dt = r.t_s - nav.t_s
        v = nav.velocity_body_m_s
        accel = model.update(r.thrusters.thrust_n, dt, r.attitude.angular_velocity_body_rad_s, v)
        if r.velocity is not None:
            self._last_dvl_s = r.velocity.t_s
        dvl_lost = r.t_s - self._last_dvl_s > DVL_OUTAGE_S
        return accel if dvl_lost and not in_contact else np.zeros(3)

    def update(self, readings: SensorReadings, in_contact: bool = False) -> OnboardEstimate:
        """The estimate from this period's readings.

        Args:
            readings: This period's readings.
            in_contact: The tool is on the valve (contact to release): the camera's panel
                detections are not used and the panel pose stays where it was at contact,
                shifted by the position corrections the depth and USBL fixes make to the
                vehicle since (:meth:`_position_fix`), so that the vehicle-to-panel pose is
                kept; the vehicle navigates on the DVL, the depth and the USBL.
        """
        r, nav = readings, self.filter
        if r.attitude is None:
            raise ControllerError("filtered estimator: the AHRS gives an attitude every period")
        quat = r.attitude.quat_xyzw
        if not nav.initialised:
            start = self._start
            cov = start.position_std_m**2 * np.eye(3)
            nav.initialise(start.t_s, start.position_world_m, cov, quat)
        nav.predict(r.t_s, quat, self._thrust_acceleration(r, in_contact))
        if in_contact and self._contact_pose is None:
            self._contact_pose, self._contact_shift_m = self._last_pose.copy(), np.zeros(3)
        elif not in_contact:
            self._contact_pose = None
        if r.depth is not None:
            self._position_fix(nav.update_depth, r.depth.t_s, r.depth.depth_m)
        if r.velocity is not None:
            nav.update_velocity(r.velocity.t_s, r.velocity.velocity_body_m_s)
        if r.position is not None:
            self._position_fix(nav.update_position, r.position.t_s, r.position.position_world_m)
        panel = r.panel
        if r.image is not None and self._detector is not None:
            panel = self._detector(r.image.image_bgr, r.image.t_s, self._handle_search())
        nis, used = math.nan, False
        if in_contact:
            panel = None
        if panel is not None:
            result = nav.update_panel_detection(
                panel.t_s, panel.transform_panel_to_camera, panel.covariance
            )
            nis, used = float(result.nis), result.accepted
            if not used:
                self.gated_panel_detections += 1
        est = nav.estimate()
        state = UvmsState(
            t_s=r.t_s,
            vehicle_position_m=est.position_world_m,
            vehicle_quat_xyzw=quat,
            vehicle_velocity=np.concatenate(
                [est.velocity_body_m_s, r.attitude.angular_velocity_body_rad_s]
            ),
            joint_angles_rad=r.arm.joint_angles_rad,
            joint_velocities_rad_s=r.arm.joint_velocities_rad_s,
            ft_force_n=r.wrench.force_n,
            ft_torque_nm=r.wrench.torque_nm,
            thrust_n=r.thrusters.thrust_n,
        )
        seen = est.transform_panel_to_world is not None
        pose = est.transform_panel_to_world if seen else self._prior_pose
        keeper = self._keeper
        if self._contact_pose is None:
            target = keeper.target(pose)
            angle = keeper.handle_angle_rad
            keeper.update_handle(panel if used else None, state, target)
            self._last_pose = pose
            # One frame object per period while the angle holds (the DOF observers cache on it).
            self._last_target = target if keeper.handle_angle_rad == angle else keeper.target(pose)
        else:
            pose = self._contact_pose.copy()
            pose[:3, 3] += self._contact_shift_m
            self._last_target = keeper.target(pose)
        return OnboardEstimate(
            state=state,
            target=self._last_target,
            panel_seen=seen,
            panel_updated=used,
            position_std_m=est.position_std_m,
            panel_position_std_m=_relative_std(est.covariance) if seen else self._prior_std,
            panel_nis=nis,
        )

    def _position_fix(self, update, *args) -> None:
        """Apply a depth or USBL fix; in contact, move the held panel with its correction.

        The fix's change of the vehicle position estimate is added to the held panel's shift:
        an absolute fix says nothing about the panel relative to the vehicle, so the tool's
        target-frame DOFs must not jump with it (module docstring).
        """
        if self._contact_pose is None:
            update(*args)
            return
        before = self.filter.estimate().position_world_m
        update(*args)
        self._contact_shift_m += self.filter.estimate().position_world_m - before

    def _handle_search(self) -> bool:
        """Whether the detector should look for the handles (not when the tool is near)."""
        return self._keeper.handle_search_allowed()


def _relative_std(covariance: np.ndarray) -> np.ndarray:
    """1σ of the panel's position relative to the vehicle, per world axis (3,) [m].

    Cov(l − p) = P_ll + P_pp − P_lp − P_pl over the state [p, v, l, δθ].
    """
    c = covariance
    rel = c[6:9, 6:9] + c[0:3, 0:3] - c[6:9, 0:3] - c[0:3, 6:9]
    return np.sqrt(np.maximum(np.diag(rel), 0.0))


__all__ = [
    "ExactEstimator",
    "FilteredEstimator",
    "NavigationStart",
    "OnboardEstimate",
    "PanelPrior",
]
