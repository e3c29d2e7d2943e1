"""The two cheap checks: (1) kinematic reachability, (2) the thrust the vehicle's motion needs.

(1) At every sample the level vehicle (roll = pitch = 0, the passive rest) at the learned
(x, y, z, yaw) must let the geometric IK (thesis 4.22–4.29, :mod:`robot_model.ik`) put the tool
on the learned point with the joints inside their limits. A result outside the workspace names
the elbow (the stretched or folded elbow bounds the reach); outside a limit, the joint and limit.

(2) The vehicle's motion is differentiated after a Savitzky–Golay smoothing (cubic, a window of
:data:`SMOOTHING_WINDOW_S`), ν = Rᵀ ṗ, ν̇ = Rᵀ p̈ − ω × ν, ω = [0, 0, ψ̇], the arm's from the IK
angles; the generalised force τ = M(q) v̇ + h(q, v, c) of :class:`robot_model.UvmsDynamics`
gives the vehicle wrench, which :meth:`ThrusterSet.allocate` (roll and pitch weighted 1e-3: they
are passive) tries to produce. A residual beyond :data:`WRENCH_TOLERANCE` on surge, sway, heave
or yaw is infeasible; the thrusters at a limit there are the binding constraints.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.signal import savgol_filter

from robot_model.conventions import rpy_to_matrix
from robot_model.dynamics import UvmsDynamics
from robot_model.ik import GeometricIk, IkResult, IkStatus, target_of_pose
from robot_model.pinocchio_model import UvmsModel, arm_base_placement
from robot_model.task_frames import TargetFrame, ee_pose_from_dofs, vehicle_pose_from_dofs
from robot_model.thrusters import ThrusterSet
from uvms_opt.feasibility.trajectory import Trajectory

SMOOTHING_WINDOW_S = 2.0
WRENCH_TOLERANCE = (1.0, 1.0, 1.0, 1.0)
"""Allowed allocation residual on surge, sway, heave [N] and yaw [N m]."""
ALLOCATION_WEIGHTS = (1.0, 1.0, 1.0, 1e-3, 1e-3, 1.0)
ACTUATED = (0, 1, 2, 5)


@dataclasses.dataclass(frozen=True)
class KinematicResult:
    """Check (1) per sample.

    Attributes:
        ok: Reachable within limits (n,).
        joint_angles_rad: IK angles (n, 4), the last reachable ones held where unreachable.
        joint_margin_rad: Smallest distance to a bounded joint's limit (n,), negative outside.
        margin_joint: Which joint that is (n,).
        reason: The IK's reason where not ok ("" elsewhere) (n,).
        joint: The joint named where not ok (n,), limit ``"lower"``/``"upper"``/``"reach"``.
        limit: (n,).
    """

    ok: np.ndarray
    joint_angles_rad: np.ndarray
    joint_margin_rad: np.ndarray
    margin_joint: list[str]
    reason: list[str]
    joint: list[str]
    limit: list[str]


@dataclasses.dataclass(frozen=True)
class ThrustResult:
    """Check (2) per sample.

    Fields: ``ok`` (n,), ``forces_n`` (n, 5), ``residual`` (n, 4) on surge,
    sway, heave, yaw, ``margin_n`` (n,) the smallest distance of a thruster to its limit, and the
    thrusters at a limit (``saturated`` (n, 5)).
    """

    ok: np.ndarray
    forces_n: np.ndarray
    residual: np.ndarray
    margin_n: np.ndarray
    saturated: np.ndarray


def vehicle_poses(trajectory: Trajectory, target: TargetFrame) -> np.ndarray:
    """World poses (n, 4, 4) of the level vehicle at the learned DOFs."""
    return np.array([vehicle_pose_from_dofs(d[0:4], target) for d in trajectory.dofs])


def arm_ik(
    ik: GeometricIk, base: np.ndarray, vehicle_world: np.ndarray, tool_world: np.ndarray
) -> IkResult:
    """The geometric IK of a world tool pose (4, 4) from a world vehicle pose (4, 4).

    ``base`` is the arm base in the vehicle frame (:func:`arm_base_placement`).
    """
    arm_target = target_of_pose(np.linalg.inv(vehicle_world @ base) @ tool_world)
    return ik.solve(arm_target.position_m, arm_target.roll_rad)


def check_kinematics(
    uvms: UvmsModel, trajectory: Trajectory, target: TargetFrame, vehicles: np.ndarray
) -> KinematicResult:
    """Check (1) (module docstring)."""
    ik = GeometricIk(uvms.description)
    base = arm_base_placement(uvms.description).homogeneous
    n = trajectory.t_s.size
    ok = np.zeros(n, dtype=bool)
    angles = np.zeros((n, uvms.n_arm))
    margin = np.full(n, np.nan)
    margin_joint, reasons, joints, limits = [""] * n, [""] * n, [""] * n, [""] * n
    last = np.array(ik.description.arm.joints[0].lower_rad) * 0 + np.zeros(uvms.n_arm)
    bounded = uvms.arm_bounded
    names = uvms.arm_joint_names
    for k in range(n):
        result = arm_ik(ik, base, vehicles[k], ee_pose_from_dofs(trajectory.dofs[k, 4:10], target))
        if result.success:
            ok[k], angles[k] = True, result.joint_angles_rad
            last = angles[k]
            lo = angles[k] - uvms.arm_lower_rad
            hi = uvms.arm_upper_rad - angles[k]
            dist = np.where(bounded, np.minimum(lo, hi), np.inf)
            j = int(np.argmin(dist))
            margin[k], margin_joint[k] = float(dist[j]), names[j]
            continue
        angles[k] = last
        reasons[k] = result.reason
        if result.status is IkStatus.JOINT_LIMIT:
            j = names.index(result.joint)
            side = "lower" if result.limit_rad == uvms.arm_lower_rad[j] else "upper"
            joints[k], limits[k] = result.joint, side
            margin[k] = -abs(result.value_rad - result.limit_rad)
            margin_joint[k] = result.joint
        else:
            joints[k], limits[k] = "elbow", "reach"
    return KinematicResult(ok, angles, margin, margin_joint, reasons, joints, limits)


def _derivatives(values: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n = values.shape[0]
    window = min(n - (1 - n % 2), max(5, 2 * round(SMOOTHING_WINDOW_S / dt_s / 2) + 1))
    smooth = savgol_filter(values, window, 3, axis=0, mode="interp")
    first = savgol_filter(values, window, 3, deriv=1, delta=dt_s, axis=0, mode="interp")
    second = savgol_filter(values, window, 3, deriv=2, delta=dt_s, axis=0, mode="interp")
    return smooth, first, second


def check_thrust(
    uvms: UvmsModel,
    trajectory: Trajectory,
    vehicles: np.ndarray,
    joint_angles_rad: np.ndarray,
    current_world: np.ndarray,
    thrusters: ThrusterSet,
) -> ThrustResult:
    """Check (2) (module docstring); the trajectory is resampled uniformly at its mean step.

    ``current_world`` is one world current (3,) [m/s] or one per sample (K, 3).
    """
    dyn = UvmsDynamics(uvms)
    t = trajectory.t_s
    currents = np.broadcast_to(np.asarray(current_world, dtype=float), (t.size, 3))
    dt = float(np.mean(np.diff(t)))
    positions = vehicles[:, :3, 3]
    yaw_world = np.unwrap(np.arctan2(vehicles[:, 1, 0], vehicles[:, 0, 0]))
    _, p_dot, p_ddot = _derivatives(positions, dt)
    _, yaw_dot, yaw_ddot = _derivatives(yaw_world[:, None], dt)
    _, q_dot, q_ddot = _derivatives(np.asarray(joint_angles_rad, float), dt)
    n = t.size
    forces = np.zeros((n, thrusters.n))
    residual = np.zeros((n, 4))
    saturated = np.zeros((n, thrusters.n), dtype=bool)
    margin = np.zeros(n)
    tol = np.asarray(WRENCH_TOLERANCE)
    ok = np.zeros(n, dtype=bool)
    for k in range(n):
        rotation = rpy_to_matrix(0.0, 0.0, yaw_world[k])
        omega = np.array([0.0, 0.0, yaw_dot[k, 0]])
        nu_lin = rotation.T @ p_dot[k]
        nu_dot = np.concatenate(
            [rotation.T @ p_ddot[k] - np.cross(omega, nu_lin), [0.0, 0.0, yaw_ddot[k, 0]]]
        )
        v = np.concatenate([nu_lin, omega, q_dot[k]])
        a = np.concatenate([nu_dot, q_ddot[k]])
        q = uvms.configuration(positions[k], (0.0, 0.0, yaw_world[k]), joint_angles_rad[k])
        tau = dyn.mass_matrix(q) @ a + dyn.bias(q, v, currents[k])
        alloc = thrusters.allocate(tau[:6], weights=ALLOCATION_WEIGHTS)
        forces[k], saturated[k] = alloc.forces_n, alloc.saturated
        residual[k] = alloc.residual[list(ACTUATED)]
        ok[k] = bool(np.all(np.abs(residual[k]) <= tol))
        margin[k] = float(
            np.min(
                np.minimum(
                    alloc.forces_n - thrusters.min_force_n, thrusters.max_force_n - alloc.forces_n
                )
            )
        )
    return ThrustResult(ok, forces, residual, margin, saturated)
