"""Vehicle pose task: position of the vehicle origin in the target frame and heading (PID).

Rows x, y, z (target frame) and yaw ψ, the heading of rel = R_hᵀ R_wb about the target's vertical
(R_h: the level vehicle facing the target; thesis DOF ``auv_yaw``):

    e = [R_tᵀ (p* − p);  wrap(ψ* − ψ)],  J = [R_tᵀ J_p;  E₃(φ, θ) on ω_b],
    J̇ v = [R_tᵀ p̈₀;  Ė₃ ω_b]   (E: Euler-rate matrix of rel, :mod:`uvms_opt.euler`).

With only x, y, z or only the vertical axis selected this is a position or depth task. In
tracking mode an integral term k_i ∫e (clamped to ``integral_limit``) rejects what the
disturbance observer leaves.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from robot_model.pinocchio_model import UvmsModel
from robot_model.task_frames import FACING_ROTATION_IN_PANEL
from uvms_opt.euler import euler_rate_matrix, euler_rate_matrix_dot, rpy_of
from uvms_opt.params import Param
from uvms_opt.tasks.base import StepInputs, Task, TaskTerms, mask_rows

VEHICLE_AXES = ("auv_x", "auv_y", "auv_z", "auv_yaw")


class VehiclePoseTask(Task):
    """Track the reference's vehicle x, y, z and heading on the selected axes."""

    PARAMS: ClassVar[dict[str, Param]] = {
        "kp": Param(1.0, minimum=0.0, doc="stiffness [1/s²]"),
        "kd": Param(2.0, minimum=0.0, doc="damping [1/s]"),
        "ki": Param(0.2, minimum=0.0, doc="integral gain [1/s³] (tracking mode)"),
        "integral_limit": Param(0.5, minimum=0.0, doc="clamp of ∫e per axis [m s, rad s]"),
        "axes": Param(VEHICLE_AXES, "names", choices=VEHICLE_AXES, doc="controlled axes"),
        "use_reference_mask": Param(True, "bool", doc="drop axes the reference does not command"),
    }
    follows_reference = True

    def __init__(self, name: str, params: dict, uvms: UvmsModel) -> None:
        super().__init__(name, params, uvms)
        self.ki = float(params["ki"])
        self.integral_limit = float(params["integral_limit"])
        self.axes_mask = np.array([a in params["axes"] for a in VEHICLE_AXES])
        self.integral = np.zeros(4)

    def reset(self) -> None:
        """Zero the integrator."""
        self.integral = np.zeros(4)

    def evaluate(self, inputs: StepInputs) -> TaskTerms:
        """Terms of the 4 rows (see the module docstring).

        The x, y, z rows come from one product R_tᵀ [J_p | p̈₀ | ṗ* | p̈* | p* − p] (3, nv + 4).
        """
        model, veh = inputs.model, inputs.vehicle
        target_rotation = inputs.reference.target.rotation
        heading = target_rotation @ FACING_ROTATION_IN_PANEL  # targets.heading_frame
        roll, pitch, yaw = rpy_of(heading.T @ model.vehicle_rotation)
        omega = model.v[3:6]
        nv = model.nv
        world = np.empty((3, nv + 4))
        world[:, :nv] = model.jacobian("vehicle")[:3]
        world[:, nv] = model.drift("vehicle")[:3]
        world[:, nv + 1] = veh.velocity_m_s
        world[:, nv + 2] = veh.acceleration_m_s2
        world[:, nv + 3] = veh.position_m - model.placement("vehicle").translation
        local = np.zeros((4, nv + 4))
        np.matmul(target_rotation.T, world, out=local[:3])
        local[3, 3:6] = euler_rate_matrix(roll, pitch)[2]
        local[3, nv] = euler_rate_matrix_dot(roll, pitch, omega)[2] @ omega
        local[3, nv + 1] = veh.yaw_rate_rad_s
        local[3, nv + 2] = veh.yaw_acceleration_rad_s2
        local[3, nv + 3] = (veh.yaw_rad - yaw + math.pi) % (2.0 * math.pi) - math.pi  # wrapped
        return TaskTerms(
            local[:, :nv], local[:, nv + 3], local[:, nv], local[:, nv + 1], local[:, nv + 2]
        )

    def integral_term(self) -> np.ndarray:
        """k_i ∫e (4,)."""
        return self.ki * self.integral

    def commit(self, inputs: StepInputs) -> None:
        """∫e += e dt on the active axes (tracking mode), clamped (terms of the last rows)."""
        if self.last_terms is not None:
            self.integrate(self.last_terms.error, self.last_rows, inputs.dt_s, inputs.closed_loop)

    def integrate(
        self, error: np.ndarray, rows: np.ndarray, dt_s: float, closed_loop: bool
    ) -> None:
        """∫e += e dt on ``rows`` (4,) of ``error``, clamped; nothing in closed-loop mode."""
        if closed_loop or self.ki == 0.0:
            return
        step = np.zeros(4)
        step[rows] = error[rows] * dt_s
        lim = self.integral_limit
        self.integral = np.minimum(np.maximum(self.integral + step, -lim), lim)

    def selected_rows(self, inputs: StepInputs, terms: TaskTerms) -> np.ndarray:
        """The configured axes, intersected with the reference's mask if asked."""
        mask = self.axes_mask
        if self.params["use_reference_mask"]:
            mask = mask & inputs.vehicle.mask
        return mask_rows(mask)
