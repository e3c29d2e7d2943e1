"""What the thesis baselines share: measured DOFs, the DMP's velocity requests, the vehicle path.

The thesis's controllers are velocity-level (3.3.3: "acceleration commands are integrated to
velocity commands"). In CLOSED_LOOP the DMP's acceleration, evaluated at the measured state, is
integrated into a persistent velocity command, ẋ*_k = ẋ*_{k−1} + ẍ_DMP dt, starting from the
measured rate (:class:`VelocityCommand`); a rollout is tracked with a P law,
ẋ* = ẋ_ref + K_track (x_ref − x) (TRACKING). Vehicle requests go through
:class:`~uvms_opt.baselines.vehicle_control.CascadedVehicleController`.

Why the command is integrated rather than re-based on the measurement each step (ẋ + ẍ dt): the
two agree only for a robot whose velocity equals its last command. The vehicle's velocity loop
has a time constant of about 0.5 s (P ≈ 2 rad/s × mass, period 0.1 s), so re-basing realises
about ω dt ≈ 20 % of the DMP's acceleration, gives the PID an error of ẍ dt only, and takes a
drift the current imposed as the new command: a jet pushing the vehicle sideways was then met
with 5–17 N for a 54 N drag, and the arm, compensating the drift, ran the slew into its limit
within seconds. Integrated, the command keeps what the robot has not achieved, so the velocity
PID opposes the disturbance; for an ideal velocity servo (the arm) both forms coincide.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from robot_model.arm_catalogue import ECA_ARM
from robot_model.conventions import matrix_to_rpy, wrap_angle
from robot_model.task_frames import ANGLE_DOFS, DOF_NAMES, thesis_dofs
from uvms_opt.baselines.vehicle_control import (
    DOF_INDEX,
    VEHICLE_CONTROL_PARAMS,
    CascadedVehicleController,
)
from uvms_opt.context import parse_context
from uvms_opt.errors import ControllerError
from uvms_opt.euler import euler_rate_matrix
from uvms_opt.params import Param, ParameterSpace, parse_table
from uvms_opt.targets import heading_frame
from uvms_opt.types import Command, CommandStatus, Reference, ReferenceMode, UvmsState
from uvms_opt.whole_body import WholeBodyModel

ANGLE_INDEX = np.array([DOF_NAMES.index(n) for n in ANGLE_DOFS])
VEHICLE_DOF_MASK = np.arange(len(DOF_NAMES)) < 4
"""auv_x, auv_y, auv_z, auv_yaw among the ten DOFs."""
BASELINE_PARAMS = VEHICLE_CONTROL_PARAMS | {
    "tracking_gain": Param(1.0, minimum=0.0, doc="K_track of tracking mode [1/s]"),
    "command_lead_limit": Param(
        0.2,
        strictly_positive=True,
        doc="closed loop: largest lead of the command over the measured rate [m/s, rad/s]",
    ),
}
"""Estimate of ``command_lead_limit``: 0.2, the largest speed the thesis's reproduction sends
to the vehicle (each body velocity request within ±0.2 m/s, as COLA2's default velocity limit);
a 0.2 m/s lead asks the velocity PID for 66 N (surge) to 116 N (sway, heave), about one
thruster's 100 N."""

VELOCITY_LOOP_TUNING: dict[str, tuple[float, float]] = {
    "tracking_gain": (0.25, 4.0),
    "command_lead_limit": (0.05, 0.4),
    **{
        f"velocity_kp[{i}]": (0.5 * kp, 2.0 * kp)
        for i, kp in enumerate(VEHICLE_CONTROL_PARAMS["velocity_kp"].default)
    },
}
"""What a tuner may search in the velocity-level baselines (``uncoupled``, ``tpik``): the
tracking gain, the closed-loop command's lead and the vehicle's velocity P gains (½–2× the
estimated defaults). Their pose PID is unused (only ``extended`` closes a vehicle pose loop)."""

POSE_LOOP_TUNING: dict[str, tuple[float, float]] = {
    "tracking_gain": (0.25, 4.0),
    **{f"pose_kp[{i}]": (0.1, 2.0) for i in range(4)},
    **{f"pose_ki[{i}]": (0.002, 0.2) for i in range(4)},
}
"""What a tuner may search in the vehicle pose loop of ``extended``."""


def measured_dofs(model: WholeBodyModel, reference: Reference) -> tuple[np.ndarray, np.ndarray]:
    """The ten thesis DOFs (10,) of the measured state and their rates (10,).

    Rates: positions exactly (target frame); vehicle yaw by the Euler-rate matrix; the tool
    angles approximated by the tool-frame angular velocity (ee_roll ≈ ω_z, ee_pitch ≈ ω_y,
    ee_yaw ≈ ω_x: exact at the grasp orientation).
    """
    target = reference.target
    r_t = target.rotation
    veh = model.placement("vehicle")
    ee = model.placement("ee")
    dofs = thesis_dofs(veh.homogeneous, ee.homogeneous, target)
    v_veh = model.velocity("vehicle")
    v_ee = model.velocity("ee")
    roll, pitch, _ = matrix_to_rpy(heading_frame(reference).T @ veh.rotation)
    yaw_rate = euler_rate_matrix(roll, pitch)[2] @ model.v[3:6]
    w_tool = ee.rotation.T @ v_ee[3:]
    rates = np.concatenate(
        [r_t.T @ v_veh[:3], [yaw_rate], r_t.T @ v_ee[:3], [w_tool[2], w_tool[1], w_tool[0]]]
    )
    return dofs, rates


class VelocityCommand:
    """ẋ*_k = ẋ*_{k−1} + ẍ dt from ẋ*_0 = ẋ, kept within ±``lead_limit`` of the measured ẋ.

    Anti-windup: a command the robot cannot follow does not accumulate. The lead over the
    measured rate is bounded, and on the DOFs marked ``hold`` (the vehicle's, while its thrusters
    are saturated) it may not grow at all.
    """

    def __init__(self, lead_limit: float) -> None:
        self.lead_limit = float(lead_limit)
        self.value: np.ndarray | None = None

    def reset(self) -> None:
        """Start again from the next measured rate."""
        self.value = None

    def step(
        self,
        rates: np.ndarray,
        acceleration: np.ndarray,
        dt_s: float,
        hold: np.ndarray | bool = False,
    ) -> np.ndarray:
        """The command after one period of ``acceleration`` (same shape as ``rates``)."""
        start = rates if self.value is None else self.value
        new = start + acceleration * dt_s
        grows = np.abs(new - rates) > np.abs(start - rates)
        new = np.where(np.asarray(hold) & grows, start, new)
        lead = self.lead_limit
        self.value = np.clip(new, rates - lead, rates + lead)
        return self.value.copy()


def tracking_request(reference: Reference, dofs: np.ndarray, gain: float) -> np.ndarray:
    """ẋ* (10,) = ẋ_ref + K (x_ref ⊖ x) of tracking mode."""
    err = reference.dofs - dofs
    err[ANGLE_INDEX] = wrap_angle(err[ANGLE_INDEX])
    return reference.dof_rates + gain * err


def body_velocity_request(
    model: WholeBodyModel, reference: Reference, request: np.ndarray
) -> np.ndarray:
    """[u*, v*, w*, r*] (4,) of a vehicle DOF request (target-frame x, y, z; yaw rate), level."""
    world = reference.target.rotation @ request[:3]
    body = model.vehicle_rotation.T @ world
    return np.array([body[0], body[1], body[2], request[3]])


def body_twist(request4: np.ndarray) -> np.ndarray:
    """ν (6,) of [u, v, w, r] (roll and pitch rates zero)."""
    nu = np.zeros(6)
    nu[DOF_INDEX] = request4
    return nu


class BaselineController:
    """Shared construction and the vehicle path of the thesis baselines.

    Args:
        name: Registered name (for messages).
        params: Plain-data parameters; :attr:`PARAMETERS` lists the valid keys.
        context: See :mod:`uvms_opt.context`.
    """

    PARAMETERS: ClassVar[dict[str, Param]] = BASELINE_PARAMS
    """The accepted keys (:data:`BASELINE_PARAMS` plus the controller's own)."""
    tunable_parameters: ClassVar[dict[str, tuple[float, float]]] = {}
    """What a tuner may search: path -> log-uniform range (:mod:`uvms_opt.params`)."""

    @classmethod
    def parameter_space(cls) -> ParameterSpace:
        """The controller's parameters, :attr:`PARAMETERS` (:mod:`uvms_opt.params`)."""
        return cls.PARAMETERS

    def __init__(self, name: str, params: Mapping[str, Any] | None, context: dict) -> None:
        self.name = name
        self.params = parse_table(name, params, self.PARAMETERS)
        ctx = parse_context(name, context)
        arm = ctx.model.description.mounted_arm
        if arm != ECA_ARM:
            raise ControllerError(
                f"{name}: a thesis baseline for the ECA ARM 5E Micro (its 4 joints, the "
                f"geometric IK of 4.22-4.29); the robot carries {arm!r} "
                f"({ctx.model.n_arm} joints): use hqp or nmpc"
            )
        self.uvms, self.dt_s, self.thrusters = ctx.model, ctx.dt_s, ctx.thrusters
        self.model = WholeBodyModel(self.uvms)
        self.vehicle = CascadedVehicleController(
            self.params, self.uvms.description.vehicle, self.thrusters
        )
        self.velocity_command = VelocityCommand(self.params["command_lead_limit"])

    def reset(self, state: UvmsState | None = None) -> None:
        """Zero the vehicle PIDs and the closed-loop velocity command."""
        self.vehicle.reset()
        self.velocity_command.reset()

    def dof_velocity_request(
        self, reference: Reference, dofs: np.ndarray, rates: np.ndarray
    ) -> np.ndarray:
        """ẋ* (10,): the integrated DMP command (closed loop) or the tracking law; 0 if unmasked."""
        if reference.mode is ReferenceMode.CLOSED_LOOP:
            hold = self.vehicle.saturated & VEHICLE_DOF_MASK
            out = self.velocity_command.step(rates, reference.dof_accelerations, self.dt_s, hold)
        else:
            self.velocity_command.reset()
            out = tracking_request(reference, dofs, self.params["tracking_gain"])
        return np.where(reference.mask, out, 0.0)

    def set_thruster_health(self, health: Any) -> None:
        """Per-thruster health in [0, 1] (sequence or {name: h})."""
        self.thrusters.set_health(health)

    def vehicle_command(self, velocity_request: np.ndarray) -> tuple[np.ndarray, dict]:
        """Thruster forces for a body velocity request [u, v, w, r] (4.20 + allocation)."""
        wrench = self.vehicle.wrench(velocity_request, self.model.v[:6], self.dt_s)
        result, demand = self.vehicle.allocate(wrench)
        span = self.thrusters.max_force_n - self.thrusters.min_force_n
        over = (demand > self.thrusters.max_force_n + 1e-9 * span) | (
            demand < self.thrusters.min_force_n - 1e-9 * span
        )
        info = {
            "wrench": wrench,
            "thrust_demand_n": demand,
            "thrust_saturated": over,
            "velocity_request": np.asarray(velocity_request, float),
        }
        return result.forces_n, info

    def command(
        self, thrust: np.ndarray, joints: np.ndarray, message: str, info: dict, t0: float
    ) -> Command:
        """The Command, DEGRADED when the arm was stopped or the thrust scaled."""
        degraded = bool(message) or bool(np.any(info.get("thrust_saturated", False)))
        info["step_time_s"] = time.perf_counter() - t0
        status = CommandStatus.DEGRADED if degraded else CommandStatus.OK
        note = message or ("thrust scaled into the limits" if degraded else "")
        return Command(thrust, joints, status, note, info)
