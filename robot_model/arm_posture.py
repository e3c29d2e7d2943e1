"""A posture of another arm that holds the tool where the ECA ARM 5E Micro would hold it.

Scenarios give the ECA's start angles; an example-robot-data arm (:mod:`robot_model.external_arms`)
starts from the posture whose V-tool tip pose in the vehicle frame equals the ECA's at those
angles, found by damped least squares on the arm's joints (the vehicle fixed):

    Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e,   e = log₆(ᵛT_ee(q)⁻¹ ᵛT_ee*) (the tool-frame pose error)

with the joints clipped to their limits after each step, from the middle of the joint ranges and
from :data:`STARTS` seeded random postures; of the postures that reach the pose, the one farthest
from its joint limits (in fractions of each range) is taken. An arm that cannot reach the pose
(too long or too short, or its limits in the way) gets an error naming the residual.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pinocchio as pin

from robot_model.arm_catalogue import ECA_ARM
from robot_model.description import UvmsDescription
from robot_model.errors import RobotModelError
from robot_model.pinocchio_model import UvmsModel

DAMPING = 0.05
"""λ of the damped least squares (rad, m): keeps steps bounded near singular postures."""
TOLERANCE_M = 1e-3
"""Largest accepted residual, position [m] and orientation [rad] alike."""
MAX_ITERATIONS = 300
STARTS = 16
"""Seeded random initial postures tried besides the middle of the ranges."""


def tool_in_vehicle(uvms: UvmsModel, joint_angles_rad: np.ndarray) -> pin.SE3:
    """The V-tool tip (``ee``) pose in the vehicle frame at the given arm angles."""
    return uvms.frame_placement(uvms.configuration(joint_angles_rad=joint_angles_rad), "ee")


def matching_posture(uvms: UvmsModel, target: pin.SE3, initial_rad: np.ndarray) -> np.ndarray:
    """Arm angles [rad] that put ``ee`` at ``target`` (vehicle frame), from ``initial_rad``.

    Raises:
        RobotModelError: The residual stays above :data:`TOLERANCE_M`.
    """
    q = np.clip(np.asarray(initial_rad, float), uvms.arm_lower_rad, uvms.arm_upper_rad)
    bounded = uvms.arm_bounded
    error = np.full(6, np.inf)
    for _ in range(MAX_ITERATIONS):
        config = uvms.configuration(joint_angles_rad=q)
        current = uvms.frame_placement(config, "ee")
        error = pin.log6(current.actInv(target)).vector
        if np.max(np.abs(error)) < TOLERANCE_M:
            q[~bounded] = np.angle(np.exp(1j * q[~bounded]))  # continuous joints in (-π, π]
            return q
        jac = uvms.frame_jacobian(config, "ee", pin.ReferenceFrame.LOCAL)[:, 6:]
        step = jac.T @ np.linalg.solve(jac @ jac.T + DAMPING**2 * np.eye(6), error)
        q = q + step
        q[bounded] = np.clip(q[bounded], uvms.arm_lower_rad[bounded], uvms.arm_upper_rad[bounded])
    raise RobotModelError(
        f"arm {uvms.description.mounted_arm!r}: cannot hold the tool at the ECA's pose "
        f"(residual {np.linalg.norm(error[:3]) * 100:.1f} cm, "
        f"{np.degrees(np.linalg.norm(error[3:])):.1f}° after {MAX_ITERATIONS} steps); give "
        "[start] joint_angles_deg for it"
    )


def _limit_margin(uvms: UvmsModel, q: np.ndarray) -> float:
    """Smallest distance to a joint limit as a fraction of that joint's range (1 if unbounded)."""
    b = uvms.arm_bounded
    if not b.any():
        return 1.0
    lo, hi = uvms.arm_lower_rad[b], uvms.arm_upper_rad[b]
    return float(np.min(np.minimum(q[b] - lo, hi - q[b]) / (hi - lo)))


def posture_like_eca(description: UvmsDescription, eca_angles_rad: np.ndarray) -> np.ndarray:
    """The mounted arm's angles [rad] that hold the tool as the ECA does at ``eca_angles_rad``.

    Raises:
        RobotModelError: No start reaches the pose (the last start's residual is named).
    """
    if description.mounted_arm == ECA_ARM:
        return np.asarray(eca_angles_rad, float)
    return _posture_like_eca(description, tuple(float(a) for a in eca_angles_rad)).copy()


@functools.cache
def _posture_like_eca(description: UvmsDescription, eca_angles_rad: tuple[float, ...]):
    eca = UvmsModel(dataclasses.replace(description, mounted_arm=ECA_ARM))
    target = tool_in_vehicle(eca, np.asarray(eca_angles_rad))
    uvms = UvmsModel(description)
    lo = np.where(uvms.arm_bounded, uvms.arm_lower_rad, -np.pi)
    hi = np.where(uvms.arm_bounded, uvms.arm_upper_rad, np.pi)
    rng = np.random.default_rng(0)
    starts = [0.5 * (lo + hi), *(rng.uniform(lo, hi) for _ in range(STARTS))]
    found, last_error = [], None
    for start in starts:
        try:
            found.append(matching_posture(uvms, target, start))
        except RobotModelError as error:
            last_error = error
    if not found:
        raise last_error
    return max(found, key=lambda q: _limit_margin(uvms, q))
