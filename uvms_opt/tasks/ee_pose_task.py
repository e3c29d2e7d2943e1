"""End-effector pose task (6-D, selectable axes).

Rows: position of the tool tip in the target frame (x, y, z) and rotation in the tool frame
(about its x, y, z: the thesis's ee_yaw, ee_pitch, ee_roll near the grasp orientation):

    e = [R_tᵀ (p* − p);  log₃(R_eeᵀ R*)],   J = [R_tᵀ J_p;  R_eeᵀ J_ω],
    J̇ v = [R_tᵀ p̈₀;  R_eeᵀ ω̇₀]   (classical drift accelerations of the ``ee`` frame),

with separate stiffness/damping for position and orientation.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import pinocchio as pin

from robot_model.pinocchio_model import UvmsModel
from uvms_opt.params import Param
from uvms_opt.tasks.base import StepInputs, Task, TaskTerms, mask_rows

EE_AXES = ("ee_x", "ee_y", "ee_z", "ee_yaw", "ee_pitch", "ee_roll")
"""Row order: position in the target frame, then rotation about the tool's x, y, z."""


class EndEffectorPoseTask(Task):
    """Track the reference's end-effector pose on the selected axes."""

    PARAMS: ClassVar[dict[str, Param]] = {
        "kp": Param(16.0, minimum=0.0, doc="position stiffness [1/s²]"),
        "kd": Param(8.0, minimum=0.0, doc="position damping [1/s]"),
        "kp_orientation": Param(9.0, minimum=0.0, doc="orientation stiffness [1/s²]"),
        "kd_orientation": Param(6.0, minimum=0.0, doc="orientation damping [1/s]"),
        "axes": Param(EE_AXES, "names", choices=EE_AXES, doc="controlled axes"),
        "use_reference_mask": Param(True, "bool", doc="drop axes the reference does not command"),
        "frame": Param("ee", "choice", choices=("ee", "ft_sensor", "camera"), doc="tool frame"),
    }
    follows_reference = True

    def __init__(self, name: str, params: dict, uvms: UvmsModel) -> None:
        super().__init__(name, params, uvms)
        self.frame = params["frame"]
        self.axes_mask = np.array([a in params["axes"] for a in EE_AXES])
        self.kp = np.array([params["kp"]] * 3 + [params["kp_orientation"]] * 3)
        self.kd = np.array([params["kd"]] * 3 + [params["kd_orientation"]] * 3)

    def evaluate(self, inputs: StepInputs) -> TaskTerms:
        """Terms of the 6 rows (see the module docstring), by two 3-row products.

        [J | J̇ v | ẋ* | ẍ* | p* − p] (6, nv + 4) is rotated row-block-wise by R_tᵀ and R_eeᵀ.
        """
        model, ee = inputs.model, inputs.ee
        pose = model.placement(self.frame)
        ree_t = pose.rotation.T
        nv = model.nv
        world = np.empty((6, nv + 4))
        world[:, :nv] = model.jacobian(self.frame)
        world[:, nv] = model.drift(self.frame)
        world[:, nv + 1] = ee.velocity
        world[:, nv + 2] = ee.acceleration
        world[:3, nv + 3] = ee.position_m - pose.translation
        world[3:, nv + 3] = 0.0  # the rotation error is log₃, below
        local = np.empty((6, nv + 4))
        np.matmul(inputs.reference.target.rotation.T, world[:3], out=local[:3])
        np.matmul(ree_t, world[3:], out=local[3:])
        err = local[:, nv + 3].copy()
        err[3:] = pin.log3(ree_t @ ee.rotation)
        return TaskTerms(local[:, :nv], err, local[:, nv], local[:, nv + 1], local[:, nv + 2])

    def selected_rows(self, inputs: StepInputs, terms: TaskTerms) -> np.ndarray:
        """The configured axes, intersected with the reference's mask if asked."""
        mask = self.axes_mask
        if self.params["use_reference_mask"]:
            mask = mask & inputs.ee.mask
        return mask_rows(mask)
