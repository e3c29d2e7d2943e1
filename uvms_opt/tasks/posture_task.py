"""Joint posture task: a preferred arm configuration (PD in joint space).

e = q* ⊖ q (wrapped for the continuous wrist), J = [0 | I] on the arm joints, J̇ v = 0.

The default q* is the ECA ARM 5E Micro's working posture; another arm's is the posture that holds
the tool where the ECA does there (:func:`robot_model.arm_posture.posture_like_eca`).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from robot_model.arm_posture import posture_like_eca
from robot_model.conventions import wrap_angle
from robot_model.pinocchio_model import UvmsModel
from uvms_opt.errors import ControllerError
from uvms_opt.params import Param
from uvms_opt.tasks.base import StepInputs, Task, TaskTerms

WORKING_POSTURE_RAD = (0.0, math.radians(40.0), math.radians(50.0), 0.0)
"""The arm's working posture of :mod:`robot_model.description` (vehicle trimmed level there)."""


class PostureTask(Task):
    """Pull the arm towards a preferred configuration."""

    PARAMS: ClassVar[dict[str, Param]] = {
        "kp": Param(1.0, minimum=0.0, doc="stiffness [1/s²]"),
        "kd": Param(2.0, minimum=0.0, doc="damping [1/s]"),
        "joint_angles_rad": Param(
            None, "floats", doc="preferred posture [rad] (None: the arm's working posture)"
        ),
    }

    def __init__(self, name: str, params: dict, uvms: UvmsModel) -> None:
        super().__init__(name, params, uvms)
        given = params["joint_angles_rad"]
        self.posture_rad = (
            posture_like_eca(uvms.description, np.asarray(WORKING_POSTURE_RAD))
            if given is None
            else np.asarray(given, dtype=float)
        )
        if self.posture_rad.shape != (uvms.n_arm,):
            raise ControllerError(
                f"{name}.joint_angles_rad: expected {uvms.n_arm} values, "
                f"got {self.posture_rad.shape[0]}"
            )
        self._wrapped = np.flatnonzero(uvms.arm_continuous)  # the continuous joints
        self._jacobian = np.zeros((uvms.n_arm, uvms.nv))  # [0 | I]
        self._jacobian[:, 6:] = np.eye(uvms.n_arm)

    def evaluate(self, inputs: StepInputs) -> TaskTerms:
        """E = q* ⊖ q, J = [0 | I], J̇ v = 0."""
        model = inputs.model
        err = self.posture_rad - model.joint_angles_rad
        wrap = self._wrapped
        err[wrap] = wrap_angle(err[wrap])
        zero = np.zeros(model.n_arm)
        return TaskTerms(self._jacobian, err, zero, zero, zero)
