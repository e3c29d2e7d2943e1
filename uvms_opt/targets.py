"""What a :class:`~uvms_opt.types.Reference` asks of the end-effector and the vehicle, in the world.

The reference's ten DOFs live in the target frame (:mod:`robot_model.task_frames`); the tasks work
with world quantities (positions, linear/angular velocities and accelerations), so the conversion
is done once here, for every controller.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from robot_model.task_frames import DOF_NAMES, FACING_ROTATION_IN_PANEL
from uvms_opt.euler import tool_motion
from uvms_opt.types import Reference

AUV_XYZ = slice(0, 3)
AUV_YAW = DOF_NAMES.index("auv_yaw")
EE_XYZ = slice(4, 7)
EE_ANGLES = slice(7, 10)
EE_DOFS = slice(4, 10)
VEHICLE_DOFS = slice(0, 4)
EE_MASK_ORDER = np.array([4, 5, 6, 9, 8, 7])
"""Reference DOFs of the tool rows: x, y, z, then rotation about tool x (ee_yaw), y, z (roll)."""


@dataclasses.dataclass(frozen=True)
class EndEffectorTarget:
    """Desired tool motion in the world.

    Attributes:
        position_m: Tool tip position (3,).
        rotation: world_R_tool (3, 3).
        velocity: [ṗ; ω] (6,) [m/s, rad/s].
        acceleration: [p̈; ω̇] (6,) [m/s², rad/s²].
        mask: Which of the six axes are commanded (6,) bool: position x, y, z in the target frame,
            then rotation about the tool's x (ee_yaw), y (ee_pitch), z (ee_roll).
    """

    position_m: np.ndarray
    rotation: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    mask: np.ndarray


@dataclasses.dataclass(frozen=True)
class VehicleTarget:
    """Desired vehicle motion: origin in the world and heading relative to facing the target.

    Attributes:
        position_m, velocity_m_s, acceleration_m_s2: Vehicle origin (3,) each, world frame.
        yaw_rad, yaw_rate_rad_s, yaw_acceleration_rad_s2: Heading about the target's vertical.
        mask: Commanded axes (4,) bool: x, y, z (target frame), yaw.
    """

    position_m: np.ndarray
    velocity_m_s: np.ndarray
    acceleration_m_s2: np.ndarray
    yaw_rad: float
    yaw_rate_rad_s: float
    yaw_acceleration_rad_s2: float
    mask: np.ndarray


def ee_target(reference: Reference) -> EndEffectorTarget:
    """The end-effector target of a reference (tool angles as in ``task_frames.ee_rotation``)."""
    target = reference.target
    r_t = target.rotation
    d, r, a = reference.dofs, reference.dof_rates, reference.dof_accelerations
    rot_t, omega_t, alpha_t = tool_motion(d[EE_ANGLES], r[EE_ANGLES], a[EE_ANGLES], target)
    m = reference.mask  # ee_x, ee_y, ee_z, ee_roll, ee_pitch, ee_yaw at 4..9
    velocity = np.empty(6)
    velocity[:3], velocity[3:] = r_t @ r[EE_XYZ], r_t @ omega_t
    acceleration = np.empty(6)
    acceleration[:3], acceleration[3:] = r_t @ a[EE_XYZ], r_t @ alpha_t
    return EndEffectorTarget(
        position_m=target.origin + r_t @ d[EE_XYZ],
        rotation=r_t @ rot_t,
        velocity=velocity,
        acceleration=acceleration,
        mask=m[EE_MASK_ORDER],
    )


def vehicle_target(reference: Reference) -> VehicleTarget:
    """The vehicle target of a reference (level vehicle, heading ``auv_yaw``)."""
    target = reference.target
    r_t = target.rotation
    d, r, a = reference.dofs, reference.dof_rates, reference.dof_accelerations
    return VehicleTarget(
        position_m=target.origin + r_t @ d[AUV_XYZ],
        velocity_m_s=r_t @ r[AUV_XYZ],
        acceleration_m_s2=r_t @ a[AUV_XYZ],
        yaw_rad=float(d[AUV_YAW]),
        yaw_rate_rad_s=float(r[AUV_YAW]),
        yaw_acceleration_rad_s2=float(a[AUV_YAW]),
        mask=reference.mask[VEHICLE_DOFS].copy(),
    )


def heading_frame(reference: Reference) -> np.ndarray:
    """world_R_facing (3, 3): the level vehicle facing the target, heading 0."""
    return reference.target.rotation @ FACING_ROTATION_IN_PANEL
